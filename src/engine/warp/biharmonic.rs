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
/// least two nodes on every side.
#[derive(Clone, Debug, Default)]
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

use super::multigrid::{MultigridSolver, StencilOperator};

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
            tolerance: 1e-6,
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
    /// Per coordinate, the residual scale the solve stopped against (the zero vector's
    /// preconditioned residual); a warm start from this solve may reuse it.
    pub scale: [f64; 2],
}

const XX: u8 = 1;
const YY: u8 = 2;
const XY: u8 = 4;

/// Which thin-plate terms exist at each node: the second difference along x centred there (XX),
/// along y (YY), and the mixed difference of the cell whose top-left node it is (XY, weight 2);
/// each where all its nodes are active and in one chart.
fn valid_terms(p: &GridProblem) -> Vec<u8> {
    let w = p.width;
    let same = |a: usize, b: usize| p.active[a] && p.active[b] && p.chart[a] == p.chart[b];
    let mut valid = vec![0u8; p.active.len()];
    for j in 1..p.height.saturating_sub(1) {
        for i in 1..w - 1 {
            let c = j * w + i;
            if !p.active[c] {
                continue;
            }
            let mut v = 0;
            if same(c, c - 1) && same(c, c + 1) {
                v |= XX;
            }
            if same(c, c - w) && same(c, c + w) {
                v |= YY;
            }
            if same(c, c + 1) && same(c, c + w) && same(c, c + w + 1) {
                v |= XY;
            }
            valid[c] = v;
        }
    }
    valid
}

/// The ten terms that can touch a node: (which term, its anchor relative to the node).
const TOUCHING: [(u8, [i32; 2]); 10] = [
    (XX, [-1, 0]),
    (XX, [0, 0]),
    (XX, [1, 0]),
    (YY, [0, -1]),
    (YY, [0, 0]),
    (YY, [0, 1]),
    (XY, [0, 0]),
    (XY, [-1, 0]),
    (XY, [0, -1]),
    (XY, [-1, -1]),
];

/// A term's nodes relative to its anchor, their coefficients and its weight.
fn term_shape(kind: u8) -> (&'static [[i32; 2]], &'static [f64], f64) {
    match kind {
        XX => (&[[-1, 0], [0, 0], [1, 0]], &[1.0, -2.0, 1.0], 1.0),
        YY => (&[[0, -1], [0, 0], [0, 1]], &[1.0, -2.0, 1.0], 1.0),
        _ => (
            &[[0, 0], [1, 0], [0, 1], [1, 1]],
            &[1.0, -1.0, -1.0, 1.0],
            2.0,
        ),
    }
}

/// A row stencil: (offset, coefficient) per node it reaches.
type Stencil = Vec<([i32; 2], f64)>;

/// [`pattern_stencils`], computed once.
fn pattern_stencils_cached() -> &'static [Stencil] {
    static STENCILS: std::sync::OnceLock<Vec<Stencil>> = std::sync::OnceLock::new();
    STENCILS.get_or_init(pattern_stencils)
}

/// The row stencil of a node for each of the 1024 patterns of touching terms.
fn pattern_stencils() -> Vec<Stencil> {
    (0..1024u16)
        .map(|pattern| {
            let mut acc: Vec<([i32; 2], f64)> = Vec::new();
            for (bit, &(kind, anchor)) in TOUCHING.iter().enumerate() {
                if pattern & (1 << bit) == 0 {
                    continue;
                }
                let (nodes, d, weight) = term_shape(kind);
                // The node's place in the term: anchor + nodes[me] = 0.
                let Some(me) = nodes
                    .iter()
                    .position(|n| n[0] + anchor[0] == 0 && n[1] + anchor[1] == 0)
                else {
                    continue;
                };
                for (j, n) in nodes.iter().enumerate() {
                    let off = [n[0] + anchor[0], n[1] + anchor[1]];
                    let v = weight * d[me] * d[j];
                    match acc.iter_mut().find(|e| e.0 == off) {
                        Some(e) => e.1 += v,
                        None => acc.push((off, v)),
                    }
                }
            }
            acc
        })
        .collect()
}

fn pattern_of(valid: &[u8], c: usize, w: usize) -> u16 {
    let mut pattern = 0u16;
    for (bit, &(kind, [dx, dy])) in TOUCHING.iter().enumerate() {
        let q = (c as isize + dy as isize * w as isize + dx as isize) as usize;
        if valid[q] & kind != 0 {
            pattern |= 1 << bit;
        }
    }
    pattern
}

/// The normal equations restricted to the free nodes, matrix-free on the grid, and their
/// right-hand sides (the fixed values moved across), grid-sized (zero off the free nodes).
fn normal_equations(p: &GridProblem) -> (StencilOperator, [Vec<f64>; 2]) {
    let w = p.width;
    let n = p.active.len();
    let valid = valid_terms(p);
    let stencils = pattern_stencils_cached();
    let nodes: Vec<u32> = (0..n)
        .filter(|&c| p.active[c] && !p.fixed[c])
        .map(|c| c as u32)
        .collect();
    let patterns: Vec<u16> = nodes
        .iter()
        .map(|&c| pattern_of(&valid, c as usize, w))
        .collect();
    let mut rhs = [vec![0.0; n], vec![0.0; n]];
    for (&c, &pattern) in nodes.iter().zip(&patterns) {
        let c = c as usize;
        for &([dx, dy], v) in &stencils[pattern as usize] {
            let q = (c as isize + dy as isize * w as isize + dx as isize) as usize;
            if p.fixed[q] {
                rhs[0][c] -= v * p.values[0][q];
                rhs[1][c] -= v * p.values[1][q];
            }
        }
    }
    (StencilOperator::new(w, n, nodes, patterns, stencils), rhs)
}

/// Least-squares affine fit `a + b i + c j` of one coordinate's fixed values (the mean where
/// the fixed nodes are collinear).
fn affine_fit(p: &GridProblem, k: usize) -> [f64; 3] {
    let mut m = [0.0f64; 9];
    let mut rhs = [0.0f64; 3];
    let mut count = 0.0;
    for c in (0..p.active.len()).filter(|&c| p.fixed[c]) {
        let row = [1.0, (c % p.width) as f64, (c / p.width) as f64];
        for a in 0..3 {
            for b in 0..3 {
                m[a * 3 + b] += row[a] * row[b];
            }
            rhs[a] += row[a] * p.values[k][c];
        }
        count += 1.0;
    }
    if count == 0.0 {
        return [0.0; 3];
    }
    let det = |m: &[f64; 9]| {
        m[0] * (m[4] * m[8] - m[5] * m[7]) - m[1] * (m[3] * m[8] - m[5] * m[6])
            + m[2] * (m[3] * m[7] - m[4] * m[6])
    };
    let d = det(&m);
    if d.abs() < 1e-9 * m[0].powi(3).max(1.0) {
        return [rhs[0] / count, 0.0, 0.0];
    }
    // Cramer's rule.
    std::array::from_fn(|col| {
        let mut mc = m;
        for r in 0..3 {
            mc[r * 3 + col] = rhs[r];
        }
        det(&mc) / d
    })
}

/// Solves both coordinates; returns them per node (inactive nodes hold 0, fixed their value).
pub fn solve(problem: &GridProblem, options: SolveOptions) -> ([Vec<f64>; 2], SolveStats) {
    solve_from(problem, options, None)
}

/// Where a solve starts: a value per node (NaN where none) from the solution of a nearby
/// problem (the previous network's warp), and that solve's residual scale.
#[derive(Clone, Copy)]
pub struct SolveStart<'a> {
    /// Per coordinate, per node.
    pub values: &'a [Vec<f64>; 2],
    /// The nearby solve's [`SolveStats::scale`], if known.
    pub scale: Option<[f64; 2]>,
}

/// As [`solve`], starting where `start` gives a value per node, elsewhere from the best affine
/// fit of the constraints.
pub fn solve_from(
    problem: &GridProblem,
    options: SolveOptions,
    start: Option<SolveStart<'_>>,
) -> ([Vec<f64>; 2], SolveStats) {
    let (a, rhs) = normal_equations(problem);
    let free = a.nodes().to_vec();
    let solver = MultigridSolver::with_stencils(a);
    // Start from the affine map that fits the constraints best: exact on a plane, close elsewhere.
    // The solver's vectors are grid-sized, zero off the free nodes.
    let initial = |k: usize| {
        let fit = affine_fit(problem, k);
        let mut x = vec![0.0; problem.active.len()];
        for &c in &free {
            let c = c as usize;
            let given = start.map_or(f64::NAN, |s| s.values[k][c]);
            x[c] = if given.is_finite() {
                given
            } else {
                let (i, j) = ((c % problem.width) as f64, (c / problem.width) as f64);
                fit[0] + fit[1] * i + fit[2] * j
            };
        }
        x
    };
    let [b0, b1] = &rhs;
    let (mut x0, mut x1) = (initial(0), initial(1));
    let scale = |k: usize| start.and_then(|s| s.scale).map(|s| s[k]);
    let ((it0, s0), (it1, s1)) = rayon::join(
        || {
            solver.solve_scaled(
                b0,
                &mut x0,
                options.tolerance,
                options.max_iterations,
                scale(0),
            )
        },
        || {
            solver.solve_scaled(
                b1,
                &mut x1,
                options.tolerance,
                options.max_iterations,
                scale(1),
            )
        },
    );
    // Fixed nodes at their values; the rest of the grid is already 0.
    for c in (0..problem.active.len()).filter(|&c| problem.fixed[c]) {
        x0[c] = problem.values[0][c];
        x1[c] = problem.values[1][c];
    }
    (
        [x0, x1],
        SolveStats {
            levels: solver.depth(),
            fine_iterations: it0.max(it1),
            scale: [s0, s1],
        },
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    fn square(n: usize) -> GridProblem {
        let w = n + 4;
        let mut p = GridProblem {
            width: w,
            height: w,
            active: vec![false; w * w],
            chart: vec![0; w * w],
            fixed: vec![false; w * w],
            values: [vec![0.0; w * w], vec![0.0; w * w]],
        };
        for j in 2..n + 2 {
            for i in 2..n + 2 {
                p.active[j * w + i] = true;
            }
        }
        p
    }

    #[test]
    fn operator_annihilates_affine_functions() {
        let p = square(20);
        let stencils = pattern_stencils();
        let valid = valid_terms(&p);
        let w = p.width;
        let f = |c: usize| 0.3 * (c % w) as f64 - 0.7 * (c / w) as f64 + 2.0;
        let mut full_rows = 0;
        for c in (0..p.active.len()).filter(|&c| p.active[c]) {
            let st = &stencils[pattern_of(&valid, c, w) as usize];
            let at =
                |dx: i32, dy: i32| (c as isize + dy as isize * w as isize + dx as isize) as usize;
            let sum: f64 = st.iter().map(|&([dx, dy], v)| v * f(at(dx, dy))).sum();
            assert!(sum.abs() < 1e-9, "row {c}: {sum}");
            // Inside, the row is the 13-point biharmonic stencil: 20 on the diagonal.
            if st.len() == 13 && st.iter().any(|&(o, v)| o == [0, 0] && v == 20.0) {
                full_rows += 1;
            }
        }
        assert!(full_rows > 200, "{full_rows} full rows");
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
        for j in 2..n + 2 {
            for i in 2..n + 2 {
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
        for j in 2..n + 2 {
            for i in 2..n + 2 {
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
