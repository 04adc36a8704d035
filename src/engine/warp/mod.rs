//! The grid-distortion warp (the paper's §4): frame coordinates for every texel of the
//! footprint from the biharmonic interpolation of the guiding curves.
//!
//! The curves are rasterised into the texel grid: each texel a curve of the same UV chart passes
//! through becomes a constraint holding the frame coordinates of its own surface point (the
//! curve sampled at texel resolution, so constraints are exact to the texel and a plane is
//! reproduced exactly). Between the constraints Δ²f = 0, on the footprint's texels, each chart
//! (and each repetition of a tiled chart) separately ([`biharmonic`]). Parts of the
//! footprint that no curve reaches are left uncovered.

pub mod biharmonic;
pub mod multigrid;

mod constraints;
mod solve_grid;

use glam::DVec2;
use rayon::prelude::*;

use super::footprint::Footprint;
use super::network::RefinedCell;
use super::network::guiding_curves::GuidingCurve;
use biharmonic::{GridProblem, SolveOptions, SolveStart, SolveStats, solve_from};
pub use constraints::{constrained_samples, curve_texels, on_outline};
use constraints::{held_samples, pinned_patches, reached_by_constraints};
use solve_grid::SolvedGrid;
pub use solve_grid::WarpGrid;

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

/// The warp over a footprint: the curves' texels, and those of the network's `held` cells, at
/// their exact coordinates, biharmonic between.
pub fn grid_warp(
    fp: &Footprint,
    curves: &[GuidingCurve],
    held: &[RefinedCell],
    options: WarpOptions,
) -> WarpMap {
    let mut grid = WarpGrid::new(fp, options);
    let nodes = std::mem::take(&mut grid.nodes);
    let fixed = constrained_samples(fp, curves);
    warp_with_nodes(&grid, nodes, fp, fixed, held, options, None)
}

/// The warp over a footprint on its solve grid `grid` (made with the same `options`), the texels
/// `fixed` (per sample: a curve crosses it) and those of the `held` cells at their exact
/// coordinates; the solve starts from `start` where given (the warp of this footprint for a
/// network a little coarser: its map and its solve's residual scale), which saves most of its
/// iterations.
pub fn grid_warp_on(
    grid: &WarpGrid,
    fp: &Footprint,
    fixed: Vec<bool>,
    held: &[RefinedCell],
    options: WarpOptions,
    start: Option<&WarpMap>,
) -> WarpMap {
    warp_with_nodes(grid, grid.nodes.clone(), fp, fixed, held, options, start)
}

/// As [`grid_warp_on`], with the grid's nodes given apart (`nodes`, to be modified).
fn warp_with_nodes(
    grid: &WarpGrid,
    mut p: GridProblem,
    fp: &Footprint,
    mut fixed: Vec<bool>,
    held: &[RefinedCell],
    options: WarpOptions,
    start: Option<&WarpMap>,
) -> WarpMap {
    let held_texels = held_samples(fp, held);
    let held = held_texels.iter().filter(|&&h| h).count();
    for (f, h) in fixed.iter_mut().zip(&held_texels) {
        *f |= *h;
    }
    // The outline counts only where the curves reach the patch: it does not pin a patch alone.
    if options.pin_outline && fixed.iter().any(|&f| f) {
        for (f, o) in fixed.iter_mut().zip(&grid.outline) {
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
    // A node is held when a curve crosses its block (in its patch), at the exact frame
    // coordinates of its own surface point.
    for ((s, &c), _) in fp
        .samples
        .iter()
        .zip(&grid.block)
        .zip(&fixed)
        .filter(|(_, f)| **f)
    {
        let c = c as usize;
        if p.active[c] && p.chart[c] == s.patch {
            p.fixed[c] = true;
        }
    }
    let reached = reached_by_constraints(&p, &pinned_patches(&p));
    for (a, r) in p.active.iter_mut().zip(&reached) {
        *a &= *r;
    }
    let n = p.active.len();
    let start = start.filter(|m| m.rs.len() == fp.samples.len());
    let values = start.map(|m| {
        let mut x = [vec![f64::NAN; n], vec![f64::NAN; n]];
        for ((v, &c), _) in
            m.rs.iter()
                .zip(&grid.block)
                .zip(&grid.is_node)
                .filter(|(_, n)| **n)
        {
            if let Some(v) = v {
                x[0][c as usize] = v.x;
                x[1][c as usize] = v.y;
            }
        }
        x
    });
    // A start solved with no scale (no unknowns, or none yet) gives none.
    let scale = start
        .map(|m| m.stats.scale)
        .filter(|s| s.iter().all(|&v| v > 0.0));
    let start = values.as_ref().map(|values| SolveStart { values, scale });
    let (x, stats) = solve_from(&p, options.solve, start);
    let solved = SolvedGrid {
        layout: &grid.layout,
        problem: &p,
        x: &x,
    };
    rs.par_iter_mut()
        .zip(&fp.samples)
        .zip(&fixed)
        .for_each(|((out, s), &fixed)| {
            // Held texels keep their exact coordinates whatever the solve grid's step.
            *out = if fixed {
                Some(s.exact)
            } else {
                solved.at(fp, s)
            };
        });
    WarpMap {
        rs,
        constrained,
        held,
        stats,
    }
}
