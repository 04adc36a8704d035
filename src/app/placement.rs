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
    // The decal keeps its turn about V: the same angle from upright about the new view.
    let turn = rotation_about_view(DVec3::from_array(decal.view), DVec3::from_array(decal.up));
    let up = up_at_rotation(view, turn);
    let standoff = 0.5 * decal.size[0].max(decal.size[1]);
    let mut d = decal.clone();
    d.center = (hit - view * standoff).to_array();
    d.view = view.to_array();
    d.up = up.to_array();
    Some(d)
}

/// The up direction a decal looking along `view` has at rotation 0: the world's up (z where
/// V is vertical) made perpendicular to V.
pub fn upright(view: DVec3) -> DVec3 {
    let reference = if view.y.abs() > 0.95 {
        DVec3::Z
    } else {
        DVec3::Y
    };
    (reference - view * reference.dot(view)).normalize_or(DVec3::Y)
}

/// How far `up` is turned about `view` from [`upright`], radians, counter-clockwise as the
/// viewer sees it (the properties' Rotation).
pub fn rotation_about_view(view: DVec3, up: DVec3) -> f64 {
    let v = view.normalize_or(DVec3::NEG_Z);
    let up0 = upright(v);
    let up = (up - v * up.dot(v)).normalize_or(up0);
    // Seen along V, counter-clockwise turns go from up0 toward −R = −(V × up0).
    let left = -v.cross(up0);
    up.dot(left).atan2(up.dot(up0))
}

/// The up direction turned `angle` radians about `view` from [`upright`].
pub fn up_at_rotation(view: DVec3, angle: f64) -> DVec3 {
    let v = view.normalize_or(DVec3::NEG_Z);
    let up0 = upright(v);
    let left = -v.cross(up0);
    up0 * angle.cos() + left * angle.sin()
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

    #[test]
    fn upright_is_perpendicular_to_the_view_and_points_up() {
        let v = DVec3::new(0.3, -0.2, -1.0).normalize();
        let u = upright(v);
        assert!(u.dot(v).abs() < 1e-12 && u.y > 0.9);
    }

    /// A decal turned 20° about its view keeps 20° when it is moved across the surface to where
    /// the surface faces another way (the Shift-drag).
    #[test]
    fn a_turned_decal_keeps_its_turn_when_placed_elsewhere() {
        let prepared = PreparedScene::new(crate::assets_gen::wineglass::scene(64, 48, 64));
        let mut decal = crate::assets_gen::default_project().decals[0].clone();
        let turn = 20f64.to_radians();
        decal.up = up_at_rotation(DVec3::from_array(decal.view), turn).to_array();
        // Onto the bowl's side, seen from the right and above.
        let from = DVec3::new(10.0, 3.0, 3.0);
        let dir = (DVec3::new(0.0, 1.3, 0.0) - from).normalize();
        let moved = placed(&decal, &prepared, from, dir, false).expect("hits the glass");
        let (v, up) = (DVec3::from_array(moved.view), DVec3::from_array(moved.up));
        assert!(
            v.dot(DVec3::from_array(decal.view)) < 0.9,
            "the view changed: {v:?}"
        );
        let kept = rotation_about_view(v, up).to_degrees();
        assert!((kept - 20.0).abs() < 1e-9, "{kept}°");
        assert!(up.dot(v).abs() < 1e-12);
    }
}
