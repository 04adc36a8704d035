//! The log map against surfaces whose geodesics are known: a prism (the unrolled strip), a
//! pyramid frustum (its development) and a UV sphere (the sphere's own log map, to what its
//! facets allow). Every mesh has its seam split, so the walk must weld it.

use std::f64::consts::PI;

use glam::{DVec2, DVec3};

use super::WrappedMap;
use super::mesh_edges::MeshEdges;
use crate::engine::frame::{Frame, FrameSpec};
use crate::engine::pipeline::PreparedScene;
use crate::engine::scene::{Material, Scene};

/// A surface of revolution about y: `around` facets, `along` rings, radius and height per
/// ring parameter; the seam's vertices duplicated (u = 0 and u = 1).
fn revolved(around: usize, along: usize, ring: impl Fn(f64) -> (f64, f64)) -> Scene {
    let (mut positions, mut uvs) = (Vec::new(), Vec::new());
    for j in 0..=along {
        let v = j as f64 / along as f64;
        let (r, y) = ring(v);
        for i in 0..=around {
            let u = i as f64 / around as f64;
            // The seam's two columns at the very same points (sin 2π is not 0 in floats).
            let phi = 2.0 * PI * (i % around) as f64 / around as f64;
            positions.push(DVec3::new(r * phi.sin(), y, r * phi.cos()));
            uvs.push(DVec2::new(u, v));
        }
    }
    let row = around as u32 + 1;
    let mut tris = Vec::new();
    for j in 0..along as u32 {
        for i in 0..around as u32 {
            let a = j * row + i;
            tris.push([a, a + 1, a + row]);
            tris.push([a + 1, a + row + 1, a + row]);
        }
    }
    let mut scene = Scene::default();
    scene
        .materials
        .push(Material::plain("surface", [1.0; 4], None));
    scene.push_mesh(&positions, &uvs, &tris, 0);
    scene.compute_missing_normals();
    scene
}

fn map_of(scene: Scene, frame: &Frame) -> (PreparedScene, WrappedMap) {
    let prepared = PreparedScene::new(scene);
    let edges = MeshEdges::new(&prepared.scene, &prepared.welded);
    let map = WrappedMap::new(
        &prepared.scene,
        &prepared.bvh,
        &prepared.welded,
        &edges,
        frame,
        &[],
    )
    .expect("anchor");
    (prepared, map)
}

fn frame(center: [f64; 3], size: [f64; 2]) -> Frame {
    Frame::new(&FrameSpec {
        center,
        view: [0.0, 0.0, -1.0],
        up: [0.0, 1.0, 0.0],
        size,
    })
    .expect("frame")
}

/// Points spread over every triangle the walk reached (three per triangle), with their
/// triangle.
fn points(prepared: &PreparedScene, map: &WrappedMap) -> Vec<(u32, DVec3)> {
    map.triangles()
        .flat_map(|t| {
            let c = prepared.scene.corners(t as usize);
            [[0.6, 0.2, 0.2], [0.2, 0.6, 0.2], [0.2, 0.2, 0.6]]
                .map(|w| (t, c[0] * w[0] + c[1] * w[1] + c[2] * w[2]))
        })
        .collect()
}

/// Position along a regular polygon's perimeter (radius `r`, `n` sides, vertex 0 at angle 0)
/// of a point on it, from vertex 0 toward growing angle.
fn perimeter(p: DVec3, r: f64, n: usize) -> f64 {
    let phi = p.x.atan2(p.z).rem_euclid(2.0 * PI);
    let side = 2.0 * r * (PI / n as f64).sin();
    let i = ((phi / (2.0 * PI) * n as f64).floor() as usize).min(n - 1);
    let a = 2.0 * PI * i as f64 / n as f64;
    let v = DVec3::new(r * a.sin(), p.y, r * a.cos());
    i as f64 * side + (DVec2::new(p.x, p.z) - DVec2::new(v.x, v.z)).length()
}

#[test]
fn prism_log_map_is_the_unrolled_strip_round_the_back() {
    let n = 48;
    let scene = revolved(n, 8, |v| (1.0, 4.0 * v - 2.0));
    // Wider than half the circumference (6.28): the walk goes round the back.
    let f = frame([0.13, 0.2, 5.0], [5.6, 2.0]);
    let (prepared, map) = map_of(scene, &f);
    let c = map.anchor.point;
    assert!((map.anchor.normal - DVec3::Z).length() < 0.1);
    let total = 2.0 * n as f64 * (PI / n as f64).sin();
    let (mut worst, mut behind) = (0.0f64, 0);
    for (t, p) in points(&prepared, &map) {
        let Some(q) = map.log_map(&prepared.scene, t, p) else {
            continue;
        };
        let mut along = perimeter(p, 1.0, n) - perimeter(c, 1.0, n);
        along -= total * (along / total).round();
        let want = DVec2::new(along, p.y - c.y);
        if want.length() < 0.45 * f.width.hypot(f.height) {
            worst = worst.max((q - want).length());
            behind += usize::from(p.z < -0.5);
        }
    }
    assert!(worst < 1e-9, "largest difference {worst}");
    assert!(behind > 100, "{behind} points behind the cylinder");
    assert!(!map.truncated);
}

#[test]
fn frustum_log_map_is_its_development() {
    let n = 40;
    // Radius 1.5 at y = −1 to 0.9 at y = 1: a frustum of the pyramid with apex at y = 4.
    let scene = revolved(n, 12, |v| (1.5 - 0.6 * v, 2.0 * v - 1.0));
    let f = frame([0.05, 0.1, 5.0], [2.2, 1.2]);
    let (prepared, map) = map_of(scene, &f);
    let apex = DVec3::new(0.0, 4.0, 0.0);
    let base = |i: usize| {
        let a = 2.0 * PI * i as f64 / n as f64;
        DVec3::new(1.5 * a.sin(), -1.0, 1.5 * a.cos())
    };
    let fan = (base(0) - apex).angle_between(base(1) - apex);
    // The pyramid's faces laid side by side round the apex.
    let develop = |p: DVec3| {
        let phi = p.x.atan2(p.z).rem_euclid(2.0 * PI);
        let i = ((phi / (2.0 * PI) * n as f64).floor() as usize).min(n - 1);
        let d = p - apex;
        let psi = i as f64 * fan + (base(i) - apex).angle_between(d);
        DVec2::new(psi.cos(), psi.sin()) * d.length()
    };
    let c = map.anchor.point;
    let e = 1e-4;
    let dr = (develop(c + map.anchor.right * e) - develop(c)) / e;
    let du = (develop(c + map.anchor.up * e) - develop(c)) / e;
    let mut worst = 0.0f64;
    let mut count = 0;
    for (t, p) in points(&prepared, &map) {
        let Some(q) = map.log_map(&prepared.scene, t, p) else {
            continue;
        };
        let d = develop(p) - develop(c);
        let want = DVec2::new(d.dot(dr), d.dot(du));
        if want.length() < 0.45 * f.width.hypot(f.height) {
            worst = worst.max((q - want).length());
            count += 1;
        }
    }
    assert!(count > 200, "{count}");
    // The development's axes are a finite difference (1e-4): agreement to about 1e-8.
    assert!(worst < 1e-6, "largest difference {worst}");
}

#[test]
fn sphere_log_map_is_the_spheres_within_its_facets() {
    // Poles of zero-area triangles, seams split: the walk must weld and skip them.
    // (1.6 rad of it: rings of 384 facets.)
    let scene = revolved(384, 192, |v| ((PI * v).sin(), (PI * v).cos()));
    let f = frame([0.1, 0.15, 5.0], [1.0, 1.0]);
    let (prepared, map) = map_of(scene, &f);
    let c = map.anchor.point;
    let n = c.normalize();
    // The mesh's axes laid on the sphere's tangent plane (the facet's normal differs).
    let right = (map.anchor.right - n * n.dot(map.anchor.right)).normalize();
    let up = n.cross(right);
    let mut worst = 0.0f64;
    let (mut at, mut wq, mut wantq) = (DVec3::ZERO, DVec2::ZERO, DVec2::ZERO);
    for (t, p) in points(&prepared, &map) {
        let Some(q) = map.log_map(&prepared.scene, t, p) else {
            continue;
        };
        let s = p.normalize();
        let angle = n.angle_between(s);
        let dir = (s - n * n.dot(s)).normalize_or_zero();
        let want = DVec2::new(dir.dot(right), dir.dot(up)) * angle;
        if want.length() < 0.45 * f.width.hypot(f.height) {
            let e = (q - want).length() / f.width;
            if e > worst {
                worst = e;
                at = p;
                wq = q;
                wantq = want;
            }
        }
    }
    // The facets' own geodesics differ from the sphere's by O(h): 2.4e-3 at 192 × 96.
    assert!(
        worst < 1.5e-3,
        "largest difference {worst} frame widths at {at:?}: {wq} for {wantq}"
    );
    assert!(!map.truncated);
}
