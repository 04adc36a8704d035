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

/// The key light: the direction it travels, from a view looking along `forward` with `up`,
/// turned `azimuth` degrees to the viewer's left and `elevation` degrees above (0, 0: a
/// headlight). The relief of a normal map shows under a light from the side.
pub fn key_light(forward: DVec3, up: DVec3, azimuth: f64, elevation: f64) -> glam::Vec3 {
    let f = forward.normalize_or_zero();
    let right = f.cross(up).normalize_or_zero();
    let true_up = right.cross(f);
    let (a, e) = (azimuth.to_radians(), elevation.to_radians());
    // Where the light sits, seen from the scene: toward the viewer, turned left and up.
    let toward = -f * (a.cos() * e.cos()) - right * (a.sin() * e.cos()) + true_up * e.sin();
    (-toward).normalize_or_zero().as_vec3()
}

/// The key light's default place: 30° to the left of the view and 35° above it.
pub const DEFAULT_LIGHT: (f64, f64) = (30.0, 35.0);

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
