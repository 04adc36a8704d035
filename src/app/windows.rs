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
    if let Some(offer) = &state.recovery_offer {
        let name = state.doc.name();
        let ago = std::time::SystemTime::now()
            .duration_since(std::time::SystemTime::UNIX_EPOCH)
            .map_or(0, |d| d.as_secs())
            .saturating_sub(offer.written_at);
        egui::Modal::new(egui::Id::unique("recover")).show(ctx, |ui| {
            ui.heading("Recover unsaved changes?");
            ui.label(format!(
                "{name} had changes that were not saved when isodecal last stopped (kept {} ago).",
                age(ago)
            ));
            ui.horizontal(|ui| {
                if ui.button("Recover").clicked() {
                    commands.push(AppCommand::Recover(true));
                }
                if ui.button("Discard them").clicked() {
                    commands.push(AppCommand::Recover(false));
                }
            });
        });
    }
    commands.extend(dialogs.ui(ctx));
    commands
}

/// A duration in seconds as people say it.
fn age(secs: u64) -> String {
    match secs {
        0..=119 => format!("{secs} s"),
        120..=7199 => format!("{} min", secs / 60),
        _ => format!("{} h", secs / 3600),
    }
}
