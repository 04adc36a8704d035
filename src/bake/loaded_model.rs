//! The model as the decals see it: loaded, prepared (BVH, charts) and laid out anew where the
//! project asks for unique layouts.

use std::path::Path;
use std::sync::Arc;
use std::time::Instant;

use crate::engine::error::Result;
use crate::engine::import::gltf_scene;
use crate::engine::pipeline::PreparedScene;
use crate::engine::scene::Scene;
use crate::engine::texels::unique_layout::{MaterialLayout, relayout};

use super::BakeWarning;

/// The model as the decals see it: prepared, with the unique layouts made for it.
#[derive(Clone)]
pub struct LoadedModel {
    /// The scene the decals are baked on (over the new layouts where there are some).
    pub prepared: Arc<PreparedScene>,
    /// The materials laid out anew.
    pub layouts: Arc<Vec<MaterialLayout>>,
    /// The scene as the file has it, when some material was laid out anew.
    pub original: Option<Arc<Scene>>,
    /// Names in the project's `unique_layout` the model lacks (left out).
    pub layout_warnings: Vec<BakeWarning>,
    /// Time spent on the layouts, milliseconds.
    pub layout_ms: f64,
}

impl LoadedModel {
    /// Loads `model` and lays out the materials `unique_layout` names.
    ///
    /// # Errors
    /// As [`gltf_import::scene`]; [`crate::engine::Error::InvalidParameter`] when a layout
    /// cannot be made. A material the model does not have is left out with a warning (see
    /// [`layout_requests`]).
    pub fn load(model: &Path, unique_layout: &[String], resolution: u32) -> Result<Self> {
        Self::from_scene(
            Arc::new(gltf_scene::scene(model)?),
            unique_layout,
            resolution,
        )
    }

    /// As [`LoadedModel::load`], from a scene already read.
    ///
    /// # Errors
    /// As [`LoadedModel::load`].
    pub fn from_scene(
        scene: Arc<Scene>,
        unique_layout: &[String],
        resolution: u32,
    ) -> Result<Self> {
        if unique_layout.is_empty() {
            let scene = Arc::try_unwrap(scene).unwrap_or_else(|s| (*s).clone());
            return Ok(Self {
                prepared: Arc::new(PreparedScene::new(scene)),
                layouts: Arc::new(Vec::new()),
                original: None,
                layout_warnings: Vec::new(),
                layout_ms: 0.0,
            });
        }
        let t = Instant::now();
        let (requests, layout_warnings) = layout_requests(&scene, unique_layout, resolution);
        let relaid = relayout(&scene, &requests)?;
        let layout_ms = t.elapsed().as_secs_f64() * 1e3;
        Ok(Self {
            prepared: Arc::new(PreparedScene::new(relaid.scene)),
            layouts: Arc::new(relaid.layouts),
            original: Some(scene),
            layout_warnings,
            layout_ms,
        })
    }

    /// Every warning of the model: the import's, then the layouts'.
    pub fn warnings(&self) -> impl Iterator<Item = BakeWarning> + '_ {
        self.prepared
            .scene
            .warnings
            .iter()
            .cloned()
            .map(BakeWarning::Engine)
            .chain(self.layout_warnings.iter().cloned())
    }
}

/// Each named material's index and the side of its new texture: `resolution`, or its texture's
/// larger side where that is more (a new layout's texture is made anew, at least as sharp as
/// the old one).
///
/// A name the model lacks (it changed since the project was saved) is left out, with a warning
/// naming `unique_layout[i]`: the rest of the project still exports.
fn layout_requests(
    scene: &Scene,
    names: &[String],
    resolution: u32,
) -> (Vec<(u32, u32)>, Vec<BakeWarning>) {
    let mut requests = Vec::new();
    let mut warnings = Vec::new();
    for (index, name) in names.iter().enumerate() {
        let Some(m) = scene.materials.iter().position(|m| &m.name == name) else {
            warnings.push(BakeWarning::LayoutMaterialMissing {
                index,
                name: name.clone(),
                known: scene.materials.iter().map(|m| m.name.clone()).collect(),
            });
            continue;
        };
        let side = scene.materials[m]
            .texture
            .as_ref()
            .map_or(resolution, |t| t.width.max(t.height).max(resolution));
        if !requests.iter().any(|&(r, _)| r == m as u32) {
            requests.push((m as u32, side));
        }
    }
    (requests, warnings)
}
