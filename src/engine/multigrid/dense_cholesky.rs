//! The direct solve of the coarsest grid: a dense Cholesky factorisation.

use super::GridMatrix;

/// The dense Cholesky factor of the coarsest operator.
pub(super) struct Dense {
    /// Unknowns.
    pub(super) n: usize,
    lower: Vec<f64>,
}

impl Dense {
    /// The factor of `a` (symmetric, positive semi-definite).
    pub(super) fn new(a: &GridMatrix) -> Self {
        let n = a.len();
        let mut l = vec![0.0; n * n];
        for r in 0..n {
            for k in a.row_ptr[r] as usize..a.row_ptr[r + 1] as usize {
                l[r * n + a.cols[k] as usize] = a.vals[k];
            }
        }
        // A tiny shift keeps a semi-definite operator (a patch held by few constraints) factorable.
        let scale = a.diag.iter().copied().fold(0.0, f64::max);
        for j in 0..n {
            let mut d = l[j * n + j] + 1e-12 * scale;
            for k in 0..j {
                d -= l[j * n + k] * l[j * n + k];
            }
            let d = d.max(1e-300).sqrt();
            l[j * n + j] = d;
            for i in j + 1..n {
                let mut v = l[i * n + j];
                for k in 0..j {
                    v -= l[i * n + k] * l[j * n + k];
                }
                l[i * n + j] = v / d;
            }
        }
        Self { n, lower: l }
    }

    /// `x = A⁻¹ b`, both of length `n`.
    pub(super) fn solve(&self, b: &[f64], x: &mut [f64]) {
        let (n, l) = (self.n, &self.lower);
        x.copy_from_slice(b);
        for i in 0..n {
            let mut v = x[i];
            for k in 0..i {
                v -= l[i * n + k] * x[k];
            }
            x[i] = v / l[i * n + i];
        }
        for i in (0..n).rev() {
            let mut v = x[i];
            for k in i + 1..n {
                v -= l[k * n + i] * x[k];
            }
            x[i] = v / l[i * n + i];
        }
    }
}
