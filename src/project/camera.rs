//! The saved camera of a project: an orbit camera (pure math, no GPU).

use glam::{DMat4, DVec2, DVec3, Mat4};
use serde::{Deserialize, Serialize};

/// An orbit camera around a target point.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct OrbitCamera {
    /// The point orbited, world space.
    pub target: [f64; 3],
    /// Distance from the target.
    pub distance: f64,
    /// Rotation about the world up axis, radians.
    pub yaw: f64,
    /// Elevation, radians.
    pub pitch: f64,
    /// Vertical field of view, radians (perspective).
    pub fov_y: f64,
    /// Orthographic instead of perspective.
    pub orthographic: bool,
}

impl OrbitCamera {
    /// A camera that frames a bounding box from the front (+z), slightly above.
    pub fn framing(lo: DVec3, hi: DVec3) -> Self {
        let center = (lo + hi) * 0.5;
        let radius = ((hi - lo).length() * 0.5).max(1e-9);
        Self {
            target: center.to_array(),
            distance: radius * 2.6,
            yaw: 0.0,
            pitch: 0.25,
            fov_y: 0.7,
            orthographic: false,
        }
    }

    /// The camera moved, keeping its direction, so that a bounding box fills most of a view of
    /// `aspect` (width over height) without cutting it off on any side.
    pub fn fitted(mut self, lo: DVec3, hi: DVec3, aspect: f64) -> Self {
        let center = (lo + hi) * 0.5;
        let radius = ((hi - lo).length() * 0.5).max(1e-9);
        let half_y = self.fov_y * 0.5;
        // The narrower of the two half-angles holds the bounding sphere, with a margin.
        let half_x = (half_y.tan() * aspect.max(1e-3)).atan();
        let half = half_y.min(half_x);
        self.target = center.to_array();
        self.distance = 1.08 * radius / half.sin();
        self
    }

    /// The eye position.
    pub fn eye(&self) -> DVec3 {
        let dir = DVec3::new(
            self.yaw.sin() * self.pitch.cos(),
            self.pitch.sin(),
            self.yaw.cos() * self.pitch.cos(),
        );
        DVec3::from_array(self.target) + dir * self.distance
    }

    /// Unit direction the camera looks.
    pub fn forward(&self) -> DVec3 {
        (DVec3::from_array(self.target) - self.eye()).normalize()
    }

    /// Clip-from-world for an aspect ratio, with world coordinates taken relative to `origin`.
    pub fn clip_from_world(&self, aspect: f64, origin: DVec3) -> Mat4 {
        self.clip_from_world_f64(aspect, origin).as_mat4()
    }

    /// Where a world point shows in the view, `(x, y)` in [0,1]² from the top-left (as
    /// [`OrbitCamera::ray`] takes them); None behind the camera.
    pub fn screen_point(&self, p: DVec3, aspect: f64) -> Option<DVec2> {
        let origin = DVec3::from_array(self.target);
        let c = self.clip_from_world_f64(aspect, origin) * (p - origin).extend(1.0);
        if c.w <= 1e-12 {
            return None;
        }
        Some(DVec2::new(0.5 * (c.x / c.w + 1.0), 0.5 * (1.0 - c.y / c.w)))
    }

    fn clip_from_world_f64(&self, aspect: f64, origin: DVec3) -> DMat4 {
        let eye = self.eye() - origin;
        let target = DVec3::from_array(self.target) - origin;
        let view = DMat4::look_at_rh(eye, target, DVec3::Y);
        let near = self.distance * 0.01;
        let far = self.distance * 10.0;
        let proj = if self.orthographic {
            let h = self.distance * (self.fov_y * 0.5).tan();
            DMat4::orthographic_rh(-h * aspect, h * aspect, -h, h, near, far)
        } else {
            DMat4::perspective_rh(self.fov_y, aspect, near, far)
        };
        proj * view
    }

    /// The ray through a point of the view, `(x, y)` in [0,1]² from the top-left.
    pub fn ray(&self, x: f64, y: f64, aspect: f64) -> (DVec3, DVec3) {
        let f = self.forward();
        let right = f.cross(DVec3::Y).normalize_or(DVec3::X);
        let up = right.cross(f);
        let h = (self.fov_y * 0.5).tan();
        let (sx, sy) = ((2.0 * x - 1.0) * h * aspect, (1.0 - 2.0 * y) * h);
        if self.orthographic {
            (self.eye() + (right * sx + up * sy) * self.distance, f)
        } else {
            (self.eye(), (f + right * sx + up * sy).normalize())
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn screen_point_inverts_ray() {
        for orthographic in [false, true] {
            let mut cam =
                OrbitCamera::framing(DVec3::new(-1.0, 0.0, -2.0), DVec3::new(3.0, 2.0, 1.0));
            cam.yaw = 0.7;
            cam.pitch = -0.3;
            cam.orthographic = orthographic;
            for (x, y) in [(0.5, 0.5), (0.1, 0.8), (0.93, 0.04)] {
                let (o, d) = cam.ray(x, y, 1.6);
                let p = o + d * (0.8 * cam.distance);
                let s = cam.screen_point(p, 1.6).expect("in front");
                assert!(
                    (s.x - x).abs() < 1e-9 && (s.y - y).abs() < 1e-9,
                    "{s} vs {x},{y}"
                );
            }
            let behind = cam.eye() - cam.forward() * cam.distance;
            assert!(orthographic || cam.screen_point(behind, 1.6).is_none());
        }
    }
}
