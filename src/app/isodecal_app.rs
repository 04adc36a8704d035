//! The editor: a 3D viewport in the middle, the decal's properties on the left, parameter
//! space and the pre-warped texture on the right. The parts own their state; the UI emits
//! [`AppCommand`]s that [`EditorState::apply`] carries out; `logic` takes in the background
//! bake and asks for the next one.

use std::path::{Path, PathBuf};
use std::sync::Arc;

use eframe::egui;

use super::commands::AppCommand;
use super::commands::MenuChoice;
use super::decal_list::ListAction;
use super::editor_state::EditorState;
use super::file_dialogs::{self, FileDialogs};
use super::frame_handles::FrameHandle;
use super::gpu_views::GpuViews;
use super::menus;
use super::properties_panel::properties_ui;
use super::recovery::Recovery;
use super::uv_view::UvPanel;
use super::view_settings::{Overlay, Panel};
use super::viewport_panel::ViewportPanel;
use super::windows;
use crate::bake::ProjectBake;
use crate::engine::network::NetworkSpec;
use crate::engine::pipeline::Detail;
use crate::engine::scene::Texture;
use crate::project::Project;
use crate::render::egui_callback::ViewportResources;

/// The editor.
pub struct IsodecalApp {
    state: EditorState,
    gpu: Option<GpuViews>,
    viewport: ViewportPanel,
    uv: UvPanel,
    dialogs: FileDialogs,
    ctx: egui::Context,
    /// The window title last sent: a viewport command asks egui for another pass, so sending
    /// it every pass repainted an idle editor without end (a whole core).
    shown_title: String,
}

impl IsodecalApp {
    /// The editor on a project file.
    pub fn new(cc: &eframe::CreationContext<'_>, project_path: PathBuf) -> Self {
        Self::with_recovery(cc, project_path, Recovery::in_state_folder())
    }

    /// As [`IsodecalApp::new`], with unsaved changes kept (and offered back) by `recovery`.
    pub fn with_recovery(
        cc: &eframe::CreationContext<'_>,
        project_path: PathBuf,
        recovery: Recovery,
    ) -> Self {
        let gpu = cc.wgpu_render_state.as_ref().map(|state| {
            ViewportResources::install(state);
            GpuViews::default()
        });
        let ctx = cc.egui_ctx.clone();
        Self {
            state: EditorState::with_recovery(
                &project_path,
                Arc::new(move || ctx.request_repaint()),
                recovery,
            ),
            gpu,
            viewport: ViewportPanel::default(),
            uv: UvPanel::default(),
            dialogs: FileDialogs::default(),
            ctx: cc.egui_ctx.clone(),
            shown_title: String::new(),
        }
    }

    /// The project.
    pub fn project(&self) -> &Project {
        &self.state.doc.project
    }

    /// The project, to change (as a field of the properties would; undone as one step).
    pub fn project_mut(&mut self) -> &mut Project {
        &mut self.state.doc.project
    }

    /// Where the project lives.
    pub fn project_path(&self) -> &Path {
        &self.state.doc.path
    }

    /// The selected decal.
    pub fn selected(&self) -> usize {
        self.state.doc.selected
    }

    /// The newest bake received.
    pub fn baked(&self) -> Option<&Arc<ProjectBake>> {
        self.state.shown.bake.as_ref()
    }

    /// The problem shown.
    pub fn error(&self) -> Option<String> {
        self.state.messages.error.clone()
    }

    /// Whether a bake is under way, or the document changed since the last one was asked for.
    pub fn busy(&self) -> bool {
        self.state.shown.busy() || !self.state.shown.requested_for(&self.state.doc.project)
    }

    /// Whether the 3D view has a model to draw (whatever the bake said).
    pub fn shows_model(&self) -> bool {
        self.gpu.as_ref().is_some_and(|g| g.scene.is_some())
    }

    /// The detail of the bake on screen (a preview while the user drags).
    pub fn shown_detail(&self) -> Detail {
        self.state.shown.detail
    }

    /// The texture sent to the 3D view for a material (the bake's, or the heat map).
    pub fn shown_texture(&self, material: usize) -> Option<Arc<Texture>> {
        self.gpu.as_ref()?.shown_texture(material)
    }

    /// Where a handle of the frame shows in the window, in points (as last drawn).
    pub fn handle_position(&self, handle: FrameHandle) -> Option<egui::Pos2> {
        self.viewport.handle_position(&self.state, handle)
    }

    /// Where a world point shows in the 3D view, in points (as last drawn).
    pub fn screen_position(&self, world: glam::DVec3) -> Option<egui::Pos2> {
        self.viewport.screen_position(&self.state, world)
    }

    /// Puts the 3D view's camera where `camera` says.
    pub fn set_camera(&mut self, camera: crate::project::OrbitCamera) {
        self.state.view.camera = camera;
    }

    /// Whether the document has unsaved changes.
    pub fn unsaved(&self) -> bool {
        self.state.doc.unsaved()
    }

    /// The window title: the project's name and an unsaved marker.
    pub fn title(&self) -> String {
        self.state.title()
    }

    /// Carries out a command, as the UI does.
    pub fn apply(&mut self, command: AppCommand) {
        self.state.apply(command);
    }

    /// Sets the selected decal's network to `n_r × n_s` (what the network fields do).
    pub fn set_network(&mut self, n_r: usize, n_s: usize) {
        if let Some(mut decal) = self.state.doc.decal().cloned() {
            decal.network = NetworkSpec::Uniform { n_r, n_s };
            let index = self.state.doc.selected;
            self.apply(AppCommand::EditDecal {
                index,
                decal: Box::new(decal),
            });
        }
    }

    /// Undo one step.
    pub fn undo(&mut self) {
        self.apply(AppCommand::Undo);
    }

    /// Applies a decal-list action (add, duplicate, delete, reorder, hide, select).
    pub fn decal_action(&mut self, action: ListAction) {
        self.apply(AppCommand::List(action));
    }

    /// Shows or hides the isometry error heat map over parameter space and the model.
    pub fn set_heat_map(&mut self, on: bool) {
        self.apply(AppCommand::Show(Overlay::Heat, on));
        self.refresh_views();
    }

    /// Shows or hides the tint of the selected decal's limits on the model.
    pub fn set_limits_shown(&mut self, on: bool) {
        self.apply(AppCommand::Show(Overlay::Limits, on));
        self.refresh_views();
    }

    /// Saves the project to `path` atomically; on failure the previous file is untouched.
    ///
    /// # Errors
    /// The save error, worded for the user.
    pub fn save_to(&mut self, path: &Path) -> Result<(), String> {
        self.state.save_to(path)
    }

    /// Opens a project; on failure the current one stays.
    ///
    /// # Errors
    /// The load error, worded for the user.
    pub fn open(&mut self, path: &Path) -> Result<(), String> {
        self.state.open(path)
    }

    /// Opens a project, asking first when the current one has unsaved changes.
    pub fn open_asking(&mut self, path: PathBuf) {
        self.apply(AppCommand::OpenAsking(path));
    }

    /// Exports into `dir` now, with the same code and output as `isodecal export`.
    ///
    /// # Errors
    /// The export's error, worded for the user.
    pub fn export_to(&mut self, dir: &Path, glb: bool) -> Result<(), String> {
        let doc = &self.state.doc;
        let n = super::export_job::export_now(&doc.project, &doc.path, dir, glb)?;
        self.state.messages.status = format!("exported {n} files into {}", dir.display());
        Ok(())
    }

    /// Makes the views again from the state: the textures on the GPU, the lines, the
    /// parameter-space views.
    fn refresh_views(&mut self) {
        if let Some(gpu) = &mut self.gpu {
            gpu.show_bake(&self.state);
            gpu.update_lines(&self.state);
        }
        self.uv.refresh(&self.ctx, &self.state);
        self.state.views_stale = false;
    }

    /// Takes in the worker's replies and remakes what they change.
    fn take_in(&mut self) {
        let got = self.state.receive();
        if got.model
            && let (Some(gpu), Some(model)) = (&mut self.gpu, &self.state.shown.model)
        {
            gpu.show_model(model);
        }
        if got.model || got.bake || self.state.views_stale {
            self.refresh_views();
        }
    }

    fn apply_all(&mut self, commands: Vec<AppCommand>) {
        let selected = self.state.doc.selected;
        for c in commands {
            self.state.apply(c);
        }
        if self.state.doc.selected != selected {
            // Another decal: its views start over.
            self.uv.start_over();
        }
    }
}

impl eframe::App for IsodecalApp {
    fn logic(&mut self, ctx: &egui::Context, _frame: &mut eframe::Frame) {
        self.take_in();
        let mut commands = menus::shortcuts(ctx, &self.state);
        for dropped in file_dialogs::dropped_files(ctx) {
            match dropped {
                Ok(c) => commands.push(c),
                Err(e) => self.state.messages.fail(e),
            }
        }
        let closing = ctx.input(|i| i.viewport().close_requested());
        if closing && !self.state.close_now {
            ctx.send_viewport_cmd(egui::ViewportCommand::CancelClose);
            commands.push(AppCommand::CloseRequested);
        }
        self.apply_all(commands);
        if self.state.close_now && !closing {
            ctx.send_viewport_cmd(egui::ViewportCommand::Close);
        }
        // One undo step per finished interaction; a preview per change while the user is at it.
        let (down, interacting) = ctx.input(|i| {
            let down = i.pointer.any_down();
            (down, down || !i.keys_down.is_empty())
        });
        let requested = self.state.after_frame(down, interacting);
        if let Some(gpu) = &mut self.gpu
            && (requested || self.state.views_stale)
        {
            // The frame follows the edit at once; its bake follows when it is done.
            gpu.update_lines(&self.state);
        }
    }

    fn ui(&mut self, ui: &mut egui::Ui, _frame: &mut eframe::Frame) {
        let ctx = ui.ctx().clone();
        let mut commands = Vec::new();
        let folder = self
            .state
            .doc
            .path
            .parent()
            .map(Path::to_owned)
            .unwrap_or_default();
        egui::Panel::top("menu").show(ui, |ui| {
            for choice in menus::menu_ui(ui, &self.state) {
                match choice {
                    MenuChoice::Command(c) => commands.push(*c),
                    MenuChoice::Ask(kind) => commands.extend(self.dialogs.ask(kind, &folder)),
                }
            }
        });
        egui::Panel::bottom("status").show(ui, |ui| windows::status_ui(ui, &self.state));
        let mut open = self.state.view.properties_open;
        egui::Panel::left("properties")
            .resizable(true)
            .default_size(330.0)
            .size_range(240.0..=560.0)
            .show_collapsible(ui, &mut open, |ui| {
                for choice in properties_ui(ui, &self.state) {
                    match choice {
                        MenuChoice::Command(c) => commands.push(*c),
                        MenuChoice::Ask(kind) => commands.extend(self.dialogs.ask(kind, &folder)),
                    }
                }
            });
        if open != self.state.view.properties_open {
            commands.push(AppCommand::ShowPanel(Panel::Properties, open));
        }
        let mut open = self.state.view.parameter_space_open;
        egui::Panel::right("parameter space")
            .resizable(true)
            .default_size(400.0)
            .size_range(220.0..=900.0)
            .show_collapsible(ui, &mut open, |ui| self.uv.ui(ui, &self.state));
        if open != self.state.view.parameter_space_open {
            commands.push(AppCommand::ShowPanel(Panel::ParameterSpace, open));
        }
        egui::CentralPanel::default().show(ui, |ui| {
            commands.extend(self.viewport.ui(ui, &mut self.state, self.gpu.as_ref()));
        });
        commands.extend(windows::windows_ui(&ctx, &self.state, &mut self.dialogs));
        if !commands.is_empty() {
            // `logic` asks for the bake the edits need, on the next pass.
            ctx.request_repaint();
        }
        self.apply_all(commands);
        let title = self.state.title();
        if title != self.shown_title {
            ctx.send_viewport_cmd(egui::ViewportCommand::Title(title.clone()));
            self.shown_title = title;
        }
    }
}
