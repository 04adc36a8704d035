//! Everything the editor knows apart from egui: the document, the bake on screen, the views'
//! settings, messages, recent files, the export job and a question waiting for an answer.
//! [`EditorState::apply`] (in `commands.rs`) is the one place it changes in answer to the UI.

use std::path::PathBuf;
use std::sync::Arc;

use glam::DVec3;

use super::document::Document;
use super::export_job::ExportJob;
use super::recent_files::RecentFiles;
use super::recovery::{Recovered, Recovery};
use super::shown_bake::ShownBake;
use super::view_settings::ViewSettings;

/// An action waiting for the user to confirm discarding unsaved changes.
#[derive(Clone, Debug, PartialEq)]
pub enum Pending {
    /// Closing the window.
    Close,
    /// Opening another project.
    Open(PathBuf),
}

/// The one problem shown, and the status line.
#[derive(Default)]
pub struct Messages {
    /// The problem shown until dismissed.
    pub error: Option<String>,
    /// Whether it came from a bake (a later good bake clears it) rather than an action the
    /// user must read about.
    pub error_from_bake: bool,
    /// One line of status.
    pub status: String,
}

impl Messages {
    /// Shows a problem of an action.
    pub fn fail(&mut self, message: String) {
        self.error = Some(message);
        self.error_from_bake = false;
    }
}

/// The editor's state without egui.
pub struct EditorState {
    /// The document.
    pub doc: Document,
    /// The requested and the shown bake.
    pub shown: ShownBake,
    /// Camera, overlays, panels.
    pub view: ViewSettings,
    /// Problem and status.
    pub messages: Messages,
    /// Recent projects.
    pub recent: RecentFiles,
    /// The export under way.
    pub export: ExportJob,
    /// A question waiting for the user.
    pub pending: Option<Pending>,
    /// The views must be made again from the bake on screen (an overlay or the selection
    /// changed).
    pub views_stale: bool,
    /// The user confirmed closing the window.
    pub close_now: bool,
    /// Unsaved changes of the open project from a run that ended without saving them.
    pub recovery_offer: Option<Recovered>,
    /// Another model was opened under the decals: the old one's bounds, until the new one
    /// loads.
    pub model_changed: Option<(DVec3, DVec3)>,
    /// The new model loaded: what to do with the decals placed for the old one (its bounds).
    pub decals_question: Option<(DVec3, DVec3)>,
    pub(super) recovery: Recovery,
    pub(super) wake: Arc<dyn Fn() + Send + Sync>,
}

impl EditorState {
    /// The editor on the project at `path` (the default project, with the error shown, when it
    /// cannot be loaded); `wake` asks for a repaint from other threads. Its first bake is asked for.
    pub fn new(path: &std::path::Path, wake: Arc<dyn Fn() + Send + Sync>) -> Self {
        Self::with_recovery(path, wake, Recovery::in_state_folder())
    }

    /// As [`EditorState::new`], with the recovery files kept by `recovery`.
    pub fn with_recovery(
        path: &std::path::Path,
        wake: Arc<dyn Fn() + Send + Sync>,
        recovery: Recovery,
    ) -> Self {
        let (doc, error) = Document::open_or_default(path);
        let recovery_offer = recovery.offer(&doc.path, &doc.project);
        let repaint = wake.clone();
        let mut view = ViewSettings::default();
        if let Some(c) = doc.project.camera {
            view.camera = c;
            view.framed_model = Some(doc.project.model.clone());
        }
        let mut state = Self {
            shown: ShownBake::new(move || repaint()),
            doc,
            view,
            messages: Messages {
                error,
                ..Messages::default()
            },
            recent: RecentFiles::load(),
            export: ExportJob::default(),
            pending: None,
            views_stale: false,
            close_now: false,
            recovery_offer,
            model_changed: None,
            decals_question: None,
            recovery,
            wake,
        };
        state.request_full_bake();
        state
    }

    /// Asks for a full bake of the document as it is.
    pub fn request_full_bake(&mut self) {
        self.shown.request(
            &self.doc.project,
            &self.doc.path,
            crate::engine::pipeline::Detail::Full,
        );
    }

    /// Takes in what the worker and the export job sent: the model, bakes, problems.
    pub fn receive(&mut self) -> super::shown_bake::Received {
        let got = self.shown.receive();
        if got.current_ok && self.messages.error_from_bake {
            self.messages.error = None;
        }
        if let Some(problem) = &got.problem {
            self.messages.error = Some(for_people(problem, &self.doc.project));
            self.messages.error_from_bake = true;
        }
        if got.model {
            self.frame_new_model();
            if let Some(old) = self.model_changed.take() {
                self.decals_question = Some(old);
            }
        }
        if got.bake {
            self.status_from_bake();
        }
        match self.export.poll() {
            Some(Ok(status)) => self.messages.status = status,
            Some(Err(e)) => self.messages.fail(e),
            None => {}
        }
        got
    }

    /// A model the camera was not framed on yet (a new file, and no camera saved with the
    /// project) is framed whole.
    fn frame_new_model(&mut self) {
        if self.view.framed_model.as_deref() == Some(self.doc.project.model.as_str()) {
            return;
        }
        self.view.framed_model = Some(self.doc.project.model.clone());
        // Framed once the view's size is known (the model may arrive before the first frame).
        self.view.frame_wanted = true;
    }

    /// The camera framing the whole model in the 3D view, from where it looks.
    pub fn frame_model(&mut self) {
        self.view.frame_wanted = false;
        if let Some(model) = &self.shown.model {
            let (lo, hi) = model.prepared.scene.bounds();
            self.view.camera = self.view.camera.fitted(lo, hi, self.view.aspect);
            self.view.auto_framed = Some(self.view.camera);
        }
    }

    /// The camera, turned as it is, on the selected decal where it meets the surface, the
    /// frame filling most of the view.
    pub fn frame_decal(&mut self) {
        let Some(f) = self.doc.frame() else { return };
        let hit = self
            .shown
            .model
            .as_ref()
            .and_then(|m| m.prepared.bvh.first_hit(f.center, f.view))
            .map_or(0.0, |(t, _)| t);
        let c = &mut self.view.camera;
        c.target = (f.center + f.view * hit).to_array();
        let half = 0.5 * 1.4 * f.height.max(f.width / self.view.aspect.max(1e-3));
        c.distance = half / (c.fov_y * 0.5).tan();
    }

    /// Frames the selected decal when a corner of its frame lies outside the view.
    pub fn keep_decal_in_view(&mut self) {
        let Some(f) = self.doc.frame() else { return };
        let corners = [[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0]]
            .map(|[r, s]| f.point_at(glam::DVec2::new(r, s)));
        let aspect = self.view.aspect;
        let off = corners.iter().any(|&p| {
            self.view
                .camera
                .screen_point(p, aspect)
                .is_none_or(|s| s.min_element() < 0.0 || s.max_element() > 1.0)
        });
        if off {
            self.frame_decal();
        }
    }

    /// An orthographic camera on the decal's viewing direction, the whole frame in view.
    pub fn look_along_v(&mut self) {
        let Some(f) = self.doc.frame() else { return };
        let c = &mut self.view.camera;
        c.orthographic = true;
        c.target = f.center.to_array();
        let back = -f.view;
        c.yaw = back.x.atan2(back.z);
        c.pitch = back.y.clamp(-1.0, 1.0).asin();
        // The frame's height, or its width over the view's aspect, whichever needs more room.
        let half = 0.5 * 1.1 * f.height.max(f.width / self.view.aspect.max(1e-3));
        c.distance = half / (c.fov_y * 0.5).tan();
    }

    /// The status line of the bake on screen.
    fn status_from_bake(&mut self) {
        let Some(bake) = &self.shown.bake else { return };
        let Some(d) = bake.decal(self.doc.selected) else {
            return;
        };
        let Some(m) = d.bake.materials.first() else {
            return;
        };
        let detail = match self.shown.detail {
            crate::engine::pipeline::Detail::Full => String::new(),
            crate::engine::pipeline::Detail::Preview(side) => {
                format!(" (preview at {side} px)")
            }
        };
        let px = m.error.scaled(f64::from(d.decal_width));
        // In the artist's words: how far from a true copy, in the decal's own pixels.
        self.messages.status = format!(
            "'{}' reads {:.2} px from true at worst ({:.2} px typical) · baked in {:.1} s{detail}",
            d.spec.name,
            px.max,
            px.rms,
            self.shown.elapsed_ms / 1e3
        );
    }

    /// The origin the renderer draws relative to: the middle of the shown model.
    pub fn origin(&self) -> DVec3 {
        self.shown
            .model
            .as_ref()
            .map_or(DVec3::ZERO, |m| m.prepared.center)
    }

    /// The window title: the project's name and an unsaved marker.
    pub fn title(&self) -> String {
        let marker = if self.doc.unsaved() { " •" } else { "" };
        format!("isodecal — {}{marker}", self.doc.name())
    }

    /// The end of a frame: one undo step per finished interaction, and the bake the document
    /// needs (a preview while the user is at it). True when a bake was asked for.
    pub fn after_frame(&mut self, pointer_down: bool, interacting: bool) -> bool {
        if !pointer_down {
            self.doc.commit();
        }
        self.doc.clamp_selection();
        if self.doc.unsaved() && self.recovery_offer.is_none() {
            self.recovery
                .autosave(&self.doc.path, &self.doc.project, std::time::Instant::now());
        }
        self.shown
            .request_if_changed(&self.doc.project, &self.doc.path, interacting)
    }
}

/// A bake's message in the editor's words: `decals[2].view` becomes the decal's name and the
/// field (`decal 'lid', view`), as the user knows them.
pub fn for_people(message: &str, project: &crate::project::Project) -> String {
    let mut out = message.replacen("invalid decals[", "decals[", 1);
    for (i, d) in project.decals.iter().enumerate().rev() {
        out = out
            .replace(&format!("decals[{i}]."), &format!("decal '{}', ", d.name))
            .replace(
                &format!("decals[{i}] ('{}')", d.name),
                &format!("decal '{}'", d.name),
            )
            .replace(&format!("decals[{i}]"), &format!("decal '{}'", d.name));
    }
    out
}

#[cfg(test)]
mod tests {
    #[test]
    fn messages_name_the_decal_not_its_index() {
        let p = crate::assets_gen::teapot_project();
        assert_eq!(
            super::for_people("invalid decals[1].view: must not be the zero vector", &p),
            "decal 'lid', view: must not be the zero vector"
        );
        assert_eq!(
            super::for_people(
                "invalid decals[0] ('emblem'): the decal frame hits nothing",
                &p
            ),
            "decal 'emblem': the decal frame hits nothing"
        );
    }
}
