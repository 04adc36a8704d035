//! What a decal shows: an image (its channel rows follow) or a line of text (SPEC "Text
//! decals"), its string edited in place with the bake following, its font, weight, colour and
//! alignment, and a button that gives the frame the text box's aspect.

use std::path::Path;

use eframe::egui;

use crate::engine::composite::text_layout::{TextAlign, TextDecal, font_database, layout};
use crate::project::DecalSpec;

/// The text a decal switched to Text starts with.
const FIRST_TEXT: &str = "Label";

/// The Image / Text choice and, for text, its fields; editing `d`. `folder` is the project's
/// (fonts next to it count).
pub fn source_ui(ui: &mut egui::Ui, d: &mut DecalSpec, folder: Option<&Path>) {
    ui.horizontal(|ui| {
        ui.label("Source");
        if ui.selectable_label(d.text.is_none(), "Image").clicked() && d.text.is_some() {
            d.text = None;
        }
        if ui.selectable_label(d.text.is_some(), "Text").clicked() && d.text.is_none() {
            d.image = None;
            d.text = Some(TextDecal::new(FIRST_TEXT));
        }
    });
    let Some(text) = d.text.as_mut() else { return };
    let mut fit = false;
    egui::Grid::new("text decal")
        .num_columns(2)
        .spacing([8.0, 6.0])
        .show(ui, |ui| {
            ui.label("Text");
            ui.add(egui::TextEdit::singleline(&mut text.string).desired_width(180.0));
            ui.end_row();
            ui.label("Font");
            ui.add(egui::TextEdit::singleline(&mut text.font).desired_width(180.0))
                .on_hover_text(
                    "A font family of this machine, or of a font file next to the project",
                );
            ui.end_row();
            ui.label("Weight");
            ui.add(egui::Slider::new(&mut text.weight, 100..=900).step_by(100.0));
            ui.end_row();
            ui.label("Colour");
            let [r, g, b, a] = text.colour;
            let mut c = egui::Color32::from_rgba_unmultiplied(r, g, b, a);
            if ui.color_edit_button_srgba(&mut c).changed() {
                text.colour = c.to_srgba_unmultiplied();
            }
            ui.end_row();
            ui.label("Align");
            ui.horizontal(|ui| {
                for (a, name) in [
                    (TextAlign::Left, "left"),
                    (TextAlign::Center, "center"),
                    (TextAlign::Right, "right"),
                ] {
                    ui.selectable_value(&mut text.align, a, name);
                }
            });
            ui.end_row();
            ui.label("");
            fit = ui
                .button("Frame to the text's box")
                .on_hover_text("Keeps the frame's width; its height becomes the text's")
                .clicked();
            ui.end_row();
        });
    if fit {
        fit_frame_to_text(d, folder);
    }
}

/// The frame's height set so that width over height is the text box's (the width kept); a text
/// that cannot be laid out leaves the frame as it is (the bake shows why).
pub fn fit_frame_to_text(d: &mut DecalSpec, folder: Option<&Path>) {
    let Some(text) = &d.text else { return };
    if let Ok(v) = layout(text, font_database(folder)) {
        d.size[1] = d.size[0] / v.aspect();
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_frame_takes_the_text_box_aspect() {
        let mut d = DecalSpec {
            text: Some(TextDecal::new("ACME")),
            size: [2.0, 2.0],
            ..DecalSpec::default()
        };
        fit_frame_to_text(&mut d, None);
        let v = layout(d.text.as_ref().expect("text"), font_database(None)).expect("laid out");
        assert_eq!(d.size[0], 2.0);
        assert!((d.size[0] / d.size[1] - v.aspect()).abs() < 1e-9);
        // Four capitals are wider than tall.
        assert!(d.size[1] < 1.0, "{:?}", d.size);
    }
}
