//! `model.glb`'s normal, occlusion/roughness/metallic and emissive channels: the textures the
//! decals changed (factors folded in, so set to 1), a relaid material's own channel textures on
//! its new layout, and the MikkTSpace tangents the baked normals were encoded in, added to the
//! primitives whose file has no TANGENT.

use std::collections::BTreeMap;

use serde_json::{Value, json};

use super::channel_sizes::WrittenChannels;
use crate::bake::LoadedModel;
use crate::engine::error::Result;
use crate::engine::scene::Texture;

use super::glb_binary::floats;
use super::glb_writer::{ARRAY_BUFFER, FLOAT, Writer, array_mut};

/// One channel texture to reference, and whether it holds its factors (then set to 1).
struct ChannelImage<'a> {
    texture: &'a Texture,
    folded: bool,
}

/// The textures of one material's channels to write.
#[derive(Default)]
struct MaterialChannels<'a> {
    normal: Option<ChannelImage<'a>>,
    metallic_roughness: Option<ChannelImage<'a>>,
    occlusion: Option<ChannelImage<'a>>,
    emissive: Option<ChannelImage<'a>>,
    emissive_scale: f32,
}

/// The channel textures material `m` gets: the bake's where a decal changed them, else (for a
/// relaid material, whose old textures read the old UVs) its own re-baked ones.
fn material_channels<'a>(
    m: u32,
    relaid: bool,
    model: &'a LoadedModel,
    channels: &'a BTreeMap<u32, WrittenChannels>,
) -> MaterialChannels<'a> {
    let maps = &model.prepared.scene.materials[m as usize].maps;
    let baked = channels.get(&m);
    let from_bake = |t: Option<&'a Texture>| {
        t.map(|texture| ChannelImage {
            texture,
            folded: true,
        })
    };
    let own = |t: Option<&'a Texture>| {
        t.filter(|_| relaid).map(|texture| ChannelImage {
            texture,
            folded: false,
        })
    };
    MaterialChannels {
        normal: from_bake(baked.and_then(|b| b.normal.as_ref()))
            .or_else(|| own(maps.normal.as_ref().map(|n| &n.0))),
        metallic_roughness: from_bake(baked.and_then(|b| b.metallic_roughness.as_ref()))
            .or_else(|| own(maps.metallic_roughness.as_ref())),
        occlusion: from_bake(baked.and_then(|b| b.occlusion.as_ref()))
            .or_else(|| own(maps.occlusion.as_ref().map(|o| &o.0))),
        emissive: from_bake(baked.and_then(|b| b.emissive.as_ref()))
            .or_else(|| own(maps.emissive.as_ref())),
        emissive_scale: baked
            .filter(|b| b.emissive.is_some())
            .map_or(1.0, |b| b.emissive_scale),
    }
}

impl Writer<'_> {
    /// Points glTF material `index` (the scene's material `m`) at its channel textures, read
    /// like its base colour (`info`: the base colour's texture info without its index).
    pub(super) fn set_channels(
        &mut self,
        m: u32,
        index: usize,
        info: &Value,
        sampler: Option<&Value>,
        model: &LoadedModel,
        channels: &BTreeMap<u32, WrittenChannels>,
    ) -> Result<()> {
        let relaid = model.layouts.iter().any(|l| l.material == m);
        let c = material_channels(m, relaid, model, channels);
        let name = model.prepared.scene.materials[m as usize].name.clone();
        // Occlusion and metallic-roughness in one image where the source had them so.
        let shared_orm = model.prepared.scene.materials[m as usize].maps.orm_shared
            || matches!((&c.metallic_roughness, &c.occlusion), (Some(a), Some(b)) if std::ptr::eq(a.texture, b.texture));
        // A slot the source has keeps its own texCoord and transform (its texture was written
        // on its own UVs); one made anew reads like the base colour.
        let own = |key: &[&str]| {
            let mut v = (!relaid)
                .then(|| self.material_field(index, key))
                .flatten()?;
            if let Some(o) = v.as_object_mut() {
                for k in ["index", "scale", "strength"] {
                    o.remove(k);
                }
            }
            Some(v)
        };
        let normal_info = own(&["normalTexture"]).unwrap_or_else(|| info.clone());
        let mr_template = own(&["pbrMetallicRoughness", "metallicRoughnessTexture"])
            .unwrap_or_else(|| info.clone());
        let occlusion_info = own(&["occlusionTexture"]).unwrap_or_else(|| info.clone());
        let emissive_info = own(&["emissiveTexture"]).unwrap_or_else(|| info.clone());
        if let Some(n) = &c.normal {
            let mut i =
                self.texture_info(n.texture, &format!("{name}.normal"), &normal_info, sampler)?;
            if !n.folded
                && let Some(scale) = self.material_field(index, &["normalTexture", "scale"])
            {
                i["scale"] = scale;
            }
            self.doc["materials"][index]["normalTexture"] = i;
        }
        let mut mr_info = None;
        if let Some(mr) = &c.metallic_roughness {
            let i = self.texture_info(
                mr.texture,
                &format!("{name}.metallic_roughness"),
                &mr_template,
                sampler,
            )?;
            mr_info = Some(i.clone());
            let pbr = self.pbr(index);
            pbr["metallicRoughnessTexture"] = i;
            if mr.folded
                && let Some(obj) = pbr.as_object_mut()
            {
                obj.remove("metallicFactor");
                obj.remove("roughnessFactor");
            }
        }
        if let Some(o) = &c.occlusion {
            let mut i = match (&mr_info, shared_orm) {
                (Some(mr), true) => mr.clone(),
                _ => self.texture_info(
                    o.texture,
                    &format!("{name}.occlusion"),
                    &occlusion_info,
                    sampler,
                )?,
            };
            if !o.folded
                && let Some(s) = self.material_field(index, &["occlusionTexture", "strength"])
            {
                i["strength"] = s;
            }
            self.doc["materials"][index]["occlusionTexture"] = i;
        }
        if let Some(e) = &c.emissive {
            let i = self.texture_info(
                e.texture,
                &format!("{name}.emissive"),
                &emissive_info,
                sampler,
            )?;
            let material = &mut self.doc["materials"][index];
            material["emissiveTexture"] = i;
            if e.folded {
                material["emissiveFactor"] = json!([1.0, 1.0, 1.0]);
                if c.emissive_scale > 1.0 {
                    material["extensions"]["KHR_materials_emissive_strength"] =
                        json!({ "emissiveStrength": c.emissive_scale });
                    let used = array_mut(&mut self.doc, "extensionsUsed");
                    if !used.iter().any(|u| u == "KHR_materials_emissive_strength") {
                        used.push(json!("KHR_materials_emissive_strength"));
                    }
                } else if let Some(ext) = material
                    .get_mut("extensions")
                    .and_then(Value::as_object_mut)
                {
                    ext.remove("KHR_materials_emissive_strength");
                }
            }
        }
        Ok(())
    }

    /// Whether material `m` gets a normal texture in `model.glb` (then its primitives need
    /// tangents).
    pub(super) fn gets_normals(
        m: u32,
        model: &LoadedModel,
        channels: &BTreeMap<u32, WrittenChannels>,
    ) -> bool {
        let relaid = model.layouts.iter().any(|l| l.material == m);
        material_channels(m, relaid, model, channels)
            .normal
            .is_some()
    }

    /// Adds the tangents `tangents` (the primitive's vertex order) as its TANGENT, unless it has
    /// one.
    pub(super) fn add_tangents(&mut self, mesh: usize, primitive: usize, tangents: &[[f32; 4]]) {
        let prim = &self.doc["meshes"][mesh]["primitives"][primitive];
        if prim["attributes"].get("TANGENT").is_some() {
            return;
        }
        let view = self.bin.push(&floats(tangents), Some(ARRAY_BUFFER));
        let accessor = self.push_accessor(json!({
            "bufferView": view, "componentType": FLOAT, "count": tangents.len(), "type": "VEC4"
        }));
        self.doc["meshes"][mesh]["primitives"][primitive]["attributes"]["TANGENT"] =
            json!(accessor);
    }

    fn pbr(&mut self, index: usize) -> &mut Value {
        let material = &mut self.doc["materials"][index];
        if !material
            .get("pbrMetallicRoughness")
            .is_some_and(Value::is_object)
        {
            material["pbrMetallicRoughness"] = json!({});
        }
        &mut material["pbrMetallicRoughness"]
    }

    fn material_field(&self, index: usize, path: &[&str]) -> Option<Value> {
        let mut v = self.doc.get("materials")?.get(index)?;
        for key in path {
            v = v.get(key)?;
        }
        Some(v.clone())
    }

    /// An embedded PNG of `texture` as a texture info like `template` (its texCoord and
    /// transform), with `sampler`.
    fn texture_info(
        &mut self,
        texture: &Texture,
        name: &str,
        template: &Value,
        sampler: Option<&Value>,
    ) -> Result<Value> {
        let png = self.pngs.png(texture, name)?;
        let view = self.bin.push(&png, None);
        let images = array_mut(&mut self.doc, "images");
        images.push(json!({ "bufferView": view, "mimeType": "image/png", "name": name }));
        let image = images.len() - 1;
        let mut t = json!({ "source": image });
        if let Some(s) = sampler {
            t["sampler"] = s.clone();
        }
        let textures = array_mut(&mut self.doc, "textures");
        textures.push(t);
        let mut info = template.clone();
        info["index"] = json!(textures.len() - 1);
        Ok(info)
    }
}
