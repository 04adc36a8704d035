//! The paper's wine glass: a surface of revolution of a smooth profile (foot, stem, bowl),
//! with UV = (angle, profile parameter).
//!
//! The profile is a clamped uniform cubic B-spline in (radius, height). u = angle / 2π grows
//! left to right across the front (the +z side, seen looking along −z), with the seam at the back; v = 1 − t runs from
//! the rim (top of the texture) down to the foot.

use std::f64::consts::TAU;

use glam::{DVec2, DVec3};

use super::glb_writer::MeshData;
use crate::engine::scene::{Material, Scene, Texture};

/// Control points (radius, height) of the profile, foot rim first.
const PROFILE: [[f64; 2]; 12] = [
    [0.95, 0.0],
    [0.95, 0.05],
    [0.55, 0.08],
    [0.12, 0.14],
    [0.075, 0.35],
    [0.07, 0.7],
    [0.075, 1.0],
    [0.16, 1.22],
    [0.62, 1.38],
    [0.92, 1.85],
    [0.9, 2.4],
    [0.78, 2.85],
];

/// The profile point and its derivative at t ∈ [0, 1].
pub fn profile(t: f64) -> (DVec2, DVec2) {
    let n = PROFILE.len();
    let spans = (n - 3) as f64;
    let x = t.clamp(0.0, 1.0) * spans;
    let k = (x.floor() as usize).min(n - 4);
    let f = x - k as f64;
    // Clamped knots: the first and last spans use the open-uniform basis via repeated end points.
    let p = |i: isize| {
        let i = i.clamp(0, n as isize - 1) as usize;
        DVec2::from_array(PROFILE[i])
    };
    let ki = k as isize;
    let (p0, p1, p2, p3) = (p(ki), p(ki + 1), p(ki + 2), p(ki + 3));
    let b = [
        (1.0 - f).powi(3) / 6.0,
        (3.0 * f.powi(3) - 6.0 * f * f + 4.0) / 6.0,
        (-3.0 * f.powi(3) + 3.0 * f * f + 3.0 * f + 1.0) / 6.0,
        f.powi(3) / 6.0,
    ];
    let db = [
        -(1.0 - f).powi(2) / 2.0,
        (3.0 * f * f - 4.0 * f) / 2.0,
        (-3.0 * f * f + 2.0 * f + 1.0) / 2.0,
        f * f / 2.0,
    ];
    let point = p0 * b[0] + p1 * b[1] + p2 * b[2] + p3 * b[3];
    let deriv = (p0 * db[0] + p1 * db[1] + p2 * db[2] + p3 * db[3]) * spans;
    (point, deriv)
}

/// The surface point at texture coordinates (u, v), and its unit outward normal.
pub fn surface(u: f64, v: f64) -> (DVec3, DVec3) {
    let (pr, dpr) = profile(1.0 - v);
    let (s, c) = (TAU * u).sin_cos();
    let point = DVec3::new(-pr.x * s, pr.y, -pr.x * c);
    // Outward: the profile's normal (dy, -dr) turned around the axis.
    let radial = DVec3::new(-s, 0.0, -c);
    let normal = (radial * dpr.y - DVec3::Y * dpr.x).normalize_or_zero();
    (point, normal)
}

/// A tessellation with `around × along` quads.
pub fn mesh(around: usize, along: usize) -> MeshData {
    let mut positions = Vec::with_capacity((around + 1) * (along + 1));
    let mut normals = Vec::with_capacity(positions.capacity());
    let mut uvs = Vec::with_capacity(positions.capacity());
    for j in 0..=along {
        let v = j as f64 / along as f64;
        for i in 0..=around {
            let u = i as f64 / around as f64;
            let (p, n) = surface(u, v);
            positions.push(p.as_vec3().to_array());
            normals.push(n.as_vec3().to_array());
            uvs.push([u as f32, v as f32]);
        }
    }
    let row = around as u32 + 1;
    let mut indices = Vec::with_capacity(around * along * 6);
    for j in 0..along as u32 {
        for i in 0..around as u32 {
            let a = j * row + i;
            let (b, c, d) = (a + 1, a + row, a + row + 1);
            indices.extend_from_slice(&[a, c, b, b, c, d]);
        }
    }
    MeshData {
        name: "wineglass".into(),
        positions,
        normals,
        uvs,
        tangents: Vec::new(),
        indices,
        material: 0,
    }
}

/// The wine glass tessellated `around × along` as a scene (no file), one material with a plain
/// texture of `texels²`: finer glasses for benchmarks and accuracy tests.
pub fn scene(around: usize, along: usize, texels: u32) -> Scene {
    let m = mesh(around, along);
    let mut scene = Scene::default();
    scene.materials.push(Material {
        name: "glass".into(),
        base_color_factor: [1.0; 4],
        texture: Some(Texture::filled(texels, texels, [0.8, 0.82, 0.85, 1.0])),
        maps: Default::default(),
    });
    let positions: Vec<DVec3> = m
        .positions
        .iter()
        .map(|p| DVec3::from_array(p.map(f64::from)))
        .collect();
    let uvs: Vec<DVec2> = m
        .uvs
        .iter()
        .map(|t| DVec2::new(f64::from(t[0]), f64::from(t[1])))
        .collect();
    let tris: Vec<[u32; 3]> = m
        .indices
        .chunks_exact(3)
        .map(|c| [c[0], c[1], c[2]])
        .collect();
    scene.push_mesh(&positions, &uvs, &tris, 0);
    scene.compute_missing_normals();
    scene
}
