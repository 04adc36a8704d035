//! The warp's accuracy where the answer is known: a plane (the exact map is affine, so the warp
//! must be exact) and a developable cylinder (error falls as the network refines; the exact
//! method agrees with the analytic surface to half a texel).

mod common;

use std::f64::consts::PI;

use glam::DVec3;
use isodecal::engine::network::Network;
use isodecal::engine::pipeline::{Method, PreparedScene, bake_decal};

#[test]
fn plane_is_reproduced_exactly_with_a_2x2_network() {
    // A tilted plane with an affine but sheared UV layout, seen obliquely.
    let o = DVec3::new(0.2, -0.1, 0.3);
    let a = DVec3::new(2.0, 0.3, -0.4);
    let b = DVec3::new(0.5, 1.8, 0.6);
    // 256² is solved texel by texel; 2048² on every third texel, interpolated.
    for texels in [256, 2048] {
        let scene = common::grid_scene(6, 5, texels, |u, v| o + a * u + b * v);
        let prepared = PreparedScene::new(scene);
        let center = o + a * 0.5 + b * 0.5;
        let normal = a.cross(b).normalize();
        let view = (-normal + DVec3::new(0.25, -0.1, 0.05)).normalize();
        let frame = common::frame(
            (center - view * 2.0).to_array(),
            view.to_array(),
            b.normalize().to_array(),
            [1.1, 0.9],
        );
        let network = Network::uniform(2, 2).expect("network");
        let bake = bake_decal(&prepared, &frame, &network, Method::Warp, texels).expect("bake");
        let m = &bake.materials[0];
        println!(
            "plane 2x2 at {texels}²: {} texels, error max {:.3e} rms {:.3e}",
            m.texels_covered, m.error.max, m.error.rms
        );
        assert!(
            m.texels_covered as f64 > 0.08 * f64::from(texels * texels),
            "covers {} texels",
            m.texels_covered
        );
        assert!(
            m.error.max <= 1e-4,
            "max isometry error {:.3e}",
            m.error.max
        );
        // The naive placement is exact too on an affine layout: both must agree it is a plane.
        assert!(m.naive_error.max < 1e-9);
    }
}

const RADIUS: f64 = 1.0;
const HEIGHT: f64 = 2.0;
const TEXELS: u32 = 512;

fn cylinder_point(u: f64, v: f64) -> DVec3 {
    let t = 2.0 * PI * u;
    DVec3::new(-RADIUS * t.sin(), HEIGHT * (0.5 - v), -RADIUS * t.cos())
}

fn cylinder() -> PreparedScene {
    PreparedScene::new(common::grid_scene(720, 8, TEXELS, cylinder_point))
}

fn side_frame() -> isodecal::engine::frame::Frame {
    common::frame(
        [0.0, 0.0, 3.0],
        [0.0, 0.0, -1.0],
        [0.0, 1.0, 0.0],
        [1.6, 1.2],
    )
}

#[test]
fn cylinder_error_falls_as_the_network_refines() {
    let prepared = cylinder();
    let frame = side_frame();
    let mut errors = Vec::new();
    for n in [4, 8, 16] {
        let bake = bake_decal(
            &prepared,
            &frame,
            &Network::uniform(n, n).expect("network"),
            Method::Warp,
            TEXELS,
        )
        .expect("bake");
        let m = &bake.materials[0];
        println!(
            "cylinder {n}x{n}: {} texels, max {:.3e} p99 {:.3e} rms {:.3e}",
            m.texels_covered, m.error.max, m.error.p99, m.error.rms
        );
        errors.push(m.error);
    }
    assert!(
        errors[0].max > errors[1].max && errors[1].max > errors[2].max,
        "{errors:?}"
    );
    assert!(
        errors[0].rms > errors[1].rms && errors[1].rms > errors[2].rms,
        "{errors:?}"
    );
}

#[test]
fn exact_method_matches_the_analytic_cylinder_within_half_a_texel() {
    let prepared = cylinder();
    let frame = side_frame();
    let bake = bake_decal(
        &prepared,
        &frame,
        &Network::uniform(2, 2).expect("network"),
        Method::Exact,
        TEXELS,
    )
    .expect("bake");
    let m = &bake.materials[0];
    let fp = &m.footprint;
    let mut worst_texels: f64 = 0.0;
    for (k, s) in fp.samples.iter().enumerate() {
        if !m.covered[k] {
            continue;
        }
        let (i, j) = fp.texel_xy(s.texel);
        let (u, v) = (
            (f64::from(i) + 0.5) / f64::from(TEXELS),
            (f64::from(j) + 0.5) / f64::from(TEXELS),
        );
        let analytic = frame.frame_coords(cylinder_point(u, v));
        let d = m.map[k].expect("mapped") - analytic;
        // In texels: world distance over the world size of one texel along each axis.
        let du = d.x * frame.width / (2.0 * PI * RADIUS / f64::from(TEXELS));
        let dv = d.y * frame.height / (HEIGHT / f64::from(TEXELS));
        worst_texels = worst_texels.max(du.hypot(dv));
    }
    println!(
        "exact vs analytic cylinder: {} texels, worst {worst_texels:.3} texel",
        m.texels_covered
    );
    assert!(m.texels_covered > 10_000);
    assert!(worst_texels <= 0.5, "worst {worst_texels} texel");
}

#[test]
fn preview_bakes_at_reduced_detail_and_a_cancelled_bake_stops() {
    use isodecal::engine::error::Error;
    use isodecal::engine::pipeline::{BakeControl, Detail, bake_decal_under};
    let prepared = cylinder();
    let frame = side_frame();
    let network = Network::uniform(8, 8).expect("network");
    let full = bake_decal(&prepared, &frame, &network, Method::Warp, TEXELS).expect("bake");
    let control = BakeControl {
        detail: Detail::Preview(128),
        cancelled: &|| false,
        progress: &|_| {},
    };
    let preview = bake_decal_under(&prepared, &frame, &network, Method::Warp, TEXELS, control)
        .expect("preview");
    let (f, p) = (&full.materials[0], &preview.materials[0]);
    println!(
        "cylinder 8x8 full {}²: {} texels, max {:.3e}; preview {}²: {} texels, max {:.3e}",
        f.footprint.width,
        f.texels_covered,
        f.error.max,
        p.footprint.width,
        p.texels_covered,
        p.error.max
    );
    assert_eq!((p.footprint.width, p.footprint.height), (128, 128));
    let ratio = f.texels_covered as f64 / p.texels_covered as f64;
    assert!((ratio - 16.0).abs() < 2.0, "texel ratio {ratio}");
    // The preview's map is still the warp of the same curves: close to the full one.
    assert!(p.error.max < 2.0 * f.error.max + 1e-3, "{:?}", p.error);
    let stop = BakeControl {
        detail: Detail::Full,
        cancelled: &|| true,
        progress: &|_| {},
    };
    assert!(matches!(
        bake_decal_under(&prepared, &frame, &network, Method::Warp, TEXELS, stop),
        Err(Error::Cancelled)
    ));
}
