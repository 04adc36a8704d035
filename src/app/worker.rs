//! The background bake: the UI sends the project, a thread bakes it with the same code as
//! `isodecal export`, stale requests are skipped, a running bake stops at its next stage once a
//! newer request arrives, and the newest result comes back.

use std::path::PathBuf;
use std::sync::Arc;
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::mpsc::{Receiver, Sender, channel};
use std::time::Instant;

use crate::engine::error::Error;
use crate::engine::pipeline::Detail;
use crate::export::{Export, ExportOptions, SceneCache, export_project_on};
use crate::project::Project;

struct Job {
    generation: u64,
    project: Project,
    project_path: PathBuf,
    detail: Detail,
}

/// A finished bake.
pub struct BakeResult {
    /// The request it answers.
    pub generation: u64,
    /// The detail it was baked at.
    pub detail: Detail,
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
                        detail: job.detail,
                        ..ExportOptions::default()
                    };
                    let generation = job.generation;
                    let replaced = || newest.load(Ordering::Acquire) > generation;
                    let result = match export_project_on(
                        &job.project,
                        &job.project_path,
                        &options,
                        Some(&mut cache),
                        &replaced,
                    ) {
                        Err(Error::Cancelled) => continue,
                        r => r.map(Arc::new).map_err(|e| e.to_string()),
                    };
                    let sent = result_tx.send(BakeResult {
                        generation: job.generation,
                        detail: job.detail,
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

    /// Asks for a bake of `project` at `detail`; older requests still queued are dropped and a
    /// running one stops at its next stage.
    pub fn request(
        &self,
        generation: u64,
        project: &Project,
        project_path: PathBuf,
        detail: Detail,
    ) {
        self.latest.store(generation, Ordering::Release);
        self.jobs
            .send(Job {
                generation,
                project: project.clone(),
                project_path,
                detail,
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

#[cfg(test)]
mod tests {
    use super::*;
    use std::time::Duration;

    #[test]
    fn a_newer_request_stops_the_running_bake() {
        let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("projects/wineglass.ron");
        let project = crate::project::load(&path).expect("default project");
        let worker = Worker::new(|| {});
        worker.request(1, &project, path.clone(), Detail::Full);
        // Let the first bake start (loading the model alone takes longer than this).
        std::thread::sleep(Duration::from_millis(30));
        let mut moved = project.clone();
        moved.decals[0].center[0] += 0.05;
        worker.request(2, &moved, path.clone(), Detail::Preview(64));
        let mut got = Vec::new();
        while got.last().is_none_or(|r: &BakeResult| r.generation < 2) {
            let r = worker
                .results
                .recv_timeout(Duration::from_secs(120))
                .expect("a result");
            got.push(r);
        }
        let generations: Vec<u64> = got.iter().map(|r| r.generation).collect();
        assert_eq!(generations, vec![2], "the first bake was not cancelled");
        let export = got[0].result.as_ref().expect("bake");
        let m = &export.bakes[0].materials[0];
        assert_eq!(got[0].detail, Detail::Preview(64));
        assert!(m.footprint.width <= 64 && m.footprint.height <= 64);
    }
}
