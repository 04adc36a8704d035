//! A proof, for a whole triangle at once, that nothing lies in front of any of its points: the
//! per-texel ray test then has nothing to find and a bake skips it for every texel the triangle
//! shows (most of a front-facing surface; the ray tests were half of a 4096² footprint).
//!
//! A triangle `S` of the lists can hide a point `p` of `T` only where their projections along V
//! overlap and `S` lies in front of `p` there by more than the rays' `t_min`. Over the overlap
//! (the polygon of `T`'s projection clipped by `S`'s, widened by a rounding slack) the depth
//! difference of the two planes is affine, so its least value is at a corner of that polygon:
//! never below `−t_min / 2` there, `S` hides none of `T`. Neighbours sharing an edge overlap only
//! in the slack's sliver, where the difference is ~ slack × slope, far above the bound.

use glam::{DVec2, DVec3};

use super::{LONGEST_LIST, PAD, ViewGrid};
use crate::engine::visibility::bvh::Bvh;

/// The rounding slack, in scene diagonals, by which projections are widened: far above what the
/// ray test's rounding can place a point outside a triangle it accepts.
const SLACK: f64 = 1e-10;
/// Steeper planes (depth per unit across the frame) are left to the rays: their depth over the
/// slack's sliver is not known well enough.
const STEEPEST: f64 = 1e6;
/// How many triangles met in the lists are remembered, so one seen in several cells is tested
/// once.
const SEEN: usize = 32;

/// A triangle projected on the frame: corners in cell units and its depth as a plane over them.
struct Projected {
    corners: [DVec2; 3],
    /// Depth at the first corner and its gradient over cell units.
    depth0: f64,
    gradient: DVec2,
    /// +1 or −1: the corners' turning sense.
    sense: f64,
}

impl Projected {
    /// `None` for a triangle seen (nearly) edge-on or too steep to bound: a ray from a point of
    /// such a triangle could meet the triangle itself past `t_min` by rounding.
    fn new(grid: &ViewGrid, tri: &[DVec3; 3], steepest: f64) -> Option<Self> {
        let corners = tri.map(|p| grid.cell_coords(p));
        let depth = tri.map(|p| grid.frame.depth(p));
        let (e1, e2) = (corners[1] - corners[0], corners[2] - corners[0]);
        let det = e1.perp_dot(e2);
        let size = e1.length_squared().max(e2.length_squared());
        if det.is_nan() || det.abs() <= 1e-6 * size {
            return None;
        }
        let (d1, d2) = (depth[1] - depth[0], depth[2] - depth[0]);
        let gradient = DVec2::new(d1 * e2.y - d2 * e1.y, d2 * e1.x - d1 * e2.x) / det;
        (gradient.is_finite() && gradient.length() <= steepest).then_some(Self {
            corners,
            depth0: depth[0],
            gradient,
            sense: det.signum(),
        })
    }

    fn depth_at(&self, q: DVec2) -> f64 {
        self.depth0 + self.gradient.dot(q - self.corners[0])
    }
}

/// A convex polygon of at most [`MAX_CORNERS`] corners, on the stack: a triangle cut by three
/// lines gains at most one corner a cut.
#[derive(Clone, Copy)]
struct Polygon {
    corners: [DVec2; MAX_CORNERS],
    len: usize,
}

const MAX_CORNERS: usize = 6;

impl Polygon {
    fn triangle(c: [DVec2; 3]) -> Self {
        let mut corners = [DVec2::ZERO; MAX_CORNERS];
        corners[..3].copy_from_slice(&c);
        Self { corners, len: 3 }
    }

    fn corners(&self) -> &[DVec2] {
        &self.corners[..self.len]
    }

    /// The part on the side of the line `a → b` that `sense` says is inside, widened by `slack`.
    fn clip(&self, a: DVec2, b: DVec2, sense: f64, slack: f64) -> Self {
        let edge = b - a;
        let widen = slack * edge.length();
        let side = |q: DVec2| edge.perp_dot(q - a) * sense + widen;
        let mut out = Self {
            corners: [DVec2::ZERO; MAX_CORNERS],
            len: 0,
        };
        let mut push = |q: DVec2| {
            if let Some(slot) = out.corners.get_mut(out.len) {
                *slot = q;
                out.len += 1;
            }
        };
        let corners = self.corners();
        for (k, &q) in corners.iter().enumerate() {
            let next = corners[(k + 1) % corners.len()];
            let (sq, sn) = (side(q), side(next));
            if sq >= 0.0 {
                push(q);
            }
            if (sq >= 0.0) != (sn >= 0.0) {
                push(q + (next - q) * (sq / (sq - sn)));
            }
        }
        out
    }
}

impl ViewGrid {
    /// Whether no triangle of `bvh` can meet the ray toward the viewer from any point of `tri`
    /// at `t > t_min`, as [`ViewGrid::occluder`] asks it (`true`: every point of `tri` is
    /// visible; `false`: not proven, ask per point). `diagonal` sets the rounding slack; a
    /// triangle whose box spans more than `max_cells` cells is left to the rays (the proof's
    /// cost follows the cells, the rays' the texels: a ground plane under the whole frame).
    pub fn nothing_in_front(
        &self,
        bvh: &Bvh,
        tri: &[DVec3; 3],
        t_min: f64,
        diagonal: f64,
        max_cells: f64,
    ) -> bool {
        let world_to_cells = self.scale / self.frame.width.min(self.frame.height);
        let slack = SLACK * diagonal * world_to_cells;
        let steepest = STEEPEST / world_to_cells;
        let Some(own) = Projected::new(self, tri, steepest) else {
            return false;
        };
        let c = own.corners;
        let (lo, hi) = (c[0].min(c[1]).min(c[2]), c[0].max(c[1]).max(c[2]));
        let top = self.cells as f64;
        if !(lo.x - PAD >= 0.0 && lo.y - PAD >= 0.0 && hi.x + PAD < top && hi.y + PAD < top) {
            return false;
        }
        let span = |a: f64, b: f64| (b + PAD).floor() - (a - PAD).floor() + 1.0;
        if span(lo.x, hi.x) * span(lo.y, hi.y) > max_cells {
            return false;
        }
        // Only triangles reaching nearer than the farthest point of `tri` by `t_min` can hide it.
        let farthest = tri
            .iter()
            .map(|&p| self.frame.depth(p))
            .fold(f64::MIN, f64::max);
        let reach = farthest - 0.5 * t_min;
        let tris = bvh.triangles();
        // A triangle met in several cells is tested once (the first few dozen remembered).
        let mut seen = [u32::MAX; SEEN];
        let mut seen_len = 0;
        let (x0, y0) = ((lo.x - PAD) as usize, (lo.y - PAD) as usize);
        let (x1, y1) = ((hi.x + PAD) as usize, (hi.y + PAD) as usize);
        for y in y0..=y1 {
            for x in x0..=x1 {
                let k = y * self.cells + x;
                let list = &self.entries[self.starts[k] as usize..self.starts[k + 1] as usize];
                if list.len() > LONGEST_LIST {
                    return false;
                }
                for e in list {
                    if e.nearest >= reach {
                        break;
                    }
                    let apart =
                        |a: f64, b: f64, l: f32, h: f32| b < f64::from(l) || a > f64::from(h);
                    if apart(lo.x, hi.x, e.lo[0], e.hi[0]) || apart(lo.y, hi.y, e.lo[1], e.hi[1]) {
                        continue;
                    }
                    let other = &tris[e.tri as usize];
                    if other == tri || seen[..seen_len].contains(&e.tri) {
                        continue;
                    }
                    if let Some(slot) = seen.get_mut(seen_len) {
                        *slot = e.tri;
                        seen_len += 1;
                    }
                    if !self.behind(&own, other, t_min, slack, steepest) {
                        return false;
                    }
                }
            }
        }
        true
    }

    /// Whether `other` lies nowhere in front of `own` by `t_min / 2` or more over the overlap
    /// of their projections (widened by `slack`).
    fn behind(
        &self,
        own: &Projected,
        other: &[DVec3; 3],
        t_min: f64,
        slack: f64,
        steepest: f64,
    ) -> bool {
        let Some(s) = Projected::new(self, other, steepest) else {
            return false;
        };
        let mut polygon = Polygon::triangle(own.corners);
        for k in 0..3 {
            polygon = polygon.clip(s.corners[k], s.corners[(k + 1) % 3], s.sense, slack);
            if polygon.len == 0 {
                return true;
            }
        }
        polygon
            .corners()
            .iter()
            .all(|&q| s.depth_at(q) - own.depth_at(q) >= -0.5 * t_min)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::engine::frame::{Frame, FrameSpec};
    use crate::engine::scene::Scene;

    /// A wavy sheet of 2 × 40² triangles and a small quad floating in front of part of it.
    fn scene() -> Scene {
        let mut scene = Scene::default();
        let n = 40;
        let mut positions = Vec::new();
        for j in 0..=n {
            for i in 0..=n {
                let (x, y) = (
                    -1.0 + 2.0 * f64::from(i) / 40.0,
                    -1.0 + 2.0 * f64::from(j) / 40.0,
                );
                positions.push(DVec3::new(x, y, 0.15 * (3.0 * x).sin() * (2.0 * y).cos()));
            }
        }
        let mut tris = Vec::new();
        for j in 0..n {
            for i in 0..n {
                let k = j * (n + 1) + i;
                tris.push([k, k + 1, k + n + 2]);
                tris.push([k, k + n + 2, k + n + 1]);
            }
        }
        let uv = vec![DVec2::ZERO; positions.len()];
        scene.push_mesh(&positions, &uv, &tris, 0);
        let front = [
            DVec3::new(-0.2, -0.3, 0.6),
            DVec3::new(0.3, -0.3, 0.6),
            DVec3::new(0.3, 0.2, 0.7),
            DVec3::new(-0.2, 0.2, 0.7),
        ];
        scene.push_mesh(&front, &[DVec2::ZERO; 4], &[[0, 1, 2], [0, 2, 3]], 0);
        scene
    }

    #[test]
    fn proven_triangles_are_visible_everywhere_and_most_of_an_open_sheet_is_proven() {
        let scene = scene();
        let bvh = Bvh::new(&scene);
        let frame = Frame::new(&FrameSpec {
            center: [0.0, 0.0, 3.0],
            view: [0.15, -0.1, -1.0],
            up: [0.0, 1.0, 0.0],
            size: [2.4, 2.4],
        })
        .expect("frame");
        let grid = ViewGrid::new(&bvh, &frame, -0.06, 1.06).expect("a grid");
        let d = scene.diagonal();
        let (t_min, toward) = (1e-6 * d, -frame.view);
        let (mut proven, mut hidden_somewhere) = (0, 0);
        for t in 0..scene.triangles.len() {
            let c = scene.corners(t);
            let clear = grid.nothing_in_front(&bvh, &c, t_min, d, f64::INFINITY);
            let mut hidden = false;
            for i in 0..=12 {
                for j in 0..=12 - i {
                    let (a, b) = (f64::from(i) / 12.0, f64::from(j) / 12.0);
                    let p = c[0] + (c[1] - c[0]) * a + (c[2] - c[0]) * b;
                    hidden |= bvh.occluded(p, toward, t_min, 4.0 * d + 1.0);
                }
            }
            assert!(!(clear && hidden), "triangle {t} proven clear but hidden");
            proven += usize::from(clear);
            hidden_somewhere += usize::from(hidden);
        }
        // The floating quad has nothing in front; past a bound on the cells its box spans, the
        // proof is not tried (its triangles are left to the rays).
        let quad = scene.corners(scene.triangles.len() - 1);
        assert!(grid.nothing_in_front(&bvh, &quad, t_min, d, f64::INFINITY));
        assert!(!grid.nothing_in_front(&bvh, &quad, t_min, d, 4.0));
        let open = scene.triangles.len() - hidden_somewhere;
        assert!(hidden_somewhere > 100, "the quad hides {hidden_somewhere}");
        // Only steep slopes of the waves (neighbours in front by more than t_min over the
        // slack) and triangles at the quad's shadow edge are left to the rays.
        assert!(
            proven * 10 >= open * 9,
            "{proven} of {open} open triangles proven"
        );
    }
}
