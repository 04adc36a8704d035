//! The left panel: the decal list, the selected decal's parameters, its network and error, the
//! texture-space offer and the last bake's warnings. Reads the state, emits commands.

use eframe::egui;
use glam::DVec3;

use super::channel_fields::channel_fields_ui;
use super::commands::AppCommand;
use super::commands::MenuChoice;
use super::decal_list;
use super::editor_state::EditorState;
use super::gpu_views::current_bake;
use super::mirror_fields::mirror_ui;
use super::quality::Quality;
use super::receiver_fields::{parts_under, receivers_ui};
use super::source_fields::source_ui;
use super::view_settings::Overlay;
use crate::bake::{BakeWarning, materials_needing_layout};
use crate::engine::geodesic::Mapping;
use crate::engine::network::NetworkSpec;
use crate::engine::pipeline::Method;
use crate::project::DecalSpec;

/// How the editor asks for a unique layout, for warnings that need one.
const UNIQUE_LAYOUT_REMEDY: &str = " (Texture space: Give … a unique layout)";

/// The panel; what the user asked for.
pub fn properties_ui(ui: &mut egui::Ui, state: &EditorState) -> Vec<MenuChoice> {
    let mut commands = Vec::new();
    let mut asks = Vec::new();
    egui::ScrollArea::vertical().show(ui, |ui| {
        if let Some(action) = decal_list::list_ui(ui, &state.doc.project, state.doc.selected) {
            commands.push(AppCommand::List(action));
        }
        ui.separator();
        ui.heading("Decal");
        let Some(decal) = state.doc.decal() else {
            ui.label("The project has no decal");
            return;
        };
        let mut d = decal.clone();
        let mut heat = state.view.heat;
        let mut limits = state.view.limits;
        let mut lock = state.view.lock_aspect;
        decal_grid_ui(ui, state, &mut d, &mut heat, &mut limits, &mut lock);
        super::frame_fields::keep_valid_frame(ui, &mut d, decal);
        if lock != state.view.lock_aspect {
            commands.push(AppCommand::LockAspect(lock));
        }
        ui.label(egui::RichText::new("Channels").strong());
        source_ui(ui, &mut d, state.doc.path.parent());
        channel_fields_ui(ui, &mut d, &mut asks);
        if let Some(model) = &state.shown.model {
            let under = state
                .doc
                .frame()
                .map(|f| parts_under(model, &f))
                .unwrap_or_default();
            receivers_ui(ui, &mut d, model, &under);
        }
        if d != *decal {
            commands.push(AppCommand::EditDecal {
                index: state.doc.selected,
                decal: Box::new(d),
            });
        }
        for (overlay, on) in [(Overlay::Heat, heat), (Overlay::Limits, limits)] {
            if on != state.view.shows(overlay) {
                commands.push(AppCommand::Show(overlay, on));
            }
        }
        commands.extend(layout_ui(ui, state));
        warnings_ui(ui, state);
        ui.separator();
        ui.label(
            "Click the model to place the frame there; Shift-drag moves it, arrow keys nudge it. Drag a square corner handle to resize it, the round knob to turn it about V.",
        );
        let mut along = state.view.place_along_camera;
        if ui
            .checkbox(
                &mut along,
                "Place looking along the camera (else straight at the surface)",
            )
            .changed()
        {
            commands.push(AppCommand::PlaceAlongCamera(along));
        }
        ui.label("Drag to orbit, right-drag to pan, scroll to zoom, F frames the model.");
        if ui.button("Look along V").clicked() {
            commands.push(AppCommand::LookAlongV);
        }
    });
    commands
        .into_iter()
        .map(|c| MenuChoice::Command(Box::new(c)))
        .chain(asks)
        .collect()
}

/// Projected (true from V) or wrapped (a sticker laid on the surface from where the frame's
/// center meets it).
fn mapping_ui(ui: &mut egui::Ui, d: &mut DecalSpec) {
    let label = |m: Mapping| match m {
        Mapping::Projected => "Projected",
        Mapping::Wrapped => "Wrapped",
    };
    egui::ComboBox::from_id_salt("mapping")
        .selected_text(label(d.mapping))
        .show_ui(ui, |ui| {
            ui.selectable_value(
                &mut d.mapping,
                Mapping::Projected,
                label(Mapping::Projected),
            )
            .on_hover_text("Reads true from the frame's view, like a projector");
            ui.selectable_value(&mut d.mapping, Mapping::Wrapped, label(Mapping::Wrapped))
                .on_hover_text(
                    "Lies on the surface like a sticker: true along the surface, round the back",
                );
        });
}

/// The parameters' grid, editing `d`.
fn decal_grid_ui(
    ui: &mut egui::Ui,
    state: &EditorState,
    d: &mut DecalSpec,
    heat: &mut bool,
    limits: &mut bool,
    lock: &mut bool,
) {
    let advanced_id = egui::Id::unique("isodecal advanced decal fields");
    let mut advanced_on: bool = ui.ctx().data(|m| m.get_temp(advanced_id)).unwrap_or(false);
    let advanced = &mut advanced_on;
    let summary = network_summary(state);
    egui::Grid::new("decal properties")
        .num_columns(2)
        .spacing([8.0, 6.0])
        .show(ui, |ui| {
            ui.label("Name");
            ui.text_edit_singleline(&mut d.name);
            ui.end_row();
            for (label, v) in [("Center", &mut d.center), ("View", &mut d.view), ("Up", &mut d.up)] {
                ui.label(label);
                ui.horizontal(|ui| {
                    for c in v.iter_mut() {
                        ui.add(egui::DragValue::new(c).speed(0.01).max_decimals(3));
                    }
                });
                ui.end_row();
            }
            ui.label("Azimuth, elevation");
            azimuth_elevation_ui(ui, d);
            ui.end_row();
            ui.label("Width, height");
            *lock = state.view.lock_aspect;
            super::frame_fields::size_ui(ui, d, lock);
            ui.end_row();
            ui.label("Rotation");
            super::frame_fields::rotation_ui(ui, d);
            ui.end_row();
            ui.label("Mapping");
            mapping_ui(ui, d);
            ui.end_row();
            ui.label("Quality");
            ui.vertical(|ui| {
                quality_ui(ui, d);
                if let Some((_, text)) = &summary {
                    ui.weak(text);
                }
                ui.checkbox(heat, "Error heat map").on_hover_text(
                    "Texels coloured by how far each lands from a true copy, in decal pixels",
                );
            });
            ui.end_row();
            ui.label("");
            ui.checkbox(advanced, "Advanced (network, method)");
            ui.end_row();
            if *advanced {
                ui.label("Network");
                network_ui(ui, d, summary.as_ref().map(|s| s.0));
                ui.end_row();
                ui.label("Method");
                egui::ComboBox::from_id_salt("method")
                    .selected_text(d.method.name())
                    .show_ui(ui, |ui| {
                        for m in Method::ALL {
                            ui.selectable_value(&mut d.method, m, m.name());
                        }
                    });
                ui.end_row();
            }
            ui.label("Opacity");
            ui.add(egui::Slider::new(&mut d.opacity, 0.0..=1.0));
            ui.end_row();
            ui.label("Mirror");
            mirror_ui(ui, d, model_centre(state));
            ui.end_row();
            ui.label("Depth range");
            optional_value(ui, &mut d.depth_range, 0.5, 1e-6..=1e9, "").on_hover_text(
                "How far behind the first surface hit the decal reaches (the swept tube ends there)",
            );
            ui.end_row();
            ui.label("Angle limit");
            optional_value(ui, &mut d.angle_limit, 70.0, 1.0..=90.0, "°").on_hover_text(
                "Surfaces turned further from V than this take no decal; it fades over the 10° below",
            );
            ui.end_row();
            if d.depth_range.is_some() || d.angle_limit.is_some() {
                ui.label("");
                ui.checkbox(limits, "Show on the model");
                ui.end_row();
                if *limits {
                    ui.label("");
                    limits_legend(ui);
                    ui.end_row();
                }
            }
        });
    ui.ctx()
        .data_mut(|m| m.insert_temp(advanced_id, advanced_on));
}

/// The centre of the model's bounds (the origin before a model is loaded).
fn model_centre(state: &EditorState) -> DVec3 {
    state.shown.model.as_ref().map_or(DVec3::ZERO, |m| {
        let (lo, hi) = m.prepared.scene.bounds();
        0.5 * (lo + hi)
    })
}

/// The quality buttons ([`Quality`]), "custom" beside them for a network or tolerance of its own.
fn quality_ui(ui: &mut egui::Ui, d: &mut DecalSpec) {
    let now = Quality::of(d);
    ui.horizontal(|ui| {
        for q in Quality::ALL {
            if ui
                .selectable_label(now == Some(q), q.name())
                .on_hover_text(q.hint())
                .clicked()
            {
                q.apply(d);
            }
        }
        if now.is_none() {
            ui.weak("custom");
        }
    });
}

/// What the limits' hatching means: a swatch of each colour and its words.
fn limits_legend(ui: &mut egui::Ui) {
    use crate::engine::pipeline::decal_limits::{CUT_COLOUR, FADE_COLOUR};
    let swatch = |ui: &mut egui::Ui, c: [f32; 4]| {
        let (rect, _) = ui.allocate_exact_size(egui::vec2(14.0, 10.0), egui::Sense::hover());
        let colour = egui::Rgba::from_rgb(c[0], c[1], c[2]);
        ui.painter().rect_filled(rect, 1.0, colour);
    };
    ui.vertical(|ui| {
        ui.horizontal(|ui| {
            swatch(ui, CUT_COLOUR);
            ui.label("hatched: cut off by the limits");
        });
        ui.horizontal(|ui| {
            swatch(ui, FADE_COLOUR);
            ui.label("hatched: faded by the angle limit");
        });
    });
}

/// The view as azimuth and elevation.
fn azimuth_elevation_ui(ui: &mut egui::Ui, d: &mut DecalSpec) {
    let v = DVec3::from_array(d.view).normalize_or(DVec3::NEG_Z);
    let (mut az, mut el) = (
        v.x.atan2(-v.z).to_degrees(),
        v.y.clamp(-1.0, 1.0).asin().to_degrees(),
    );
    ui.horizontal(|ui| {
        let a = ui.add(
            egui::DragValue::new(&mut az)
                .speed(0.5)
                .suffix("°")
                .max_decimals(1),
        );
        let e = ui.add(
            // A view straight down or up (the teapot lid's) is shown as ±90° and kept: only an
            // edit is held to ±89.9° (where azimuth still means something).
            egui::DragValue::new(&mut el)
                .range(-89.9..=89.9)
                .clamp_existing_to_range(false)
                .speed(0.5)
                .suffix("°")
                .max_decimals(1),
        );
        if a.changed() || e.changed() {
            let (az, el) = (az.to_radians(), el.to_radians());
            d.view = [az.sin() * el.cos(), el.sin(), -az.cos() * el.cos()];
        }
    });
}

/// The network used by the bake on screen and what it reached, for the line beside the
/// network choice.
fn network_summary(state: &EditorState) -> Option<(NetworkSpec, String)> {
    let d = current_bake(state)?.decal(state.doc.selected)?;
    let width = f64::from(d.decal_width);
    let error = d
        .bake
        .materials
        .iter()
        .map(|m| m.error.max * width)
        .fold(0.0, f64::max);
    let mut text = format!(
        "{error:.2} px from true at worst · {} whole guiding lines ({})",
        d.network.line_count(),
        d.network.label()
    );
    if !d.network.cells.is_empty() {
        let held: usize = d.bake.materials.iter().map(|m| m.texels_held).sum();
        text += &format!(
            " and {} cells' lines of their own, {:.1} frame widths of line in all; \
             {held} texels held exact",
            d.network.cells.len(),
            d.network.curve_length()
        );
    }
    if let Some(a) = &d.auto {
        text += &format!(" · chosen in {:.1} s", a.time_ms / 1e3);
        if !a.met {
            text += " · could not get within the tolerance (too many curves needed)";
        }
    }
    let used = NetworkSpec::Uniform {
        n_r: d.network.r_lines.len(),
        n_s: d.network.s_lines.len(),
    };
    Some((used, text))
}

/// An optional number: a checkbox that turns it on (at `default`) or off, and its field.
fn optional_value(
    ui: &mut egui::Ui,
    value: &mut Option<f64>,
    default: f64,
    range: std::ops::RangeInclusive<f64>,
    suffix: &str,
) -> egui::Response {
    ui.horizontal(|ui| {
        let mut on = value.is_some();
        let r = ui.checkbox(&mut on, "");
        if r.changed() {
            *value = on.then_some(default);
        }
        if let Some(v) = value {
            ui.add(
                egui::DragValue::new(v)
                    .range(range)
                    .speed(0.01)
                    .max_decimals(3)
                    .suffix(suffix),
            );
        } else {
            ui.weak("off");
        }
        r
    })
    .inner
}

/// The network choice: `auto` with its tolerance, or the counts n_r × n_s. Switching `auto` off
/// keeps the network it chose (`chosen`).
fn network_ui(ui: &mut egui::Ui, d: &mut DecalSpec, chosen: Option<NetworkSpec>) {
    ui.horizontal(|ui| {
        let mut auto = d.network == NetworkSpec::Auto;
        if ui
            .checkbox(&mut auto, "auto")
            .on_hover_text(
                "Insert guiding curves until the max isometry error is within the tolerance",
            )
            .changed()
        {
            d.network = if auto {
                NetworkSpec::Auto
            } else {
                chosen.unwrap_or(NetworkSpec::DEFAULT)
            };
        }
        match &mut d.network {
            NetworkSpec::Auto => {
                let tolerance = d
                    .auto_tolerance()
                    .unwrap_or(crate::engine::pipeline::auto::DEFAULT_TOLERANCE);
                let mut percent = tolerance * 100.0;
                let r = ui
                    .add(
                        egui::DragValue::new(&mut percent)
                            .range(0.001..=10.0)
                            .speed(0.005)
                            .max_decimals(3)
                            .suffix(" %"),
                    )
                    .on_hover_text("Tolerance: max isometry error, in % of the frame");
                if r.changed() {
                    d.tolerance = Some(percent / 100.0);
                }
            }
            NetworkSpec::Uniform { n_r, n_s } => {
                ui.add(egui::DragValue::new(n_r).range(NetworkSpec::LINES))
                    .on_hover_text("Vertical lines (constant r)");
                ui.label("×");
                ui.add(egui::DragValue::new(n_s).range(NetworkSpec::LINES))
                    .on_hover_text("Horizontal lines (constant s)");
            }
        }
    });
}

/// What the last bake warned about: the model's import, decals left out, and the selected
/// decal on each material it reaches.
fn warnings_ui(ui: &mut egui::Ui, state: &EditorState) {
    let Some(bake) = current_bake(state) else {
        return;
    };
    let words = |w: &BakeWarning| w.describe(UNIQUE_LAYOUT_REMEDY);
    let mut lines: Vec<String> = bake.warnings().iter().map(words).collect();
    if let Some(d) = bake.decal(state.doc.selected) {
        let scene = &bake.model.prepared.scene;
        lines.extend(d.warnings(scene).iter().map(words));
        for m in &d.bake.materials {
            let name = &scene.materials[m.material as usize].name;
            lines.extend(
                m.warnings
                    .iter()
                    .map(|w| format!("on '{name}': {}", w.describe(UNIQUE_LAYOUT_REMEDY))),
            );
        }
    }
    if lines.is_empty() {
        return;
    }
    ui.separator();
    egui::CollapsingHeader::new(format!("Warnings ({})", lines.len()))
        .default_open(false)
        .show(ui, |ui| {
            for l in lines {
                ui.label(l);
            }
        });
}

/// Texture space: materials whose texels under a decal other surface uses too, with the offer
/// of a unique layout, and the materials that have one.
fn layout_ui(ui: &mut egui::Ui, state: &EditorState) -> Vec<AppCommand> {
    let mut commands = Vec::new();
    let Some(bake) = current_bake(state) else {
        return commands;
    };
    let needing = materials_needing_layout(bake);
    let laid = &state.doc.project.unique_layout;
    if needing.is_empty() && laid.is_empty() {
        return commands;
    }
    let with = |more: &[String]| {
        let mut names = laid.clone();
        names.extend(more.iter().cloned());
        AppCommand::SetUniqueLayout(names)
    };
    ui.separator();
    ui.heading("Texture space");
    if !needing.is_empty() {
        let names: Vec<String> = needing.iter().map(|n| format!("'{n}'")).collect();
        ui.colored_label(
            egui::Color32::from_rgb(230, 160, 40),
            format!(
                "{} reuse{} the texels under the decals (mirrored, tiled or collapsed UVs): the decals would show elsewhere too.",
                names.join(", "),
                if needing.len() == 1 { "s" } else { "" }
            ),
        );
    }
    let hint = "Unwraps the material anew and re-bakes its texture into the new layout; the export's model.glb carries it";
    if needing.len() > 1
        && ui
            .button(format!("Give all {} a unique layout", needing.len()))
            .on_hover_text(hint)
            .clicked()
    {
        commands.push(with(&needing));
    }
    ui.horizontal_wrapped(|ui| {
        for name in &needing {
            if ui
                .button(format!("Give '{name}' a unique layout"))
                .on_hover_text(hint)
                .clicked()
            {
                commands.push(with(std::slice::from_ref(name)));
            }
        }
    });
    for name in laid {
        ui.horizontal(|ui| {
            let scene = &bake.model.prepared.scene;
            let charts = bake
                .model
                .layouts
                .iter()
                .find(|l| scene.materials[l.material as usize].name == *name)
                .map(|l| format!(" ({} charts, {}²)", l.charts, l.side))
                .unwrap_or_default();
            ui.label(format!("'{name}': unique layout{charts}"));
            if ui.small_button("Use the model's layout").clicked() {
                let kept = laid.iter().filter(|n| *n != name).cloned().collect();
                commands.push(AppCommand::SetUniqueLayout(kept));
            }
        });
    }
    if bake.model.original.is_some() {
        let mut before = state.view.layout_before;
        if ui
            .checkbox(
                &mut before,
                "Parameter space: show the model's own layout (before)",
            )
            .changed()
        {
            commands.push(AppCommand::Show(Overlay::LayoutBefore, before));
        }
    }
    commands
}
