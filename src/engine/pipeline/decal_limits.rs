//! Limits of a decal's projection, as projected decals in engines have them: a depth range
//! behind the first surface the frame meets (a decal on a car door does not reach the far door
//! seen through the window), and an angle limit with a smooth fade where the surface turns away
//! from V (grazing surfaces are not smeared).

use glam::DVec3;
use serde::{Deserialize, Serialize};

use crate::engine::color::{decode_srgb16, encode_srgb16};
use crate::engine::footprint::{Footprint, TexelSample};
use crate::engine::frame::Frame;
use crate::engine::pipeline::{MaterialBake, PreparedScene};
use crate::engine::scene::Texture;

/// The fade runs over this many degrees below the angle limit.
pub const ANGLE_FADE_DEG: f64 = 10.0;

/// A decal's limits; `None` leaves that limit off.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct DecalLimits {
    /// How far behind the first surface hit along V the decal reaches, world units.
    pub depth_range: Option<f64>,
    /// Largest angle between the surface's normal and −V that takes the decal, degrees; the
    /// decal fades out over the [`ANGLE_FADE_DEG`] below it.
    pub angle_limit: Option<f64>,
}

impl DecalLimits {
    /// Whether no limit is set.
    pub fn is_off(&self) -> bool {
        self.depth_range.is_none() && self.angle_limit.is_none()
    }

    /// Weight of the decal at a surface point of normal `normal` and depth `depth` along V
    /// (`first`: depth of the first surface hit): 0 outside the limits, 1 well inside.
    pub fn weight(&self, normal: DVec3, view: DVec3, depth: f64, first: f64) -> f32 {
        if self.depth_range.is_some_and(|r| depth > first + r) {
            return 0.0;
        }
        let Some(limit) = self.angle_limit else {
            return 1.0;
        };
        let cos = normal.dot(-view).abs().clamp(0.0, 1.0);
        let angle = cos.acos().to_degrees();
        let t = ((limit - angle) / ANGLE_FADE_DEG).clamp(0.0, 1.0);
        // Smoothstep: no kink where the fade starts or ends.
        (t * t * (3.0 - 2.0 * t)) as f32
    }
}

/// Depth along V of the first surface the frame meets: the hit of the ray through its center,
/// else the front-most visible texel of the bakes.
pub fn first_depth<'a>(
    prepared: &PreparedScene,
    frame: &Frame,
    footprints: impl IntoIterator<Item = &'a Footprint>,
) -> f64 {
    if let Some((t, _)) = prepared.bvh.first_hit(frame.center, frame.view) {
        return frame.depth(frame.center + frame.view * t);
    }
    footprints
        .into_iter()
        .flat_map(|fp| fp.samples.iter())
        .filter(|s| s.inside())
        .map(|s| frame.depth(s.point))
        .fold(f64::INFINITY, f64::min)
}

/// Weight of the decal at a footprint sample (`first`: [`first_depth`]).
pub fn sample_weight(
    limits: &DecalLimits,
    prepared: &PreparedScene,
    frame: &Frame,
    first: f64,
    s: &TexelSample,
) -> f32 {
    let [a, b, c] = prepared.scene.corners(s.tri as usize);
    let normal = (b - a).cross(c - a).normalize_or_zero();
    limits.weight(normal, frame.view, frame.depth(s.point), first)
}

/// Applies `limits` to a material's bake: texels outside them are no longer covered (nor
/// counted in its error), and `weights` holds the fade per sample.
pub fn apply(
    limits: &DecalLimits,
    prepared: &PreparedScene,
    frame: &Frame,
    first: f64,
    bake: &mut MaterialBake,
) {
    for (k, s) in bake.footprint.samples.iter().enumerate() {
        let w = sample_weight(limits, prepared, frame, first, s);
        bake.weights[k] = w;
        if w <= 0.0 {
            bake.covered[k] = false;
        }
    }
    bake.recount();
}

/// Colour of the hatching where the limits cut the decal off (linear RGBA): violet, apart from
/// the heat map's blue-to-red.
pub const CUT_COLOUR: [f32; 4] = [0.35, 0.1, 0.75, 0.85];
/// Colour of the hatching where the angle limit fades the decal (drawn at 1 − weight): cyan.
pub const FADE_COLOUR: [f32; 4] = [0.0, 0.75, 0.85, 1.0];
/// Period of the hatching, texels; its stripes are [`HATCH_WIDTH`] texels wide.
pub const HATCH_PERIOD: u32 = 6;
/// Width of a hatching stripe, texels.
pub const HATCH_WIDTH: u32 = 2;

/// Whether texel `(i, j)` lies on a stripe of the hatching (cut: one diagonal, fade: the other).
pub fn on_hatch(i: u32, j: u32, cut: bool) -> bool {
    let d = if cut {
        i + j
    } else {
        i + HATCH_PERIOD * 1024 - j
    };
    d % HATCH_PERIOD < HATCH_WIDTH
}

/// Where a decal's limits act, as an overlay for the 3D view: inside the frame, hatching — violet
/// stripes where the limits cut the decal off, cyan ones the other way where the angle limit
/// fades it (as strong as the fade) — the rest transparent.
pub fn limits_overlay(m: &MaterialBake) -> Texture {
    let fp = &m.footprint;
    let mut texels = vec![[0u16; 4]; fp.width as usize * fp.height as usize];
    for (k, s) in fp.samples.iter().enumerate() {
        let w = m.weights.get(k).copied().unwrap_or(1.0);
        let (i, j) = fp.texel_xy(s.texel);
        if !s.inside() || w >= 1.0 || !on_hatch(i, j, w <= 0.0) {
            continue;
        }
        texels[s.texel as usize] = if w <= 0.0 {
            encode_srgb16(CUT_COLOUR)
        } else {
            let mut c = FADE_COLOUR;
            c[3] = 1.0 - w;
            encode_srgb16(c)
        };
    }
    Texture {
        width: fp.width,
        height: fp.height,
        texels,
        sixteen_bit: false,
    }
}

/// `overlay` blended over `base` (same size) by its alpha, in linear light.
pub fn overlay_over(base: &Texture, overlay: &Texture) -> Texture {
    base.combined(overlay, |b, o| {
        if o[3] == 0 {
            return b;
        }
        let (b, o) = (decode_srgb16(b), decode_srgb16(o));
        let a = o[3];
        encode_srgb16([
            o[0] * a + b[0] * (1.0 - a),
            o[1] * a + b[1] * (1.0 - a),
            o[2] * a + b[2] * (1.0 - a),
            b[3],
        ])
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn depth_range_cuts_and_the_angle_fades_smoothly() {
        let view = DVec3::NEG_Z;
        let facing = DVec3::Z;
        let off = DecalLimits::default();
        assert!(off.is_off());
        assert_eq!(off.weight(DVec3::X, view, 100.0, 0.0), 1.0);
        let limits = DecalLimits {
            depth_range: Some(0.5),
            angle_limit: Some(60.0),
        };
        assert_eq!(limits.weight(facing, view, 0.4, 0.0), 1.0);
        assert_eq!(limits.weight(facing, view, 0.6, 0.0), 0.0);
        let tilted = |deg: f64| {
            let r = deg.to_radians();
            DVec3::new(r.sin(), 0.0, r.cos())
        };
        assert_eq!(limits.weight(tilted(45.0), view, 0.0, 0.0), 1.0);
        let mid = limits.weight(tilted(55.0), view, 0.0, 0.0);
        assert!((mid - 0.5).abs() < 1e-6, "{mid}");
        assert_eq!(limits.weight(tilted(65.0), view, 0.0, 0.0), 0.0);
        // Either side of the surface faces V alike.
        assert_eq!(limits.weight(-tilted(45.0), view, 0.0, 0.0), 1.0);
    }
}
