//! The isometry error (SPEC): per covered texel, the distance between the frame coordinates a
//! map assigns and the exact ones, summarised as max, p99 and rms.

use glam::DVec2;
use rayon::prelude::*;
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

/// An affine map from texel coordinates to frame coordinates.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct AffineMap {
    uv_mean: DVec2,
    rs_mean: DVec2,
    grad_r: DVec2,
    grad_s: DVec2,
}

impl AffineMap {
    /// The frame coordinates at a texel position.
    pub fn eval(&self, uv: DVec2) -> DVec2 {
        let q = uv - self.uv_mean;
        self.rs_mean + DVec2::new(self.grad_r.dot(q), self.grad_s.dot(q))
    }
}

/// The best affine map from texel positions to frame coordinates over the given texels (least
/// squares): the naive mapping, where the decal is simply placed in parameter space. `None` for
/// fewer than three texels or collinear ones.
pub fn naive_affine_fit(uv: &[DVec2], exact: &[DVec2]) -> Option<AffineMap> {
    if uv.len() < 3 {
        return None;
    }
    // Normal equations, centred for conditioning.
    let n = uv.len() as f64;
    let uv_mean = uv.iter().copied().sum::<DVec2>() / n;
    let rs_mean = exact.iter().copied().sum::<DVec2>() / n;
    let (mut suu, mut suv, mut svv) = (0.0, 0.0, 0.0);
    let (mut sur, mut svr, mut sus, mut svs) = (0.0, 0.0, 0.0, 0.0);
    for (p, e) in uv.iter().zip(exact) {
        let (d, f) = (*p - uv_mean, *e - rs_mean);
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
        return None;
    }
    let solve = |a: f64, b: f64| DVec2::new((a * svv - b * suv) / det, (b * suu - a * suv) / det);
    Some(AffineMap {
        uv_mean,
        rs_mean,
        grad_r: solve(sur, svr),
        grad_s: solve(sus, svs),
    })
}

/// The error of the naive mapping over the given texels.
pub fn naive_affine_error(uv: &[DVec2], exact: &[DVec2]) -> ErrorStats {
    let Some(fit) = naive_affine_fit(uv, exact) else {
        return ErrorStats::default();
    };
    ErrorStats::of(
        uv.par_iter()
            .zip(exact)
            .map(|(p, e)| (fit.eval(*p) - *e).length())
            .collect(),
    )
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
