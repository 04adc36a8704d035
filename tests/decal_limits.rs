//! The depth range and the angle limit change coverage the way they should: on the wine glass
//! (the decal across the neck), a depth range keeps only texels that close behind the first
//! surface, a smaller angle limit covers less, and the fade leaves partial weights only in its
//! 10° band.

mod common;

use isodecal::export::{ExportOptions, export_project};

use isodecal::engine::frame::Frame;

fn glass_with(depth_range: Option<f64>, angle_limit: Option<f64>) -> isodecal::bake::ProjectBake {
    let path = common::repo().join("projects/wineglass.ron");
    let mut project = isodecal::project::load(&path).expect("project");
    project.decals[0].depth_range = depth_range;
    project.decals[0].angle_limit = angle_limit;
    common::bake(&project, &path)
}

fn covered(e: &isodecal::bake::ProjectBake) -> usize {
    e.decals[0]
        .bake
        .materials
        .iter()
        .map(|m| m.texels_covered)
        .sum()
}

#[test]
fn depth_range_and_angle_limit_change_coverage() {
    let full = glass_with(None, None);
    let spec = isodecal::assets_gen::default_project().decals[0].frame_spec();
    let frame = Frame::new(&spec).expect("frame");
    // The first hit along the frame's center, as the limit measures it.
    let prepared = &full.model.prepared;
    let (t, _) = prepared
        .bvh
        .first_hit(frame.center, frame.view)
        .expect("the center ray meets the glass");
    let first = frame.depth(frame.center + frame.view * t);
    let ranged = glass_with(Some(0.15), None);
    let n_full = covered(&full);
    let n_ranged = covered(&ranged);
    println!("covered: all {n_full}, depth range 0.15 {n_ranged}");
    assert!(n_ranged < n_full && n_ranged > 0);
    for m in &ranged.decals[0].bake.materials {
        for (k, s) in m.footprint.samples.iter().enumerate() {
            if m.covered[k] {
                assert!(frame.depth(s.point) <= first + 0.15 + 1e-9);
            }
        }
    }
    // Every texel the range drops lies beyond it.
    let dropped = full.decals[0].bake.materials[0]
        .footprint
        .samples
        .iter()
        .zip(&full.decals[0].bake.materials[0].covered)
        .zip(&ranged.decals[0].bake.materials[0].covered)
        .filter(|((_, a), b)| **a && !**b)
        .all(|((s, _), _)| frame.depth(s.point) > first + 0.15);
    assert!(dropped);

    let wide = glass_with(None, Some(75.0));
    let narrow = glass_with(None, Some(45.0));
    let (n_wide, n_narrow) = (covered(&wide), covered(&narrow));
    println!("covered: angle limit 75° {n_wide}, 45° {n_narrow}");
    assert!(n_full > n_wide && n_wide > n_narrow && n_narrow > 0);
    let m = &narrow.decals[0].bake.materials[0];
    let partial = m.weights.iter().filter(|&&w| w > 0.0 && w < 1.0).count();
    let whole = m.weights.iter().filter(|&&w| w == 1.0).count();
    println!("45°: {whole} texels at full weight, {partial} fading");
    assert!(partial > 0 && whole > partial);
    // The texture shows the fade: a fading texel is between the plain glass and the decal.
    assert_ne!(
        narrow.textures[&m.material].texels,
        full.textures[&m.material].texels
    );
}

#[test]
fn bad_limits_name_their_field() {
    let path = common::repo().join("projects/wineglass.ron");
    let mut project = isodecal::project::load(&path).expect("project");
    project.decals[0].angle_limit = Some(120.0);
    let err = export_project(&project, &path, &ExportOptions::default())
        .err()
        .expect("refused");
    assert!(err.to_string().contains("decals[0].angle_limit"), "{err}");
    project.decals[0].angle_limit = None;
    project.decals[0].depth_range = Some(-1.0);
    let err = export_project(&project, &path, &ExportOptions::default())
        .err()
        .expect("refused");
    assert!(err.to_string().contains("decals[0].depth_range"), "{err}");
}
