//! One texture per material of the baked scene, for whoever draws it (the editor's viewport,
//! `isodecal render`, the bench): the bake's composite where a decal reached the material,
//! else the material's own texture, else its base colour factor.

use std::collections::BTreeMap;

use crate::engine::scene::{Scene, Texture};

use super::ProjectBake;

/// Side of the texture that stands for a textureless, undecorated material (one colour).
const FLAT_SIDE: u32 = 4;

/// One texture per material of `scene`, in its material order: `composites` where they hold
/// the material, else its own texture, else its base colour.
pub fn material_textures(scene: &Scene, composites: &BTreeMap<u32, Texture>) -> Vec<Texture> {
    (0..scene.materials.len() as u32)
        .map(|m| {
            composites.get(&m).cloned().unwrap_or_else(|| {
                let mat = &scene.materials[m as usize];
                mat.texture
                    .clone()
                    .unwrap_or_else(|| Texture::filled(FLAT_SIDE, FLAT_SIDE, mat.base_color_factor))
            })
        })
        .collect()
}

impl ProjectBake {
    /// One texture per material, in the scene's material order (see [`material_textures`]).
    pub fn material_textures(&self) -> Vec<Texture> {
        material_textures(&self.model.prepared.scene, &self.textures)
    }
}
