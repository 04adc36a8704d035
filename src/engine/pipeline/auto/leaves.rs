//! The leaf cells of a network: the cells of its whole-line grid, each refined cell replaced by
//! the two or four cells its lines make (recursively), held cells kept as leaves and marked. The
//! adaptive search measures the error per leaf and refines the leaves that miss.

use std::collections::HashMap;

use glam::DVec2;

use crate::engine::network::{Network, RefinedCell};

/// One leaf: its rectangle and whether its texels are held.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Leaf {
    /// The rectangle (without lines).
    pub cell: RefinedCell,
    /// Whether its texels take their exact coordinates.
    pub held: bool,
}

/// The leaves of a network, found by rectangle while they are built, then by bin.
#[derive(Clone)]
pub struct Leaves {
    r_lines: Vec<f64>,
    s_lines: Vec<f64>,
    /// Per cell of the whole-line grid (row-major over s bands), its first leaf.
    per_grid: Vec<u32>,
    /// Per bin of [`BINS`]² over the frame, the leaves overlapping it.
    bins: Vec<Vec<u32>>,
    /// Every leaf.
    pub leaves: Vec<Leaf>,
}

/// A rectangle as a key: the bits of its sides.
fn rect_key(c: &RefinedCell) -> [u64; 4] {
    [c.r[0], c.r[1], c.s[0], c.s[1]].map(f64::to_bits)
}

/// Bins a side of the lookup of a point's leaf: a grid cell may hold hundreds of leaves.
const BINS: usize = 64;

fn bin(x: f64) -> usize {
    ((x * BINS as f64) as usize).min(BINS - 1)
}

/// The band of `lines` (sorted, 0 and 1 included) holding `x`.
pub fn band(lines: &[f64], x: f64) -> usize {
    lines
        .partition_point(|&l| l <= x)
        .saturating_sub(1)
        .min(lines.len().saturating_sub(2))
}

impl Leaves {
    /// The leaves of `network`. A refined cell that is no leaf of the cells before it (a
    /// network edited by hand) is ignored.
    pub fn new(network: &Network) -> Self {
        let (nr, ns) = (network.r_lines.len() - 1, network.s_lines.len() - 1);
        let mut leaves = Vec::with_capacity(nr * ns + 4 * network.cells.len());
        let mut per_grid = Vec::with_capacity(nr * ns);
        for j in 0..ns {
            for i in 0..nr {
                per_grid.push(leaves.len() as u32);
                leaves.push(Leaf {
                    cell: RefinedCell::leaf(
                        [network.r_lines[i], network.r_lines[i + 1]],
                        [network.s_lines[j], network.s_lines[j + 1]],
                    ),
                    held: false,
                });
            }
        }
        let mut out = Self {
            r_lines: network.r_lines.clone(),
            s_lines: network.s_lines.clone(),
            per_grid,
            bins: vec![Vec::new(); BINS * BINS],
            leaves,
        };
        // The leaves not held, by their rectangle: where each refined cell's children go.
        let mut open: HashMap<[u64; 4], u32> = (0..out.leaves.len() as u32)
            .map(|k| (rect_key(&out.leaves[k as usize].cell), k))
            .collect();
        for c in &network.cells {
            out.refine(c, &mut open);
        }
        for (k, leaf) in out.leaves.iter().enumerate() {
            let c = &leaf.cell;
            for j in bin(c.s[0])..=bin(c.s[1]) {
                for i in bin(c.r[0])..=bin(c.r[1]) {
                    out.bins[j * BINS + i].push(k as u32);
                }
            }
        }
        out
    }

    fn grid_cell(&self, rs: DVec2) -> usize {
        let nr = self.r_lines.len() - 1;
        band(&self.s_lines, rs.y) * nr + band(&self.r_lines, rs.x)
    }

    /// Replaces the open leaf with `c`'s rectangle by `c`'s children, or marks it held.
    fn refine(&mut self, c: &RefinedCell, open: &mut HashMap<[u64; 4], u32>) {
        let Some(k) = open.remove(&rect_key(c)) else {
            return;
        };
        let children = c.children();
        let Some((first, rest)) = children.split_first() else {
            self.leaves[k as usize].held = true;
            return;
        };
        self.leaves[k as usize].cell = *first;
        open.insert(rect_key(first), k);
        for q in rest {
            open.insert(rect_key(q), self.leaves.len() as u32);
            self.leaves.push(Leaf {
                cell: *q,
                held: false,
            });
        }
    }

    /// The leaf holding a point of the frame (clamped into it).
    pub fn locate(&self, rs: DVec2) -> usize {
        let rs = rs.clamp(DVec2::ZERO, DVec2::ONE);
        let in_bin = &self.bins[bin(rs.y) * BINS + bin(rs.x)];
        in_bin
            .iter()
            .copied()
            .find(|&k| self.leaves[k as usize].cell.contains(rs))
            .unwrap_or_else(|| self.per_grid[self.grid_cell(rs)]) as usize
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn refined_cells_become_children_and_points_find_their_leaf() {
        let mut n = Network::uniform(3, 2).expect("network");
        let left = RefinedCell {
            r_line: Some(0.2),
            s_line: Some(0.6),
            ..RefinedCell::leaf([0.0, 0.5], [0.0, 1.0])
        };
        n.cells.push(left);
        let corner = left.children()[3];
        n.cells.push(corner);
        let right = RefinedCell {
            s_line: Some(0.3),
            ..RefinedCell::leaf([0.5, 1.0], [0.0, 1.0])
        };
        n.cells.push(right);
        let leaves = Leaves::new(&n);
        // 2 grid cells: one cut into 4 (one of those held), one into 2.
        assert_eq!(leaves.leaves.len(), 6);
        let at = |r, s| leaves.leaves[leaves.locate(DVec2::new(r, s))];
        assert_eq!(at(0.1, 0.1).cell.r, [0.0, 0.2]);
        assert!(!at(0.1, 0.1).held);
        assert!(at(0.3, 0.9).held);
        assert_eq!(at(0.3, 0.9).cell.s, [0.6, 1.0]);
        assert_eq!(at(0.8, 0.5).cell.s, [0.3, 1.0]);
        assert_eq!(at(0.8, 0.2).cell.r, [0.5, 1.0]);
        // A cell that is no leaf is ignored.
        n.cells.push(RefinedCell {
            r_line: Some(0.2),
            ..RefinedCell::leaf([0.1, 0.3], [0.0, 1.0])
        });
        assert_eq!(Leaves::new(&n).leaves.len(), 6);
    }
}
