//! What the UI asks for, as values: every panel, menu and shortcut emits [`AppCommand`]s and
//! [`EditorState::apply`] carries them out, in one place, testable without egui.

use std::path::{Path, PathBuf};

use super::decal_list::{self, ListAction};
use super::document::Document;
use super::editor_state::{EditorState, Pending};
use super::path_kind::PathKind;
use super::view_settings::{Overlay, Panel};
use crate::project::DecalSpec;

/// The user's answer to "discard unsaved changes?".
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Answer {
    /// Save, then go on.
    Save,
    /// Go on without saving.
    Discard,
    /// Stay.
    Cancel,
}

/// What a menu entry asks for.
pub enum MenuChoice {
    /// A command.
    Command(Box<AppCommand>),
    /// A path, through a dialog.
    Ask(PathKind),
}

/// One thing the user asked for.
#[derive(Clone, Debug, PartialEq)]
pub enum AppCommand {
    /// New parameters for decal `index` (a field, a handle, a placement); undone with the rest
    /// of its interaction.
    EditDecal {
        /// The decal.
        index: usize,
        /// Its new parameters.
        decal: Box<DecalSpec>,
    },
    /// Select, add, duplicate, delete, reorder or hide decals.
    List(ListAction),
    /// The materials given a unique layout.
    SetUniqueLayout(Vec<String>),
    /// A path the user chose for `kind` (a dialog, the path field or a dropped file).
    UsePath(PathKind, PathBuf),
    /// Open a project, asking first when there are unsaved changes.
    OpenAsking(PathBuf),
    /// Save the project where it is.
    Save,
    /// Undo one step.
    Undo,
    /// Redo one step.
    Redo,
    /// Show or hide an overlay.
    Show(Overlay, bool),
    /// Open or collapse a side panel.
    ShowPanel(Panel, bool),
    /// The camera orthographic or perspective.
    Orthographic(bool),
    /// The key light's place: degrees to the left of the view, degrees above it.
    Light(f64, f64),
    /// Width and height keep their ratio while edited.
    LockAspect(bool),
    /// What to do with the decals after another model was opened.
    DecalsOnNewModel(NewModelChoice),
    /// Clicks place the frame along the camera (else straight at the surface).
    PlaceAlongCamera(bool),
    /// An orthographic camera along the selected decal's V.
    LookAlongV,
    /// The camera framing the whole model.
    FrameModel,
    /// The camera framing the selected decal where it meets the surface.
    FrameDecal,
    /// As [`AppCommand::FrameDecal`], only when part of the frame lies outside the view.
    KeepDecalInView,
    /// The answer to the question about unsaved changes.
    Answer(Answer),
    /// The window is asked to close.
    CloseRequested,
    /// The problem shown was read.
    DismissError,
    /// Take back the unsaved changes of an earlier run (true), or let them go.
    Recover(bool),
}

/// The decals of a project whose model was replaced.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum NewModelChoice {
    /// Leave them where they are, at their sizes.
    Keep,
    /// Move and scale them with the model's bounding box (old onto new).
    Fit,
    /// Replace them by one decal placed on the new model.
    Remove,
}

impl EditorState {
    /// Carries out `command`.
    pub fn apply(&mut self, command: AppCommand) {
        match command {
            AppCommand::EditDecal { index, decal } => {
                if let Some(d) = self.doc.project.decals.get_mut(index) {
                    *d = *decal;
                }
            }
            AppCommand::List(action) => self.list(action),
            AppCommand::SetUniqueLayout(names) => self.doc.project.unique_layout = names,
            AppCommand::UsePath(kind, path) => self.use_path(kind, &path),
            AppCommand::OpenAsking(path) => self.open_asking(path),
            AppCommand::Save => {
                let path = self.doc.path.clone();
                self.save_as(&path);
            }
            AppCommand::Undo => self.doc.undo(),
            AppCommand::Redo => self.doc.redo(),
            AppCommand::Show(overlay, on) => {
                if self.view.set(overlay, on) {
                    self.views_stale = true;
                }
            }
            AppCommand::ShowPanel(panel, open) => self.view.set_panel(panel, open),
            AppCommand::Orthographic(on) => self.view.camera.orthographic = on,
            AppCommand::Light(azimuth, elevation) => self.view.light = [azimuth, elevation],
            AppCommand::LockAspect(on) => self.view.lock_aspect = on,
            AppCommand::DecalsOnNewModel(choice) => self.decals_on_new_model(choice),
            AppCommand::PlaceAlongCamera(on) => self.view.place_along_camera = on,
            AppCommand::LookAlongV => self.look_along_v(),
            AppCommand::FrameModel => self.frame_model(),
            AppCommand::FrameDecal => self.frame_decal(),
            AppCommand::KeepDecalInView => self.keep_decal_in_view(),
            AppCommand::Answer(answer) => self.answer(answer),
            AppCommand::CloseRequested => {
                if self.doc.unsaved() {
                    self.pending = Some(Pending::Close);
                } else {
                    self.close_now = true;
                }
            }
            AppCommand::DismissError => self.messages.error = None,
            AppCommand::Recover(take) => self.recover(take),
        }
    }

    fn recover(&mut self, take: bool) {
        let Some(offer) = self.recovery_offer.take() else {
            return;
        };
        if take {
            // Unsaved, and one undo step away from the file on disk.
            self.doc.project = offer.project;
            self.doc.clamp_selection();
            self.doc.commit();
            self.messages.status = format!("recovered the unsaved changes to {}", self.doc.name());
        } else {
            self.recovery.clear(&self.doc.path);
        }
    }

    fn list(&mut self, action: ListAction) {
        let before = self.doc.selected;
        self.doc.selected = decal_list::apply(&mut self.doc.project, before, action);
        if action == ListAction::Add && self.doc.selected != before {
            self.place_new_decal();
        }
        if self.doc.selected != before {
            self.views_stale = true;
        }
    }

    fn decals_on_new_model(&mut self, choice: NewModelChoice) {
        let Some((old_lo, old_hi)) = self.decals_question.take() else {
            return;
        };
        let Some(model) = self.shown.model.clone() else {
            return;
        };
        let (lo, hi) = model.prepared.scene.bounds();
        match choice {
            NewModelChoice::Keep => {}
            NewModelChoice::Fit => {
                let scale = (hi - lo).length() / (old_hi - old_lo).length().max(1e-12);
                let (old_mid, mid) = ((old_lo + old_hi) * 0.5, (lo + hi) * 0.5);
                for d in &mut self.doc.project.decals {
                    let c = glam::DVec3::from_array(d.center);
                    d.center = (mid + (c - old_mid) * scale).to_array();
                    d.size = d.size.map(|s| s * scale);
                    d.depth_range = d.depth_range.map(|r| r * scale);
                }
            }
            NewModelChoice::Remove => {
                let old = self.doc.project.decals.first().cloned().unwrap_or_default();
                let aspect = old.image.as_ref().and_then(|image| {
                    let path = crate::project::Project::resolve(&self.doc.path, image);
                    let (w, h) = image::image_dimensions(path).ok()?;
                    Some(f64::from(w) / f64::from(h.max(1)))
                });
                self.doc.project.decals = vec![decal_list::fresh_decal(&old, aspect)];
                self.doc.selected = 0;
                self.place_new_decal();
            }
        }
        self.views_stale = true;
    }

    /// A new decal sized to a quarter of the model (its aspect kept) and placed where the view's
    /// centre meets the surface, so it shows at once; left beside the old one where the view's
    /// centre misses the model.
    fn place_new_decal(&mut self) {
        let Some(model) = self.shown.model.clone() else {
            return;
        };
        let Some(d) = self.doc.project.decals.get_mut(self.doc.selected) else {
            return;
        };
        let (lo, hi) = model.prepared.scene.bounds();
        let side = 0.25 * (hi - lo).max_element();
        let aspect = d.size[1] / d.size[0].max(1e-12);
        let mut sized = d.clone();
        sized.size = [side, side * aspect];
        let camera = self.view.camera;
        let along = self.view.place_along_camera;
        let eye = camera.eye();
        if let Some(p) =
            super::placement::placed(&sized, &model.prepared, eye, camera.forward(), along)
        {
            *d = p;
        }
    }

    fn use_path(&mut self, kind: PathKind, path: &Path) {
        match kind {
            PathKind::OpenProject => self.open_asking(path.to_owned()),
            PathKind::SaveProjectAs => self.save_as(path),
            PathKind::ExportFolder | PathKind::ExportGlb => {
                let wake = self.wake.clone();
                let shown = self.shown.full_bake_of(&self.doc.project);
                self.export.start(
                    &self.doc.project,
                    &self.doc.path,
                    path,
                    kind == PathKind::ExportGlb,
                    shown,
                    move || wake(),
                );
            }
            PathKind::Model => {
                let new = self.doc.relative(path);
                if new != self.doc.project.model {
                    self.model_changed =
                        self.shown.model.as_ref().map(|m| m.prepared.scene.bounds());
                }
                self.doc.project.model = new;
            }
            PathKind::DecalImage(field) => {
                let image = self.doc.relative(path);
                if let Some(d) = self.doc.project.decals.get_mut(self.doc.selected) {
                    *field.slot(d) = Some(image);
                }
            }
        }
    }

    /// Saves to `path`; a failure is shown and the document stays as it was.
    fn save_as(&mut self, path: &Path) {
        if let Err(e) = self.save_to(path) {
            self.messages.fail(e);
        }
    }

    /// Saves the project, with the camera, to `path` atomically.
    ///
    /// # Errors
    /// The save error, worded for the user; the previous file is untouched.
    pub fn save_to(&mut self, path: &Path) -> Result<(), String> {
        let before = self.doc.path.clone();
        self.doc.save_to(path, self.view.camera)?;
        self.recovery.clear(&before);
        self.messages.status = format!("saved {}", path.display());
        self.recent.remember(path);
        Ok(())
    }

    /// Opens a project; on failure the current one stays.
    ///
    /// # Errors
    /// The load error, worded for the user.
    pub fn open(&mut self, path: &Path) -> Result<(), String> {
        self.doc = Document::open(path)?;
        self.recovery_offer = self.recovery.offer(&self.doc.path, &self.doc.project);
        match self.doc.project.camera {
            Some(c) => {
                self.view.camera = c;
                self.view.framed_model = Some(self.doc.project.model.clone());
            }
            None => self.view.framed_model = None,
        }
        self.views_stale = true;
        self.request_full_bake();
        self.recent.remember(path);
        Ok(())
    }

    fn open_asking(&mut self, path: PathBuf) {
        if self.doc.unsaved() {
            self.pending = Some(Pending::Open(path));
        } else if let Err(e) = self.open(&path) {
            self.messages.fail(e);
        }
    }

    fn answer(&mut self, answer: Answer) {
        let Some(pending) = self.pending.take() else {
            return;
        };
        match answer {
            Answer::Cancel => return,
            Answer::Save => {
                let path = self.doc.path.clone();
                if let Err(e) = self.save_to(&path) {
                    self.messages.fail(e);
                    return;
                }
            }
            Answer::Discard => self.recovery.clear(&self.doc.path),
        }
        match pending {
            Pending::Close => self.close_now = true,
            Pending::Open(path) => {
                if let Err(e) = self.open(&path) {
                    self.messages.fail(e);
                }
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::sync::Arc;

    fn state(dir: &Path) -> EditorState {
        let repo = Path::new(env!("CARGO_MANIFEST_DIR"));
        let text = std::fs::read_to_string(repo.join("projects/wineglass.ron")).expect("project");
        let text = text.replace("../assets/", &format!("{}/assets/", repo.display()));
        let path = dir.join("wineglass.ron");
        std::fs::write(&path, text).expect("write");
        // Recovery files off: the tests leave nothing in the user's state folder.
        EditorState::with_recovery(
            &path,
            Arc::new(|| {}),
            super::super::recovery::Recovery::new(None),
        )
    }

    #[test]
    fn edits_are_undone_in_one_step_per_interaction() {
        let dir = tempfile::tempdir().expect("temp dir");
        let mut s = state(dir.path());
        let before = s.doc.project.decals[0].clone();
        for k in 1..=3 {
            let mut d = s.doc.project.decals[0].clone();
            d.size[0] = before.size[0] + 0.1 * f64::from(k);
            s.apply(AppCommand::EditDecal {
                index: 0,
                decal: Box::new(d),
            });
            s.after_frame(true, true);
        }
        s.after_frame(false, false);
        assert!(s.doc.unsaved());
        s.apply(AppCommand::Undo);
        assert_eq!(s.doc.project.decals[0], before, "a drag is one step");
        s.apply(AppCommand::Redo);
        assert!((s.doc.project.decals[0].size[0] - before.size[0] - 0.3).abs() < 1e-12);
    }

    #[test]
    fn opening_with_unsaved_changes_waits_for_the_answer() {
        let dir = tempfile::tempdir().expect("temp dir");
        let mut s = state(dir.path());
        let other = dir.path().join("other.ron");
        std::fs::copy(&s.doc.path, &other).expect("copy");
        s.apply(AppCommand::List(ListAction::Add));
        s.apply(AppCommand::OpenAsking(other.clone()));
        assert_eq!(s.pending, Some(Pending::Open(other.clone())));
        s.apply(AppCommand::Answer(Answer::Cancel));
        assert_eq!((s.doc.project.decals.len(), s.pending.clone()), (2, None));
        s.apply(AppCommand::OpenAsking(other.clone()));
        s.apply(AppCommand::Answer(Answer::Discard));
        assert_eq!((s.doc.project.decals.len(), s.doc.path.clone()), (1, other));
    }

    #[test]
    fn a_failed_save_keeps_the_document_and_says_why() {
        let dir = tempfile::tempdir().expect("temp dir");
        let mut s = state(dir.path());
        s.apply(AppCommand::List(ListAction::Add));
        let path = s.doc.path.clone();
        let blocked = dir.path().join("a-folder");
        std::fs::create_dir(&blocked).expect("folder");
        s.apply(AppCommand::UsePath(PathKind::SaveProjectAs, blocked));
        assert!(s.messages.error.is_some());
        assert_eq!((s.doc.path.clone(), s.doc.unsaved()), (path, true));
        s.apply(AppCommand::CloseRequested);
        assert_eq!(
            (s.pending.clone(), s.close_now),
            (Some(Pending::Close), false)
        );
        s.apply(AppCommand::Answer(Answer::Discard));
        assert!(s.close_now);
    }

    #[test]
    fn overlays_and_selection_make_the_views_stale() {
        let dir = tempfile::tempdir().expect("temp dir");
        let mut s = state(dir.path());
        s.views_stale = false;
        s.apply(AppCommand::Show(Overlay::Heat, false));
        assert!(!s.views_stale, "no change, nothing to redo");
        s.apply(AppCommand::Show(Overlay::Heat, true));
        assert!(s.views_stale && s.view.heat);
        s.views_stale = false;
        s.apply(AppCommand::List(ListAction::Add));
        assert!(s.views_stale && s.doc.selected == 1);
    }
}
