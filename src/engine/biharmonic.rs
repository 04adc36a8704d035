//! The thin-plate (biharmonic) solve on a masked texel grid.
//!
//! Each coordinate f minimises the discrete thin-plate energy
//! Σ (f_xx)² + 2 (f_xy)² + (f_yy)², every term taken where its stencil lies wholly in the domain
//! and in one UV chart, with the constrained texels held fixed. The normal equations are the
//! 13-point biharmonic operator inside the domain with natural (free) boundary conditions at its
//! edge. Affine functions have zero energy, so affine data is reproduced exactly.
//!
//! The solver is conjugate gradients preconditioned by a multigrid V-cycle: grids coarsened by
//! two (a coarse node is active where a child is, fixed where a child is), damped Jacobi
//! smoothing, bilinear prolongation within each chart, its transpose as restriction, and a
//! direct Cholesky solve on the coarsest grid. The work per iteration is linear in the texel
//! count and the iteration count barely grows with resolution; the two coordinates are solved on
//! both cores at once.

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
        Self { tolerance: 1e-7, max_iterations: 300 }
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

const XX: u8 = 1;
const YY: u8 = 2;
const XY: u8 = 4;

/// The operator's stencil validity per node, and its diagonal.
struct Operator {
    width: usize,
    valid: Vec<u8>,
    diagonal: Vec<f64>,
}

impl Operator {
    fn new(p: &GridProblem) -> Self {
        let w = p.width;
        let n = p.active.len();
        let same = |a: usize, b: usize| p.active[a] && p.active[b] && p.chart[a] == p.chart[b];
        let mut valid = vec![0u8; n];
        let mut diagonal = vec![0.0; n];
        for j in 1..p.height.saturating_sub(1) {
            for i in 1..w - 1 {
                let c = j * w + i;
                if !p.active[c] {
                    continue;
                }
                if same(c, c - 1) && same(c, c + 1) {
                    valid[c] |= XX;
                    diagonal[c - 1] += 1.0;
                    diagonal[c] += 4.0;
                    diagonal[c + 1] += 1.0;
                }
                if same(c, c - w) && same(c, c + w) {
                    valid[c] |= YY;
                    diagonal[c - w] += 1.0;
                    diagonal[c] += 4.0;
                    diagonal[c + w] += 1.0;
                }
                if same(c, c + 1) && same(c, c + w) && same(c, c + w + 1) {
                    valid[c] |= XY;
                    for k in [c, c + 1, c + w, c + w + 1] {
                        diagonal[k] += 2.0;
                    }
                }
            }
        }
        Self { width: w, valid, diagonal }
    }

    /// `out = A x` (on every node; callers mask fixed nodes).
    fn apply(&self, x: &[f64], scratch: &mut [[f64; 3]], out: &mut [f64]) {
        let w = self.width;
        let n = x.len();
        for c in w + 1..n - w - 1 {
            let v = self.valid[c];
            let mut d = [0.0; 3];
            if v & XX != 0 {
                d[0] = x[c - 1] - 2.0 * x[c] + x[c + 1];
            }
            if v & YY != 0 {
                d[1] = x[c - w] - 2.0 * x[c] + x[c + w];
            }
            if v & XY != 0 {
                d[2] = 2.0 * (x[c] - x[c + 1] - x[c + w] + x[c + w + 1]);
            }
            scratch[c] = d;
        }
        for c in 0..n {
            out[c] = 0.0;
        }
        for c in w + 1..n - w - 1 {
            let d = |k: usize, m: usize| scratch[k][m];
            out[c] = d(c - 1, 0) - 2.0 * d(c, 0) + d(c + 1, 0) + d(c - w, 1) - 2.0 * d(c, 1) + d(c + w, 1) + d(c, 2)
                - d(c - 1, 2)
                - d(c - w, 2)
                + d(c - w - 1, 2);
        }
    }
}

/// One level of the multigrid hierarchy.
struct Level {
    problem: GridProblem,
    op: Operator,
    free: Vec<bool>,
    inv_diag: Vec<f64>,
    /// Prolongation from the next coarser level: per fine node, up to four (coarse node, weight).
    from_coarse: Vec<[(u32, f64); 4]>,
}

impl Level {
    fn new(problem: GridProblem) -> Self {
        let op = Operator::new(&problem);
        let free: Vec<bool> = problem.active.iter().zip(&problem.fixed).map(|(&a, &f)| a && !f).collect();
        let inv_diag = op.diagonal.iter().zip(&free).map(|(&d, &f)| if f && d > 0.0 { 1.0 / d } else { 0.0 }).collect();
        Self { problem, op, free, inv_diag, from_coarse: Vec::new() }
    }

    fn len(&self) -> usize {
        self.free.len()
    }
}

/// Damping of the Jacobi smoother (the 13-point operator needs strong damping).
const JACOBI_DAMPING: f64 = 0.45;
/// Smoothing sweeps before and after each coarse correction.
const SWEEPS: usize = 3;
/// A level with at most this many free nodes is solved directly.
const DIRECT_LIMIT: usize = 600;

/// The coarsest level's operator restricted to its free nodes, Cholesky-factored.
struct DirectSolve {
    nodes: Vec<usize>,
    lower: Vec<f64>,
}

impl DirectSolve {
    fn new(level: &Level) -> Self {
        let nodes: Vec<usize> = (0..level.len()).filter(|&c| level.free[c]).collect();
        let m = nodes.len();
        let mut a = vec![0.0; m * m];
        let mut unit = vec![0.0; level.len()];
        let mut col = vec![0.0; level.len()];
        let mut scratch = vec![[0.0; 3]; level.len()];
        for (k, &c) in nodes.iter().enumerate() {
            unit[c] = 1.0;
            level.op.apply(&unit, &mut scratch, &mut col);
            unit[c] = 0.0;
            for (q, &d) in nodes.iter().enumerate() {
                a[q * m + k] = col[d];
            }
        }
        // Cholesky with a tiny shift: a free patch without fixed nodes has an affine null space.
        let trace = (0..m).map(|k| a[k * m + k]).sum::<f64>() / m.max(1) as f64;
        for k in 0..m {
            a[k * m + k] += 1e-12 * trace;
        }
        for j in 0..m {
            let mut d = a[j * m + j];
            for k in 0..j {
                d -= a[j * m + k] * a[j * m + k];
            }
            let d = d.max(1e-300).sqrt();
            a[j * m + j] = d;
            for i in j + 1..m {
                let mut v = a[i * m + j];
                for k in 0..j {
                    v -= a[i * m + k] * a[j * m + k];
                }
                a[i * m + j] = v / d;
            }
        }
        Self { nodes, lower: a }
    }

    fn solve(&self, b: &[f64], out: &mut [f64]) {
        let m = self.nodes.len();
        let l = &self.lower;
        let mut y: Vec<f64> = self.nodes.iter().map(|&c| b[c]).collect();
        for i in 0..m {
            let mut v = y[i];
            for k in 0..i {
                v -= l[i * m + k] * y[k];
            }
            y[i] = v / l[i * m + i];
        }
        for i in (0..m).rev() {
            let mut v = y[i];
            for k in i + 1..m {
                v -= l[k * m + i] * y[k];
            }
            y[i] = v / l[i * m + i];
        }
        out.iter_mut().for_each(|v| *v = 0.0);
        for (k, &c) in self.nodes.iter().enumerate() {
            out[c] = y[k];
        }
    }
}

/// The V-cycle preconditioner: `out ≈ A⁻¹ b` on free nodes, symmetric positive definite.
struct Multigrid {
    levels: Vec<Level>,
    direct: DirectSolve,
}

impl Multigrid {
    fn v_cycle(&self, l: usize, b: &[f64], out: &mut [f64]) {
        if l + 1 == self.levels.len() {
            self.direct.solve(b, out);
            return;
        }
        let level = &self.levels[l];
        let n = level.len();
        let mut scratch = vec![[0.0; 3]; n];
        let mut ax = vec![0.0; n];
        out.iter_mut().for_each(|v| *v = 0.0);
        let smooth = |x: &mut [f64], ax: &mut [f64], scratch: &mut [[f64; 3]]| {
            for _ in 0..SWEEPS {
                level.op.apply(x, scratch, ax);
                for c in 0..n {
                    x[c] += JACOBI_DAMPING * level.inv_diag[c] * (b[c] - ax[c]);
                }
            }
        };
        smooth(out, &mut ax, &mut scratch);
        level.op.apply(out, &mut scratch, &mut ax);
        let coarse = &self.levels[l + 1];
        let mut rc = vec![0.0; coarse.len()];
        for c in 0..n {
            if level.free[c] {
                let r = b[c] - ax[c];
                for &(k, w) in &level.from_coarse[c] {
                    rc[k as usize] += w * r;
                }
            }
        }
        for c in 0..coarse.len() {
            if !coarse.free[c] {
                rc[c] = 0.0;
            }
        }
        let mut ec = vec![0.0; coarse.len()];
        self.v_cycle(l + 1, &rc, &mut ec);
        for c in 0..n {
            if level.free[c] {
                // Measured: an unscaled coarse correction converges fastest.
                out[c] += level.from_coarse[c].iter().map(|&(k, w)| w * ec[k as usize]).sum::<f64>();
            }
        }
        smooth(out, &mut ax, &mut scratch);
    }
}

/// Multigrid-preconditioned CG for one coordinate from `x` (fixed nodes already set).
fn conjugate_gradient(mg: &Multigrid, x: &mut [f64], tolerance: f64, max_iterations: usize) -> usize {
    let fine = &mg.levels[0];
    let n = x.len();
    let mut scratch = vec![[0.0; 3]; n];
    let mut r = vec![0.0; n];
    fine.op.apply(x, &mut scratch, &mut r);
    for c in 0..n {
        r[c] = if fine.free[c] { -r[c] } else { 0.0 };
    }
    let mut z = vec![0.0; n];
    mg.v_cycle(0, &r, &mut z);
    let mut p = z.clone();
    let mut rz: f64 = r.iter().zip(&z).map(|(a, b)| a * b).sum();
    let r0 = rz.abs().sqrt();
    let mut ap = vec![0.0; n];
    let mut it = 0;
    while it < max_iterations && rz.abs().sqrt() > tolerance * r0 && rz.abs() > 1e-300 {
        fine.op.apply(&p, &mut scratch, &mut ap);
        let mut pap = 0.0;
        for c in 0..n {
            if !fine.free[c] {
                ap[c] = 0.0;
            }
            pap += p[c] * ap[c];
        }
        if pap <= 0.0 {
            break;
        }
        let alpha = rz / pap;
        for c in 0..n {
            x[c] += alpha * p[c];
            r[c] -= alpha * ap[c];
        }
        mg.v_cycle(0, &r, &mut z);
        let rz_next: f64 = r.iter().zip(&z).map(|(a, b)| a * b).sum();
        let beta = rz_next / rz;
        rz = rz_next;
        for c in 0..n {
            p[c] = z[c] + beta * p[c];
        }
        it += 1;
    }
    it
}

/// The grid coarsened by two: a node is active where any child is, fixed where any child is.
fn coarsen(p: &GridProblem) -> GridProblem {
    // Keep a one-node inactive border: interior fine nodes 1..w-1 map to coarse 1..
    let cw = (p.width - 2).div_ceil(2) + 2;
    let ch = (p.height - 2).div_ceil(2) + 2;
    let n = cw * ch;
    let mut out = GridProblem {
        width: cw,
        height: ch,
        active: vec![false; n],
        chart: vec![0; n],
        fixed: vec![false; n],
        values: [vec![0.0; n], vec![0.0; n]],
    };
    for j in 1..p.height - 1 {
        for i in 1..p.width - 1 {
            let f = j * p.width + i;
            if !p.active[f] {
                continue;
            }
            let c = parent(i, j, cw);
            if !out.active[c] {
                out.active[c] = true;
                out.chart[c] = p.chart[f];
            }
            out.fixed[c] |= p.fixed[f];
        }
    }
    out
}

fn parent(i: usize, j: usize, cw: usize) -> usize {
    ((j - 1) / 2 + 1) * cw + (i - 1) / 2 + 1
}

/// Bilinear prolongation weights from coarse node centers to each fine active node, within
/// one chart, renormalised where coarse nodes are missing.
fn prolongation(coarse: &GridProblem, fine: &GridProblem) -> Vec<[(u32, f64); 4]> {
    let cw = coarse.width;
    let mut out = vec![[(0u32, 0.0); 4]; fine.active.len()];
    for j in 1..fine.height - 1 {
        for i in 1..fine.width - 1 {
            let f = j * fine.width + i;
            if !fine.active[f] {
                continue;
            }
            let cx = (i as f64 - 0.5) / 2.0 + 0.5;
            let cy = (j as f64 - 0.5) / 2.0 + 0.5;
            let (x0, y0) = (cx.floor() as usize, cy.floor() as usize);
            let (tx, ty) = (cx - x0 as f64, cy - y0 as f64);
            let corners = [(0, 0, (1.0 - tx) * (1.0 - ty)), (1, 0, tx * (1.0 - ty)), (0, 1, (1.0 - tx) * ty), (1, 1, tx * ty)];
            let mut entry = [(0u32, 0.0); 4];
            let mut wsum = 0.0;
            for (k, (dx, dy, wgt)) in corners.into_iter().enumerate() {
                let c = (y0 + dy) * cw + x0 + dx;
                if c < coarse.active.len() && coarse.active[c] && coarse.chart[c] == fine.chart[f] && wgt > 0.0 {
                    entry[k] = (c as u32, wgt);
                    wsum += wgt;
                }
            }
            if wsum > 0.0 {
                entry.iter_mut().for_each(|e| e.1 /= wsum);
            } else {
                entry[0] = (parent(i, j, cw) as u32, 1.0);
            }
            out[f] = entry;
        }
    }
    out
}

/// Solves both coordinates; returns them per node (inactive nodes hold 0, fixed their value).
pub fn solve(problem: &GridProblem, options: SolveOptions) -> ([Vec<f64>; 2], SolveStats) {
    let mut levels = vec![Level::new(problem.clone())];
    loop {
        let last = &levels[levels.len() - 1];
        let free = last.free.iter().filter(|&&f| f).count();
        if free <= DIRECT_LIMIT || last.problem.width.max(last.problem.height) <= 6 || levels.len() >= 14 {
            break;
        }
        let coarse = coarsen(&last.problem);
        let weights = prolongation(&coarse, &last.problem);
        let end = levels.len() - 1;
        levels[end].from_coarse = weights;
        levels.push(Level::new(coarse));
    }
    let depth = levels.len();
    let direct = DirectSolve::new(&levels[depth - 1]);
    let mg = Multigrid { levels, direct };
    let fine = &mg.levels[0].problem;
    let start = |k: usize| -> Vec<f64> {
        let (s, n) = fine.fixed.iter().zip(&fine.values[k]).filter(|(f, _)| **f).fold((0.0, 0.0), |(s, n), (_, v)| (s + v, n + 1.0));
        let mean = if n > 0.0 { s / n } else { 0.0 };
        (0..fine.active.len()).map(|c| if fine.fixed[c] { fine.values[k][c] } else if fine.active[c] { mean } else { 0.0 }).collect()
    };
    let (mut x0, mut x1) = (start(0), start(1));
    let (it0, it1) = rayon::join(
        || conjugate_gradient(&mg, &mut x0, options.tolerance, options.max_iterations),
        || conjugate_gradient(&mg, &mut x1, options.tolerance, options.max_iterations),
    );
    if std::env::var_os("ISODECAL_DEBUG_SOLVE").is_some() {
        let sizes: Vec<usize> = mg.levels.iter().map(|l| l.free.iter().filter(|&&f| f).count()).collect();
        eprintln!("solve: free nodes per level {sizes:?}, iterations {it0} {it1}");
    }
    (x_pair(x0, x1), SolveStats { levels: depth, fine_iterations: it0.max(it1) })
}

fn x_pair(a: Vec<f64>, b: Vec<f64>) -> [Vec<f64>; 2] {
    [a, b]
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
        let op = Operator::new(&p);
        let x: Vec<f64> = (0..p.active.len()).map(|c| 0.3 * (c % p.width) as f64 - 0.7 * (c / p.width) as f64 + 2.0).collect();
        let mut out = vec![0.0; x.len()];
        let mut scratch = vec![[0.0; 3]; x.len()];
        op.apply(&x, &mut scratch, &mut out);
        assert!(out.iter().all(|v| v.abs() < 1e-9));
    }

    #[test]
    fn reproduces_affine_data_from_a_sparse_ring_of_constraints() {
        let n = 120;
        let mut p = square(n);
        let w = p.width;
        let f = |i: usize, j: usize| [0.01 * i as f64 + 0.002 * j as f64, -0.004 * i as f64 + 0.009 * j as f64 + 0.5];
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
                worst = worst.max((x[0][c] - v[0]).abs()).max((x[1][c] - v[1]).abs());
            }
        }
        assert!(worst < 1e-6, "worst deviation from the affine map: {worst}");
    }
}
