//! The channel textures an export writes, each at the size of the source texture it replaces
//! (SPEC: a channel texture of another size than the base colour reads the same warp, resampled
//! to its own texels). The bake composites every channel at the base colour's size, through its
//! one warp map; here the texels a decal touched are resampled onto the channel's own texels and
//! the others keep the source's values exactly.

use std::collections::BTreeMap;

use glam::{DMat3, DVec2, DVec3};
use rayon::prelude::*;

use crate::bake::ProjectBake;
use crate::engine::composite::decal_layers::{Channel, LayerTextures, decode_unit, encode_unit};
use crate::engine::composite::material_channels::base_channel_textures;
use crate::engine::scene::{Material, Texture};

/// One decorated material's channel textures as written.
#[derive(Clone, Debug, Default)]
pub struct WrittenChannels {
    /// The normal texture.
    pub normal: Option<Texture>,
    /// Metallic-roughness (G, B).
    pub metallic_roughness: Option<Texture>,
    /// Occlusion (R).
    pub occlusion: Option<Texture>,
    /// Emission divided by `emissive_scale`.
    pub emissive: Option<Texture>,
    /// What the emissive texels are multiplied by.
    pub emissive_scale: f32,
}

/// The written channels of every material a decal changed them on.
pub fn written_channels(bake: &ProjectBake) -> BTreeMap<u32, WrittenChannels> {
    let scene = &bake.prepared().scene;
    bake.channels
        .iter()
        .map(|(&m, layers)| (m, written(&scene.materials[m as usize], layers)))
        .collect()
}

fn written(material: &Material, layers: &LayerTextures) -> WrittenChannels {
    let maps = &material.maps;
    let size = |t: Option<&Texture>| t.map(|t| (t.width, t.height));
    let slots = &maps.slot_uv;
    let normal = layers.normal.as_ref().map(|t| {
        let own = size(maps.normal.as_ref().map(|n| &n.0));
        let slot = (own, slots.normal);
        at_own_size(material, t, slot, Channel::Normal, layers.emissive_scale)
    });
    let orm = |slot: (Option<(u32, u32)>, DMat3)| {
        layers
            .orm
            .as_ref()
            .map(|t| at_own_size(material, t, slot, Channel::Roughness, layers.emissive_scale))
    };
    let metallic_roughness = orm((
        size(maps.metallic_roughness.as_ref()),
        slots.metallic_roughness,
    ));
    let occlusion = if maps.orm_shared {
        metallic_roughness.clone()
    } else {
        orm((size(maps.occlusion.as_ref().map(|o| &o.0)), slots.occlusion))
    };
    let emissive = layers.emissive.as_ref().map(|t| {
        let slot = (size(maps.emissive.as_ref()), slots.emissive);
        at_own_size(material, t, slot, Channel::Emissive, layers.emissive_scale)
    });
    WrittenChannels {
        normal,
        metallic_roughness,
        occlusion,
        emissive,
        emissive_scale: layers.emissive_scale,
    }
}

/// `baked` (at the base colour's size, on its UVs) on the source texture's own size and UVs
/// (`slot`: its size, and the map from the base colour's UVs to its own): the source's texels
/// (factors folded) where no decal reached, the baked ones resampled where one did. A slot
/// the source lacks keeps the base colour's size and UVs.
fn at_own_size(
    material: &Material,
    baked: &Texture,
    slot: (Option<(u32, u32)>, DMat3),
    channel: Channel,
    emissive_scale: f32,
) -> Texture {
    let (w, h) = (baked.width, baked.height);
    let (own, map) = slot;
    let Some((ow, oh)) = own.filter(|&s| s != (w, h) || map != DMat3::IDENTITY) else {
        return baked.clone();
    };
    // From the slot's UVs back to the base colour's (a map that cannot be undone reads as is).
    let back = Some(map.inverse())
        .filter(DMat3::is_finite)
        .unwrap_or(DMat3::IDENTITY);
    let pick = |t: LayerTextures| match channel {
        Channel::Normal => t.normal,
        Channel::Emissive => t.emissive,
        _ => t.orm,
    };
    let (Some(before), Some(mut out)) = (
        pick(base_channel_textures(
            material,
            w,
            h,
            &[channel],
            emissive_scale,
        )),
        pick(base_channel_textures(
            material,
            ow,
            oh,
            &[channel],
            emissive_scale,
        )),
    ) else {
        return baked.clone();
    };
    let touched: Vec<bool> = baked
        .texels
        .par_iter()
        .zip(&before.texels)
        .map(|(a, b)| a != b)
        .collect();
    out.texels
        .par_iter_mut()
        .enumerate()
        .for_each(|(k, texel)| {
            let (i, j) = (k as u32 % ow, k as u32 / ow);
            let uv = DVec2::new(
                (f64::from(i) + 0.5) / f64::from(ow),
                (f64::from(j) + 0.5) / f64::from(oh),
            );
            let (mut x, mut y) = (uv.x * f64::from(w) - 0.5, uv.y * f64::from(h) - 0.5);
            if map != DMat3::IDENTITY {
                let base = back.transform_point2(uv);
                x = (base.x * f64::from(w) - 0.5).rem_euclid(f64::from(w));
                y = (base.y * f64::from(h) - 0.5).rem_euclid(f64::from(h));
            }
            if let Some(v) = bilinear_where_touched(baked, &touched, x, y) {
                *texel = if channel == Channel::Normal {
                    let n = decode_unit(v).try_normalize().unwrap_or(DVec3::Z);
                    encode_unit(n, v[3])
                } else {
                    v
                };
            }
        });
    out
}

/// The bilinear sample of `t` at texel coordinates (x, y) when any of its four texels was
/// touched, else `None`.
fn bilinear_where_touched(t: &Texture, touched: &[bool], x: f64, y: f64) -> Option<[u16; 4]> {
    let cx = x.clamp(0.0, f64::from(t.width - 1));
    let cy = y.clamp(0.0, f64::from(t.height - 1));
    let (x0, y0) = (cx.floor() as u32, cy.floor() as u32);
    let (x1, y1) = ((x0 + 1).min(t.width - 1), (y0 + 1).min(t.height - 1));
    let at = |i: u32, j: u32| (j * t.width + i) as usize;
    let corners = [at(x0, y0), at(x1, y0), at(x0, y1), at(x1, y1)];
    if !corners.iter().any(|&c| touched[c]) {
        return None;
    }
    let (fx, fy) = (cx - f64::from(x0), cy - f64::from(y0));
    let weights = [
        (1.0 - fx) * (1.0 - fy),
        fx * (1.0 - fy),
        (1.0 - fx) * fy,
        fx * fy,
    ];
    Some(std::array::from_fn(|k| {
        let v: f64 = corners
            .iter()
            .zip(weights)
            .map(|(&c, wt)| f64::from(t.texels[c][k]) * wt)
            .sum();
        v.round() as u16
    }))
}
