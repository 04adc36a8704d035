//! The editor's export into a folder, on a background thread with the same code and output as
//! `isodecal export`; each job has a reply channel of its own, so a superseded job's reply is
//! never taken for the newer one's.

use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::mpsc::{Receiver, TryRecvError, channel};
use std::thread::JoinHandle;

use crate::bake::ProjectBake;
use crate::export::{ExportOptions, run_export, write_bake};
use crate::project::Project;

/// A finished export, for the status line or the error window.
pub type ExportOutcome = Result<String, String>;

/// The export under way, if any.
#[derive(Default)]
pub struct ExportJob {
    running: Option<Running>,
}

struct Running {
    dir: PathBuf,
    reply: Receiver<Result<usize, String>>,
    /// Set when a newer job replaces this one.
    cancel: Arc<AtomicBool>,
    thread: JoinHandle<()>,
}

impl ExportJob {
    /// Exports `project` (at `project_path`) into `dir`, with `model.glb` when `glb`, writing
    /// `shown` (the full-detail bake of `project` on screen) when there is one rather than
    /// baking again; `wake` is called when it is done. A job still running is superseded: it
    /// is asked to stop, the new job waits for it to end before it starts (so two never write
    /// one folder, and the newer files are the ones left), and its reply is dropped with it.
    pub fn start(
        &mut self,
        project: &Project,
        project_path: &Path,
        dir: &Path,
        glb: bool,
        shown: Option<Arc<ProjectBake>>,
        wake: impl Fn() + Send + 'static,
    ) {
        let (tx, reply) = channel();
        let (project, path, out) = (project.clone(), project_path.to_owned(), dir.to_owned());
        let before = self.running.take().map(|r| {
            r.cancel.store(true, Ordering::Release);
            r.thread
        });
        let cancel = Arc::new(AtomicBool::new(false));
        let stop = Arc::clone(&cancel);
        let thread = std::thread::spawn(move || {
            if let Some(before) = before {
                before.join().ok();
            }
            let result = match shown {
                Some(bake) => write_shown(&project, &path, &out, glb, &bake, stop),
                None => export_cancellable(&project, &path, &out, glb, Some(stop)),
            };
            tx.send(result).ok();
            wake();
        });
        self.running = Some(Running {
            dir: dir.to_owned(),
            reply,
            cancel,
            thread,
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
            Ok(Ok(n)) => Ok(format!("exported {n} files into {}", running.dir.display())),
            Ok(Err(e)) => Err(e),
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
    export_cancellable(project, path, dir, glb, None)
}

/// The bake on screen written into `dir` as [`export_now`] would write it, stopped (nothing
/// written) once `cancel` is set.
fn write_shown(
    project: &Project,
    path: &Path,
    dir: &Path,
    glb: bool,
    bake: &ProjectBake,
    cancel: Arc<AtomicBool>,
) -> Result<usize, String> {
    let options = ExportOptions {
        glb,
        cancelled: Some(cancel),
        ..ExportOptions::default()
    };
    write_bake(project, path, dir, bake, &options).map_err(|e| e.to_string())
}

/// As [`export_now`], stopped (nothing written) once `cancel` is set.
fn export_cancellable(
    project: &Project,
    path: &Path,
    dir: &Path,
    glb: bool,
    cancel: Option<Arc<AtomicBool>>,
) -> Result<usize, String> {
    let options = ExportOptions {
        glb,
        cancelled: cancel,
        ..ExportOptions::default()
    };
    run_export(project, path, dir, &options)
        .map(|e| e.files.len())
        .map_err(|e| e.to_string())
}

#[cfg(test)]
mod tests {
    use std::sync::Arc;
    use std::sync::atomic::AtomicBool;

    #[test]
    fn a_cancelled_export_writes_nothing_and_a_newer_one_writes_its_files() {
        let dir = tempfile::tempdir().expect("temp dir");
        let project = crate::assets_gen::default_project();
        let path = crate::assets_gen::default_project_path();
        let out = dir.path().join("out");
        let stopped = super::export_cancellable(
            &project,
            &path,
            &out,
            false,
            Some(Arc::new(AtomicBool::new(true))),
        );
        assert_eq!(stopped, Err("cancelled".to_string()));
        assert!(!out.exists(), "a cancelled export made its folder");
        // A job started while another runs replaces it: the reply is the newer job's.
        let mut job = super::ExportJob::default();
        job.start(&project, &path, &out, false, None, || {});
        job.start(&project, &path, &out, false, None, || {});
        let outcome = loop {
            if let Some(o) = job.poll() {
                break o;
            }
            std::thread::sleep(std::time::Duration::from_millis(20));
        };
        let written = outcome.expect("the newer export succeeds");
        assert!(written.starts_with("exported 3 files"), "{written}");
        assert!(out.join("report.json").is_file());
    }

    /// Writing the bake on screen gives the files a fresh export bakes and writes, byte for
    /// byte (report.json but its timings).
    #[test]
    fn the_bake_on_screen_writes_what_an_export_writes() {
        let dir = tempfile::tempdir().expect("temp dir");
        let project = crate::assets_gen::default_project();
        let path = crate::assets_gen::default_project_path();
        let mut cache = crate::bake::SceneCache::new();
        let bake = crate::bake::bake_project(
            &project,
            &path,
            &mut cache,
            &crate::bake::BakeOptions::default(),
            crate::engine::pipeline::BakeControl::full(),
        )
        .expect("bakes");
        let (shown, fresh) = (dir.path().join("shown"), dir.path().join("fresh"));
        let stop = Arc::new(AtomicBool::new(false));
        let n = super::write_shown(&project, &path, &shown, true, &bake, stop).expect("written");
        assert_eq!(super::export_now(&project, &path, &fresh, true), Ok(n));
        for entry in std::fs::read_dir(&fresh).expect("fresh export") {
            let name = entry.expect("entry").file_name();
            let read = |d: &std::path::Path| std::fs::read(d.join(&name)).expect("file");
            let (a, b) = (read(&shown), read(&fresh));
            if name == "report.json" {
                let strip = |b: &[u8]| {
                    let mut v: serde_json::Value = serde_json::from_slice(b).expect("json");
                    strip_timings(&mut v);
                    v
                };
                assert_eq!(strip(&a), strip(&b));
            } else {
                assert!(a == b, "{name:?} differs");
            }
        }
    }

    /// Every `timings` object and `*_ms` field taken out (they vary from run to run).
    fn strip_timings(v: &mut serde_json::Value) {
        match v {
            serde_json::Value::Object(m) => {
                m.retain(|k, _| k != "timings" && !k.ends_with("_ms"));
                m.values_mut().for_each(strip_timings);
            }
            serde_json::Value::Array(a) => a.iter_mut().for_each(strip_timings),
            _ => {}
        }
    }
}
