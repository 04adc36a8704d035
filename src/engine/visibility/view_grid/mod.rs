//! The scene's triangles binned over the frame along the view: every viewing line of a decal is
//! parallel to V, so the triangles a line can meet are those whose projection on the frame's
//! plane covers the line's point — one cell's list, not a walk down a hierarchy. A query tests
//! those triangles with the hierarchy's own ray–triangle test, so it answers exactly as
//! [`Bvh::occluded`] does. Built in about 3 ms for the wine glass (61,440 triangles), it replaces
//! both the depth maps (85–100 ms to build at 1024²) and the rays they left (about half the
//! points) in the wine glass's visibility stage.

use glam::{DVec2, DVec3};
use rayon::prelude::*;

use super::bvh::{Bvh, hit};
use crate::engine::frame::Frame;

mod grid_memo;
mod nothing_in_front;

pub use grid_memo::GridMemo;

/// Cells across the window: about `CELLS_PER_ROOT` × √(triangles in it), so lists stay a few
/// triangles long on a 60k- and a 1M-triangle model alike, within these bounds.
const CELLS_PER_ROOT: f64 = 1.5;
const CELLS_MIN: usize = 64;
const CELLS_MAX: usize = 2048;
/// The most list entries, in cells: past it (triangles spanning the frame, random positions) no
/// grid is built and the hierarchy answers, so memory stays bounded.
const ENTRY_LIMIT: usize = 64;
/// A cell listing more triangles than this (a hostile stack of slivers over one spot) leaves its
/// points to the hierarchy, so no query walks a list without end.
const LONGEST_LIST: usize = 512;
/// Boxes grow by this many cells, so a triangle the ray test accepts at its very edge is listed.
const PAD: f64 = 1e-6;

/// The largest f32 not above `v` (a lower bound that stays one in f32).
pub(crate) fn f32_at_most(v: f64) -> f32 {
    let f = v as f32;
    if f64::from(f) > v { f.next_down() } else { f }
}

/// The smallest f32 not below `v` (an upper bound that stays one in f32).
pub(crate) fn f32_at_least(v: f64) -> f32 {
    let f = v as f32;
    if f64::from(f) < v { f.next_up() } else { f }
}

/// A triangle's cells, `(x0, y0, x1, y1)` inclusive.
type CellBox = (usize, usize, usize, usize);

/// The bands of cell rows a grid is counted and filled by, a few per core.
#[derive(Clone, Copy)]
struct RowBands {
    /// Rows a band (the last may hold fewer).
    rows: usize,
    count: usize,
    cells: usize,
}

impl RowBands {
    fn new(cells: usize) -> Self {
        let wanted = (2 * rayon::current_num_threads()).clamp(1, cells.max(1));
        let rows = cells.div_ceil(wanted).max(1);
        Self {
            rows,
            count: cells.div_ceil(rows),
            cells,
        }
    }

    /// Band `b`'s rows.
    fn of(&self, b: usize) -> std::ops::Range<usize> {
        b * self.rows..((b + 1) * self.rows).min(self.cells)
    }
}

/// Calls `f(k, cell)` for each box `(k, box)` of `boxes` and each of its cells on `rows` (cells
/// row-major, `cells` a row), in that order.
fn for_band_cells(
    boxes: impl Iterator<Item = (usize, CellBox)>,
    rows: std::ops::Range<usize>,
    cells: usize,
    mut f: impl FnMut(usize, usize),
) {
    for (k, (x0, y0, x1, y1)) in boxes {
        if y1 < rows.start || y0 >= rows.end {
            continue;
        }
        for y in y0.max(rows.start)..=y1.min(rows.end - 1) {
            for x in x0..=x1 {
                f(k, y * cells + x);
            }
        }
    }
}

/// Where each cell's list starts (cells row-major, one more: the end), from the cell boxes of
/// the listed triangles.
fn list_starts(boxes: &[Option<CellBox>], bands: RowBands) -> Vec<u32> {
    let cells = bands.cells;
    let mut starts = vec![0u32; cells * cells + 1];
    starts[1..]
        .par_chunks_mut(bands.rows * cells)
        .enumerate()
        .for_each(|(b, counts)| {
            let first = b * bands.rows * cells;
            let all = boxes
                .iter()
                .enumerate()
                .filter_map(|(t, b)| b.map(|b| (t, b)));
            for_band_cells(all, bands.of(b), cells, |_, cell| {
                counts[cell - first] += 1;
            });
        });
    for k in 1..starts.len() {
        starts[k] += starts[k - 1];
    }
    starts
}

/// The `total` list entries: each of `listed` (in depth order) in every cell of its box, each
/// band of cell rows filled by one task.
fn fill_lists(
    listed: &[(CellBox, Entry)],
    starts: &[u32],
    bands: RowBands,
    total: usize,
) -> Vec<Entry> {
    let cells = bands.cells;
    let blank = Entry {
        nearest: 0.0,
        tri: 0,
        lo: [0.0; 2],
        hi: [0.0; 2],
    };
    let mut entries = vec![blank; total];
    let mut slices = Vec::with_capacity(bands.count);
    let mut rest = entries.as_mut_slice();
    for b in 0..bands.count {
        let rows = bands.of(b);
        let len = starts[rows.end * cells] - starts[rows.start * cells];
        let (slice, tail) = rest.split_at_mut(len as usize);
        slices.push((b, slice));
        rest = tail;
    }
    slices.into_par_iter().for_each(|(b, slice)| {
        let rows = bands.of(b);
        let first = rows.start * cells;
        let base = starts[first];
        let mut fill: Vec<u32> = starts[first..rows.end * cells]
            .iter()
            .map(|&s| s - base)
            .collect();
        let in_depth_order = listed.iter().map(|&(b, _)| b).enumerate();
        for_band_cells(in_depth_order, rows, cells, |k, cell| {
            let slot = &mut fill[cell - first];
            slice[*slot as usize] = listed[k].1;
            *slot += 1;
        });
    });
    entries
}

/// Triangle lists per cell of a window of frame coordinates.
pub struct ViewGrid {
    frame: Frame,
    /// Cells across the window.
    cells: usize,
    lo: f64,
    scale: f64,
    /// Where each cell's list starts in `entries` (one more than cells: the end).
    starts: Vec<u32>,
    /// Each cell's triangles, nearest to the viewer first.
    entries: Vec<Entry>,
}

/// A listed triangle, with what rules it out for most points of its cells without a ray test.
#[derive(Clone, Copy, Debug)]
struct Entry {
    /// Its least depth along V (its nearest corner).
    nearest: f64,
    /// Index into the hierarchy's triangles.
    tri: u32,
    /// Its padded box in cell units (the box it was listed by), rounded outward to f32.
    lo: [f32; 2],
    hi: [f32; 2],
}

impl ViewGrid {
    /// The grid of `bvh`'s triangles over frame coordinates `[lo, hi]²`; `None` when their boxes
    /// together would pass [`ENTRY_LIMIT`] lists.
    pub fn new(bvh: &Bvh, frame: &Frame, lo: f64, hi: f64) -> Option<Self> {
        let tris = bvh.triangles();
        // The triangles' boxes in the window, as fractions of it.
        let unit_boxes: Vec<(DVec2, DVec2)> = tris
            .par_iter()
            .map(|tri| {
                let c = tri.map(|p| (frame.frame_coords(p) - DVec2::splat(lo)) / (hi - lo));
                (c[0].min(c[1]).min(c[2]), c[0].max(c[1]).max(c[2]))
            })
            .collect();
        let inside = unit_boxes
            .iter()
            .filter(|(a, b)| b.x >= 0.0 && b.y >= 0.0 && a.x <= 1.0 && a.y <= 1.0)
            .count();
        let cells = ((inside as f64).sqrt() * CELLS_PER_ROOT)
            .clamp(CELLS_MIN as f64, CELLS_MAX as f64) as usize;
        let scale = cells as f64 / (hi - lo);
        let cell_box = |&(a, b): &(DVec2, DVec2)| {
            let (a, b) = (a * cells as f64, b * cells as f64);
            let top = cells as f64;
            if b.x < -PAD || b.y < -PAD || a.x >= top + PAD || a.y >= top + PAD {
                return None;
            }
            let first = |v: f64| (v - PAD).floor().clamp(0.0, top - 1.0) as usize;
            Some((
                first(a.x),
                first(a.y),
                first(b.x + 2.0 * PAD),
                first(b.y + 2.0 * PAD),
            ))
        };
        let boxes: Vec<Option<CellBox>> = unit_boxes.par_iter().map(cell_box).collect();
        // The boxes a point must lie in to meet the triangle, as the lists pad them.
        let padded = |&(a, b): &(DVec2, DVec2)| {
            let (a, b) = (a * cells as f64 - PAD, b * cells as f64 + PAD);
            (
                [f32_at_most(a.x), f32_at_most(a.y)],
                [f32_at_least(b.x), f32_at_least(b.y)],
            )
        };
        let total: usize = boxes
            .iter()
            .flatten()
            .map(|&(x0, y0, x1, y1)| (x1 - x0 + 1) * (y1 - y0 + 1))
            .sum();
        if total > ENTRY_LIMIT * cells * cells || total > u32::MAX as usize {
            return None;
        }
        // Counted and filled by bands of cell rows on every core, each band reading every box
        // and writing its own rows only: the lists are those of one pass in depth order.
        let bands = RowBands::new(cells);
        let starts = list_starts(&boxes, bands);
        // Filled in order of depth, so every cell's list is sorted front to back.
        let nearest: Vec<f64> = tris
            .par_iter()
            .map(|c| {
                c.iter()
                    .map(|&p| frame.depth(p))
                    .fold(f64::INFINITY, f64::min)
            })
            .collect();
        let mut order: Vec<u32> = (0..tris.len() as u32).collect();
        order.par_sort_unstable_by(|&a, &b| nearest[a as usize].total_cmp(&nearest[b as usize]));
        // Each listed triangle's box and entry gathered in depth order once (on every core), so
        // the bands then read them in sequence.
        let listed: Vec<(CellBox, Entry)> = order
            .par_iter()
            .filter_map(|&t| {
                let t = t as usize;
                boxes[t].map(|b| {
                    let (lo, hi) = padded(&unit_boxes[t]);
                    let entry = Entry {
                        nearest: nearest[t],
                        tri: t as u32,
                        lo,
                        hi,
                    };
                    (b, entry)
                })
            })
            .collect();
        let entries = fill_lists(&listed, &starts, bands, total);
        Some(Self {
            frame: *frame,
            cells,
            lo,
            scale,
            starts,
            entries,
        })
    }

    /// Bytes held (what [`GridMemo`] bounds).
    pub fn bytes(&self) -> usize {
        4 * self.starts.len() + std::mem::size_of::<Entry>() * self.entries.len()
    }

    /// A point's frame coordinates in cell units.
    #[inline]
    fn cell_coords(&self, p: DVec3) -> DVec2 {
        (self.frame.frame_coords(p) - DVec2::splat(self.lo)) * self.scale
    }

    /// The first triangle of the point's cell list (an index into the hierarchy's triangles)
    /// that `origin + t·dir`, `t ∈ (t_min, t_max)`, crosses, for `dir` toward the viewer (−V) and
    /// `t_min ≥ 0`; `None` for a point outside the window or in an overfull cell (ask the
    /// hierarchy).
    #[inline]
    pub fn occluder(
        &self,
        bvh: &Bvh,
        origin: DVec3,
        dir: DVec3,
        t_min: f64,
        t_max: f64,
    ) -> Option<Option<u32>> {
        let g = self.cell_coords(origin);
        let top = self.cells as f64;
        if !(g.x >= 0.0 && g.y >= 0.0 && g.x < top && g.y < top) {
            return None;
        }
        let k = g.y as usize * self.cells + g.x as usize;
        let list = &self.entries[self.starts[k] as usize..self.starts[k + 1] as usize];
        if list.len() > LONGEST_LIST {
            return None;
        }
        let tris = bvh.triangles();
        // A triangle wholly behind the point cannot be met toward the viewer; the list is sorted
        // by nearest depth, so the rest of it cannot either.
        let depth = self.frame.depth(origin);
        for e in list {
            if e.nearest > depth {
                break;
            }
            // Outside the box the triangle was listed by: the lists already take it that the
            // ray test cannot meet it there (the f32 box is rounded outward, never tighter).
            let out = |v: f64, a: f32, b: f32| v < f64::from(a) || v > f64::from(b);
            if out(g.x, e.lo[0], e.hi[0]) || out(g.y, e.lo[1], e.hi[1]) {
                continue;
            }
            if hit(&tris[e.tri as usize], origin, dir, t_min, t_max).is_some() {
                return Some(Some(e.tri));
            }
        }
        Some(None)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::engine::frame::FrameSpec;
    use crate::engine::scene::Scene;

    #[test]
    fn an_overfull_cell_is_left_to_the_hierarchy_and_the_rest_answers_as_it_does() {
        // 600 small triangles stacked over one spot, one big one behind the whole frame.
        let mut scene = Scene::default();
        for k in 0..600 {
            let z = -1.0 + f64::from(k) * 1e-3;
            let p = [
                DVec3::new(0.0, 0.0, z),
                DVec3::new(0.01, 0.0, z),
                DVec3::new(0.0, 0.01, z),
            ];
            scene.push_mesh(&p, &[DVec2::ZERO; 3], &[[0, 1, 2]], 0);
        }
        let back = [
            DVec3::new(-3.0, -3.0, -2.0),
            DVec3::new(3.0, -3.0, -2.0),
            DVec3::new(0.0, 3.0, -2.0),
        ];
        scene.push_mesh(&back, &[DVec2::ZERO; 3], &[[0, 1, 2]], 0);
        let bvh = Bvh::new(&scene);
        let frame = Frame::new(&FrameSpec {
            center: [0.0, 0.0, 3.0],
            view: [0.0, 0.0, -1.0],
            up: [0.0, 1.0, 0.0],
            size: [2.0, 2.0],
        })
        .expect("frame");
        let grid = ViewGrid::new(&bvh, &frame, -0.06, 1.06).expect("a grid");
        let toward = DVec3::Z;
        let ask = |p: DVec3| {
            grid.occluder(&bvh, p, toward, 1e-9, 100.0)
                .map(|o| o.is_some())
        };
        // Under the stack: too many to walk, the hierarchy decides.
        assert_eq!(ask(DVec3::new(0.002, 0.002, -2.0)), None);
        // Elsewhere on the back triangle: nothing in front, as the hierarchy says.
        for p in [DVec3::new(0.5, 0.5, -2.0), DVec3::new(-0.7, 0.2, -2.0)] {
            assert_eq!(ask(p), Some(bvh.occluded(p, toward, 1e-9, 100.0)));
            assert_eq!(ask(p), Some(false));
        }
        // A point under the stack's top triangle is hidden by the hierarchy's answer too.
        assert!(bvh.occluded(DVec3::new(0.002, 0.002, -2.0), toward, 1e-9, 100.0));
    }
}
