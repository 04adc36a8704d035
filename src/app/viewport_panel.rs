//! The 3D view: the camera's orbit, pan and zoom (the view's own state), clicks and drags that
//! place, move, resize and turn the frame (as commands), the frame's handles, and the paint
//! callback that draws the scene through the renderer.

use eframe::egui::{self, Rect};
use eframe::egui_wgpu;
use glam::{DVec2, DVec3};

use super::commands::AppCommand;
use super::decal_list::ListAction;
use super::editor_state::EditorState;
use super::frame_handles::{self, FrameHandle};
use super::gpu_views::GpuViews;
use super::placement::placed;
use super::uv_view::heat_legend;
use crate::engine::composite::error_heat::HEAT_TOP_PX;
use crate::engine::frame::{Frame, inside_frame};
use crate::project::OrbitCamera;
use crate::render::egui_callback::ViewportCallback;

/// How near the pointer must come to a frame handle to take it, in points.
const HANDLE_RADIUS: f32 = 9.0;
/// Orbit per point of pointer motion, radians (about 90° for a 260-point drag).
const ORBIT_PER_POINT: f64 = 0.006;
/// Zoom per point of scrolling (exponential).
const ZOOM_PER_POINT: f64 = 0.002;

/// The 3D view's interaction state.
pub struct ViewportPanel {
    /// Where the view was last drawn, in points.
    pub rect: Rect,
    handle_drag: Option<FrameHandle>,
}

impl Default for ViewportPanel {
    fn default() -> Self {
        Self {
            rect: Rect::ZERO,
            handle_drag: None,
        }
    }
}

/// Window points of world points, for the view as last drawn.
fn to_screen(camera: OrbitCamera, rect: Rect) -> impl Fn(DVec3) -> Option<DVec2> + Copy {
    let aspect = f64::from(rect.width().max(1.0)) / f64::from(rect.height().max(1.0));
    move |p: DVec3| {
        let s = camera.screen_point(p, aspect)?;
        Some(DVec2::new(
            f64::from(rect.min.x) + s.x * f64::from(rect.width()),
            f64::from(rect.min.y) + s.y * f64::from(rect.height()),
        ))
    }
}

fn dvec(p: egui::Pos2) -> DVec2 {
    DVec2::new(f64::from(p.x), f64::from(p.y))
}

impl ViewportPanel {
    /// Where a handle of the selected frame shows in the window, in points.
    pub fn handle_position(&self, state: &EditorState, handle: FrameHandle) -> Option<egui::Pos2> {
        let p = to_screen(state.view.camera, self.rect)(handle.position(&state.doc.frame()?))?;
        Some(egui::pos2(p.x as f32, p.y as f32))
    }

    /// Where a world point shows in the window, in points.
    pub fn screen_position(&self, state: &EditorState, world: DVec3) -> Option<egui::Pos2> {
        let p = to_screen(state.view.camera, self.rect)(world)?;
        Some(egui::pos2(p.x as f32, p.y as f32))
    }

    /// The view; the camera moves here, edits of the decal come back as commands.
    pub fn ui(
        &mut self,
        ui: &mut egui::Ui,
        state: &mut EditorState,
        gpu: Option<&GpuViews>,
    ) -> Vec<AppCommand> {
        let (rect, response) =
            ui.allocate_exact_size(ui.available_size(), egui::Sense::click_and_drag());
        // Framed once the view has its size: the panels beside it settle over the first frames.
        let settled = rect == self.rect;
        if !settled && state.view.auto_framed == Some(state.view.camera) {
            state.view.frame_wanted = true;
        }
        self.rect = rect;
        state.view.aspect = f64::from(rect.width().max(1.0)) / f64::from(rect.height().max(1.0));
        if state.view.frame_wanted && settled {
            state.frame_model();
        }
        let pointer = response.interact_pointer_pos().or(response.hover_pos());
        let commands = self.interact(ui, &response, pointer, state);
        let Some(gpu) = gpu else {
            ui.painter().text(
                rect.center(),
                egui::Align2::CENTER_CENTER,
                "No wgpu renderer: the 3D view is off",
                egui::FontId::default(),
                ui.visuals().text_color(),
            );
            return commands;
        };
        let ppp = ui.ctx().pixels_per_point();
        let size = [
            (rect.width() * ppp).round().max(1.0) as u32,
            (rect.height() * ppp).round().max(1.0) as u32,
        ];
        let camera = state.view.camera;
        let callback = ViewportCallback {
            scene: gpu.scene.clone(),
            textures: gpu.textures.clone(),
            lines: gpu.lines.clone(),
            clip_from_world: camera.clip_from_world(state.view.aspect, state.origin()),
            light_dir: crate::render::camera::key_light(
                camera.forward(),
                glam::DVec3::Y,
                state.view.light[0],
                state.view.light[1],
            ),
            size,
        };
        ui.painter()
            .add(egui_wgpu::Callback::new_paint_callback(rect, callback));
        if let Some(frame) = state.doc.frame() {
            self.paint_handles(ui, &frame, pointer, to_screen(camera, rect));
        }
        if state.view.heat {
            let at = Rect::from_min_size(
                rect.left_bottom() + egui::vec2(8.0, -34.0),
                egui::vec2(rect.width().min(460.0), 26.0),
            );
            ui.put(at, |ui: &mut egui::Ui| {
                egui::Frame::popup(ui.style())
                    .show(ui, |ui| heat_legend(ui, HEAT_TOP_PX))
                    .response
            });
        }
        if state.shown.busy() {
            ui.put(
                Rect::from_min_size(rect.min + egui::vec2(8.0, 8.0), egui::vec2(24.0, 24.0)),
                egui::Spinner::new(),
            );
        }
        commands
    }

    /// Handles, placement and the camera.
    fn interact(
        &mut self,
        ui: &egui::Ui,
        response: &egui::Response,
        pointer: Option<egui::Pos2>,
        state: &mut EditorState,
    ) -> Vec<AppCommand> {
        let rect = self.rect;
        let aspect = state.view.aspect;
        let camera = state.view.camera;
        let screen = to_screen(camera, rect);
        let ray_at = |p: egui::Pos2| {
            let x = f64::from((p.x - rect.min.x) / rect.width());
            let y = f64::from((p.y - rect.min.y) / rect.height());
            camera.ray(x, y, aspect)
        };
        let shift = ui.input(|i| i.modifiers.shift);
        let frame = state.doc.frame();
        let hit = |p: egui::Pos2| {
            let f = frame.as_ref()?;
            frame_handles::hit(f, screen, dvec(p), f64::from(HANDLE_RADIUS))
        };
        if response.drag_started_by(egui::PointerButton::Primary) && !shift {
            self.handle_drag = ui.input(|i| i.pointer.press_origin()).and_then(hit);
        }
        if !response.dragged() {
            self.handle_drag = None;
        }
        let index = state.doc.selected;
        let place = |p: egui::Pos2| {
            let (o, d) = ray_at(p);
            let model = state.shown.model.as_ref()?;
            let decal = placed(
                state.doc.decal()?,
                &model.prepared,
                o,
                d,
                state.view.place_along_camera,
            )?;
            Some(AppCommand::EditDecal {
                index,
                decal: Box::new(decal),
            })
        };
        let mut commands = Vec::new();
        if let (Some(handle), Some(p), Some(f)) = (self.handle_drag, pointer, frame.as_ref()) {
            let (o, d) = ray_at(p);
            if let Some(mut decal) = state.doc.decal().cloned() {
                frame_handles::drag(handle, f, &mut decal, o, d, state.view.lock_aspect);
                commands.push(AppCommand::EditDecal {
                    index,
                    decal: Box::new(decal),
                });
            }
        } else if response.dragged_by(egui::PointerButton::Primary) && shift {
            commands.extend(pointer.and_then(place));
        } else if response.dragged_by(egui::PointerButton::Primary) {
            let delta = response.drag_motion();
            let c = &mut state.view.camera;
            c.yaw -= f64::from(delta.x) * ORBIT_PER_POINT;
            c.pitch = (c.pitch + f64::from(delta.y) * ORBIT_PER_POINT).clamp(-1.55, 1.55);
        } else if response.dragged_by(egui::PointerButton::Secondary)
            || response.dragged_by(egui::PointerButton::Middle)
        {
            pan(&mut state.view.camera, response.drag_motion());
        }
        let twin = |p: egui::Pos2| {
            let (o, d) = ray_at(p);
            twin_under(state, o, d)
        };
        if response.clicked()
            && let Some(p) = pointer
            && hit(p).is_none()
            && let Some(k) = twin(p)
        {
            // A twin is placed through its decal: a click on it selects that decal.
            if k != index {
                commands.push(AppCommand::List(ListAction::Select(k)));
            }
        } else if response.clicked()
            && let Some(p) = pointer
            && hit(p).is_none()
            && let Some(placed) = place(p)
        {
            commands.push(placed);
            // A frame placed partly off-screen brings the camera to it.
            commands.push(AppCommand::KeepDecalInView);
        }
        if response.hovered() {
            let scroll = ui.input(|i| i.smooth_scroll_delta.y);
            if scroll != 0.0 {
                state.view.camera.distance *= (-f64::from(scroll) * ZOOM_PER_POINT).exp();
            }
        }
        commands
    }

    /// The frame's corner and rotation handles over the 3D view; the one under the pointer or
    /// being dragged is highlighted.
    fn paint_handles(
        &self,
        ui: &egui::Ui,
        frame: &Frame,
        pointer: Option<egui::Pos2>,
        screen: impl Fn(DVec3) -> Option<DVec2> + Copy,
    ) {
        let pos =
            |h: FrameHandle| screen(h.position(frame)).map(|p| egui::pos2(p.x as f32, p.y as f32));
        let hovered = self.handle_drag.or_else(|| {
            frame_handles::hit(frame, screen, dvec(pointer?), f64::from(HANDLE_RADIUS))
        });
        let painter = ui.painter_at(self.rect);
        let top_mid = screen(frame.point_at(DVec2::new(0.5, 0.0)));
        if let (Some(knob), Some(top)) = (pos(FrameHandle::Rotate), top_mid) {
            let top = egui::pos2(top.x as f32, top.y as f32);
            painter.line_segment([top, knob], egui::Stroke::new(1.5, egui::Color32::WHITE));
        }
        for h in FrameHandle::ALL {
            let Some(p) = pos(h) else { continue };
            let fill = if hovered == Some(h) {
                egui::Color32::from_rgb(255, 210, 40)
            } else {
                egui::Color32::WHITE
            };
            let stroke = egui::Stroke::new(1.5, egui::Color32::from_gray(30));
            match h {
                FrameHandle::Corner(_) => {
                    let r = Rect::from_center_size(p, egui::vec2(9.0, 9.0));
                    painter.rect(r, 1.0, fill, stroke, egui::StrokeKind::Middle);
                }
                FrameHandle::Rotate => {
                    painter.circle(p, 5.5, fill, stroke);
                }
            }
        }
    }
}

/// The decal whose mirrored twin the ray from `origin` along `dir` clicks: its first surface hit
/// lies inside the twin's frame and is where the twin lands (the first hit along the twin's V),
/// not a surface in front of or behind it.
fn twin_under(state: &EditorState, origin: DVec3, dir: DVec3) -> Option<usize> {
    let bvh = &state.shown.model.as_ref()?.prepared.bvh;
    let (t, _) = bvh.first_hit(origin, dir)?;
    let p = origin + dir * t;
    state.doc.twin_frames().into_iter().find_map(|(k, f)| {
        let rs = f.frame_coords(p);
        let (landing, _) = bvh.first_hit(f.point_at(rs), f.view)?;
        let near = (landing - f.depth(p)).abs() <= 1e-6 * (1.0 + landing.abs()) + 1e-9;
        (inside_frame(rs) && near).then_some(k)
    })
}

/// The camera's target moved in the view's plane by a pointer motion.
fn pan(camera: &mut OrbitCamera, delta: egui::Vec2) {
    let f = camera.forward();
    let right = f.cross(DVec3::Y).normalize_or(DVec3::X);
    let up = right.cross(f);
    let scale = camera.distance * 0.0015;
    let t = DVec3::from_array(camera.target) - right * (f64::from(delta.x) * scale)
        + up * (f64::from(delta.y) * scale);
    camera.target = t.to_array();
}
