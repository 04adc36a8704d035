//! The adaptive network (`network: auto`): guiding curves inserted where they are needed until
//! the max isometry error over the footprint is within a tolerance, or a curve budget is spent.
//!
//! Each round measures the warp's error against the exact projection, texel by texel, and marks
//! the bands of the network (between two neighbouring lines of a family) that hold a texel over
//! the tolerance. Splitting the marked bands of one family or of the other are both tried and
//! the one that lowers the error most per added line is kept. A band is split where the surface
//! under it is halved in length, not in frame fraction: the first fundamental form of the surface
//! over the frame, `|∂P/∂r|` and `|∂P/∂s|` (the frame's width or height stretched by the slope of
//! the surface along V), puts lines closer where the surface turns away from the view, which is
//! where the paper's 4×32 beats its 8×8.
//!
//! The search runs on textures reduced to [`SEARCH_SIDE`] texels a side, where a round costs
//! little; the chosen network is then checked on the bake's own textures and refined there if it
//! still misses.

use std::time::Instant;

use rayon::prelude::*;
use serde::Serialize;

use super::decal_limits::DecalLimits;
use super::{
    BakeControl, DecalBake, DecalSampling, Detail, PreparedScene, Stage, Warped, bake_warped,
    sample_decal_mapped,
};
use crate::engine::error::Result;
use crate::engine::frame::Frame;
use crate::engine::geodesic::Mapping;
use crate::engine::network::Network;
use crate::engine::network::guiding_curves::Family;
use crate::engine::warp::{WarpMap, WarpOptions};

mod carried_start;
mod cells;
mod curve_cache;
mod leaves;
mod length_profiles;
mod line_placement;
mod measure;
mod sampling_memo;

use carried_start::carried_start;
use cells::{Growth, refined_locally};
#[cfg(test)]
use leaves::band;
use length_profiles::LengthProfiles;
use line_placement::{equal_length, equidistributed, respaced};
pub use measure::network_max_error;
use measure::{Measure, MeasureInput, WarpInput, measured, solve_warps, warp_input};
use sampling_memo::SamplingMemo;

/// The default tolerance: 0.1% of the frame, about one decal pixel at 1024.
pub const DEFAULT_TOLERANCE: f64 = 1e-3;
/// The default budget of lines per family, boundaries included.
pub const DEFAULT_MAX_LINES: usize = 64;
/// Longest texture side the search runs at.
pub const SEARCH_SIDE: u32 = 256;

/// What `auto` aims for.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct AutoSettings {
    /// Max isometry error asked for, in frame fractions.
    pub tolerance: f64,
    /// Most lines per family, boundaries included.
    pub max_lines: usize,
    /// The decal's limits: texels they remove do not count (they never show the decal).
    pub limits: DecalLimits,
    /// How the frame meets the surface.
    pub mapping: Mapping,
}

impl Default for AutoSettings {
    fn default() -> Self {
        Self {
            tolerance: DEFAULT_TOLERANCE,
            max_lines: DEFAULT_MAX_LINES,
            limits: DecalLimits::default(),
            mapping: Mapping::Projected,
        }
    }
}

/// What `auto` found.
#[derive(Clone, Debug, Serialize)]
pub struct AutoOutcome {
    /// The tolerance asked for.
    pub tolerance: f64,
    /// The network chosen.
    pub network: Network,
    /// Its max isometry error on the full textures.
    pub error_max: f64,
    /// Whether the tolerance was met (false: the budget ran out first).
    pub met: bool,
    /// Refinement rounds (search and check together).
    pub rounds: usize,
    /// Warps solved to choose it.
    pub evaluations: usize,
    /// Wall time of the choice and the final bake, milliseconds.
    pub time_ms: f64,
}

/// Tolerances below this are met on a solve grid of every texel (the grid's interpolation
/// between nodes alone errs by about 2e-4 on the wine glass).
const PER_TEXEL_BELOW: f64 = 3e-4;

impl AutoSettings {
    /// The warp's solve for this tolerance.
    pub fn warp_options(&self) -> WarpOptions {
        WarpOptions {
            max_solve_nodes: if self.tolerance < PER_TEXEL_BELOW {
                u32::MAX
            } else {
                WarpOptions::default().max_solve_nodes
            },
            ..WarpOptions::default()
        }
    }
}

/// `lines` with every marked band split where its surface length halves.
fn split_bands(lines: &[f64], bad: &[bool], profile: &[f64]) -> Vec<f64> {
    let mut out = vec![lines[0]];
    for (k, pair) in lines.windows(2).enumerate() {
        if bad[k] {
            out.push(LengthProfiles::split(profile, pair[0], pair[1]));
        }
        out.push(pair[1]);
    }
    out
}

/// The search's context: what it measures on and what it has spent.
struct Search<'s> {
    prepared: &'s PreparedScene,
    frame: &'s Frame,
    settings: AutoSettings,
    control: BakeControl<'s>,
    rounds: usize,
    evaluations: usize,
    /// The family the last refinement added to.
    preferred: Family,
    /// Refinement stops once the network's lines are longer than this (another network met
    /// the target with that length).
    length_budget: f64,
    /// What is kept of the sampling measured on.
    memo: SamplingMemo,
    /// Where the next solve from no network near it starts: the search's map carried onto the
    /// bake's textures.
    carried: Option<Vec<WarpMap>>,
}

impl Search<'_> {
    /// `network` measured on `sampling`, its warp starting from `from`'s (a measure of a
    /// network near it on the same sampling). Where the memo keeps warps, a network whose lines
    /// and held cells cover what an earlier one's did takes that one's warp.
    fn measure(
        &mut self,
        sampling: &DecalSampling<'_>,
        network: &Network,
        from: Option<&Measure>,
    ) -> Measure {
        let mut all = self.measure_all(sampling, std::slice::from_ref(network), from);
        all.remove(0)
    }

    /// Each of `networks` measured as by [`Self::measure`], the warps solved side by side (a
    /// solve leaves a core idle for much of its time).
    fn measure_all(
        &mut self,
        sampling: &DecalSampling<'_>,
        networks: &[Network],
        from: Option<&Measure>,
    ) -> Vec<Measure> {
        let input = MeasureInput {
            prepared: self.prepared,
            frame: self.frame,
            warp_options: self.settings.warp_options(),
            limits: &self.settings.limits,
        };
        let inputs: Vec<Option<WarpInput>> = networks
            .iter()
            .map(|n| {
                self.memo
                    .warped(n)
                    .is_none()
                    .then(|| warp_input(&input, sampling, &mut self.memo, n))
            })
            .collect();
        // The first solve on the bake's textures starts from the search's map.
        let carried = if from.is_none() {
            self.carried.take()
        } else {
            None
        };
        let start = from.map(|m| &m.warped.warps[..]).or(carried.as_deref());
        let grids = self.memo.grids(sampling, input.warp_options);
        let solved: Vec<Option<Warped>> = inputs
            .into_par_iter()
            .map(|w| w.map(|w| solve_warps(&input, sampling, grids, w, start)))
            .collect();
        networks
            .iter()
            .zip(solved)
            .map(|(n, solved)| {
                let warped = match solved {
                    Some(w) => {
                        self.evaluations += 1;
                        self.memo.keep_warped(n, &w);
                        w
                    }
                    None => self.memo.warped(n).cloned().unwrap_or_default(),
                };
                measured(&input, sampling, &mut self.memo, n, warped)
            })
            .collect()
    }

    /// Refines `network` on `sampling` until its error is within `target` or the budget is
    /// spent; returns the network and its error. With `growth` [`Growth::WholeLines`], whole
    /// lines are added while they pay, then cells refined; with [`Growth::Cells`] only cells.
    fn refine(
        &mut self,
        sampling: &DecalSampling<'_>,
        mut network: Network,
        target: f64,
        growth: Growth,
    ) -> Result<(Network, Measure)> {
        let profiles = LengthProfiles::new(
            self.prepared,
            &sampling.footprints,
            self.frame,
            sampling.wrapped.is_some(),
        );
        let max_lines = self.settings.max_lines;
        let fits = move |n: &[f64]| n.len() <= max_lines;
        let mut current = self.measure(sampling, &network, None);
        // The measure before the last local round: which cuts lowered the error.
        let mut before: Option<Measure> = None;
        // Once whole lines stop paying (or the budget of lines is spent), the cells that still
        // miss are refined on their own.
        let mut local = growth == Growth::Cells || !network.cells.is_empty();
        while current.max > target && network.curve_length() <= self.length_budget {
            self.control.check()?;
            self.rounds += 1;
            self.control.report(&Stage::ChoosingNetwork {
                network: network.label(),
                over_tolerance: current.max / target,
            });
            if local {
                match refined_locally(
                    &network,
                    &current,
                    before.as_ref(),
                    target,
                    &profiles,
                    self.frame,
                    self.memo.texel_weight,
                ) {
                    Some(c) => {
                        let next = self.measure(sampling, &c, Some(&current));
                        before = Some(std::mem::replace(&mut current, next));
                        network = c;
                        continue;
                    }
                    None => break,
                }
            }
            // Close to the target, growing one family where the errors would even out may be
            // enough.
            if current.max < CLOSE * target
                && let Some((c, m)) = self.grown(sampling, &network, &current, target)
            {
                network = c;
                current = m;
                continue;
            }
            let bad_r = Measure::bad(&current.band_r, target);
            let bad_s = Measure::bad(&current.band_s, target);
            let r_split = split_bands(&network.r_lines, &bad_r, &profiles.r);
            let s_split = split_bands(&network.s_lines, &bad_s, &profiles.s);
            let mut candidates = Vec::new();
            if r_split.len() > network.r_lines.len() && fits(&r_split) {
                candidates.push(Network {
                    r_lines: r_split.clone(),
                    ..network.clone()
                });
            }
            if s_split.len() > network.s_lines.len() && fits(&s_split) {
                candidates.push(Network {
                    s_lines: s_split.clone(),
                    ..network.clone()
                });
            }
            let mut best: Option<(f64, Network, Measure)> = None;
            let measures = self.measure_all(sampling, &candidates, Some(&current));
            for (c, m) in candidates.into_iter().zip(measures) {
                let added = c.curve_length() - network.curve_length();
                let gain = (current.max / m.max.max(1e-300)).ln() / added.max(1e-9);
                if best.as_ref().is_none_or(|b| gain > b.0) {
                    best = Some((gain, c, m));
                }
            }
            match best {
                Some((gain, c, m)) if gain > 0.0 => {
                    self.preferred = if c.r_lines.len() == network.r_lines.len() {
                        Family::Horizontal
                    } else {
                        Family::Vertical
                    };
                    network = c;
                    current = m;
                    // Lines that, gaining as the last did, would need more than the length
                    // another network met the target with hand over to cells now.
                    let needed = (current.max / target).ln().max(0.0) / gain;
                    local = network.curve_length() + needed > self.length_budget;
                }
                // Neither family alone helps: split both where marked, if the budget allows.
                Some(_) if fits(&r_split) && fits(&s_split) => {
                    network = Network {
                        r_lines: r_split,
                        s_lines: s_split,
                        cells: Vec::new(),
                    };
                    current = self.measure(sampling, &network, Some(&current));
                }
                _ => local = true,
            }
        }
        Ok((network, current))
    }

    /// The network with one family grown by the lines its error asks for (interpolation error
    /// falls as the square of the band width: √(error / target) times the bands), placed by
    /// [`equidistributed`], when that meets `target`.
    fn grown(
        &mut self,
        sampling: &DecalSampling<'_>,
        network: &Network,
        current: &Measure,
        target: f64,
    ) -> Option<(Network, Measure)> {
        // The family the search last refined is the likelier one.
        for family in [self.preferred, self.preferred.other()] {
            let (lines, bands) = (network.family_lines(family), current.bands(family));
            let now = lines.len() - 1;
            let wanted = ((now as f64) * (current.max / target).sqrt()).round() as usize;
            let least = wanted.max(now + 1);
            // The estimate, then one band more should it fall short.
            for bands_wanted in [least, least + 1] {
                let count = bands_wanted + 1;
                if count > self.settings.max_lines {
                    break;
                }
                let mut c = network.clone();
                *c.family_lines_mut(family) = equidistributed(lines, bands, count);
                let m = self.measure(sampling, &c, Some(current));
                if m.max <= target {
                    self.preferred = family;
                    return Some((c, m));
                }
            }
        }
        None
    }

    /// Takes lines away while the tolerance still holds: each family respaced with one line
    /// fewer, the larger family first (bisection adds lines in powers of two; the need rarely
    /// comes in those).
    /// `thorough`: also the network's own spread and equal surface length (else only where
    /// the errors even out, one try per family: the check on full textures, where each try
    /// costs a full warp).
    fn thin(
        &mut self,
        sampling: &DecalSampling<'_>,
        mut network: Network,
        mut current: Measure,
        thorough: bool,
    ) -> Result<(Network, Measure)> {
        // Whole lines are not taken away from under refined cells.
        if !network.cells.is_empty() {
            return Ok((network, current));
        }
        let profiles = LengthProfiles::new(
            self.prepared,
            &sampling.footprints,
            self.frame,
            sampling.wrapped.is_some(),
        );
        let mut stuck = [false; 2];
        // On the full textures each try is a full warp: a few, for the last lines grown.
        let mut tries = if thorough {
            usize::MAX
        } else {
            FULL_THIN_TRIES
        };
        while !(stuck[0] && stuck[1]) && tries > 0 {
            tries -= 1;
            self.control.check()?;
            let r_first = network.r_lines.len() >= network.s_lines.len();
            let family = if (r_first && !stuck[0]) || stuck[1] {
                Family::Vertical
            } else {
                Family::Horizontal
            };
            let (lines, profile, bands) = (
                network.family_lines(family),
                profiles.across(family),
                current.bands(family),
            );
            if lines.len() <= 2 {
                stuck[family.index()] = true;
                continue;
            }
            // One line fewer: where the measured errors would be even, spread as now, or at
            // equal surface length.
            let n = lines.len() - 1;
            let mut options = vec![equidistributed(lines, bands, n)];
            if thorough {
                options.push(respaced(lines, n));
                options.push(equal_length(profile, n, [lines[0], lines[n]]));
            }
            let mut taken = false;
            for fewer in options {
                let mut candidate = network.clone();
                *candidate.family_lines_mut(family) = fewer;
                let m = self.measure(sampling, &candidate, Some(&current));
                if m.max <= self.settings.tolerance {
                    network = candidate;
                    current = m;
                    taken = true;
                    break;
                }
            }
            stuck[family.index()] = !taken;
        }
        Ok((network, current))
    }
}

/// Lines taken away on the full textures at most (each a full warp).
const FULL_THIN_TRIES: usize = 2;

/// A measure within this factor of the target tries growing a family evenly before bisecting
/// bands.
const CLOSE: f64 = 4.0;

/// The search on reduced textures aims this far below the tolerance, so that the check on the
/// full textures rarely needs another round.
const SEARCH_MARGIN: f64 = 0.9;

/// Bakes a decal with the network chosen for `settings`: searched on reduced textures, checked
/// and if needed refined on the textures of `control`'s detail, then baked there.
///
/// # Errors
/// As [`super::bake_decal`], and [`crate::engine::error::Error::Cancelled`].
pub fn bake_decal_auto(
    prepared: &PreparedScene,
    frame: &Frame,
    settings: AutoSettings,
    resolution: u32,
    control: BakeControl<'_>,
) -> Result<(DecalBake, AutoOutcome)> {
    let start = Instant::now();
    let mut search = Search {
        prepared,
        frame,
        settings,
        control,
        rounds: 0,
        evaluations: 0,
        preferred: Family::Horizontal,
        length_budget: f64::INFINITY,
        memo: SamplingMemo::new(1.0, false),
        carried: None,
    };
    let tol = settings.tolerance;
    let mut network = Network::uniform(2, 2)?;
    let search_side = match control.detail {
        Detail::Full => SEARCH_SIDE,
        Detail::Preview(side) => side,
    };
    let full_side = (0..prepared.scene.materials.len() as u32)
        .map(|m| {
            let (w, h) = prepared.bake_size(m, resolution, control.detail);
            w.max(h)
        })
        .max()
        .unwrap_or(0);
    // Fine tolerances lie below what reduced textures resolve: those search on the bake's own.
    let mut searched = None;
    if search_side < full_side && tol >= PER_TEXEL_BELOW {
        let reduced = BakeControl {
            detail: Detail::Preview(search_side),
            cancelled: control.cancelled,
            progress: control.progress,
        };
        let sampling = sample_decal_mapped(prepared, frame, settings.mapping, resolution, reduced)?;
        search.memo = SamplingMemo::new(
            (f64::from(full_side) / f64::from(search_side)).powi(2),
            true,
        );
        // Both ways of growing, the shorter network that meets the target kept: whole lines
        // suit smooth surfaces seen at a slant (a glass, a can), cells rough or creased ones.
        let target = SEARCH_MARGIN * tol;
        let cells = search.refine(&sampling, network.clone(), target, Growth::Cells)?;
        // Whole lines need not grow past the length the cells met the target with.
        if cells.1.max <= target {
            search.length_budget = cells.0.curve_length();
        }
        let (found, m) = search.refine(&sampling, network, target, Growth::WholeLines)?;
        let whole = if m.max <= tol && found.curve_length() <= search.length_budget {
            search.thin(&sampling, found, m, true)?
        } else {
            (found, m)
        };
        search.length_budget = f64::INFINITY;
        let better = |a: &(Network, Measure), b: &(Network, Measure)| match (
            a.1.max <= target,
            b.1.max <= target,
        ) {
            (true, true) => a.0.curve_length() <= b.0.curve_length(),
            (met, other) if met != other => met,
            _ => a.1.max <= b.1.max,
        };
        let chosen = if better(&whole, &cells) { whole } else { cells };
        network = chosen.0;
        searched = Some((sampling, chosen.1.warped.warps));
    }
    let sampling = sample_decal_mapped(prepared, frame, settings.mapping, resolution, control)?;
    search.memo = SamplingMemo::new(1.0, false);
    search.carried = searched.map(|(coarse, warps)| carried_start(&coarse, &warps, &sampling));
    let evaluations_before = search.evaluations;
    let (mut network, mut current) = search.refine(&sampling, network, tol, Growth::WholeLines)?;
    // Grown on the full textures: see whether a line less still holds.
    if search.evaluations > evaluations_before + 1 && current.max <= tol {
        (network, current) = search.thin(&sampling, network, current, false)?;
    }
    let error_max = current.max;
    // The last measure is of this network on these textures: its warps are the bake's.
    let bake = bake_warped(sampling, current.warped, &network)?;
    let outcome = AutoOutcome {
        tolerance: tol,
        network,
        error_max,
        met: error_max <= tol,
        rounds: search.rounds,
        evaluations: search.evaluations,
        time_ms: start.elapsed().as_secs_f64() * 1e3,
    };
    Ok((bake, outcome))
}

#[cfg(test)]
mod tests {
    use super::length_profiles::PROFILE_BINS;
    use super::*;

    #[test]
    fn bands_hold_their_points_and_splits_follow_surface_length() {
        let lines = [0.0, 0.25, 1.0];
        assert_eq!(band(&lines, 0.0), 0);
        assert_eq!(band(&lines, 0.3), 1);
        assert_eq!(band(&lines, 1.0), 1);
        // A flat profile halves at the middle; a profile three times as dense on the left half
        // halves inside the left half.
        let flat: Vec<f64> = (0..=PROFILE_BINS)
            .map(|i| i as f64 / PROFILE_BINS as f64)
            .collect();
        assert!((LengthProfiles::split(&flat, 0.0, 1.0) - 0.5).abs() < 1e-9);
        let mut dense = vec![0.0];
        for i in 0..PROFILE_BINS {
            let d = if i < PROFILE_BINS / 2 { 3.0 } else { 1.0 };
            dense.push(dense[i] + d / PROFILE_BINS as f64);
        }
        let x = LengthProfiles::split(&dense, 0.0, 1.0);
        assert!((x - 1.0 / 3.0).abs() < 1e-6, "{x}");
        let split = split_bands(&[0.0, 0.5, 1.0], &[false, true], &flat);
        assert_eq!(split.len(), 4);
        assert!((split[2] - 0.75).abs() < 1e-9);
    }
}
