//! The frame's size and turn in the properties panel: width and height with an aspect lock,
//! checked as they are typed (a size that is not positive is refused with a line saying so,
//! never baked), and the rotation about V in degrees.

use eframe::egui;
use glam::DVec3;

use super::placement::{rotation_about_view, up_at_rotation};
use crate::project::DecalSpec;

/// How long a refused value's message stays, seconds.
const MESSAGE_S: f64 = 4.0;

fn message_id() -> egui::Id {
    egui::Id::unique("isodecal frame field message")
}

/// Width and height, editing `d.size`; with `lock`, one follows the other. A size that is not
/// positive leaves `d.size` as it was and shows why for a few seconds. Returns whether the lock
/// was toggled.
pub fn size_ui(ui: &mut egui::Ui, d: &mut DecalSpec, lock: &mut bool) -> bool {
    let before = d.size;
    let mut size = d.size;
    let mut toggled = false;
    ui.horizontal(|ui| {
        for c in &mut size {
            ui.add(
                egui::DragValue::new(c)
                    .speed(0.01)
                    .range(-1e9..=1e9)
                    .max_decimals(3),
            );
        }
        toggled = ui
            .toggle_value(lock, "lock aspect")
            .on_hover_text("Width and height keep their ratio")
            .changed();
    });
    if size != before {
        if size.iter().any(|&v| !(v.is_finite() && v > 0.0)) {
            refuse(ui, "Width and height must be greater than 0");
        } else {
            if *lock {
                let ratio = before[1] / before[0].max(1e-12);
                if size[0] != before[0] {
                    size[1] = size[0] * ratio;
                } else {
                    size[0] = size[1] / ratio.max(1e-12);
                }
            }
            d.size = size;
        }
    }
    let shown: Option<(f64, String)> = ui.ctx().data(|m| m.get_temp(message_id()));
    if let Some((at, text)) = shown
        && ui.input(|i| i.time) - at < MESSAGE_S
    {
        ui.end_row();
        ui.label("");
        ui.colored_label(ui.visuals().error_fg_color, text);
    }
    toggled
}

/// Shows why an edit was refused, under the size fields, for a few seconds.
pub fn refuse(ui: &egui::Ui, text: &str) {
    let now = ui.input(|i| i.time);
    ui.ctx()
        .data_mut(|m| m.insert_temp(message_id(), (now, text.to_owned())));
    // Shown at once, and gone when its time is up.
    ui.ctx().request_repaint();
    ui.ctx()
        .request_repaint_after(std::time::Duration::from_secs_f64(MESSAGE_S + 0.1));
}

/// The frame fields of `edited` checked as a whole (a zero View, an Up along it): where they
/// make no frame, the message says why and `edited` takes `before`'s frame back, so nothing
/// invalid is baked.
pub fn keep_valid_frame(ui: &egui::Ui, edited: &mut DecalSpec, before: &DecalSpec) {
    if let Err(crate::engine::Error::InvalidParameter { field, reason }) =
        crate::engine::frame::Frame::new(&edited.frame_spec())
    {
        let field = match field.as_str() {
            "view" => "View",
            "up" => "Up",
            "center" => "Center",
            _ => "Width and height",
        };
        refuse(ui, &format!("{field} {reason}"));
        edited.center = before.center;
        edited.view = before.view;
        edited.up = before.up;
        edited.size = before.size;
    }
}

/// The rotation about V in degrees, editing `d.up` (counter-clockwise as the viewer sees it).
pub fn rotation_ui(ui: &mut egui::Ui, d: &mut DecalSpec) {
    let v = DVec3::from_array(d.view);
    let mut degrees = rotation_about_view(v, DVec3::from_array(d.up)).to_degrees();
    let r = ui.add(
        egui::DragValue::new(&mut degrees)
            .speed(0.5)
            .range(-180.0..=180.0)
            .suffix("°")
            .max_decimals(1),
    );
    if r.changed() {
        d.up = up_at_rotation(v, degrees.to_radians()).to_array();
    }
}
