//! The decal frame: a rectangle in space with an orthographic viewing direction
//! (SPEC "Frame and view").

use glam::{DVec2, DVec3};
use serde::{Deserialize, Serialize};

use super::error::{Error, Result};

/// The frame as the user gives it: center, view direction, up, size in world units.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct FrameSpec {
    /// C: the frame's center in world space.
    pub center: [f64; 3],
    /// V: the viewing direction, from the viewer toward the surface (any length).
    pub view: [f64; 3],
    /// The up vector; made orthogonal to V.
    pub up: [f64; 3],
    /// Width along R and height along U, world units.
    pub size: [f64; 2],
}

/// A validated frame with its orthonormal basis.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Frame {
    /// C, world space.
    pub center: DVec3,
    /// V, unit.
    pub view: DVec3,
    /// U, unit, orthogonal to V.
    pub up: DVec3,
    /// R = V × U.
    pub right: DVec3,
    /// w, world units.
    pub width: f64,
    /// h, world units.
    pub height: f64,
}

fn finite(v: &[f64], field: &str) -> Result<()> {
    if v.iter().all(|x| x.is_finite()) {
        Ok(())
    } else {
        Err(invalid(
            field,
            "must be finite numbers (no NaN or infinity)",
        ))
    }
}

fn invalid(field: &str, reason: &str) -> Error {
    Error::InvalidParameter {
        field: field.to_owned(),
        reason: reason.to_owned(),
    }
}

impl Frame {
    /// Validates a spec: finite numbers, a non-zero view, an up not parallel to it, positive size.
    ///
    /// # Errors
    /// [`Error::InvalidParameter`] naming `center`, `view`, `up` or `size`.
    pub fn new(spec: &FrameSpec) -> Result<Self> {
        finite(&spec.center, "center")?;
        finite(&spec.view, "view")?;
        finite(&spec.up, "up")?;
        finite(&spec.size, "size")?;
        let view =
            direction(spec.view).ok_or_else(|| invalid("view", "must not be the zero vector"))?;
        let up_in =
            direction(spec.up).ok_or_else(|| invalid("up", "must not be the zero vector"))?;
        let up_ortho = up_in - view * up_in.dot(view);
        if up_ortho.length() < 1e-6 {
            return Err(invalid("up", "must not be parallel to the view direction"));
        }
        let [width, height] = spec.size;
        if width <= 0.0 || height <= 0.0 {
            return Err(invalid(
                "size",
                "width and height must be greater than zero",
            ));
        }
        let up = up_ortho.normalize();
        Ok(Self {
            center: DVec3::from_array(spec.center),
            view,
            up,
            right: view.cross(up),
            width,
            height,
        })
    }

    /// Frame coordinates (r, s) of a world point: r to the right, s downward from the top edge.
    #[inline]
    pub fn frame_coords(&self, p: DVec3) -> DVec2 {
        let d = p - self.center;
        DVec2::new(
            d.dot(self.right) / self.width + 0.5,
            0.5 - d.dot(self.up) / self.height,
        )
    }

    /// Depth of a world point along V, measured from the frame's plane.
    #[inline]
    pub fn depth(&self, p: DVec3) -> f64 {
        (p - self.center).dot(self.view)
    }

    /// The world point on the frame's plane with frame coordinates (r, s).
    pub fn point_at(&self, rs: DVec2) -> DVec3 {
        self.center
            + self.right * ((rs.x - 0.5) * self.width)
            + self.up * ((0.5 - rs.y) * self.height)
    }
}

/// Whether frame coordinates lie in the frame, [0,1]².
#[inline]
pub fn inside_frame(rs: DVec2) -> bool {
    (0.0..=1.0).contains(&rs.x) && (0.0..=1.0).contains(&rs.y)
}

/// The unit vector along `v`, scaled first so that no length overflows or underflows
/// (`1e200, 0, -1e200` is the direction of `1, 0, -1`); `None` for the zero vector.
fn direction(v: [f64; 3]) -> Option<DVec3> {
    let v = DVec3::from_array(v);
    let scale = v.abs().max_element();
    (scale > 0.0 && scale.is_finite()).then(|| (v / scale).normalize())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn spec(view: [f64; 3], up: [f64; 3], size: [f64; 2]) -> FrameSpec {
        FrameSpec {
            center: [0.0; 3],
            view,
            up,
            size,
        }
    }

    #[test]
    fn spec_convention_right_is_v_cross_u() {
        let f = Frame::new(&spec([0.0, 0.0, -1.0], [0.0, 1.0, 0.0], [2.0, 1.0])).expect("valid");
        assert!((f.right - DVec3::X).length() < 1e-15);
        // The top-left corner of the decal is at C - R w/2 + U h/2.
        let tl = f.frame_coords(DVec3::new(-1.0, 0.5, 0.0));
        assert!(tl.length() < 1e-15);
        assert!(
            (f.frame_coords(f.point_at(DVec2::new(0.3, 0.8))) - DVec2::new(0.3, 0.8)).length()
                < 1e-12
        );
    }

    #[test]
    fn rejects_degenerate_frames() {
        assert!(Frame::new(&spec([0.0, 1.0, 0.0], [0.0, 2.0, 0.0], [1.0, 1.0])).is_err());
        assert!(Frame::new(&spec([0.0, 0.0, 1.0], [0.0, 1.0, 0.0], [0.0, 1.0])).is_err());
        assert!(Frame::new(&spec([0.0, 0.0, 1.0], [0.0, 1.0, 0.0], [1.0, -1.0])).is_err());
        assert!(Frame::new(&spec([f64::NAN, 0.0, 1.0], [0.0, 1.0, 0.0], [1.0, 1.0])).is_err());
        assert!(Frame::new(&spec([0.0, 0.0, 0.0], [0.0, 1.0, 0.0], [1.0, 1.0])).is_err());
    }

    #[test]
    fn huge_and_tiny_vectors_keep_their_direction() {
        let plain =
            Frame::new(&spec([1.0, 0.0, -1.0], [0.0, 1.0, 0.0], [1.0, 1.0])).expect("frame");
        for k in [1e200, 1e-200] {
            let f = Frame::new(&spec([k, 0.0, -k], [0.0, k, 0.0], [1.0, 1.0])).expect("frame");
            assert!((f.view - plain.view).length() < 1e-15 && (f.up - plain.up).length() < 1e-15);
        }
    }
}
