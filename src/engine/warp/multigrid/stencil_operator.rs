//! The finest level's operator, matrix-free: each unknown's row is one of a few 13-point
//! stencils on the grid, read along runs of consecutive unknowns.

use super::run_sweeps::{RunRows, gauss_seidel, presmooth};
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
}

impl RunRows for StencilOperator {
    #[inline(always)]
    fn own_row(&self, k: usize) -> ([f64; 5], f64) {
        let p = self.pattern[k] as usize;
        let c = &self.table[p];
        ([c[4], c[5], c[6], c[7], c[8]], self.inverse_diagonal[p])
    }
    #[inline(always)]
    fn above(&self, k: usize, j: usize, up: [&[f64]; 2]) -> f64 {
        let c = &self.table[self.pattern[k] as usize];
        let u = &up[1][j + 1..j + 4];
        c[0] * up[0][j + 2] + (c[1] * u[0] + c[2] * u[1] + c[3] * u[2])
    }
    #[inline(always)]
    fn below(&self, k: usize, j: usize, down: [&[f64]; 2]) -> f64 {
        let c = &self.table[self.pattern[k] as usize];
        let d = &down[0][j + 1..j + 4];
        (c[9] * d[0] + c[10] * d[1] + c[11] * d[2]) + c[12] * down[1][j + 2]
    }
    #[inline(always)]
    fn outer(&self, k: usize, j: usize, up: [&[f64]; 2], down: [&[f64]; 2]) -> f64 {
        // The order the sums were pinned in: the two far rows, then the near ones.
        let c = &self.table[self.pattern[k] as usize];
        let (u, d) = (&up[1][j + 1..j + 4], &down[0][j + 1..j + 4]);
        (c[0] * up[0][j + 2] + c[12] * down[1][j + 2])
            + (c[1] * u[0] + c[2] * u[1] + c[3] * u[2])
            + (c[9] * d[0] + c[10] * d[1] + c[11] * d[2])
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
    fn runs(&self) -> &[(u32, u32)] {
        &self.runs
    }
    fn apply(&self, x: &[f64], out: &mut [f64]) {
        let w = self.width;
        for r in 0..self.runs.len() {
            let (k, n, g) = self.run(r);
            let (up2, up1) = (&x[g - 2 * w..g - 2 * w + n], &x[g - w - 1..g - w + n + 1]);
            let (down1, down2) = (&x[g + w - 1..g + w + n + 1], &x[g + 2 * w..g + 2 * w + n]);
            let own = &x[g - 2..g + n + 2];
            let out = &mut out[g..g + n];
            // Stretches of one pattern (most of a row's inside) with their coefficients held
            // through the loop, which then runs on vector registers.
            let mut j0 = 0;
            for stretch in self.pattern[k..k + n].chunk_by(|a, b| a == b) {
                let (c, m) = (&self.table[stretch[0] as usize], stretch.len());
                let (up2, down2) = (&up2[j0..j0 + m], &down2[j0..j0 + m]);
                let (up1, down1) = (&up1[j0..j0 + m + 2], &down1[j0..j0 + m + 2]);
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
        presmooth(self, x, b, r);
    }
    fn gauss_seidel(&self, x: &mut [f64], b: &[f64], forward: bool) {
        gauss_seidel(self, x, b, forward);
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
