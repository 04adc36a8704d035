//! What the 3D view draws, made from the state: the scene (uploaded when the model changes,
//! before any bake), one texture per material (the bake's, with the heat map or the limits'
//! tint over it when asked) and the overlay lines (frame, swept tube, guiding curves).

use std::collections::{BTreeMap, BTreeSet};
use std::sync::Arc;

use super::editor_state::EditorState;
use crate::bake::{LoadedModel, ProjectBake, material_shading, material_textures, shading_of};
use crate::engine::composite::error_heat::{HEAT_TOP_PX, heat_over, heat_texture};
use crate::engine::pipeline::decal_limits::{limits_overlay, overlay_over};
use crate::engine::scene::Texture;
use crate::render::egui_callback::{SceneUpload, TextureUpdate};
use crate::render::overlays::{curve_lines, frame_lines};
use crate::render::scene_renderer::LineVertex;

/// The GPU-bound views of the state.
#[derive(Default)]
pub struct GpuViews {
    /// The scene, tagged by a serial.
    pub scene: Option<Arc<SceneUpload>>,
    /// The textures of the bake on screen, tagged by a serial.
    pub textures: Option<Arc<TextureUpdate>>,
    /// The overlay lines.
    pub lines: Arc<Vec<LineVertex>>,
    serial: u64,
    /// Materials last sent with channels a bake changed (sent again, as their own, once no
    /// decal changes them).
    shaded: BTreeSet<usize>,
    /// Whether the scene on the GPU has its tangents.
    tangents_sent: bool,
}

impl GpuViews {
    /// Uploads `model` with its own textures (a bake's follow when it comes).
    pub fn show_model(&mut self, model: &LoadedModel) {
        self.serial += 1;
        let scene = &model.prepared.scene;
        let shading = material_shading(scene, &BTreeMap::new());
        // Tangents cost MikkTSpace on the whole model: made only for a model with relief.
        let relief = shading.iter().any(|s| s.has_relief);
        self.tangents_sent = relief;
        self.shaded.clear();
        self.scene = Some(Arc::new(SceneUpload {
            generation: self.serial,
            scene: Arc::new(scene.clone()),
            textures: material_textures(scene, &BTreeMap::new())
                .into_iter()
                .map(Arc::new)
                .collect(),
            shading: shading.into_iter().map(Arc::new).collect(),
            tangents: relief.then(|| Arc::new(model.prepared.tangents().world.clone())),
        }));
        self.textures = None;
    }

    /// The textures of the bake on screen, when it was baked on the model shown.
    pub fn show_bake(&mut self, state: &EditorState) {
        let Some(bake) = current_bake(state) else {
            return;
        };
        self.serial += 1;
        let scene = &bake.prepared().scene;
        let now: BTreeSet<usize> = bake.channels.keys().map(|&m| m as usize).collect();
        let shading = now
            .union(&self.shaded)
            .map(|&m| (m, Arc::new(shading_of(scene, &bake.channels, m as u32))))
            .collect();
        let relief = bake.channels.values().any(|c| c.normal.is_some());
        let tangents = (relief && !self.tangents_sent)
            .then(|| Arc::new(bake.prepared().tangents().world.clone()));
        self.tangents_sent |= relief;
        self.shaded = now;
        self.textures = Some(Arc::new(TextureUpdate {
            generation: self.serial,
            textures: shown_textures(bake, state)
                .into_iter()
                .enumerate()
                .collect(),
            shading,
            tangents,
        }));
    }

    /// The frame of the selected decal, its tube (ending at the depth range) and its curves.
    pub fn update_lines(&mut self, state: &EditorState) {
        let origin = state.origin();
        let mut lines = Vec::new();
        let model = state.shown.model.as_ref();
        if let Some(frame) = state.doc.frame() {
            let range = state.doc.decal().and_then(|d| d.depth_range);
            let surface = model.and_then(|m| {
                m.prepared
                    .bvh
                    .first_hit(frame.center, frame.view)
                    .map(|(t, _)| t)
            });
            // The tube ends a little past the surface (at the depth range where there is one).
            let size = frame.width.max(frame.height);
            let depth = match (model, surface) {
                (Some(_), Some(t)) if state.view.tube => t + range.unwrap_or(0.25 * size),
                (Some(m), None) if state.view.tube => m.prepared.diagonal.min(4.0 * size),
                _ => 0.0,
            };
            lines.extend(frame_lines(&frame, surface, depth, origin));
        }
        // The selected decal's twin moves with it: its frame shown where it meets the surface.
        let twins = state.doc.twin_frames();
        if let Some((_, twin)) = twins.iter().find(|(k, _)| *k == state.doc.selected) {
            let surface = model.and_then(|m| {
                m.prepared
                    .bvh
                    .first_hit(twin.center, twin.view)
                    .map(|(t, _)| t)
            });
            lines.extend(frame_lines(twin, surface, 0.0, origin));
        }
        if state.view.curves
            && let Some(d) = current_bake(state).and_then(|b| b.decal(state.doc.selected))
        {
            lines.extend(curve_lines(&d.bake.curves, origin));
        }
        self.lines = Arc::new(lines);
    }

    /// The texture sent for a material.
    pub fn shown_texture(&self, material: usize) -> Option<Arc<Texture>> {
        let update = self.textures.as_ref()?;
        update
            .textures
            .iter()
            .find(|(m, _)| *m == material)
            .map(|(_, t)| t.clone())
    }
}

/// The bake on screen when it was made on the model shown (a model just opened waits for its
/// own).
pub fn current_bake(state: &EditorState) -> Option<&Arc<ProjectBake>> {
    let bake = state.shown.bake.as_ref()?;
    let model = state.shown.model.as_ref()?;
    Arc::ptr_eq(&bake.model.prepared, &model.prepared).then_some(bake)
}

/// One texture per material: the bake's, or with the heat map on, the selected decal's isometry
/// error over the dimmed texture, and with the limits shown, their tint.
fn shown_textures(bake: &ProjectBake, state: &EditorState) -> Vec<Arc<Texture>> {
    let mut textures = bake.material_textures();
    let selected = bake.decal(state.doc.selected);
    if state.view.heat
        && let Some(d) = selected
    {
        for m in &d.bake.materials {
            let base = &textures[m.material as usize];
            let heat = heat_texture(m, f64::from(d.decal_width), HEAT_TOP_PX);
            if (heat.width, heat.height) == (base.width, base.height) {
                textures[m.material as usize] = heat_over(base, &heat);
            }
        }
    }
    let limited = state
        .doc
        .decal()
        .is_some_and(|d| d.depth_range.is_some() || d.angle_limit.is_some());
    if state.view.limits
        && limited
        && let Some(d) = selected
    {
        for m in &d.bake.materials {
            let base = &textures[m.material as usize];
            let overlay = limits_overlay(m);
            if (overlay.width, overlay.height) == (base.width, base.height) {
                textures[m.material as usize] = overlay_over(base, &overlay);
            }
        }
    }
    textures.into_iter().map(Arc::new).collect()
}
