//! Frame coordinates of surface points for one bake: by projection along V (projected decals)
//! or by the log map from the anchor (wrapped decals, [`super::geodesic`]).

use glam::{DVec2, DVec3};
use rayon::prelude::*;

use super::frame::Frame;
use super::geodesic::WrappedMap;
use super::scene::Scene;

/// A triangle whose unit normal meets V with a cosine below this (89.9994°) is seen edge-on.
pub const EDGE_ON_COSINE: f64 = 1e-5;

/// How one bake finds (r, s) on the surface.
#[derive(Clone, Copy)]
pub struct FrameMap<'a> {
    /// The frame (its depth along V serves both mappings).
    pub frame: &'a Frame,
    /// The wrapped map, for a wrapped decal.
    pub wrapped: Option<&'a WrappedMap>,
}

impl<'a> FrameMap<'a> {
    /// The projection along the frame's view.
    pub fn projected(frame: &'a Frame) -> Self {
        Self {
            frame,
            wrapped: None,
        }
    }

    /// Frame coordinates of triangle `t`'s corners, affine across it; `None` where a wrapped
    /// map did not reach it.
    #[inline]
    pub fn corners(&self, scene: &Scene, t: usize) -> Option<[DVec2; 3]> {
        match self.wrapped {
            None => Some(scene.corners(t).map(|p| self.frame.frame_coords(p))),
            Some(w) => w.corner_rs(t as u32),
        }
    }

    /// Whether a projected frame sees triangle `t` edge-on (its plane along V, to
    /// [`EDGE_ON_COSINE`]): every point of it projects onto one line of the frame, so the decal
    /// would smear one row of its image across it. A wrapped decal lies along the surface and
    /// sees nothing edge-on.
    pub fn edge_on(&self, scene: &Scene, t: usize) -> bool {
        if self.wrapped.is_some() {
            return false;
        }
        let c = scene.corners(t);
        let n = (c[1] - c[0]).cross(c[2] - c[0]);
        let len = n.length();
        len > 0.0 && n.dot(self.frame.view).abs() < EDGE_ON_COSINE * len
    }

    /// Whether some triangle inside the frame is seen edge-on (asked when none takes the
    /// decal, to say why).
    pub fn sees_edge_on(&self, scene: &Scene) -> bool {
        (0..scene.triangles.len())
            .into_par_iter()
            .any(|t| self.edge_on(scene, t) && self.reaches(scene, t, 0.0))
    }

    /// Whether triangle `t`'s box in frame coordinates meets the frame widened by `margin`
    /// (frame fractions) each way; `false` where the map did not reach it.
    pub fn reaches(&self, scene: &Scene, t: usize, margin: f64) -> bool {
        let (lo, hi) = (-margin, 1.0 + margin);
        self.corners(scene, t).is_some_and(|rs| {
            let (mn, mx) = (rs[0].min(rs[1]).min(rs[2]), rs[0].max(rs[1]).max(rs[2]));
            mx.x >= lo && mn.x <= hi && mx.y >= lo && mn.y <= hi
        })
    }

    /// Exact frame coordinates of `p`, a point of triangle `t` (for a wrapped decal its log map,
    /// the nearest of the windows that reach it); `None` where the map did not reach it.
    #[inline]
    pub fn at(&self, scene: &Scene, t: u32, p: DVec3) -> Option<DVec2> {
        match self.wrapped {
            None => Some(self.frame.frame_coords(p)),
            Some(w) => w.point_rs(scene, t, p),
        }
    }
}
