//! The decal's mirrored twin (SPEC "Mirrored twin"): off, or a plane — x, y or z through the
//! model's centre, or typed — and whether the twin is a true mirror image.

use eframe::egui;
use glam::DVec3;

use crate::project::{DecalSpec, MirrorPlane};

/// How the plane is chosen.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum PlaneChoice {
    Off,
    Axis(usize),
    Typed,
}

impl PlaneChoice {
    const ALL: [Self; 5] = [
        Self::Off,
        Self::Axis(0),
        Self::Axis(1),
        Self::Axis(2),
        Self::Typed,
    ];

    fn name(self) -> &'static str {
        match self {
            Self::Off => "no mirror",
            Self::Axis(0) => "x plane",
            Self::Axis(1) => "y plane",
            Self::Axis(_) => "z plane",
            Self::Typed => "typed plane",
        }
    }

    /// The choice `mirror` reads as, the axis planes through `centre`.
    fn of(mirror: Option<MirrorPlane>, centre: DVec3) -> Self {
        let Some(m) = mirror else { return Self::Off };
        (0..3)
            .find(|&k| axis_plane(k, centre) == m)
            .map_or(Self::Typed, Self::Axis)
    }
}

/// The plane across axis `k` through `centre`.
fn axis_plane(k: usize, centre: DVec3) -> MirrorPlane {
    let mut normal = [0.0; 3];
    normal[k] = 1.0;
    MirrorPlane {
        normal,
        offset: centre[k],
    }
}

/// The mirror row, editing `d`; `centre` is the model's (where the axis planes pass).
pub fn mirror_ui(ui: &mut egui::Ui, d: &mut DecalSpec, centre: DVec3) {
    // Typed stays chosen while the typed plane happens to be an axis plane.
    let typed_id = egui::Id::unique("isodecal mirror typed");
    let typed: bool = ui.ctx().data(|m| m.get_temp(typed_id)).unwrap_or(false);
    let now = match PlaneChoice::of(d.mirror, centre) {
        PlaneChoice::Axis(_) if typed => PlaneChoice::Typed,
        c => c,
    };
    ui.vertical(|ui| {
        ui.horizontal(|ui| {
            let mut chosen = now;
            egui::ComboBox::from_id_salt("mirror plane")
                .selected_text(now.name())
                .show_ui(ui, |ui| {
                    for c in PlaneChoice::ALL {
                        ui.selectable_value(&mut chosen, c, c.name());
                    }
                })
                .response
                .on_hover_text("A twin reflected across the plane, moving with this decal");
            if chosen != now {
                d.mirror = match chosen {
                    PlaneChoice::Off => None,
                    PlaneChoice::Axis(k) => Some(axis_plane(k, centre)),
                    PlaneChoice::Typed => d.mirror.or(Some(axis_plane(0, centre))),
                };
                let typed = chosen == PlaneChoice::Typed;
                ui.ctx().data_mut(|m| m.insert_temp(typed_id, typed));
            }
            if d.mirror.is_some() {
                ui.checkbox(&mut d.mirror_image, "mirror image")
                    .on_hover_text(
                        "Flip the twin's picture too (else its text reads as the decal's)",
                    );
            }
        });
        let typed = ui.ctx().data(|m| m.get_temp(typed_id)).unwrap_or(false)
            || PlaneChoice::of(d.mirror, centre) == PlaneChoice::Typed;
        if typed && let Some(m) = d.mirror.as_mut() {
            ui.horizontal(|ui| {
                ui.label("normal");
                for c in &mut m.normal {
                    ui.add(egui::DragValue::new(c).speed(0.01).max_decimals(3));
                }
                ui.label("offset");
                ui.add(
                    egui::DragValue::new(&mut m.offset)
                        .speed(0.01)
                        .max_decimals(3),
                );
            });
        }
    });
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn axis_planes_pass_through_the_centre_and_read_back_as_chosen() {
        let centre = DVec3::new(0.5, -2.0, 3.0);
        let y = axis_plane(1, centre);
        assert_eq!(y.normal, [0.0, 1.0, 0.0]);
        assert_eq!(y.offset, -2.0);
        assert_eq!(PlaneChoice::of(Some(y), centre), PlaneChoice::Axis(1));
        let moved = MirrorPlane { offset: 1.0, ..y };
        assert_eq!(PlaneChoice::of(Some(moved), centre), PlaneChoice::Typed);
        assert_eq!(PlaneChoice::of(None, centre), PlaneChoice::Off);
    }
}
