//! Cumulative surface length across the frame along r and along s: where the search splits a
//! band or a cell, so that lines go closer where the surface turns away from the view.

use crate::engine::network::guiding_curves::Family;
use glam::DVec2;

use super::super::PreparedScene;
use crate::engine::footprint::Footprint;
use crate::engine::frame::Frame;

/// Bins of the surface-length profiles along r and s.
pub(super) const PROFILE_BINS: usize = 128;
/// A split stays this far (in parts of the band) from the band's ends.
const SPLIT_MARGIN: f64 = 0.2;

/// Cumulative surface length across the frame along r and along s (each ending at its total),
/// from the slope of the surface along V under the footprints' texels.
pub(super) struct LengthProfiles {
    pub(super) r: Vec<f64>,
    pub(super) s: Vec<f64>,
}

impl LengthProfiles {
    /// The profile across a family's lines: along r for the vertical ones, along s for the
    /// horizontal.
    pub(super) fn across(&self, family: Family) -> &[f64] {
        match family {
            Family::Vertical => &self.r,
            Family::Horizontal => &self.s,
        }
    }

    /// The profiles over `footprints` of `frame`; a wrapped decal's frame coordinates are
    /// lengths along the surface already (`wrapped`), so its profiles are even.
    pub(super) fn new(
        prepared: &PreparedScene,
        footprints: &[Footprint],
        frame: &Frame,
        wrapped: bool,
    ) -> Self {
        let mut sums = [[0.0f64; PROFILE_BINS]; 2];
        let mut counts = [[0.0f64; PROFILE_BINS]; 2];
        for fp in footprints {
            for s in fp.samples.iter().filter(|s| s.inside()) {
                let g = if wrapped {
                    DVec2::ZERO
                } else if let Some(g) = depth_gradient(prepared, frame, s.tri as usize) {
                    g
                } else {
                    continue;
                };
                // |∂P/∂r| / width = sqrt(1 + (∂d/∂r / width)²), likewise along s.
                let stretch = [
                    (1.0 + (g.x / frame.width).powi(2)).sqrt().min(20.0),
                    (1.0 + (g.y / frame.height).powi(2)).sqrt().min(20.0),
                ];
                let at = [s.exact.x, s.exact.y];
                for k in 0..2 {
                    let b = ((at[k] * PROFILE_BINS as f64) as usize).min(PROFILE_BINS - 1);
                    sums[k][b] += stretch[k];
                    counts[k][b] += 1.0;
                }
            }
        }
        let cumulative = |k: usize| {
            let mut acc = vec![0.0];
            for b in 0..PROFILE_BINS {
                let density = if counts[k][b] > 0.0 {
                    sums[k][b] / counts[k][b]
                } else {
                    1.0
                };
                acc.push(acc[b] + density / PROFILE_BINS as f64);
            }
            acc
        };
        Self {
            r: cumulative(0),
            s: cumulative(1),
        }
    }

    /// The profile's length up to `x`.
    pub(super) fn length_at(profile: &[f64], x: f64) -> f64 {
        let f = x.clamp(0.0, 1.0) * PROFILE_BINS as f64;
        let i = (f as usize).min(PROFILE_BINS - 1);
        profile[i] + (profile[i + 1] - profile[i]) * (f - i as f64)
    }

    /// Where in [a, b] the profile reaches `length` (bisection: the profile is increasing).
    pub(super) fn reaching(profile: &[f64], a: f64, b: f64, length: f64) -> f64 {
        let (mut lo, mut hi) = (a, b);
        for _ in 0..40 {
            let mid = 0.5 * (lo + hi);
            if Self::length_at(profile, mid) < length {
                lo = mid;
            } else {
                hi = mid;
            }
        }
        0.5 * (lo + hi)
    }

    /// Where `fraction` of the whole length across the frame is reached.
    pub(super) fn split_at(profile: &[f64], fraction: f64) -> f64 {
        let total = profile[PROFILE_BINS];
        Self::reaching(profile, 0.0, 1.0, fraction * total)
    }

    /// Where the surface length of [a, b] is halved (kept off the ends by the margin).
    pub(super) fn split(profile: &[f64], a: f64, b: f64) -> f64 {
        let half = 0.5 * (Self::length_at(profile, a) + Self::length_at(profile, b));
        let m = SPLIT_MARGIN * (b - a);
        Self::reaching(profile, a, b, half).clamp(a + m, b - m)
    }
}

/// ∂(depth)/∂(r, s) of a triangle: world units of depth along V per frame fraction.
fn depth_gradient(prepared: &PreparedScene, frame: &Frame, tri: usize) -> Option<DVec2> {
    let c = prepared.scene.corners(tri);
    let rs = c.map(|p| frame.frame_coords(p));
    let d = c.map(|p| frame.depth(p));
    let (e1, e2) = (rs[1] - rs[0], rs[2] - rs[0]);
    let det = e1.perp_dot(e2);
    if det.abs() < 1e-12 {
        return None;
    }
    let (d1, d2) = (d[1] - d[0], d[2] - d[0]);
    Some(DVec2::new(
        (d1 * e2.y - d2 * e1.y) / det,
        (d2 * e1.x - d1 * e2.x) / det,
    ))
}
