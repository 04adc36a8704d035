//! What the views show and from where: the camera, the overlays, the panels. No UI.

use crate::project::OrbitCamera;

/// An overlay or view option the user turns on and off.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Overlay {
    /// The guiding curves, in 3D and in parameter space.
    Curves,
    /// The frame's swept tube.
    Tube,
    /// The isometry error heat map, over parameter space and the model.
    Heat,
    /// Where the selected decal's depth range and angle limit act, on the model.
    Limits,
    /// The parameter-space view shows the model's own layout (before a unique layout).
    LayoutBefore,
}

/// The side panels that can be collapsed.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Panel {
    /// The decal list and properties, on the left.
    Properties,
    /// Parameter space and the pre-warped texture, on the right.
    ParameterSpace,
}

/// The views' settings.
pub struct ViewSettings {
    /// The 3D view's camera.
    pub camera: OrbitCamera,
    /// Width over height of the 3D view as last drawn.
    pub aspect: f64,
    /// Guiding curves shown.
    pub curves: bool,
    /// Swept tube shown.
    pub tube: bool,
    /// Heat map shown.
    pub heat: bool,
    /// Decal limits shown on the model.
    pub limits: bool,
    /// Parameter space shows the model's own layout.
    pub layout_before: bool,
    /// A click places the frame looking along the camera (else straight at the surface).
    pub place_along_camera: bool,
    /// The properties panel is open.
    pub properties_open: bool,
    /// The parameter-space panel is open.
    pub parameter_space_open: bool,
    /// The model file the camera was last framed on.
    pub framed_model: Option<String>,
    /// The camera is to frame the model when the 3D view is next drawn.
    pub frame_wanted: bool,
    /// The camera as framing last left it: while it is unmoved, a view that changes size (a
    /// panel resized or collapsed) is framed again.
    pub auto_framed: Option<OrbitCamera>,
    /// The key light, degrees to the left of the view and above it (it moves with the camera).
    pub light: [f64; 2],
    /// Width and height keep their ratio while edited.
    pub lock_aspect: bool,
}

impl Default for ViewSettings {
    fn default() -> Self {
        Self {
            camera: OrbitCamera::framing(glam::DVec3::splat(-1.0), glam::DVec3::splat(1.0)),
            aspect: 1.0,
            // Off at rest: the curves hide the art (View ▸ Guiding curves shows them).
            curves: false,
            tube: true,
            heat: false,
            limits: true,
            layout_before: false,
            place_along_camera: false,
            properties_open: true,
            parameter_space_open: true,
            framed_model: None,
            frame_wanted: false,
            auto_framed: None,
            lock_aspect: true,
            light: [
                crate::render::camera::DEFAULT_LIGHT.0,
                crate::render::camera::DEFAULT_LIGHT.1,
            ],
        }
    }
}

impl ViewSettings {
    /// Whether `overlay` is shown.
    pub fn shows(&self, overlay: Overlay) -> bool {
        match overlay {
            Overlay::Curves => self.curves,
            Overlay::Tube => self.tube,
            Overlay::Heat => self.heat,
            Overlay::Limits => self.limits,
            Overlay::LayoutBefore => self.layout_before,
        }
    }

    /// Shows or hides `overlay`; true when that changed something.
    pub fn set(&mut self, overlay: Overlay, on: bool) -> bool {
        let flag = match overlay {
            Overlay::Curves => &mut self.curves,
            Overlay::Tube => &mut self.tube,
            Overlay::Heat => &mut self.heat,
            Overlay::Limits => &mut self.limits,
            Overlay::LayoutBefore => &mut self.layout_before,
        };
        let changed = *flag != on;
        *flag = on;
        changed
    }

    /// Opens or collapses a side panel.
    pub fn set_panel(&mut self, panel: Panel, open: bool) {
        match panel {
            Panel::Properties => self.properties_open = open,
            Panel::ParameterSpace => self.parameter_space_open = open,
        }
    }
}
