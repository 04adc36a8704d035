//! The status line and the windows over the editor: the problem shown, the question about
//! unsaved changes, the path field where no file dialog answers.

use eframe::egui;

use super::commands::{Answer, AppCommand};
use super::editor_state::EditorState;
use super::file_dialogs::FileDialogs;

/// The status line: bake and export under way, and the last status.
pub fn status_ui(ui: &mut egui::Ui, state: &EditorState) {
    ui.horizontal(|ui| {
        if state.shown.busy() {
            ui.add(egui::Spinner::new());
            ui.label("baking…");
        }
        if let Some(dir) = state.export.running() {
            ui.add(egui::Spinner::new());
            ui.label(format!("exporting into {}…", dir.display()));
        }
        ui.label(&state.messages.status);
    });
}

/// The problem window, the question about unsaved changes and the path field.
pub fn windows_ui(
    ctx: &egui::Context,
    state: &EditorState,
    dialogs: &mut FileDialogs,
) -> Vec<AppCommand> {
    let mut commands = Vec::new();
    if let Some(e) = &state.messages.error {
        let mut open = true;
        egui::Window::new("Problem")
            .collapsible(false)
            .open(&mut open)
            .show(ctx, |ui| ui.label(e));
        if !open {
            commands.push(AppCommand::DismissError);
        }
    }
    if state.pending.is_some() {
        let name = state.doc.name();
        egui::Modal::new(egui::Id::unique("confirm discard")).show(ctx, |ui| {
            ui.heading("Unsaved changes");
            ui.label(format!("{name} has unsaved changes."));
            ui.horizontal(|ui| {
                for (answer, label) in [
                    (Answer::Save, "Save"),
                    (Answer::Discard, "Discard"),
                    (Answer::Cancel, "Cancel"),
                ] {
                    if ui.button(label).clicked() {
                        commands.push(AppCommand::Answer(answer));
                    }
                }
            });
        });
    }
    commands.extend(dialogs.ui(ctx));
    commands
}
