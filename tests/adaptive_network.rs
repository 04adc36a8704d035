//! The adaptive network against uniform ones: on the wine glass (the paper's frame across the
//! neck), the teapot (a decal across body and spout), the duck and the can, `auto` meets the
//! tolerance with less line length (a whole line is 1) than the smallest uniform network that
//! meets it; and it meets 1% and 0.01% too, with more curves as the tolerance falls. Prints the
//! tables.

mod common;

use std::time::Instant;

use glam::DVec3;
use isodecal::engine::frame::Frame;
use isodecal::engine::import::gltf_scene;
use isodecal::engine::network::Network;
use isodecal::engine::pipeline::auto::{AutoSettings, bake_decal_auto, network_max_error};
use isodecal::engine::pipeline::{BakeControl, Method, PreparedScene, bake_decal, sample_decal};

const RESOLUTION: u32 = 1024;

struct Case {
    name: &'static str,
    prepared: PreparedScene,
    frame: Frame,
}

fn glass() -> Case {
    let path = common::repo().join("assets/wineglass.glb");
    let project = isodecal::assets_gen::default_project();
    Case {
        name: "wine glass",
        prepared: PreparedScene::new(gltf_scene::scene(&path).expect("glass")),
        frame: Frame::new(&project.decals[0].frame_spec()).expect("frame"),
    }
}

fn teapot() -> Case {
    // From the front, over the right side of the body and the spout.
    let path = common::repo().join("assets/teapot.glb");
    Case {
        name: "teapot",
        prepared: PreparedScene::new(gltf_scene::scene(&path).expect("teapot")),
        frame: common::frame(
            [2.0, 1.6, 6.0],
            [0.0, 0.0, -1.0],
            [0.0, 1.0, 0.0],
            [2.4, 1.8],
        ),
    }
}

/// A frame looking along `view` at the middle of a shared model, `fraction` of its extent wide.
fn shared(name: &'static str, file: &str, view: DVec3, fraction: f64) -> Option<Case> {
    let path = common::shared_model(file)?;
    let prepared = PreparedScene::new(gltf_scene::scene(&path).expect("model"));
    let (lo, hi) = prepared.scene.bounds();
    let (center, extent) = ((lo + hi) * 0.5, (hi - lo).length());
    let size = fraction * extent;
    let frame = common::frame(
        (center - view * extent).to_array(),
        view.to_array(),
        [0.0, 1.0, 0.0],
        [size, size],
    );
    Some(Case {
        name,
        prepared,
        frame,
    })
}

fn cases() -> Vec<Case> {
    let mut cases = vec![glass(), teapot()];
    cases.extend(shared("duck", "duck.glb", DVec3::new(0.0, 0.0, -1.0), 0.5));
    cases.extend(shared("can", "can.glb", DVec3::new(0.0, 0.0, -1.0), 0.45));
    cases
}

struct Row {
    curves: usize,
    max: f64,
    rms: f64,
    ms: f64,
}

fn uniform(case: &Case, n_r: usize, n_s: usize) -> Row {
    let t = Instant::now();
    let network = Network::uniform(n_r, n_s).expect("network");
    let bake = bake_decal(
        &case.prepared,
        &case.frame,
        &network,
        Method::Warp,
        RESOLUTION,
    )
    .expect("bake");
    let ms = t.elapsed().as_secs_f64() * 1e3;
    row(&bake, network.line_count(), ms)
}

fn row(bake: &isodecal::engine::pipeline::DecalBake, curves: usize, ms: f64) -> Row {
    let m = bake
        .materials
        .iter()
        .max_by_key(|m| m.texels_covered)
        .expect("a material");
    // The max over every material the decal reaches, rms of the main one.
    let max = bake
        .materials
        .iter()
        .map(|m| m.error.max)
        .fold(0.0, f64::max);
    Row {
        curves,
        max,
        rms: m.error.rms,
        ms,
    }
}

fn auto(case: &Case, tolerance: f64) -> (Row, bool, String) {
    let t = Instant::now();
    let settings = AutoSettings {
        tolerance,
        ..AutoSettings::default()
    };
    let (bake, outcome) = bake_decal_auto(
        &case.prepared,
        &case.frame,
        settings,
        RESOLUTION,
        BakeControl::full(),
    )
    .expect("auto");
    let ms = t.elapsed().as_secs_f64() * 1e3;
    // Cells' lines are shorter than whole ones: the count of whole lines of the same length.
    let r = row(&bake, outcome.network.curve_length().ceil() as usize, ms);
    assert!(
        (r.max - outcome.error_max).abs() <= 1e-12,
        "the outcome reports the bake's error"
    );
    (r, outcome.met, outcome.network.label())
}

/// The uniform network of `total` lines (every split between the families) with the smallest
/// max error, and that error. Adding a line to a uniform family lowers its error, so when none of
/// these meets a tolerance, no uniform network of fewer lines does either.
fn best_uniform(case: &Case, total: usize) -> (String, f64) {
    let sampling = sample_decal(&case.prepared, &case.frame, RESOLUTION, BakeControl::full())
        .expect("sampling");
    (2..=total - 2)
        .map(|n_r| {
            let n = Network::uniform(n_r, total - n_r).expect("network");
            let e = network_max_error(&case.prepared, &sampling, &case.frame, &n);
            (n.label(), e)
        })
        .min_by(|a, b| a.1.total_cmp(&b.1))
        .expect("a split")
}

fn print(name: &str, label: &str, r: &Row) {
    println!(
        "| {name:<10} | {label:<14} | {:>6} | {:>9.2e} | {:>9.2e} | {:>8.0} |",
        r.curves, r.max, r.rms, r.ms
    );
}

#[test]
fn auto_meets_the_default_tolerance_with_no_more_line_than_any_uniform_network() {
    let tolerance = AutoSettings::default().tolerance;
    println!("| model      | network        | curves |   max     |   rms     | time ms  |");
    println!("|------------|----------------|--------|-----------|-----------|----------|");
    for case in cases() {
        print(case.name, "uniform 8x8", &uniform(&case, 8, 8));
        print(case.name, "uniform 4x32", &uniform(&case, 4, 32));
        let (a, met, label) = auto(&case, tolerance);
        print(case.name, &format!("auto {label}"), &a);
        assert!(
            met && a.max <= tolerance,
            "{}: auto {:.3e}",
            case.name,
            a.max
        );
        // No uniform network of less line than auto's meets the tolerance.
        let fewer = a.curves - 1;
        let (label, error) = best_uniform(&case, fewer);
        println!(
            "| {:<10} | best uniform {label:<6} | {:>6} | {error:>9.2e} |           |          |",
            case.name, fewer
        );
        assert!(
            error > tolerance,
            "{}: uniform {label} meets {tolerance} with fewer than auto's {} curves",
            case.name,
            a.curves
        );
    }
}

/// The wine glass tessellated three times finer (553k triangles): at 0.01% the committed
/// glass's facets show (the exact map of a flat-faceted mesh has a kink at every edge, which no
/// smooth warp follows closer than about 1.6e-4 of the frame there).
fn fine_glass() -> Case {
    let project = isodecal::assets_gen::default_project();
    Case {
        name: "fine glass",
        prepared: PreparedScene::new(isodecal::assets_gen::wineglass::scene(576, 480, RESOLUTION)),
        frame: Frame::new(&project.decals[0].frame_spec()).expect("frame"),
    }
}

#[test]
fn auto_meets_coarse_and_fine_tolerances_with_more_curves_as_they_fall() {
    let case = fine_glass();
    let mut counts = Vec::new();
    for tolerance in [1e-2, 1e-3, 1e-4] {
        let (a, met, label) = auto(&case, tolerance);
        print(case.name, &format!("auto {tolerance:.0e} {label}"), &a);
        assert!(met && a.max <= tolerance, "{tolerance}: {:.3e}", a.max);
        counts.push(a.curves);
    }
    assert!(
        counts[0] <= counts[1] && counts[1] <= counts[2] && counts[0] < counts[2],
        "curves {counts:?}"
    );
}
