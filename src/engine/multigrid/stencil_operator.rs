//! The finest level's operator, matrix-free: each unknown's row is one of a few 13-point
//! stencils on the grid, read along runs of consecutive unknowns.

use super::transfer::consecutive_runs;
use super::{GridFrame, LevelOperator};

/// The 13 places a biharmonic row stencil reaches, as (dx, dy), in the order a row reads them:
/// two and one grid rows up, the node's own grid row, one and two down.
const STENCIL_PLACES: [[i32; 2]; 13] = [
    [0, -2],
    [-1, -1],
    [0, -1],
    [1, -1],
    [-2, 0],
    [-1, 0],
    [0, 0],
    [1, 0],
    [2, 0],
    [-1, 1],
    [0, 1],
    [1, 1],
    [0, 2],
];

/// The diagonal's place in [`STENCIL_PLACES`].
const DIAGONAL: usize = 6;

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
    /// Runs of unknowns at consecutive grid indices: (first unknown, count). A run never
    /// leaves its grid row (the grid's two-node border lies between rows).
    runs: Vec<(u32, u32)>,
    /// Per pattern: its coefficient at each place of [`STENCIL_PLACES`] (0 where it has none).
    table: Vec<[f64; 13]>,
    /// Per pattern: the reciprocal of its diagonal (0 where the diagonal is not positive).
    inverse_diagonal: Vec<f64>,
    /// Grid size: the vectors' length less their zero entry.
    len: usize,
    /// Whether each grid node is an unknown.
    is_unknown: Vec<bool>,
}

/// The grid rows a run of `len` unknowns from grid index `g` reads, above and below its own:
/// two rows up and down (one node per unknown), one row up and down (one more each side).
struct OuterRows<'a> {
    up2: &'a [f64],
    up1: &'a [f64],
    down1: &'a [f64],
    down2: &'a [f64],
}

impl<'a> OuterRows<'a> {
    /// The rows from `above` (the vector before the run's own row span) and `below` (after
    /// it, starting at `below_from`).
    fn new(
        above: &'a [f64],
        below: &'a [f64],
        below_from: usize,
        g: usize,
        len: usize,
        w: usize,
    ) -> Self {
        Self {
            up2: &above[g - 2 * w..g - 2 * w + len],
            up1: &above[g - w - 1..g - w + len + 1],
            down1: &below[g + w - 1 - below_from..g + w + len + 1 - below_from],
            down2: &below[g + 2 * w - below_from..g + 2 * w + len - below_from],
        }
    }

    /// Unknown `j` of the run: its row's terms off its grid row.
    #[inline(always)]
    fn dot(&self, c: &[f64; 13], j: usize) -> f64 {
        let (u, d) = (&self.up1[j..j + 3], &self.down1[j..j + 3]);
        (c[0] * self.up2[j] + c[12] * self.down2[j])
            + (c[1] * u[0] + c[2] * u[1] + c[3] * u[2])
            + (c[9] * d[0] + c[10] * d[1] + c[11] * d[2])
    }
}

impl StencilOperator {
    /// An operator from per-unknown patterns and per-pattern stencils given as
    /// ((dx, dy), coefficient) lists within the 13-point biharmonic reach, on a grid of `len`
    /// nodes `width` wide whose unknowns lie at least two nodes from its edges; neighbours
    /// outside the unknowns meet zeros.
    pub fn new(
        width: usize,
        len: usize,
        nodes: Vec<u32>,
        pattern: Vec<u16>,
        stencils: &[Vec<([i32; 2], f64)>],
    ) -> Self {
        let table: Vec<[f64; 13]> = stencils
            .iter()
            .map(|st| {
                let mut row = [0.0; 13];
                for &(d, v) in st {
                    let place = STENCIL_PLACES.iter().position(|&p| p == d);
                    row[place.unwrap_or_else(|| panic!("stencil reaches {d:?}"))] = v;
                }
                row
            })
            .collect();
        let inverse_diagonal = table
            .iter()
            .map(|row| {
                let d = row[DIAGONAL];
                if d > 0.0 { 1.0 / d } else { 0.0 }
            })
            .collect();
        let on_grid = |g: usize| {
            let (i, j) = (g % width, g / width);
            i >= 2 && i + 2 < width && j >= 2 && g + 2 * width < len
        };
        assert!(
            nodes.iter().all(|&g| on_grid(g as usize)),
            "an unknown within two nodes of the grid's edge"
        );
        let runs = consecutive_runs(&nodes);
        let mut is_unknown = vec![false; len];
        for &g in &nodes {
            is_unknown[g as usize] = true;
        }
        Self {
            width,
            nodes,
            pattern,
            runs,
            table,
            inverse_diagonal,
            len,
            is_unknown,
        }
    }

    /// Grid index of each unknown.
    pub fn nodes(&self) -> &[u32] {
        &self.nodes
    }

    /// A run's first unknown, count and first grid index.
    fn run(&self, r: usize) -> (usize, usize, usize) {
        let (k, n) = self.runs[r];
        (k as usize, n as usize, self.nodes[k as usize] as usize)
    }

    /// One Gauss–Seidel sweep, forward (increasing grid index) or backward, run by run. The
    /// two row neighbours behind an unknown along the sweep were updated just before it: their
    /// new values are carried in registers and enter after the rest of the row, so each row
    /// waits on the one before for a multiply and a subtraction only.
    fn sweep<const FORWARD: bool>(&self, x: &mut [f64], b: &[f64]) {
        let w = self.width;
        for i in 0..self.runs.len() {
            let r = if FORWARD { i } else { self.runs.len() - 1 - i };
            let (k, n, g) = self.run(r);
            // The run's own grid row span [g − 2, g + n + 2) apart from the rows it reads.
            let (above, rest) = x.split_at_mut(g - 2);
            let (own, below) = rest.split_at_mut(n + 4);
            let outer = OuterRows::new(above, below, g + n + 2, g, n, w);
            let (patterns, b) = (&self.pattern[k..k + n], &b[g..g + n]);
            // Places (in STENCIL_PLACES) one and two behind and ahead along the sweep, and
            // the values behind the run's first unknown (memory: they are no unknown of this
            // run).
            let (near, far, ahead1, ahead2, step) = if FORWARD {
                (5, 4, 7, 8, 1)
            } else {
                (7, 8, 5, 4, -1)
            };
            let mut behind = if FORWARD {
                [own[1], own[0]]
            } else {
                [own[n + 2], own[n + 3]]
            };
            for s in 0..n {
                let j = if FORWARD { s } else { n - 1 - s };
                let pattern = patterns[j] as usize;
                let (c, inv) = (&self.table[pattern], self.inverse_diagonal[pattern]);
                let ahead = (j as isize + 2 + step) as usize;
                let rest = outer.dot(c, j)
                    + c[DIAGONAL] * own[j + 2]
                    + (c[ahead1] * own[ahead] + c[ahead2] * own[(ahead as isize + step) as usize]);
                let base = own[j + 2] + (b[j] - rest) * inv;
                let new = base - (c[far] * inv) * behind[1] - (c[near] * inv) * behind[0];
                own[j + 2] = new;
                behind = [new, behind[0]];
            }
        }
    }

    /// A forward sweep from zero: of each row only the places before the node in grid order
    /// hold values yet (the two rows up, the two nodes behind it on its own row), so only they
    /// are read; every unknown is written, so `x` need not be zeroed first.
    fn sweep_from_zero(&self, x: &mut [f64], b: &[f64]) {
        let w = self.width;
        for r in 0..self.runs.len() {
            let (k, n, g) = self.run(r);
            let (above, rest) = x.split_at_mut(g - 2);
            let own = &mut rest[..n + 4];
            let (up2, up1) = (
                &above[g - 2 * w..g - 2 * w + n],
                &above[g - w - 1..g - w + n + 1],
            );
            let (patterns, b) = (&self.pattern[k..k + n], &b[g..g + n]);
            let mut behind = [own[1], own[0]];
            for (j, (&pattern, &b)) in patterns.iter().zip(b).enumerate() {
                let (c, inv) = (
                    &self.table[pattern as usize],
                    self.inverse_diagonal[pattern as usize],
                );
                let u = &up1[j..j + 3];
                let lower = c[0] * up2[j] + (c[1] * u[0] + c[2] * u[1] + c[3] * u[2]);
                let new = (b - lower) * inv - (c[4] * inv) * behind[1] - (c[5] * inv) * behind[0];
                own[j + 2] = new;
                behind = [new, behind[0]];
            }
        }
    }

    /// `r = −U x` on the unknowns, U the places after each node in grid order: after a forward
    /// sweep from zero, the rest of each row's residual is zero.
    fn upper_residual(&self, x: &[f64], r: &mut [f64]) {
        let w = self.width;
        for run in 0..self.runs.len() {
            let (k, n, g) = self.run(run);
            let own = &x[g..g + n + 2];
            let (down1, down2) = (&x[g + w - 1..g + w + n + 1], &x[g + 2 * w..g + 2 * w + n]);
            let patterns = &self.pattern[k..k + n];
            for (j, (o, &p)) in r[g..g + n].iter_mut().zip(patterns).enumerate() {
                let c = &self.table[p as usize];
                let d = &down1[j..j + 3];
                *o = -((c[7] * own[j + 1] + c[8] * own[j + 2])
                    + (c[9] * d[0] + c[10] * d[1] + c[11] * d[2])
                    + c[12] * down2[j]);
            }
        }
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
    fn frame(&self) -> GridFrame {
        GridFrame {
            width: self.width,
            height: self.len / self.width,
            origin: [0, 0],
        }
    }
    fn apply(&self, x: &[f64], out: &mut [f64]) {
        let w = self.width;
        for r in 0..self.runs.len() {
            let (k, n, g) = self.run(r);
            let outer = OuterRows::new(x, x, 0, g, n, w);
            let own = &x[g - 2..g + n + 2];
            let out = &mut out[g..g + n];
            // Stretches of one pattern (most of a row's inside) with their coefficients held
            // through the loop, which then runs on vector registers.
            let mut j0 = 0;
            for stretch in self.pattern[k..k + n].chunk_by(|a, b| a == b) {
                let (c, m) = (&self.table[stretch[0] as usize], stretch.len());
                let (up2, down2) = (&outer.up2[j0..j0 + m], &outer.down2[j0..j0 + m]);
                let (up1, down1) = (&outer.up1[j0..j0 + m + 2], &outer.down1[j0..j0 + m + 2]);
                let mid = &own[j0..j0 + m + 4];
                for (i, o) in out[j0..j0 + m].iter_mut().enumerate() {
                    *o = ((c[0] * up2[i] + c[12] * down2[i])
                        + (c[1] * up1[i] + c[2] * up1[i + 1] + c[3] * up1[i + 2])
                        + (c[9] * down1[i] + c[10] * down1[i + 1] + c[11] * down1[i + 2]))
                        + (c[4] * mid[i] + c[5] * mid[i + 1])
                        + c[DIAGONAL] * mid[i + 2]
                        + (c[7] * mid[i + 3] + c[8] * mid[i + 4]);
                }
                j0 += m;
            }
        }
    }
    fn presmooth(&self, x: &mut [f64], b: &[f64], r: &mut [f64]) {
        self.sweep_from_zero(x, b);
        self.upper_residual(x, r);
    }
    fn gauss_seidel(&self, x: &mut [f64], b: &[f64], forward: bool) {
        if forward {
            self.sweep::<true>(x, b);
        } else {
            self.sweep::<false>(x, b);
        }
    }
    fn row_offsets(&self, k: usize, out: &mut Vec<([i32; 2], f64)>) {
        out.clear();
        let g = self.nodes[k] as isize;
        let w = self.width as isize;
        let row = &self.table[self.pattern[k] as usize];
        for (&v, &d) in row.iter().zip(&STENCIL_PLACES) {
            let q = g + d[1] as isize * w + d[0] as isize;
            if v != 0.0 && self.is_unknown[q as usize] {
                out.push((d, v));
            }
        }
    }
    fn position(&self, k: usize) -> [i32; 2] {
        let g = self.nodes[k] as usize;
        [(g % self.width) as i32, (g / self.width) as i32]
    }
}
