//! Coarsening: each coarse grid's nodes are the bilinear parents of the finer grid's unknowns,
//! and its operator the Galerkin product PᵀAP, built row by row within a 4×4 window.

use rayon::prelude::*;

use super::window_operator::WindowOperator;
use super::{GridFrame, LevelOperator};

/// Fine node i sits at coarse coordinate (i − 0.5) / 2: its parents are the coarse nodes at
/// this corner and the next, with bilinear weights (odd fine coordinates a quarter cell past
/// the corner, even ones three quarters).
pub(super) fn parents_of(p: [i32; 2]) -> ([i32; 2], [f64; 4]) {
    let corner = [(p[0] - 1).div_euclid(2), (p[1] - 1).div_euclid(2)];
    let tx = if p[0].rem_euclid(2) == 1 { 0.25 } else { 0.75 };
    let ty = if p[1].rem_euclid(2) == 1 { 0.25 } else { 0.75 };
    let w = [
        (1.0 - tx) * (1.0 - ty),
        tx * (1.0 - ty),
        (1.0 - tx) * ty,
        tx * ty,
    ];
    (corner, w)
}

/// The four parents in the order of [`parents_of`]'s weights.
pub(super) const PARENT_STEPS: [[i32; 2]; 4] = [[0, 0], [1, 0], [0, 1], [1, 1]];

/// The coarse grid's nodes: every parent of a fine unknown, row-major.
fn coarse_positions(a: &dyn LevelOperator) -> Vec<[i32; 2]> {
    let (mut lo, mut hi) = ([i32::MAX; 2], [i32::MIN; 2]);
    for k in 0..a.unknowns() {
        let c = parents_of(a.position(k)).0;
        for d in 0..2 {
            lo[d] = lo[d].min(c[d]);
            hi[d] = hi[d].max(c[d] + 1);
        }
    }
    if lo[0] > hi[0] {
        return Vec::new();
    }
    let width = (hi[0] - lo[0] + 1) as usize;
    let mut mark = vec![false; width * (hi[1] - lo[1] + 1) as usize];
    for k in 0..a.unknowns() {
        let c = parents_of(a.position(k)).0;
        for d in PARENT_STEPS {
            let (x, y) = (
                (c[0] + d[0] - lo[0]) as usize,
                (c[1] + d[1] - lo[1]) as usize,
            );
            mark[y * width + x] = true;
        }
    }
    mark.iter()
        .enumerate()
        .filter(|&(_, &m)| m)
        .map(|(i, _)| [(i % width) as i32 + lo[0], (i / width) as i32 + lo[1]])
        .collect()
}

/// Where a stencil entry's column sends its value in the 4×4 window of coarse nodes a row
/// reaches (from one below the row's corner parent): per parent of the column, the window slot
/// and the bilinear weight. It depends only on the row's parity and the entry's offset.
#[derive(Clone, Copy, Default)]
struct WindowEntry {
    slots: [u8; 4],
    weights: [f64; 4],
}

/// Per parity class of a row's position (x odd + 2 · y odd), per offset (−2..=2 each way,
/// row-major): its [`WindowEntry`].
type WindowTable = [[WindowEntry; 25]; 4];

fn window_table() -> &'static WindowTable {
    static TABLE: std::sync::OnceLock<WindowTable> = std::sync::OnceLock::new();
    TABLE.get_or_init(|| {
        let mut table = [[WindowEntry::default(); 25]; 4];
        for (class, entries) in table.iter_mut().enumerate() {
            // A row of this parity class, far from the origin so that no sign changes.
            let p = [8 + (class % 2) as i32, 8 + (class / 2) as i32];
            let corner = parents_of(p).0;
            let anchor = [corner[0] - 1, corner[1] - 1];
            for (o, entry) in entries.iter_mut().enumerate() {
                let d = [(o % 5) as i32 - 2, (o / 5) as i32 - 2];
                let (c, w) = parents_of([p[0] + d[0], p[1] + d[1]]);
                for (e, step) in PARENT_STEPS.iter().enumerate() {
                    let (x, y) = (c[0] + step[0] - anchor[0], c[1] + step[1] - anchor[1]);
                    entry.slots[e] = (y * 4 + x) as u8;
                    entry.weights[e] = w[e];
                }
            }
        }
        table
    })
}

/// Row `r` of `a` times the prolongation, gathered in its 4×4 window of coarse nodes (all a
/// row reaches, from one below its corner parent).
fn row_window(a: &dyn LevelOperator, r: usize, row: &mut Vec<([i32; 2], f64)>) -> [f64; 16] {
    let p = a.position(r);
    a.row_offsets(r, row);
    let class = (p[0].rem_euclid(2) + 2 * p[1].rem_euclid(2)) as usize;
    let entries = &window_table()[class];
    let mut window = [0.0f64; 16];
    for &(d, v) in row.iter() {
        let entry = &entries[((d[1] + 2) * 5 + d[0] + 2) as usize];
        for (&slot, &w) in entry.slots.iter().zip(&entry.weights) {
            window[slot as usize] += v * w;
        }
    }
    window
}

/// The next coarser operator PᵀAP.
pub(super) fn coarsen(a: &dyn LevelOperator) -> WindowOperator {
    let positions = coarse_positions(a);
    let index = PositionIndex::new(&positions);
    let parents: Vec<[(u32, f64); 4]> = (0..a.unknowns())
        .into_par_iter()
        .map(|k| {
            let (c, w) = parents_of(a.position(k));
            std::array::from_fn(|e| {
                let d = PARENT_STEPS[e];
                (index.at([c[0] + d[0], c[1] + d[1]]).unwrap_or(0), w[e])
            })
        })
        .collect();
    // (A P) row by row on both cores, then Pᵀ into the coarse rows of each row's parents.
    let windows: Vec<[f64; 16]> = (0..a.unknowns())
        .into_par_iter()
        .map_init(Vec::new, |row, r| row_window(a, r, row))
        .collect();
    // Per parent and window slot, the entry of the parent's 5×5 row the slot adds to (coarse
    // offsets run −2..=2 from the parent, which sits at (1, 1) + its step in the window). Zero
    // slots add nothing, so every slot is added without a test; an entry toward a node that is
    // no coarse unknown stays zero (every column's parents are unknowns).
    let targets: [[usize; 16]; 4] = std::array::from_fn(|e| {
        let [sx, sy] = PARENT_STEPS[e];
        std::array::from_fn(|slot| {
            let (x, y) = ((slot % 4) as i32 - 1 - sx, (slot / 4) as i32 - 1 - sy);
            ((y + 2) * 5 + x + 2) as usize
        })
    });
    // Bands of coarse rows on both cores, each adding only into its own rows, every fine row in
    // order (the same sums as one pass).
    let mut rows = vec![[0.0f64; 25]; positions.len()];
    let band = positions
        .len()
        .div_ceil(rayon::current_num_threads().max(1) * 2)
        .max(1);
    rows.par_chunks_mut(band)
        .enumerate()
        .for_each(|(b, chunk)| {
            let range = (b * band) as u32..(b * band + chunk.len()) as u32;
            for (row_parents, window) in parents.iter().zip(&windows) {
                for (&(pi, wi), target) in row_parents.iter().zip(&targets) {
                    if range.contains(&pi) {
                        let acc = &mut chunk[(pi - range.start) as usize];
                        for (&t, &v) in target.iter().zip(window) {
                            acc[t] += wi * v;
                        }
                    }
                }
            }
        });
    WindowOperator::new(positions, rows)
}

/// The unknown at each grid position of a coarse level's bounding box.
struct PositionIndex {
    frame: GridFrame,
    index: Vec<u32>,
}

impl PositionIndex {
    fn new(pos: &[[i32; 2]]) -> Self {
        let frame = GridFrame::around(pos, 0);
        let mut index = vec![u32::MAX; frame.width * frame.height];
        for (k, &p) in pos.iter().enumerate() {
            index[frame.slot(p)] = k as u32;
        }
        Self { frame, index }
    }

    fn at(&self, p: [i32; 2]) -> Option<u32> {
        let k = self.index[self.frame.contains(p).then(|| self.frame.slot(p))?];
        (k != u32::MAX).then_some(k)
    }
}
