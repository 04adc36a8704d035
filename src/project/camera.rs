//! The saved camera of a project: an orbit camera (pure math, no GPU).

use glam::{DMat4, DVec3, Mat4};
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
        (proj * view).as_mat4()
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
