//! The editor (egui/eframe with the wgpu renderer), over the core library.

mod decal_list;
mod frame_handles;
mod history;
mod isodecal_app;
mod uv_view;
mod worker;

pub use decal_list::ListAction;
pub use frame_handles::FrameHandle;
pub use isodecal_app::{IsodecalApp, PREVIEW_SIDE};

/// Opens the editor window on a project.
///
/// # Errors
/// When no window or renderer can be created.
pub fn run(project: std::path::PathBuf) -> Result<(), String> {
    let options = eframe::NativeOptions {
        viewport: eframe::egui::ViewportBuilder::default()
            .with_inner_size([1480.0, 860.0])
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
