//! The mesh as one surface for walking on it: the triangles that share each edge once
//! vertices split only for UV seams or normals are welded (SPEC "Wrapped decals").

use glam::DVec3;
use rayon::prelude::*;

use crate::engine::scene::Scene;

/// Triangles whose area is below this share of the scene's diagonal squared are left out of the
/// walk: they have no direction to unfold into.
const FLAT_AREA: f64 = 1e-14;

/// Every usable triangle's edges, sorted by their welded ends, to find an edge's other
/// triangles (two on a closed surface, one on a boundary, more on a non-manifold edge).
pub struct MeshEdges {
    /// `(edge key, triangle)` sorted by key; the key packs the two welded ends, lower first.
    entries: Vec<(u64, u32)>,
}

/// An edge's key from its welded ends.
pub fn edge_key(a: u32, b: u32) -> u64 {
    let (lo, hi) = if a <= b { (a, b) } else { (b, a) };
    (u64::from(lo) << 32) | u64::from(hi)
}

/// Whether triangle `t` is too thin to walk on.
pub fn is_flat(scene: &Scene, t: usize, diagonal: f64) -> bool {
    let c = scene.corners(t);
    let area = 0.5 * (c[1] - c[0]).cross(c[2] - c[0]).length();
    !area.is_finite() || area <= FLAT_AREA * diagonal * diagonal
}

impl MeshEdges {
    /// The edges of every non-flat triangle of `scene`, its vertices welded by `welded`.
    pub fn new(scene: &Scene, welded: &[u32]) -> Self {
        let diagonal = scene.diagonal();
        let mut entries: Vec<(u64, u32)> = (0..scene.triangles.len())
            .into_par_iter()
            .filter(|&t| !is_flat(scene, t, diagonal))
            .flat_map_iter(|t| {
                let w = scene.triangles[t].map(|v| welded[v as usize]);
                (0..3)
                    .filter(move |&k| w[k] != w[(k + 1) % 3])
                    .map(move |k| (edge_key(w[k], w[(k + 1) % 3]), t as u32))
            })
            .collect();
        entries.par_sort_unstable();
        Self { entries }
    }

    /// The triangles that have the edge between welded vertices `a` and `b`.
    pub fn triangles_of(&self, a: u32, b: u32) -> impl Iterator<Item = u32> + '_ {
        let key = edge_key(a, b);
        let first = self.entries.partition_point(|e| e.0 < key);
        self.entries[first..]
            .iter()
            .take_while(move |e| e.0 == key)
            .map(|e| e.1)
    }
}

/// A triangle's third corner placed in the plane of an unfolding: `ka`, `kb` its corners on the
/// shared edge (at `qa`, `qb` in the plane), on the side of the edge away from `away`.
pub fn unfold_corner(
    corners: [DVec3; 3],
    ka: usize,
    kb: usize,
    qa: glam::DVec2,
    qb: glam::DVec2,
    away: glam::DVec2,
) -> glam::DVec2 {
    let kc = 3 - ka - kb;
    let e3 = corners[kb] - corners[ka];
    let len3 = e3.length();
    let d3 = corners[kc] - corners[ka];
    let along = d3.dot(e3) / len3;
    let off = (d3 - e3 * (along / len3)).length();
    let e2 = qb - qa;
    let dir = e2 / e2.length();
    let left = glam::DVec2::new(-dir.y, dir.x);
    let side = if left.dot(away - qa) > 0.0 { -1.0 } else { 1.0 };
    qa + dir * along + left * (off * side)
}
