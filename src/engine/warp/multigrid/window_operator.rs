//! A coarse level's operator on its own grid: each unknown's row is a 5×5 window of
//! coefficients around it (the Galerkin product's reach), read along runs of consecutive
//! unknowns like the finest level's stencils.

use super::run_sweeps::{RunRows, apply, gauss_seidel, presmooth};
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

impl WindowOperator {
    /// The operator whose unknowns lie at `pos` (row-major, distinct) with the 5×5 windows
    /// `rows` (entries toward nodes that are no unknown zero).
    pub(super) fn new(pos: Vec<[i32; 2]>, rows: Vec<[f64; 25]>) -> Self {
        let frame = GridFrame::around(&pos, BORDER);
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
}

/// Five nodes of one grid row times their five window coefficients.
#[inline(always)]
fn row_terms(v: &[f64], c: &[f64]) -> f64 {
    (c[0] * v[0] + c[1] * v[1]) + c[2] * v[2] + (c[3] * v[3] + c[4] * v[4])
}

impl RunRows for WindowOperator {
    #[inline(always)]
    fn own_row(&self, k: usize) -> ([f64; 5], f64) {
        let c = &self.rows[k];
        (
            [c[10], c[11], c[12], c[13], c[14]],
            self.inverse_diagonal[k],
        )
    }
    #[inline(always)]
    fn above(&self, k: usize, j: usize, up: [&[f64]; 2]) -> f64 {
        let c = &self.rows[k];
        row_terms(&up[0][j..j + 5], &c[0..5]) + row_terms(&up[1][j..j + 5], &c[5..10])
    }
    #[inline(always)]
    fn below(&self, k: usize, j: usize, down: [&[f64]; 2]) -> f64 {
        let c = &self.rows[k];
        row_terms(&down[0][j..j + 5], &c[15..20]) + row_terms(&down[1][j..j + 5], &c[20..25])
    }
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
    fn runs(&self) -> &[(u32, u32)] {
        &self.runs
    }
    fn apply(&self, x: &[f64], out: &mut [f64]) {
        apply(self, x, out);
    }
    fn presmooth(&self, x: &mut [f64], b: &[f64], r: &mut [f64]) {
        presmooth(self, x, b, r);
    }
    fn gauss_seidel(&self, x: &mut [f64], b: &[f64], forward: bool) {
        gauss_seidel(self, x, b, forward);
    }
    fn row_offsets(&self, k: usize, out: &mut Vec<([i32; 2], f64)>) {
        out.clear();
        for (o, &v) in self.rows[k].iter().enumerate() {
            let d = [(o % 5) as i32 - 2, (o / 5) as i32 - 2];
            // The Galerkin product leaves entries toward nodes that are no unknown zero.
            if v != 0.0 {
                out.push((d, v));
            }
        }
    }
    fn position(&self, k: usize) -> [i32; 2] {
        self.pos[k]
    }
}
