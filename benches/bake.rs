//! Criterion benches of what an artist waits for, through the functions the export and the
//! editor call: the default project's decal baked at full detail (uniform 8×8, `auto`, exact),
//! as a drag's 256² preview, and baked and encoded as `isodecal export` does before writing.
//! Each iteration moves the decal by a hair, as a drag does, so the bake is made again while
//! the model stays loaded in the cache (its load is not what these measure).
//!
//! `cargo bench --bench bake` (medians and spreads in `target/criterion`); `isodecal bench`
//! prints the README's per-stage table as JSON lines.

use std::path::PathBuf;

use criterion::{Criterion, criterion_group, criterion_main};
use isodecal::bake::{BakeOptions, SceneCache, bake_project};
use isodecal::engine::network::NetworkSpec;
use isodecal::engine::pipeline::{BakeControl, Detail, Method};
use isodecal::export::{ExportOptions, export_project_with};
use isodecal::project::Project;

fn default_project() -> (Project, PathBuf) {
    let path = isodecal::assets_gen::default_project_path();
    let project = isodecal::project::load(&path).expect("the default project loads");
    (project, path)
}

/// `project` with its decal moved along x by a hair that differs at each call.
fn nudged(project: &Project, step: &mut u64) -> Project {
    *step += 1;
    let mut p = project.clone();
    p.decals[0].center[0] += 1e-6 * (*step % 1000) as f64;
    p
}

fn bake_at(c: &mut Criterion, name: &str, network: NetworkSpec, method: Method, detail: Detail) {
    let (mut project, path) = default_project();
    project.decals[0].network = network;
    project.decals[0].method = method;
    let mut cache = SceneCache::new();
    let mut step = 0;
    c.bench_function(name, |b| {
        b.iter(|| {
            let p = nudged(&project, &mut step);
            let control = BakeControl {
                detail,
                ..BakeControl::full()
            };
            bake_project(&p, &path, &mut cache, &BakeOptions::default(), control)
                .expect("the decal bakes")
        });
    });
}

fn bakes(c: &mut Criterion) {
    let draft = NetworkSpec::DEFAULT;
    bake_at(
        c,
        "bake wineglass 8x8 1024²",
        draft,
        Method::Warp,
        Detail::Full,
    );
    bake_at(
        c,
        "bake wineglass auto 1024²",
        NetworkSpec::Auto,
        Method::Warp,
        Detail::Full,
    );
    bake_at(
        c,
        "bake wineglass exact 1024²",
        draft,
        Method::Exact,
        Detail::Full,
    );
    bake_at(
        c,
        "preview wineglass 8x8 256²",
        draft,
        Method::Warp,
        Detail::Preview(256),
    );
}

fn exports(c: &mut Criterion) {
    let (project, path) = default_project();
    let mut cache = SceneCache::new();
    let options = ExportOptions::default();
    let mut step = 0;
    c.bench_function(
        "export wineglass 8x8 1024² (bake and encode, no write)",
        |b| {
            b.iter(|| {
                let p = nudged(&project, &mut step);
                export_project_with(&p, &path, &options, &mut cache).expect("the export is made")
            });
        },
    );
}

criterion_group! {
    name = benches;
    config = Criterion::default().sample_size(10);
    targets = bakes, exports
}
criterion_main!(benches);
