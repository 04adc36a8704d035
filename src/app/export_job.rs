//! The editor's export into a folder, on a background thread with the same code and output as
//! `isodecal export`; each job has a generation id, so a reply is matched to the job it answers.

use std::path::{Path, PathBuf};
use std::sync::mpsc::{Receiver, TryRecvError, channel};

use crate::export::{ExportOptions, run_export};
use crate::project::Project;

/// A finished export, for the status line or the error window.
pub type ExportOutcome = Result<String, String>;

/// The export under way, if any.
#[derive(Default)]
pub struct ExportJob {
    generation: u64,
    running: Option<Running>,
}

struct Running {
    generation: u64,
    dir: PathBuf,
    reply: Receiver<(u64, Result<usize, String>)>,
}

impl ExportJob {
    /// Exports `project` (at `project_path`) into `dir`, with `model.glb` when `glb`; `wake` is
    /// called when it is done. A job still running is superseded: its reply is ignored.
    pub fn start(
        &mut self,
        project: &Project,
        project_path: &Path,
        dir: &Path,
        glb: bool,
        wake: impl Fn() + Send + 'static,
    ) {
        self.generation += 1;
        let generation = self.generation;
        let (tx, reply) = channel();
        let (project, path, out) = (project.clone(), project_path.to_owned(), dir.to_owned());
        std::thread::spawn(move || {
            let result = export_now(&project, &path, &out, glb);
            tx.send((generation, result)).ok();
            wake();
        });
        self.running = Some(Running {
            generation,
            dir: dir.to_owned(),
            reply,
        });
    }

    /// The folder being exported into.
    pub fn running(&self) -> Option<&Path> {
        self.running.as_ref().map(|r| r.dir.as_path())
    }

    /// The outcome of the running job once it is done.
    pub fn poll(&mut self) -> Option<ExportOutcome> {
        let running = self.running.as_ref()?;
        let outcome = match running.reply.try_recv() {
            Ok((generation, _)) if generation != running.generation => return None,
            Ok((_, Ok(n))) => Ok(format!("exported {n} files into {}", running.dir.display())),
            Ok((_, Err(e))) => Err(e),
            Err(TryRecvError::Empty) => return None,
            Err(TryRecvError::Disconnected) => Err("the export stopped unexpectedly".into()),
        };
        self.running = None;
        Some(outcome)
    }
}

/// Exports into `dir` now; the number of files written.
///
/// # Errors
/// The export's error, worded for the user.
pub fn export_now(project: &Project, path: &Path, dir: &Path, glb: bool) -> Result<usize, String> {
    let options = ExportOptions {
        glb,
        ..ExportOptions::default()
    };
    run_export(project, path, dir, &options)
        .map(|e| e.files.len())
        .map_err(|e| e.to_string())
}
