//! The bake on screen: requests tagged with generation ids, the model of the newest request
//! (shown whatever its bake says), the newest bake received and what it took. No UI.

use std::path::Path;
use std::sync::Arc;

use super::worker::{Worker, WorkerReply};
use crate::bake::{BakeWarning, LoadedModel, ProjectBake};
use crate::engine::pipeline::Detail;
use crate::project::Project;

/// Longest texture side of the live preview while the user drags.
pub const PREVIEW_SIDE: u32 = 256;

/// What a poll of the worker brought.
#[derive(Debug, Default, PartialEq)]
pub struct Received {
    /// A new model arrived (the viewport uploads it).
    pub model: bool,
    /// A new bake arrived (textures and views follow it).
    pub bake: bool,
    /// The newest request's bake succeeded (a bake error shown can go).
    pub current_ok: bool,
    /// What to tell the user: a failed bake, or decals it left out.
    pub problem: Option<String>,
}

/// The requested and the shown bake.
pub struct ShownBake {
    worker: Worker,
    generation: u64,
    received: u64,
    requested: Option<(Project, Detail)>,
    /// The model of the newest request that loaded.
    pub model: Option<LoadedModel>,
    /// The newest bake received.
    pub bake: Option<Arc<ProjectBake>>,
    /// Its wall time, milliseconds.
    pub elapsed_ms: f64,
    /// Its detail (a preview while the user drags).
    pub detail: Detail,
}

impl ShownBake {
    /// Nothing requested yet; `wake` is called when a reply arrives.
    pub fn new(wake: impl Fn() + Send + 'static) -> Self {
        Self {
            worker: Worker::new(wake),
            generation: 0,
            received: 0,
            requested: None,
            model: None,
            bake: None,
            elapsed_ms: 0.0,
            detail: Detail::Full,
        }
    }

    /// Whether a bake is under way.
    pub fn busy(&self) -> bool {
        self.received < self.generation
    }

    /// What the bake under way is doing, in words.
    pub fn progress(&self) -> String {
        self.worker.progress()
    }

    /// Whether the last request was for `project` (else its bake is still to be asked for).
    pub fn requested_for(&self, project: &Project) -> bool {
        self.requested.as_ref().is_some_and(|(p, _)| p == project)
    }

    /// The bake on screen when it is the full-detail bake of `project` as it stands (an export
    /// can then write it instead of baking again).
    pub fn full_bake_of(&self, project: &Project) -> Option<Arc<ProjectBake>> {
        let current = !self.busy()
            && self.detail == Detail::Full
            && self
                .requested
                .as_ref()
                .is_some_and(|(p, d)| p == project && *d == Detail::Full);
        self.bake.clone().filter(|_| current)
    }

    /// Asks for a bake of `project` at `detail`.
    pub fn request(&mut self, project: &Project, path: &Path, detail: Detail) {
        self.generation += 1;
        self.requested = Some((project.clone(), detail));
        self.worker
            .request(self.generation, project, path.to_owned(), detail);
    }

    /// Asks for the bake `project` needs, if it is not asked for yet: a preview while the user
    /// is still changing it, the full detail once the interaction ends. True when it asked.
    pub fn request_if_changed(
        &mut self,
        project: &Project,
        path: &Path,
        interacting: bool,
    ) -> bool {
        let wanted = wanted_detail(interacting);
        let current = self
            .requested
            .as_ref()
            .is_some_and(|(p, d)| p == project && (*d == Detail::Full || *d == wanted));
        if !current {
            self.request(project, path, wanted);
        }
        !current
    }

    /// Takes in the worker's replies.
    pub fn receive(&mut self) -> Received {
        let mut got = Received::default();
        for reply in self.worker.poll() {
            match reply {
                WorkerReply::Scene { model, .. } => {
                    self.model = Some(model);
                    got.model = true;
                }
                WorkerReply::Bake(result) => {
                    self.received = self.received.max(result.generation);
                    self.elapsed_ms = result.elapsed_ms;
                    self.detail = result.detail;
                    match result.result {
                        Ok(bake) => {
                            got.current_ok = result.generation == self.generation;
                            got.problem = left_out_message(&bake);
                            self.bake = Some(bake);
                            got.bake = true;
                        }
                        Err(e) => got.problem = Some(e),
                    }
                }
            }
        }
        got
    }
}

/// The bake's detail while the user is at it, and once they stop.
pub fn wanted_detail(interacting: bool) -> Detail {
    if interacting {
        Detail::Preview(PREVIEW_SIDE)
    } else {
        Detail::Full
    }
}

/// The decals a bake left out, one line each, or none.
fn left_out_message(bake: &ProjectBake) -> Option<String> {
    let lines: Vec<String> = bake
        .warnings()
        .iter()
        .filter(|w| matches!(w, BakeWarning::DecalLeftOut { .. }))
        .map(ToString::to_string)
        .collect();
    (!lines.is_empty()).then(|| lines.join("\n"))
}
