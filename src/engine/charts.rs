//! UV charts: triangles joined by edges whose two ends agree in position and in UV. The warp
//! never couples texels of different charts, and a guiding curve is split where it leaves one.

use std::collections::HashMap;

use super::scene::Scene;

/// The chart id of every triangle (ids are dense, starting at 0).
pub fn triangle_charts(scene: &Scene) -> Vec<u32> {
    let scale = scene.diagonal().max(1e-30);
    let key = |v: u32| {
        let p = scene.positions[v as usize] / scale * 1e7;
        let t = scene.uvs[v as usize] * 1e7;
        [
            p.x.round() as i64,
            p.y.round() as i64,
            p.z.round() as i64,
            t.x.round() as i64,
            t.y.round() as i64,
        ]
    };
    let n = scene.triangles.len();
    let mut parent: Vec<u32> = (0..n as u32).collect();
    let mut edges: HashMap<([i64; 5], [i64; 5]), u32> = HashMap::with_capacity(n * 2);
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

/// A welded id per vertex: vertices at the same position (split at UV seams or normals) share one.
pub fn welded_vertices(scene: &Scene) -> Vec<u32> {
    let scale = scene.diagonal().max(1e-30);
    let mut ids: HashMap<[i64; 3], u32> = HashMap::with_capacity(scene.positions.len());
    scene
        .positions
        .iter()
        .map(|p| {
            let q = *p / scale * 1e7;
            let next = ids.len() as u32;
            *ids.entry([q.x.round() as i64, q.y.round() as i64, q.z.round() as i64])
                .or_insert(next)
        })
        .collect()
}
