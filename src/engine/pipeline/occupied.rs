//! The part of the frame the surface fills: the network is laid over it.

use glam::DVec2;
use rayon::prelude::*;

use super::DecalSampling;

/// The part of the frame the surface fills is widened to a multiple of this fraction of the
/// frame, so that a frame the surface fills to its edges keeps its network as asked.
const OCCUPIED_STEP: f64 = 1.0 / 64.0;

impl DecalSampling<'_> {
    /// The ranges of r and s the sampled surface fills inside the frame, widened to the next
    /// [`OCCUPIED_STEP`]: the network is laid over them, since a line across empty frame
    /// reaches nothing (a frame eight times the teapot's width took no decal at all: no line of
    /// its 8×8 network met the teapot). [0, 1] each when nothing lies inside.
    pub fn occupied(&self) -> ([f64; 2], [f64; 2]) {
        let inside = self
            .footprints
            .par_iter()
            .flat_map_iter(|fp| fp.samples.iter().filter(|s| s.inside()).map(|s| s.exact))
            .fold(
                || (DVec2::splat(f64::INFINITY), DVec2::splat(f64::NEG_INFINITY)),
                |(lo, hi), p| (lo.min(p), hi.max(p)),
            )
            .reduce(
                || (DVec2::splat(f64::INFINITY), DVec2::splat(f64::NEG_INFINITY)),
                |a, b| (a.0.min(b.0), a.1.max(b.1)),
            );
        let (lo, hi) = inside;
        if lo.x > hi.x || lo.y > hi.y {
            return ([0.0, 1.0], [0.0, 1.0]);
        }
        let widen = |lo: f64, hi: f64| {
            let a = ((lo / OCCUPIED_STEP).floor() * OCCUPIED_STEP).clamp(0.0, 1.0);
            let b = ((hi / OCCUPIED_STEP).ceil() * OCCUPIED_STEP).clamp(0.0, 1.0);
            // A surface one line thick still gets a band of its own.
            if b - a < OCCUPIED_STEP {
                [a.min(1.0 - OCCUPIED_STEP), (a + OCCUPIED_STEP).min(1.0)]
            } else {
                [a, b]
            }
        };
        (widen(lo.x, hi.x), widen(lo.y, hi.y))
    }
}
