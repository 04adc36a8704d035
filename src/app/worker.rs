//! The background bake: the UI sends the project, a thread bakes it with the same code as
//! `isodecal export`, stale requests are skipped, and the newest result comes back.

use std::path::PathBuf;
use std::sync::Arc;
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::mpsc::{Receiver, Sender, channel};
use std::time::Instant;

use crate::export::{Export, ExportOptions, SceneCache, export_project_on};
use crate::project::Project;

struct Job {
    generation: u64,
    project: Project,
    project_path: PathBuf,
}

/// A finished bake.
pub struct BakeResult {
    /// The request it answers.
    pub generation: u64,
    /// The export in memory, or the error to show.
    pub result: Result<Arc<Export>, String>,
    /// Wall time of the bake.
    pub elapsed_ms: f64,
}

/// The bake thread and its channels.
pub struct Worker {
    jobs: Sender<Job>,
    results: Receiver<BakeResult>,
    latest: Arc<AtomicU64>,
}

impl Worker {
    /// Starts the thread; `wake` is called after each result (a repaint request).
    pub fn new(wake: impl Fn() + Send + 'static) -> Self {
        let (jobs, job_rx) = channel::<Job>();
        let (result_tx, results) = channel();
        let latest = Arc::new(AtomicU64::new(0));
        let newest = latest.clone();
        std::thread::Builder::new()
            .name("isodecal bake".into())
            .spawn(move || {
                let mut cache = SceneCache::new();
                while let Ok(mut job) = job_rx.recv() {
                    // Only the newest request matters.
                    while let Ok(next) = job_rx.try_recv() {
                        job = next;
                    }
                    if job.generation < newest.load(Ordering::Acquire) {
                        continue;
                    }
                    let t = Instant::now();
                    let options = ExportOptions {
                        resolution: None,
                        bake_only: true,
                    };
                    let result = export_project_on(
                        &job.project,
                        &job.project_path,
                        &options,
                        Some(&mut cache),
                    )
                    .map(Arc::new)
                    .map_err(|e| e.to_string());
                    let sent = result_tx.send(BakeResult {
                        generation: job.generation,
                        result,
                        elapsed_ms: t.elapsed().as_secs_f64() * 1e3,
                    });
                    if sent.is_err() {
                        break;
                    }
                    wake();
                }
            })
            .ok();
        Self {
            jobs,
            results,
            latest,
        }
    }

    /// Asks for a bake of `project`; older requests still queued are dropped.
    pub fn request(&self, generation: u64, project: &Project, project_path: PathBuf) {
        self.latest.store(generation, Ordering::Release);
        self.jobs
            .send(Job {
                generation,
                project: project.clone(),
                project_path,
            })
            .ok();
    }

    /// The newest finished result, if any arrived.
    pub fn poll(&self) -> Option<BakeResult> {
        let mut last = None;
        while let Ok(r) = self.results.try_recv() {
            last = Some(r);
        }
        last
    }
}
