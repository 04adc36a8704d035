//! The status line and the windows over the editor: the problem shown, the question about
//! unsaved changes, the path field where no file dialog answers.

use eframe::egui;

use super::commands::{Answer, AppCommand, NewModelChoice};
use super::editor_state::EditorState;
use super::file_dialogs::FileDialogs;

/// The status line: bake and export under way, and the last status.
pub fn status_ui(ui: &mut egui::Ui, state: &EditorState) {
    ui.horizontal(|ui| {
        if state.shown.busy() {
            ui.add(egui::Spinner::new());
            let progress = state.shown.progress();
            if progress.is_empty() {
                ui.label("baking…");
            } else {
                ui.label(format!("baking: {progress}…"));
            }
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
    if state.decals_question.is_some() {
        egui::Modal::new(egui::Id::unique("decals on a new model")).show(ctx, |ui| {
            ui.heading("Another model");
            ui.label(format!(
                "The project's {} decal(s) keep the places and sizes they had on the old model.",
                state.doc.project.decals.len()
            ));
            ui.horizontal(|ui| {
                for (choice, label, hint) in [
                    (
                        NewModelChoice::Fit,
                        "Fit to the new model",
                        "Move and scale them with the model's bounding box",
                    ),
                    (NewModelChoice::Keep, "Keep", "Leave them as they are"),
                    (
                        NewModelChoice::Remove,
                        "Remove",
                        "Start again with one decal on the new model",
                    ),
                ] {
                    if ui.button(label).on_hover_text(hint).clicked() {
                        commands.push(AppCommand::DecalsOnNewModel(choice));
                    }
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
