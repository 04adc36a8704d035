//! Cameras: an orbit camera for the viewport, and the orthographic camera that looks along a
//! decal's V spanning exactly its frame (SPEC `render --along-decal`). Pure glam.

use glam::{DMat4, DVec3, Mat4};

use crate::engine::frame::Frame;

pub use crate::project::OrbitCamera;

/// Clip-from-world of the orthographic camera along a decal's V with up U, spanning its frame:
/// pixel (x, y) of a W×H image sees frame point ((x+0.5)/W, (y+0.5)/H).
pub fn along_decal(frame: &Frame, scene_diagonal: f64, origin: DVec3) -> Mat4 {
    let reach = scene_diagonal * 2.0 + frame.width + frame.height;
    let center = frame.center - origin;
    let eye = center - frame.view * reach;
    let view = DMat4::look_at_rh(eye, center, frame.up);
    let (hw, hh) = (frame.width * 0.5, frame.height * 0.5);
    let proj = DMat4::orthographic_rh(-hw, hw, -hh, hh, reach * 0.001, reach * 3.0);
    (proj * view).as_mat4()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::engine::frame::FrameSpec;
    use glam::{DVec2, Vec4Swizzles as _};

    #[test]
    fn along_decal_maps_the_frame_onto_the_image() {
        let frame = Frame::new(&FrameSpec {
            center: [1.0, 2.0, 3.0],
            view: [0.3, -0.2, -1.0],
            up: [0.0, 1.0, 0.0],
            size: [2.0, 1.0],
        })
        .expect("frame");
        let origin = DVec3::new(0.5, 0.5, 0.5);
        let m = along_decal(&frame, 10.0, origin);
        for rs in [
            DVec2::new(0.0, 0.0),
            DVec2::new(0.25, 0.75),
            DVec2::new(1.0, 1.0),
        ] {
            let p = (frame.point_at(rs) - origin).as_vec3();
            let clip = m * p.extend(1.0);
            let ndc = clip.xy() / clip.w;
            // NDC x right, y up; image y down.
            let (x, y) = (
                0.5 * (f64::from(ndc.x) + 1.0),
                0.5 * (1.0 - f64::from(ndc.y)),
            );
            assert!(
                (x - rs.x).abs() < 1e-5 && (y - rs.y).abs() < 1e-5,
                "{rs:?} -> {x} {y}"
            );
        }
    }
}
