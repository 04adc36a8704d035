//! Rough, scanned-looking models: a rock (an icosphere displaced by fractal noise, its vertices
//! jittered so the triangulation is irregular) and a height-field terrain (jittered grid, random
//! diagonals). Both get an automatic atlas of many small charts from the unique-layout code, as a
//! photogrammetry app would give them, so a decal's footprint spreads over a dozen charts.

use std::collections::HashMap;

use glam::{DVec2, DVec3};

use super::glb_writer::MeshData;
use crate::engine::network::NetworkSpec;
use crate::engine::texels::unique_layout::unwrap_meshes;
use crate::project::{DecalSpec, PROJECT_VERSION, Project};

/// Texels a side of the rough models' atlases.
pub const ATLAS_SIDE: u32 = 1024;

/// A deterministic hash of integers to [0, 1).
fn hash(mut x: u64) -> f64 {
    x ^= x >> 33;
    x = x.wrapping_mul(0xff51_afd7_ed55_8ccd);
    x ^= x >> 33;
    x = x.wrapping_mul(0xc4ce_b9fe_1a85_ec53);
    x ^= x >> 33;
    (x >> 11) as f64 / (1u64 << 53) as f64
}

fn lattice(i: i64, j: i64, k: i64, seed: u64) -> f64 {
    let key = (i as u64).wrapping_mul(0x9e37_79b9_7f4a_7c15)
        ^ (j as u64).wrapping_mul(0xc2b2_ae3d_27d4_eb4f)
        ^ (k as u64).wrapping_mul(0x1656_67b1_9e37_79f9)
        ^ seed;
    hash(key) * 2.0 - 1.0
}

/// Value noise in [-1, 1] with a quintic fade (smooth to the second derivative).
fn value_noise(p: DVec3, seed: u64) -> f64 {
    let f = p.floor();
    let t = p - f;
    let fade = |x: f64| x * x * x * (x * (x * 6.0 - 15.0) + 10.0);
    let (u, v, w) = (fade(t.x), fade(t.y), fade(t.z));
    let (i, j, k) = (f.x as i64, f.y as i64, f.z as i64);
    let lerp = |a: f64, b: f64, t: f64| a + (b - a) * t;
    let c = |di: i64, dj: i64, dk: i64| lattice(i + di, j + dj, k + dk, seed);
    let x00 = lerp(c(0, 0, 0), c(1, 0, 0), u);
    let x10 = lerp(c(0, 1, 0), c(1, 1, 0), u);
    let x01 = lerp(c(0, 0, 1), c(1, 0, 1), u);
    let x11 = lerp(c(0, 1, 1), c(1, 1, 1), u);
    lerp(lerp(x00, x10, v), lerp(x01, x11, v), w)
}

/// Fractal noise: `octaves` of value noise, each twice the frequency and half the amplitude.
fn fbm(p: DVec3, octaves: u32, seed: u64) -> f64 {
    let (mut sum, mut amp, mut freq) = (0.0, 0.5, 1.0);
    for o in 0..octaves {
        sum += amp * value_noise(p * freq, seed.wrapping_add(u64::from(o)));
        amp *= 0.5;
        freq *= 2.0;
    }
    sum
}

/// A unit icosahedron subdivided `levels` times (20·4^levels triangles), on the unit sphere.
fn icosphere(levels: u32) -> (Vec<DVec3>, Vec<[u32; 3]>) {
    let g = (1.0 + 5f64.sqrt()) / 2.0;
    let mut points: Vec<DVec3> = [
        (-1.0, g, 0.0),
        (1.0, g, 0.0),
        (-1.0, -g, 0.0),
        (1.0, -g, 0.0),
        (0.0, -1.0, g),
        (0.0, 1.0, g),
        (0.0, -1.0, -g),
        (0.0, 1.0, -g),
        (g, 0.0, -1.0),
        (g, 0.0, 1.0),
        (-g, 0.0, -1.0),
        (-g, 0.0, 1.0),
    ]
    .iter()
    .map(|&(x, y, z)| DVec3::new(x, y, z).normalize())
    .collect();
    let mut tris: Vec<[u32; 3]> = vec![
        [0, 11, 5],
        [0, 5, 1],
        [0, 1, 7],
        [0, 7, 10],
        [0, 10, 11],
        [1, 5, 9],
        [5, 11, 4],
        [11, 10, 2],
        [10, 7, 6],
        [7, 1, 8],
        [3, 9, 4],
        [3, 4, 2],
        [3, 2, 6],
        [3, 6, 8],
        [3, 8, 9],
        [4, 9, 5],
        [2, 4, 11],
        [6, 2, 10],
        [8, 6, 7],
        [9, 8, 1],
    ];
    for _ in 0..levels {
        let mut mid: HashMap<(u32, u32), u32> = HashMap::new();
        let mut next = Vec::with_capacity(tris.len() * 4);
        for t in &tris {
            let mut m = [0u32; 3];
            for e in 0..3 {
                let (a, b) = (t[e], t[(e + 1) % 3]);
                let key = (a.min(b), a.max(b));
                m[e] = *mid.entry(key).or_insert_with(|| {
                    points.push((points[a as usize] + points[b as usize]).normalize());
                    (points.len() - 1) as u32
                });
            }
            next.extend([
                [t[0], m[0], m[2]],
                [t[1], m[1], m[0]],
                [t[2], m[2], m[1]],
                [m[0], m[1], m[2]],
            ]);
        }
        tris = next;
    }
    (points, tris)
}

/// A tangential offset of up to `amount` at `p` on the unit sphere, from the hash of `index`.
fn jitter_on_sphere(p: DVec3, index: usize, amount: f64) -> DVec3 {
    let helper = if p.x.abs() < 0.9 { DVec3::X } else { DVec3::Y };
    let t1 = p.cross(helper).normalize();
    let t2 = p.cross(t1);
    let (a, b) = (
        hash(index as u64 * 2 + 1) * 2.0 - 1.0,
        hash(index as u64 * 2 + 2) * 2.0 - 1.0,
    );
    (p + (t1 * a + t2 * b) * amount).normalize()
}

/// The rock: an icosphere of 20,480 triangles, jittered, displaced by six octaves of noise and
/// squashed into a boulder about 2.6 × 1.8 × 2 units.
pub fn rock_mesh() -> Result<MeshData, String> {
    let (sphere, tris) = icosphere(5);
    // The subdivided edges are about 0.033 long: a jitter of 0.012 keeps every triangle's
    // orientation while making their shapes and sizes uneven.
    let positions: Vec<DVec3> = sphere
        .iter()
        .enumerate()
        .map(|(k, &p)| {
            let q = if k < 12 {
                p
            } else {
                jitter_on_sphere(p, k, 0.012)
            };
            let bump =
                0.13 * fbm(q * 1.7 + DVec3::splat(3.1), 6, 11) + 0.015 * fbm(q * 14.0, 3, 29).abs();
            q * (1.0 + bump) * DVec3::new(1.3, 0.9, 1.0)
        })
        .collect();
    atlas_mesh("rock", &positions, &tris, 0.12)
}

/// Quads of the terrain a side (20,000 triangles).
const TERRAIN_CELLS: usize = 100;

/// The terrain: a 10 × 10 unit height field (hills up to about 1.4 units, ridged detail), its
/// grid jittered and each quad cut along a random diagonal.
pub fn terrain_mesh() -> Result<MeshData, String> {
    let n = TERRAIN_CELLS;
    let step = 10.0 / n as f64;
    let mut positions = Vec::with_capacity((n + 1) * (n + 1));
    for j in 0..=n {
        for i in 0..=n {
            let mut xz = DVec2::new(i as f64, j as f64) * step - DVec2::splat(5.0);
            if i > 0 && i < n && j > 0 && j < n {
                let k = (j * (n + 1) + i) as u64;
                xz += DVec2::new(hash(k * 2 + 7) - 0.5, hash(k * 2 + 8) - 0.5) * 0.6 * step;
            }
            let p = DVec3::new(xz.x, 0.0, xz.y) * 0.3;
            let hills = 1.6 * fbm(p, 5, 5);
            let ridges = 0.25 * (1.0 - 2.0 * fbm(p * 4.0, 3, 17).abs());
            positions.push(DVec3::new(xz.x, hills + ridges, xz.y));
        }
    }
    let row = (n + 1) as u32;
    let mut tris = Vec::with_capacity(n * n * 2);
    for j in 0..n as u32 {
        for i in 0..n as u32 {
            let a = j * row + i;
            let (b, c, d) = (a + 1, a + row, a + row + 1);
            if hash(u64::from(a) + 1_000_003) < 0.5 {
                tris.extend([[a, c, b], [b, c, d]]);
            } else {
                tris.extend([[a, c, d], [a, d, b]]);
            }
        }
    }
    atlas_mesh("terrain", &positions, &tris, 4.0)
}

/// The mesh with area-weighted vertex normals and an automatic atlas whose charts hold at most
/// `max_chart_area` units² each.
fn atlas_mesh(
    name: &str,
    positions: &[DVec3],
    tris: &[[u32; 3]],
    max_chart_area: f32,
) -> Result<MeshData, String> {
    let mut normals = vec![DVec3::ZERO; positions.len()];
    for t in tris {
        let [a, b, c] = t.map(|v| positions[v as usize]);
        let n = (b - a).cross(c - a);
        for &v in t {
            normals[v as usize] += n;
        }
    }
    let p32: Vec<[f32; 3]> = positions.iter().map(|p| p.as_vec3().to_array()).collect();
    let indices: Vec<u32> = tris.iter().flatten().copied().collect();
    let meshes = [(p32, indices)];
    let atlas = unwrap_meshes(&meshes, ATLAS_SIDE, max_chart_area)
        .map_err(|e| format!("{name}: the unwrap failed: {e}"))?;
    if atlas.page_count != 1 {
        return Err(format!(
            "{name}: the atlas needs {} pages",
            atlas.page_count
        ));
    }
    let (u_scale, v_scale) = (
        atlas.width as f32 / ATLAS_SIDE as f32,
        atlas.height as f32 / ATLAS_SIDE as f32,
    );
    let out = atlas
        .meshes
        .into_iter()
        .next()
        .ok_or_else(|| format!("{name}: the unwrap gave no mesh"))?;
    let source = &meshes[0].0;
    Ok(MeshData {
        name: name.into(),
        positions: out
            .vertices
            .iter()
            .map(|v| source[v.xref as usize])
            .collect(),
        normals: out
            .vertices
            .iter()
            .map(|v| {
                normals[v.xref as usize]
                    .normalize_or(DVec3::Y)
                    .as_vec3()
                    .to_array()
            })
            .collect(),
        uvs: out
            .vertices
            .iter()
            .map(|v| [v.uv[0] * u_scale, v.uv[1] * v_scale])
            .collect(),
        tangents: Vec::new(),
        indices: out.indices,
        material: 0,
    })
}

/// A project of one `auto` decal on a rough model.
fn rough_project(model: &str, decal: DecalSpec) -> Project {
    Project {
        version: PROJECT_VERSION,
        model: model.into(),
        resolution: ATLAS_SIDE,
        decals: vec![decal],
        camera: None,
        unique_layout: Vec::new(),
    }
}

/// The rock seen from the front, a decal 1.2 units square over its bumps.
pub fn rock_project() -> Project {
    rough_project(
        "../assets/rock.glb",
        DecalSpec {
            name: "label".into(),
            image: Some("../assets/decal-grid.png".into()),
            center: [0.0, 0.0, 3.0],
            view: [0.0, 0.0, -1.0],
            up: [0.0, 1.0, 0.0],
            size: [1.2, 1.2],
            network: NetworkSpec::Auto,
            angle_limit: Some(80.0),
            ..DecalSpec::default()
        },
    )
}

/// The terrain seen from 31° above the horizon, a decal 5 units square over hills and valleys
/// (some hidden behind ridges).
pub fn terrain_project() -> Project {
    // View along -(0, 0.6, 1), up perpendicular to it.
    let k = 1.0 / (1.0f64 + 0.36).sqrt();
    rough_project(
        "../assets/terrain.glb",
        DecalSpec {
            name: "map".into(),
            image: Some("../assets/decal-grid.png".into()),
            center: [0.0, 0.6 * 10.0 * k, 10.0 * k],
            view: [0.0, -0.6 * k, -k],
            up: [0.0, k, -0.6 * k],
            size: [5.0, 5.0],
            network: NetworkSpec::Auto,
            angle_limit: Some(85.0),
            ..DecalSpec::default()
        },
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn noise_is_smooth_bounded_and_seeded() {
        let p = DVec3::new(0.3, 1.7, -2.2);
        let a = fbm(p, 6, 1);
        assert!(a.abs() < 1.0);
        assert_ne!(a, fbm(p, 6, 2));
        // Continuity: a tiny step changes the value a tiny amount.
        assert!((fbm(p + DVec3::splat(1e-7), 6, 1) - a).abs() < 1e-5);
        // Lattice points of one seed are fixed.
        assert_eq!(
            value_noise(DVec3::new(2.0, 3.0, 4.0), 9),
            lattice(2, 3, 4, 9)
        );
    }

    #[test]
    fn icosphere_is_closed_with_the_expected_counts() {
        let (points, tris) = icosphere(3);
        assert_eq!(tris.len(), 20 * 64);
        // Euler: V - E + F = 2 with E = 3F/2.
        assert_eq!(
            points.len() as i64 - (tris.len() as i64 * 3 / 2) + tris.len() as i64,
            2
        );
        assert!(points.iter().all(|p| (p.length() - 1.0).abs() < 1e-12));
    }
}
