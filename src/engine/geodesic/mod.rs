//! Wrapped decals (SPEC "Wrapped decals"): the frame laid on the surface from its anchor by the
//! exponential map, so that lengths and angles along the surface are the decal image's. The
//! walk ([`windows`]) gives, per triangle it reaches, the triangle unfolded into the anchor's
//! tangent plane; a point's log map is its unfolded position, its frame coordinates follow.

pub mod mesh_edges;
pub mod windows;

use glam::{DVec2, DVec3};
use serde::{Deserialize, Serialize};

use super::error::{Error, Result};
use super::frame::Frame;
use super::scene::Scene;
use super::visibility::bvh::Bvh;
use mesh_edges::MeshEdges;
use windows::{Walk, Window, fill_shadows, propagate};

/// How a decal's frame meets the surface.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub enum Mapping {
    /// Swept along the view: true from V (the paper's method).
    #[default]
    Projected,
    /// Laid on the surface from its anchor: true along the surface.
    Wrapped,
}

impl Mapping {
    /// The name the command line and `report.json` use.
    pub fn name(self) -> &'static str {
        match self {
            Mapping::Projected => "projected",
            Mapping::Wrapped => "wrapped",
        }
    }

    /// Whether it is the default, projected.
    pub fn is_projected(&self) -> bool {
        *self == Mapping::Projected
    }
}

impl std::str::FromStr for Mapping {
    type Err = Error;

    /// Parses `projected` or `wrapped` (the names of [`Mapping::name`]).
    fn from_str(text: &str) -> Result<Self> {
        [Mapping::Projected, Mapping::Wrapped]
            .into_iter()
            .find(|m| m.name() == text.trim())
            .ok_or_else(|| Error::InvalidParameter {
                field: "mapping".into(),
                reason: format!("'{text}' is not one of projected or wrapped"),
            })
    }
}

/// Where the anchor lies and the decal's axes there.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Anchor {
    /// c: where the line through C along V first meets the surface.
    pub point: DVec3,
    /// The triangle hit.
    pub tri: u32,
    /// N_c: that triangle's plane normal, toward the viewer.
    pub normal: DVec3,
    /// R_c.
    pub right: DVec3,
    /// U_c.
    pub up: DVec3,
}

impl Anchor {
    /// The anchor of `frame` on the scene.
    ///
    /// # Errors
    /// [`Error::FrameHitsNothing`] when the line through C misses the surface.
    pub fn of(scene: &Scene, bvh: &Bvh, frame: &Frame) -> Result<Self> {
        // The whole line through C: start far enough behind it to see every triangle.
        let (lo, hi) = bvh.bounds().ok_or(Error::FrameHitsNothing)?;
        let back = 2.0 * (hi - lo).length() + (frame.center - (lo + hi) * 0.5).length() + 1.0;
        let origin = frame.center - frame.view * back;
        let (t, tri) = bvh
            .first_hit(origin, frame.view)
            .ok_or(Error::FrameHitsNothing)?;
        let point = origin + frame.view * t;
        let c = scene.corners(tri as usize);
        let mut normal = (c[1] - c[0]).cross(c[2] - c[0]).normalize_or_zero();
        if normal.dot(frame.view) > 0.0 {
            normal = -normal;
        }
        let right = (frame.right - normal * frame.right.dot(normal)).normalize_or_zero();
        if normal == DVec3::ZERO || right == DVec3::ZERO {
            return Err(Error::FrameHitsNothing);
        }
        Ok(Self {
            point,
            tri,
            normal,
            right,
            up: normal.cross(right),
        })
    }

    /// A point of the anchor's plane in tangent coordinates (along R_c, U_c).
    fn tangent(&self, p: DVec3) -> DVec2 {
        let d = p - self.point;
        DVec2::new(d.dot(self.right), d.dot(self.up))
    }
}

/// No window of a triangle.
const UNREACHED: u32 = u32::MAX;

/// A wrapped decal's map: per triangle the walk reached, its windows, and the frame
/// coordinates of its points.
pub struct WrappedMap {
    /// The anchor and axes.
    pub anchor: Anchor,
    width: f64,
    height: f64,
    windows: Vec<Window>,
    /// Per scene triangle, the first of its windows in `windows` (sorted by triangle), and
    /// `UNREACHED` where none; the next reached triangle's start ends the run.
    starts: Vec<u32>,
    /// Per scene triangle, the window its centroid takes.
    best: Vec<u32>,
    /// Whether the walk stopped at its window budget before the frame's reach.
    pub truncated: bool,
}

/// How far past the frame's half-diagonal the walk goes, as a share of it (the footprint's
/// margin and a little).
const REACH_MARGIN: f64 = 0.1;

impl WrappedMap {
    /// The map of `frame` wrapped on the scene from its anchor, over the triangles `allowed`
    /// (all when empty).
    ///
    /// # Errors
    /// [`Error::FrameHitsNothing`] when the line through C misses the surface.
    pub fn new(
        scene: &Scene,
        bvh: &Bvh,
        welded: &[u32],
        edges: &MeshEdges,
        frame: &Frame,
        allowed: &[bool],
    ) -> Result<Self> {
        let anchor = Anchor::of(scene, bvh, frame)?;
        let reach = 0.5 * frame.width.hypot(frame.height) * (1.0 + REACH_MARGIN);
        let half = DVec2::new(frame.width, frame.height) * (0.5 + REACH_MARGIN);
        let walk = Walk {
            scene,
            welded,
            edges,
            reach,
            half,
            allowed,
        };
        let q = scene
            .corners(anchor.tri as usize)
            .map(|p| anchor.tangent(p));
        let mut walked = propagate(&walk, anchor.tri, q);
        fill_shadows(&walk, &mut walked);
        let (mut windows, truncated) = (walked.windows, walked.truncated);
        windows.sort_unstable_by_key(|w| w.tri);
        let n = scene.triangles.len();
        let mut starts = vec![UNREACHED; n];
        for (k, w) in windows.iter().enumerate().rev() {
            starts[w.tri as usize] = k as u32;
        }
        let mut map = Self {
            anchor,
            width: frame.width,
            height: frame.height,
            windows,
            starts,
            best: vec![UNREACHED; n],
            truncated,
        };
        let reached: Vec<u32> = map.triangles().collect();
        for t in reached {
            let centroid = scene.corners(t as usize).iter().sum::<DVec3>() / 3.0;
            map.best[t as usize] = map.nearest_window(scene, t, centroid).unwrap_or(UNREACHED);
        }
        Ok(map)
    }

    /// The triangles the walk reached.
    pub fn triangles(&self) -> impl Iterator<Item = u32> + '_ {
        // Windows are sorted by triangle: each run's first.
        self.windows
            .iter()
            .enumerate()
            .filter(|(k, w)| *k == 0 || self.windows[k - 1].tri != w.tri)
            .map(|(_, w)| w.tri)
    }

    fn windows_of(&self, t: u32) -> &[Window] {
        let Some(&start) = self.starts.get(t as usize) else {
            return &[];
        };
        if start == UNREACHED {
            return &[];
        }
        let start = start as usize;
        let len = self.windows[start..]
            .iter()
            .take_while(|w| w.tri == t)
            .count();
        &self.windows[start..start + len]
    }

    /// Frame coordinates of a tangent-plane point.
    fn frame_coords(&self, q: DVec2) -> DVec2 {
        DVec2::new(q.x / self.width + 0.5, 0.5 - q.y / self.height)
    }

    /// The index of the window whose shortest geodesic reaches `p` (a point of triangle `t`).
    /// A point that no window's lines reach (behind a saddle vertex, or missed by rounding) takes
    /// the window of the shortest path bent once, at the end of a window's entry interval:
    /// a path on the surface as well, and the geodesic where the end is a vertex.
    fn nearest_window(&self, scene: &Scene, t: u32, p: DVec3) -> Option<u32> {
        self.nearest(scene, t, p).map(|n| n.0)
    }

    /// [`WrappedMap::nearest_window`] and `p` unfolded through it.
    fn nearest(&self, scene: &Scene, t: u32, p: DVec3) -> Option<(u32, DVec2)> {
        let start = *self.starts.get(t as usize)?;
        if start == UNREACHED {
            return None;
        }
        let (al, be) = Barycentric::of(scene, t as usize).at(p);
        let mut best: Option<(f64, u32, DVec2)> = None;
        for (k, w) in self.windows_of(t).iter().enumerate() {
            let q = w.q[0] + (w.q[1] - w.q[0]) * al + (w.q[2] - w.q[0]) * be;
            let length = match w.cone() {
                None => q.length(),
                Some((a, b)) => {
                    let inside = a.perp_dot(q) >= 0.0 && q.perp_dot(b) >= 0.0;
                    if inside {
                        q.length()
                    } else {
                        (a.length() + (q - a).length()).min(b.length() + (q - b).length())
                    }
                }
            };
            if best.is_none_or(|(l, _, _)| length < l) {
                best = Some((length, start + k as u32, q));
            }
        }
        best.map(|b| (b.1, b.2))
    }

    /// The log map of `p`, a point of triangle `t`, in tangent coordinates (along R_c, U_c);
    /// `None` where the walk did not reach `t`.
    pub fn log_map(&self, scene: &Scene, t: u32, p: DVec3) -> Option<DVec2> {
        self.nearest(scene, t, p).map(|n| n.1)
    }

    /// Frame coordinates (r, s) of `p`, a point of triangle `t`, by the log map.
    pub fn point_rs(&self, scene: &Scene, t: u32, p: DVec3) -> Option<DVec2> {
        self.log_map(scene, t, p).map(|q| self.frame_coords(q))
    }

    /// Frame coordinates of triangle `t`'s corners by the window its centroid takes (the map is
    /// affine across it there); `None` where the walk did not reach it.
    pub fn corner_rs(&self, t: u32) -> Option<[DVec2; 3]> {
        let b = *self.best.get(t as usize)?;
        (b != UNREACHED).then(|| self.windows[b as usize].q.map(|q| self.frame_coords(q)))
    }
}

impl WrappedMap {
    /// The surface directions of growing r and shrinking s on triangle `t` (R_p, U_p: the map's
    /// own, unit length); `None` where the walk did not reach it.
    pub fn surface_axes(&self, scene: &Scene, t: u32) -> Option<(DVec3, DVec3)> {
        let b = *self.best.get(t as usize)?;
        if b == UNREACHED {
            return None;
        }
        let q = self.windows[b as usize].q;
        let c = scene.corners(t as usize);
        let (f1, f2) = (q[1] - q[0], q[2] - q[0]);
        let det = f1.perp_dot(f2);
        if det.abs() < 1e-300 {
            return None;
        }
        // The 3D edge combination that unfolds to each tangent axis.
        let along = |target: DVec2| {
            let alpha = target.perp_dot(f2) / det;
            let beta = f1.perp_dot(target) / det;
            ((c[1] - c[0]) * alpha + (c[2] - c[0]) * beta).normalize_or_zero()
        };
        Some((along(DVec2::X), along(DVec2::Y)))
    }
}

/// A triangle's dual basis: a point's coordinates along its two edges from corner 0.
struct Barycentric {
    origin: DVec3,
    d1: DVec3,
    d2: DVec3,
}

impl Barycentric {
    fn of(scene: &Scene, t: usize) -> Self {
        let c = scene.corners(t);
        let (e1, e2) = (c[1] - c[0], c[2] - c[0]);
        let (g11, g12, g22) = (e1.dot(e1), e1.dot(e2), e2.dot(e2));
        let det = g11 * g22 - g12 * g12;
        let inv = if det.abs() > 0.0 { 1.0 / det } else { 0.0 };
        Self {
            origin: c[0],
            d1: (e1 * g22 - e2 * g12) * inv,
            d2: (e2 * g11 - e1 * g12) * inv,
        }
    }

    fn at(&self, p: DVec3) -> (f64, f64) {
        let d = p - self.origin;
        (d.dot(self.d1), d.dot(self.d2))
    }
}

#[cfg(test)]
mod analytic_tests;
