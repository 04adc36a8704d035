//! Undo and redo by snapshots of the project (it is small), with a saved marker for the title.

use crate::project::Project;

/// The undo history.
pub struct History {
    /// Earlier states, each with the name of the step that left it.
    undo: Vec<(Project, String)>,
    redo: Vec<(Project, String)>,
    committed: Project,
    saved: Option<Project>,
}

const MAX_UNDO: usize = 200;

impl History {
    /// A history starting at `project`, which is on disk when `saved`.
    pub fn new(project: &Project, saved: bool) -> Self {
        Self {
            undo: Vec::new(),
            redo: Vec::new(),
            committed: project.clone(),
            saved: saved.then(|| project.clone()),
        }
    }

    /// Records the current state as one undo step when it differs from the last one. Called when
    /// an interaction ends, so a whole drag is one step.
    pub fn commit(&mut self, current: &Project) {
        if *current != self.committed {
            let name = super::step_names::step_name(&self.committed, current);
            let before = std::mem::replace(&mut self.committed, current.clone());
            self.undo.push((before, name));
            if self.undo.len() > MAX_UNDO {
                self.undo.remove(0);
            }
            self.redo.clear();
        }
    }

    /// The state before the last step.
    pub fn undo(&mut self, current: &Project) -> Option<Project> {
        self.commit(current);
        let (previous, name) = self.undo.pop()?;
        let left = std::mem::replace(&mut self.committed, previous.clone());
        self.redo.push((left, name));
        Some(previous)
    }

    /// The state the last undo left.
    pub fn redo(&mut self) -> Option<Project> {
        let (next, name) = self.redo.pop()?;
        let left = std::mem::replace(&mut self.committed, next.clone());
        self.undo.push((left, name));
        Some(next)
    }

    /// Whether `current` differs from what was last saved.
    pub fn unsaved(&self, current: &Project) -> bool {
        self.saved.as_ref() != Some(current)
    }

    /// Marks `current` as saved.
    pub fn mark_saved(&mut self, current: &Project) {
        self.saved = Some(current.clone());
    }

    /// Whether there is something to undo / redo.
    pub fn can_undo(&self, current: &Project) -> bool {
        !self.undo.is_empty() || *current != self.committed
    }

    /// Whether there is something to redo.
    pub fn can_redo(&self) -> bool {
        !self.redo.is_empty()
    }

    /// The names of the steps to undo, the latest first (a change not yet committed, an
    /// interaction in progress, first of all).
    pub fn undo_names(&self, current: &Project) -> Vec<String> {
        let pending = (*current != self.committed)
            .then(|| super::step_names::step_name(&self.committed, current));
        pending
            .into_iter()
            .chain(self.undo.iter().rev().map(|(_, n)| n.clone()))
            .collect()
    }

    /// The names of the steps to redo, the next first.
    pub fn redo_names(&self) -> Vec<String> {
        self.redo.iter().rev().map(|(_, n)| n.clone()).collect()
    }
}
