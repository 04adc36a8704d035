//! Exact geodesics from the anchor by window propagation (Mitchell–Mount–Papadimitriou, as
//! Surazhsky et al. implement it, with the source's windows only).
//!
//! Why windows rather than tracing straightest geodesics along the frame's lines: the exact
//! method and the isometry error need the *log* map of every texel, and a window carries it
//! whole: the triangle unfolded into the anchor's tangent plane along one sequence of edges,
//! with the interval of the entry edge that straight lines from the anchor cross. Inside a
//! window the log map of a point is its unfolded position; where windows overlap, the nearest
//! one is the shortest geodesic. The walk stops at the frame's reach, so its cost follows the
//! decal's size, not the model's.

use std::cmp::Ordering;
use std::collections::{BinaryHeap, HashMap};
use std::hash::{BuildHasherDefault, Hasher};

use glam::{DVec2, DVec3};

use super::mesh_edges::{MeshEdges, edge_key, unfold_corner};
use crate::engine::scene::Scene;

/// Most windows one walk makes (about 100 bytes each): past it the walk stops where it is.
pub const MAX_WINDOWS: usize = 2_000_000;

/// Where straight lines from the anchor enter a window's triangle.
#[derive(Clone, Copy, Debug)]
pub struct Entry {
    /// The triangle's corners on the entry edge, lower welded id first.
    pub corners: [u8; 2],
    /// The part of the edge the lines cross, as lengths from the first corner.
    pub lo: f64,
    /// Its end.
    pub hi: f64,
    /// The anchor in the edge's own frame: along the edge from the first corner, and off it.
    pub source: DVec2,
}

/// One triangle as one bundle of straight lines from the anchor reaches it.
#[derive(Clone, Copy, Debug)]
pub struct Window {
    /// Scene triangle.
    pub tri: u32,
    /// Its corners unfolded into the anchor's tangent plane (the anchor at the origin).
    pub q: [DVec2; 3],
    /// The entry interval; `None` for the anchor's own triangle.
    pub entry: Option<Entry>,
}

impl Window {
    /// The entry interval's ends in the tangent plane, counter-clockwise as seen from the
    /// anchor.
    pub fn cone(&self) -> Option<(DVec2, DVec2)> {
        let (a, b) = entry_ends(self, &self.entry?);
        Some(if a.perp_dot(b) >= 0.0 { (a, b) } else { (b, a) })
    }

    fn alive(&self) -> bool {
        self.entry.is_none_or(|e| e.hi > e.lo)
    }
}

/// A multiply-and-fold hasher for the walk's edge keys (welded ids and triangle indices, not
/// chosen by anyone who could aim collisions at it beyond slowing their own walk): the
/// default SipHash was a fifth of the walk.
#[derive(Default)]
struct EdgeHasher(u64);

impl Hasher for EdgeHasher {
    fn finish(&self) -> u64 {
        self.0
    }

    fn write(&mut self, bytes: &[u8]) {
        for &b in bytes {
            self.write_u64(u64::from(b));
        }
    }

    fn write_u64(&mut self, v: u64) {
        self.0 = (self.0.rotate_left(5) ^ v).wrapping_mul(0x517c_c1b7_2722_0a95);
    }

    fn write_u32(&mut self, v: u32) {
        self.write_u64(u64::from(v));
    }
}

/// A pending window by its nearest distance to the anchor (nearest first).
#[derive(PartialEq)]
struct Pending(f64, u32);

impl Eq for Pending {}

impl PartialOrd for Pending {
    fn partial_cmp(&self, other: &Self) -> Option<Ordering> {
        Some(self.cmp(other))
    }
}

impl Ord for Pending {
    fn cmp(&self, other: &Self) -> Ordering {
        other.0.total_cmp(&self.0).then(other.1.cmp(&self.1))
    }
}

/// What the walk reads.
pub struct Walk<'a> {
    /// The scene.
    pub scene: &'a Scene,
    /// Welded vertex ids.
    pub welded: &'a [u32],
    /// The welded edges.
    pub edges: &'a MeshEdges,
    /// How far from the anchor the walk goes.
    pub reach: f64,
    /// Half the frame's width and height with their margin, world units: lines from the anchor
    /// (its center) that left this rectangle never come back into it.
    pub half: DVec2,
    /// Which triangles the walk may enter (all when empty).
    pub allowed: &'a [bool],
}

/// What a walk found: its windows; per scene triangle, whether straight lines from the anchor
/// reach it at all (within the reach or past it); whether it stopped at [`MAX_WINDOWS`].
pub struct Walked {
    /// The windows, the anchor's triangle first.
    pub windows: Vec<Window>,
    /// Per scene triangle: some straight line from the anchor enters it.
    pub lit: Vec<bool>,
    /// The walk stopped at its window budget.
    pub truncated: bool,
}

/// The windows of a walk from a point of `anchor_tri` whose corners unfold to `q`.
pub fn propagate(walk: &Walk, anchor_tri: u32, q: [DVec2; 3]) -> Walked {
    let mut lit = vec![false; walk.scene.triangles.len()];
    lit[anchor_tri as usize] = true;
    let mut windows = vec![Window {
        tri: anchor_tri,
        q,
        entry: None,
    }];
    let mut on_edge: HashMap<(u64, u32), Vec<u32>, BuildHasherDefault<EdgeHasher>> =
        HashMap::default();
    let mut heap = BinaryHeap::new();
    heap.push(Pending(0.0, 0));
    let tol = 1e-12 * walk.reach * walk.reach;
    while let Some(Pending(_, id)) = heap.pop() {
        if windows.len() >= MAX_WINDOWS {
            return Walked {
                windows,
                lit,
                truncated: true,
            };
        }
        let w = windows[id as usize];
        if !w.alive() {
            continue;
        }
        for (k, m, t0, t1) in exits(&w) {
            for child in children(walk, &w, k, m, (t0, t1)) {
                let t = child.tri;
                let e = child.entry.expect("children enter by an edge");
                lit[t as usize] = true;
                let key = (edge_key_of(walk, &child), t);
                let list = on_edge.entry(key).or_default();
                let Some(entry) = pruned(e, list, &mut windows, tol) else {
                    continue;
                };
                let near = nearest(&entry);
                // Slivers are rays through a vertex: they would circle it, window after window.
                if near > walk.reach
                    || entry.hi - entry.lo < 1e-9 * walk.reach
                    || !segment_meets_box(entry_ends(&child, &entry), walk.half)
                {
                    continue;
                }
                list.push(windows.len() as u32);
                heap.push(Pending(near, windows.len() as u32));
                windows.push(Window {
                    entry: Some(entry),
                    ..child
                });
            }
        }
    }
    Walked {
        windows,
        lit,
        truncated: false,
    }
}

fn edge_key_of(walk: &Walk, w: &Window) -> u64 {
    let e = w.entry.expect("an entered window");
    let tri = walk.scene.triangles[w.tri as usize];
    let [a, b] = e.corners.map(|c| walk.welded[tri[c as usize] as usize]);
    edge_key(a, b)
}

/// The ends of an entry interval in the tangent plane.
fn entry_ends(w: &Window, e: &Entry) -> (DVec2, DVec2) {
    let (p0, p1) = (w.q[e.corners[0] as usize], w.q[e.corners[1] as usize]);
    let dir = (p1 - p0) / (p1 - p0).length();
    (p0 + dir * e.lo, p0 + dir * e.hi)
}

/// Whether segment `ab` meets the box `|x| ≤ half.x`, `|y| ≤ half.y` (Liang–Barsky).
fn segment_meets_box((a, b): (DVec2, DVec2), half: DVec2) -> bool {
    let d = b - a;
    let (mut t0, mut t1) = (0.0f64, 1.0f64);
    for (p, q) in [
        (-d.x, a.x + half.x),
        (d.x, half.x - a.x),
        (-d.y, a.y + half.y),
        (d.y, half.y - a.y),
    ] {
        if p == 0.0 {
            if q < 0.0 {
                return false;
            }
        } else {
            let r = q / p;
            if p < 0.0 {
                t0 = t0.max(r);
            } else {
                t1 = t1.min(r);
            }
        }
    }
    t0 <= t1
}

/// The nearest distance from the anchor to an entry interval.
fn nearest(e: &Entry) -> f64 {
    let x = e.source.x.clamp(e.lo, e.hi);
    DVec2::new(x - e.source.x, e.source.y).length()
}

/// The edges the window's lines leave by (corners `k`, `m`) and the part of each they cross
/// (parameters from `k` to `m`).
fn exits(w: &Window) -> Vec<(usize, usize, f64, f64)> {
    let edges = [(0, 1), (1, 2), (2, 0)];
    let Some((a, b)) = w.cone() else {
        return edges.iter().map(|&(k, m)| (k, m, 0.0, 1.0)).collect();
    };
    let entry = w.entry.map(|e| e.corners).unwrap_or_default();
    let mut out = Vec::new();
    for (k, m) in edges {
        let on_entry = [k, m].iter().all(|c| entry.contains(&(*c as u8)));
        if on_entry {
            continue;
        }
        let (p, d) = (w.q[k], w.q[m] - w.q[k]);
        // cross(a, p + t d) ≥ 0 and cross(p + t d, b) ≥ 0: two half-lines in t.
        let mut range = (0.0f64, 1.0f64);
        for (c0, c1) in [
            (a.perp_dot(p), a.perp_dot(d)),
            (p.perp_dot(b), d.perp_dot(b)),
        ] {
            let slack = 1e-12 * (c0.abs() + c1.abs());
            if c1.abs() <= 1e-300 {
                if c0 < -slack {
                    range = (1.0, 0.0);
                }
            } else if c1 > 0.0 {
                range.0 = range.0.max((-c0 - slack) / c1);
            } else {
                range.1 = range.1.min((-c0 - slack) / c1);
            }
        }
        if range.1 > range.0 {
            out.push((k, m, range.0.max(0.0), range.1.min(1.0)));
        }
    }
    out
}

/// The windows across edge `k`–`m` of `w` into each other triangle of that edge, crossing it
/// between parameters `t`.
fn children(walk: &Walk, w: &Window, k: usize, m: usize, t: (f64, f64)) -> Vec<Window> {
    let scene = walk.scene;
    let tri = scene.triangles[w.tri as usize];
    let (wk, wm) = (walk.welded[tri[k] as usize], walk.welded[tri[m] as usize]);
    let away = w.q[3 - k - m];
    let mut out = Vec::new();
    for t2 in walk.edges.triangles_of(wk, wm) {
        if t2 == w.tri || walk.allowed.get(t2 as usize) == Some(&false) {
            continue;
        }
        let c2 = scene.triangles[t2 as usize].map(|v| walk.welded[v as usize]);
        let (Some(ka), Some(kb)) = (
            c2.iter().position(|&v| v == wk),
            c2.iter().position(|&v| v == wm),
        ) else {
            continue;
        };
        if ka == kb {
            continue;
        }
        let corners: [DVec3; 3] = scene.corners(t2 as usize);
        let mut q = [DVec2::ZERO; 3];
        q[ka] = w.q[k];
        q[kb] = w.q[m];
        q[3 - ka - kb] = unfold_corner(corners, ka, kb, w.q[k], w.q[m], away);
        // The edge stated from its lower welded end, as every window on it states it.
        let (first, second, t0, t1) = if wk < wm {
            (ka, kb, t.0, t.1)
        } else {
            (kb, ka, 1.0 - t.1, 1.0 - t.0)
        };
        let (p0, p1) = (q[first], q[second]);
        let len = (p1 - p0).length();
        let dir = (p1 - p0) / len;
        let source = DVec2::new(-p0.dot(dir), dir.perp_dot(-p0).abs());
        out.push(Window {
            tri: t2,
            q,
            entry: Some(Entry {
                corners: [first as u8, second as u8],
                lo: t0 * len,
                hi: t1 * len,
                source,
            }),
        });
    }
    out
}

/// The part of `x ∈ [lo, hi]` where `a·x + b ≥ -tol` (a half-line met with the interval).
fn part_where(a: f64, b: f64, tol: f64, lo: f64, hi: f64) -> Option<(f64, f64)> {
    if a.abs() < 1e-300 {
        return (b >= -tol).then_some((lo, hi));
    }
    let x = (-tol - b) / a;
    let (r0, r1) = if a > 0.0 {
        (x.max(lo), hi)
    } else {
        (lo, x.min(hi))
    };
    (r1 > r0).then_some((r0, r1))
}

/// `interval` less `cut` where the cut reaches one of its ends (a cut inside is left: keeping
/// more of a window only costs time).
fn trimmed(interval: (f64, f64), cut: (f64, f64)) -> (f64, f64) {
    let (lo, hi) = interval;
    let slack = 1e-12 * (hi - lo).abs().max(1e-300);
    if cut.0 <= lo + slack {
        (cut.1.max(lo), hi)
    } else if cut.1 >= hi - slack {
        (lo, cut.0.min(hi))
    } else {
        (lo, hi)
    }
}

/// A new entry on an edge less where the edge's earlier windows are as near or nearer; those
/// trimmed where it is nearer. `None` when nothing of it is left.
fn pruned(mut n: Entry, list: &[u32], windows: &mut [Window], tol: f64) -> Option<Entry> {
    for &id in list {
        let Some(mut e) = windows[id as usize].entry else {
            continue;
        };
        let (o0, o1) = (n.lo.max(e.lo), n.hi.min(e.hi));
        if o1 <= o0 {
            continue;
        }
        // d_n² − d_e² is linear along the edge.
        let (sn, se) = (n.source, e.source);
        let a = 2.0 * (se.x - sn.x);
        let b = sn.length_squared() - se.length_squared();
        if let Some(cut) = part_where(a, b, tol, o0, o1) {
            (n.lo, n.hi) = trimmed((n.lo, n.hi), cut);
        }
        if let Some(cut) = part_where(-a, -b, -tol, o0, o1) {
            (e.lo, e.hi) = trimmed((e.lo, e.hi), cut);
            windows[id as usize].entry = Some(e);
        }
        if n.hi <= n.lo {
            return None;
        }
    }
    Some(n)
}

/// Triangles no straight line from the anchor reaches within the walk's reach (the shadows of
/// saddle vertices and of holes, where shortest geodesics bend round a vertex) get the
/// unfolding of a reached neighbour continued across their shared edge, nearest first. Within
/// a shadow that is the map of one side of the vertex: off the log map by about the vertex's
/// excess angle times the distance, instead of leaving its texels without the decal.
pub fn fill_shadows(walk: &Walk, walked: &mut Walked) {
    let windows = &mut walked.windows;
    let reached = &mut walked.lit;
    let mut heap = BinaryHeap::new();
    let mut pending = Vec::new();
    // One window per triangle continues it (the triangle's first).
    let mut seeded = vec![false; reached.len()];
    for w in windows.iter() {
        if !std::mem::replace(&mut seeded[w.tri as usize], true) {
            continue_into(walk, w, reached, &mut heap, &mut pending);
        }
    }
    while let Some(Pending(_, id)) = heap.pop() {
        let w = pending[id as usize];
        if reached[w.tri as usize] {
            continue;
        }
        reached[w.tri as usize] = true;
        windows.push(w);
        continue_into(walk, &w, reached, &mut heap, &mut pending);
    }
}

/// `w`'s unfolding continued across each of its edges into the triangles not `reached` that
/// lie within the walk's box, queued nearest first.
fn continue_into(
    walk: &Walk,
    w: &Window,
    reached: &[bool],
    heap: &mut BinaryHeap<Pending>,
    pending: &mut Vec<Window>,
) {
    let tri = walk.scene.triangles[w.tri as usize];
    for (k, m) in [(0, 1), (1, 2), (2, 0)] {
        let (a, b) = (walk.welded[tri[k] as usize], walk.welded[tri[m] as usize]);
        if walk.edges.triangles_of(a, b).all(|t| reached[t as usize]) {
            continue;
        }
        for mut child in children(walk, w, k, m, (0.0, 1.0)) {
            if reached[child.tri as usize] || pending.len() >= MAX_WINDOWS {
                continue;
            }
            child.entry = None;
            let q = child.q;
            let near = q.iter().map(|q| q.length()).fold(f64::INFINITY, f64::min);
            let in_box = [(q[0], q[1]), (q[1], q[2]), (q[2], q[0])]
                .into_iter()
                .any(|e| segment_meets_box(e, walk.half));
            if near <= walk.reach && in_box {
                heap.push(Pending(near, pending.len() as u32));
                pending.push(child);
            }
        }
    }
}
