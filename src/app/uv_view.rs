//! The parameter-space views (the paper's Figures 2 and 4): the material's texture under the
//! decal with the guiding curves and the footprint's outline over it, and the pre-warped
//! texture; both zoomable and pannable, stacked, side by side or one at a time.

use eframe::egui::{
    self, Color32, ColorImage, Pos2, Rect, Stroke, TextureHandle, TextureOptions, Vec2,
};

use crate::bake::ProjectBake;
use crate::engine::color::to_u8;
use crate::engine::composite::decal_layers::Channel;
use crate::engine::composite::error_heat::{heat_color, heat_texture};
use crate::engine::network::guiding_curves::Family;
use crate::engine::pipeline::{MaterialBake, PreparedScene};
use crate::engine::scene::Texture;

/// The images and curves of one material, ready to draw.
pub struct UvImages {
    /// Material name.
    pub name: String,
    /// Texture size at full detail (a preview's images are drawn stretched over it).
    pub size: [u32; 2],
    base: TextureHandle,
    /// The scene and material the base image shows (kept across bakes of the same model; the
    /// scene held weakly, so a newer scene cannot take its address while it is compared).
    base_key: (std::sync::Weak<PreparedScene>, u32),
    warped: TextureHandle,
    outline: TextureHandle,
    /// The isometry error per texel (when the heat map is on).
    heat: Option<TextureHandle>,
    /// Curves as UV polylines: (family, points in [0,1]²).
    curves: Vec<(Family, Vec<Pos2>)>,
    /// Where the material has a unique layout: the triangles under the decal in it, and the
    /// model's own texture with the same triangles in the model's layout (before).
    layout: Option<LayoutViews>,
}

/// The before and after of a unique layout, for the triangles under the decal.
struct LayoutViews {
    after: Vec<[Pos2; 3]>,
    before: Vec<[Pos2; 3]>,
    before_texture: TextureHandle,
}

/// How the two parameter-space views share their panel.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum UvArrangement {
    /// One above the other (a tall panel).
    Stacked,
    /// Side by side (a wide panel).
    SideBySide,
    /// One view: 0 parameter space, 1 the pre-warped texture.
    Only(usize),
}

impl UvArrangement {
    /// Stacked in a panel taller than wide, else side by side.
    pub fn fitting(size: Vec2) -> Self {
        if size.y >= size.x {
            Self::Stacked
        } else {
            Self::SideBySide
        }
    }
}

/// At most this many triangles are outlined.
const MAX_OUTLINED: usize = 20_000;

fn layout_views(
    ctx: &egui::Context,
    export: &ProjectBake,
    m: &MaterialBake,
) -> Option<LayoutViews> {
    let original = export.model.original.as_ref()?;
    export
        .model
        .layouts
        .iter()
        .find(|l| l.material == m.material)?;
    let mut tris: Vec<u32> = m
        .footprint
        .samples
        .iter()
        .zip(&m.covered)
        .filter(|(_, c)| **c)
        .map(|(s, _)| s.tri)
        .collect();
    tris.sort_unstable();
    tris.dedup();
    tris.truncate(MAX_OUTLINED);
    let corners = |scene: &crate::engine::scene::Scene| -> Vec<[Pos2; 3]> {
        tris.iter()
            .map(|&t| {
                scene
                    .uv_corners(t as usize)
                    .map(|uv| Pos2::new(uv.x.rem_euclid(1.0) as f32, uv.y.rem_euclid(1.0) as f32))
            })
            .collect()
    };
    let material = original.materials.get(m.material as usize)?;
    let image = material
        .texture
        .clone()
        .unwrap_or_else(|| Texture::filled(64, 64, material.base_color_factor));
    Some(LayoutViews {
        after: corners(&export.model.prepared.scene),
        before: corners(original),
        before_texture: ctx.load_texture("uv-before", color_image(&image), TextureOptions::LINEAR),
    })
}

/// The pre-warped texture of one channel of material `m` as the bake made it (or the
/// material's own where no decal changed it); occlusion, roughness and metallic as grey.
fn channel_texture(export: &ProjectBake, m: u32, channel: Channel, w: u32, h: u32) -> Texture {
    let scene = &export.model.prepared.scene;
    let material = &scene.materials[m as usize];
    if channel == Channel::BaseColor {
        return export
            .textures
            .get(&m)
            .or(material.texture.as_ref())
            .cloned()
            .unwrap_or_else(|| Texture::filled(w, h, material.base_color_factor));
    }
    let shading = crate::bake::shading_of(scene, &export.channels, m);
    let grey = |t: &Texture, k: usize| Texture {
        texels: t
            .texels
            .iter()
            .map(|c| [c[k], c[k], c[k], u16::MAX])
            .collect(),
        ..t.clone()
    };
    match channel {
        Channel::Normal => shading.normal,
        Channel::Occlusion => grey(&shading.orm, 0),
        Channel::Roughness => grey(&shading.orm, 1),
        Channel::Metallic => grey(&shading.orm, 2),
        _ => shading.emissive,
    }
}

fn color_image(t: &Texture) -> ColorImage {
    let pixels: Vec<u8> = t.texels.iter().flat_map(|c| c.map(to_u8)).collect();
    ColorImage::from_rgba_unmultiplied([t.width as usize, t.height as usize], &pixels)
}

/// The outline of the covered texels, as an overlay.
fn outline_image(m: &MaterialBake) -> ColorImage {
    let fp = &m.footprint;
    let (w, h) = (fp.width as usize, fp.height as usize);
    let mut covered = vec![false; w * h];
    for (k, s) in fp.samples.iter().enumerate() {
        covered[s.texel as usize] = m.covered[k];
    }
    let mut img = ColorImage::new([w, h], vec![Color32::TRANSPARENT; w * h]);
    for j in 0..h {
        for i in 0..w {
            let c = j * w + i;
            if !covered[c] {
                continue;
            }
            let edge = i == 0
                || j == 0
                || i + 1 == w
                || j + 1 == h
                || !covered[c - 1]
                || !covered[c + 1]
                || !covered[c - w]
                || !covered[c + w];
            img.pixels[c] = if edge {
                Color32::from_rgb(255, 210, 40)
            } else {
                Color32::from_rgba_unmultiplied(255, 210, 40, 28)
            };
        }
    }
    img
}

impl UvImages {
    /// The views of the material the project's decal `decal` covers most.
    pub fn new(
        ctx: &egui::Context,
        export: &ProjectBake,
        decal: usize,
        previous: Option<UvImages>,
        heat_top_px: Option<f64>,
        channel: Channel,
    ) -> Option<Self> {
        let baked = export.decal(decal)?;
        let bake = &baked.bake;
        let m = bake.materials.iter().max_by_key(|m| m.texels_covered)?;
        let prepared = &export.model.prepared;
        let material = prepared.scene.materials.get(m.material as usize)?;
        let (w, h) = (m.footprint.width, m.footprint.height);
        let full = prepared.texture_size(m.material, export.resolution);
        let base_key = (std::sync::Arc::downgrade(prepared), m.material);
        let opts = TextureOptions::LINEAR;
        let base = match previous {
            Some(p) if p.base_key.1 == base_key.1 && p.base_key.0.ptr_eq(&base_key.0) => p.base,
            _ => {
                let image = material
                    .texture
                    .clone()
                    .unwrap_or_else(|| Texture::filled(w, h, material.base_color_factor));
                ctx.load_texture("uv-base", color_image(&image), opts)
            }
        };
        let warped = channel_texture(export, m.material, channel, w, h);
        let warped = &warped;
        let curves = bake
            .curves
            .iter()
            .filter(|c| c.material == m.material)
            .map(|c| {
                (
                    c.family,
                    c.points
                        .iter()
                        .map(|p| {
                            Pos2::new(p.uv.x.rem_euclid(1.0) as f32, p.uv.y.rem_euclid(1.0) as f32)
                        })
                        .collect(),
                )
            })
            .collect();
        Some(Self {
            name: material.name.clone(),
            size: [full.0, full.1],
            base,
            base_key,
            warped: ctx.load_texture("uv-warped", color_image(warped), opts),
            outline: ctx.load_texture("uv-outline", outline_image(m), TextureOptions::NEAREST),
            heat: heat_top_px.map(|top| {
                let heat = heat_texture(m, f64::from(baked.decal_width), top);
                ctx.load_texture("uv-heat", color_image(&heat), TextureOptions::NEAREST)
            }),
            curves,
            layout: layout_views(ctx, export, m),
        })
    }

    /// The views as `arrangement` asks; with `before`, the first shows the model's own layout.
    pub fn ui(
        &self,
        ui: &mut egui::Ui,
        rects: &mut [Rect; 2],
        show_curves: bool,
        before: bool,
        arrangement: UvArrangement,
    ) {
        let aspect = self.size[1] as f32 / self.size[0] as f32;
        // Room per view: the panel's width, and its height shared by the views shown.
        let label = 22.0;
        let (w, h) = (ui.available_width() - 8.0, ui.available_height() - 8.0);
        let (across, down) = match arrangement {
            UvArrangement::SideBySide => (2.0, 1.0),
            UvArrangement::Stacked => (1.0, 2.0),
            UvArrangement::Only(_) => (1.0, 1.0),
        };
        let side = ((w - 8.0 * (across - 1.0)) / across)
            .min(((h - label * down) / down - 4.0) / aspect)
            .clamp(64.0, 2048.0);
        let view = Vec2::new(side, side * aspect);
        let layout = if arrangement == UvArrangement::SideBySide {
            egui::Layout::left_to_right(egui::Align::Min)
        } else {
            egui::Layout::top_down(egui::Align::Min)
        };
        ui.with_layout(layout, |ui| {
            for (k, rect) in rects.iter_mut().enumerate() {
                if matches!(arrangement, UvArrangement::Only(only) if only != k) {
                    continue;
                }
                ui.push_id(k, |ui| {
                    ui.vertical(|ui| {
                        let before = before && self.layout.is_some();
                        ui.label(if k == 0 && before {
                            "Before: the model's layout"
                        } else if k == 0 {
                            "Parameter space"
                        } else {
                            "Pre-warped texture"
                        });
                        ui.allocate_ui(view, |ui| {
                            egui::Frame::canvas(ui.style()).show(ui, |ui| {
                                ui.set_min_size(view);
                                egui::Scene::new()
                                    .zoom_range(0.1..=64.0)
                                    .show(ui, rect, |ui| {
                                        let area = Rect::from_min_size(
                                            Pos2::ZERO,
                                            Vec2::new(self.size[0] as f32, self.size[1] as f32),
                                        );
                                        let tex = match (&self.layout, k) {
                                            (Some(l), 0) if before => &l.before_texture,
                                            (_, 0) => &self.base,
                                            _ => &self.warped,
                                        };
                                        egui::Image::new(tex).paint_at(ui, area);
                                        if let Some(l) = &self.layout {
                                            let tris = if before && k == 0 {
                                                &l.before
                                            } else {
                                                &l.after
                                            };
                                            paint_triangles(ui, area, tris);
                                        }
                                        if k == 0 && !before {
                                            egui::Image::new(&self.outline).paint_at(ui, area);
                                            if let Some(heat) = &self.heat {
                                                egui::Image::new(heat).paint_at(ui, area);
                                            }
                                            if show_curves {
                                                self.paint_curves(ui, area);
                                            }
                                        }
                                        ui.allocate_rect(area, egui::Sense::hover());
                                    });
                            });
                        });
                    })
                });
            }
        });
    }

    fn paint_curves(&self, ui: &egui::Ui, area: Rect) {
        let painter = ui.painter();
        for (family, points) in &self.curves {
            let color = if *family == Family::Vertical {
                Color32::from_rgb(240, 60, 80)
            } else {
                Color32::from_rgb(60, 150, 255)
            };
            let pts: Vec<Pos2> = points
                .iter()
                .map(|p| area.min + Vec2::new(p.x * area.width(), p.y * area.height()))
                .collect();
            for pair in pts.windows(2) {
                // A wrap across the texture border is not a segment.
                if (pair[1] - pair[0]).length() < 0.5 * area.width() {
                    painter.line_segment([pair[0], pair[1]], Stroke::new(1.5, color));
                }
            }
        }
    }
}

/// Outlines of UV triangles (in [0,1]²) over `area`.
fn paint_triangles(ui: &egui::Ui, area: Rect, tris: &[[Pos2; 3]]) {
    let stroke = Stroke::new(0.5, Color32::from_rgba_unmultiplied(255, 255, 255, 90));
    let at = |p: Pos2| area.min + Vec2::new(p.x * area.width(), p.y * area.height());
    for t in tris {
        for k in 0..3 {
            let (a, b) = (t[k], t[(k + 1) % 3]);
            if (b - a).length() < 0.5 {
                ui.painter().line_segment([at(a), at(b)], stroke);
            }
        }
    }
}

/// The heat map's legend: the colour scale from 0 to `top_px` decal pixels, and what lies above.
pub fn heat_legend(ui: &mut egui::Ui, top_px: f64) {
    let color = |v: f64| {
        let c = heat_color(v, top_px);
        Color32::from(egui::Rgba::from_rgb(c[0], c[1], c[2]))
    };
    ui.horizontal(|ui| {
        ui.label("Isometry error");
        let (rect, _) = ui.allocate_exact_size(Vec2::new(160.0, 14.0), egui::Sense::hover());
        let steps = 32;
        for k in 0..steps {
            let x0 = rect.min.x + rect.width() * k as f32 / steps as f32;
            let x1 = rect.min.x + rect.width() * (k + 1) as f32 / steps as f32;
            let v = top_px * (f64::from(k) + 0.5) / f64::from(steps);
            ui.painter().rect_filled(
                Rect::from_min_max(Pos2::new(x0, rect.min.y), Pos2::new(x1, rect.max.y)),
                0.0,
                color(v),
            );
        }
        ui.label(format!("0 – {top_px} decal px"));
        let (over, _) = ui.allocate_exact_size(Vec2::splat(14.0), egui::Sense::hover());
        ui.painter().rect_filled(over, 0.0, color(f64::INFINITY));
        ui.label("above");
    });
}

/// The right panel: the views of the selected decal's material, how they share the panel, and
/// where each view looks.
pub struct UvPanel {
    images: Option<UvImages>,
    rects: [Rect; 2],
    only: Option<usize>,
    /// The channel the pre-warped view shows.
    channel: Channel,
}

impl Default for UvPanel {
    fn default() -> Self {
        Self {
            images: None,
            rects: [Rect::ZERO; 2],
            only: None,
            channel: Channel::BaseColor,
        }
    }
}

/// A channel as the picker names it.
fn channel_label(c: Channel) -> &'static str {
    match c {
        Channel::BaseColor => "Base colour",
        Channel::Normal => "Normal",
        Channel::Occlusion => "Occlusion",
        Channel::Roughness => "Roughness",
        Channel::Metallic => "Metallic",
        Channel::Emissive => "Emissive",
    }
}

impl UvPanel {
    /// The views made again from the bake on screen.
    pub fn refresh(&mut self, ctx: &egui::Context, state: &crate::app::editor_state::EditorState) {
        let heat = state
            .view
            .heat
            .then_some(crate::engine::composite::error_heat::HEAT_TOP_PX);
        self.images = super::gpu_views::current_bake(state).and_then(|bake| {
            UvImages::new(
                ctx,
                bake,
                state.doc.selected,
                self.images.take(),
                heat,
                self.channel,
            )
        });
        if let Some(uv) = &self.images {
            // Each view starts on the whole texture.
            let whole =
                Rect::from_min_size(Pos2::ZERO, Vec2::new(uv.size[0] as f32, uv.size[1] as f32));
            for r in &mut self.rects {
                if *r == Rect::ZERO {
                    *r = whole;
                }
            }
        }
    }

    /// Another decal: the views start over on its whole texture.
    pub fn start_over(&mut self) {
        self.rects = [Rect::ZERO; 2];
    }

    /// The panel.
    pub fn ui(&mut self, ui: &mut egui::Ui, state: &crate::app::editor_state::EditorState) {
        let view = &state.view;
        // The panel keeps the width it was given whatever its contents.
        ui.set_min_width(ui.available_width());
        let Some(uv) = &self.images else {
            ui.label("No texture under the decal yet");
            return;
        };
        ui.label(format!(
            "Material '{}' ({}×{})",
            uv.name, uv.size[0], uv.size[1]
        ));
        ui.horizontal_wrapped(|ui| {
            for (choice, label) in [
                (None, "Both"),
                (Some(0), "Parameter space"),
                (Some(1), "Pre-warped"),
            ] {
                ui.selectable_value(&mut self.only, choice, label);
            }
        });
        let before = self.channel;
        egui::ComboBox::from_label("Pre-warped channel")
            .selected_text(channel_label(self.channel))
            .show_ui(ui, |ui| {
                for c in Channel::ALL {
                    ui.selectable_value(&mut self.channel, c, channel_label(c));
                }
            });
        if self.channel != before {
            self.refresh(ui.ctx(), state);
        }
        let Some(uv) = &self.images else {
            return;
        };
        let arrangement = match self.only {
            Some(k) => UvArrangement::Only(k),
            None => UvArrangement::fitting(ui.available_size()),
        };
        uv.ui(
            ui,
            &mut self.rects,
            view.curves,
            view.layout_before,
            arrangement,
        );
        if view.heat {
            heat_legend(ui, crate::engine::composite::error_heat::HEAT_TOP_PX);
        }
    }
}
