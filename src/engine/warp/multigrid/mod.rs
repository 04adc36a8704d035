//! A multigrid-preconditioned conjugate gradient solver for symmetric positive definite systems
//! whose unknowns sit on a 2D grid with couplings at most two nodes apart (the biharmonic
//! operator's reach).
//!
//! Coarse grids halve the resolution (cell-centred: each fine node has four bilinear parents);
//! coarse operators are Galerkin products PᵀAP, so masks, free boundaries and constraints are
//! inherited without special cases; the smoother is Gauss–Seidel, forward before the coarse
//! correction and backward after it, which keeps the V-cycle symmetric; the coarsest grid is
//! solved by a dense Cholesky factorisation.

mod dense_cholesky;
mod galerkin;
mod run_sweeps;
mod stencil_operator;
mod transfer;
mod window_operator;

use dense_cholesky::Dense;
use galerkin::coarsen;
pub use stencil_operator::StencilOperator;
use transfer::{Run, prolong_add, restrict};

/// Where a level's vectors lie on its grid: entry `(y − origin.y) · width + x − origin.x` holds
/// the node at grid position (x, y).
#[derive(Clone, Copy, Debug)]
struct GridFrame {
    width: usize,
    height: usize,
    origin: [i32; 2],
}

impl GridFrame {
    /// The smallest frame holding every position of `pos` with `border` nodes to spare on each
    /// side (one node at the origin for none).
    fn around(pos: &[[i32; 2]], border: i32) -> Self {
        let (mut lo, mut hi) = ([0, 0], [0, 0]);
        if let Some(&first) = pos.first() {
            (lo, hi) = (first, first);
        }
        for p in pos {
            for d in 0..2 {
                lo[d] = lo[d].min(p[d]);
                hi[d] = hi[d].max(p[d]);
            }
        }
        Self {
            width: (hi[0] - lo[0] + 1 + 2 * border) as usize,
            height: (hi[1] - lo[1] + 1 + 2 * border) as usize,
            origin: [lo[0] - border, lo[1] - border],
        }
    }

    /// Whether grid position `p` lies in the frame.
    fn contains(&self, p: [i32; 2]) -> bool {
        let (x, y) = (p[0] - self.origin[0], p[1] - self.origin[1]);
        x >= 0 && y >= 0 && (x as usize) < self.width && (y as usize) < self.height
    }

    fn slot(&self, p: [i32; 2]) -> usize {
        (p[1] - self.origin[1]) as usize * self.width + (p[0] - self.origin[0]) as usize
    }
}

/// What the V-cycle needs of a level's operator. Its vectors hold [`Self::slots`] entries (the
/// nodes of its grid frame) and one more, always zero; entries that are no unknown's slot stay
/// zero.
trait LevelOperator: Sync {
    /// Number of unknowns.
    fn unknowns(&self) -> usize;
    /// Length of the level's vectors less their trailing zero.
    fn slots(&self) -> usize;
    /// The vector entry of unknown `k` (increasing with `k`).
    fn slot(&self, k: usize) -> usize;
    /// The grid the vectors lie on.
    fn frame(&self) -> GridFrame;
    /// Runs of unknowns at consecutive slots along the grid rows: (first unknown, count).
    fn runs(&self) -> &[(u32, u32)];
    /// `out = A x` on the unknowns' slots (the other entries of `out` left alone).
    fn apply(&self, x: &[f64], out: &mut [f64]);
    /// The V-cycle's pre-smoothing: `x` ← one forward Gauss–Seidel sweep from zero (whatever
    /// `x` held), `r` ← the residual `b − A x` on the unknowns.
    fn presmooth(&self, x: &mut [f64], b: &[f64], r: &mut [f64]);
    /// One Gauss–Seidel sweep.
    fn gauss_seidel(&self, x: &mut [f64], b: &[f64], forward: bool);
    /// The stored entries of row `r` as (column's grid position less the row's, value).
    fn row_offsets(&self, r: usize, out: &mut Vec<([i32; 2], f64)>);
    /// Grid position of unknown `k`.
    fn position(&self, k: usize) -> [i32; 2];
}

/// One grid of the hierarchy.
struct Level {
    a: Box<dyn LevelOperator>,
    /// Its unknowns in runs along the grid rows (for the transfers).
    runs: Vec<Run>,
}

impl Level {
    fn new(a: Box<dyn LevelOperator>) -> Self {
        let runs = a
            .runs()
            .iter()
            .map(|&(k, len)| Run {
                slot: a.slot(k as usize),
                pos: a.position(k as usize),
                len: len as usize,
            })
            .collect();
        Self { a, runs }
    }
}

/// Coarsest grids with at most this many unknowns are solved directly.
const DIRECT_LIMIT: usize = 400;
/// The largest coarsest grid factored densely.
const DENSE_LIMIT: usize = 2000;

/// The hierarchy, built once per operator, reusable for any right-hand side.
pub struct MultigridSolver {
    /// The smoothed levels, finest first.
    levels: Vec<Level>,
    /// The coarsest level, solved directly where small enough.
    coarsest: Level,
    dense: Option<Dense>,
}

/// Scratch vectors of one solve.
struct Work {
    x: Vec<f64>,
    b: Vec<f64>,
    r: Vec<f64>,
}

impl MultigridSolver {
    /// Builds the hierarchy of a matrix-free SPD operator (its vectors are grid-sized).
    pub fn with_stencils(a: StencilOperator) -> Self {
        Self::build(Box::new(a))
    }

    fn build(fine: Box<dyn LevelOperator>) -> Self {
        // The fine operator always stays level 0, so vectors keep its layout.
        let mut current = coarsen(fine.as_ref());
        let mut levels = vec![Level::new(fine)];
        while current.unknowns() > DIRECT_LIMIT && levels.len() < 16 {
            let coarse = coarsen(&current);
            if coarse.unknowns() * 10 > current.unknowns() * 9 {
                break;
            }
            levels.push(Level::new(Box::new(std::mem::replace(
                &mut current,
                coarse,
            ))));
        }
        let dense = (current.unknowns() <= DENSE_LIMIT).then(|| Dense::new(&current));
        Self {
            levels,
            coarsest: Level::new(Box::new(current)),
            dense,
        }
    }

    /// Number of grids, the coarsest included.
    pub fn depth(&self) -> usize {
        self.levels.len() + 1
    }

    fn fine(&self) -> &dyn LevelOperator {
        self.levels[0].a.as_ref()
    }

    /// The length of the vectors `solve` takes: the unknowns, or the grid of a matrix-free
    /// operator.
    pub fn vector_len(&self) -> usize {
        self.fine().slots()
    }

    fn work(&self) -> Vec<Work> {
        let sizes = self
            .levels
            .iter()
            .chain(std::iter::once(&self.coarsest))
            .map(|l| l.a.slots())
            .map(|n| n + 1);
        sizes
            .map(|n| Work {
                x: vec![0.0; n],
                b: vec![0.0; n],
                r: vec![0.0; n],
            })
            .collect()
    }

    fn coarsest_solve(&self, b: &[f64], x: &mut [f64]) {
        let a = self.coarsest.a.as_ref();
        x.iter_mut().for_each(|v| *v = 0.0);
        match &self.dense {
            Some(d) => {
                // The factor numbers the unknowns in order; the vectors are the grid's.
                let packed: Vec<f64> = (0..d.n).map(|k| b[a.slot(k)]).collect();
                let mut solved = vec![0.0; d.n];
                d.solve(&packed, &mut solved);
                for (k, v) in solved.into_iter().enumerate() {
                    x[a.slot(k)] = v;
                }
            }
            None => {
                // A coarsest grid too large to factor (coarsening stalled): symmetric sweeps.
                for _ in 0..20 {
                    a.gauss_seidel(x, b, true);
                    a.gauss_seidel(x, b, false);
                }
            }
        }
    }

    /// One V-cycle from level `l`: `work[l].x ≈ A⁻¹ work[l].b`.
    fn v_cycle(&self, l: usize, work: &mut [Work]) {
        let (here, below) = work.split_at_mut(l + 1);
        let w = &mut here[l];
        let Some(level) = self.levels.get(l) else {
            self.coarsest_solve(&w.b, &mut w.x);
            return;
        };
        let coarse = self.levels.get(l + 1).unwrap_or(&self.coarsest);
        level.a.presmooth(&mut w.x, &w.b, &mut w.r);
        restrict(level.a.frame(), &w.r, &coarse.runs, &mut below[0].b);
        self.v_cycle(l + 1, work);
        let (here, below) = work.split_at_mut(l + 1);
        let w = &mut here[l];
        prolong_add(coarse.a.frame(), &below[0].x, &level.runs, &mut w.x);
        level.a.gauss_seidel(&mut w.x, &w.b, false);
    }

    /// `z ≈ A⁻¹ r` by one V-cycle; the vectors trade places with the finest level's scratch
    /// ones instead of being copied (the V-cycle writes every unknown of its `x`, and the
    /// entries off the unknowns are zero in all of them).
    fn precondition(&self, r: &mut Vec<f64>, z: &mut Vec<f64>, work: &mut [Work]) {
        std::mem::swap(&mut work[0].b, r);
        self.v_cycle(0, work);
        std::mem::swap(&mut work[0].b, r);
        std::mem::swap(&mut work[0].x, z);
    }

    /// Solves `A x = b` from the initial `x` until the preconditioned residual is `tolerance`
    /// times that of the zero vector; returns the iterations used. Vectors have
    /// [`Self::vector_len`] entries, zero where no unknown sits.
    pub fn solve(&self, b: &[f64], x: &mut [f64], tolerance: f64, max_iterations: usize) -> usize {
        self.solve_scaled(b, x, tolerance, max_iterations, None).0
    }

    /// As [`Self::solve`], the residual's scale (the zero vector's preconditioned residual)
    /// given where known (that of a system close to this one: a warm start's), which saves its
    /// V-cycle; returns the iterations and the scale used.
    pub fn solve_scaled(
        &self,
        b: &[f64],
        x: &mut [f64],
        tolerance: f64,
        max_iterations: usize,
        scale: Option<f64>,
    ) -> (usize, f64) {
        let a = self.fine();
        let n = a.slots();
        if a.unknowns() == 0 {
            return (0, 0.0);
        }
        // Working copies with the zero entry after the unknowns.
        let padded = |v: &[f64]| {
            let mut p = vec![0.0; n + 1];
            p[..n].copy_from_slice(&v[..n]);
            p
        };
        let (mut b, mut xs) = (padded(b), padded(x));
        let dot = |u: &[f64], v: &[f64]| dot(&u[..n], &v[..n]);
        let mut work = self.work();
        let mut r = vec![0.0; n + 1];
        a.apply(&xs, &mut r);
        for (ri, bi) in r[..n].iter_mut().zip(&b) {
            *ri = bi - *ri;
        }
        let mut z = vec![0.0; n + 1];
        // The scale: the preconditioned residual of the zero vector, so a good start saves work.
        let r0 = scale.unwrap_or_else(|| {
            self.precondition(&mut b, &mut z, &mut work);
            dot(&b, &z).abs().sqrt()
        });
        self.precondition(&mut r, &mut z, &mut work);
        let mut p = z.clone();
        let mut rz = dot(&r, &z);
        let mut ap = vec![0.0; n + 1];
        let mut it = 0;
        while it < max_iterations && rz.abs().sqrt() > tolerance * r0 && rz.abs() > 1e-300 {
            a.apply(&p, &mut ap);
            let pap = dot(&p, &ap);
            if pap <= 0.0 {
                break;
            }
            let alpha = rz / pap;
            for ((x, r), (p, ap)) in xs[..n].iter_mut().zip(&mut r[..n]).zip(p.iter().zip(&ap)) {
                *x += alpha * p;
                *r -= alpha * ap;
            }
            self.precondition(&mut r, &mut z, &mut work);
            let rz_next = dot(&r, &z);
            let beta = rz_next / rz;
            rz = rz_next;
            for (p, z) in p[..n].iter_mut().zip(&z) {
                *p = z + beta * *p;
            }
            it += 1;
        }
        x[..n].copy_from_slice(&xs[..n]);
        (it, r0)
    }
}

/// `u · v` in four partial sums (one sum's chain of additions would bound its speed).
fn dot(u: &[f64], v: &[f64]) -> f64 {
    let mut s = [0.0f64; 4];
    let (cu, cv) = (u.chunks_exact(4), v.chunks_exact(4));
    let tail: f64 = cu
        .remainder()
        .iter()
        .zip(cv.remainder())
        .map(|(a, b)| a * b)
        .sum();
    for (a, b) in cu.zip(cv) {
        for k in 0..4 {
            s[k] += a[k] * b[k];
        }
    }
    (s[0] + s[1]) + (s[2] + s[3]) + tail
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The 5-point Laplacian plus a small mass term on an n×n block of a grid with a two-node
    /// border (SPD): the operator and the grid index of each unknown.
    fn laplacian(n: usize) -> StencilOperator {
        let w = n + 4;
        let nodes: Vec<u32> = (0..n * n)
            .map(|k| ((k / n + 2) * w + k % n + 2) as u32)
            .collect();
        let stencil = vec![
            ([0, 0], 4.01),
            ([1, 0], -1.0),
            ([-1, 0], -1.0),
            ([0, 1], -1.0),
            ([0, -1], -1.0),
        ];
        let patterns = vec![0; nodes.len()];
        StencilOperator::new(w, w * w, nodes, patterns, &[stencil])
    }

    #[test]
    fn converges_in_few_iterations_independent_of_size() {
        for n in [40, 160] {
            let a = laplacian(n);
            let len = a.slots() + 1;
            let mut x_true = vec![0.0; len];
            for (k, &g) in a.nodes().iter().enumerate() {
                x_true[g as usize] = ((k * 7919) % 101) as f64 / 101.0;
            }
            let mut b = vec![0.0; len];
            a.apply(&x_true, &mut b);
            let solver = MultigridSolver::with_stencils(a);
            assert!(solver.depth() >= 3, "{} levels", solver.depth());
            let mut x = vec![0.0; len];
            let it = solver.solve(&b, &mut x, 1e-10, 100);
            let err = x
                .iter()
                .zip(&x_true)
                .map(|(a, b)| (a - b).abs())
                .fold(0.0, f64::max);
            println!("{n}x{n}: {it} iterations, error {err:.2e}");
            assert!(it < 30, "{n}: {it} iterations");
            assert!(err < 1e-7, "{n}: error {err}");
        }
    }
}
