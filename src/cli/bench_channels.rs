//! `isodecal bench` on material decals: the wine glass's label baked as colour alone and with
//! all four channels (colour, relief, ORM, emission) at 1024², whole bakes through
//! `bake_project` (the model, tangents and images cached as in the editor, the decal baked
//! anew each time), medians and their ratio.

use std::path::Path;
use std::time::Instant;

use serde_json::{Value, json};

use crate::assets_gen::default_project;
use crate::bake::{BakeOptions, SceneCache, bake_project};
use crate::engine::pipeline::BakeControl;

use super::Failure;
use super::bench_figures::median;

/// The medians of colour-only and four-channel bakes of the default project's label.
pub fn channel_cost(repeat: usize) -> Result<Value, Failure> {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let asset = |name: &str| Some(root.join("assets").join(name).display().to_string());
    let colour = {
        let mut p = default_project();
        p.model = root.join("assets/wineglass.glb").display().to_string();
        p.decals[0].image = asset("decal-grid.png");
        p
    };
    let mut all = colour.clone();
    let d = &mut all.decals[0];
    d.normal = asset("panel-normal.png");
    d.orm = asset("panel-orm.png");
    d.emissive = asset("sign-emissive.png");
    let path = root.join("projects/bench.ron");
    let mut figures = Vec::new();
    for project in [&colour, &all] {
        let (mut total, mut resample) = (Vec::new(), Vec::new());
        // The model, its tangents and the images loaded once, as in the editor; each bake
        // moves the decal a little so that it is baked anew.
        let mut cache = SceneCache::new();
        for k in 0..=repeat.max(1) {
            let mut project = project.clone();
            project.decals[0].center[0] += 1e-6 * k as f64;
            let t = Instant::now();
            let bake = bake_project(
                &project,
                &path,
                &mut cache,
                &BakeOptions::default(),
                BakeControl::full(),
            )?;
            if k == 0 {
                continue;
            }
            total.push(t.elapsed().as_secs_f64() * 1e3);
            resample.push(
                bake.decals.iter().map(|d| d.resample_ms).sum::<f64>() + bake.timings.padding,
            );
        }
        figures.push((median(total), median(resample)));
    }
    let (c, a) = (figures[0], figures[1]);
    Ok(json!({
        "case": "channels wineglass 1024",
        "colour_only_ms": c.0,
        "all_channels_ms": a.0,
        "ratio": a.0 / c.0.max(1e-9),
        "colour_only_resample_ms": c.1,
        "all_channels_resample_ms": a.1,
    }))
}
