//! Mirrored twins (SPEC "Mirrored twin"): a decal reflected across a plane, its center, view and
//! up the reflections of the decal's own, so that its right is V' × U' and it reads unmirrored
//! from the reflected view, as a livery's text does on both sides of a car.

use glam::DVec3;
use serde::{Deserialize, Serialize};

use super::DecalSpec;
use crate::engine::error::{Error, Result};

/// The plane `x · normal = offset` a twin is reflected across (`normal` of any length).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct MirrorPlane {
    /// The plane's normal, world space.
    pub normal: [f64; 3],
    /// Where the plane lies along the normal (its unit length), world units.
    #[serde(default)]
    pub offset: f64,
}

/// Suffix of a twin's name, in reports and file names.
pub const TWIN_SUFFIX: &str = "-mirror";

impl MirrorPlane {
    /// The plane's unit normal.
    ///
    /// # Errors
    /// [`Error::InvalidParameter`] naming `mirror` for a zero or non-finite normal or offset.
    pub fn unit_normal(&self) -> Result<DVec3> {
        let n = DVec3::from_array(self.normal);
        let bad = |reason: &str| Error::InvalidParameter {
            field: "mirror".into(),
            reason: reason.into(),
        };
        if !n.is_finite() || !self.offset.is_finite() {
            return Err(bad("the plane's normal and offset must be finite numbers"));
        }
        let scale = n.abs().max_element();
        if scale == 0.0 {
            return Err(bad("the plane's normal must not be the zero vector"));
        }
        Ok((n / scale).normalize())
    }

    fn point(n: DVec3, offset: f64, p: DVec3) -> DVec3 {
        p - 2.0 * (p.dot(n) - offset) * n
    }

    fn direction(n: DVec3, v: DVec3) -> DVec3 {
        v - 2.0 * v.dot(n) * n
    }
}

/// The twin `d`'s `mirror` adds (none without one): every parameter of `d` but its name, center,
/// view and up, which are reflected, and without a mirror of its own. Whether its image is
/// flipped as well is `d.mirror_image`.
///
/// # Errors
/// As [`MirrorPlane::unit_normal`].
pub fn twin(d: &DecalSpec) -> Result<Option<DecalSpec>> {
    let Some(plane) = d.mirror else {
        return Ok(None);
    };
    let n = plane.unit_normal()?;
    let reflect = |v: [f64; 3]| MirrorPlane::direction(n, DVec3::from_array(v)).to_array();
    Ok(Some(DecalSpec {
        name: format!("{}{TWIN_SUFFIX}", d.name),
        center: MirrorPlane::point(n, plane.offset, DVec3::from_array(d.center)).to_array(),
        view: reflect(d.view),
        up: reflect(d.up),
        mirror: None,
        mirror_image: false,
        ..d.clone()
    }))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::engine::frame::Frame;

    #[test]
    fn the_twin_reads_unmirrored_from_the_reflected_view() {
        let d = DecalSpec {
            name: "emblem".into(),
            center: [1.0, 0.5, 0.2],
            view: [-1.0, 0.0, 0.0],
            up: [0.0, 1.0, 0.0],
            mirror: Some(MirrorPlane {
                normal: [2.0, 0.0, 0.0],
                offset: 0.25,
            }),
            ..DecalSpec::default()
        };
        let t = twin(&d).expect("valid").expect("a twin");
        assert_eq!(t.name, "emblem-mirror");
        assert_eq!(t.center, [-0.5, 0.5, 0.2]);
        assert_eq!(t.view, [1.0, 0.0, 0.0]);
        assert_eq!(t.mirror, None);
        let (f, g) = (
            Frame::new(&d.frame_spec()).expect("frame"),
            Frame::new(&t.frame_spec()).expect("frame"),
        );
        // Each frame's right is its V × U, so the twin's right is the reflection of the
        // decal's negated (a reflection flips handedness): here R = −z reflects to −z.
        assert!((f.right - DVec3::NEG_Z).length() < 1e-12);
        assert!((g.right - DVec3::Z).length() < 1e-12);
    }

    #[test]
    fn a_zero_plane_is_refused_by_name() {
        let d = DecalSpec {
            mirror: Some(MirrorPlane {
                normal: [0.0; 3],
                offset: 0.0,
            }),
            ..DecalSpec::default()
        };
        let e = twin(&d).expect_err("zero normal").to_string();
        assert!(e.contains("mirror"), "{e}");
        assert!(twin(&DecalSpec::default()).expect("no mirror").is_none());
    }
}
