//! Choosing files: native dialogs through the desktop portal; where none answers (a bare X
//! server), a path field in a window. Dropped files go the same way.

use std::path::{Path, PathBuf};

use eframe::egui::{self, Key};

use super::channel_fields::{ImageField, field_at};
use super::commands::AppCommand;

/// Which file a dialog asks for.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum PathKind {
    /// A project to open.
    OpenProject,
    /// Where to save the project.
    SaveProjectAs,
    /// The model.
    Model,
    /// One of the selected decal's images.
    DecalImage(ImageField),
    /// A folder to export into.
    ExportFolder,
    /// A folder to export into, with `model.glb`.
    ExportGlb,
}

impl PathKind {
    /// The dialog's title, also the menu entry.
    pub fn title(self) -> &'static str {
        match self {
            PathKind::OpenProject => "Open project",
            PathKind::SaveProjectAs => "Save project as",
            PathKind::Model => "Open model",
            PathKind::DecalImage(field) => field.title(),
            PathKind::ExportFolder => "Export into folder",
            PathKind::ExportGlb => "Export model.glb into folder",
        }
    }

    /// The kind a dropped file is used as, by its extension.
    pub fn of_dropped(path: &Path) -> Option<Self> {
        let ext = path
            .extension()
            .map(|e| e.to_string_lossy().to_lowercase())
            .unwrap_or_default();
        match ext.as_str() {
            "ron" => Some(PathKind::OpenProject),
            "glb" | "gltf" => Some(PathKind::Model),
            "png" | "jpg" | "jpeg" => Some(PathKind::DecalImage(ImageField::Image)),
            _ => None,
        }
    }
}

/// The path field shown where no native dialog answers.
#[derive(Default)]
pub struct FileDialogs {
    field: Option<(PathKind, String)>,
}

impl FileDialogs {
    /// Asks for a path of `kind` with the native dialog, starting in `folder`; where none
    /// answers, the path field opens instead (and `None` comes back).
    pub fn ask(&mut self, kind: PathKind, folder: &Path) -> Option<AppCommand> {
        let dialog = rfd::FileDialog::new()
            .set_title(kind.title())
            .set_directory(folder);
        let picked = match kind {
            PathKind::ExportFolder | PathKind::ExportGlb => dialog.pick_folder(),
            PathKind::SaveProjectAs => dialog.add_filter("isodecal project", &["ron"]).save_file(),
            PathKind::OpenProject => dialog.add_filter("isodecal project", &["ron"]).pick_file(),
            PathKind::Model => dialog.add_filter("glTF", &["glb", "gltf"]).pick_file(),
            PathKind::DecalImage(_) => dialog
                .add_filter("image", &["png", "jpg", "jpeg"])
                .pick_file(),
        };
        match picked {
            Some(p) => Some(AppCommand::UsePath(kind, p)),
            None => {
                self.field = Some((kind, String::new()));
                None
            }
        }
    }

    /// The path field's window, while open; the path once the user gives one.
    pub fn ui(&mut self, ctx: &egui::Context) -> Option<AppCommand> {
        let (kind, mut text) = self.field.take()?;
        let mut open = true;
        let mut chosen = None;
        egui::Window::new(kind.title())
            .collapsible(false)
            .open(&mut open)
            .show(ctx, |ui| {
                ui.label("No file dialog is available here: type a path");
                let r = ui.add(egui::TextEdit::singleline(&mut text).desired_width(360.0));
                let ok = ui
                    .add_enabled(!text.trim().is_empty(), egui::Button::new("OK"))
                    .clicked();
                if ok || (r.lost_focus() && ui.input(|i| i.key_pressed(Key::Enter))) {
                    chosen = Some(PathBuf::from(text.trim()));
                }
            });
        match chosen {
            Some(p) if !p.as_os_str().is_empty() => return Some(AppCommand::UsePath(kind, p)),
            _ if open => self.field = Some((kind, text)),
            _ => {}
        }
        None
    }
}

/// The files dropped on the window this frame, as commands; an unknown kind is a problem to show.
pub fn dropped_files(ctx: &egui::Context) -> Vec<Result<AppCommand, String>> {
    let files: Vec<PathBuf> = ctx.input(|i| {
        i.raw
            .dropped_files
            .iter()
            .map(|f| f.path().to_owned())
            .filter(|p| !p.as_os_str().is_empty())
            .collect()
    });
    // An image dropped on one of the decal's channel fields goes there.
    let pointer = ctx.input(|i| i.pointer.latest_pos());
    let field = field_at(ctx, pointer);
    files
        .into_iter()
        .map(|path| match PathKind::of_dropped(&path) {
            Some(PathKind::OpenProject) => Ok(AppCommand::OpenAsking(path)),
            Some(PathKind::DecalImage(_)) => Ok(AppCommand::UsePath(
                PathKind::DecalImage(field.unwrap_or(ImageField::Image)),
                path,
            )),
            Some(kind) => Ok(AppCommand::UsePath(kind, path)),
            None => Err(format!(
                "{}: not a project (.ron), model (.glb, .gltf) or image (.png, .jpg)",
                path.display()
            )),
        })
        .collect()
}
