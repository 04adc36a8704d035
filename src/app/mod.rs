//! The editor (egui/eframe with the wgpu renderer), over the bake layer.
//!
//! Parts that own their state: the [`document`] (project, path, history, selection), the
//! [`shown_bake`] (requests with generation ids, the model shown whatever the bake says, the
//! newest bake), the [`view_settings`] (camera, overlays, panels), the [`export_job`], the
//! [`recent_files`]; together the [`editor_state`]. The panels ([`properties_panel`],
//! [`viewport_panel`], the parameter-space views of [`uv_view`]), the [`menus`] and
//! [`file_dialogs`] read it and emit [`AppCommand`]s, carried out in one place
//! ([`commands`]). [`gpu_views`] turns the state into what the renderer draws.

pub mod channel_fields;
pub mod commands;
mod decal_list;
pub mod document;
pub mod editor_state;
pub mod export_job;
pub mod file_dialogs;
mod frame_fields;
mod frame_handles;
mod gpu_views;
mod history;
mod isodecal_app;
pub mod menus;
mod mirror_fields;
pub mod path_kind;
pub mod placement;
mod properties_panel;
mod quality;
mod receiver_fields;
pub mod recent_files;
pub mod recovery;
pub mod shown_bake;
mod source_fields;
mod step_names;
mod uv_view;
pub mod view_settings;
mod viewport_panel;
mod windows;
mod worker;

pub use commands::{Answer, AppCommand, NewModelChoice};
pub use decal_list::ListAction;
pub use frame_handles::FrameHandle;
pub use isodecal_app::IsodecalApp;
pub use shown_bake::PREVIEW_SIDE;

/// Opens the editor window on a project.
///
/// # Errors
/// When no window or renderer can be created.
pub fn run(project: std::path::PathBuf) -> Result<(), String> {
    let options = eframe::NativeOptions {
        viewport: eframe::egui::ViewportBuilder::default()
            .with_inner_size([1280.0, 800.0])
            .with_title("isodecal"),
        renderer: eframe::Renderer::Wgpu,
        ..Default::default()
    };
    eframe::run_native(
        "isodecal",
        options,
        Box::new(move |cc| Ok(Box::new(IsodecalApp::new(cc, project)))),
    )
    .map_err(|e| format!("cannot open the editor window: {e}"))
}
