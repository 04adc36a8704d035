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

use glam::DVec2;
use serde::Serialize;

use super::error::Result;
use super::footprint::Footprint;
use super::frame::{Frame, inside_frame};
use super::network::Network;
use super::pipeline::{
    BakeControl, DecalBake, DecalSampling, Detail, Method, PreparedScene, bake_sampled,
    sample_decal, sampled_curves,
};
use super::warp::{WarpOptions, grid_warp};

/// The default tolerance: 0.1% of the frame, about one decal pixel at 1024.
pub const DEFAULT_TOLERANCE: f64 = 1e-3;
/// The default budget of lines per family, boundaries included.
pub const DEFAULT_MAX_LINES: usize = 64;
/// Longest texture side the search runs at.
pub const SEARCH_SIDE: u32 = 256;
/// Bins of the surface-length profiles along r and s.
const PROFILE_BINS: usize = 128;
/// A split stays this far (in parts of the band) from the band's ends.
const SPLIT_MARGIN: f64 = 0.2;

/// What `auto` aims for.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct AutoSettings {
    /// Max isometry error asked for, in frame fractions.
    pub tolerance: f64,
    /// Most lines per family, boundaries included.
    pub max_lines: usize,
}

impl Default for AutoSettings {
    fn default() -> Self {
        Self {
            tolerance: DEFAULT_TOLERANCE,
            max_lines: DEFAULT_MAX_LINES,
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

/// One network measured on a sampling.
struct Measure {
    max: f64,
    /// Per band of each family: the largest error of its texels.
    band_r: Vec<f64>,
    band_s: Vec<f64>,
}

impl Measure {
    fn bad(bands: &[f64], tolerance: f64) -> Vec<bool> {
        bands.iter().map(|&e| e > tolerance).collect()
    }
}

/// The band of `lines` (sorted, 0 and 1 included) holding `x`.
fn band(lines: &[f64], x: f64) -> usize {
    lines
        .partition_point(|&l| l <= x)
        .saturating_sub(1)
        .min(lines.len().saturating_sub(2))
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

fn measure(
    prepared: &PreparedScene,
    sampling: &DecalSampling<'_>,
    frame: &Frame,
    network: &Network,
    warp_options: WarpOptions,
) -> Measure {
    let curves = sampled_curves(prepared, sampling, frame, network);
    let mut m = Measure {
        max: 0.0,
        band_r: vec![0.0; network.r_lines.len() - 1],
        band_s: vec![0.0; network.s_lines.len() - 1],
    };
    for fp in &sampling.footprints {
        let warp = grid_warp(fp, &curves, warp_options);
        for (s, map) in fp.samples.iter().zip(&warp.rs) {
            let Some(rs) = map.filter(|&rs| inside_frame(rs)) else {
                continue;
            };
            let e = (rs - s.exact).length();
            m.max = m.max.max(e);
            let x = s.exact.clamp(DVec2::ZERO, DVec2::ONE);
            let (i, j) = (band(&network.r_lines, x.x), band(&network.s_lines, x.y));
            m.band_r[i] = m.band_r[i].max(e);
            m.band_s[j] = m.band_s[j].max(e);
        }
    }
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
    measure(prepared, sampling, frame, network, WarpOptions::default()).max
}

/// Cumulative surface length across the frame along r and along s (each ending at its total),
/// from the slope of the surface along V under the footprints' texels.
struct LengthProfiles {
    r: Vec<f64>,
    s: Vec<f64>,
}

impl LengthProfiles {
    fn new(prepared: &PreparedScene, footprints: &[Footprint], frame: &Frame) -> Self {
        let mut sums = [[0.0f64; PROFILE_BINS]; 2];
        let mut counts = [[0.0f64; PROFILE_BINS]; 2];
        for fp in footprints {
            for s in fp.samples.iter().filter(|s| s.inside()) {
                let Some(g) = depth_gradient(prepared, frame, s.tri as usize) else {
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
    fn length_at(profile: &[f64], x: f64) -> f64 {
        let f = x.clamp(0.0, 1.0) * PROFILE_BINS as f64;
        let i = (f as usize).min(PROFILE_BINS - 1);
        profile[i] + (profile[i + 1] - profile[i]) * (f - i as f64)
    }

    /// Where in [a, b] the profile reaches `length` (bisection: the profile is increasing).
    fn reaching(profile: &[f64], a: f64, b: f64, length: f64) -> f64 {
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
    fn split_at(profile: &[f64], fraction: f64) -> f64 {
        let total = profile[PROFILE_BINS];
        Self::reaching(profile, 0.0, 1.0, fraction * total)
    }

    /// Where the surface length of [a, b] is halved (kept off the ends by the margin).
    fn split(profile: &[f64], a: f64, b: f64) -> f64 {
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
    /// The family (0: r, 1: s) the last refinement added to.
    preferred: usize,
}

impl Search<'_> {
    fn measure(&mut self, sampling: &DecalSampling<'_>, network: &Network) -> Measure {
        self.evaluations += 1;
        measure(
            self.prepared,
            sampling,
            self.frame,
            network,
            self.settings.warp_options(),
        )
    }

    /// Refines `network` on `sampling` until its error is within `target` or the budget is
    /// spent; returns the network and its error.
    fn refine(
        &mut self,
        sampling: &DecalSampling<'_>,
        mut network: Network,
        target: f64,
    ) -> Result<(Network, Measure)> {
        let profiles = LengthProfiles::new(self.prepared, &sampling.footprints, self.frame);
        let max_lines = self.settings.max_lines;
        let fits = move |n: &[f64]| n.len() <= max_lines;
        let mut current = self.measure(sampling, &network);
        while current.max > target {
            self.control.check()?;
            self.rounds += 1;
            self.control.report(&format!(
                "choosing the network ({}, {:.1}× the tolerance)",
                network.label(),
                current.max / target
            ));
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
                    s_lines: network.s_lines.clone(),
                });
            }
            if s_split.len() > network.s_lines.len() && fits(&s_split) {
                candidates.push(Network {
                    r_lines: network.r_lines.clone(),
                    s_lines: s_split.clone(),
                });
            }
            let mut best: Option<(f64, Network, Measure)> = None;
            for c in candidates {
                let m = self.measure(sampling, &c);
                let added = (c.line_count() - network.line_count()) as f64;
                let gain = (current.max / m.max.max(1e-300)).ln() / added;
                if best.as_ref().is_none_or(|b| gain > b.0) {
                    best = Some((gain, c, m));
                }
            }
            match best {
                Some((gain, c, m)) if gain > 0.0 => {
                    self.preferred = usize::from(c.r_lines.len() == network.r_lines.len());
                    network = c;
                    current = m;
                }
                // Neither family alone helps: split both where marked, if the budget allows.
                Some(_) if fits(&r_split) && fits(&s_split) => {
                    network = Network {
                        r_lines: r_split,
                        s_lines: s_split,
                    };
                    current = self.measure(sampling, &network);
                }
                _ => break,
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
        let order = if self.preferred == 0 { [0, 1] } else { [1, 0] };
        for family in order {
            let (lines, bands) = if family == 0 {
                (&network.r_lines, &current.band_r)
            } else {
                (&network.s_lines, &current.band_s)
            };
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
                let more = equidistributed(lines, bands, count);
                if family == 0 {
                    c.r_lines = more;
                } else {
                    c.s_lines = more;
                }
                let m = self.measure(sampling, &c);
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
        let profiles = LengthProfiles::new(self.prepared, &sampling.footprints, self.frame);
        let mut stuck = [false; 2];
        while !(stuck[0] && stuck[1]) {
            self.control.check()?;
            let r_first = network.r_lines.len() >= network.s_lines.len();
            let family = if (r_first && !stuck[0]) || stuck[1] {
                0
            } else {
                1
            };
            let (lines, profile, bands) = if family == 0 {
                (&network.r_lines, &profiles.r, &current.band_r)
            } else {
                (&network.s_lines, &profiles.s, &current.band_s)
            };
            if lines.len() <= 2 {
                stuck[family] = true;
                continue;
            }
            // One line fewer: where the measured errors would be even, spread as now, or at
            // equal surface length.
            let n = lines.len() - 1;
            let mut options = vec![equidistributed(lines, bands, n)];
            if thorough {
                options.push(respaced(lines, n));
                options.push(equal_length(profile, n));
            }
            let mut taken = false;
            for fewer in options {
                let mut candidate = network.clone();
                if family == 0 {
                    candidate.r_lines = fewer;
                } else {
                    candidate.s_lines = fewer;
                }
                let m = self.measure(sampling, &candidate);
                if m.max <= self.settings.tolerance {
                    network = candidate;
                    current = m;
                    taken = true;
                    break;
                }
            }
            stuck[family] = !taken;
        }
        Ok((network, current))
    }
}

/// `n` lines placed so that every band would err alike: a band of width h erring e
/// (interpolation error grows as h²) asks for a line density of √e / h, so lines go at equal
/// steps of the cumulative √e of the measured bands.
fn equidistributed(lines: &[f64], band_max: &[f64], n: usize) -> Vec<f64> {
    let top = band_max.iter().copied().fold(0.0, f64::max).max(1e-300);
    let weights: Vec<f64> = band_max.iter().map(|&e| e.max(1e-3 * top).sqrt()).collect();
    let total: f64 = weights.iter().sum();
    let mut out = vec![0.0];
    let (mut band, mut before) = (0, 0.0);
    for k in 1..n - 1 {
        let want = total * k as f64 / (n - 1) as f64;
        while band + 1 < weights.len() && before + weights[band] < want {
            before += weights[band];
            band += 1;
        }
        let f = ((want - before) / weights[band]).clamp(0.0, 1.0);
        out.push(lines[band] + (lines[band + 1] - lines[band]) * f);
    }
    out.push(1.0);
    out
}

/// `n` lines at equal surface length across the frame (a cumulative length profile).
fn equal_length(profile: &[f64], n: usize) -> Vec<f64> {
    let mut lines: Vec<f64> = (0..n)
        .map(|k| {
            let x = k as f64 / (n - 1) as f64;
            LengthProfiles::split_at(profile, x)
        })
        .collect();
    lines[0] = 0.0;
    lines[n - 1] = 1.0;
    lines
}

/// `n` lines spread as `lines` are (their positions read at `n` evenly spaced fractional
/// indices): the same distribution with another count.
fn respaced(lines: &[f64], n: usize) -> Vec<f64> {
    let last = (lines.len() - 1) as f64;
    (0..n)
        .map(|k| {
            let t = k as f64 / (n - 1) as f64 * last;
            let i = (t as usize).min(lines.len() - 2);
            lines[i] + (lines[i + 1] - lines[i]) * (t - i as f64)
        })
        .collect()
}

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
/// As [`super::pipeline::bake_decal`], and [`super::error::Error::Cancelled`].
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
        preferred: 1,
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
    if search_side < full_side && tol >= PER_TEXEL_BELOW {
        let reduced = BakeControl {
            detail: Detail::Preview(search_side),
            cancelled: control.cancelled,
            progress: control.progress,
        };
        let sampling = sample_decal(prepared, frame, resolution, reduced)?;
        let (found, m) = search.refine(&sampling, network, SEARCH_MARGIN * tol)?;
        network = if m.max <= tol {
            search.thin(&sampling, found, m, true)?.0
        } else {
            found
        };
    }
    let sampling = sample_decal(prepared, frame, resolution, control)?;
    let evaluations_before = search.evaluations;
    let (mut network, mut current) = search.refine(&sampling, network, tol)?;
    // Grown on the full textures: see whether a line less still holds.
    if search.evaluations > evaluations_before + 1 && current.max <= tol {
        (network, current) = search.thin(&sampling, network, current, false)?;
    }
    let error_max = current.max;
    let bake = bake_sampled(
        prepared,
        sampling,
        frame,
        &network,
        Method::Warp,
        settings.warp_options(),
        control,
    )?;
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
