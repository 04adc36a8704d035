//! Where a click or a key puts the frame: pure functions from a decal and the scene to the
//! decal's new parameters.

use glam::DVec3;

use crate::engine::frame::Frame;
use crate::engine::pipeline::PreparedScene;
use crate::project::DecalSpec;

/// How far an arrow key nudges the frame, in frame widths or heights.
pub const NUDGE: f64 = 0.02;

/// `decal` put where the ray from `origin` along `dir` meets the model, looking straight at the
/// surface there (V along the inward normal, up kept upright) or, with `along_camera`, along
/// the ray; `None` where the ray misses.
pub fn placed(
    decal: &DecalSpec,
    prepared: &PreparedScene,
    origin: DVec3,
    dir: DVec3,
    along_camera: bool,
) -> Option<DecalSpec> {
    let (t, tri) = prepared.bvh.first_hit(origin, dir)?;
    let hit = origin + dir * t;
    let [a, b, c] = prepared.scene.corners(tri as usize);
    let mut normal = (b - a).cross(c - a).normalize_or_zero();
    if normal.dot(dir) > 0.0 {
        normal = -normal;
    }
    let view = if along_camera {
        dir.normalize()
    } else {
        -normal
    };
    let up = if view.y.abs() > 0.95 {
        DVec3::Z
    } else {
        DVec3::Y
    };
    let standoff = 0.5 * decal.size[0].max(decal.size[1]);
    let mut d = decal.clone();
    d.center = (hit - view * standoff).to_array();
    d.view = view.to_array();
    d.up = up.to_array();
    Some(d)
}

/// `decal` moved in its frame's plane by `dx` widths and `dy` heights of [`NUDGE`].
pub fn nudged(decal: &DecalSpec, frame: &Frame, dx: f64, dy: f64) -> DecalSpec {
    let c = frame.center
        + frame.right * (dx * NUDGE * frame.width)
        + frame.up * (dy * NUDGE * frame.height);
    let mut d = decal.clone();
    d.center = c.to_array();
    d
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_click_faces_the_surface_and_a_nudge_moves_in_the_plane() {
        let scene = crate::assets_gen::wineglass::scene(64, 48, 64);
        let prepared = PreparedScene::new(scene);
        let decal = crate::assets_gen::default_project().decals[0].clone();
        let from = DVec3::new(0.0, 1.0, 10.0);
        let d = placed(&decal, &prepared, from, DVec3::NEG_Z, false).expect("hits the glass");
        let v = DVec3::from_array(d.view);
        assert!((v.length() - 1.0).abs() < 1e-12 && v.z < -0.5, "{v:?}");
        assert!(placed(&decal, &prepared, from, DVec3::Z, false).is_none());
        let frame = Frame::new(&d.frame_spec()).expect("frame");
        let n = nudged(&d, &frame, 1.0, 0.0);
        let moved = DVec3::from_array(n.center) - DVec3::from_array(d.center);
        assert!((moved.length() - NUDGE * frame.width).abs() < 1e-12);
        assert!(moved.dot(frame.view).abs() < 1e-12);
    }
}
