//! The solve grid of a footprint: every k-th texel a node, the footprint's patches packed side
//! by side, each texel's block; made once per footprint and shared by every warp solved on it.

use glam::DVec2;
use rayon::prelude::*;

use super::super::footprint::{Footprint, TexelSample};
use super::super::texels::divisor::Divisor;
use super::super::warp::biharmonic::GridProblem;
use super::WarpOptions;
use super::constraints::on_outline;

/// What every warp of one footprint shares, whatever its network: the solve grid and each
/// sample's place on it.
pub struct WarpGrid {
    pub(super) layout: SolveLayout,
    /// Per sample: the node whose block holds it.
    pub(super) block: Vec<u32>,
    /// Per sample: whether it is its block's node (the texel at the block's centre).
    pub(super) is_node: Vec<bool>,
    /// The grid's nodes, none fixed: a node active where its texel is a sample, with that
    /// sample's patch and exact frame coordinates.
    pub(super) nodes: GridProblem,
    /// Per sample: whether it lies on its patch's outline (empty when outlines are not held).
    pub(super) outline: Vec<bool>,
}

impl WarpGrid {
    /// The solve grid of `fp` for `options`.
    pub fn new(fp: &Footprint, options: WarpOptions) -> Self {
        let k = solve_step(fp.samples.len(), options.max_solve_nodes);
        let layout = SolveLayout::new(fp, k);
        let n = layout.width * layout.height;
        let mut nodes = GridProblem {
            width: layout.width,
            height: layout.height,
            active: vec![false; n],
            chart: vec![0; n],
            fixed: vec![false; n],
            values: [vec![0.0; n], vec![0.0; n]],
        };
        // One pass over the samples (72 bytes each: at 4096² a pass costs ~10 ms).
        const NODE: u8 = 1;
        const OUTLINE: u8 = 2;
        let (mut block, mut flags) = (Vec::new(), Vec::new());
        fp.samples
            .par_iter()
            .map(|s| {
                let (i, j) = fp.texel_xy(s.texel);
                let (c, node) = layout.place(s.patch, i, j);
                let outline = options.pin_outline && on_outline(fp, s);
                (
                    c as u32,
                    u8::from(node) * NODE + u8::from(outline) * OUTLINE,
                )
            })
            .unzip_into_vecs(&mut block, &mut flags);
        let is_node: Vec<bool> = flags.par_iter().map(|f| f & NODE != 0).collect();
        let outline = if options.pin_outline {
            flags.par_iter().map(|f| f & OUTLINE != 0).collect()
        } else {
            Vec::new()
        };
        for ((s, &c), _) in fp.samples.iter().zip(&block).zip(&is_node).filter(|x| *x.1) {
            let c = c as usize;
            nodes.active[c] = true;
            nodes.chart[c] = s.patch;
            nodes.values[0][c] = s.exact.x;
            nodes.values[1][c] = s.exact.y;
        }
        Self {
            layout,
            block,
            is_node,
            nodes,
            outline,
        }
    }
}

/// The solve grid's step in texels: about `max_nodes²` nodes over the footprint's texels.
pub(super) fn solve_step(samples: usize, max_nodes: u32) -> u32 {
    ((samples as f64).sqrt() / f64::from(max_nodes.max(1)))
        .ceil()
        .max(1.0) as u32
}

/// Nodes between two patches packed on the solve grid.
const PACK_GAP: usize = 4;

/// Where the footprint's texels sit on the solve grid: texel (i, j) of patch p is in the block
/// of node `(i − origin_p) / k + offset_p`. Where the patches lie scattered over the texture (an
/// atlas of many small charts), each is moved next to the others (the solve is the same: no
/// stencil joins two patches), so the grid holds about as many nodes as the footprint has.
pub(super) struct SolveLayout {
    /// Texels per node along each axis, as a divisor (a texel's block without a division).
    step: Divisor,
    width: usize,
    height: usize,
    /// Per patch: the texel its lattice starts at.
    origin: Vec<[u32; 2]>,
    /// Per patch: the node that texel's block is.
    offset: Vec<[usize; 2]>,
}

impl SolveLayout {
    pub(super) fn new(fp: &Footprint, k: u32) -> Self {
        let (lo, hi) = patch_bounds(fp);
        let patches = lo.len();
        let all_lo = lo
            .iter()
            .fold([u32::MAX; 2], |a, l| [a[0].min(l[0]), a[1].min(l[1])]);
        let all_hi = hi
            .iter()
            .fold([0; 2], |a, h| [a[0].max(h[0]), a[1].max(h[1])]);
        let nodes = |from: u32, to: u32| (to - from + 1).div_ceil(k) as usize;
        // One lattice over the footprint's bounding box, a two-node inactive border.
        let whole = Self {
            step: Divisor::new(k),
            width: nodes(all_lo[0], all_hi[0]) + 4,
            height: nodes(all_lo[1], all_hi[1]) + 4,
            origin: vec![all_lo; patches],
            offset: vec![[2, 2]; patches],
        };
        // Shelves of patches, tallest first, about as wide as they are tall in all.
        let dims: Vec<[usize; 2]> = (0..patches)
            .map(|p| {
                if lo[p][0] > hi[p][0] {
                    [0, 0]
                } else {
                    [nodes(lo[p][0], hi[p][0]), nodes(lo[p][1], hi[p][1])]
                }
            })
            .collect();
        let area: usize = dims
            .iter()
            .map(|d| (d[0] + PACK_GAP) * (d[1] + PACK_GAP))
            .sum();
        let widest = dims.iter().map(|d| d[0]).max().unwrap_or(0);
        let row_limit = widest.max((area as f64).sqrt().ceil() as usize);
        let mut order: Vec<usize> = (0..patches).collect();
        order.sort_by_key(|&p| (std::cmp::Reverse(dims[p][1]), p));
        let mut offset = vec![[2, 2]; patches];
        let (mut x, mut y, mut shelf, mut right) = (2, 2, 0, 0);
        for p in order {
            let [w, h] = dims[p];
            if x > 2 && x + w > 2 + row_limit {
                (x, y, shelf) = (2, y + shelf + PACK_GAP, 0);
            }
            offset[p] = [x, y];
            right = right.max(x + w);
            shelf = shelf.max(h);
            x += w + PACK_GAP;
        }
        let (width, height) = (right + 2, y + shelf + 2);
        if 2 * width * height < whole.width * whole.height {
            Self {
                step: Divisor::new(k),
                width,
                height,
                origin: lo,
                offset,
            }
        } else {
            whole
        }
    }

    /// The node whose block holds texel (i, j) of `patch`, and whether the texel is that
    /// block's centre (the node's own texel).
    fn place(&self, patch: u32, i: u32, j: u32) -> (usize, bool) {
        let (o, d) = (self.origin[patch as usize], self.offset[patch as usize]);
        let ((x, rx), (y, ry)) = (self.step.div_rem(i - o[0]), self.step.div_rem(j - o[1]));
        let half = self.step.get() / 2;
        (
            (y as usize + d[1]) * self.width + x as usize + d[0],
            rx == half && ry == half,
        )
    }

    /// Texel (i, j) of `patch` in grid coordinates (nodes at integers).
    pub(super) fn position(&self, patch: u32, i: u32, j: u32) -> (f64, f64) {
        let (o, d) = (self.origin[patch as usize], self.offset[patch as usize]);
        let k = self.step.get();
        let (kf, half) = (f64::from(k), f64::from(k / 2));
        (
            (f64::from(i - o[0]) - half) / kf + d[0] as f64,
            (f64::from(j - o[1]) - half) / kf + d[1] as f64,
        )
    }
}

/// Per patch of the footprint, the smallest and largest texel coordinates of its samples
/// (`u32::MAX` and 0 for a patch with none), gathered on both cores.
fn patch_bounds(fp: &Footprint) -> (Vec<[u32; 2]>, Vec<[u32; 2]>) {
    type Bounds = (Vec<[u32; 2]>, Vec<[u32; 2]>);
    let widen = |(lo, hi): &mut Bounds, patch: usize, l: [u32; 2], h: [u32; 2]| {
        if patch >= lo.len() {
            lo.resize(patch + 1, [u32::MAX; 2]);
            hi.resize(patch + 1, [0; 2]);
        }
        let (a, b) = (&mut lo[patch], &mut hi[patch]);
        *a = [a[0].min(l[0]), a[1].min(l[1])];
        *b = [b[0].max(h[0]), b[1].max(h[1])];
    };
    // Each chunk's bounds in a plain loop, then merged.
    fp.samples
        .par_chunks(1 << 14)
        .map(|chunk| {
            let mut bounds = Bounds::default();
            for s in chunk {
                let (i, j) = fp.texel_xy(s.texel);
                widen(&mut bounds, s.patch as usize, [i, j], [i, j]);
            }
            bounds
        })
        .reduce(Bounds::default, |mut bounds, (lo, hi)| {
            for (p, (l, h)) in lo.into_iter().zip(hi).enumerate() {
                widen(&mut bounds, p, l, h);
            }
            bounds
        })
}

/// The solved nodes and where the texels sit among them.
pub(super) struct SolvedGrid<'g> {
    pub(super) layout: &'g SolveLayout,
    pub(super) problem: &'g GridProblem,
    pub(super) x: &'g [Vec<f64>; 2],
}

impl SolvedGrid<'_> {
    fn node(&self, c: usize) -> DVec2 {
        DVec2::new(self.x[0][c], self.x[1][c])
    }

    /// A texel's frame coordinates: bilinear between the nodes of its own patch; where a patch
    /// border leaves corners missing, the affine fit of the patch's nodes nearby (exact for
    /// affine maps, and no flattening toward one node at the border).
    pub(super) fn at(&self, fp: &Footprint, s: &TexelSample) -> Option<DVec2> {
        let (p, gw, gh) = (self.problem, self.layout.width, self.layout.height);
        let n = gw * gh;
        let (i, j) = fp.texel_xy(s.texel);
        let (gx, gy) = self.layout.position(s.patch, i, j);
        // Grid coordinates are positive (patches sit two nodes in): truncation is the floor,
        // without the call `floor` costs on the baseline x86-64 target.
        let (x0, y0) = (gx as usize, gy as usize);
        let (tx, ty) = (gx - x0 as f64, gy - y0 as f64);
        let usable = |c: usize| c < n && p.active[c] && p.chart[c] == s.patch;
        let corners = [
            (0, 0, (1.0 - tx) * (1.0 - ty)),
            (1, 0, tx * (1.0 - ty)),
            (0, 1, (1.0 - tx) * ty),
            (1, 1, tx * ty),
        ];
        if corners
            .iter()
            .all(|&(dx, dy, _)| usable((y0 + dy) * gw + x0 + dx))
        {
            return Some(
                corners
                    .iter()
                    .map(|&(dx, dy, w)| self.node((y0 + dy) * gw + x0 + dx) * w)
                    .sum(),
            );
        }
        let mut pos = Vec::with_capacity(16);
        let mut val = Vec::with_capacity(16);
        for dy in 0..4 {
            for dx in 0..4 {
                let (cx, cy) = ((x0 + dx).wrapping_sub(1), (y0 + dy).wrapping_sub(1));
                let c = cy.wrapping_mul(gw).wrapping_add(cx);
                if cx < gw && cy < gh && usable(c) {
                    pos.push(DVec2::new(cx as f64, cy as f64));
                    val.push(self.node(c));
                }
            }
        }
        super::super::isometry::naive_affine_fit(&pos, &val).map(|fit| fit.eval(DVec2::new(gx, gy)))
    }
}
