//! On-view handles of the decal frame: its four corners resize it about its center, a knob
//! above its top edge turns it about V. A dragged handle follows the pointer's ray where it meets
//! the frame's plane, so the frame stays where it is in depth.

use glam::{DVec2, DVec3};

use crate::engine::frame::Frame;
use crate::project::DecalSpec;

/// A handle of the frame.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum FrameHandle {
    /// A corner, in the order top-left, top-right, bottom-right, bottom-left.
    Corner(usize),
    /// The rotation knob above the top edge.
    Rotate,
}

/// Frame coordinates of the corners (r right, s down from the top edge).
const CORNERS: [[f64; 2]; 4] = [[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0]];
/// The knob sits this far above the top edge, in frame heights.
const KNOB_ABOVE: f64 = 0.18;
/// Smallest size a corner drag leaves, in parts of the frame's larger side before the drag.
const MIN_SIZE: f64 = 1e-3;

impl FrameHandle {
    /// Every handle.
    pub const ALL: [FrameHandle; 5] = [
        FrameHandle::Corner(0),
        FrameHandle::Corner(1),
        FrameHandle::Corner(2),
        FrameHandle::Corner(3),
        FrameHandle::Rotate,
    ];

    /// Where the handle sits, world space.
    pub fn position(self, frame: &Frame) -> DVec3 {
        let rs = match self {
            FrameHandle::Corner(k) => CORNERS[k % 4],
            FrameHandle::Rotate => [0.5, -KNOB_ABOVE],
        };
        frame.point_at(DVec2::from_array(rs))
    }
}

/// The handle nearest `pointer` within `radius`, with `to_screen` placing world points in the
/// same units as `pointer` (None behind the camera).
pub fn hit(
    frame: &Frame,
    to_screen: impl Fn(DVec3) -> Option<DVec2>,
    pointer: DVec2,
    radius: f64,
) -> Option<FrameHandle> {
    FrameHandle::ALL
        .into_iter()
        .filter_map(|h| Some((h, to_screen(h.position(frame))?.distance(pointer))))
        .filter(|&(_, d)| d <= radius)
        .min_by(|a, b| a.1.total_cmp(&b.1))
        .map(|(h, _)| h)
}

/// Where a ray meets the frame's plane (None when it runs along it).
fn on_plane(frame: &Frame, origin: DVec3, dir: DVec3) -> Option<DVec3> {
    let along = dir.dot(frame.view);
    if along.abs() < 1e-9 * dir.length().max(1e-300) {
        return None;
    }
    let t = (frame.center - origin).dot(frame.view) / along;
    Some(origin + dir * t)
}

/// Moves `handle` of the decal to where the ray `origin + t·dir` meets its frame's plane:
/// a corner sets the size (symmetric about the center; with `lock_aspect`, scaled as a whole by
/// the larger of the pointer's two reaches, so width : height stays), the knob sets the up
/// direction. Returns whether the decal changed.
pub fn drag(
    handle: FrameHandle,
    frame: &Frame,
    decal: &mut DecalSpec,
    origin: DVec3,
    dir: DVec3,
    lock_aspect: bool,
) -> bool {
    let Some(p) = on_plane(frame, origin, dir) else {
        return false;
    };
    let d = p - frame.center;
    match handle {
        FrameHandle::Corner(_) => {
            let min = MIN_SIZE * frame.width.max(frame.height);
            let reach = [2.0 * d.dot(frame.right).abs(), 2.0 * d.dot(frame.up).abs()];
            let size = if lock_aspect {
                let scale = (reach[0] / frame.width).max(reach[1] / frame.height);
                let scale = scale.max(min / frame.width.min(frame.height));
                [frame.width * scale, frame.height * scale]
            } else {
                reach.map(|r| r.max(min))
            };
            let changed = size != decal.size;
            decal.size = size;
            changed
        }
        FrameHandle::Rotate => {
            let in_plane = d - frame.view * d.dot(frame.view);
            if in_plane.length() <= 1e-9 * frame.width.max(frame.height) {
                return false;
            }
            decal.up = in_plane.normalize().to_array();
            true
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::assets_gen::default_project;

    fn setup() -> (DecalSpec, Frame) {
        let decal = default_project().decals[0].clone();
        let frame = Frame::new(&decal.frame_spec()).expect("frame");
        (decal, frame)
    }

    #[test]
    fn corner_drag_sets_the_size_about_the_center() {
        let (mut decal, frame) = setup();
        let target = frame.center + frame.right * 0.8 + frame.up * 0.3;
        // A ray along V from in front of the frame, through the target.
        let origin = target - frame.view * 2.0;
        assert!(drag(
            FrameHandle::Corner(1),
            &frame,
            &mut decal,
            origin,
            frame.view,
            false
        ));
        assert!((decal.size[0] - 1.6).abs() < 1e-12, "{:?}", decal.size);
        assert!((decal.size[1] - 0.6).abs() < 1e-12, "{:?}", decal.size);
        // The new frame's top-right corner is where the pointer is.
        let moved = Frame::new(&decal.frame_spec()).expect("frame");
        let corner = FrameHandle::Corner(1).position(&moved);
        assert!(corner.distance(target) < 1e-12);
    }

    #[test]
    fn knob_drag_turns_the_frame_about_v() {
        let (mut decal, frame) = setup();
        // An oblique ray through a point to the right of the center: a quarter turn clockwise.
        let target = frame.center + frame.right * 0.5;
        let dir = (frame.view + frame.up * 0.3).normalize();
        assert!(drag(
            FrameHandle::Rotate,
            &frame,
            &mut decal,
            target - dir * 3.0,
            dir,
            false
        ));
        let turned = Frame::new(&decal.frame_spec()).expect("frame");
        assert!(turned.up.distance(frame.right) < 1e-12);
        assert!(turned.view.distance(frame.view) < 1e-12);
        assert!((turned.width - frame.width).abs() < 1e-12);
    }

    #[test]
    fn hit_finds_the_nearest_handle_within_the_radius() {
        let (_, frame) = setup();
        // Screen = the frame's own coordinates, in units of its width.
        let to_screen = |p: DVec3| Some(frame.frame_coords(p));
        let near_corner = DVec2::new(1.02, 0.99);
        assert_eq!(
            hit(&frame, to_screen, near_corner, 0.05),
            Some(FrameHandle::Corner(2))
        );
        assert_eq!(
            hit(&frame, to_screen, DVec2::new(0.5, -0.17), 0.05),
            Some(FrameHandle::Rotate)
        );
        assert_eq!(hit(&frame, to_screen, DVec2::new(0.5, 0.5), 0.05), None);
    }

    /// With *lock aspect*, corner drags keep width : height whatever the pointer's path (two
    /// drags off the diagonal used to take a 1.34 frame to 2.09 and then 1.50).
    #[test]
    fn corner_drags_keep_the_aspect_when_it_is_locked() {
        let (mut decal, _) = setup();
        decal.size = [1.34, 1.0];
        for (x, y) in [(1.2, 0.3), (0.4, 0.9), (2.0, 2.0)] {
            let frame = Frame::new(&decal.frame_spec()).expect("frame");
            let target = frame.center + frame.right * x + frame.up * y;
            assert!(drag(
                FrameHandle::Corner(1),
                &frame,
                &mut decal,
                target - frame.view * 2.0,
                frame.view,
                true
            ));
            let aspect = decal.size[0] / decal.size[1];
            assert!((aspect - 1.34).abs() < 1e-9, "{:?}", decal.size);
            // The pointer's larger reach sets the size: the corner is at or beyond it.
            assert!(decal.size[0] >= 2.0 * x - 1e-9 && decal.size[1] >= 2.0 * y - 1e-9);
        }
    }
}
