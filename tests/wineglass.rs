//! The paper's comparison on the wine glass, decal across the neck: an 8×8 and a 4×32 network
//! against the naive mapping (no pre-warp). The 4×32 error is below the 8×8 error, as the paper
//! reports.

mod common;

use isodecal::engine::frame::Frame;
use isodecal::engine::import::gltf_scene;
use isodecal::engine::isometry::ErrorStats;
use isodecal::engine::network::Network;
use isodecal::engine::pipeline::{PreparedScene, bake_decal};
use isodecal::project;

#[test]
fn four_by_thirty_two_beats_eight_by_eight_and_both_beat_the_naive_mapping() {
    let path = common::repo().join("projects/wineglass.ron");
    let p = project::load(&path).expect("default project");
    let decal = &p.decals[0];
    let scene = gltf_scene::scene(&project::Project::resolve(&path, &p.model)).expect("glass");
    let prepared = PreparedScene::new(scene);
    let frame = Frame::new(&decal.frame_spec()).expect("frame");
    let decal_px = 512.0;
    let mut rows: Vec<(String, ErrorStats)> = Vec::new();
    let mut naive = ErrorStats::default();
    for net in ["8x8", "4x32"] {
        let bake = bake_decal(
            &prepared,
            &frame,
            &Network::parse(net).expect("net"),
            decal.method,
            p.resolution,
        )
        .expect("bake");
        let m = &bake.materials[0];
        assert!(m.texels_covered > 50_000);
        naive = m.naive_error;
        rows.push((net.into(), m.error));
    }
    rows.push(("naive".into(), naive));
    println!("wine glass, decal across the neck (frame fractions; decal pixels at {decal_px} px):");
    println!(
        "{:>8} {:>10} {:>10} {:>10} {:>9}",
        "network", "max", "p99", "rms", "max px"
    );
    for (name, e) in &rows {
        println!(
            "{name:>8} {:>10.3e} {:>10.3e} {:>10.3e} {:>9.2}",
            e.max,
            e.p99,
            e.rms,
            e.max * decal_px
        );
    }
    let (e8, e32, en) = (rows[0].1, rows[1].1, rows[2].1);
    assert!(
        e32.max < e8.max && e32.rms < e8.rms,
        "4x32 {e32:?} vs 8x8 {e8:?}"
    );
    assert!(
        e8.max * 20.0 < en.max,
        "the pre-warp must beat the naive mapping by far: {e8:?} vs {en:?}"
    );
}
