//! Frame coordinates of surface points for one bake: by projection along V (projected decals)
//! or by the log map from the anchor (wrapped decals, [`super::geodesic`]).

use glam::{DVec2, DVec3};

use super::frame::Frame;
use super::geodesic::WrappedMap;
use super::scene::Scene;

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
