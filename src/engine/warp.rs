//! The grid-distortion warp (the paper's §4): frame coordinates for every texel of the
//! footprint from the biharmonic interpolation of the guiding curves.
//!
//! The curves are rasterised into the texel grid: each texel a curve of the same UV chart passes
//! through becomes a constraint holding the frame coordinates of its own surface point (the
//! curve sampled at texel resolution, so constraints are exact to the texel and a plane is
//! reproduced exactly). Between the constraints Δ²f = 0, on the footprint's texels, each chart
//! (and each repetition of a tiled chart) separately ([`super::biharmonic`]). Parts of the footprint that no curve reaches are left
//! uncovered.

use glam::DVec2;

use super::biharmonic::{GridProblem, SolveOptions, SolveStats, solve};
use super::footprint::{Footprint, NONE};
use super::guiding_curves::GuidingCurve;

/// Frame coordinates per footprint sample (`None` where the warp does not reach).
#[derive(Clone, Debug)]
pub struct WarpMap {
    /// Per sample of the footprint, in its order.
    pub rs: Vec<Option<DVec2>>,
    /// Texels held by the curves.
    pub constrained: usize,
    /// Solver statistics.
    pub stats: SolveStats,
}

/// The solve grid holds about this many nodes squared: larger footprints are solved on every
/// k-th texel and interpolated bilinearly, with an affine fit at patch borders (both exact for
/// affine maps). The map is smooth between the curves, so this costs little accuracy (wine
/// glass at 1024², k = 2: 8×8 max error 1.25e-3 against 1.28e-3 solved per texel; 4×32 2.19e-4
/// against 2.01e-4) and keeps the solve time nearly independent of the texture size.
const MAX_SOLVE_NODES: u32 = 256;

/// How the warp is solved.
#[derive(Clone, Copy, Debug)]
pub struct WarpOptions {
    /// The solver's effort.
    pub solve: SolveOptions,
    /// The solve grid holds about this many nodes squared.
    pub max_solve_nodes: u32,
    /// Also hold the footprint's outline in each chart (UV seams, silhouettes, occlusion
    /// contours) at its exact frame coordinates: boundary curves known like the network's.
    pub pin_outline: bool,
}

impl Default for WarpOptions {
    fn default() -> Self {
        Self {
            solve: SolveOptions::default(),
            max_solve_nodes: MAX_SOLVE_NODES,
            pin_outline: true,
        }
    }
}

/// The solve grid's step in texels: about `max_nodes²` nodes over the footprint's texels.
fn solve_step(samples: usize, max_nodes: u32) -> u32 {
    ((samples as f64).sqrt() / f64::from(max_nodes.max(1)))
        .ceil()
        .max(1.0) as u32
}

/// Texels of the footprint that curves of its material pass through (sample indices).
pub fn constrained_samples(fp: &Footprint, curves: &[GuidingCurve]) -> Vec<bool> {
    let mut fixed = vec![false; fp.samples.len()];
    let (w, h) = (f64::from(fp.width), f64::from(fp.height));
    let mark = |uv: DVec2, chart: u32, fixed: &mut [bool]| {
        let (x, y) = ((uv.x * w).floor(), (uv.y * h).floor());
        let tile = [x.div_euclid(w) as i32, y.div_euclid(h) as i32];
        let i = x.rem_euclid(w) as u32;
        let j = y.rem_euclid(h) as u32;
        let k = fp.lookup[(j * fp.width + i) as usize];
        if k != NONE && fp.samples[k as usize].chart == chart && fp.samples[k as usize].tile == tile
        {
            fixed[k as usize] = true;
        }
    };
    for c in curves.iter().filter(|c| c.material == fp.material) {
        for pair in c.points.windows(2) {
            let (a, b) = (pair[0].uv, pair[1].uv);
            let len_px = ((b - a) * DVec2::new(w, h)).length();
            // Steps of a quarter texel touch every texel the segment crosses but corner cuts.
            let steps = (len_px * 4.0).ceil().clamp(1.0, 1e7) as usize;
            for k in 0..=steps {
                mark(a.lerp(b, k as f64 / steps as f64), c.chart, &mut fixed);
            }
        }
    }
    fixed
}

/// Samples on the outline of their patch: a 4-neighbour texel is not a sample of the same
/// chart and tile (a UV seam, the edge of what V sees, the edge of the frame's margin).
pub fn outline_samples(fp: &Footprint) -> Vec<bool> {
    let (w, h) = (fp.width as i64, fp.height as i64);
    fp.samples
        .iter()
        .map(|s| {
            let (i, j) = fp.texel_xy(s.texel);
            let (i, j) = (i64::from(i), i64::from(j));
            [(1, 0), (-1, 0), (0, 1), (0, -1)].iter().any(|&(di, dj)| {
                let (x, y) = (i + di, j + dj);
                if x < 0 || y < 0 || x >= w || y >= h {
                    return true;
                }
                let k = fp.lookup[(y * w + x) as usize];
                k == NONE || fp.samples[k as usize].patch != s.patch
            })
        })
        .collect()
}

/// The warp over a footprint.
pub fn grid_warp(fp: &Footprint, curves: &[GuidingCurve], options: WarpOptions) -> WarpMap {
    let mut fixed = constrained_samples(fp, curves);
    // The outline counts only where the curves reach the patch: it does not pin a patch alone.
    if options.pin_outline && fixed.iter().any(|&f| f) {
        for (f, o) in fixed.iter_mut().zip(outline_samples(fp)) {
            *f |= o;
        }
    }
    let constrained = fixed.iter().filter(|&&f| f).count();
    let mut rs = vec![None; fp.samples.len()];
    if constrained == 0 {
        return WarpMap {
            rs,
            constrained,
            stats: SolveStats::default(),
        };
    }
    // The solve grid: every k-th texel of the samples' bounding box (k = 1 up to
    // MAX_SOLVE_NODES texels across), with a two-node inactive border.
    let (mut i0, mut j0, mut i1, mut j1) = (u32::MAX, u32::MAX, 0, 0);
    for s in &fp.samples {
        let (i, j) = fp.texel_xy(s.texel);
        i0 = i0.min(i);
        j0 = j0.min(j);
        i1 = i1.max(i);
        j1 = j1.max(j);
    }
    let k = solve_step(fp.samples.len(), options.max_solve_nodes);
    let half = k / 2;
    let gw = ((i1 - i0 + 1).div_ceil(k) + 4) as usize;
    let gh = ((j1 - j0 + 1).div_ceil(k) + 4) as usize;
    let block = |i: u32, j: u32| ((j - j0) / k + 2) as usize * gw + ((i - i0) / k + 2) as usize;
    let n = gw * gh;
    let mut p = GridProblem {
        width: gw,
        height: gh,
        active: vec![false; n],
        chart: vec![0; n],
        fixed: vec![false; n],
        values: [vec![0.0; n], vec![0.0; n]],
    };
    // A node is the texel at its block's centre; it is held when a curve crosses its block
    // (in its patch), at the exact frame coordinates of its own surface point.
    for s in &fp.samples {
        let (i, j) = fp.texel_xy(s.texel);
        if (i - i0) % k == half && (j - j0) % k == half {
            let c = block(i, j);
            p.active[c] = true;
            p.chart[c] = s.patch;
            p.values[0][c] = s.exact.x;
            p.values[1][c] = s.exact.y;
        }
    }
    for (idx, s) in fp.samples.iter().enumerate() {
        let (i, j) = fp.texel_xy(s.texel);
        let c = block(i, j);
        if fixed[idx] && p.active[c] && p.chart[c] == s.patch {
            p.fixed[c] = true;
        }
    }
    let reached = reached_by_constraints(&p, &pinned_patches(&p));
    for (a, r) in p.active.iter_mut().zip(&reached) {
        *a &= *r;
    }
    let (x, stats) = solve(&p, options.solve);
    // Back to the texels: bilinear between the nodes of the texel's own patch; where a patch
    // border leaves corners missing, the affine fit of the patch's nodes nearby (exact for
    // affine maps, and no flattening toward one node at the border).
    let kf = f64::from(k);
    let node_value = |c: usize| DVec2::new(x[0][c], x[1][c]);
    for (idx, s) in fp.samples.iter().enumerate() {
        if fixed[idx] {
            // Held texels keep their exact coordinates whatever the solve grid's step.
            rs[idx] = Some(s.exact);
            continue;
        }
        let (i, j) = fp.texel_xy(s.texel);
        let gx = (f64::from(i - i0) - f64::from(half)) / kf + 2.0;
        let gy = (f64::from(j - j0) - f64::from(half)) / kf + 2.0;
        let (x0, y0) = (gx.floor() as usize, gy.floor() as usize);
        let (tx, ty) = (gx - x0 as f64, gy - y0 as f64);
        let usable = |c: usize| c < n && p.active[c] && p.chart[c] == s.patch;
        let corners = [
            (0, 0, (1.0 - tx) * (1.0 - ty)),
            (1, 0, tx * (1.0 - ty)),
            (0, 1, (1.0 - tx) * ty),
            (1, 1, tx * ty),
        ];
        if corners
            .iter()
            .all(|&(dx, dy, _)| usable((y0 + dy) * gw + x0 + dx))
        {
            rs[idx] = Some(
                corners
                    .iter()
                    .map(|&(dx, dy, w)| node_value((y0 + dy) * gw + x0 + dx) * w)
                    .sum(),
            );
            continue;
        }
        let mut pos = Vec::with_capacity(16);
        let mut val = Vec::with_capacity(16);
        for dy in 0..4 {
            for dx in 0..4 {
                let (cx, cy) = ((x0 + dx).wrapping_sub(1), (y0 + dy).wrapping_sub(1));
                let c = cy.wrapping_mul(gw).wrapping_add(cx);
                if cx < gw && cy < gh && usable(c) {
                    pos.push(DVec2::new(cx as f64, cy as f64));
                    val.push(node_value(c));
                }
            }
        }
        rs[idx] =
            super::isometry::naive_affine_fit(&pos, &val).map(|fit| fit.eval(DVec2::new(gx, gy)));
    }
    WarpMap {
        rs,
        constrained,
        stats,
    }
}

/// Patches whose constrained nodes pin an affine map: not all on one line (the smaller principal
/// spread of their positions at least two texels). A patch crossed by a single curve would leave
/// the slope across it free.
fn pinned_patches(p: &GridProblem) -> std::collections::HashSet<u32> {
    let mut moments: std::collections::HashMap<u32, [f64; 6]> = std::collections::HashMap::new();
    for c in (0..p.active.len()).filter(|&c| p.fixed[c]) {
        let (x, y) = ((c % p.width) as f64, (c / p.width) as f64);
        let m = moments.entry(p.chart[c]).or_default();
        for (k, v) in [1.0, x, y, x * x, x * y, y * y].into_iter().enumerate() {
            m[k] += v;
        }
    }
    moments
        .into_iter()
        .filter(|(_, m)| {
            let n = m[0];
            let (mx, my) = (m[1] / n, m[2] / n);
            let (sxx, sxy, syy) = (m[3] / n - mx * mx, m[4] / n - mx * my, m[5] / n - my * my);
            let half_trace = 0.5 * (sxx + syy);
            let smaller = half_trace - (0.25 * (sxx - syy).powi(2) + sxy * sxy).sqrt();
            smaller >= 4.0
        })
        .map(|(patch, _)| patch)
        .collect()
}

/// Active nodes connected (4-neighbours, one patch) to a fixed node of a pinned patch.
fn reached_by_constraints(p: &GridProblem, pinned: &std::collections::HashSet<u32>) -> Vec<bool> {
    let w = p.width;
    let mut seen = vec![false; p.active.len()];
    let mut stack: Vec<usize> = (0..p.active.len())
        .filter(|&c| p.fixed[c] && pinned.contains(&p.chart[c]))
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
