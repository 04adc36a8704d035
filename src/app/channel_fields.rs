//! The decal's channel images in the properties panel: base colour, normal map (with its green
//! direction and strength), ORM, emission (with its strength) and mask, each with Choose… and
//! clear buttons; an image dropped on a field goes into that field.

use eframe::egui;

use super::commands::MenuChoice;
use super::path_kind::{ImageField, PathKind};
use crate::project::{DecalSpec, NormalGreen};

fn zones_id() -> egui::Id {
    egui::Id::unique("isodecal channel drop zones")
}

/// The field under `pos`, from the rectangles the panel drew last frame.
pub fn field_at(ctx: &egui::Context, pos: Option<egui::Pos2>) -> Option<ImageField> {
    let pos = pos?;
    let zones: Vec<(ImageField, egui::Rect)> =
        ctx.data(|d| d.get_temp(zones_id())).unwrap_or_default();
    zones
        .into_iter()
        .find(|(_, r)| r.contains(pos))
        .map(|(f, _)| f)
}

/// The channel rows, editing `d`; Choose… asks for a path.
pub fn channel_fields_ui(ui: &mut egui::Ui, d: &mut DecalSpec, out: &mut Vec<MenuChoice>) {
    let mut zones = Vec::new();
    for field in ImageField::ALL {
        // A text decal's colour is its text (the Source row).
        if field == ImageField::Image && d.text.is_some() {
            continue;
        }
        let row = ui.horizontal(|ui| {
            ui.add_sized([118.0, 18.0], egui::Label::new(field.label()));
            let slot = field.slot(d);
            let name = slot.as_deref().map_or("none", |p| {
                std::path::Path::new(p)
                    .file_name()
                    .and_then(|n| n.to_str())
                    .unwrap_or(p)
            });
            let shown = ui.label(name);
            if let Some(p) = slot.as_deref() {
                shown.on_hover_text(p.to_owned());
            }
            if ui.small_button("Choose…").clicked() {
                out.push(MenuChoice::Ask(PathKind::DecalImage(field)));
            }
            if slot.is_some() && ui.small_button("Clear").clicked() {
                *slot = None;
            }
        });
        zones.push((field, row.response.rect));
        match field {
            ImageField::Normal if d.normal.is_some() => {
                ui.horizontal(|ui| {
                    ui.add_space(122.0);
                    let mut down = d.normal_green == NormalGreen::Down;
                    ui.checkbox(&mut down, "green down (DirectX)");
                    d.normal_green = if down {
                        NormalGreen::Down
                    } else {
                        NormalGreen::Up
                    };
                    ui.label("strength");
                    ui.add(
                        egui::DragValue::new(&mut d.normal_strength)
                            .speed(0.01)
                            .range(0.0..=100.0),
                    );
                });
            }
            ImageField::Emissive if d.emissive.is_some() => {
                ui.horizontal(|ui| {
                    ui.add_space(122.0);
                    ui.label("strength");
                    ui.add(
                        egui::DragValue::new(&mut d.emissive_strength)
                            .speed(0.05)
                            .range(0.0..=10_000.0),
                    );
                });
            }
            _ => {}
        }
    }
    ui.ctx()
        .data_mut(|data| data.insert_temp(zones_id(), zones));
}
