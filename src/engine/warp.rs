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
use rayon::prelude::*;

use super::biharmonic::{GridProblem, SolveOptions, SolveStats, solve_from};
use super::footprint::{Footprint, NONE, TexelSample};
use super::guiding_curves::GuidingCurve;
use super::network::RefinedCell;

/// Frame coordinates per footprint sample (`None` where the warp does not reach).
#[derive(Clone, Debug)]
pub struct WarpMap {
    /// Per sample of the footprint, in its order.
    pub rs: Vec<Option<DVec2>>,
    /// Texels held by the curves (and the held cells).
    pub constrained: usize,
    /// Texels held because they lie in a held cell.
    pub held: usize,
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
    let mark = |x: f64, y: f64, chart: u32, fixed: &mut [bool]| {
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
        let k = fp.lookup[(j * fp.width + i) as usize];
        if k != NONE && fp.samples[k as usize].chart == chart && fp.samples[k as usize].tile == tile
        {
            fixed[k as usize] = true;
        }
    };
    for c in curves.iter().filter(|c| c.material == fp.material) {
        for pair in c.points.windows(2) {
            let (a, b) = (pair[0].uv * DVec2::new(w, h), pair[1].uv * DVec2::new(w, h));
            // Steps of a quarter texel touch every texel the segment crosses but corner cuts.
            let steps = ((b - a).length() * 4.0).ceil().clamp(1.0, 1e7) as usize;
            let mut last = (f64::NAN, f64::NAN);
            for k in 0..=steps {
                let p = a.lerp(b, k as f64 / steps as f64);
                let texel = (p.x.floor(), p.y.floor());
                if texel != last {
                    last = texel;
                    mark(texel.0, texel.1, c.chart, &mut fixed);
                }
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
        .par_iter()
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

/// The warp over a footprint: the curves' texels, and those of the network's `held` cells, at
/// their exact coordinates, biharmonic between.
pub fn grid_warp(
    fp: &Footprint,
    curves: &[GuidingCurve],
    held: &[RefinedCell],
    options: WarpOptions,
) -> WarpMap {
    grid_warp_from(fp, curves, held, options, None)
}

/// As [`grid_warp`], the solve starting from `start` (a map of the same footprint, per sample:
/// the warp of a network a little coarser), which saves most of its iterations.
pub fn grid_warp_from(
    fp: &Footprint,
    curves: &[GuidingCurve],
    held: &[RefinedCell],
    options: WarpOptions,
    start: Option<&[Option<DVec2>]>,
) -> WarpMap {
    let mut fixed = constrained_samples(fp, curves);
    let held_texels = held_samples(fp, held);
    let held = held_texels.iter().filter(|&&h| h).count();
    for (f, h) in fixed.iter_mut().zip(&held_texels) {
        *f |= *h;
    }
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
            held,
            stats: SolveStats::default(),
        };
    }
    let k = solve_step(fp.samples.len(), options.max_solve_nodes);
    let layout = SolveLayout::new(fp, k);
    let (gw, gh) = (layout.width, layout.height);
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
        if layout.is_node(s.patch, i, j) {
            let c = layout.block(s.patch, i, j);
            p.active[c] = true;
            p.chart[c] = s.patch;
            p.values[0][c] = s.exact.x;
            p.values[1][c] = s.exact.y;
        }
    }
    for (idx, s) in fp.samples.iter().enumerate() {
        let (i, j) = fp.texel_xy(s.texel);
        let c = layout.block(s.patch, i, j);
        if fixed[idx] && p.active[c] && p.chart[c] == s.patch {
            p.fixed[c] = true;
        }
    }
    let reached = reached_by_constraints(&p, &pinned_patches(&p));
    for (a, r) in p.active.iter_mut().zip(&reached) {
        *a &= *r;
    }
    let start = start.filter(|m| m.len() == fp.samples.len()).map(|m| {
        let mut x = [vec![f64::NAN; n], vec![f64::NAN; n]];
        for (s, v) in fp.samples.iter().zip(m) {
            let (i, j) = fp.texel_xy(s.texel);
            if let Some(v) = v
                && layout.is_node(s.patch, i, j)
            {
                let c = layout.block(s.patch, i, j);
                x[0][c] = v.x;
                x[1][c] = v.y;
            }
        }
        x
    });
    let (x, stats) = solve_from(&p, options.solve, start.as_ref());
    // Back to the texels: bilinear between the nodes of the texel's own patch; where a patch
    // border leaves corners missing, the affine fit of the patch's nodes nearby (exact for
    // affine maps, and no flattening toward one node at the border).
    let grid = SolvedGrid {
        layout: &layout,
        problem: &p,
        x: &x,
    };
    rs.par_iter_mut()
        .zip(&fp.samples)
        .zip(&fixed)
        .for_each(|((out, s), &fixed)| {
            // Held texels keep their exact coordinates whatever the solve grid's step.
            *out = if fixed { Some(s.exact) } else { grid.at(fp, s) };
        });
    WarpMap {
        rs,
        constrained,
        held,
        stats,
    }
}

/// The solved nodes and where the texels sit among them.
struct SolvedGrid<'g> {
    layout: &'g SolveLayout,
    problem: &'g GridProblem,
    x: &'g [Vec<f64>; 2],
}

impl SolvedGrid<'_> {
    fn node(&self, c: usize) -> DVec2 {
        DVec2::new(self.x[0][c], self.x[1][c])
    }

    /// A texel's frame coordinates: bilinear between the nodes of its own patch; where a patch
    /// border leaves corners missing, the affine fit of the patch's nodes nearby (exact for
    /// affine maps, and no flattening toward one node at the border).
    fn at(&self, fp: &Footprint, s: &TexelSample) -> Option<DVec2> {
        let (p, gw, gh) = (self.problem, self.layout.width, self.layout.height);
        let n = gw * gh;
        let (i, j) = fp.texel_xy(s.texel);
        let (gx, gy) = self.layout.position(s.patch, i, j);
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
            return Some(
                corners
                    .iter()
                    .map(|&(dx, dy, w)| self.node((y0 + dy) * gw + x0 + dx) * w)
                    .sum(),
            );
        }
        let mut pos = Vec::with_capacity(16);
        let mut val = Vec::with_capacity(16);
        for dy in 0..4 {
            for dx in 0..4 {
                let (cx, cy) = ((x0 + dx).wrapping_sub(1), (y0 + dy).wrapping_sub(1));
                let c = cy.wrapping_mul(gw).wrapping_add(cx);
                if cx < gw && cy < gh && usable(c) {
                    pos.push(DVec2::new(cx as f64, cy as f64));
                    val.push(self.node(c));
                }
            }
        }
        super::isometry::naive_affine_fit(&pos, &val).map(|fit| fit.eval(DVec2::new(gx, gy)))
    }
}

/// Nodes between two patches packed on the solve grid.
const PACK_GAP: usize = 4;

/// Where the footprint's texels sit on the solve grid: texel (i, j) of patch p is in the block
/// of node `(i − origin_p) / k + offset_p`. Where the patches lie scattered over the texture (an
/// atlas of many small charts), each is moved next to the others (the solve is the same: no
/// stencil joins two patches), so the grid holds about as many nodes as the footprint has.
struct SolveLayout {
    k: u32,
    width: usize,
    height: usize,
    /// Per patch: the texel its lattice starts at.
    origin: Vec<[u32; 2]>,
    /// Per patch: the node that texel's block is.
    offset: Vec<[usize; 2]>,
}

impl SolveLayout {
    fn new(fp: &Footprint, k: u32) -> Self {
        let patches = fp.samples.iter().map(|s| s.patch + 1).max().unwrap_or(0) as usize;
        let mut lo = vec![[u32::MAX; 2]; patches];
        let mut hi = vec![[0u32; 2]; patches];
        for s in &fp.samples {
            let (i, j) = fp.texel_xy(s.texel);
            let (l, h) = (&mut lo[s.patch as usize], &mut hi[s.patch as usize]);
            *l = [l[0].min(i), l[1].min(j)];
            *h = [h[0].max(i), h[1].max(j)];
        }
        let all_lo = lo
            .iter()
            .fold([u32::MAX; 2], |a, l| [a[0].min(l[0]), a[1].min(l[1])]);
        let all_hi = hi
            .iter()
            .fold([0; 2], |a, h| [a[0].max(h[0]), a[1].max(h[1])]);
        let nodes = |from: u32, to: u32| (to - from + 1).div_ceil(k) as usize;
        // One lattice over the footprint's bounding box, a two-node inactive border.
        let whole = Self {
            k,
            width: nodes(all_lo[0], all_hi[0]) + 4,
            height: nodes(all_lo[1], all_hi[1]) + 4,
            origin: vec![all_lo; patches],
            offset: vec![[2, 2]; patches],
        };
        // Shelves of patches, tallest first, about as wide as they are tall in all.
        let dims: Vec<[usize; 2]> = (0..patches)
            .map(|p| {
                if lo[p][0] > hi[p][0] {
                    [0, 0]
                } else {
                    [nodes(lo[p][0], hi[p][0]), nodes(lo[p][1], hi[p][1])]
                }
            })
            .collect();
        let area: usize = dims
            .iter()
            .map(|d| (d[0] + PACK_GAP) * (d[1] + PACK_GAP))
            .sum();
        let widest = dims.iter().map(|d| d[0]).max().unwrap_or(0);
        let row_limit = widest.max((area as f64).sqrt().ceil() as usize);
        let mut order: Vec<usize> = (0..patches).collect();
        order.sort_by_key(|&p| (std::cmp::Reverse(dims[p][1]), p));
        let mut offset = vec![[2, 2]; patches];
        let (mut x, mut y, mut shelf, mut right) = (2, 2, 0, 0);
        for p in order {
            let [w, h] = dims[p];
            if x > 2 && x + w > 2 + row_limit {
                (x, y, shelf) = (2, y + shelf + PACK_GAP, 0);
            }
            offset[p] = [x, y];
            right = right.max(x + w);
            shelf = shelf.max(h);
            x += w + PACK_GAP;
        }
        let (width, height) = (right + 2, y + shelf + 2);
        if 2 * width * height < whole.width * whole.height {
            Self {
                k,
                width,
                height,
                origin: lo,
                offset,
            }
        } else {
            whole
        }
    }

    /// Whether texel (i, j) of `patch` is the centre of its block (a node).
    fn is_node(&self, patch: u32, i: u32, j: u32) -> bool {
        let o = self.origin[patch as usize];
        let half = self.k / 2;
        (i - o[0]) % self.k == half && (j - o[1]) % self.k == half
    }

    /// The node whose block holds texel (i, j) of `patch`.
    fn block(&self, patch: u32, i: u32, j: u32) -> usize {
        let (o, d) = (self.origin[patch as usize], self.offset[patch as usize]);
        let x = ((i - o[0]) / self.k) as usize + d[0];
        let y = ((j - o[1]) / self.k) as usize + d[1];
        y * self.width + x
    }

    /// Texel (i, j) of `patch` in grid coordinates (nodes at integers).
    fn position(&self, patch: u32, i: u32, j: u32) -> (f64, f64) {
        let (o, d) = (self.origin[patch as usize], self.offset[patch as usize]);
        let (kf, half) = (f64::from(self.k), f64::from(self.k / 2));
        (
            (f64::from(i - o[0]) - half) / kf + d[0] as f64,
            (f64::from(j - o[1]) - half) / kf + d[1] as f64,
        )
    }
}

/// Patches whose constrained nodes pin an affine map: not all on one line (the smaller principal
/// spread of their positions at least two texels). A patch crossed by a single curve would leave
/// the slope across it free.
fn pinned_patches(p: &GridProblem) -> Vec<bool> {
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
fn reached_by_constraints(p: &GridProblem, pinned: &[bool]) -> Vec<bool> {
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
