//! The menu bar and the keyboard shortcuts, as commands (or, for File entries that need a
//! path, the kind of path to ask for).

use eframe::egui::{self, Key, Modifiers};

use super::commands::{AppCommand, MenuChoice};
use super::editor_state::EditorState;
use super::path_kind::{ImageField, PathKind};
use super::placement::nudged;
use super::view_settings::{Overlay, Panel};

/// The menu bar; what the user chose.
pub fn menu_ui(ui: &mut egui::Ui, state: &EditorState) -> Vec<MenuChoice> {
    let mut out = Vec::new();
    let mut command = |c| out.push(MenuChoice::Command(Box::new(c)));
    let mut asks = Vec::new();
    egui::MenuBar::new().ui(ui, |ui| {
        ui.menu_button("File", |ui| {
            for kind in [
                PathKind::OpenProject,
                PathKind::Model,
                PathKind::DecalImage(ImageField::Image),
            ] {
                if ui.button(format!("{}…", kind.title())).clicked() {
                    asks.push(kind);
                }
            }
            ui.menu_button("Recent projects", |ui| {
                if state.recent.paths.is_empty() {
                    ui.label("None yet");
                }
                for p in &state.recent.paths {
                    if ui.button(p.to_string_lossy()).clicked() {
                        command(AppCommand::OpenAsking(p.clone()));
                    }
                }
            });
            if ui.button("Save").clicked() {
                command(AppCommand::Save);
            }
            for kind in [
                PathKind::SaveProjectAs,
                PathKind::ExportFolder,
                PathKind::ExportGlb,
            ] {
                if ui.button(format!("{}…", kind.title())).clicked() {
                    asks.push(kind);
                }
            }
        });
        ui.menu_button("Edit", |ui| edit_menu_ui(ui, state, &mut command));
        ui.menu_button("View", |ui| view_menu_ui(ui, state, &mut command));
    });
    out.extend(asks.into_iter().map(MenuChoice::Ask));
    out
}

/// Undo and Redo with the steps they take back, and the history: a click on an earlier step
/// undoes down to it.
fn edit_menu_ui(ui: &mut egui::Ui, state: &EditorState, command: &mut impl FnMut(AppCommand)) {
    let undo = state.doc.undo_names();
    let redo = state.doc.redo_names();
    let undo_button = egui::Button::new("Undo");
    let r = ui.add_enabled(state.doc.can_undo(), undo_button);
    if r.clicked() {
        command(AppCommand::Undo);
    }
    let redo_button = egui::Button::new("Redo");
    if ui.add_enabled(state.doc.can_redo(), redo_button).clicked() {
        command(AppCommand::Redo);
    }
    if undo.is_empty() && redo.is_empty() {
        return;
    }
    ui.separator();
    ui.weak("History (a click goes back or forward to a step)");
    for (k, name) in redo.iter().enumerate().take(6).rev() {
        if ui
            .button(egui::RichText::new(format!("  {name}")).weak())
            .clicked()
        {
            for _ in 0..=k {
                command(AppCommand::Redo);
            }
        }
    }
    for (k, name) in undo.iter().enumerate().take(12) {
        if ui.button(format!("  {name}")).clicked() {
            for _ in 0..=k {
                command(AppCommand::Undo);
            }
        }
    }
}

fn view_menu_ui(ui: &mut egui::Ui, state: &EditorState, command: &mut impl FnMut(AppCommand)) {
    for (overlay, label) in [
        (Overlay::Curves, "Guiding curves"),
        (Overlay::Tube, "Swept tube"),
        (Overlay::Heat, "Error heat map"),
        (Overlay::Limits, "Decal limits on the model"),
    ] {
        let mut on = state.view.shows(overlay);
        if ui.checkbox(&mut on, label).changed() {
            command(AppCommand::Show(overlay, on));
        }
    }
    ui.label("Light (moves with the view)");
    let [mut azimuth, mut elevation] = state.view.light;
    let a = ui.add(egui::Slider::new(&mut azimuth, -90.0..=90.0).text("° to the left"));
    let e = ui.add(egui::Slider::new(&mut elevation, -60.0..=85.0).text("° above"));
    if a.changed() || e.changed() {
        command(AppCommand::Light(azimuth, elevation));
    }
    let mut ortho = state.view.camera.orthographic;
    if ui.checkbox(&mut ortho, "Orthographic").changed() {
        command(AppCommand::Orthographic(ortho));
    }
    for (panel, open, label) in [
        (
            Panel::Properties,
            state.view.properties_open,
            "Properties panel",
        ),
        (
            Panel::ParameterSpace,
            state.view.parameter_space_open,
            "Parameter-space panel",
        ),
    ] {
        let mut on = open;
        if ui.checkbox(&mut on, label).changed() {
            command(AppCommand::ShowPanel(panel, on));
        }
    }
    ui.separator();
    if ui
        .add(egui::Button::new("Frame model").shortcut_text("F / Home"))
        .clicked()
    {
        command(AppCommand::FrameModel);
    }
    if ui
        .add(egui::Button::new("Frame decal").shortcut_text("."))
        .clicked()
    {
        command(AppCommand::FrameDecal);
    }
    if ui.button("Look along V").clicked() {
        command(AppCommand::LookAlongV);
    }
}

/// The keyboard shortcuts: undo, redo, save; with no text field focused, the arrow keys nudge
/// the frame and F frames the model.
pub fn shortcuts(ctx: &egui::Context, state: &EditorState) -> Vec<AppCommand> {
    let mut commands = Vec::new();
    let (undo, redo, save) = ctx.input_mut(|i| {
        let redo = i.consume_key(Modifiers::COMMAND | Modifiers::SHIFT, Key::Z)
            || i.consume_key(Modifiers::COMMAND, Key::Y);
        let undo = i.consume_key(Modifiers::COMMAND, Key::Z);
        let save = i.consume_key(Modifiers::COMMAND, Key::S);
        (undo, redo, save)
    });
    if redo {
        commands.push(AppCommand::Redo);
    } else if undo {
        commands.push(AppCommand::Undo);
    }
    if save {
        commands.push(AppCommand::Save);
    }
    if ctx.egui_wants_keyboard_input() {
        return commands;
    }
    let (dx, dy, frame_model, frame_decal) = ctx.input(|i| {
        let x =
            f64::from(i.key_pressed(Key::ArrowRight)) - f64::from(i.key_pressed(Key::ArrowLeft));
        let y = f64::from(i.key_pressed(Key::ArrowUp)) - f64::from(i.key_pressed(Key::ArrowDown));
        let plain = i.modifiers.is_none();
        // Home and F frame everything, the period (Blender's numpad period) the decal.
        let all = plain && (i.key_pressed(Key::F) || i.key_pressed(Key::Home));
        (x, y, all, plain && i.key_pressed(Key::Period))
    });
    if frame_model {
        commands.push(AppCommand::FrameModel);
    }
    if frame_decal {
        commands.push(AppCommand::FrameDecal);
    }
    if (dx != 0.0 || dy != 0.0)
        && let (Some(f), Some(d)) = (state.doc.frame(), state.doc.decal())
    {
        commands.push(AppCommand::EditDecal {
            index: state.doc.selected,
            decal: Box::new(nudged(d, &f, dx, dy)),
        });
    }
    commands
}
