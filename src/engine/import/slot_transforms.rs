//! Where each of a material's channel textures reads: `KHR_texture_transform` on its slot,
//! taken relative to the base colour's (whose transform the scene's UVs already carry).
//! Blender writes the extension on every slot, often alike, sometimes not.

use glam::{DMat3, DVec2};
use serde_json::Value;

use crate::engine::scene::SlotTransforms;
use crate::engine::warning::Warning;

/// A slot's UV map and the texture-coordinate set it reads.
type Read = (DMat3, u32);

/// The material's slot transforms from its base colour's UVs, and a warning for each slot that
/// reads another texture-coordinate set than the base colour (no affine map leads there: the
/// slot is read through the base colour's UVs, as before the extension).
pub(super) fn slot_transforms(m: &gltf::Material) -> (SlotTransforms, Vec<Warning>) {
    let pbr = m.pbr_metallic_roughness();
    let info = |i: Option<gltf::texture::Info>| {
        i.map(|i| match i.texture_transform() {
            Some(t) => (
                texture_transform_matrix(&t),
                t.tex_coord().unwrap_or(i.tex_coord()),
            ),
            None => (DMat3::IDENTITY, i.tex_coord()),
        })
    };
    let base = info(pbr.base_color_texture()).unwrap_or((DMat3::IDENTITY, 0));
    let normal = m
        .normal_texture()
        .map(|n| from_json(n.extension_value("KHR_texture_transform"), n.tex_coord()));
    let occlusion = m
        .occlusion_texture()
        .map(|o| from_json(o.extension_value("KHR_texture_transform"), o.tex_coord()));
    let name = m.name().unwrap_or("");
    let mut warnings = Vec::new();
    let mut relative = |slot: &str, read: Option<Read>| {
        let Some((map, set)) = read else {
            return DMat3::IDENTITY;
        };
        if set != base.1 {
            warnings.push(Warning::SlotReadsOtherSet {
                material: name.to_owned(),
                slot: slot.to_owned(),
                set,
                base_set: base.1,
            });
            return DMat3::IDENTITY;
        }
        let inverse = base.0.inverse();
        if inverse.is_finite() {
            map * inverse
        } else {
            DMat3::IDENTITY
        }
    };
    let transforms = SlotTransforms {
        normal: relative("normal", normal),
        metallic_roughness: relative("metallic-roughness", info(pbr.metallic_roughness_texture())),
        occlusion: relative("occlusion", occlusion),
        emissive: relative("emissive", info(m.emissive_texture())),
    };
    (transforms, warnings)
}

/// A `KHR_texture_transform` given as JSON (the normal and occlusion slots), on a slot reading
/// `tex_coord`: its map (T R S, as [`texture_transform_matrix`]) and the set it reads.
fn from_json(ext: Option<&Value>, tex_coord: u32) -> Read {
    let Some(ext) = ext else {
        return (DMat3::IDENTITY, tex_coord);
    };
    let pair = |key: &str, default: f64| {
        let v = ext.get(key).and_then(Value::as_array);
        let at = |k: usize| {
            v.and_then(|v| v.get(k))
                .and_then(Value::as_f64)
                .unwrap_or(default)
        };
        DVec2::new(at(0), at(1))
    };
    let r = ext.get("rotation").and_then(Value::as_f64).unwrap_or(0.0);
    let map = uv_transform(pair("offset", 0.0), r, pair("scale", 1.0));
    let set = ext
        .get("texCoord")
        .and_then(Value::as_u64)
        .map_or(tex_coord, |s| s as u32);
    (map, set)
}

/// The UV map of a `KHR_texture_transform`: translation × rotation × scale, as the extension's
/// GLSL has it (`uv' = T R S uv`, the rotation counter-clockwise by `rotation` radians).
pub fn texture_transform_matrix(t: &gltf::texture::TextureTransform<'_>) -> DMat3 {
    let [ox, oy] = t.offset().map(f64::from);
    let [sx, sy] = t.scale().map(f64::from);
    uv_transform(
        DVec2::new(ox, oy),
        f64::from(t.rotation()),
        DVec2::new(sx, sy),
    )
}

/// `KHR_texture_transform`'s `T R S` from its offset, rotation (radians) and scale.
pub fn uv_transform(offset: DVec2, rotation: f64, scale: DVec2) -> DMat3 {
    let r = rotation;
    let turn =
        DMat3::from_cols_array(&[r.cos(), r.sin(), 0.0, -r.sin(), r.cos(), 0.0, 0.0, 0.0, 1.0]);
    DMat3::from_translation(offset) * turn * DMat3::from_scale(scale)
}
