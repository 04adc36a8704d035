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

use dense_cholesky::Dense;
use galerkin::coarsen;

/// A sparse symmetric matrix over grid-embedded unknowns (compressed rows).
#[derive(Clone, Debug, Default)]
pub struct GridMatrix {
    /// Grid position (column, row) of each unknown.
    pub pos: Vec<[i32; 2]>,
    /// Row starts into `cols`/`vals`, one more than the unknowns.
    pub row_ptr: Vec<u32>,
    /// Column of each stored entry.
    pub cols: Vec<u32>,
    /// Value of each stored entry.
    pub vals: Vec<f64>,
    /// Diagonal of each row.
    pub diag: Vec<f64>,
}

/// Row stencils within a 5×5 window, accumulated densely then compressed.
pub struct StencilRows {
    pos: Vec<[i32; 2]>,
    index: Vec<u32>,
    origin: [i32; 2],
    width: usize,
    acc: Vec<[f64; 25]>,
}

const NONE: u32 = u32::MAX;

impl StencilRows {
    /// Rows for unknowns at `pos` (distinct positions).
    pub fn new(pos: Vec<[i32; 2]>) -> Self {
        let (mut lo, mut hi) = ([i32::MAX; 2], [i32::MIN; 2]);
        for p in &pos {
            for k in 0..2 {
                lo[k] = lo[k].min(p[k]);
                hi[k] = hi[k].max(p[k]);
            }
        }
        if pos.is_empty() {
            lo = [0, 0];
            hi = [0, 0];
        }
        let width = (hi[0] - lo[0] + 1) as usize;
        let height = (hi[1] - lo[1] + 1) as usize;
        let mut index = vec![NONE; width * height];
        for (k, p) in pos.iter().enumerate() {
            index[(p[1] - lo[1]) as usize * width + (p[0] - lo[0]) as usize] = k as u32;
        }
        let acc = vec![[0.0; 25]; pos.len()];
        Self {
            pos,
            index,
            origin: lo,
            width,
            acc,
        }
    }

    /// The unknown at a grid position, if any.
    #[inline]
    pub fn at(&self, p: [i32; 2]) -> Option<u32> {
        let x = p[0] - self.origin[0];
        let y = p[1] - self.origin[1];
        if x < 0 || y < 0 || x as usize >= self.width {
            return None;
        }
        let k = *self.index.get(y as usize * self.width + x as usize)?;
        (k != NONE).then_some(k)
    }

    /// Adds `v` to entry (row, col); the two must lie within two nodes of each other.
    #[inline]
    pub fn add(&mut self, row: u32, col: u32, v: f64) {
        let (a, b) = (self.pos[row as usize], self.pos[col as usize]);
        self.add_offset(row, [b[0] - a[0], b[1] - a[1]], v);
    }

    /// Adds `v` to the entry of `row` whose column lies `d` from it on the grid (|d| ≤ 2).
    #[inline]
    pub fn add_offset(&mut self, row: u32, d: [i32; 2], v: f64) {
        debug_assert!(d[0].abs() <= 2 && d[1].abs() <= 2, "stencil reach exceeded");
        self.acc[row as usize][((d[1] + 2) * 5 + d[0] + 2) as usize] += v;
    }

    /// The 5×5 window of entries of `row`, row-major, offsets −2..=2 each way.
    #[inline]
    pub fn row_mut(&mut self, row: u32) -> &mut [f64; 25] {
        &mut self.acc[row as usize]
    }

    /// The compressed matrix.
    pub fn finish(self) -> GridMatrix {
        let n = self.pos.len();
        let mut m = GridMatrix {
            row_ptr: Vec::with_capacity(n + 1),
            diag: vec![0.0; n],
            ..Default::default()
        };
        m.row_ptr.push(0);
        for (r, row) in self.acc.iter().enumerate() {
            let p = self.pos[r];
            for (o, &v) in row.iter().enumerate() {
                if v == 0.0 {
                    continue;
                }
                let q = [p[0] + (o % 5) as i32 - 2, p[1] + (o / 5) as i32 - 2];
                if let Some(c) = self.at(q) {
                    m.cols.push(c);
                    m.vals.push(v);
                    if c as usize == r {
                        m.diag[r] = v;
                    }
                }
            }
            m.row_ptr.push(m.cols.len() as u32);
        }
        m.pos = self.pos;
        m
    }
}

impl GridMatrix {
    /// Number of unknowns.
    pub fn len(&self) -> usize {
        self.pos.len()
    }

    /// Whether there are no unknowns.
    pub fn is_empty(&self) -> bool {
        self.pos.is_empty()
    }

    #[inline]
    fn row_dot(&self, r: usize, x: &[f64]) -> f64 {
        let (a, b) = (self.row_ptr[r] as usize, self.row_ptr[r + 1] as usize);
        self.cols[a..b]
            .iter()
            .zip(&self.vals[a..b])
            .map(|(&c, &v)| v * x[c as usize])
            .sum()
    }

    /// `out = A x` (entries past the unknowns left alone).
    pub fn apply(&self, x: &[f64], out: &mut [f64]) {
        for (r, o) in out[..self.len()].iter_mut().enumerate() {
            *o = self.row_dot(r, x);
        }
    }

    fn gauss_seidel(&self, x: &mut [f64], b: &[f64], forward: bool) {
        let n = self.len();
        for k in 0..n {
            let r = if forward { k } else { n - 1 - k };
            let d = self.diag[r];
            if d > 0.0 {
                x[r] += (b[r] - self.row_dot(r, x)) / d;
            }
        }
    }
}

/// What the V-cycle needs of a level's operator. Its vectors hold [`Self::slots`] entries and
/// one more, always zero; entries that are no unknown's slot stay zero.
trait LevelOperator: Sync {
    /// Number of unknowns.
    fn unknowns(&self) -> usize;
    /// Length of the level's vectors less their trailing zero: the unknowns, or for a
    /// matrix-free level its whole grid.
    fn slots(&self) -> usize {
        self.unknowns()
    }
    /// The vector entry of unknown `k`.
    fn slot(&self, k: usize) -> usize {
        k
    }
    /// `out = A x` on the unknowns' slots (the other entries of `out` left alone).
    fn apply(&self, x: &[f64], out: &mut [f64]);
    /// One Gauss–Seidel sweep.
    fn gauss_seidel(&self, x: &mut [f64], b: &[f64], forward: bool);
    /// The stored entries of row `r` as (column's grid position less the row's, value).
    fn row_offsets(&self, r: usize, out: &mut Vec<([i32; 2], f64)>);
    /// Grid position of unknown `k`.
    fn position(&self, k: usize) -> [i32; 2];
}

impl LevelOperator for GridMatrix {
    fn unknowns(&self) -> usize {
        self.len()
    }
    fn apply(&self, x: &[f64], out: &mut [f64]) {
        GridMatrix::apply(self, x, out);
    }
    fn gauss_seidel(&self, x: &mut [f64], b: &[f64], forward: bool) {
        GridMatrix::gauss_seidel(self, x, b, forward);
    }
    fn row_offsets(&self, r: usize, out: &mut Vec<([i32; 2], f64)>) {
        out.clear();
        let p = self.pos[r];
        let range = self.row_ptr[r] as usize..self.row_ptr[r + 1] as usize;
        out.extend(
            self.cols[range.clone()]
                .iter()
                .zip(&self.vals[range])
                .map(|(&c, &v)| {
                    let q = self.pos[c as usize];
                    ([q[0] - p[0], q[1] - p[1]], v)
                }),
        );
    }
    fn position(&self, k: usize) -> [i32; 2] {
        self.pos[k]
    }
}

/// Most coefficients a row stencil of [`StencilOperator`] has (the 13-point biharmonic).
const STENCIL_REACH: usize = 13;

/// A matrix-free operator on a grid: each unknown's row is one of a few stencils, chosen by a
/// pattern number, so only the vectors and a grid-sized index travel through memory. Its
/// vectors are grid-sized (an unknown's slot is its grid index, zero elsewhere), so a row reads
/// its neighbours at fixed offsets with no lookup.
pub struct StencilOperator {
    width: usize,
    /// Grid index of each unknown, in increasing order.
    nodes: Vec<u32>,
    /// Stencil pattern of each unknown.
    pattern: Vec<u16>,
    /// Per pattern: (grid offset, coefficient), the diagonal first, padded with zero
    /// coefficients to a fixed length (a row is one unrolled loop).
    table: Vec<[(isize, f64); STENCIL_REACH]>,
    /// Per pattern, per entry of `table`: the offset as (dx, dy).
    offsets: Vec<Vec<[i32; 2]>>,
    /// Grid size: the vectors' length less their zero entry.
    len: usize,
    /// Whether each grid node is an unknown.
    is_unknown: Vec<bool>,
}

impl StencilOperator {
    /// An operator from per-unknown patterns and per-pattern stencils given as
    /// ((dx, dy), coefficient) lists of at most 13 entries; every neighbour a stencil reaches
    /// must lie on the grid of `len` nodes, and those outside the unknowns meet zeros.
    pub fn new(
        width: usize,
        len: usize,
        nodes: Vec<u32>,
        pattern: Vec<u16>,
        stencils: &[Vec<([i32; 2], f64)>],
    ) -> Self {
        let sorted: Vec<Vec<([i32; 2], f64)>> = stencils
            .iter()
            .map(|st| {
                let mut t = st.clone();
                t.sort_by_key(|&([dx, dy], _)| (dx != 0 || dy != 0, dy, dx));
                t
            })
            .collect();
        let table = sorted
            .iter()
            .map(|st| {
                assert!(st.len() <= STENCIL_REACH, "stencil of {} entries", st.len());
                let mut row = [(0isize, 0.0); STENCIL_REACH];
                for (e, &([dx, dy], v)) in row.iter_mut().zip(st) {
                    *e = (dy as isize * width as isize + dx as isize, v);
                }
                row
            })
            .collect();
        let offsets = sorted
            .iter()
            .map(|st| st.iter().map(|e| e.0).collect())
            .collect();
        let mut is_unknown = vec![false; len];
        for &g in &nodes {
            is_unknown[g as usize] = true;
        }
        Self {
            width,
            nodes,
            pattern,
            table,
            offsets,
            len,
            is_unknown,
        }
    }

    /// Row `k` times `x` (grid-sized), and the row's diagonal.
    #[inline]
    fn row(&self, k: usize, x: &[f64]) -> (f64, f64) {
        let g = self.nodes[k] as isize;
        let t = &self.table[self.pattern[k] as usize];
        let mut sum = 0.0;
        for &(o, v) in t {
            sum += v * x[(g + o) as usize];
        }
        (sum, t[0].1)
    }

    /// Grid index of each unknown.
    pub fn nodes(&self) -> &[u32] {
        &self.nodes
    }
}

impl LevelOperator for StencilOperator {
    fn unknowns(&self) -> usize {
        self.nodes.len()
    }
    fn slots(&self) -> usize {
        self.len
    }
    fn slot(&self, k: usize) -> usize {
        self.nodes[k] as usize
    }
    fn apply(&self, x: &[f64], out: &mut [f64]) {
        for (k, &g) in self.nodes.iter().enumerate() {
            out[g as usize] = self.row(k, x).0;
        }
    }
    fn gauss_seidel(&self, x: &mut [f64], b: &[f64], forward: bool) {
        let n = self.nodes.len();
        for i in 0..n {
            let k = if forward { i } else { n - 1 - i };
            let (sum, d) = self.row(k, x);
            if d > 0.0 {
                let g = self.nodes[k] as usize;
                x[g] += (b[g] - sum) / d;
            }
        }
    }
    fn row_offsets(&self, k: usize, out: &mut Vec<([i32; 2], f64)>) {
        out.clear();
        let g = self.nodes[k] as isize;
        let pattern = self.pattern[k] as usize;
        for (&(o, v), &d) in self.table[pattern].iter().zip(&self.offsets[pattern]) {
            if self.is_unknown[(g + o) as usize] {
                out.push((d, v));
            }
        }
    }
    fn position(&self, k: usize) -> [i32; 2] {
        let g = self.nodes[k] as usize;
        [(g % self.width) as i32, (g / self.width) as i32]
    }
}

/// One grid of the hierarchy and its link to the next coarser one.
struct Level {
    a: Box<dyn LevelOperator>,
    /// Per unknown, its slot, its four coarse parents and their bilinear weights.
    parents: Vec<(u32, [(u32, f64); 4])>,
}

/// Each unknown's coarse parents with its vector slot.
fn with_slots(a: &dyn LevelOperator, parents: Vec<[(u32, f64); 4]>) -> Vec<(u32, [(u32, f64); 4])> {
    parents
        .into_iter()
        .enumerate()
        .map(|(k, ps)| (a.slot(k) as u32, ps))
        .collect()
}

/// Coarsest grids with at most this many unknowns are solved directly.
const DIRECT_LIMIT: usize = 400;
/// The largest coarsest grid factored densely.
const DENSE_LIMIT: usize = 2000;
/// Gauss–Seidel sweeps before and after each coarse correction.
const SWEEPS: usize = 1;

/// The hierarchy, built once per operator, reusable for any right-hand side.
pub struct MultigridSolver {
    levels: Vec<Level>,
    coarsest: GridMatrix,
    dense: Option<Dense>,
}

/// Scratch vectors of one solve.
struct Work {
    x: Vec<f64>,
    b: Vec<f64>,
    r: Vec<f64>,
}

impl MultigridSolver {
    /// Builds the hierarchy of an SPD matrix.
    pub fn new(a: GridMatrix) -> Self {
        Self::build(Box::new(a))
    }

    /// Builds the hierarchy of a matrix-free SPD operator (its vectors are grid-sized).
    pub fn with_stencils(a: StencilOperator) -> Self {
        Self::build(Box::new(a))
    }

    fn build(fine: Box<dyn LevelOperator>) -> Self {
        // The fine operator always stays level 0, so vectors keep its layout.
        let (first, parents) = coarsen(fine.as_ref());
        let parents = with_slots(fine.as_ref(), parents);
        let mut levels = vec![Level { a: fine, parents }];
        let mut current = first;
        while current.len() > DIRECT_LIMIT && levels.len() < 16 {
            let (coarse, parents) = coarsen(&current);
            if coarse.len() * 10 > current.len() * 9 {
                break;
            }
            levels.push(Level {
                parents: with_slots(&current, parents),
                a: Box::new(std::mem::replace(&mut current, coarse)),
            });
        }
        let dense = (current.len() <= DENSE_LIMIT).then(|| Dense::new(&current));
        Self {
            levels,
            coarsest: current,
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
            .map(|l| l.a.slots())
            .chain(std::iter::once(self.coarsest.len()))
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
        match &self.dense {
            Some(d) => d.solve(&b[..d.n], &mut x[..d.n]),
            None => {
                // A coarsest grid too large to factor (coarsening stalled): symmetric sweeps.
                x.iter_mut().for_each(|v| *v = 0.0);
                for _ in 0..20 {
                    self.coarsest.gauss_seidel(x, b, true);
                    self.coarsest.gauss_seidel(x, b, false);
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
        w.x.iter_mut().for_each(|v| *v = 0.0);
        for _ in 0..SWEEPS {
            level.a.gauss_seidel(&mut w.x, &w.b, true);
        }
        level.a.apply(&w.x, &mut w.r);
        let next = &mut below[0];
        next.b.iter_mut().for_each(|v| *v = 0.0);
        for &(si, ps) in &level.parents {
            let r = w.b[si as usize] - w.r[si as usize];
            for (p, wt) in ps {
                next.b[p as usize] += wt * r;
            }
        }
        self.v_cycle(l + 1, work);
        let (here, below) = work.split_at_mut(l + 1);
        let (w, next) = (&mut here[l], &below[0]);
        for (si, ps) in &level.parents {
            w.x[*si as usize] += ps
                .iter()
                .map(|&(p, wt)| wt * next.x[p as usize])
                .sum::<f64>();
        }
        for _ in 0..SWEEPS {
            level.a.gauss_seidel(&mut w.x, &w.b, false);
        }
    }

    fn precondition(&self, r: &[f64], z: &mut [f64], work: &mut [Work]) {
        work[0].b.copy_from_slice(r);
        self.v_cycle(0, work);
        z.copy_from_slice(&work[0].x);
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
        let (b, mut xs) = (padded(b), padded(x));
        let dot =
            |u: &[f64], v: &[f64]| u[..n].iter().zip(&v[..n]).map(|(a, b)| a * b).sum::<f64>();
        let mut work = self.work();
        let mut r = vec![0.0; n + 1];
        a.apply(&xs, &mut r);
        for (ri, bi) in r[..n].iter_mut().zip(&b) {
            *ri = bi - *ri;
        }
        let mut z = vec![0.0; n + 1];
        // The scale: the preconditioned residual of the zero vector, so a good start saves work.
        let r0 = scale.unwrap_or_else(|| {
            self.precondition(&b, &mut z, &mut work);
            dot(&b, &z).abs().sqrt()
        });
        self.precondition(&r, &mut z, &mut work);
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
            for k in 0..n {
                xs[k] += alpha * p[k];
                r[k] -= alpha * ap[k];
            }
            self.precondition(&r, &mut z, &mut work);
            let rz_next = dot(&r, &z);
            let beta = rz_next / rz;
            rz = rz_next;
            for k in 0..n {
                p[k] = z[k] + beta * p[k];
            }
            it += 1;
        }
        x[..n].copy_from_slice(&xs[..n]);
        (it, r0)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The 5-point Laplacian plus a small mass term on an n×n grid (SPD).
    fn laplacian(n: i32) -> GridMatrix {
        let pos: Vec<[i32; 2]> = (0..n * n).map(|k| [k % n, k / n]).collect();
        let mut rows = StencilRows::new(pos.clone());
        for (k, p) in pos.iter().enumerate() {
            rows.add(k as u32, k as u32, 4.01);
            for d in [[1, 0], [-1, 0], [0, 1], [0, -1]] {
                if let Some(c) = rows.at([p[0] + d[0], p[1] + d[1]]) {
                    rows.add(k as u32, c, -1.0);
                }
            }
        }
        rows.finish()
    }

    #[test]
    fn converges_in_few_iterations_independent_of_size() {
        for n in [40, 160] {
            let a = laplacian(n);
            let x_true: Vec<f64> = (0..a.len())
                .map(|k| ((k * 7919) % 101) as f64 / 101.0)
                .collect();
            let mut b = vec![0.0; a.len()];
            a.apply(&x_true, &mut b);
            let solver = MultigridSolver::new(a);
            let mut x = vec![0.0; b.len()];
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
