//! Material decals the project draws itself: a riveted panel (a height field of panel lines and
//! rivet domes, as a tangent-space normal map with a rougher groove and metal rivets in its ORM
//! image) and a glowing sign (a dark plate with a neon ring and bar: base colour and emission).

use glam::DVec3;
use image::{Rgba, RgbaImage};

/// Height of the riveted panel at (x, y) in [0, 1]² (image axes, y down): 0 on the plate,
/// down to −1 in the panel-line grooves, domes up to +1 on the rivets.
fn panel_height(x: f64, y: f64) -> f64 {
    let groove = |d: f64| {
        let t = (d / 0.018).min(1.0);
        -(1.0 - t * t)
    };
    // Panel lines: an inset rectangle and a line across its middle.
    let inset = 0.08;
    let edge = (x - inset).abs().min((1.0 - inset - x).abs()).max(0.0);
    let in_x = (inset..=1.0 - inset).contains(&x);
    let in_y = (inset..=1.0 - inset).contains(&y);
    let mut h: f64 = 0.0;
    if in_y {
        h = h.min(groove(edge));
    }
    if in_x {
        let e = (y - inset).abs().min((1.0 - inset - y).abs());
        h = h.min(groove(e));
        h = h.min(groove((y - 0.5).abs()));
    }
    // Rivets every 1/12 along the rectangle, 0.05 inside it.
    let r = 0.025;
    for k in 0..=10 {
        let t = inset + 0.04 + f64::from(k) * (1.0 - 2.0 * inset - 0.08) / 10.0;
        for (cx, cy) in [(t, inset + 0.05), (t, 1.0 - inset - 0.05)] {
            let d = (x - cx).hypot(y - cy) / r;
            if d < 1.0 {
                h = h.max((1.0 - d * d).sqrt());
            }
        }
    }
    h
}

/// Whether (x, y) lies on a rivet (for the metallic channel).
fn on_rivet(x: f64, y: f64) -> bool {
    panel_height(x, y) > 0.05
}

/// The panel's tangent-space normal map (glTF: green up), `relief` world units of height per
/// unit of the decal's width.
pub fn panel_normal(size: u32, relief: f64) -> RgbaImage {
    let s = f64::from(size);
    let h = |x: f64, y: f64| panel_height(x, y) * relief;
    RgbaImage::from_fn(size, size, |i, j| {
        let (x, y) = ((f64::from(i) + 0.5) / s, (f64::from(j) + 0.5) / s);
        let e = 0.5 / s;
        let dhdx = (h(x + e, y) - h(x - e, y)) / (2.0 * e);
        // Up is −y in image rows.
        let dhdup = -(h(x, y + e) - h(x, y - e)) / (2.0 * e);
        let n = DVec3::new(-dhdx, -dhdup, 1.0).normalize();
        let q = |v: f64| ((v + 1.0) * 0.5 * 255.0).round() as u8;
        Rgba([q(n.x), q(n.y), q(n.z), 255])
    })
}

/// The panel's occlusion (darker in the grooves), roughness (0.35 on the plate, 0.85 in the
/// grooves) and metallic (1 on the rivets).
pub fn panel_orm(size: u32) -> RgbaImage {
    let s = f64::from(size);
    RgbaImage::from_fn(size, size, |i, j| {
        let (x, y) = ((f64::from(i) + 0.5) / s, (f64::from(j) + 0.5) / s);
        let h = panel_height(x, y);
        let groove = (-h).max(0.0);
        let q = |v: f64| (v.clamp(0.0, 1.0) * 255.0).round() as u8;
        let metal = if on_rivet(x, y) { 1.0 } else { 0.0 };
        Rgba([q(1.0 - 0.5 * groove), q(0.35 + 0.5 * groove), q(metal), 255])
    })
}

/// Distance from (x, y) to the sign's neon: a ring and a bar across it.
fn neon_distance(x: f64, y: f64) -> f64 {
    let ring = ((x - 0.5).hypot(y - 0.5) - 0.3).abs();
    let bar = if (0.22..=0.78).contains(&x) {
        (y - 0.5).abs()
    } else {
        f64::INFINITY
    };
    ring.min(bar)
}

/// The sign's base colour: a dark plate with a pale tube where the neon runs.
pub fn sign_colour(size: u32) -> RgbaImage {
    let s = f64::from(size);
    RgbaImage::from_fn(size, size, |i, j| {
        let (x, y) = ((f64::from(i) + 0.5) / s, (f64::from(j) + 0.5) / s);
        if neon_distance(x, y) < 0.025 {
            Rgba([210, 250, 255, 255])
        } else if x < 0.03 || y < 0.03 || x > 0.97 || y > 0.97 {
            Rgba([90, 90, 100, 255])
        } else {
            Rgba([28, 30, 38, 255])
        }
    })
}

/// The sign's emission: cyan neon with a soft falloff, black elsewhere.
pub fn sign_emissive(size: u32) -> RgbaImage {
    let s = f64::from(size);
    RgbaImage::from_fn(size, size, |i, j| {
        let (x, y) = ((f64::from(i) + 0.5) / s, (f64::from(j) + 0.5) / s);
        let d = neon_distance(x, y);
        let glow = if d < 0.025 {
            1.0
        } else {
            (-(d - 0.025) / 0.02).exp() * 0.6
        };
        let q = |v: f64| (v.clamp(0.0, 1.0) * 255.0).round() as u8;
        Rgba([q(0.2 * glow), q(0.95 * glow), q(glow), 255])
    })
}
