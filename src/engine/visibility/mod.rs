//! The visibility rule (SPEC): a surface point is decorated only if it is the front-most one on
//! its viewing line. Every viewing line of a frame is parallel to V, so the triangles are binned
//! over the frame along V ([`ViewGrid`]) and a point's line is tested against its cell's list
//! with the ray–triangle test of the BVH: exact, at about the cost of a map lookup.
//!
//! Where the grid cannot be built (triangles whose boxes overlap past its limit: random
//! positions, slivers across the frame) a conservative depth map of the whole scene over the frame
//! answers most points at once and the rest get an exact ray cast against the BVH. The map holds,
//! per pixel, a lower bound of the depth of every triangle over that pixel. A point no deeper than
//! that bound (plus a tolerance of a few pixels' worth of depth, so a sloped surface does not hide
//! itself) has nothing in front of it; any other point is decided by the ray, unless a triangle
//! covering the whole pixel lies in front of it by more than the tolerance (a second map: the
//! front-most depth bound of pixel-covering triangles), which hides it for certain. Occluders
//! closer than the tolerance in front of a surface are the one case the maps do not see: a thin
//! shell's two sides less than `DEPTH_TOLERANCE_PX` map pixels apart along V.

pub mod bvh;
pub mod view_grid;

use std::sync::Arc;

use glam::{DVec2, DVec3};
use rayon::prelude::*;

use super::frame::Frame;
use super::scene::Scene;
use bvh::{Bvh, hit};
use view_grid::{ViewGrid, f32_at_least, f32_at_most};

/// Depth map resolution across the frame and its margin (full-detail bakes).
pub const MAP_SIZE: usize = 1024;
/// The window of frame coordinates the map covers.
const MAP_LO: f64 = -0.06;
const MAP_HI: f64 = 1.06;
/// Tolerance of the fast test, in map pixels of depth (world size of a pixel times this).
const DEPTH_TOLERANCE_PX: f64 = 3.0;
/// The most map pixels the triangles' bounding boxes may cover together, in maps: past it the
/// largest triangles (random vertex positions, slivers across the frame) only lower a bound
/// common to the whole map, so building the maps stays linear in the map and the triangles.
const OVERDRAW_LIMIT: u64 = 64;

/// Visibility against the whole scene for one frame.
pub struct Visibility<'a> {
    bvh: &'a Bvh,
    /// The triangles binned along V: the rays' fast path (none for hostile overlap).
    grid: Option<Arc<ViewGrid>>,
    frame: Frame,
    toward_viewer: DVec3,
    eps: f64,
    far: f64,
    diagonal: f64,
    depth: Vec<f32>,
    cover: Vec<f32>,
    size: usize,
    tolerance: f64,
}

fn map_coords(frame: &Frame, n: usize, p: DVec3) -> (DVec2, f64) {
    let rs = frame.frame_coords(p);
    let scale = n as f64 / (MAP_HI - MAP_LO);
    ((rs - DVec2::splat(MAP_LO)) * scale, frame.depth(p))
}

/// Per pixel over the triangles of `tris`: a lower bound of the depth of any of them (`near`),
/// and an upper bound of the front-most depth among those that cover the whole pixel (`cover`).
fn depth_bounds(
    scene: &Scene,
    frame: &Frame,
    n: usize,
    tris: std::ops::Range<usize>,
    large: &[bool],
) -> (Vec<f32>, Vec<f32>) {
    let mut map = vec![f32::INFINITY; n * n];
    let mut cover = vec![f32::INFINITY; n * n];
    for t in tris {
        if large.get(t).copied().unwrap_or(false) {
            continue;
        }
        let c = scene.corners(t).map(|p| map_coords(frame, n, p));
        let (lo, hi) = (
            c[0].0.min(c[1].0).min(c[2].0),
            c[0].0.max(c[1].0).max(c[2].0),
        );
        if hi.x < 0.0 || hi.y < 0.0 || lo.x >= n as f64 || lo.y >= n as f64 {
            continue;
        }
        let dmin = c[0].1.min(c[1].1).min(c[2].1);
        let dmax = c[0].1.max(c[1].1).max(c[2].1);
        // The triangle's depth as a plane over map coordinates (when it is not edge-on).
        let (e1, e2) = (c[1].0 - c[0].0, c[2].0 - c[0].0);
        let det = e1.perp_dot(e2);
        let plane = (det.abs() > 1e-12).then(|| {
            let (d1, d2) = (c[1].1 - c[0].1, c[2].1 - c[0].1);
            let gx = (d1 * e2.y - d2 * e1.y) / det;
            let gy = (d2 * e1.x - d1 * e2.x) / det;
            (gx, gy)
        });
        let (x0, x1) = (
            lo.x.floor().max(0.0) as usize,
            (hi.x.floor() as usize).min(n - 1),
        );
        let (y0, y1) = (
            lo.y.floor().max(0.0) as usize,
            (hi.y.floor() as usize).min(n - 1),
        );
        let inside = |q: DVec2| {
            let w0 = (c[1].0 - q).perp_dot(c[2].0 - q) * det.signum();
            let w1 = (c[2].0 - q).perp_dot(c[0].0 - q) * det.signum();
            let w2 = (c[0].0 - q).perp_dot(c[1].0 - q) * det.signum();
            w0 >= 0.0 && w1 >= 0.0 && w2 >= 0.0
        };
        for y in y0..=y1 {
            for x in x0..=x1 {
                if let Some((gx, gy)) = plane {
                    let corners = [(0.0, 0.0), (1.0, 0.0), (0.0, 1.0), (1.0, 1.0)]
                        .map(|(dx, dy)| DVec2::new(x as f64 + dx, y as f64 + dy));
                    if corners.iter().all(|&q| inside(q)) {
                        // The plane's largest value over the pixel, rounded up.
                        let px = if gx > 0.0 { x as f64 + 1.0 } else { x as f64 };
                        let py = if gy > 0.0 { y as f64 + 1.0 } else { y as f64 };
                        let top = c[0].1 + gx * (px - c[0].0.x) + gy * (py - c[0].0.y);
                        let t = f32_at_least(top);
                        let cell = &mut cover[y * n + x];
                        if t < *cell {
                            *cell = t;
                        }
                    }
                }
                let bound = match plane {
                    Some((gx, gy)) => {
                        // The plane's least value over the pixel square, never below the corners'.
                        let px = if gx > 0.0 { x as f64 } else { x as f64 + 1.0 };
                        let py = if gy > 0.0 { y as f64 } else { y as f64 + 1.0 };
                        (c[0].1 + gx * (px - c[0].0.x) + gy * (py - c[0].0.y)).clamp(dmin, dmax)
                    }
                    None => dmin,
                };
                let cell = &mut map[y * n + x];
                // Rounded down so the f32 bound stays a bound.
                let b = f32_at_most(bound);
                if b < *cell {
                    *cell = b;
                }
            }
        }
    }
    (map, cover)
}

/// Which triangles are left out of the per-pixel maps (the largest, once their bounding boxes
/// together pass [`OVERDRAW_LIMIT`] maps), and the least depth of those, rounded down (infinite
/// when none is).
fn large_triangles(scene: &Scene, frame: &Frame, n: usize, overdraw: u64) -> (Vec<bool>, f32) {
    let areas: Vec<u64> = (0..scene.triangles.len())
        .into_par_iter()
        .map(|t| {
            let c = scene.corners(t).map(|p| map_coords(frame, n, p).0);
            let (lo, hi) = (c[0].min(c[1]).min(c[2]), c[0].max(c[1]).max(c[2]));
            let side = |a: f64, b: f64| (b.min(n as f64) - a.max(0.0)).max(0.0) + 1.0;
            if hi.x < 0.0 || hi.y < 0.0 || lo.x >= n as f64 || lo.y >= n as f64 {
                0
            } else {
                (side(lo.x, hi.x) * side(lo.y, hi.y)) as u64
            }
        })
        .collect();
    let limit = overdraw.saturating_mul((n * n) as u64);
    let mut total = areas.iter().fold(0u64, |a, &b| a.saturating_add(b));
    let mut large = vec![false; areas.len()];
    if total <= limit {
        return (large, f32::INFINITY);
    }
    let mut order: Vec<usize> = (0..areas.len()).collect();
    order.par_sort_unstable_by_key(|&t| std::cmp::Reverse(areas[t]));
    let mut least = f64::INFINITY;
    for t in order {
        if total <= limit {
            break;
        }
        large[t] = true;
        total -= areas[t];
        let d = scene.corners(t).map(|p| frame.depth(p));
        least = least.min(d[0].min(d[1]).min(d[2]));
    }
    (large, f32_at_most(least))
}

/// The `size`² maps of the whole scene (lower depth bound, cover bound), the largest triangles
/// left out past `overdraw` maps of bounding boxes and counted by a common bound instead.
fn depth_maps(scene: &Scene, frame: &Frame, size: usize, overdraw: u64) -> (Vec<f32>, Vec<f32>) {
    let chunks = rayon::current_num_threads().max(1);
    let n = scene.triangles.len();
    let step = n.div_ceil(chunks).max(1);
    let empty = || {
        (
            vec![f32::INFINITY; size * size],
            vec![f32::INFINITY; size * size],
        )
    };
    let (large, large_min) = large_triangles(scene, frame, size, overdraw);
    let (mut depth, cover) = (0..n.div_ceil(step))
        .into_par_iter()
        .map(|k| {
            depth_bounds(
                scene,
                frame,
                size,
                k * step..((k + 1) * step).min(n),
                &large,
            )
        })
        .reduce(empty, |mut a, b| {
            a.0.iter_mut().zip(&b.0).for_each(|(x, y)| *x = x.min(*y));
            a.1.iter_mut().zip(&b.1).for_each(|(x, y)| *x = x.min(*y));
            a
        });
    if large_min.is_finite() {
        // A lower bound for every pixel: the large triangles' nearest corner.
        depth.iter_mut().for_each(|d| *d = d.min(large_min));
    }
    (depth, cover)
}

impl<'a> Visibility<'a> {
    /// Visibility for the frame's view direction over a scene.
    pub fn new(bvh: &'a Bvh, scene: &Scene, frame: &Frame, scene_diagonal: f64) -> Self {
        Self::with_map_size(bvh, scene, frame, scene_diagonal, MAP_SIZE)
    }

    /// As [`Visibility::new`] with `size`² depth maps where the grid cannot be built (smaller for
    /// a quick preview: more points then go to the exact ray test).
    pub fn with_map_size(
        bvh: &'a Bvh,
        scene: &Scene,
        frame: &Frame,
        scene_diagonal: f64,
        size: usize,
    ) -> Self {
        let grid = Self::grid_of(bvh, frame);
        Self::with_grid(bvh, scene, frame, scene_diagonal, size, grid)
    }

    /// The grid [`Visibility::with_map_size`] bins the triangles of `bvh` in for `frame` (none
    /// for hostile overlap): made once, it may serve several bakes of the frame.
    pub fn grid_of(bvh: &Bvh, frame: &Frame) -> Option<Arc<ViewGrid>> {
        ViewGrid::new(bvh, frame, MAP_LO, MAP_HI).map(Arc::new)
    }

    /// As [`Visibility::with_map_size`] with the frame's grid made beforehand
    /// ([`Visibility::grid_of`] for the same `bvh` and `frame`).
    pub fn with_grid(
        bvh: &'a Bvh,
        scene: &Scene,
        frame: &Frame,
        scene_diagonal: f64,
        size: usize,
        grid: Option<Arc<ViewGrid>>,
    ) -> Self {
        Self::with_overdraw(
            bvh,
            scene,
            frame,
            scene_diagonal,
            size,
            OVERDRAW_LIMIT,
            grid,
        )
    }

    /// As [`Visibility::with_map_size`] with `grid`, or without one maps leaving triangles out
    /// past `overdraw` maps of bounding boxes.
    fn with_overdraw(
        bvh: &'a Bvh,
        scene: &Scene,
        frame: &Frame,
        scene_diagonal: f64,
        size: usize,
        overdraw: u64,
        grid: Option<Arc<ViewGrid>>,
    ) -> Self {
        // With the grid every point gets the exact rule at about the cost of a map lookup; the
        // maps are built only where it cannot be (none: every point goes to `visible_exact`).
        let (depth, cover, size) = match grid {
            Some(_) => (Vec::new(), Vec::new(), 0),
            None => {
                let size = size.max(16);
                let (depth, cover) = depth_maps(scene, frame, size, overdraw);
                (depth, cover, size)
            }
        };
        let pixel_world = frame.width.max(frame.height) * (MAP_HI - MAP_LO) / size.max(1) as f64;
        Self {
            bvh,
            grid,
            frame: *frame,
            toward_viewer: -frame.view,
            eps: 1e-6 * scene_diagonal,
            far: 4.0 * scene_diagonal + 1.0,
            diagonal: scene_diagonal,
            depth,
            cover,
            size,
            tolerance: DEPTH_TOLERANCE_PX * pixel_world,
        }
    }

    /// Whether a surface point is the front-most one on its viewing line.
    #[inline]
    pub fn visible(&self, p: DVec3) -> bool {
        let n = self.size;
        let (m, d) = map_coords(&self.frame, n, p);
        if m.x >= 0.0 && m.y >= 0.0 && (m.x as usize) < n && (m.y as usize) < n {
            let k = m.y as usize * n + m.x as usize;
            if d <= f64::from(self.depth[k]) + self.tolerance {
                return true;
            }
            // A triangle covering the whole pixel lies in front: hidden for certain.
            if d > f64::from(self.cover[k]) + self.tolerance {
                return false;
            }
        }
        self.visible_exact(p)
    }

    /// The exact rule: a ray from the point toward the viewer meets nothing (the grid's cell
    /// when the point is in its window, else the hierarchy; both answer alike).
    #[inline]
    pub fn visible_exact(&self, p: DVec3) -> bool {
        let (dir, eps, far) = (self.toward_viewer, self.eps, self.far);
        let by_grid = self
            .grid
            .as_ref()
            .and_then(|g| g.occluder(self.bvh, p, dir, eps, far))
            .map(|o| o.is_some());
        !by_grid.unwrap_or_else(|| self.bvh.occluded(p, dir, eps, far))
    }

    /// As [`Visibility::visible`] for a run of nearby points (one triangle's texels): the
    /// triangle that hid the last point (`hint`, updated) is tried first, since it most often
    /// hides the next one too. A ray that meets it is a ray that meets something, so the answer
    /// is the one [`Visibility::visible`] gives.
    #[inline]
    pub fn visible_hinted(&self, p: DVec3, hint: &mut Option<u32>) -> bool {
        let (dir, eps, far) = (self.toward_viewer, self.eps, self.far);
        let Some(grid) = self.grid.as_ref() else {
            return self.visible(p);
        };
        if let Some(t) = *hint
            && let Some(tri) = self.bvh.triangles().get(t as usize)
            && hit(tri, p, dir, eps, far).is_some()
        {
            return false;
        }
        match grid.occluder(self.bvh, p, dir, eps, far) {
            Some(Some(t)) => {
                *hint = Some(t);
                false
            }
            Some(None) => true,
            None => !self.bvh.occluded(p, dir, eps, far),
        }
    }

    /// Whether every point of a triangle (its corners) is proven visible at once: nothing in
    /// front of any of them ([`ViewGrid::nothing_in_front`]); `false` where not proven, or
    /// without the grid. Where `true`, [`Visibility::visible`] says so for each of its points.
    /// `max_cells` bounds the proof's work (see [`ViewGrid::nothing_in_front`]).
    pub fn nothing_in_front(&self, tri: &[DVec3; 3], max_cells: f64) -> bool {
        self.grid
            .as_ref()
            .is_some_and(|g| g.nothing_in_front(self.bvh, tri, self.eps, self.diagonal, max_cells))
    }

    /// The exact rule through the hierarchy alone (the reference the grid is tested against).
    #[cfg(test)]
    fn visible_by_hierarchy(&self, p: DVec3) -> bool {
        !self.bvh.occluded(p, self.toward_viewer, self.eps, self.far)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::engine::frame::FrameSpec;
    use crate::engine::scene::Material;
    use glam::DVec2;

    fn quad(scene: &mut Scene, o: DVec3, a: DVec3, b: DVec3) {
        let p = [o, o + a, o + a + b, o + b];
        let uv = [DVec2::ZERO, DVec2::X, DVec2::ONE, DVec2::Y];
        scene.push_mesh(&p, &uv, &[[0, 1, 2], [0, 2, 3]], 0);
    }

    #[test]
    fn fast_test_agrees_with_ray_casts() {
        let mut scene = Scene::default();
        scene.materials.push(Material {
            name: "m".into(),
            base_color_factor: [1.0; 4],
            texture: None,
            maps: Default::default(),
        });
        // A sloped back plane, a front plane hiding part of it, and a tilted sheet crossing both.
        quad(
            &mut scene,
            DVec3::new(-1.0, -1.0, -1.0),
            DVec3::new(2.0, 0.0, 0.8),
            DVec3::new(0.0, 2.0, 0.0),
        );
        quad(
            &mut scene,
            DVec3::new(-0.3, -0.4, 0.5),
            DVec3::new(0.7, 0.1, 0.0),
            DVec3::new(0.0, 0.9, 0.1),
        );
        quad(
            &mut scene,
            DVec3::new(-0.9, 0.2, -0.6),
            DVec3::new(1.5, 0.0, 1.2),
            DVec3::new(0.0, 0.5, -0.3),
        );
        let bvh = Bvh::new(&scene);
        let frame = Frame::new(&FrameSpec {
            center: [0.0, 0.0, 3.0],
            view: [0.1, -0.05, -1.0],
            up: [0.0, 1.0, 0.0],
            size: [2.2, 2.2],
        })
        .expect("frame");
        let vis = Visibility::new(&bvh, &scene, &frame, scene.diagonal());
        assert!(vis.grid.is_some());
        let d = scene.diagonal();
        // Without the grid: the maps, and every triangle left out of them (the common bound
        // sends the points to the rays).
        let maps =
            Visibility::with_overdraw(&bvh, &scene, &frame, d, MAP_SIZE, OVERDRAW_LIMIT, None);
        let capped = Visibility::with_overdraw(&bvh, &scene, &frame, d, MAP_SIZE, 0, None);
        assert!(capped.depth.iter().all(|d| d.is_finite()));
        let (mut hidden, mut differ) = (0, 0);
        for t in 0..scene.triangles.len() {
            let mut hint = None;
            let [a, b, c] = scene.corners(t);
            for i in 0..40 {
                for j in 0..40 - i {
                    let p = a + (b - a) * (f64::from(i) / 40.0) + (c - a) * (f64::from(j) / 40.0);
                    let exact = vis.visible_by_hierarchy(p);
                    differ += usize::from(vis.visible_exact(p) != exact);
                    hidden += usize::from(!exact);
                    differ += usize::from(vis.visible(p) != exact);
                    differ += usize::from(vis.visible_hinted(p, &mut hint) != exact);
                    differ += usize::from(capped.visible(p) != exact);
                    differ += usize::from(maps.visible(p) != exact);
                }
            }
        }
        assert!(hidden > 500, "the scene must hide some points: {hidden}");
        assert_eq!(
            differ, 0,
            "fast and exact visibility differ at {differ} points"
        );
    }
}
