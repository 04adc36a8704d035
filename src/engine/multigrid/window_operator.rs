//! A coarse level's operator on its own grid: each unknown's row is a 5×5 window of
//! coefficients around it (the Galerkin product's reach), read along runs of consecutive
//! unknowns like the finest level's stencils.

use super::transfer::consecutive_runs;
use super::{GridFrame, LevelOperator};

/// Nodes of inactive border the frame keeps on every side of its unknowns.
const BORDER: i32 = 2;

/// A 5×5-window operator on a grid frame; vectors are the frame's nodes (zero off the unknowns).
pub(super) struct WindowOperator {
    frame: GridFrame,
    /// Grid index of each unknown, increasing.
    slots: Vec<u32>,
    /// Grid position of each unknown.
    pos: Vec<[i32; 2]>,
    /// Runs of unknowns at consecutive grid indices: (first unknown, count).
    runs: Vec<(u32, u32)>,
    /// Per unknown: its row's window, row-major, offsets −2..=2 each way.
    rows: Vec<[f64; 25]>,
    /// Per unknown: the reciprocal of its diagonal (0 where it is not positive).
    inverse_diagonal: Vec<f64>,
}

/// Window places one and two nodes behind and ahead of the centre (12) along the node's row.
const LEFT1: usize = 11;
const LEFT2: usize = 10;
const RIGHT1: usize = 13;
const RIGHT2: usize = 14;

impl WindowOperator {
    /// The operator whose unknowns lie at `pos` (row-major, distinct) with the 5×5 windows
    /// `rows` (entries toward nodes that are no unknown zero).
    pub(super) fn new(pos: Vec<[i32; 2]>, rows: Vec<[f64; 25]>) -> Self {
        let (mut lo, mut hi) = ([0, 0], [0, 0]);
        if let Some(&first) = pos.first() {
            (lo, hi) = (first, first);
        }
        for p in &pos {
            for d in 0..2 {
                lo[d] = lo[d].min(p[d]);
                hi[d] = hi[d].max(p[d]);
            }
        }
        let frame = GridFrame {
            width: (hi[0] - lo[0] + 1 + 2 * BORDER) as usize,
            height: (hi[1] - lo[1] + 1 + 2 * BORDER) as usize,
            origin: [lo[0] - BORDER, lo[1] - BORDER],
        };
        let slots: Vec<u32> = pos.iter().map(|&p| frame.slot(p) as u32).collect();
        assert!(
            slots.windows(2).all(|s| s[0] < s[1]),
            "coarse unknowns out of grid order"
        );
        let inverse_diagonal = rows
            .iter()
            .map(|w| if w[12] > 0.0 { 1.0 / w[12] } else { 0.0 })
            .collect();
        Self {
            runs: consecutive_runs(&slots),
            frame,
            slots,
            pos,
            rows,
            inverse_diagonal,
        }
    }

    /// The nonzero entries of row `k` as (column unknown, value).
    pub(super) fn row_entries(&self, k: usize, out: &mut Vec<(usize, f64)>) {
        out.clear();
        let (w, g) = (self.frame.width as isize, self.slots[k] as isize);
        for (o, &v) in self.rows[k].iter().enumerate() {
            let q = g + ((o / 5) as isize - 2) * w + (o % 5) as isize - 2;
            if v != 0.0
                && let Ok(c) = self.slots.binary_search(&(q as u32))
            {
                out.push((c, v));
            }
        }
    }

    /// The diagonal of row `k`.
    pub(super) fn diagonal(&self, k: usize) -> f64 {
        self.rows[k][12]
    }

    /// A run's first unknown, count and first grid index.
    fn run(&self, r: usize) -> (usize, usize, usize) {
        let (k, n) = self.runs[r];
        (k as usize, n as usize, self.slots[k as usize] as usize)
    }

    /// One Gauss–Seidel sweep, run by run; the two row neighbours behind an unknown come from
    /// registers (see the finest level's sweep).
    fn sweep<const FORWARD: bool>(&self, x: &mut [f64], b: &[f64]) {
        let w = self.frame.width;
        for i in 0..self.runs.len() {
            let r = if FORWARD { i } else { self.runs.len() - 1 - i };
            let (k, n, g) = self.run(r);
            let (above, rest) = x.split_at_mut(g - 2);
            let (own, below) = rest.split_at_mut(n + 4);
            let outer = OuterRows::new(above, below, g + n + 2, g, n, w);
            let (near, far, ahead1, ahead2, step) = if FORWARD {
                (LEFT1, LEFT2, RIGHT1, RIGHT2, 1)
            } else {
                (RIGHT1, RIGHT2, LEFT1, LEFT2, -1)
            };
            let mut behind = if FORWARD {
                [own[1], own[0]]
            } else {
                [own[n + 2], own[n + 3]]
            };
            for s in 0..n {
                let j = if FORWARD { s } else { n - 1 - s };
                let (c, inv) = (&self.rows[k + j], self.inverse_diagonal[k + j]);
                let ahead = (j as isize + 2 + step) as usize;
                let rest = outer.dot(c, j)
                    + c[12] * own[j + 2]
                    + (c[ahead1] * own[ahead] + c[ahead2] * own[(ahead as isize + step) as usize]);
                let base = own[j + 2] + (b[g + j] - rest) * inv;
                let new = base - (c[far] * inv) * behind[1] - (c[near] * inv) * behind[0];
                own[j + 2] = new;
                behind = [new, behind[0]];
            }
        }
    }

    /// A forward sweep from zero, reading only the places before each node in grid order (see
    /// the finest level's).
    fn sweep_from_zero(&self, x: &mut [f64], b: &[f64]) {
        let w = self.frame.width;
        for r in 0..self.runs.len() {
            let (k, n, g) = self.run(r);
            let (above, rest) = x.split_at_mut(g - 2);
            let own = &mut rest[..n + 4];
            let up2 = &above[g - 2 * w - 2..g - 2 * w + n + 2];
            let up1 = &above[g - w - 2..g - w + n + 2];
            let rows = &self.rows[k..k + n];
            let mut behind = [own[1], own[0]];
            for (j, c) in rows.iter().enumerate() {
                let inv = self.inverse_diagonal[k + j];
                let lower =
                    row_terms(&up2[j..j + 5], &c[0..5]) + row_terms(&up1[j..j + 5], &c[5..10]);
                let new = (b[g + j] - lower) * inv
                    - (c[LEFT2] * inv) * behind[1]
                    - (c[LEFT1] * inv) * behind[0];
                own[j + 2] = new;
                behind = [new, behind[0]];
            }
        }
    }

    /// `r = −U x` on the unknowns (see the finest level's).
    fn upper_residual(&self, x: &[f64], r: &mut [f64]) {
        let w = self.frame.width;
        for run in 0..self.runs.len() {
            let (k, n, g) = self.run(run);
            let own = &x[g..g + n + 2];
            let down1 = &x[g + w - 2..g + w + n + 2];
            let down2 = &x[g + 2 * w - 2..g + 2 * w + n + 2];
            for (j, (o, c)) in r[g..g + n].iter_mut().zip(&self.rows[k..k + n]).enumerate() {
                *o = -((c[RIGHT1] * own[j + 1] + c[RIGHT2] * own[j + 2])
                    + row_terms(&down1[j..j + 5], &c[15..20])
                    + row_terms(&down2[j..j + 5], &c[20..25]));
            }
        }
    }
}

/// The four grid rows a run of `n` unknowns from grid index `g` reads beside its own (two up,
/// two down), each `n + 4` nodes from two before the run.
struct OuterRows<'a> {
    rows: [&'a [f64]; 4],
}

impl<'a> OuterRows<'a> {
    fn new(
        above: &'a [f64],
        below: &'a [f64],
        below_from: usize,
        g: usize,
        n: usize,
        w: usize,
    ) -> Self {
        let at = |v: &'a [f64], from: usize| &v[from - 2..from + n + 2];
        Self {
            rows: [
                at(above, g - 2 * w),
                at(above, g - w),
                at(below, g + w - below_from),
                at(below, g + 2 * w - below_from),
            ],
        }
    }

    /// Unknown `j` of the run: its row's terms off its grid row.
    #[inline(always)]
    fn dot(&self, c: &[f64; 25], j: usize) -> f64 {
        let term = |row: &[f64], c: &[f64]| row_terms(&row[j..j + 5], c);
        (term(self.rows[0], &c[0..5]) + term(self.rows[1], &c[5..10]))
            + (term(self.rows[2], &c[15..20]) + term(self.rows[3], &c[20..25]))
    }
}

/// Five nodes of one grid row times their five window coefficients.
#[inline(always)]
fn row_terms(v: &[f64], c: &[f64]) -> f64 {
    (c[0] * v[0] + c[1] * v[1]) + c[2] * v[2] + (c[3] * v[3] + c[4] * v[4])
}

impl LevelOperator for WindowOperator {
    fn unknowns(&self) -> usize {
        self.slots.len()
    }
    fn slots(&self) -> usize {
        self.frame.width * self.frame.height
    }
    fn slot(&self, k: usize) -> usize {
        self.slots[k] as usize
    }
    fn frame(&self) -> GridFrame {
        self.frame
    }
    fn apply(&self, x: &[f64], out: &mut [f64]) {
        let w = self.frame.width;
        for r in 0..self.runs.len() {
            let (k, n, g) = self.run(r);
            let outer = OuterRows::new(x, x, 0, g, n, w);
            let own = &x[g - 2..g + n + 2];
            for (j, (o, c)) in out[g..g + n]
                .iter_mut()
                .zip(&self.rows[k..k + n])
                .enumerate()
            {
                let m = &own[j..j + 5];
                *o = outer.dot(c, j)
                    + (c[10] * m[0] + c[11] * m[1])
                    + c[12] * m[2]
                    + (c[13] * m[3] + c[14] * m[4]);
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
        for (o, &v) in self.rows[k].iter().enumerate() {
            let d = [(o % 5) as i32 - 2, (o / 5) as i32 - 2];
            // A compressed row holds entries toward unknowns only: a nonzero one meets one.
            if v != 0.0 {
                out.push((d, v));
            }
        }
    }
    fn position(&self, k: usize) -> [i32; 2] {
        self.pos[k]
    }
}
