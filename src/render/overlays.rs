//! Overlay lines for the 3D view: the frame as a rectangle in space with its view direction,
//! the swept tube's edges, and the guiding curves on the surface.

use glam::DVec3;

use super::scene_renderer::LineVertex;
use crate::engine::frame::Frame;
use crate::engine::network::guiding_curves::{Family, GuidingCurve};

const FRAME_COLOR: [f32; 4] = [1.0, 0.8, 0.1, 1.0];
const FAINT_FRAME_COLOR: [f32; 4] = [1.0, 0.8, 0.1, 0.4];
const TUBE_COLOR: [f32; 4] = [1.0, 0.8, 0.1, 0.25];
const VERTICAL_COLOR: [f32; 4] = [0.95, 0.2, 0.3, 1.0];
const HORIZONTAL_COLOR: [f32; 4] = [0.2, 0.6, 1.0, 1.0];

fn push(out: &mut Vec<LineVertex>, a: DVec3, b: DVec3, origin: DVec3, color: [f32; 4]) {
    out.push(LineVertex {
        position: (a - origin).as_vec3().to_array(),
        color,
    });
    out.push(LineVertex {
        position: (b - origin).as_vec3().to_array(),
        color,
    });
}

/// The frame as the decal meets the surface: its rectangle moved along V to `surface` (the
/// depth of the first surface hit of its centre), bright; the frame in its own plane (where its
/// handles are), the tube from it to `tube_depth` and an arrow along V, faint. Without a surface
/// the plane's rectangle is the bright one.
pub fn frame_lines(
    frame: &Frame,
    surface: Option<f64>,
    tube_depth: f64,
    origin: DVec3,
) -> Vec<LineVertex> {
    let mut out = Vec::new();
    let corners = [[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0]]
        .map(|[r, s]| frame.point_at(glam::DVec2::new(r, s)));
    let plane_color = if surface.is_some() {
        FAINT_FRAME_COLOR
    } else {
        FRAME_COLOR
    };
    for k in 0..4 {
        let (a, b) = (corners[k], corners[(k + 1) % 4]);
        push(&mut out, a, b, origin, plane_color);
        if let Some(depth) = surface {
            let along = frame.view * depth;
            push(&mut out, a + along, b + along, origin, FRAME_COLOR);
        }
        if tube_depth > 0.0 {
            push(&mut out, a, a + frame.view * tube_depth, origin, TUBE_COLOR);
        }
    }
    let arrow = frame.view * 0.25 * frame.width.min(frame.height);
    push(
        &mut out,
        frame.center,
        frame.center + arrow,
        origin,
        plane_color,
    );
    out
}

/// The guiding curves as polylines on the surface.
pub fn curve_lines(curves: &[GuidingCurve], origin: DVec3) -> Vec<LineVertex> {
    let mut out = Vec::new();
    for c in curves {
        let color = if c.family == Family::Vertical {
            VERTICAL_COLOR
        } else {
            HORIZONTAL_COLOR
        };
        for pair in c.points.windows(2) {
            push(&mut out, pair[0].point, pair[1].point, origin, color);
        }
    }
    out
}
