//! The background bake: the UI sends the project, a thread loads its model (sent back first,
//! so the viewport shows it whatever the bake says) and bakes it with the same
//! [`bake_project`] as `isodecal export`. Stale requests are skipped, a running bake stops at
//! its next stage once a newer request arrives, and the newest result comes back.

use std::path::PathBuf;
use std::sync::Arc;
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::mpsc::{Receiver, Sender, channel};
use std::time::Instant;

use crate::bake::{BakeOptions, LoadedModel, ProjectBake, SceneCache, bake_project};
use crate::engine::error::Error;
use crate::engine::memory_budget::MemoryBudget;
use crate::engine::pipeline::{BakeControl, Detail, Stage};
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
    /// The bake, or the error to show.
    pub result: Result<Arc<ProjectBake>, String>,
    /// Wall time of the bake.
    pub elapsed_ms: f64,
}

/// What the worker sends back.
pub enum WorkerReply {
    /// The model a request needs, loaded: sent before its bake when it differs from the last.
    Scene {
        /// The model.
        model: LoadedModel,
    },
    /// A bake finished.
    Bake(BakeResult),
}

/// Called by the bake thread at every stage of a bake, with the bake's generation (tests use it
/// to hold a bake at a known point).
pub type StageProbe = Arc<dyn Fn(u64) + Send + Sync>;

/// The bake thread and its channels.
pub struct Worker {
    jobs: Sender<Job>,
    replies: Receiver<WorkerReply>,
    latest: Arc<AtomicU64>,
    /// The stage the running bake is in, in words.
    progress: Arc<std::sync::Mutex<String>>,
}

impl Worker {
    /// Starts the thread; `wake` is called after each reply (a repaint request).
    pub fn new(wake: impl Fn() + Send + 'static) -> Self {
        Self::with_probe(wake, Arc::new(|_| {}))
    }

    /// As [`Worker::new`], calling `probe` at every stage of every bake.
    pub fn with_probe(wake: impl Fn() + Send + 'static, probe: StageProbe) -> Self {
        let (jobs, job_rx) = channel::<Job>();
        let (reply_tx, replies) = channel();
        let latest = Arc::new(AtomicU64::new(0));
        let newest = latest.clone();
        let progress = Arc::new(std::sync::Mutex::new(String::new()));
        let told = progress.clone();
        std::thread::Builder::new()
            .name("isodecal bake".into())
            .spawn(move || {
                let mut cache = SceneCache::new();
                let mut shown: Option<LoadedModel> = None;
                while let Ok(mut job) = job_rx.recv() {
                    // Only the newest request matters.
                    while let Ok(next) = job_rx.try_recv() {
                        job = next;
                    }
                    if job.generation < newest.load(Ordering::Acquire) {
                        continue;
                    }
                    if let Ok(mut p) = told.lock() {
                        "loading the model".clone_into(&mut p);
                    }
                    let replies = run_job(
                        &job,
                        &mut cache,
                        &mut shown,
                        (&newest, &told),
                        probe.as_ref(),
                    );
                    for reply in replies {
                        if reply_tx.send(reply).is_err() {
                            return;
                        }
                    }
                    wake();
                }
            })
            .ok();
        Self {
            jobs,
            replies,
            latest,
            progress,
        }
    }

    /// What the running bake is doing, in words ("38% · decal 'label' (1 of 2): warp").
    pub fn progress(&self) -> String {
        self.progress.lock().map(|p| p.clone()).unwrap_or_default()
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

    /// The replies that arrived, oldest first.
    pub fn poll(&self) -> Vec<WorkerReply> {
        self.replies.try_iter().collect()
    }
}

/// Loads the job's model (a reply when it is not the one last sent) and bakes; nothing more
/// once a newer request replaced it.
fn run_job(
    job: &Job,
    cache: &mut SceneCache,
    shown: &mut Option<LoadedModel>,
    (newest, progress): (&AtomicU64, &std::sync::Mutex<String>),
    probe: &(dyn Fn(u64) + Send + Sync),
) -> Vec<WorkerReply> {
    let t = Instant::now();
    let generation = job.generation;
    let mut replies = Vec::new();
    let bake_reply = |result: Result<Arc<ProjectBake>, String>| {
        WorkerReply::Bake(BakeResult {
            generation,
            detail: job.detail,
            result,
            elapsed_ms: t.elapsed().as_secs_f64() * 1e3,
        })
    };
    let model_path = Project::resolve(&job.project_path, &job.project.model);
    let p = &job.project;
    match cache.model(
        &model_path,
        &p.unique_layout,
        p.resolution,
        MemoryBudget::of_machine(),
    ) {
        Ok(model) => {
            let same = shown
                .as_ref()
                .is_some_and(|s| Arc::ptr_eq(&s.prepared, &model.prepared));
            if !same {
                // The lit view needs the tangents of a model with normal maps: MikkTSpace runs
                // here (about 1.7 s a million triangles), not on the editor's thread.
                let scene = &model.prepared.scene;
                if scene.materials.iter().any(|m| m.maps.normal.is_some()) {
                    model.prepared.tangents();
                }
                *shown = Some(model.clone());
                replies.push(WorkerReply::Scene { model });
            }
        }
        Err(e) => {
            replies.push(bake_reply(Err(e.to_string())));
            return replies;
        }
    }
    let replaced = || {
        probe(generation);
        newest.load(Ordering::Acquire) > generation
    };
    let told = |stage: &Stage<'_>| {
        if let Ok(mut p) = progress.lock() {
            *p = stage.to_string();
        }
    };
    let control = BakeControl {
        detail: job.detail,
        cancelled: &replaced,
        progress: &told,
    };
    match bake_project(
        p,
        &job.project_path,
        cache,
        &BakeOptions::default(),
        control,
    ) {
        Err(Error::Cancelled) => {}
        r => replies.push(bake_reply(r.map(Arc::new).map_err(|e| e.to_string()))),
    }
    replies
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::sync::Mutex;
    use std::sync::mpsc::sync_channel;
    use std::time::Duration;

    #[test]
    fn a_newer_request_stops_the_running_bake() {
        let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("projects/wineglass.ron");
        let project = crate::project::load(&path).expect("default project");
        // The first bake, once it reaches a stage, waits until the second request is sent.
        let (started_tx, started) = sync_channel::<()>(0);
        let (go, go_rx) = sync_channel::<()>(0);
        let held = Mutex::new(Some((started_tx, go_rx)));
        let stages_of_first = Arc::new(AtomicU64::new(0));
        let counted = stages_of_first.clone();
        let probe: StageProbe = Arc::new(move |generation| {
            if generation != 1 {
                return;
            }
            counted.fetch_add(1, Ordering::SeqCst);
            let hold = held.lock().ok().and_then(|mut h| h.take());
            if let Some((started_tx, go_rx)) = hold {
                started_tx.send(()).ok();
                go_rx.recv().ok();
            }
        });
        let worker = Worker::with_probe(|| {}, probe);
        worker.request(1, &project, path.clone(), Detail::Full);
        started
            .recv_timeout(Duration::from_secs(120))
            .expect("the first bake reaches a stage");
        let mut moved = project.clone();
        moved.decals[0].center[0] += 0.05;
        worker.request(2, &moved, path.clone(), Detail::Preview(64));
        go.send(()).expect("release the first bake");
        let mut bakes = Vec::new();
        while bakes.last().is_none_or(|r: &BakeResult| r.generation < 2) {
            let reply = worker
                .replies
                .recv_timeout(Duration::from_secs(120))
                .expect("a reply");
            if let WorkerReply::Bake(r) = reply {
                bakes.push(r);
            }
        }
        let generations: Vec<u64> = bakes.iter().map(|r| r.generation).collect();
        assert_eq!(generations, vec![2], "the first bake was not cancelled");
        // It was running, not skipped: it reached a stage (held there until the second request
        // was in), then stopped without a result.
        assert!(stages_of_first.load(Ordering::SeqCst) >= 1);
        let bake = bakes[0].result.as_ref().expect("bake");
        let m = &bake.decals[0].bake.materials[0];
        assert_eq!(bakes[0].detail, Detail::Preview(64));
        assert!(m.footprint.width <= 64 && m.footprint.height <= 64);
    }
}
