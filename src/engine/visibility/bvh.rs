//! A bounding volume hierarchy over the scene's triangles, for the visibility rule: a point is
//! decorated only if nothing lies in front of it along the viewing line.

use glam::DVec3;
use rayon::prelude::*;

use crate::engine::scene::Scene;

const LEAF_SIZE: usize = 4;

#[derive(Clone, Copy, Debug)]
struct Node {
    lo: DVec3,
    hi: DVec3,
    /// Leaf: first triangle in `order`; inner: index of the second child (first is next).
    start: u32,
    /// Leaf: triangle count; inner: 0.
    count: u32,
}

/// A BVH with triangles stored in traversal order.
#[derive(Clone, Debug)]
pub struct Bvh {
    nodes: Vec<Node>,
    tris: Vec<[DVec3; 3]>,
    /// Original triangle index of each stored triangle.
    pub order: Vec<u32>,
}

impl Bvh {
    /// Builds the hierarchy by median splits along the longest axis of the centroids.
    pub fn new(scene: &Scene) -> Self {
        let n = scene.triangles.len();
        let corners: Vec<[DVec3; 3]> = (0..n).into_par_iter().map(|t| scene.corners(t)).collect();
        let centroids: Vec<DVec3> = corners
            .par_iter()
            .map(|c| (c[0] + c[1] + c[2]) / 3.0)
            .collect();
        let mut order: Vec<u32> = (0..n as u32).collect();
        let mut nodes = Vec::with_capacity(2 * n / LEAF_SIZE + 1);
        build(&mut nodes, &mut order, 0, &corners, &centroids);
        let tris = order.iter().map(|&t| corners[t as usize]).collect();
        Self { nodes, tris, order }
    }

    /// The box around every triangle; `None` for a scene without triangles.
    pub fn bounds(&self) -> Option<(DVec3, DVec3)> {
        self.nodes.first().map(|n| (n.lo, n.hi))
    }

    /// The triangles' corners, in the hierarchy's order.
    pub(crate) fn triangles(&self) -> &[[DVec3; 3]] {
        &self.tris
    }

    /// Whether any triangle crosses the open segment `origin + t·dir`, `t ∈ (t_min, t_max)`.
    pub fn occluded(&self, origin: DVec3, dir: DVec3, t_min: f64, t_max: f64) -> bool {
        if self.nodes.is_empty() {
            return false;
        }
        let inv = DVec3::ONE / dir;
        let mut stack = [0u32; 64];
        let mut sp = 1;
        while sp > 0 {
            sp -= 1;
            let index = stack[sp];
            let node = self.nodes[index as usize];
            if !slab(node.lo, node.hi, origin, inv, t_min, t_max) {
                continue;
            }
            if node.count > 0 {
                let range = node.start as usize..(node.start + node.count) as usize;
                if self.tris[range]
                    .iter()
                    .any(|tri| hit(tri, origin, dir, t_min, t_max).is_some())
                {
                    return true;
                }
            } else {
                // The first child is stored right after its parent; depth is O(log n) < 64.
                stack[sp] = index + 1;
                stack[sp + 1] = node.start;
                sp += 2;
            }
        }
        false
    }

    /// The nearest triangle the ray `origin + t·dir`, `t > 0`, meets: `(t, triangle index)`.
    pub fn first_hit(&self, origin: DVec3, dir: DVec3) -> Option<(f64, u32)> {
        if self.nodes.is_empty() {
            return None;
        }
        let inv = DVec3::ONE / dir;
        let mut best: Option<(f64, u32)> = None;
        let mut stack = vec![0u32];
        while let Some(index) = stack.pop() {
            let node = self.nodes[index as usize];
            let t_max = best.map_or(f64::INFINITY, |b| b.0);
            if !slab(node.lo, node.hi, origin, inv, 0.0, t_max) {
                continue;
            }
            if node.count > 0 {
                for k in node.start..node.start + node.count {
                    if let Some(t) = hit(&self.tris[k as usize], origin, dir, 0.0, t_max)
                        && best.is_none_or(|b| t < b.0)
                    {
                        best = Some((t, self.order[k as usize]));
                    }
                }
            } else {
                stack.push(index + 1);
                stack.push(node.start);
            }
        }
        best
    }
}

fn build(
    nodes: &mut Vec<Node>,
    order: &mut [u32],
    offset: usize,
    corners: &[[DVec3; 3]],
    centroids: &[DVec3],
) -> u32 {
    let mut lo = DVec3::splat(f64::INFINITY);
    let mut hi = DVec3::splat(f64::NEG_INFINITY);
    let mut clo = lo;
    let mut chi = hi;
    for &t in order.iter() {
        for p in corners[t as usize] {
            lo = lo.min(p);
            hi = hi.max(p);
        }
        clo = clo.min(centroids[t as usize]);
        chi = chi.max(centroids[t as usize]);
    }
    let index = nodes.len() as u32;
    nodes.push(Node {
        lo,
        hi,
        start: offset as u32,
        count: order.len() as u32,
    });
    if order.len() <= LEAF_SIZE {
        return index;
    }
    let extent = chi - clo;
    let axis = if extent.x >= extent.y && extent.x >= extent.z {
        0
    } else if extent.y >= extent.z {
        1
    } else {
        2
    };
    let mid = order.len() / 2;
    order.select_nth_unstable_by(mid, |a, b| {
        centroids[*a as usize][axis].total_cmp(&centroids[*b as usize][axis])
    });
    let (left, right) = order.split_at_mut(mid);
    build(nodes, left, offset, corners, centroids);
    let second = build(nodes, right, offset + mid, corners, centroids);
    nodes[index as usize] = Node {
        lo,
        hi,
        start: second,
        count: 0,
    };
    index
}

#[inline]
fn slab(lo: DVec3, hi: DVec3, o: DVec3, inv: DVec3, t_min: f64, t_max: f64) -> bool {
    let t0 = (lo - o) * inv;
    let t1 = (hi - o) * inv;
    let near = t0.min(t1).max_element().max(t_min);
    let far = t0.max(t1).min_element().min(t_max);
    near <= far
}

/// Möller–Trumbore, both sides of the triangle.
#[inline]
pub(crate) fn hit(tri: &[DVec3; 3], o: DVec3, d: DVec3, t_min: f64, t_max: f64) -> Option<f64> {
    let e1 = tri[1] - tri[0];
    let e2 = tri[2] - tri[0];
    let p = d.cross(e2);
    let det = e1.dot(p);
    if det.abs() < 1e-300 {
        return None;
    }
    let inv = 1.0 / det;
    let s = o - tri[0];
    let u = s.dot(p) * inv;
    if !(0.0..=1.0).contains(&u) {
        return None;
    }
    let q = s.cross(e1);
    let v = d.dot(q) * inv;
    if v < 0.0 || u + v > 1.0 {
        return None;
    }
    let t = e2.dot(q) * inv;
    (t > t_min && t < t_max).then_some(t)
}
