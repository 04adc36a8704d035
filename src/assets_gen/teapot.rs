//! The Utah teapot from Newell's 32 bicubic Bézier patches (`teapot.bpt`), each part (body,
//! handle, spout, lid, bottom) with its own rectangle of one texture, as in the paper's
//! Figure 1. The data's z-up coordinates become glTF's y-up ones.

use glam::DVec3;

use super::glb_writer::MeshData;

/// A part of the teapot: its patches and their place in the texture.
struct Part {
    name: &'static str,
    /// First patch (0-based) and number of rings × patches per ring.
    first: usize,
    rings: usize,
    per_ring: usize,
    /// Texture rectangle: u0, v0, u1, v1.
    rect: [f64; 4],
}

const PARTS: [Part; 5] = [
    Part {
        name: "body",
        first: 0,
        rings: 3,
        per_ring: 4,
        rect: [0.0, 0.0, 0.5, 0.75],
    },
    Part {
        name: "handle",
        first: 12,
        rings: 2,
        per_ring: 2,
        rect: [0.5, 0.0, 0.75, 0.5],
    },
    Part {
        name: "spout",
        first: 16,
        rings: 2,
        per_ring: 2,
        rect: [0.75, 0.0, 1.0, 0.5],
    },
    Part {
        name: "lid",
        first: 20,
        rings: 2,
        per_ring: 4,
        rect: [0.5, 0.5, 1.0, 0.75],
    },
    Part {
        name: "bottom",
        first: 28,
        rings: 1,
        per_ring: 4,
        rect: [0.0, 0.75, 0.5, 1.0],
    },
];

/// Parses the BPT text: patch count, then per patch `3 3` and 16 points.
///
/// # Errors
/// A message naming the line at fault.
pub fn parse_bpt(text: &str) -> Result<Vec<[DVec3; 16]>, String> {
    let mut numbers = text.split_whitespace().map(|w| {
        w.parse::<f64>()
            .map_err(|_| format!("'{w}' is not a number"))
    });
    let mut next = || {
        numbers
            .next()
            .ok_or_else(|| "the data ends early".to_owned())
            .and_then(|r| r)
    };
    let count = next()? as usize;
    let mut patches = Vec::with_capacity(count);
    for p in 0..count {
        let (du, dv) = (next()?, next()?);
        if du != 3.0 || dv != 3.0 {
            return Err(format!("patch {p} is not bicubic"));
        }
        let mut pts = [DVec3::ZERO; 16];
        for q in &mut pts {
            let (x, y, z) = (next()?, next()?, next()?);
            *q = DVec3::new(x, z, -y);
        }
        patches.push(pts);
    }
    Ok(patches)
}

fn bernstein(t: f64) -> ([f64; 4], [f64; 4]) {
    let s = 1.0 - t;
    (
        [s * s * s, 3.0 * t * s * s, 3.0 * t * t * s, t * t * t],
        [
            -3.0 * s * s,
            3.0 * s * s - 6.0 * t * s,
            6.0 * t * s - 3.0 * t * t,
            3.0 * t * t,
        ],
    )
}

/// Point and partials of a patch at (a along a row, b across rows).
fn eval(p: &[DVec3; 16], a: f64, b: f64) -> (DVec3, DVec3, DVec3) {
    let (ba, da) = bernstein(a);
    let (bb, db) = bernstein(b);
    let (mut s, mut sa, mut sb) = (DVec3::ZERO, DVec3::ZERO, DVec3::ZERO);
    for i in 0..4 {
        for j in 0..4 {
            let q = p[i * 4 + j];
            s += q * bb[i] * ba[j];
            sa += q * bb[i] * da[j];
            sb += q * db[i] * ba[j];
        }
    }
    (s, sa, sb)
}

/// The teapot as one mesh per part, `n × n` quads per patch, all on material 0.
///
/// # Errors
/// When the data does not hold the 32 patches.
pub fn meshes(patches: &[[DVec3; 16]], n: usize) -> Result<Vec<MeshData>, String> {
    if patches.len() != 32 {
        return Err(format!("expected 32 patches, found {}", patches.len()));
    }
    let mut out = Vec::new();
    for part in &PARTS {
        let mut m = MeshData {
            name: part.name.into(),
            positions: vec![],
            normals: vec![],
            uvs: vec![],
            tangents: Vec::new(),
            indices: vec![],
            material: 0,
        };
        for ring in 0..part.rings {
            for k in 0..part.per_ring {
                let patch = &patches[part.first + ring * part.per_ring + k];
                let base = m.positions.len() as u32;
                let [u0, v0, u1, v1] = part.rect;
                for jb in 0..=n {
                    let b = jb as f64 / n as f64;
                    for ia in 0..=n {
                        let a = ia as f64 / n as f64;
                        let (p, sa, sb) = eval(patch, a, b);
                        let mut normal = sb.cross(sa).normalize_or_zero();
                        if normal == DVec3::ZERO {
                            // A collapsed edge (lid knob, bottom center): step inside the patch.
                            let (_, sa2, sb2) =
                                eval(patch, a.clamp(0.01, 0.99), b.clamp(0.01, 0.99));
                            normal = sb2.cross(sa2).normalize_or_zero();
                        }
                        let u = u0 + (u1 - u0) * (k as f64 + a) / part.per_ring as f64;
                        let v = v0 + (v1 - v0) * (ring as f64 + b) / part.rings as f64;
                        m.positions.push(p.as_vec3().to_array());
                        m.normals.push(normal.as_vec3().to_array());
                        m.uvs.push([u as f32, v as f32]);
                    }
                }
                let row = n as u32 + 1;
                for jb in 0..n as u32 {
                    for ia in 0..n as u32 {
                        let a = base + jb * row + ia;
                        m.indices.extend_from_slice(&[
                            a,
                            a + 1,
                            a + row,
                            a + 1,
                            a + row + 1,
                            a + row,
                        ]);
                    }
                }
            }
        }
        out.push(m);
    }
    Ok(out)
}
