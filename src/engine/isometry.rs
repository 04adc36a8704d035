//! The isometry error (SPEC): per covered texel, the distance between the frame coordinates a
//! map assigns and the exact ones, summarised as max, p99 and rms.

use glam::DVec2;
use serde::Serialize;

/// Error statistics in frame fractions (or decal pixels, scaled).
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize)]
pub struct ErrorStats {
    /// Largest error.
    pub max: f64,
    /// 99th percentile.
    pub p99: f64,
    /// Root mean square.
    pub rms: f64,
}

impl ErrorStats {
    /// Statistics of a list of distances (zeros when empty).
    pub fn of(mut d: Vec<f64>) -> Self {
        if d.is_empty() {
            return Self::default();
        }
        let rms = (d.iter().map(|v| v * v).sum::<f64>() / d.len() as f64).sqrt();
        let k = ((d.len() as f64 * 0.99).ceil() as usize).clamp(1, d.len()) - 1;
        let (_, p99, _) = d.select_nth_unstable_by(k, f64::total_cmp);
        let p99 = *p99;
        let max = d.iter().copied().fold(0.0, f64::max);
        Self { max, p99, rms }
    }

    /// The same statistics scaled (frame fractions to decal pixels).
    pub fn scaled(self, k: f64) -> Self {
        Self {
            max: self.max * k,
            p99: self.p99 * k,
            rms: self.rms * k,
        }
    }
}

/// The best affine map from texel UV to frame coordinates over the given texels (least
/// squares): the naive mapping, where the decal is simply placed in parameter space.
pub fn naive_affine_error(uv: &[DVec2], exact: &[DVec2]) -> ErrorStats {
    if uv.len() < 3 {
        return ErrorStats::default();
    }
    // Normal equations of [u v 1] · [a b]ᵀ = [r s], centred for conditioning.
    let n = uv.len() as f64;
    let mu = uv.iter().copied().sum::<DVec2>() / n;
    let me = exact.iter().copied().sum::<DVec2>() / n;
    let (mut suu, mut suv, mut svv) = (0.0, 0.0, 0.0);
    let (mut sur, mut svr, mut sus, mut svs) = (0.0, 0.0, 0.0, 0.0);
    for (p, e) in uv.iter().zip(exact) {
        let (d, f) = (*p - mu, *e - me);
        suu += d.x * d.x;
        suv += d.x * d.y;
        svv += d.y * d.y;
        sur += d.x * f.x;
        svr += d.y * f.x;
        sus += d.x * f.y;
        svs += d.y * f.y;
    }
    let det = suu * svv - suv * suv;
    if det.abs() < 1e-300 {
        return ErrorStats::default();
    }
    let solve = |a: f64, b: f64| DVec2::new((a * svv - b * suv) / det, (b * suu - a * suv) / det);
    let gr = solve(sur, svr);
    let gs = solve(sus, svs);
    let d = uv
        .iter()
        .zip(exact)
        .map(|(p, e)| {
            let q = *p - mu;
            (me + DVec2::new(gr.dot(q), gs.dot(q)) - *e).length()
        })
        .collect();
    ErrorStats::of(d)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn statistics_of_known_values() {
        let s = ErrorStats::of((1..=100).map(f64::from).collect());
        assert_eq!(s.max, 100.0);
        assert_eq!(s.p99, 99.0);
        assert!((s.rms - (338_350.0_f64 / 100.0).sqrt()).abs() < 1e-9);
    }

    #[test]
    fn naive_error_vanishes_for_affine_data() {
        let uv: Vec<DVec2> = (0..50)
            .map(|k| DVec2::new((k % 7) as f64, (k / 7) as f64))
            .collect();
        let rs: Vec<DVec2> = uv
            .iter()
            .map(|p| DVec2::new(0.3 * p.x - 0.1 * p.y + 0.2, 0.05 * p.x + 0.4 * p.y))
            .collect();
        assert!(naive_affine_error(&uv, &rs).max < 1e-12);
    }
}
