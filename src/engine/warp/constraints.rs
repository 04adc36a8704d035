//! What holds a warp's texels: the curves crossing them, the network's held cells, the outline
//! of their patch; and which nodes of the solve grid the constraints reach.

use glam::DVec2;
use rayon::prelude::*;

use super::super::footprint::{Footprint, NONE, TexelSample};
use super::super::network::RefinedCell;
use super::super::network::guiding_curves::GuidingCurve;
use super::super::warp::biharmonic::GridProblem;

/// Per sample of the footprint: whether a curve of its material passes through its texel.
pub fn constrained_samples(fp: &Footprint, curves: &[GuidingCurve]) -> Vec<bool> {
    let mut fixed = vec![false; fp.samples.len()];
    for_each_curve_texel(fp, curves, |k| fixed[k as usize] = true);
    fixed
}

/// The samples whose texels curves of the footprint's material pass through, in the order the
/// curves reach them (a sample may come more than once).
pub fn curve_texels(fp: &Footprint, curves: &[GuidingCurve]) -> Vec<u32> {
    let mut out = Vec::new();
    for_each_curve_texel(fp, curves, |k| out.push(k));
    out
}

/// Curve segments longer than this many times the texture's width and height together are not
/// walked (see [`for_each_curve_texel`]).
const LONGEST_SEGMENT_TEXTURES: f64 = 8.0;

/// Calls `mark` with each sample whose texel (of the sample's chart and tile) a curve of the
/// footprint's material crosses.
fn for_each_curve_texel(fp: &Footprint, curves: &[GuidingCurve], mut mark: impl FnMut(u32)) {
    let (w, h) = (f64::from(fp.width), f64::from(fp.height));
    let mut texel_sample = |x: f64, y: f64, chart: u32| {
        // Most curves lie in the first tile: no wrapping there.
        let (tile, i, j) = if (0.0..w).contains(&x) && (0.0..h).contains(&y) {
            ([0, 0], x as u32, y as u32)
        } else {
            (
                [x.div_euclid(w) as i32, y.div_euclid(h) as i32],
                x.rem_euclid(w) as u32,
                y.rem_euclid(h) as u32,
            )
        };
        let k = fp.lookup.at(i, j);
        if k != NONE && fp.samples[k as usize].chart == chart && fp.samples[k as usize].tile == tile
        {
            mark(k);
        }
    };
    // A segment lies in one triangle: one crossing the texture more than this many times lies
    // in a triangle the footprint left out (tiled past its limit, or UVs of garbage: walking
    // those took minutes), and none of its texels can hold a sample.
    let longest = LONGEST_SEGMENT_TEXTURES * (w + h);
    for c in curves.iter().filter(|c| c.material == fp.material) {
        for pair in c.points.windows(2) {
            let (a, b) = (pair[0].uv * DVec2::new(w, h), pair[1].uv * DVec2::new(w, h));
            let length = (b - a).length();
            if length.is_nan() || length > longest {
                continue;
            }
            // Steps of a quarter texel touch every texel the segment crosses but corner cuts.
            let steps = (length * 4.0).ceil().max(1.0) as usize;
            let mut last = (f64::NAN, f64::NAN);
            for k in 0..=steps {
                let p = a.lerp(b, k as f64 / steps as f64);
                let texel = (p.x.floor(), p.y.floor());
                if texel != last {
                    last = texel;
                    texel_sample(texel.0, texel.1, c.chart);
                }
            }
        }
    }
}

/// Whether a sample lies on the outline of its patch: a 4-neighbour texel is not a sample of
/// the same chart and tile (a UV seam, the edge of what V sees, the edge of the frame's margin).
pub fn on_outline(fp: &Footprint, s: &TexelSample) -> bool {
    let (w, h) = (i64::from(fp.width), i64::from(fp.height));
    let (i, j) = fp.texel_xy(s.texel);
    let (i, j) = (i64::from(i), i64::from(j));
    [(1, 0), (-1, 0), (0, 1), (0, -1)].iter().any(|&(di, dj)| {
        let (x, y) = (i + di, j + dj);
        if x < 0 || y < 0 || x >= w || y >= h {
            return true;
        }
        let k = fp.lookup.at(x as u32, y as u32);
        k == NONE || fp.samples[k as usize].patch != s.patch
    })
}

/// Bins a side of the lookup of held cells.
const HELD_BINS: usize = 64;

/// Samples whose exact frame coordinates lie in a held cell of the network (refinement where
/// the surface is too faceted for a smooth warp: those texels take the exact projection).
pub fn held_samples(fp: &Footprint, held: &[RefinedCell]) -> Vec<bool> {
    if held.is_empty() {
        return vec![false; fp.samples.len()];
    }
    // Each cell listed in the bins of [0, 1]² it overlaps, so a sample tests only a few.
    let bin = |x: f64| ((x * HELD_BINS as f64) as usize).min(HELD_BINS - 1);
    let mut bins: Vec<Vec<u32>> = vec![Vec::new(); HELD_BINS * HELD_BINS];
    for (k, c) in held.iter().enumerate() {
        for j in bin(c.s[0])..=bin(c.s[1]) {
            for i in bin(c.r[0])..=bin(c.r[1]) {
                bins[j * HELD_BINS + i].push(k as u32);
            }
        }
    }
    // Texels just outside the frame go with the border cells (the search measures them there);
    // held at their exact coordinates, they stay uncovered.
    fp.samples
        .par_iter()
        .map(|s| {
            let x = s.exact.clamp(DVec2::ZERO, DVec2::ONE);
            bins[bin(x.y) * HELD_BINS + bin(x.x)]
                .iter()
                .any(|&k| held[k as usize].contains(x))
        })
        .collect()
}

/// Patches whose constrained nodes pin an affine map: not all on one line (the smaller principal
/// spread of their positions at least two texels). A patch crossed by a single curve would leave
/// the slope across it free.
pub(super) fn pinned_patches(p: &GridProblem) -> Vec<bool> {
    let patches = p.chart.iter().max().map_or(0, |&c| c as usize + 1);
    let mut moments = vec![[0.0f64; 6]; patches];
    for c in (0..p.active.len()).filter(|&c| p.fixed[c]) {
        let (x, y) = ((c % p.width) as f64, (c / p.width) as f64);
        let m = &mut moments[p.chart[c] as usize];
        for (k, v) in [1.0, x, y, x * x, x * y, y * y].into_iter().enumerate() {
            m[k] += v;
        }
    }
    moments
        .iter()
        .map(|m| {
            let n = m[0];
            if n == 0.0 {
                return false;
            }
            let (mx, my) = (m[1] / n, m[2] / n);
            let (sxx, sxy, syy) = (m[3] / n - mx * mx, m[4] / n - mx * my, m[5] / n - my * my);
            let half_trace = 0.5 * (sxx + syy);
            let smaller = half_trace - (0.25 * (sxx - syy).powi(2) + sxy * sxy).sqrt();
            smaller >= 4.0
        })
        .collect()
}

/// Active nodes connected (4-neighbours, one patch) to a fixed node of a pinned patch.
pub(super) fn reached_by_constraints(p: &GridProblem, pinned: &[bool]) -> Vec<bool> {
    let w = p.width;
    let mut seen = vec![false; p.active.len()];
    let mut stack: Vec<usize> = (0..p.active.len())
        .filter(|&c| p.fixed[c] && pinned[p.chart[c] as usize])
        .collect();
    for &c in &stack {
        seen[c] = true;
    }
    while let Some(c) = stack.pop() {
        for d in [c - 1, c + 1, c - w, c + w] {
            if p.active[d] && !seen[d] && p.chart[d] == p.chart[c] {
                seen[d] = true;
                stack.push(d);
            }
        }
    }
    seen
}
