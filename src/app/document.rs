//! The document: the project, where it lives, its undo history and the selected decal. Open,
//! save (atomic, paths rebased), undo and redo; no UI.

use std::path::{Path, PathBuf};

use super::history::History;
use crate::engine::frame::Frame;
use crate::project::{self, DecalSpec, OrbitCamera, Project};

/// The project being edited.
pub struct Document {
    /// The project.
    pub project: Project,
    /// Where it lives (paths in it are relative to this file).
    pub path: PathBuf,
    /// The decal the properties, handles and parameter-space views are about.
    pub selected: usize,
    history: History,
}

impl Document {
    /// A document on `project` at `path`, which is on disk as it is when `saved`.
    pub fn new(project: Project, path: PathBuf, saved: bool) -> Self {
        Self {
            history: History::new(&project, saved),
            project,
            path,
            selected: 0,
        }
    }

    /// The project at `path`, or, when it cannot be loaded, the built-in default project at its
    /// own place (so its files are found) and the error to show.
    pub fn open_or_default(path: &Path) -> (Self, Option<String>) {
        match Self::open(path) {
            Ok(doc) => (doc, None),
            Err(e) => {
                let fallback = crate::assets_gen::default_project_path();
                let project = project::load(&fallback)
                    .unwrap_or_else(|_| crate::assets_gen::default_project());
                let message = format!("{e}\nShowing the built-in default project instead.");
                (Self::new(project, fallback, false), Some(message))
            }
        }
    }

    /// The project file at `path`.
    ///
    /// # Errors
    /// The load error, worded for the user.
    pub fn open(path: &Path) -> Result<Self, String> {
        let project = project::load(path).map_err(|e| e.to_string())?;
        Ok(Self::new(project, path.to_owned(), true))
    }

    /// Saves the project, with `camera`, to `path` atomically; its relative paths are rebased
    /// when it moves. On failure the previous file and the document are untouched.
    ///
    /// # Errors
    /// The save error, worded for the user.
    pub fn save_to(&mut self, path: &Path, camera: OrbitCamera) -> Result<(), String> {
        let mut project = self.project.clone();
        project.camera = Some(camera);
        if path != self.path {
            rebase_paths(&mut project, &self.path, path);
        }
        project::save(&project, path).map_err(|e| e.to_string())?;
        self.project = project;
        self.path = path.to_owned();
        self.history.commit(&self.project);
        self.history.mark_saved(&self.project);
        Ok(())
    }

    /// Whether the project differs from the file.
    pub fn unsaved(&self) -> bool {
        self.history.unsaved(&self.project)
    }

    /// Records the current state as one undo step if it changed (at the end of an interaction).
    pub fn commit(&mut self) {
        self.history.commit(&self.project);
    }

    /// Whether there is a step to undo.
    pub fn can_undo(&self) -> bool {
        self.history.can_undo(&self.project)
    }

    /// Whether there is a step to redo.
    pub fn can_redo(&self) -> bool {
        self.history.can_redo()
    }

    /// The steps to undo, named, the latest first.
    pub fn undo_names(&self) -> Vec<String> {
        self.history.undo_names(&self.project)
    }

    /// The steps to redo, named, the next first.
    pub fn redo_names(&self) -> Vec<String> {
        self.history.redo_names()
    }

    /// Undoes one step.
    pub fn undo(&mut self) {
        if let Some(p) = self.history.undo(&self.project) {
            self.project = p;
        }
        self.clamp_selection();
    }

    /// Redoes one step.
    pub fn redo(&mut self) {
        if let Some(p) = self.history.redo() {
            self.project = p;
        }
        self.clamp_selection();
    }

    /// Keeps the selection on a decal of the project.
    pub fn clamp_selection(&mut self) {
        self.selected = self
            .selected
            .min(self.project.decals.len().saturating_sub(1));
    }

    /// The selected decal.
    pub fn decal(&self) -> Option<&DecalSpec> {
        self.project.decals.get(self.selected)
    }

    /// The selected decal's frame, when its parameters make one.
    pub fn frame(&self) -> Option<Frame> {
        Frame::new(&self.decal()?.frame_spec()).ok()
    }

    /// The frames of the decals' mirrored twins, each with its decal's index (hidden decals
    /// have none shown).
    pub fn twin_frames(&self) -> Vec<(usize, Frame)> {
        self.project
            .decals
            .iter()
            .enumerate()
            .filter(|(_, d)| !d.hidden)
            .filter_map(|(k, d)| {
                let twin = project::twin(d).ok()??;
                Some((k, Frame::new(&twin.frame_spec()).ok()?))
            })
            .collect()
    }

    /// `path` as the project stores it: relative to the project's folder where possible.
    pub fn relative(&self, path: &Path) -> String {
        let base = self.path.parent().map(Path::to_owned).unwrap_or_default();
        project::relative_path(path, &base)
    }

    /// The project file's name, for the title and questions.
    pub fn name(&self) -> String {
        self.path
            .file_name()
            .map_or_else(|| "untitled".into(), |n| n.to_string_lossy().into_owned())
    }
}

/// Rewrites a project's relative paths for a new project location.
fn rebase_paths(project: &mut Project, from: &Path, to: &Path) {
    let new_base = to.parent().map(Path::to_owned).unwrap_or_default();
    let fix = |p: &str| project::relative_path(&Project::resolve(from, p), &new_base);
    project.model = fix(&project.model);
    for d in &mut project.decals {
        for path in [
            &mut d.image,
            &mut d.normal,
            &mut d.orm,
            &mut d.emissive,
            &mut d.mask,
        ] {
            if let Some(p) = path.as_mut() {
                *p = fix(p);
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn saving_elsewhere_keeps_the_paths_pointing_at_the_same_files() {
        let dir = tempfile::tempdir().expect("temp dir");
        let original = dir.path().join("a/p.ron");
        std::fs::create_dir_all(original.parent().expect("folder")).expect("folder");
        let mut project = crate::assets_gen::default_project();
        project.model = "m.glb".into();
        project.decals[0].image = Some("img/d.png".into());
        let mut doc = Document::new(project, original.clone(), false);
        let moved = dir.path().join("b/c/p.ron");
        std::fs::create_dir_all(moved.parent().expect("folder")).expect("folder");
        doc.save_to(
            &moved,
            OrbitCamera::framing(glam::DVec3::ZERO, glam::DVec3::ONE),
        )
        .expect("save");
        assert_eq!(doc.project.model, "../../a/m.glb");
        assert_eq!(
            Project::resolve(&moved, doc.project.decals[0].image.as_deref().unwrap_or("")),
            moved.parent().expect("folder").join("../../a/img/d.png")
        );
        assert!(!doc.unsaved());
    }

    #[test]
    fn undo_and_redo_step_through_commits() {
        let mut doc = Document::new(crate::assets_gen::default_project(), "p.ron".into(), true);
        let first = doc.project.clone();
        doc.project.decals[0].opacity = 0.5;
        doc.commit();
        assert!(doc.unsaved() && doc.can_undo() && !doc.can_redo());
        doc.undo();
        assert_eq!(doc.project, first);
        assert!(doc.can_redo() && !doc.unsaved());
        doc.redo();
        assert_eq!(doc.project.decals[0].opacity, 0.5);
    }
}
