//! Where a family's lines go when their count changes: where the measured errors would even
//! out, at equal surface length, or spread as they are.

use super::length_profiles::LengthProfiles;

/// `n` lines placed so that every band would err alike: a band of width h erring e
/// (interpolation error grows as h²) asks for a line density of √e / h, so lines go at equal
/// steps of the cumulative √e of the measured bands.
pub(super) fn equidistributed(lines: &[f64], band_max: &[f64], n: usize) -> Vec<f64> {
    let top = band_max.iter().copied().fold(0.0, f64::max).max(1e-300);
    let weights: Vec<f64> = band_max.iter().map(|&e| e.max(1e-3 * top).sqrt()).collect();
    let total: f64 = weights.iter().sum();
    let mut out = vec![lines[0]];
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
    out.push(lines[lines.len() - 1]);
    out
}

/// `n` lines at equal surface length across the frame (a cumulative length profile), the first
/// and last at `ends` (the network's outer lines).
pub(super) fn equal_length(profile: &[f64], n: usize, ends: [f64; 2]) -> Vec<f64> {
    let mut lines: Vec<f64> = (0..n)
        .map(|k| {
            let x = k as f64 / (n - 1) as f64;
            LengthProfiles::split_at(profile, x)
        })
        .collect();
    lines[0] = ends[0];
    lines[n - 1] = ends[1];
    lines
}

/// `n` lines spread as `lines` are (their positions read at `n` evenly spaced fractional
/// indices): the same distribution with another count.
pub(super) fn respaced(lines: &[f64], n: usize) -> Vec<f64> {
    let last = (lines.len() - 1) as f64;
    (0..n)
        .map(|k| {
            let t = k as f64 / (n - 1) as f64 * last;
            let i = (t as usize).min(lines.len() - 2);
            lines[i] + (lines[i + 1] - lines[i]) * (t - i as f64)
        })
        .collect()
}
