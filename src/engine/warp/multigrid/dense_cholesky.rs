//! The direct solve of the coarsest grid: a Cholesky factorisation, dense but only within the
//! matrix's band (unknowns in grid order couple at most about two grid rows apart, and the
//! factor fills no entry outside the band), so it costs n·b² rather than n³.

use super::LevelOperator;
use super::window_operator::WindowOperator;

/// The Cholesky factor of the coarsest operator.
pub(super) struct Dense {
    /// Unknowns.
    pub(super) n: usize,
    /// The largest |row − column| of a stored entry.
    band: usize,
    lower: Vec<f64>,
}

impl Dense {
    /// The factor of `a` (symmetric, positive semi-definite).
    pub(super) fn new(a: &WindowOperator) -> Self {
        let n = a.unknowns();
        let mut l = vec![0.0; n * n];
        let mut band = 0;
        let mut entries = Vec::with_capacity(25);
        for r in 0..n {
            a.row_entries(r, &mut entries);
            for &(c, v) in &entries {
                l[r * n + c] = v;
                band = band.max(r.abs_diff(c));
            }
        }
        // A tiny shift keeps a semi-definite operator (a patch held by few constraints) factorable.
        let scale = (0..n).map(|r| a.diagonal(r)).fold(0.0, f64::max);
        for j in 0..n {
            // Entries further than the band from the diagonal are zero, in the factor too.
            let from = j.saturating_sub(band);
            let mut d = l[j * n + j] + 1e-12 * scale;
            for k in from..j {
                d -= l[j * n + k] * l[j * n + k];
            }
            let d = d.max(1e-300).sqrt();
            l[j * n + j] = d;
            for i in j + 1..n.min(j + band + 1) {
                let mut v = l[i * n + j];
                for k in i.saturating_sub(band).max(from)..j {
                    v -= l[i * n + k] * l[j * n + k];
                }
                l[i * n + j] = v / d;
            }
        }
        Self { n, band, lower: l }
    }

    /// `x = A⁻¹ b`, both of length `n`.
    pub(super) fn solve(&self, b: &[f64], x: &mut [f64]) {
        let (n, l, band) = (self.n, &self.lower, self.band);
        x.copy_from_slice(b);
        for i in 0..n {
            let mut v = x[i];
            for k in i.saturating_sub(band)..i {
                v -= l[i * n + k] * x[k];
            }
            x[i] = v / l[i * n + i];
        }
        for i in (0..n).rev() {
            let mut v = x[i];
            for k in i + 1..n.min(i + band + 1) {
                v -= l[k * n + i] * x[k];
            }
            x[i] = v / l[i * n + i];
        }
    }
}
