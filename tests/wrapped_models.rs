//! Wrapped decals on every model projected decals serve: the shared models (skipped when
//! `../shared/models` is absent: the duck's mirrored UVs, the can's split seams, the car's tiled
//! and non-manifold parts) and the project's own (teapot, rock, terrain, wine glass). Each bakes
//! exactly (the log map per texel) and with `auto`, without a panic and in bounded time, and
//! `auto`'s warp is held to the exact map: within its tolerance on the smooth surfaces and the
//! shared models.

mod common;

use std::path::PathBuf;

use glam::DVec3;
use isodecal::engine::geodesic::Mapping;
use isodecal::engine::import::gltf_scene;
use isodecal::engine::network::Network;
use isodecal::engine::pipeline::auto::{AutoSettings, bake_decal_auto};
use isodecal::engine::pipeline::{BakeControl, Method, PreparedScene, bake_decal_mapped};

/// A wrapped frame looking along −z at the middle of the model (down −y when `from_above`),
/// `fraction` of its extent wide.
fn frame_on(
    prepared: &PreparedScene,
    fraction: f64,
    from_above: bool,
) -> isodecal::engine::frame::Frame {
    let (lo, hi) = prepared.scene.bounds();
    let center = (lo + hi) * 0.5;
    let extent = (hi - lo).length();
    let (view, up) = if from_above {
        (DVec3::NEG_Y, DVec3::NEG_Z)
    } else {
        (DVec3::NEG_Z, DVec3::Y)
    };
    common::frame(
        (center - view * extent).to_array(),
        view.to_array(),
        up.to_array(),
        [fraction * extent, 0.7 * fraction * extent],
    )
}

/// The largest and 99th-percentile error of `auto` against the exact log map, frame fractions,
/// over the material it covers most; whether `auto` met its tolerance.
fn bake(path: PathBuf, fraction: f64, from_above: bool) -> (f64, f64, bool) {
    let prepared = PreparedScene::new(gltf_scene::scene(&path).expect("model loads"));
    let frame = frame_on(&prepared, fraction, from_above);
    let placement = (&frame, Mapping::Wrapped);
    let network = Network::uniform(2, 2).expect("network");
    let exact = bake_decal_mapped(
        &prepared,
        placement,
        &network,
        Method::Exact,
        512,
        BakeControl::full(),
    )
    .expect("exact bake");
    let covered: usize = exact.materials.iter().map(|m| m.texels_covered).sum();
    assert!(covered > 500, "{}: {covered} texels", path.display());
    let settings = AutoSettings {
        mapping: Mapping::Wrapped,
        ..AutoSettings::default()
    };
    let (auto, outcome) =
        bake_decal_auto(&prepared, &frame, settings, 512, BakeControl::full()).expect("auto");
    let m = auto
        .materials
        .iter()
        .max_by_key(|m| m.texels_covered)
        .expect("a material");
    println!(
        "{}: exact {covered} texels; auto {} {} texels, max {:.2e} p99 {:.2e}, met {}",
        path.display(),
        outcome.network.label(),
        m.texels_covered,
        m.error.max,
        m.error.p99,
        outcome.met
    );
    assert!(m.error.max.is_finite());
    (m.error.max, m.error.p99, outcome.met)
}

fn asset(name: &str) -> PathBuf {
    common::repo().join("assets").join(name)
}

#[test]
fn smooth_models_meet_the_tolerance() {
    for (path, fraction) in [
        (asset("wineglass.glb"), 0.3),
        (asset("teapot.glb"), 0.25),
        (asset("rock.glb"), 0.2),
    ] {
        let (max, _, met) = bake(path, fraction, false);
        assert!(met && max <= 1e-3, "{max}");
    }
}

#[test]
fn shared_models_bake_wrapped() {
    for (name, fraction) in [("duck.glb", 0.4), ("can.glb", 0.25), ("car.glb", 0.15)] {
        let Some(path) = common::shared_model(name) else {
            return;
        };
        let (max, _, met) = bake(path, fraction, false);
        assert!(met && max <= 1e-3, "{name}: max {max}");
    }
}

/// The terrain's log map tears at the cut loci of its ridges and its UV atlas is hundreds of
/// small charts: `auto` runs out of curves there (measured p99 6.5e-2), the exact method is the
/// one to use. Held here to what it reaches, so that it gets no worse.
#[test]
fn rough_terrain_bakes_wrapped() {
    let (_, p99, met) = bake(asset("terrain.glb"), 0.3, true);
    assert!(!met && p99 < 0.08, "p99 {p99}");
}
