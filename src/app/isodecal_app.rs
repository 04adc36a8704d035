//! The editor: a 3D viewport in the middle, the decal's properties on the left, parameter
//! space and the pre-warped texture on the right. Every edit is undoable; baking runs on a
//! background thread with the same code as `isodecal export`.

use std::path::{Path, PathBuf};
use std::sync::Arc;

use eframe::egui::{self, Key, Modifiers, Rect};
use eframe::egui_wgpu;
use glam::{DVec2, DVec3};

use super::decal_list::{self, ListAction};
use super::frame_handles::{self, FrameHandle};
use super::history::History;
use super::uv_view::{UvImages, heat_legend};
use super::worker::Worker;
use crate::engine::adaptive_network::DEFAULT_TOLERANCE;
use crate::engine::decal_limits::{limits_overlay, overlay_over};
use crate::engine::error_heat::{heat_over, heat_texture};
use crate::engine::frame::Frame;
use crate::engine::pipeline::{Detail, Method};
use crate::engine::scene::Texture;
use crate::export::{Export, ExportOptions, run_export};
use crate::project::{self, OrbitCamera, Project};
use crate::render::egui_callback::{
    SceneUpload, TextureUpdate, ViewportCallback, ViewportResources,
};
use crate::render::overlays::{curve_lines, frame_lines};
use crate::render::scene_renderer::LineVertex;

/// Longest texture side of the live preview while the user drags.
pub const PREVIEW_SIDE: u32 = 256;
/// Top of the heat map's scale, decal pixels.
const HEAT_TOP_PX: f64 = 2.0;
/// How near the pointer must come to a frame handle to take it, in points.
const HANDLE_RADIUS: f32 = 9.0;

/// Which file a path field asks for.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum PathKind {
    OpenProject,
    SaveProjectAs,
    Model,
    DecalImage,
    ExportFolder,
    ExportGlb,
}

impl PathKind {
    fn title(self) -> &'static str {
        match self {
            PathKind::OpenProject => "Open project",
            PathKind::SaveProjectAs => "Save project as",
            PathKind::Model => "Open model",
            PathKind::DecalImage => "Choose decal image",
            PathKind::ExportFolder => "Export into folder",
            PathKind::ExportGlb => "Export model.glb into folder",
        }
    }
}

/// An action waiting for the user to confirm discarding unsaved changes.
#[derive(Clone, Debug, PartialEq)]
enum Pending {
    Close,
    Open(PathBuf),
}

/// The editor's state.
pub struct IsodecalApp {
    /// The document.
    pub project: Project,
    /// Where it lives (paths in it are relative to this file).
    pub project_path: PathBuf,
    history: History,
    worker: Worker,
    generation: u64,
    requested: Option<(Project, Detail)>,
    /// The newest bake shown.
    pub baked: Option<Arc<Export>>,
    baked_generation: u64,
    /// The last error, shown until dismissed.
    pub error: Option<String>,
    /// Whether the error shown came from a bake (a later good bake clears it) rather than an
    /// action the user must read about.
    error_from_bake: bool,
    /// One line of status.
    pub status: String,
    camera: OrbitCamera,
    scene_upload: Option<Arc<SceneUpload>>,
    /// The model and unique layout the uploaded scene shows.
    scene_model: Option<(String, Vec<String>)>,
    /// The parameter-space view shows the model's own layout (before a unique layout).
    show_layout_before: bool,
    texture_update: Option<Arc<TextureUpdate>>,
    lines: Arc<Vec<LineVertex>>,
    show_curves: bool,
    show_tube: bool,
    uv: Option<UvImages>,
    uv_rects: [Rect; 2],
    path_field: Option<(PathKind, String)>,
    gpu: bool,
    last_bake_ms: f64,
    last_detail: Detail,
    show_heat: bool,
    /// Tint where the selected decal's depth range and angle limit act, on the model.
    show_limits: bool,
    texture_serial: u64,
    handle_drag: Option<FrameHandle>,
    /// The decal the properties, handles and parameter-space views are about.
    pub selected: usize,
    viewport_rect: Rect,
    pending: Option<Pending>,
    close_confirmed: bool,
    recent: Vec<PathBuf>,
    exporting: Option<(PathBuf, std::sync::mpsc::Receiver<Result<usize, String>>)>,
    ctx: egui::Context,
    place_along_camera: bool,
}

/// Where the recent projects are remembered (best effort).
fn recent_file() -> Option<PathBuf> {
    let base = std::env::var_os("XDG_CONFIG_HOME")
        .map(PathBuf::from)
        .or_else(|| std::env::var_os("HOME").map(|h| PathBuf::from(h).join(".config")))?;
    Some(base.join("isodecal").join("recent-projects"))
}

fn load_recent() -> Vec<PathBuf> {
    recent_file()
        .and_then(|f| std::fs::read_to_string(f).ok())
        .map_or_else(Vec::new, |t| t.lines().map(PathBuf::from).collect())
}

/// The project at `path`, or, when it cannot be loaded, the built-in default project at its own
/// place (so its files are found) and the error to show.
fn load_or_default(path: &Path) -> (Project, PathBuf, Option<String>) {
    match project::load(path) {
        Ok(p) => (p, path.to_owned(), None),
        Err(e) => {
            let fallback = crate::assets_gen::default_project_path();
            let project =
                project::load(&fallback).unwrap_or_else(|_| crate::assets_gen::default_project());
            let message = format!("{e}\nShowing the built-in default project instead.");
            (project, fallback, Some(message))
        }
    }
}

impl IsodecalApp {
    /// The editor on a project file.
    pub fn new(cc: &eframe::CreationContext<'_>, project_path: PathBuf) -> Self {
        let gpu = match &cc.wgpu_render_state {
            Some(state) => {
                ViewportResources::install(state);
                true
            }
            None => false,
        };
        let (project, project_path, error) = load_or_default(&project_path);
        let ctx = cc.egui_ctx.clone();
        let mut app = Self {
            history: History::new(&project, error.is_none()),
            project,
            project_path,
            worker: Worker::new(move || ctx.request_repaint()),
            generation: 0,
            requested: None,
            baked: None,
            baked_generation: 0,
            error,
            error_from_bake: false,
            status: String::new(),
            camera: OrbitCamera::framing(DVec3::splat(-1.0), DVec3::splat(1.0)),
            scene_upload: None,
            scene_model: None,
            show_layout_before: false,
            texture_update: None,
            lines: Arc::new(Vec::new()),
            show_curves: true,
            show_tube: true,
            uv: None,
            uv_rects: [Rect::ZERO; 2],
            path_field: None,
            gpu,
            last_bake_ms: 0.0,
            last_detail: Detail::Full,
            show_heat: false,
            show_limits: true,
            texture_serial: 0,
            handle_drag: None,
            selected: 0,
            viewport_rect: Rect::ZERO,
            pending: None,
            close_confirmed: false,
            recent: load_recent(),
            exporting: None,
            ctx: cc.egui_ctx.clone(),
            place_along_camera: false,
        };
        if let Some(c) = app.project.camera {
            app.camera = c;
        }
        app.request_bake(Detail::Full);
        app
    }

    /// Where a handle of the frame shows in the window, in points (as last drawn).
    pub fn handle_position(&self, handle: FrameHandle) -> Option<egui::Pos2> {
        let rect = self.viewport_rect;
        let aspect = f64::from(rect.width().max(1.0)) / f64::from(rect.height().max(1.0));
        let p = self
            .camera
            .screen_point(handle.position(&self.frame()?), aspect)?;
        Some(egui::pos2(
            rect.min.x + p.x as f32 * rect.width(),
            rect.min.y + p.y as f32 * rect.height(),
        ))
    }

    /// The texture sent to the 3D view for a material (the bake's, or the heat map).
    pub fn shown_texture(&self, material: usize) -> Option<Arc<Texture>> {
        let update = self.texture_update.as_ref()?;
        update
            .textures
            .iter()
            .find(|(m, _)| *m == material)
            .map(|(_, t)| t.clone())
    }

    /// The detail of the bake on screen (a preview while the user drags).
    pub fn shown_detail(&self) -> Detail {
        self.last_detail
    }

    /// The bake of the selected decal in `export` (none while it is hidden).
    fn bake_index(&self, export: &Export) -> Option<usize> {
        export
            .decal_of_bake
            .iter()
            .position(|&i| i == self.selected)
    }

    /// Whether a bake is under way.
    pub fn busy(&self) -> bool {
        self.baked_generation < self.generation
    }

    fn request_bake(&mut self, detail: Detail) {
        self.generation += 1;
        self.requested = Some((self.project.clone(), detail));
        self.worker.request(
            self.generation,
            &self.project,
            self.project_path.clone(),
            detail,
        );
    }

    /// Asks for the bake the document needs: a preview while the user is still changing it, the
    /// full detail once the interaction ends.
    fn bake_if_changed(&mut self, interacting: bool) {
        let wanted = if interacting {
            Detail::Preview(PREVIEW_SIDE)
        } else {
            Detail::Full
        };
        let current = match &self.requested {
            Some((p, d)) => *p == self.project && (*d == Detail::Full || *d == wanted),
            None => false,
        };
        if !current {
            self.request_bake(wanted);
            self.update_lines();
        }
    }

    /// Whether the document has unsaved changes.
    pub fn unsaved(&self) -> bool {
        self.history.unsaved(&self.project)
    }

    /// Sets the selected decal's network (what the network fields do).
    pub fn set_network(&mut self, n_r: usize, n_s: usize) {
        if let Some(d) = self.project.decals.get_mut(self.selected) {
            d.network = format!("{n_r}x{n_s}");
        }
    }

    /// Undo one step.
    pub fn undo(&mut self) {
        if let Some(p) = self.history.undo(&self.project) {
            self.project = p;
        }
    }

    /// Redo one step.
    pub fn redo(&mut self) {
        if let Some(p) = self.history.redo() {
            self.project = p;
        }
    }

    /// Saves the project to `path` atomically; on failure the previous file is untouched.
    pub fn save_to(&mut self, path: &Path) -> Result<(), String> {
        let mut project = self.project.clone();
        project.camera = Some(self.camera);
        // Paths stay valid relative to the new location.
        if path != self.project_path {
            rebase_paths(&mut project, &self.project_path, path);
        }
        project::save(&project, path).map_err(|e| e.to_string())?;
        self.project = project;
        self.project_path = path.to_owned();
        self.history.commit(&self.project);
        self.history.mark_saved(&self.project);
        self.status = format!("saved {}", path.display());
        self.remember(path);
        Ok(())
    }

    /// Opens a project; on failure the current one stays.
    pub fn open(&mut self, path: &Path) -> Result<(), String> {
        let p = project::load(path).map_err(|e| e.to_string())?;
        self.project = p;
        self.project_path = path.to_owned();
        self.history = History::new(&self.project, true);
        if let Some(c) = self.project.camera {
            self.camera = c;
        }
        self.scene_model = None;
        self.request_bake(Detail::Full);
        self.remember(path);
        Ok(())
    }

    fn remember(&mut self, path: &Path) {
        let path = std::path::absolute(path).unwrap_or_else(|_| path.to_owned());
        self.recent.retain(|p| *p != path);
        self.recent.insert(0, path);
        self.recent.truncate(8);
        if let Some(f) = recent_file() {
            let text: Vec<String> = self
                .recent
                .iter()
                .map(|p| p.to_string_lossy().into_owned())
                .collect();
            if let Some(dir) = f.parent() {
                std::fs::create_dir_all(dir).ok();
            }
            crate::export::atomic_write(&f, text.join("\n").as_bytes()).ok();
        }
    }

    /// Opens a project, asking first when the current one has unsaved changes.
    pub fn open_asking(&mut self, path: PathBuf) {
        if self.unsaved() {
            self.pending = Some(Pending::Open(path));
        } else if let Err(e) = self.open(&path) {
            self.error = Some(e);
            self.error_from_bake = false;
        }
    }

    fn confirm_ui(&mut self, ctx: &egui::Context) {
        let Some(pending) = self.pending.clone() else {
            return;
        };
        let mut choice = None;
        egui::Modal::new(egui::Id::unique("confirm discard")).show(ctx, |ui| {
            ui.heading("Unsaved changes");
            ui.label(format!(
                "{} has unsaved changes.",
                self.title()
                    .trim_start_matches("isodecal — ")
                    .trim_end_matches(" •")
            ));
            ui.horizontal(|ui| {
                if ui.button("Save").clicked() {
                    choice = Some(0);
                }
                if ui.button("Discard").clicked() {
                    choice = Some(1);
                }
                if ui.button("Cancel").clicked() {
                    choice = Some(2);
                }
            });
        });
        let Some(choice) = choice else { return };
        self.pending = None;
        if choice == 2 {
            return;
        }
        if choice == 0 {
            let path = self.project_path.clone();
            if let Err(e) = self.save_to(&path) {
                self.error = Some(e);
                self.error_from_bake = false;
                return;
            }
        }
        match pending {
            Pending::Close => {
                self.close_confirmed = true;
                ctx.send_viewport_cmd(egui::ViewportCommand::Close);
            }
            Pending::Open(path) => {
                if let Err(e) = self.open(&path) {
                    self.error = Some(e);
                    self.error_from_bake = false;
                }
            }
        }
    }

    /// Files dropped on the window: a project opens, a model or an image goes into the decal.
    fn dropped_files(&mut self, ctx: &egui::Context) {
        let files: Vec<PathBuf> = ctx.input(|i| {
            i.raw
                .dropped_files
                .iter()
                .map(|f| f.path().to_owned())
                .filter(|p| !p.as_os_str().is_empty())
                .collect()
        });
        for path in files {
            let ext = path
                .extension()
                .map(|e| e.to_string_lossy().to_lowercase())
                .unwrap_or_default();
            match ext.as_str() {
                "ron" => self.open_asking(path),
                "glb" | "gltf" => self.use_path(PathKind::Model, &path),
                "png" | "jpg" | "jpeg" => self.use_path(PathKind::DecalImage, &path),
                _ => {
                    self.error = Some(format!(
                        "{}: not a project (.ron), model (.glb, .gltf) or image (.png, .jpg)",
                        path.display()
                    ));
                    self.error_from_bake = false;
                }
            }
        }
    }

    /// Exports into `dir` with the same code and output as `isodecal export`.
    pub fn export_to(&mut self, dir: &Path, glb: bool) -> Result<(), String> {
        let options = ExportOptions {
            resolution: None,
            bake_only: false,
            glb,
            ..Default::default()
        };
        let export = run_export(&self.project, &self.project_path, dir, &options)
            .map_err(|e| e.to_string())?;
        self.status = format!(
            "exported {} files into {}",
            export.files.len(),
            dir.display()
        );
        Ok(())
    }

    /// Exports on a background thread; the status bar shows progress until it is done.
    fn export_in_background(&mut self, dir: &Path, glb: bool) {
        let (tx, rx) = std::sync::mpsc::channel();
        let (project, path, out, ctx) = (
            self.project.clone(),
            self.project_path.clone(),
            dir.to_owned(),
            self.ctx.clone(),
        );
        std::thread::spawn(move || {
            let options = ExportOptions {
                resolution: None,
                bake_only: false,
                glb,
                ..Default::default()
            };
            let result = run_export(&project, &path, &out, &options)
                .map(|e| e.files.len())
                .map_err(|e| e.to_string());
            tx.send(result).ok();
            ctx.request_repaint();
        });
        self.exporting = Some((dir.to_owned(), rx));
    }

    fn receive_export(&mut self) {
        let Some((dir, rx)) = &self.exporting else {
            return;
        };
        match rx.try_recv() {
            Ok(Ok(n)) => {
                self.status = format!("exported {n} files into {}", dir.display());
                self.exporting = None;
            }
            Ok(Err(e)) => {
                self.error = Some(e);
                self.error_from_bake = false;
                self.exporting = None;
            }
            Err(std::sync::mpsc::TryRecvError::Empty) => {}
            Err(std::sync::mpsc::TryRecvError::Disconnected) => self.exporting = None,
        }
    }

    fn receive(&mut self, ctx: &egui::Context) {
        let Some(result) = self.worker.poll() else {
            return;
        };
        self.baked_generation = self.baked_generation.max(result.generation);
        self.last_bake_ms = result.elapsed_ms;
        self.last_detail = result.detail;
        match result.result {
            Ok(export) => {
                if result.generation == self.generation && self.error_from_bake {
                    self.error = None;
                }
                if !export.left_out.is_empty() {
                    // The other decals are shown; the ones left out say why.
                    self.error = Some(export.left_out.join("\n"));
                    self.error_from_bake = true;
                }
                self.show(ctx, export);
            }
            Err(e) => {
                self.error = Some(e);
                self.error_from_bake = true;
            }
        }
    }

    /// One texture per material for the 3D view: the bake's, or with the heat map on, the
    /// decal's isometry error over the dimmed texture.
    fn material_textures(&self, export: &Export) -> Vec<Arc<Texture>> {
        let scene = &export.prepared.scene;
        let mut textures: Vec<Texture> = (0..scene.materials.len() as u32)
            .map(|m| {
                export.textures.get(&m).cloned().unwrap_or_else(|| {
                    let mat = &scene.materials[m as usize];
                    mat.texture.clone().unwrap_or_else(|| {
                        let (w, h) = export.prepared.texture_size(m, self.project.resolution);
                        Texture::filled(w, h, mat.base_color_factor)
                    })
                })
            })
            .collect();
        if self.show_heat
            && let Some(b) = self.bake_index(export)
            && let (Some(bake), Some(&width)) = (export.bakes.get(b), export.decal_widths.get(b))
        {
            for m in &bake.materials {
                let base = &textures[m.material as usize];
                let heat = heat_texture(m, f64::from(width), HEAT_TOP_PX);
                if (heat.width, heat.height) == (base.width, base.height) {
                    textures[m.material as usize] = heat_over(base, &heat);
                }
            }
        }
        let limited = self
            .project
            .decals
            .get(self.selected)
            .is_some_and(|d| d.depth_range.is_some() || d.angle_limit.is_some());
        if self.show_limits
            && limited
            && let Some(bake) = self.bake_index(export).and_then(|b| export.bakes.get(b))
        {
            for m in &bake.materials {
                let base = &textures[m.material as usize];
                let overlay = limits_overlay(m);
                if (overlay.width, overlay.height) == (base.width, base.height) {
                    textures[m.material as usize] = overlay_over(base, &overlay);
                }
            }
        }
        textures.into_iter().map(Arc::new).collect()
    }

    /// Sends the textures of the bake on screen to the GPU.
    fn upload_textures(&mut self) {
        let Some(export) = self.baked.clone() else {
            return;
        };
        self.texture_serial += 1;
        self.texture_update = Some(Arc::new(TextureUpdate {
            generation: self.texture_serial,
            textures: self
                .material_textures(&export)
                .into_iter()
                .enumerate()
                .collect(),
        }));
    }

    fn show(&mut self, ctx: &egui::Context, export: Arc<Export>) {
        let scene = &export.prepared.scene;
        let shown = (
            self.project.model.clone(),
            self.project.unique_layout.clone(),
        );
        if self.scene_model.as_ref() != Some(&shown) {
            let (lo, hi) = scene.bounds();
            if self.project.camera.is_none() {
                self.camera = OrbitCamera::framing(lo, hi);
            }
            self.scene_upload = Some(Arc::new(SceneUpload {
                generation: self.generation,
                scene: Arc::new(scene.clone()),
                textures: self.material_textures(&export),
            }));
            self.scene_model = Some(shown);
        }
        self.uv = UvImages::new(
            ctx,
            &export,
            self.bake_index(&export).unwrap_or(usize::MAX),
            self.project.resolution,
            self.uv.take(),
            self.show_heat.then_some(HEAT_TOP_PX),
        );
        if let Some(uv) = &self.uv {
            // Start each view on the whole texture.
            let whole = Rect::from_min_size(
                egui::Pos2::ZERO,
                egui::vec2(uv.size[0] as f32, uv.size[1] as f32),
            );
            for r in &mut self.uv_rects {
                if *r == Rect::ZERO {
                    *r = whole;
                }
            }
        }
        self.baked = Some(export);
        self.upload_textures();
        self.update_lines();
        let first = self
            .baked
            .as_ref()
            .and_then(|b| b.report.decals.get(self.bake_index(b)?))
            .and_then(|d| d.materials.first());
        if let Some(m) = first {
            let detail = match self.last_detail {
                Detail::Full => String::new(),
                Detail::Preview(side) => format!(" (preview at {side} texels)"),
            };
            self.status = format!(
                "{} texels, error max {:.2} px, rms {:.2} px, baked in {:.0} ms{detail}",
                m.texels_covered, m.error_px.max, m.error_px.rms, self.last_bake_ms
            );
        }
    }

    fn origin(&self) -> DVec3 {
        // Computed once per model: this runs every frame.
        self.baked
            .as_ref()
            .map_or(DVec3::ZERO, |b| b.prepared.center)
    }

    fn update_lines(&mut self) {
        let origin = self.origin();
        let mut lines = Vec::new();
        if let Some(frame) = self.frame() {
            let range = self
                .project
                .decals
                .get(self.selected)
                .and_then(|d| d.depth_range);
            let depth = match &self.baked {
                Some(b) if self.show_tube => match range {
                    // The tube ends where the depth range does.
                    Some(r) => b
                        .prepared
                        .bvh
                        .first_hit(frame.center, frame.view)
                        .map_or(b.prepared.diagonal, |(t, _)| t + r),
                    None => b.prepared.diagonal,
                },
                _ => 0.0,
            };
            lines.extend(frame_lines(&frame, depth, origin));
        }
        if self.show_curves
            && let Some(bake) = self
                .baked
                .as_ref()
                .and_then(|b| b.bakes.get(self.bake_index(b)?))
        {
            lines.extend(curve_lines(&bake.curves, origin));
        }
        self.lines = Arc::new(lines);
    }

    fn frame(&self) -> Option<Frame> {
        Frame::new(&self.project.decals.get(self.selected)?.frame_spec()).ok()
    }

    /// Puts the frame where the ray meets the model, looking straight at the surface.
    fn place(&mut self, origin: DVec3, dir: DVec3) {
        let Some(b) = self.baked.clone() else { return };
        let Some((t, tri)) = b.prepared.bvh.first_hit(origin, dir) else {
            return;
        };
        let hit = origin + dir * t;
        let [a, bb, c] = b.prepared.scene.corners(tri as usize);
        let mut normal = (bb - a).cross(c - a).normalize_or_zero();
        if normal.dot(dir) > 0.0 {
            normal = -normal;
        }
        let along_camera = self.place_along_camera;
        let Some(d) = self.project.decals.get_mut(self.selected) else {
            return;
        };
        let view = if along_camera {
            dir.normalize()
        } else {
            -normal
        };
        let up = if view.y.abs() > 0.95 {
            DVec3::Z
        } else {
            DVec3::Y
        };
        let standoff = 0.5 * d.size[0].max(d.size[1]);
        d.center = (hit - view * standoff).to_array();
        d.view = view.to_array();
        d.up = up.to_array();
    }

    fn shortcuts(&mut self, ctx: &egui::Context) {
        let (undo, redo, save) = ctx.input_mut(|i| {
            let redo = i.consume_key(Modifiers::COMMAND | Modifiers::SHIFT, Key::Z)
                || i.consume_key(Modifiers::COMMAND, Key::Y);
            let undo = i.consume_key(Modifiers::COMMAND, Key::Z);
            let save = i.consume_key(Modifiers::COMMAND, Key::S);
            (undo, redo, save)
        });
        if redo {
            self.redo();
        } else if undo {
            self.undo();
        }
        if save {
            let path = self.project_path.clone();
            if let Err(e) = self.save_to(&path) {
                self.error = Some(e);
                self.error_from_bake = false;
            }
        }
        // Arrow keys nudge the frame when no text field has focus.
        if !ctx.egui_wants_keyboard_input() {
            let (dx, dy) = ctx.input(|i| {
                let x = f64::from(i.key_pressed(Key::ArrowRight))
                    - f64::from(i.key_pressed(Key::ArrowLeft));
                let y = f64::from(i.key_pressed(Key::ArrowUp))
                    - f64::from(i.key_pressed(Key::ArrowDown));
                (x, y)
            });
            if (dx != 0.0 || dy != 0.0)
                && let (Some(f), Some(d)) =
                    (self.frame(), self.project.decals.get_mut(self.selected))
            {
                let c = f.center + f.right * (dx * 0.02 * f.width) + f.up * (dy * 0.02 * f.height);
                d.center = c.to_array();
            }
        }
    }

    fn menu_ui(&mut self, ui: &mut egui::Ui) {
        egui::MenuBar::new().ui(ui, |ui| {
            ui.menu_button("File", |ui| {
                for kind in [PathKind::OpenProject, PathKind::Model, PathKind::DecalImage] {
                    if ui.button(format!("{}…", kind.title())).clicked() {
                        self.ask_path(kind);
                    }
                }
                ui.menu_button("Recent projects", |ui| {
                    if self.recent.is_empty() {
                        ui.label("None yet");
                    }
                    for p in self.recent.clone() {
                        if ui.button(p.to_string_lossy()).clicked() {
                            self.open_asking(p);
                        }
                    }
                });
                if ui.button("Save").clicked() {
                    let path = self.project_path.clone();
                    if let Err(e) = self.save_to(&path) {
                        self.error = Some(e);
                        self.error_from_bake = false;
                    }
                }
                for kind in [
                    PathKind::SaveProjectAs,
                    PathKind::ExportFolder,
                    PathKind::ExportGlb,
                ] {
                    if ui.button(format!("{}…", kind.title())).clicked() {
                        self.ask_path(kind);
                    }
                }
            });
            ui.menu_button("Edit", |ui| {
                if ui
                    .add_enabled(
                        self.history.can_undo(&self.project),
                        egui::Button::new("Undo"),
                    )
                    .clicked()
                {
                    self.undo();
                }
                if ui
                    .add_enabled(self.history.can_redo(), egui::Button::new("Redo"))
                    .clicked()
                {
                    self.redo();
                }
            });
            ui.menu_button("View", |ui| {
                ui.checkbox(&mut self.show_curves, "Guiding curves");
                ui.checkbox(&mut self.show_tube, "Swept tube");
                let mut heat = self.show_heat;
                ui.checkbox(&mut heat, "Error heat map");
                self.set_heat_map(heat);
                let mut limits = self.show_limits;
                ui.checkbox(&mut limits, "Decal limits on the model");
                self.set_limits_shown(limits);
                ui.checkbox(&mut self.camera.orthographic, "Orthographic");
                if ui.button("Look along V").clicked() {
                    self.look_along_v();
                }
            });
        });
    }

    /// An orthographic camera on the decal's viewing direction.
    pub fn look_along_v(&mut self) {
        if let Some(f) = self.frame() {
            self.camera.orthographic = true;
            self.camera.target = f.center.to_array();
            let back = -f.view;
            self.camera.yaw = back.x.atan2(back.z);
            self.camera.pitch = back.y.clamp(-1.0, 1.0).asin();
            self.camera.distance = 0.5 * f.height.max(f.width) / (self.camera.fov_y * 0.5).tan();
        }
    }

    fn ask_path(&mut self, kind: PathKind) {
        // Native dialogs through the desktop portal; where none answers (a bare X server), a path field.
        let picked = match kind {
            PathKind::ExportFolder | PathKind::ExportGlb => {
                rfd::FileDialog::new().set_title(kind.title()).pick_folder()
            }
            PathKind::SaveProjectAs => rfd::FileDialog::new()
                .set_title(kind.title())
                .add_filter("isodecal project", &["ron"])
                .save_file(),
            PathKind::OpenProject => rfd::FileDialog::new()
                .set_title(kind.title())
                .add_filter("isodecal project", &["ron"])
                .pick_file(),
            PathKind::Model => rfd::FileDialog::new()
                .set_title(kind.title())
                .add_filter("glTF", &["glb", "gltf"])
                .pick_file(),
            PathKind::DecalImage => rfd::FileDialog::new()
                .set_title(kind.title())
                .add_filter("image", &["png", "jpg", "jpeg"])
                .pick_file(),
        };
        match picked {
            Some(p) => self.use_path(kind, &p),
            None => self.path_field = Some((kind, String::new())),
        }
    }

    fn use_path(&mut self, kind: PathKind, path: &Path) {
        let base = self
            .project_path
            .parent()
            .map(Path::to_owned)
            .unwrap_or_default();
        let rel = |p: &Path| project::relative_path(p, &base);
        let result = match kind {
            PathKind::OpenProject => {
                self.open_asking(path.to_owned());
                Ok(())
            }
            PathKind::SaveProjectAs => self.save_to(path),
            PathKind::ExportFolder => {
                self.export_in_background(path, false);
                Ok(())
            }
            PathKind::ExportGlb => {
                self.export_in_background(path, true);
                Ok(())
            }
            PathKind::Model => {
                self.project.model = rel(path);
                Ok(())
            }
            PathKind::DecalImage => {
                if let Some(d) = self.project.decals.get_mut(self.selected) {
                    d.image = rel(path);
                }
                Ok(())
            }
        };
        if let Err(e) = result {
            self.error = Some(e);
            self.error_from_bake = false;
        }
    }

    fn path_field_ui(&mut self, ctx: &egui::Context) {
        let Some((kind, mut text)) = self.path_field.take() else {
            return;
        };
        let mut open = true;
        let mut chosen = None;
        egui::Window::new(kind.title())
            .collapsible(false)
            .open(&mut open)
            .show(ctx, |ui| {
                ui.label("No file dialog is available here: type a path");
                let r = ui.add(egui::TextEdit::singleline(&mut text).desired_width(360.0));
                if ui.button("OK").clicked()
                    || (r.lost_focus() && ui.input(|i| i.key_pressed(Key::Enter)))
                {
                    chosen = Some(PathBuf::from(text.trim()));
                }
            });
        match chosen {
            Some(p) => self.use_path(kind, &p),
            None if open => self.path_field = Some((kind, text)),
            None => {}
        }
    }

    /// The network used by the bake on screen and what it reached, for the line beside the
    /// network choice.
    fn network_summary(&self) -> Option<(String, String)> {
        let baked = self.baked.as_ref()?;
        let r = baked.report.decals.get(self.bake_index(baked)?)?;
        let error = r
            .materials
            .iter()
            .map(|m| m.error_px.max)
            .fold(0.0, f64::max);
        let mut text = format!(
            "{} · {} curves · error max {error:.2} px",
            r.network, r.curves
        );
        if let Some(a) = &r.auto {
            text += &format!(" · chosen in {:.0} ms", a.time_ms);
            if !a.met {
                text += " · curve budget reached, tolerance not met";
            }
        }
        Some((r.network.clone(), text))
    }

    /// Shows or hides the tint of the selected decal's limits on the model: red where they cut
    /// it off, orange where the angle limit fades it.
    pub fn set_limits_shown(&mut self, on: bool) {
        if self.show_limits != on {
            self.show_limits = on;
            self.show_again();
        }
    }

    /// Shows the bake on screen again (an overlay changed).
    fn show_again(&mut self) {
        if let Some(export) = self.baked.clone() {
            let ctx = self.ctx.clone();
            self.show(&ctx, export);
        }
    }

    /// Shows or hides the isometry error heat map over parameter space and the model.
    pub fn set_heat_map(&mut self, on: bool) {
        if self.show_heat != on {
            self.show_heat = on;
            self.show_again();
        }
    }

    /// Applies a decal-list action (add, duplicate, delete, reorder, hide, select).
    pub fn decal_action(&mut self, action: ListAction) {
        let before = self.selected;
        self.selected = decal_list::apply(&mut self.project, self.selected, action);
        if self.selected != before {
            // Another decal: its views start over, the lines follow it.
            self.uv_rects = [Rect::ZERO; 2];
            if let Some(export) = self.baked.clone() {
                let ctx = self.ctx.clone();
                self.show(&ctx, export);
            }
        }
    }

    fn properties_ui(&mut self, ui: &mut egui::Ui) {
        if let Some(action) = decal_list::list_ui(ui, &self.project, self.selected) {
            self.decal_action(action);
        }
        ui.separator();
        ui.heading("Decal");
        let summary = self.network_summary();
        let mut heat = self.show_heat;
        let mut limits = self.show_limits;
        let Some(d) = self.project.decals.get_mut(self.selected) else {
            ui.label("The project has no decal");
            return;
        };
        egui::Grid::new("decal properties")
            .num_columns(2)
            .spacing([8.0, 6.0])
            .show(ui, |ui| {
                ui.label("Name");
                ui.text_edit_singleline(&mut d.name);
                ui.end_row();
                ui.label("Image");
                ui.label(&d.image);
                ui.end_row();
                for (label, v, speed) in [
                    ("Center", &mut d.center, 0.01),
                    ("View", &mut d.view, 0.01),
                    ("Up", &mut d.up, 0.01),
                ] {
                    ui.label(label);
                    ui.horizontal(|ui| {
                        for c in v.iter_mut() {
                            ui.add(egui::DragValue::new(c).speed(speed).max_decimals(3));
                        }
                    });
                    ui.end_row();
                }
                // The view as azimuth and elevation.
                let v = DVec3::from_array(d.view).normalize_or(DVec3::NEG_Z);
                let (mut az, mut el) = (
                    v.x.atan2(-v.z).to_degrees(),
                    v.y.clamp(-1.0, 1.0).asin().to_degrees(),
                );
                ui.label("Azimuth, elevation");
                ui.horizontal(|ui| {
                    let a = ui.add(
                        egui::DragValue::new(&mut az)
                            .speed(0.5)
                            .suffix("°")
                            .max_decimals(1),
                    );
                    let e = ui.add(
                        egui::DragValue::new(&mut el)
                            .range(-89.9..=89.9)
                            .speed(0.5)
                            .suffix("°")
                            .max_decimals(1),
                    );
                    if a.changed() || e.changed() {
                        let (az, el) = (az.to_radians(), el.to_radians());
                        d.view = [az.sin() * el.cos(), el.sin(), -az.cos() * el.cos()];
                    }
                });
                ui.end_row();
                ui.label("Width, height");
                ui.horizontal(|ui| {
                    for c in d.size.iter_mut() {
                        ui.add(
                            egui::DragValue::new(c)
                                .speed(0.01)
                                .range(1e-6..=1e9)
                                .max_decimals(3),
                        );
                    }
                });
                ui.end_row();
                ui.label("Network");
                ui.vertical(|ui| {
                    network_ui(ui, d, summary.as_ref().map(|s| s.0.as_str()));
                    if let Some((_, text)) = &summary {
                        ui.weak(text);
                    }
                    ui.checkbox(&mut heat, "Error heat map")
                        .on_hover_text("Texels coloured by isometry error in decal pixels, over parameter space and the model");
                });
                ui.end_row();
                ui.label("Method");
                egui::ComboBox::from_id_salt("method")
                    .selected_text(d.method.name())
                    .show_ui(ui, |ui| {
                        for m in [Method::Warp, Method::Exact, Method::Naive] {
                            ui.selectable_value(&mut d.method, m, m.name());
                        }
                    });
                ui.end_row();
                ui.label("Opacity");
                ui.add(egui::Slider::new(&mut d.opacity, 0.0..=1.0));
                ui.end_row();
                ui.label("Depth range");
                optional_value(ui, &mut d.depth_range, 0.5, 1e-6..=1e9, "")
                    .on_hover_text("How far behind the first surface hit the decal reaches (the swept tube ends there)");
                ui.end_row();
                ui.label("Angle limit");
                optional_value(ui, &mut d.angle_limit, 70.0, 1.0..=90.0, "°")
                    .on_hover_text("Surfaces turned further from V than this take no decal; it fades over the 10° below");
                ui.end_row();
                if d.depth_range.is_some() || d.angle_limit.is_some() {
                    ui.label("");
                    ui.checkbox(&mut limits, "Show on the model")
                        .on_hover_text("Red where the limits cut the decal off, orange where the angle limit fades it");
                    ui.end_row();
                }
            });
        self.set_heat_map(heat);
        self.set_limits_shown(limits);
        self.layout_ui(ui);
        self.warnings_ui(ui);
        ui.separator();
        ui.label(
            "Click the model to place the frame there; Shift-drag moves it, arrow keys nudge it. Drag a square corner handle to resize it, the round knob to turn it about V.",
        );
        ui.checkbox(
            &mut self.place_along_camera,
            "Place looking along the camera (else straight at the surface)",
        );
        ui.label("Drag to orbit, right-drag to pan, scroll to zoom.");
        if ui.button("Look along V").clicked() {
            self.look_along_v();
        }
    }

    /// What the last bake warned about: the model's import, decals left out, and the selected
    /// decal on each material it reaches.
    fn warnings_ui(&self, ui: &mut egui::Ui) {
        let Some(export) = &self.baked else {
            return;
        };
        let decal = self
            .bake_index(export)
            .and_then(|b| export.report.decals.get(b));
        let mut lines: Vec<String> = export.report.warnings.clone();
        if let Some(d) = decal {
            lines.extend(d.warnings.iter().cloned());
            for m in &d.materials {
                lines.extend(
                    m.warnings
                        .iter()
                        .map(|w| format!("on '{}': {w}", m.material)),
                );
            }
        }
        if lines.is_empty() {
            return;
        }
        ui.separator();
        egui::CollapsingHeader::new(format!("Warnings ({})", lines.len()))
            .default_open(false)
            .show(ui, |ui| {
                for l in lines {
                    ui.label(l);
                }
            });
    }

    /// Texture space: materials whose texels under a decal other surface uses too, with the
    /// offer of a unique layout, and the materials that have one.
    fn layout_ui(&mut self, ui: &mut egui::Ui) {
        let Some(export) = self.baked.clone() else {
            return;
        };
        let needing = crate::export::materials_needing_layout(&export);
        let laid = self.project.unique_layout.clone();
        if needing.is_empty() && laid.is_empty() {
            return;
        }
        ui.separator();
        ui.heading("Texture space");
        if !needing.is_empty() {
            let names: Vec<String> = needing.iter().map(|n| format!("'{n}'")).collect();
            ui.colored_label(
                egui::Color32::from_rgb(230, 160, 40),
                format!(
                    "{} reuse{} the texels under the decals (mirrored, tiled or collapsed UVs): the decals would show elsewhere too.",
                    names.join(", "),
                    if needing.len() == 1 { "s" } else { "" }
                ),
            );
        }
        let hint = "Unwraps the material anew and re-bakes its texture into the new layout; the export's model.glb carries it";
        if needing.len() > 1
            && ui
                .button(format!("Give all {} a unique layout", needing.len()))
                .on_hover_text(hint)
                .clicked()
        {
            self.project.unique_layout.extend(needing.iter().cloned());
        }
        ui.horizontal_wrapped(|ui| {
            for name in &needing {
                if ui
                    .button(format!("Give '{name}' a unique layout"))
                    .on_hover_text(hint)
                    .clicked()
                {
                    self.project.unique_layout.push(name.clone());
                }
            }
        });
        for name in laid {
            ui.horizontal(|ui| {
                let charts = export
                    .model
                    .layouts
                    .iter()
                    .find(|l| export.prepared.scene.materials[l.material as usize].name == name)
                    .map(|l| format!(" ({} charts, {}²)", l.charts, l.side))
                    .unwrap_or_default();
                ui.label(format!("'{name}': unique layout{charts}"));
                if ui.small_button("Use the model's layout").clicked() {
                    self.project.unique_layout.retain(|n| n != &name);
                }
            });
        }
        if export.model.original.is_some() {
            ui.checkbox(
                &mut self.show_layout_before,
                "Parameter space: show the model's own layout (before)",
            );
        }
    }

    fn viewport_ui(&mut self, ui: &mut egui::Ui) {
        let (rect, response) =
            ui.allocate_exact_size(ui.available_size(), egui::Sense::click_and_drag());
        self.viewport_rect = rect;
        let aspect = f64::from(rect.width().max(1.0)) / f64::from(rect.height().max(1.0));
        let shift = ui.input(|i| i.modifiers.shift);
        let pointer = response.interact_pointer_pos().or(response.hover_pos());
        let ray_at = |cam: &OrbitCamera, p: egui::Pos2| {
            let x = f64::from((p.x - rect.min.x) / rect.width());
            let y = f64::from((p.y - rect.min.y) / rect.height());
            cam.ray(x, y, aspect)
        };
        let camera = self.camera;
        let to_screen = move |p: DVec3| {
            let s = camera.screen_point(p, aspect)?;
            Some(DVec2::new(
                f64::from(rect.min.x) + s.x * f64::from(rect.width()),
                f64::from(rect.min.y) + s.y * f64::from(rect.height()),
            ))
        };
        if response.drag_started_by(egui::PointerButton::Primary) && !shift {
            let press = ui.input(|i| i.pointer.press_origin());
            self.handle_drag = match (self.frame(), press) {
                (Some(frame), Some(p)) => frame_handles::hit(
                    &frame,
                    to_screen,
                    DVec2::new(f64::from(p.x), f64::from(p.y)),
                    f64::from(HANDLE_RADIUS),
                ),
                _ => None,
            };
        }
        if !response.dragged() {
            self.handle_drag = None;
        }
        if let (Some(handle), Some(p), Some(frame)) = (self.handle_drag, pointer, self.frame()) {
            let (o, d) = ray_at(&self.camera, p);
            if let Some(decal) = self.project.decals.get_mut(self.selected) {
                frame_handles::drag(handle, &frame, decal, o, d);
            }
        } else if response.dragged_by(egui::PointerButton::Primary) && shift {
            if let Some(p) = pointer {
                let (o, d) = ray_at(&self.camera, p);
                self.place(o, d);
            }
        } else if response.dragged_by(egui::PointerButton::Primary) {
            let delta = response.drag_motion();
            self.camera.yaw -= f64::from(delta.x) * 0.01;
            self.camera.pitch = (self.camera.pitch + f64::from(delta.y) * 0.01).clamp(-1.55, 1.55);
        } else if response.dragged_by(egui::PointerButton::Secondary)
            || response.dragged_by(egui::PointerButton::Middle)
        {
            let delta = response.drag_motion();
            let f = self.camera.forward();
            let right = f.cross(DVec3::Y).normalize_or(DVec3::X);
            let up = right.cross(f);
            let scale = self.camera.distance * 0.0015;
            let t = DVec3::from_array(self.camera.target) - right * (f64::from(delta.x) * scale)
                + up * (f64::from(delta.y) * scale);
            self.camera.target = t.to_array();
        }
        let on_handle = |p: egui::Pos2| {
            self.frame().is_some_and(|f| {
                let p = DVec2::new(f64::from(p.x), f64::from(p.y));
                frame_handles::hit(&f, to_screen, p, f64::from(HANDLE_RADIUS)).is_some()
            })
        };
        if response.clicked()
            && let Some(p) = pointer
            && !on_handle(p)
        {
            let (o, d) = ray_at(&self.camera, p);
            self.place(o, d);
        }
        if response.hovered() {
            let scroll = ui.input(|i| i.smooth_scroll_delta.y);
            if scroll != 0.0 {
                self.camera.distance *= (-f64::from(scroll) * 0.002).exp();
            }
        }
        if !self.gpu {
            ui.painter().text(
                rect.center(),
                egui::Align2::CENTER_CENTER,
                "No wgpu renderer: the 3D view is off",
                egui::FontId::default(),
                ui.visuals().text_color(),
            );
            return;
        }
        let origin = self.origin();
        let ppp = ui.ctx().pixels_per_point();
        let size = [
            (rect.width() * ppp).round().max(1.0) as u32,
            (rect.height() * ppp).round().max(1.0) as u32,
        ];
        let callback = ViewportCallback {
            scene: self.scene_upload.clone(),
            textures: self.texture_update.clone(),
            lines: self.lines.clone(),
            clip_from_world: self.camera.clip_from_world(aspect, origin),
            light_dir: self.camera.forward().as_vec3(),
            size,
        };
        ui.painter()
            .add(egui_wgpu::Callback::new_paint_callback(rect, callback));
        self.paint_handles(ui, rect, pointer, to_screen);
        if self.show_heat {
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
        if self.busy() {
            ui.put(
                Rect::from_min_size(rect.min + egui::vec2(8.0, 8.0), egui::vec2(24.0, 24.0)),
                egui::Spinner::new(),
            );
        }
    }

    /// The frame's corner and rotation handles over the 3D view; the one under the pointer or
    /// being dragged is highlighted.
    fn paint_handles(
        &self,
        ui: &egui::Ui,
        rect: Rect,
        pointer: Option<egui::Pos2>,
        to_screen: impl Fn(DVec3) -> Option<DVec2>,
    ) {
        let Some(frame) = self.frame() else { return };
        let pos = |h: FrameHandle| {
            to_screen(h.position(&frame)).map(|p| egui::pos2(p.x as f32, p.y as f32))
        };
        let hovered = self.handle_drag.or_else(|| {
            let p = pointer?;
            frame_handles::hit(
                &frame,
                &to_screen,
                DVec2::new(f64::from(p.x), f64::from(p.y)),
                f64::from(HANDLE_RADIUS),
            )
        });
        let painter = ui.painter_at(rect);
        let top_mid = to_screen(frame.point_at(DVec2::new(0.5, 0.0)));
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

    /// The window title: the project's name and an unsaved marker.
    pub fn title(&self) -> String {
        let name = self
            .project_path
            .file_name()
            .map_or_else(|| "untitled".into(), |n| n.to_string_lossy().into_owned());
        format!(
            "isodecal — {name}{}",
            if self.unsaved() { " •" } else { "" }
        )
    }
}

/// Rewrites a project's relative paths for a new project location.
/// An optional number: a checkbox that turns it on (at `default`) or off, and its field.
fn optional_value(
    ui: &mut egui::Ui,
    value: &mut Option<f64>,
    default: f64,
    range: std::ops::RangeInclusive<f64>,
    suffix: &str,
) -> egui::Response {
    ui.horizontal(|ui| {
        let mut on = value.is_some();
        let r = ui.checkbox(&mut on, "");
        if r.changed() {
            *value = on.then_some(default);
        }
        if let Some(v) = value {
            ui.add(
                egui::DragValue::new(v)
                    .range(range)
                    .speed(0.01)
                    .max_decimals(3)
                    .suffix(suffix),
            );
        } else {
            ui.weak("off");
        }
        r
    })
    .inner
}

/// The network choice: `auto` with its tolerance, or the counts n_r × n_s. Switching `auto` off
/// keeps the network it chose (`chosen`).
fn network_ui(ui: &mut egui::Ui, d: &mut crate::project::DecalSpec, chosen: Option<&str>) {
    let mut auto = d.network.eq_ignore_ascii_case("auto");
    ui.horizontal(|ui| {
        if ui
            .checkbox(&mut auto, "auto")
            .on_hover_text(
                "Insert guiding curves until the max isometry error is within the tolerance",
            )
            .changed()
        {
            d.network = if auto {
                "auto".into()
            } else {
                chosen
                    .filter(|c| !c.eq_ignore_ascii_case("auto"))
                    .unwrap_or("8x8")
                    .into()
            };
        }
        if auto {
            let mut percent = d.tolerance.unwrap_or(DEFAULT_TOLERANCE) * 100.0;
            let r = ui
                .add(
                    egui::DragValue::new(&mut percent)
                        .range(0.001..=10.0)
                        .speed(0.005)
                        .max_decimals(3)
                        .suffix(" %"),
                )
                .on_hover_text("Tolerance: max isometry error, in % of the frame");
            if r.changed() {
                d.tolerance = Some(percent / 100.0);
            }
            return;
        }
        let (mut n_r, mut n_s) = d.network.split_once('x').map_or((8, 8), |(a, b)| {
            (a.parse().unwrap_or(8), b.parse().unwrap_or(8))
        });
        let a = ui
            .add(egui::DragValue::new(&mut n_r).range(2..=256))
            .on_hover_text("Vertical lines (constant r)");
        ui.label("×");
        let b = ui
            .add(egui::DragValue::new(&mut n_s).range(2..=256))
            .on_hover_text("Horizontal lines (constant s)");
        if a.changed() || b.changed() {
            d.network = format!("{n_r}x{n_s}");
        }
    });
}

fn rebase_paths(project: &mut Project, from: &Path, to: &Path) {
    let new_base = to.parent().map(Path::to_owned).unwrap_or_default();
    let fix = |p: &str| project::relative_path(&Project::resolve(from, p), &new_base);
    project.model = fix(&project.model);
    for d in &mut project.decals {
        d.image = fix(&d.image);
    }
}

impl eframe::App for IsodecalApp {
    fn ui(&mut self, ui: &mut egui::Ui, _frame: &mut eframe::Frame) {
        let ctx = ui.ctx().clone();
        self.selected = self
            .selected
            .min(self.project.decals.len().saturating_sub(1));
        self.receive(&ctx);
        self.receive_export();
        self.shortcuts(&ctx);
        self.dropped_files(&ctx);
        if ctx.input(|i| i.viewport().close_requested()) && self.unsaved() && !self.close_confirmed
        {
            ctx.send_viewport_cmd(egui::ViewportCommand::CancelClose);
            self.pending = Some(Pending::Close);
        }
        egui::Panel::top("menu").show(ui, |ui| self.menu_ui(ui));
        egui::Panel::bottom("status").show(ui, |ui| {
            ui.horizontal(|ui| {
                if self.busy() {
                    ui.add(egui::Spinner::new());
                    ui.label("baking…");
                }
                if let Some((dir, _)) = &self.exporting {
                    ui.add(egui::Spinner::new());
                    ui.label(format!("exporting into {}…", dir.display()));
                }
                ui.label(&self.status);
            });
        });
        egui::Panel::left("properties")
            .resizable(true)
            .default_size(330.0)
            .size_range(260.0..=480.0)
            .show(ui, |ui| self.properties_ui(ui));
        egui::Panel::right("parameter space")
            .resizable(true)
            .default_size(520.0)
            .size_range(240.0..=620.0)
            .show(ui, |ui| match &self.uv {
                Some(uv) => {
                    ui.label(format!(
                        "Material '{}' ({}×{})",
                        uv.name, uv.size[0], uv.size[1]
                    ));
                    uv.ui(
                        ui,
                        &mut self.uv_rects,
                        self.show_curves,
                        self.show_layout_before,
                    );
                    if self.show_heat {
                        heat_legend(ui, HEAT_TOP_PX);
                    }
                }
                None => {
                    ui.label("No texture under the decal yet");
                }
            });
        egui::CentralPanel::default().show(ui, |ui| self.viewport_ui(ui));
        if let Some(e) = self.error.clone() {
            let mut open = true;
            egui::Window::new("Problem")
                .collapsible(false)
                .open(&mut open)
                .show(&ctx, |ui| {
                    ui.label(e);
                });
            if !open {
                self.error = None;
            }
        }
        self.path_field_ui(&ctx);
        self.confirm_ui(&ctx);
        // One undo step per finished interaction; a bake whenever the document changed.
        if !ctx.input(|i| i.pointer.any_down()) {
            self.history.commit(&self.project);
        }
        // One preview per change while the user is still at it, the full detail when they stop.
        let interacting = ctx.input(|i| i.pointer.any_down() || !i.keys_down.is_empty());
        self.bake_if_changed(interacting);
        ctx.send_viewport_cmd(egui::ViewportCommand::Title(self.title()));
    }
}
