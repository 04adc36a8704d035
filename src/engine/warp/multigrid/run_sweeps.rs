//! The row passes both kinds of level share, run by run along the grid rows: a run's unknowns
//! read their own grid row as one slice and the two rows above and below as four more, so no
//! neighbour costs a range check of its own.

use super::LevelOperator;

/// What a level's rows are to the passes: each unknown's coefficients on its own grid row and
/// its terms on the rows above and below. The row slices given to them start two nodes before
/// the run's first unknown and run two past its last.
pub(super) trait RunRows: LevelOperator {
    /// How many runs there are.
    fn run_count(&self) -> usize {
        self.runs().len()
    }
    /// Run `r`'s first unknown, count and first grid index.
    fn run(&self, r: usize) -> (usize, usize, usize) {
        let (k, n) = self.runs()[r];
        (k as usize, n as usize, self.slot(k as usize))
    }
    /// Unknown `k`'s coefficients at offsets −2..=2 on its own grid row, and the reciprocal of
    /// its diagonal (0 where the diagonal is not positive).
    fn own_row(&self, k: usize) -> ([f64; 5], f64);
    /// Unknown `k` (the run's `j`-th): its terms on the two grid rows above.
    fn above(&self, k: usize, j: usize, up: [&[f64]; 2]) -> f64;
    /// Unknown `k` (the run's `j`-th): its terms on the two grid rows below.
    fn below(&self, k: usize, j: usize, down: [&[f64]; 2]) -> f64;
    /// Unknown `k` (the run's `j`-th): its terms on the rows above and below.
    fn outer(&self, k: usize, j: usize, up: [&[f64]; 2], down: [&[f64]; 2]) -> f64 {
        self.above(k, j, up) + self.below(k, j, down)
    }
}

/// The two grid rows above and the two below the run of `n` unknowns from grid index `g`, from
/// `above` (the vector before the run's own row span) and `below` (the vector from grid index
/// `below_from` on).
fn outer_rows<'a>(
    above: &'a [f64],
    below: &'a [f64],
    below_from: usize,
    g: usize,
    n: usize,
    w: usize,
) -> ([&'a [f64]; 2], [&'a [f64]; 2]) {
    let span = |v: &'a [f64], from: usize| &v[from - 2..from + n + 2];
    (
        [span(above, g - 2 * w), span(above, g - w)],
        [
            span(below, g + w - below_from),
            span(below, g + 2 * w - below_from),
        ],
    )
}

/// One Gauss–Seidel sweep, forward (increasing grid index) or backward. The two row neighbours
/// behind an unknown along the sweep were updated just before it: their new values are carried
/// in registers and enter after the rest of the row, so each row waits on the one before for a
/// multiply and a subtraction only.
fn sweep<const FORWARD: bool>(op: &impl RunRows, x: &mut [f64], b: &[f64]) {
    let w = op.frame().width;
    for i in 0..op.run_count() {
        let (k, n, g) = op.run(if FORWARD { i } else { op.run_count() - 1 - i });
        // The run's own grid row span [g − 2, g + n + 2) apart from the rows it reads.
        let (above, rest) = x.split_at_mut(g - 2);
        let (own, below) = rest.split_at_mut(n + 4);
        let (up, down) = outer_rows(above, below, g + n + 2, g, n, w);
        // The values behind the run's first unknown come from memory: no unknown of this run.
        let mut behind = if FORWARD {
            [own[1], own[0]]
        } else {
            [own[n + 2], own[n + 3]]
        };
        for s in 0..n {
            let j = if FORWARD { s } else { n - 1 - s };
            let (c, inv) = op.own_row(k + j);
            // own[j + 2] is the unknown; its coefficients behind and the terms ahead.
            let (near, far, ahead) = if FORWARD {
                (c[1], c[0], c[3] * own[j + 3] + c[4] * own[j + 4])
            } else {
                (c[3], c[4], c[1] * own[j + 1] + c[0] * own[j])
            };
            let rest = op.outer(k + j, j, up, down) + c[2] * own[j + 2] + ahead;
            let base = own[j + 2] + (b[g + j] - rest) * inv;
            let new = base - (far * inv) * behind[1] - (near * inv) * behind[0];
            own[j + 2] = new;
            behind = [new, behind[0]];
        }
    }
}

/// A forward sweep from zero: of each row only the places before the unknown in grid order
/// hold values yet (the two rows up, the two nodes behind it on its own row), so only they are
/// read; every unknown is written, so `x` need not be zeroed first.
fn sweep_from_zero(op: &impl RunRows, x: &mut [f64], b: &[f64]) {
    let w = op.frame().width;
    for r in 0..op.run_count() {
        let (k, n, g) = op.run(r);
        let (above, rest) = x.split_at_mut(g - 2);
        let own = &mut rest[..n + 4];
        let up = [
            &above[g - 2 * w - 2..g - 2 * w + n + 2],
            &above[g - w - 2..g - w + n + 2],
        ];
        let mut behind = [own[1], own[0]];
        for j in 0..n {
            let (c, inv) = op.own_row(k + j);
            let lower = op.above(k + j, j, up);
            let new =
                (b[g + j] - lower) * inv - (c[0] * inv) * behind[1] - (c[1] * inv) * behind[0];
            own[j + 2] = new;
            behind = [new, behind[0]];
        }
    }
}

/// `r = −U x` on the unknowns, U the places after each unknown in grid order: after a forward
/// sweep from zero, the rest of each row's residual is zero.
fn upper_residual(op: &impl RunRows, x: &[f64], r: &mut [f64]) {
    let w = op.frame().width;
    for run in 0..op.run_count() {
        let (k, n, g) = op.run(run);
        let own = &x[g - 2..g + n + 2];
        let down = [
            &x[g + w - 2..g + w + n + 2],
            &x[g + 2 * w - 2..g + 2 * w + n + 2],
        ];
        for (j, o) in r[g..g + n].iter_mut().enumerate() {
            let (c, _) = op.own_row(k + j);
            *o = -((c[3] * own[j + 3] + c[4] * own[j + 4]) + op.below(k + j, j, down));
        }
    }
}

/// `out = A x` on the unknowns.
pub(super) fn apply(op: &impl RunRows, x: &[f64], out: &mut [f64]) {
    let w = op.frame().width;
    for run in 0..op.run_count() {
        let (k, n, g) = op.run(run);
        let own = &x[g - 2..g + n + 2];
        let (up, down) = outer_rows(x, x, 0, g, n, w);
        for (j, o) in out[g..g + n].iter_mut().enumerate() {
            let (c, _) = op.own_row(k + j);
            let m = &own[j..j + 5];
            *o = op.outer(k + j, j, up, down)
                + (c[0] * m[0] + c[1] * m[1])
                + c[2] * m[2]
                + (c[3] * m[3] + c[4] * m[4]);
        }
    }
}

/// The V-cycle's pre-smoothing: one forward sweep from zero and the residual it leaves.
pub(super) fn presmooth(op: &impl RunRows, x: &mut [f64], b: &[f64], r: &mut [f64]) {
    sweep_from_zero(op, x, b);
    upper_residual(op, x, r);
}

/// One Gauss–Seidel sweep in either direction.
pub(super) fn gauss_seidel(op: &impl RunRows, x: &mut [f64], b: &[f64], forward: bool) {
    if forward {
        sweep::<true>(op, x, b);
    } else {
        sweep::<false>(op, x, b);
    }
}
