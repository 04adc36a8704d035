//! One texture per material of the baked scene, for whoever draws it (the editor's viewport,
//! `isodecal render`, the bench): the bake's composite where a decal reached the material,
//! else the material's own texture, else its base colour factor.

use std::collections::BTreeMap;

use crate::engine::composite::decal_layers::{Channel, LayerTextures};
use crate::engine::composite::material_channels::base_channel_textures;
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

/// What a renderer shades one material with besides its base colour: the normal texture
/// (glTF encoding, linear), occlusion/roughness/metallic (linear, factors folded) and emission
/// (sRGB, times `emissive_scale`).
#[derive(Clone, Debug)]
pub struct MaterialShading {
    /// Tangent-space normals.
    pub normal: Texture,
    /// R occlusion, G roughness, B metallic.
    pub orm: Texture,
    /// Emission divided by `emissive_scale`.
    pub emissive: Texture,
    /// What the emissive texels are multiplied by.
    pub emissive_scale: f32,
    /// Whether the normal texture holds relief (else the renderer may skip tangents).
    pub has_relief: bool,
}

/// One [`MaterialShading`] per material of `scene`: the bake's channel textures where a decal
/// changed them, else the material's own (at their size), else one texel of its factors.
pub fn material_shading(
    scene: &Scene,
    channels: &BTreeMap<u32, LayerTextures>,
) -> Vec<MaterialShading> {
    (0..scene.materials.len() as u32)
        .map(|m| shading_of(scene, channels, m))
        .collect()
}

/// The [`MaterialShading`] of material `m` (see [`material_shading`]).
pub fn shading_of(
    scene: &Scene,
    channels: &BTreeMap<u32, LayerTextures>,
    m: u32,
) -> MaterialShading {
    let mat = &scene.materials[m as usize];
    let baked = channels.get(&m);
    let size = |t: Option<&Texture>| t.map_or((FLAT_SIDE, FLAT_SIDE), |t| (t.width, t.height));
    let own = |channel: Channel, t: Option<&Texture>| {
        let (w, h) = size(t);
        base_channel_textures(mat, w, h, &[channel], 1.0)
    };
    let normal = baked
        .and_then(|b| b.normal.clone())
        .or_else(|| own(Channel::Normal, mat.maps.normal.as_ref().map(|n| &n.0)).normal);
    let orm = baked.and_then(|b| b.orm.clone()).or_else(|| {
        let t = mat
            .maps
            .metallic_roughness
            .as_ref()
            .or(mat.maps.occlusion.as_ref().map(|o| &o.0));
        own(Channel::Roughness, t).orm
    });
    let (emissive, emissive_scale) = match baked.filter(|b| b.emissive.is_some()) {
        Some(b) => (b.emissive.clone(), b.emissive_scale),
        None => (
            own(Channel::Emissive, mat.maps.emissive.as_ref()).emissive,
            1.0,
        ),
    };
    let flat = || Texture::filled(1, 1, [0.0; 4]);
    MaterialShading {
        has_relief: mat.maps.normal.is_some() || baked.is_some_and(|b| b.normal.is_some()),
        normal: normal.unwrap_or_else(flat),
        orm: orm.unwrap_or_else(flat),
        emissive: emissive.unwrap_or_else(flat),
        emissive_scale,
    }
}

impl ProjectBake {
    /// One [`MaterialShading`] per material, in the scene's material order.
    pub fn material_shading(&self) -> Vec<MaterialShading> {
        material_shading(&self.model.prepared.scene, &self.channels)
    }
}
