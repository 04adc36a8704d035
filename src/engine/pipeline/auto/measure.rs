//! A network measured on a sampling: its warps solved, then the isometry error of every covered
//! texel the decal's limits keep, gathered per band and per leaf of the network.

use crate::engine::network::guiding_curves::Family;
use std::time::Instant;

use glam::DVec2;
use rayon::prelude::*;

use super::super::decal_limits::DecalLimits;
use super::leaves::{Leaves, band};
use super::sampling_memo::SamplingMemo;
use crate::engine::frame::{Frame, inside_frame};
use crate::engine::network::guiding_curves::GuidingCurve;
use crate::engine::network::{Network, RefinedCell};
use crate::engine::pipeline::{DecalSampling, PreparedScene, Warped};
use crate::engine::warp::{WarpGrid, WarpMap, WarpOptions, grid_warp_on};

/// One network measured on a sampling.
#[derive(Clone)]
pub(super) struct Measure {
    pub(super) max: f64,
    /// Per band of each family: the largest error of its texels.
    pub(super) band_r: Vec<f64>,
    pub(super) band_s: Vec<f64>,
    /// The network's leaf cells, with per leaf the largest error and the texels measured.
    pub(super) leaves: Leaves,
    pub(super) leaf_max: Vec<f64>,
    pub(super) leaf_texels: Vec<u32>,
    /// What was measured, for the bake of the network chosen: its curves, the warp per
    /// footprint, and the time they took.
    pub(super) warped: Warped,
}

impl Measure {
    /// The largest error in each band of a family's lines.
    pub(super) fn bands(&self, family: Family) -> &[f64] {
        match family {
            Family::Vertical => &self.band_r,
            Family::Horizontal => &self.band_s,
        }
    }

    /// One texel's error `e`, in band `i` of r, band `j` of s and `leaf`.
    fn add(&mut self, e: f64, [i, j, leaf]: [u32; 3]) {
        let (i, j, leaf) = (i as usize, j as usize, leaf as usize);
        self.max = self.max.max(e);
        self.band_r[i] = self.band_r[i].max(e);
        self.band_s[j] = self.band_s[j].max(e);
        self.leaf_max[leaf] = self.leaf_max[leaf].max(e);
        self.leaf_texels[leaf] += 1;
    }

    pub(super) fn bad(bands: &[f64], tolerance: f64) -> Vec<bool> {
        bands.iter().map(|&e| e > tolerance).collect()
    }
}

/// What one measure is made with.
pub(super) struct MeasureInput<'m> {
    pub(super) prepared: &'m PreparedScene,
    pub(super) frame: &'m Frame,
    pub(super) warp_options: WarpOptions,
    pub(super) limits: &'m DecalLimits,
}

/// What a network's warps are solved from: its curves, the samples they hold (per footprint),
/// its held cells.
pub(super) struct WarpInput {
    curves: Vec<GuidingCurve>,
    fixed: Vec<Vec<bool>>,
    held: Vec<RefinedCell>,
    sections_ms: f64,
}

/// The curves of `network` on `sampling` and what they hold (only new lines sectioned).
pub(super) fn warp_input(
    input: &MeasureInput<'_>,
    sampling: &DecalSampling<'_>,
    memo: &mut SamplingMemo,
    network: &Network,
) -> WarpInput {
    let t = Instant::now();
    let (curves, fixed) = memo
        .curves
        .curves(input.prepared, sampling, input.frame, network);
    WarpInput {
        curves,
        fixed,
        held: network.held_cells().copied().collect(),
        sections_ms: t.elapsed().as_secs_f64() * 1e3,
    }
}

/// The warps of `w` on `sampling`'s solve grids, each solve starting from `start`'s warp of
/// its footprint where given.
pub(super) fn solve_warps(
    input: &MeasureInput<'_>,
    sampling: &DecalSampling<'_>,
    grids: &[WarpGrid],
    w: WarpInput,
    start: Option<&[WarpMap]>,
) -> Warped {
    let t = Instant::now();
    let warps: Vec<WarpMap> = sampling
        .footprints
        .iter()
        .zip(grids)
        .zip(w.fixed)
        .enumerate()
        .map(|(k, ((fp, grid), fixed))| {
            let from = start.and_then(|warps| warps.get(k));
            grid_warp_on(grid, fp, fixed, &w.held, input.warp_options, from)
        })
        .collect();
    Warped {
        curves: w.curves,
        warps,
        sections_ms: w.sections_ms,
        warp_ms: t.elapsed().as_secs_f64() * 1e3,
    }
}

/// The errors of `warped` (a warp of `network`'s lines on `sampling`) over the covered texels
/// the decal's limits keep: the max, per band and per leaf of `network`.
pub(super) fn measured(
    input: &MeasureInput<'_>,
    sampling: &DecalSampling<'_>,
    memo: &mut SamplingMemo,
    network: &Network,
    warped: Warped,
) -> Measure {
    let leaves = Leaves::new(network);
    let n_leaves = leaves.leaves.len();
    let mut m = Measure {
        max: 0.0,
        band_r: vec![0.0; network.r_lines.len() - 1],
        band_s: vec![0.0; network.s_lines.len() - 1],
        leaves,
        leaf_max: vec![0.0; n_leaves],
        leaf_texels: vec![0; n_leaves],
        warped: Warped::default(),
    };
    let kept = memo.kept(input.prepared, sampling, input.frame, input.limits);
    // Texels inside the frame that no curve reaches, where they fall.
    let mut unreached: Vec<[u32; 3]> = Vec::new();
    for ((fp, warp), kept) in sampling.footprints.iter().zip(&warped.warps).zip(kept) {
        // Each covered texel's error and where it falls, in parallel (finding the leaf is most
        // of the work), then gathered; NaN for a texel the warp does not reach.
        let errors: Vec<Option<(f64, [u32; 3])>> = fp
            .samples
            .par_iter()
            .zip(&warp.rs)
            .zip(kept)
            .map(|((s, map), &kept)| {
                let e = match map {
                    Some(rs) if kept && inside_frame(*rs) => (*rs - s.exact).length(),
                    None if kept && s.inside() => f64::NAN,
                    _ => return None,
                };
                let x = s.exact.clamp(DVec2::ZERO, DVec2::ONE);
                let (i, j) = (band(&network.r_lines, x.x), band(&network.s_lines, x.y));
                let at = [i, j, m.leaves.locate(x)].map(|v| v as u32);
                Some((e, at))
            })
            .collect();
        for (e, at) in errors.into_iter().flatten() {
            if e.is_nan() {
                unreached.push(at);
            } else {
                m.add(e, at);
            }
        }
    }
    // No line reaches the surface (a frame far wider than the model, laid on the bounds of
    // what it sees, has its boundary lines just off the surface): an error of the whole frame
    // wherever the surface is. (Parts that only some lines miss stay uncovered, as in a bake.)
    if m.leaf_texels.iter().all(|&n| n == 0) {
        for at in unreached {
            m.add(1.0, at);
        }
    }
    m.warped = warped;
    m
}

/// The max isometry error of `network`'s warp over a sampling's covered texels (a network
/// compared with others on one sampling, without baking).
pub fn network_max_error(
    prepared: &PreparedScene,
    sampling: &DecalSampling<'_>,
    frame: &Frame,
    network: &Network,
) -> f64 {
    let input = MeasureInput {
        prepared,
        frame,
        warp_options: WarpOptions::default(),
        limits: &DecalLimits::default(),
    };
    let mut memo = SamplingMemo::new(1.0, false);
    let w = warp_input(&input, sampling, &mut memo, network);
    let warped = solve_warps(
        &input,
        sampling,
        memo.grids(sampling, input.warp_options),
        w,
        None,
    );
    measured(&input, sampling, &mut memo, network, warped).max
}
