//! Guiding curves (the paper's §3): each line of the network swept along V is a plane; its
//! intersection with the mesh, stitched into polylines, clipped to the line's extent (the frame,
//! or a refined cell's sides) and to what the frame sees, and cut where it crosses a UV seam,
//! gives curves in UV space with known frame coordinates.

use std::collections::HashMap;

use glam::{DVec2, DVec3};
use rayon::prelude::*;

use super::NetworkLine;
use crate::engine::footprint::Visibility;
use crate::engine::frame_map::FrameMap;
use crate::engine::scene::Scene;

/// Which coordinate a curve holds constant.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Family {
    /// A line of constant r (vertical in the decal).
    Vertical,
    /// A line of constant s (horizontal in the decal).
    Horizontal,
}

impl Family {
    /// The other family.
    pub fn other(self) -> Family {
        match self {
            Family::Vertical => Family::Horizontal,
            Family::Horizontal => Family::Vertical,
        }
    }

    /// 0 for the vertical lines, 1 for the horizontal ones, to index a pair.
    pub fn index(self) -> usize {
        match self {
            Family::Vertical => 0,
            Family::Horizontal => 1,
        }
    }
}

/// A point of a guiding curve.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CurvePoint {
    /// World-space point on the surface.
    pub point: DVec3,
    /// Its texture coordinates (in the curve's chart).
    pub uv: DVec2,
    /// Its frame coordinates.
    pub rs: DVec2,
}

/// One piece of a guiding curve: inside one UV chart of one material, visible, inside the frame.
#[derive(Clone, Debug)]
pub struct GuidingCurve {
    /// The family of the network line.
    pub family: Family,
    /// The line's constant coordinate.
    pub value: f64,
    /// Material of the triangles it crosses.
    pub material: u32,
    /// UV chart it lies in.
    pub chart: u32,
    /// The polyline, at least two points.
    pub points: Vec<CurvePoint>,
}

#[derive(Clone, Copy, Debug)]
struct End {
    key: (u32, u32),
    p: CurvePoint,
}

#[derive(Clone, Copy, Debug)]
struct Segment {
    line: u32,
    tri: u32,
    a: End,
    b: End,
}

/// The scene's precomputed data the sections need.
pub struct SectionInput<'a> {
    /// The scene.
    pub scene: &'a Scene,
    /// Chart of each triangle.
    pub charts: &'a [u32],
    /// Welded vertex ids, for stitching across split vertices.
    pub welded: &'a [u32],
}

/// The guiding curves of each line (a network's are those of `Network::lines`), in the order
/// of `lines`.
pub fn curves_per_line(
    input: &SectionInput,
    visibility: Option<&Visibility>,
    map: FrameMap,
    lines: &[NetworkLine],
) -> Vec<Vec<GuidingCurve>> {
    let segments = sections(input, map, lines);
    let mut by_line: Vec<Vec<Segment>> = vec![Vec::new(); lines.len()];
    for s in segments {
        by_line[s.line as usize].push(s);
    }
    by_line
        .into_par_iter()
        .zip(lines)
        .map(|(segs, &line)| {
            stitch(&segs)
                .into_iter()
                .flat_map(|chain| pieces(input, visibility, line, &chain))
                .collect()
        })
        .collect()
}

/// Plane sections: every triangle against the lines whose value its range spans and whose
/// extent it reaches.
fn sections(input: &SectionInput, map: FrameMap, lines: &[NetworkLine]) -> Vec<Segment> {
    let scene = input.scene;
    // Projected: one projection per vertex; wrapped: per triangle, by the window it takes.
    let rs: Vec<DVec2> = match map.wrapped {
        None => scene
            .positions
            .par_iter()
            .map(|p| map.frame.frame_coords(*p))
            .collect(),
        Some(_) => Vec::new(),
    };
    // Per axis, the lines sorted by value (with their index), for a binary search per triangle.
    let by_axis: [Vec<(f64, usize)>; 2] = [0, 1].map(|axis| {
        let mut v: Vec<(f64, usize)> = lines
            .iter()
            .enumerate()
            .filter(|(_, l)| l.axis == axis)
            .map(|(k, l)| (l.value, k))
            .collect();
        v.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)));
        v
    });
    (0..scene.triangles.len())
        .into_par_iter()
        .fold(Vec::new, |mut out, t| {
            let c = if map.wrapped.is_none() {
                scene.triangles[t].map(|v| rs[v as usize])
            } else if let Some(c) = map.corners(scene, t) {
                c
            } else {
                return out;
            };
            let lo = c[0].min(c[1]).min(c[2]);
            let hi = c[0].max(c[1]).max(c[2]);
            if hi.x < 0.0 || lo.x > 1.0 || hi.y < 0.0 || lo.y > 1.0 {
                return out;
            }
            for (axis, sorted) in by_axis.iter().enumerate() {
                let other = 1 - axis;
                let first = sorted.partition_point(|&(v, _)| v < lo[axis]);
                for &(value, k) in &sorted[first..] {
                    if value > hi[axis] {
                        break;
                    }
                    let range = lines[k].range;
                    if hi[other] < range[0] || lo[other] > range[1] {
                        continue;
                    }
                    if let Some(seg) = triangle_section(input, t, &c, axis, value) {
                        out.push(Segment {
                            line: k as u32,
                            ..seg
                        });
                    }
                }
            }
            out
        })
        .reduce(Vec::new, |mut a, mut b| {
            a.append(&mut b);
            a
        })
}

fn triangle_section(
    input: &SectionInput,
    t: usize,
    rs: &[DVec2; 3],
    axis: usize,
    value: f64,
) -> Option<Segment> {
    let scene = input.scene;
    let tri = scene.triangles[t];
    let d = rs.map(|c| c[axis] - value);
    let mut ends = [None, None];
    let mut n = 0;
    for k in 0..3 {
        let (i, j) = (k, (k + 1) % 3);
        if (d[i] < 0.0) != (d[j] < 0.0) {
            let f = d[i] / (d[i] - d[j]);
            let (vi, vj) = (tri[i] as usize, tri[j] as usize);
            let (wi, wj) = (input.welded[vi], input.welded[vj]);
            let p = CurvePoint {
                point: scene.positions[vi].lerp(scene.positions[vj], f),
                uv: scene.uvs[vi].lerp(scene.uvs[vj], f),
                rs: rs[i].lerp(rs[j], f),
            };
            // The edge's key and the crossing are stated from the lower welded id, so the two
            // triangles of an edge agree on them.
            if n < 2 {
                ends[n] = Some(End {
                    key: (wi.min(wj), wi.max(wj)),
                    p,
                });
                n += 1;
            }
        }
    }
    match ends {
        [Some(a), Some(b)] => Some(Segment {
            line: 0,
            tri: t as u32,
            a,
            b,
        }),
        _ => None,
    }
}

/// Chains of segments joined at shared mesh edges; each chain is a list of oriented segments.
fn stitch(segs: &[Segment]) -> Vec<Vec<(u32, End, End)>> {
    let mut at: HashMap<(u32, u32), Vec<usize>> = HashMap::with_capacity(segs.len() * 2);
    for (i, s) in segs.iter().enumerate() {
        at.entry(s.a.key).or_default().push(i);
        at.entry(s.b.key).or_default().push(i);
    }
    let mut used = vec![false; segs.len()];
    let next = |key: (u32, u32), from: usize, used: &[bool]| {
        at.get(&key)
            .and_then(|v| v.iter().copied().find(|&j| j != from && !used[j]))
    };
    let mut chains = Vec::new();
    for start in 0..segs.len() {
        if used[start] {
            continue;
        }
        used[start] = true;
        let s = segs[start];
        let mut forward = vec![(s.tri, s.a, s.b)];
        let (mut key, mut from) = (s.b.key, start);
        while let Some(j) = next(key, from, &used) {
            used[j] = true;
            let n = segs[j];
            let (a, b) = if n.a.key == key {
                (n.a, n.b)
            } else {
                (n.b, n.a)
            };
            forward.push((n.tri, a, b));
            key = b.key;
            from = j;
        }
        let mut backward = Vec::new();
        let (mut key, mut from) = (s.a.key, start);
        while let Some(j) = next(key, from, &used) {
            used[j] = true;
            let n = segs[j];
            let (a, b) = if n.b.key == key {
                (n.a, n.b)
            } else {
                (n.b, n.a)
            };
            backward.push((n.tri, a, b));
            key = a.key;
            from = j;
        }
        backward.reverse();
        backward.extend(forward);
        chains.push(backward);
    }
    chains
}

/// Cuts a chain into pieces: inside the line's extent and the frame, visible, and one UV chart
/// each.
fn pieces(
    input: &SectionInput,
    visibility: Option<&Visibility>,
    line: NetworkLine,
    chain: &[(u32, End, End)],
) -> Vec<GuidingCurve> {
    let family = if line.axis == 0 {
        Family::Vertical
    } else {
        Family::Horizontal
    };
    let mut out: Vec<GuidingCurve> = Vec::new();
    let mut current: Option<GuidingCurve> = None;
    for &(tri, a, b) in chain {
        let chart = input.charts[tri as usize];
        let material = input.scene.triangle_material[tri as usize];
        let clipped = clip(a.p, b.p, 1 - line.axis, line.range);
        for (p, q) in visible_parts(visibility, clipped) {
            let continues = current.as_ref().is_some_and(|c| {
                c.chart == chart
                    && c.material == material
                    && c.points.last().is_some_and(|l| close(l, &p))
            });
            if !continues {
                out.extend(current.take());
                current = Some(GuidingCurve {
                    family,
                    value: line.value,
                    material,
                    chart,
                    points: vec![p],
                });
            }
            if let Some(c) = current.as_mut() {
                c.points.push(q);
            }
        }
    }
    out.extend(current);
    out.retain(|c| c.points.len() >= 2);
    out
}

fn close(a: &CurvePoint, b: &CurvePoint) -> bool {
    (a.uv - b.uv).length() < 1e-9 && (a.point - b.point).length() < 1e-9 * (1.0 + a.point.length())
}

fn lerp_point(a: CurvePoint, b: CurvePoint, t: f64) -> CurvePoint {
    CurvePoint {
        point: a.point.lerp(b.point, t),
        uv: a.uv.lerp(b.uv, t),
        rs: a.rs.lerp(b.rs, t),
    }
}

/// The part of a segment whose frame coordinate `axis` lies in `range`.
fn clip(
    a: CurvePoint,
    b: CurvePoint,
    axis: usize,
    range: [f64; 2],
) -> Option<(CurvePoint, CurvePoint)> {
    let (va, vb) = (a.rs[axis], b.rs[axis]);
    let mut t0: f64 = 0.0;
    let mut t1: f64 = 1.0;
    let dv = vb - va;
    if dv.abs() < 1e-300 {
        return (range[0]..=range[1]).contains(&va).then_some((a, b));
    }
    for (k, bound) in range.into_iter().enumerate() {
        let t = (bound - va) / dv;
        let entering = (k == 0) == (dv > 0.0);
        if entering {
            t0 = t0.max(t)
        } else {
            t1 = t1.min(t)
        }
    }
    (t0 < t1).then(|| (lerp_point(a, b, t0), lerp_point(a, b, t1)))
}

/// The visible parts of a segment; a change of visibility is located by bisection.
fn visible_parts(
    visibility: Option<&Visibility>,
    seg: Option<(CurvePoint, CurvePoint)>,
) -> Vec<(CurvePoint, CurvePoint)> {
    let Some((a, b)) = seg else { return Vec::new() };
    let Some(visibility) = visibility else {
        return vec![(a, b)];
    };
    let (va, vb) = (visibility.visible(a.point), visibility.visible(b.point));
    match (va, vb) {
        (true, true) => vec![(a, b)],
        (false, false) => Vec::new(),
        _ => {
            let (mut lo, mut hi) = (0.0, 1.0);
            for _ in 0..16 {
                let mid = 0.5 * (lo + hi);
                if visibility.visible(lerp_point(a, b, mid).point) == va {
                    lo = mid
                } else {
                    hi = mid
                }
            }
            if va {
                vec![(a, lerp_point(a, b, lo))]
            } else {
                vec![(lerp_point(a, b, hi), b)]
            }
        }
    }
}
