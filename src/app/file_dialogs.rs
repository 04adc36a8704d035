//! Choosing files: native dialogs through the desktop portal; where none answers (a bare X
//! server), a path field in a window. Dropped files go the same way.

use std::path::{Path, PathBuf};

use eframe::egui::{self, Key};

use super::channel_fields::field_at;
use super::commands::AppCommand;
use super::path_kind::{ImageField, PathKind};

/// The path field shown where no native dialog answers: its kind, text, the folder it started
/// in and the files there it lists.
struct PathField {
    kind: PathKind,
    text: String,
    folder: PathBuf,
    listed: Vec<PathBuf>,
}

/// The path field shown where no native dialog answers.
#[derive(Default)]
pub struct FileDialogs {
    field: Option<PathField>,
}

impl PathKind {
    /// The file extensions a path of this kind takes (none: a folder, or any name to save to).
    fn extensions(self) -> &'static [&'static str] {
        match self {
            PathKind::OpenProject => &["ron"],
            PathKind::Model => &["glb", "gltf"],
            PathKind::DecalImage(_) => &["png", "jpg", "jpeg", "svg"],
            PathKind::SaveProjectAs | PathKind::ExportFolder | PathKind::ExportGlb => &[],
        }
    }

    /// Why `path` cannot be used for this kind, if it cannot.
    fn problem(self, path: &Path) -> Option<String> {
        if path.as_os_str().is_empty() {
            return Some("type a path".into());
        }
        let meta = std::fs::metadata(path);
        match self {
            PathKind::ExportFolder | PathKind::ExportGlb => match meta {
                Ok(m) if !m.is_dir() => Some("this is a file, not a folder".into()),
                _ => None,
            },
            PathKind::SaveProjectAs => match meta {
                Ok(m) if m.is_dir() => Some("this is a folder: add a file name".into()),
                _ => None,
            },
            _ => match meta {
                Err(_) => Some("no such file".into()),
                Ok(m) if m.is_dir() => Some("this is a folder: choose a file in it".into()),
                Ok(_) => None,
            },
        }
    }
}

/// The files of `kind` near `folder`: in it, in its subfolders and in the folders beside it
/// (a project in `projects/` finds the images in `../assets/`), by path, at most 200.
fn files_in(folder: &Path, kind: PathKind) -> Vec<PathBuf> {
    let exts = kind.extensions();
    if exts.is_empty() {
        return Vec::new();
    }
    let entries = |dir: &Path| -> Vec<PathBuf> {
        std::fs::read_dir(dir)
            .into_iter()
            .flatten()
            .flatten()
            .map(|e| e.path())
            .collect()
    };
    let mut folders = vec![folder.to_owned()];
    folders.extend(entries(folder).into_iter().filter(|p| p.is_dir()));
    if let Some(parent) = folder.parent().filter(|p| !p.as_os_str().is_empty()) {
        folders.extend(
            entries(parent)
                .into_iter()
                .filter(|p| p.is_dir() && p != folder),
        );
    }
    let mut out: Vec<PathBuf> = folders
        .iter()
        .flat_map(|d| entries(d))
        .filter(|p| {
            p.extension()
                .map(|e| e.to_string_lossy().to_lowercase())
                .is_some_and(|e| exts.contains(&e.as_str()))
        })
        .collect();
    out.sort();
    out.dedup();
    out.truncate(200);
    out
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
                .add_filter("image", &["png", "jpg", "jpeg", "svg"])
                .pick_file(),
        };
        match picked {
            Some(p) => Some(AppCommand::UsePath(kind, p)),
            None => {
                let folder = &std::path::absolute(folder).unwrap_or_else(|_| folder.to_owned());
                let mut text = folder.display().to_string();
                if !text.is_empty() && !text.ends_with('/') {
                    text.push('/');
                }
                self.field = Some(PathField {
                    kind,
                    text,
                    folder: folder.to_owned(),
                    listed: files_in(folder, kind),
                });
                None
            }
        }
    }

    /// The path field's window, while open; the path once the user gives a usable one.
    pub fn ui(&mut self, ctx: &egui::Context) -> Option<AppCommand> {
        let mut field = self.field.take()?;
        let mut open = true;
        let mut chosen = None;
        egui::Window::new(field.kind.title())
            .collapsible(false)
            .open(&mut open)
            .show(ctx, |ui| {
                ui.weak(
                    "No file dialog answered (the desktop portal, xdg-desktop-portal, is not running): type or pick a path.",
                );
                let r = ui.add(egui::TextEdit::singleline(&mut field.text).desired_width(420.0));
                let path = PathBuf::from(field.text.trim());
                let problem = field.kind.problem(&path);
                if let Some(p) = &problem
                    && !field.text.trim().is_empty()
                {
                    ui.colored_label(ui.visuals().error_fg_color, p);
                }
                if !field.listed.is_empty() {
                    ui.label(format!("Near {}:", field.folder.display()));
                    egui::ScrollArea::vertical().max_height(180.0).show(ui, |ui| {
                        for p in &field.listed {
                            let shown = p.strip_prefix(&field.folder).unwrap_or(p);
                            let label = shown.display().to_string();
                            if ui.selectable_label(path == *p, label).clicked() {
                                field.text = p.display().to_string();
                            }
                        }
                    });
                }
                let ok = ui
                    .add_enabled(problem.is_none(), egui::Button::new("OK"))
                    .clicked();
                let enter = r.lost_focus() && ui.input(|i| i.key_pressed(Key::Enter));
                if ok || (enter && problem.is_none()) {
                    chosen = Some(path);
                }
            });
        match chosen {
            Some(p) => return Some(AppCommand::UsePath(field.kind, p)),
            None if open => self.field = Some(field),
            None => {}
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
                "{}: not a project (.ron), model (.glb, .gltf) or image (.png, .jpg, .svg)",
                path.display()
            )),
        })
        .collect()
}
