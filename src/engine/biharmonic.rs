//! The thin-plate (biharmonic) solve on a masked texel grid.
//!
//! Each coordinate f minimises the discrete thin-plate energy
//! Σ (f_xx)² + 2 (f_xy)² + (f_yy)², every term taken where its stencil lies wholly in the domain
//! and in one UV chart, with the constrained texels held fixed. The normal equations are the
//! 13-point biharmonic operator inside the domain with natural (free) boundary conditions at its
//! edge. Affine functions have zero energy, so affine data is reproduced exactly.
//!
//! The system is solved by [`super::multigrid`]: conjugate gradients preconditioned by a
//! Galerkin V-cycle with Gauss–Seidel smoothing, built once and used for both coordinates, which
//! are solved on both cores at once.

/// A masked grid problem; index `j * width + i`. The grid must have an inactive border of at
/// least one node on every side.
#[derive(Clone, Debug)]
pub struct GridProblem {
    /// Grid width in nodes.
    pub width: usize,
    /// Grid height in nodes.
    pub height: usize,
    /// Nodes in the domain.
    pub active: Vec<bool>,
    /// UV chart of each active node; stencils never join nodes of two charts.
    pub chart: Vec<u32>,
    /// Nodes held at their value.
    pub fixed: Vec<bool>,
    /// Values of fixed nodes, per coordinate.
    pub values: [Vec<f64>; 2],
}

use super::multigrid::{GridMatrix, MultigridSolver, StencilRows};

/// How hard the solver works.
#[derive(Clone, Copy, Debug)]
pub struct SolveOptions {
    /// Relative reduction of the residual asked of each level.
    pub tolerance: f64,
    /// Iteration cap on the finest level (coarser levels get more).
    pub max_iterations: usize,
}

impl Default for SolveOptions {
    fn default() -> Self {
        Self {
            tolerance: 1e-7,
            max_iterations: 300,
        }
    }
}

/// Statistics of a solve.
#[derive(Clone, Copy, Debug, Default)]
pub struct SolveStats {
    /// Number of grid levels.
    pub levels: usize,
    /// CG iterations on the finest level (the larger of the two coordinates).
    pub fine_iterations: usize,
}

/// The thin-plate terms: second differences along x, along y, and the mixed difference (weight
/// 2), each where all its nodes are active and in one chart.
fn terms(p: &GridProblem, mut f: impl FnMut(&[usize], &[f64], f64)) {
    let w = p.width;
    let same = |a: usize, b: usize| p.active[a] && p.active[b] && p.chart[a] == p.chart[b];
    for j in 1..p.height.saturating_sub(1) {
        for i in 1..w - 1 {
            let c = j * w + i;
            if !p.active[c] {
                continue;
            }
            if same(c, c - 1) && same(c, c + 1) {
                f(&[c - 1, c, c + 1], &[1.0, -2.0, 1.0], 1.0);
            }
            if same(c, c - w) && same(c, c + w) {
                f(&[c - w, c, c + w], &[1.0, -2.0, 1.0], 1.0);
            }
            if same(c, c + 1) && same(c, c + w) && same(c, c + w + 1) {
                f(&[c, c + 1, c + w, c + w + 1], &[1.0, -1.0, -1.0, 1.0], 2.0);
            }
        }
    }
}

/// The normal equations restricted to the free nodes: the matrix, the right-hand sides (fixed
/// values moved across) and the node of each unknown.
fn normal_equations(p: &GridProblem) -> (GridMatrix, [Vec<f64>; 2], Vec<usize>) {
    let w = p.width;
    let nodes: Vec<usize> = (0..p.active.len())
        .filter(|&c| p.active[c] && !p.fixed[c])
        .collect();
    let mut unknown = vec![u32::MAX; p.active.len()];
    for (k, &c) in nodes.iter().enumerate() {
        unknown[c] = k as u32;
    }
    let pos = nodes
        .iter()
        .map(|&c| [(c % w) as i32, (c / w) as i32])
        .collect();
    let mut rows = StencilRows::new(pos);
    let mut rhs = [vec![0.0; nodes.len()], vec![0.0; nodes.len()]];
    terms(p, |idx, d, weight| {
        for (a, &na) in idx.iter().enumerate() {
            let ua = unknown[na];
            if ua == u32::MAX {
                continue;
            }
            for (b, &nb) in idx.iter().enumerate() {
                let v = weight * d[a] * d[b];
                match unknown[nb] {
                    u32::MAX => {
                        rhs[0][ua as usize] -= v * p.values[0][nb];
                        rhs[1][ua as usize] -= v * p.values[1][nb];
                    }
                    ub => rows.add(ua, ub, v),
                }
            }
        }
    });
    (rows.finish(), rhs, nodes)
}

/// Solves both coordinates; returns them per node (inactive nodes hold 0, fixed their value).
pub fn solve(problem: &GridProblem, options: SolveOptions) -> ([Vec<f64>; 2], SolveStats) {
    let t0 = std::time::Instant::now();
    let (a, rhs, nodes) = normal_equations(problem);
    let t1 = std::time::Instant::now();
    let solver = MultigridSolver::new(a);
    let t2 = std::time::Instant::now();
    // Start from the mean of the fixed values: the solve then only has to find the shape.
    let mean = |k: usize| {
        let (s, n) = problem
            .fixed
            .iter()
            .zip(&problem.values[k])
            .filter(|(f, _)| **f)
            .fold((0.0, 0.0), |(s, n), (_, v)| (s + v, n + 1.0));
        if n > 0.0 { s / n } else { 0.0 }
    };
    let [b0, b1] = &rhs;
    let mut x0 = vec![mean(0); nodes.len()];
    let mut x1 = vec![mean(1); nodes.len()];
    let (it0, it1) = rayon::join(
        || solver.solve(b0, &mut x0, options.tolerance, options.max_iterations),
        || solver.solve(b1, &mut x1, options.tolerance, options.max_iterations),
    );
    if std::env::var_os("ISODECAL_DEBUG_SOLVE").is_some() {
        eprintln!(
            "assemble {:?} hierarchy {:?} ({} levels) solve {:?} ({it0}, {it1} iterations), {} unknowns, grid {}x{}",
            t1 - t0,
            t2 - t1,
            solver.depth(),
            t2.elapsed(),
            nodes.len(),
            problem.width,
            problem.height
        );
    }
    let mut out = [
        vec![0.0; problem.active.len()],
        vec![0.0; problem.active.len()],
    ];
    for c in 0..problem.active.len() {
        if problem.fixed[c] {
            out[0][c] = problem.values[0][c];
            out[1][c] = problem.values[1][c];
        }
    }
    for (k, &c) in nodes.iter().enumerate() {
        out[0][c] = x0[k];
        out[1][c] = x1[k];
    }
    (
        out,
        SolveStats {
            levels: solver.depth(),
            fine_iterations: it0.max(it1),
        },
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    fn square(n: usize) -> GridProblem {
        let w = n + 2;
        let mut p = GridProblem {
            width: w,
            height: w,
            active: vec![false; w * w],
            chart: vec![0; w * w],
            fixed: vec![false; w * w],
            values: [vec![0.0; w * w], vec![0.0; w * w]],
        };
        for j in 1..=n {
            for i in 1..=n {
                p.active[j * w + i] = true;
            }
        }
        p
    }

    #[test]
    fn operator_annihilates_affine_functions() {
        let p = square(20);
        let (a, _, nodes) = normal_equations(&p);
        let x: Vec<f64> = nodes
            .iter()
            .map(|&c| 0.3 * (c % p.width) as f64 - 0.7 * (c / p.width) as f64 + 2.0)
            .collect();
        let mut out = vec![0.0; x.len()];
        a.apply(&x, &mut out);
        assert!(out.iter().all(|v| v.abs() < 1e-9));
        // And the operator is the 13-point biharmonic stencil inside: 20 on the diagonal.
        assert!(a.diag.iter().any(|&d| d == 20.0));
    }

    #[test]
    fn reproduces_affine_data_from_a_sparse_ring_of_constraints() {
        let n = 120;
        let mut p = square(n);
        let w = p.width;
        let f = |i: usize, j: usize| {
            [
                0.01 * i as f64 + 0.002 * j as f64,
                -0.004 * i as f64 + 0.009 * j as f64 + 0.5,
            ]
        };
        for j in 1..=n {
            for i in 1..=n {
                let ring = i == 10 || i == 110 || j == 10 || j == 110;
                if ring {
                    let c = j * w + i;
                    p.fixed[c] = true;
                    let v = f(i, j);
                    p.values[0][c] = v[0];
                    p.values[1][c] = v[1];
                }
            }
        }
        let (x, stats) = solve(&p, SolveOptions::default());
        assert!(stats.levels >= 3);
        let mut worst: f64 = 0.0;
        for j in 1..=n {
            for i in 1..=n {
                let v = f(i, j);
                let c = j * w + i;
                worst = worst
                    .max((x[0][c] - v[0]).abs())
                    .max((x[1][c] - v[1]).abs());
            }
        }
        assert!(
            stats.fine_iterations < 40,
            "{} iterations",
            stats.fine_iterations
        );
        assert!(worst < 1e-6, "worst deviation from the affine map: {worst}");
    }
}
