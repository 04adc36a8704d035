//! UV charts: triangles joined by edges whose two ends agree in position and in UV. The warp
//! never couples texels of different charts, and a guiding curve is split where it leaves one.

use std::collections::HashMap;

use rayon::prelude::*;

use super::Scene;

/// The chart id of every triangle (ids are dense, starting at 0, in order of each chart's first
/// triangle).
pub fn triangle_charts(scene: &Scene) -> Vec<u32> {
    let scale = scene.diagonal().max(1e-30);
    // Vertices that agree in position and UV are one corner class; an edge is a pair of classes.
    let mut classes: HashMap<[i64; 5], u32> = HashMap::with_capacity(scene.positions.len());
    let class: Vec<u32> = (0..scene.positions.len())
        .map(|v| {
            let [x, y, z] = quantised_position(scene.positions[v], scale);
            let t = scene.uvs[v] * 1e7;
            let key = [x, y, z, t.x.round() as i64, t.y.round() as i64];
            let next = classes.len() as u32;
            *classes.entry(key).or_insert(next)
        })
        .collect();
    let n = scene.triangles.len();
    // Every edge as (class pair, triangle), sorted: triangles sharing an edge lie side by side
    // (one sort instead of a hash lookup per edge: 1M triangles, 3M edges).
    let mut edges: Vec<(u64, u32)> = scene
        .triangles
        .par_iter()
        .enumerate()
        .flat_map_iter(|(t, tri)| {
            let class = &class;
            (0..3).map(move |k| {
                let (a, b) = (class[tri[k] as usize], class[tri[(k + 1) % 3] as usize]);
                ((u64::from(a.min(b)) << 32) | u64::from(a.max(b)), t as u32)
            })
        })
        .collect();
    edges.par_sort_unstable();
    let mut parent: Vec<u32> = (0..n as u32).collect();
    for run in edges.chunk_by(|x, y| x.0 == y.0) {
        for &(_, t) in &run[1..] {
            union(&mut parent, t, run[0].1);
        }
    }
    let mut ids = vec![u32::MAX; n];
    let mut next = 0;
    (0..n as u32)
        .map(|t| {
            let root = find(&mut parent, t) as usize;
            if ids[root] == u32::MAX {
                ids[root] = next;
                next += 1;
            }
            ids[root]
        })
        .collect()
}

fn find(parent: &mut [u32], mut x: u32) -> u32 {
    while parent[x as usize] != x {
        parent[x as usize] = parent[parent[x as usize] as usize];
        x = parent[x as usize];
    }
    x
}

fn union(parent: &mut [u32], a: u32, b: u32) {
    let (ra, rb) = (find(parent, a), find(parent, b));
    if ra != rb {
        parent[ra.max(rb) as usize] = ra.min(rb);
    }
}

/// A position on a grid of 1e-7 of the scene's diagonal `scale`: points closer than that are one.
fn quantised_position(p: glam::DVec3, scale: f64) -> [i64; 3] {
    (p / scale * 1e7).to_array().map(|c| c.round() as i64)
}

/// A welded id per vertex: vertices at the same position (split at UV seams or normals) share one.
pub fn welded_vertices(scene: &Scene) -> Vec<u32> {
    let scale = scene.diagonal().max(1e-30);
    let mut ids: HashMap<[i64; 3], u32> = HashMap::with_capacity(scene.positions.len());
    scene
        .positions
        .iter()
        .map(|&p| {
            let next = ids.len() as u32;
            *ids.entry(quantised_position(p, scale)).or_insert(next)
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use glam::{DVec2, DVec3};

    use super::*;

    /// Charts as a map from each edge to the first triangle that had it finds them: what the
    /// sorted edges must give.
    fn charts_by_edge_map(scene: &Scene) -> Vec<u32> {
        let scale = scene.diagonal().max(1e-30);
        let key = |v: u32| {
            let p = scene.positions[v as usize] / scale * 1e7;
            let t = scene.uvs[v as usize] * 1e7;
            [p.x, p.y, p.z, t.x, t.y].map(|c| c.round() as i64)
        };
        let n = scene.triangles.len();
        let mut parent: Vec<u32> = (0..n as u32).collect();
        let mut edges: HashMap<([i64; 5], [i64; 5]), u32> = HashMap::new();
        for (t, tri) in scene.triangles.iter().enumerate() {
            for k in 0..3 {
                let (ka, kb) = (key(tri[k]), key(tri[(k + 1) % 3]));
                let e = if ka <= kb { (ka, kb) } else { (kb, ka) };
                match edges.get(&e) {
                    Some(&other) => union(&mut parent, t as u32, other),
                    None => {
                        edges.insert(e, t as u32);
                    }
                }
            }
        }
        let mut ids = HashMap::new();
        (0..n as u32)
            .map(|t| {
                let root = find(&mut parent, t);
                let next = ids.len() as u32;
                *ids.entry(root).or_insert(next)
            })
            .collect()
    }

    #[test]
    fn seams_split_charts_as_an_edge_map_does() {
        // A 12×6 grid of quads whose UVs jump at column 5 (a seam: the same positions, other
        // UVs), triangles in a scrambled order, and a second grid apart from it.
        let mut scene = Scene::default();
        for offset in [0.0, 40.0] {
            let (mut positions, mut uvs, mut tris) = (Vec::new(), Vec::new(), Vec::new());
            let mut corner = |i: usize, j: usize, side: usize| {
                positions.push(DVec3::new(
                    offset + i as f64,
                    j as f64,
                    (i * j) as f64 * 0.1,
                ));
                let jump = if side == 1 { 0.5 } else { 0.0 };
                uvs.push(DVec2::new(i as f64 / 24.0 + jump, j as f64 / 12.0));
                positions.len() as u32 - 1
            };
            for q in 0..72usize {
                let q = (q * 29) % 72;
                let (i, j) = (q % 12, q / 12);
                let side = usize::from(i >= 5);
                let c = [(i, j), (i + 1, j), (i + 1, j + 1), (i, j + 1)]
                    .map(|(a, b)| corner(a, b, side));
                tris.push([c[0], c[1], c[2]]);
                tris.push([c[0], c[2], c[3]]);
            }
            scene.push_primitive(&positions, &uvs, &tris, 0, None);
        }
        let charts = triangle_charts(&scene);
        assert_eq!(charts, charts_by_edge_map(&scene));
        let distinct: std::collections::BTreeSet<u32> = charts.iter().copied().collect();
        assert_eq!(distinct.len(), 4, "two charts a grid, split at the seam");
        assert_eq!(charts[0], 0, "ids in order of first triangle");
    }
}
