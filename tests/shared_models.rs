//! Real models from `../shared/models` (skipped when that folder is absent): an export covers
//! texels, its error is finite and falls with a finer network, and texture space the model
//! reuses is reported (the duck's mirrored halves, the car's tiled UVs) where it exists only.

mod common;

use glam::DVec3;
use isodecal::engine::import::gltf_scene;
use isodecal::engine::network::Network;
use isodecal::engine::pipeline::{Method, PreparedScene, bake_decal};

/// A frame looking along `view` at the middle of the model, `fraction` of its extent wide.
fn frame_on(
    prepared: &PreparedScene,
    view: DVec3,
    fraction: f64,
) -> isodecal::engine::frame::Frame {
    let (lo, hi) = prepared.scene.bounds();
    let center = (lo + hi) * 0.5;
    let extent = (hi - lo).length();
    let size = fraction * extent;
    common::frame(
        (center - view * extent).to_array(),
        view.to_array(),
        [0.0, 1.0, 0.0],
        [size, size],
    )
}

struct Outcome {
    texels: usize,
    max: [f64; 2],
    rms: [f64; 2],
    shared: f64,
}

fn run(name: &str, view: DVec3, fraction: f64, resolution: u32) -> Option<Outcome> {
    let path = common::shared_model(name)?;
    let prepared = PreparedScene::new(gltf_scene::scene(&path).expect("model loads"));
    let frame = frame_on(&prepared, view, fraction);
    let mut max = [0.0; 2];
    let mut rms = [0.0; 2];
    let mut texels = 0;
    let mut shared = 0.0;
    let mut material = None;
    for (k, n) in [4, 12].into_iter().enumerate() {
        let bake = bake_decal(
            &prepared,
            &frame,
            &Network::uniform(n, n).expect("network"),
            Method::Warp,
            resolution,
        )
        .expect("bake");
        // The material the coarse network covers most, followed to the fine network.
        let m = match material {
            None => bake
                .materials
                .iter()
                .max_by_key(|m| m.texels_covered)
                .expect("a material"),
            Some(i) => bake
                .materials
                .iter()
                .find(|m| m.material == i)
                .expect("the same material"),
        };
        material = Some(m.material);
        println!(
            "{name} {n}x{n}: material {} {} texels ({} constrained), max {:.3e} p99 {:.3e} rms {:.3e}, shared {:.1}%, warnings {:?}",
            m.material,
            m.texels_covered,
            m.constrained,
            m.error.max,
            m.error.p99,
            m.error.rms,
            100.0 * m.shared_fraction,
            m.warnings
        );
        assert!(m.error.max.is_finite() && m.error.rms.is_finite());
        max[k] = m.error.max;
        rms[k] = m.error.rms;
        texels = m.texels_covered;
        shared = m.shared_fraction;
    }
    Some(Outcome {
        texels,
        max,
        rms,
        shared,
    })
}

#[test]
fn duck() {
    let Some(o) = run("duck.glb", DVec3::new(0.0, 0.0, -1.0), 0.5, 512) else {
        return;
    };
    assert!(o.texels > 1000);
    assert!(o.rms[1] < o.rms[0], "rms {:?}", o.rms);
    assert!(
        o.shared > 0.5,
        "the duck's halves share their texels: {}",
        o.shared
    );
}

#[test]
fn can() {
    let Some(o) = run("can.glb", DVec3::new(0.0, 0.0, -1.0), 0.25, 512) else {
        return;
    };
    assert!(o.texels > 1000);
    assert!(
        o.max[1] < o.max[0] && o.rms[1] < o.rms[0],
        "max {:?} rms {:?}",
        o.max,
        o.rms
    );
    assert!(o.shared < 0.01, "the can's layout is unique: {}", o.shared);
}

#[test]
fn car() {
    let Some(o) = run("car.glb", DVec3::new(0.0, 0.0, -1.0), 0.15, 512) else {
        return;
    };
    assert!(o.texels > 100);
    assert!(o.rms[1] < o.rms[0], "rms {:?}", o.rms);
    assert!(
        o.shared > 0.5,
        "the car's tiled UVs repeat the decal: {}",
        o.shared
    );
}
