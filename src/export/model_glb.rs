//! `model.glb`: a copy of the source model whose decorated materials use the new textures.
//!
//! The source JSON is edited as JSON, so nodes, meshes, other materials, extras and extensions
//! stay as the file had them. All buffers are gathered into the GLB's binary chunk and external
//! images embedded. Primitives of a material laid out anew get their vertices split where the
//! new charts cut them (every attribute copied through the layout's vertex map), their new
//! texture coordinates and a triangle list; a mesh drawn by several nodes is copied per node, as
//! each instance has a layout of its own.

use std::collections::BTreeMap;
use std::path::Path;

use serde_json::{Value, json};

use super::channel_sizes::WrittenChannels;
use crate::engine::error::{Error, Result};
use crate::engine::import::files::{read_regular_file, uri_path};
use crate::engine::scene::Texture;

use super::encode;
use super::glb_binary::{BinBuilder, container};
use super::glb_relayout::MeshCopies;
use super::glb_writer::{Writer, array, array_mut, usize_at};
use crate::bake::LoadedModel;

/// The GLB bytes of the model at `model_path` with `textures` (composited base colours, per
/// material index), `channels` (the other channels the decals changed) and the unique layouts
/// of `model`; textures `pngs` holds are embedded as encoded there.
///
/// # Errors
/// [`Error::Model`] when the source cannot be read again or uses what the copy cannot carry
/// (sparse accessors under a new layout).
pub fn model_glb(
    model_path: &Path,
    model: &LoadedModel,
    textures: &BTreeMap<u32, Texture>,
    channels: &BTreeMap<u32, WrittenChannels>,
    pngs: &encode::EncodedPngs<'_>,
) -> Result<Vec<u8>> {
    let err = |reason: String| Error::Model {
        path: model_path.to_owned(),
        reason,
    };
    // Read again rather than kept from the load: the scene holds no file bytes (a large
    // model's, meshopt streams decoded, would be held all session for the exports that ask for
    // model.glb), and the scene cache reloads the scene when the file's modification time
    // changes, so these are the bytes the scene was made from.
    let decoded = crate::engine::import::gltf_scene::model_bytes(
        model_path,
        crate::engine::memory_budget::MemoryBudget::of_machine(),
    )?;
    // As the import reads it: integer attributes are carried as they are.
    let bytes = crate::engine::import::checks::without_required(
        &decoded,
        crate::engine::import::checks::QUANTIZATION,
    )
    .into_owned();
    let gltf = gltf::Gltf::from_slice(&bytes).map_err(|e| err(e.to_string()))?;
    let base = model_path.parent();
    let buffers = gltf::import_buffers(&gltf.document, base, gltf.blob.clone())
        .map_err(|e| err(e.to_string()))?;
    // The copy keeps the extensions the source requires.
    let json_bytes = if decoded.starts_with(b"glTF") {
        gltf::binary::Glb::from_slice(&decoded)
            .map_err(|e| err(e.to_string()))?
            .json
            .into_owned()
    } else {
        decoded.clone()
    };
    let mut doc: Value = serde_json::from_slice(&json_bytes).map_err(|e| err(e.to_string()))?;
    let mut bin = gather_buffers(&mut doc, &buffers);
    embed_images(&mut doc, &mut bin, base).map_err(err)?;
    let mut writer = Writer { doc, bin, pngs };
    let scene = &model.prepared.scene;
    let gltf_materials = array(&writer.doc, "materials").len();

    let relaid: Vec<u32> = model.layouts.iter().map(|l| l.material).collect();
    let normals: Vec<bool> = (0..scene.materials.len() as u32)
        .map(|m| Writer::gets_normals(m, model, channels))
        .collect();
    let tangents = normals
        .iter()
        .any(|&n| n)
        .then(|| &model.prepared.tangents().generated);
    // Primitives keeping their vertices get the tangents the normals were baked in.
    for (k, span) in scene.primitives.iter().enumerate() {
        let made = tangents.and_then(|t| t[k].as_ref());
        if let (Some(src), Some(made)) = (span.source, made)
            && normals[span.material as usize]
            && !relaid.contains(&span.material)
        {
            writer.add_tangents(src.mesh as usize, src.primitive as usize, made);
        }
    }
    let mut copies = MeshCopies::new(&writer.doc);
    for layout in model.layouts.iter() {
        let set = writer.layout_set(layout, scene, gltf_materials);
        for span in &layout.spans {
            let Some(source) = scene.primitives[span.span].source else {
                continue;
            };
            let mesh = copies.mesh_for(&mut writer.doc, source);
            writer
                .relay_primitive(mesh, source.primitive as usize, span, set)
                .map_err(err)?;
            if let Some(made) = tangents.and_then(|t| t[span.span].as_ref())
                && normals[layout.material as usize]
            {
                writer.add_tangents(mesh, source.primitive as usize, made);
            }
        }
        writer.set_texture(layout.material, Some(set), model, textures, gltf_materials)?;
        writer.channels_of(layout.material, Some(set), model, channels, gltf_materials)?;
    }
    for &m in textures.keys().filter(|m| !relaid.contains(m)) {
        writer.set_texture(m, None, model, textures, gltf_materials)?;
    }
    for &m in channels.keys().filter(|m| !relaid.contains(m)) {
        writer.channels_of(m, None, model, channels, gltf_materials)?;
    }
    let Writer { mut doc, bin, .. } = writer;
    doc["bufferViews"] = Value::Array(bin.views.clone());
    doc["buffers"] = json!([{ "byteLength": bin.bytes.len() }]);
    Ok(container(&doc, &bin.bytes))
}

/// Every source buffer copied into one binary chunk (16-byte aligned), the views moved to it.
fn gather_buffers(doc: &mut Value, buffers: &[gltf::buffer::Data]) -> BinBuilder {
    let mut bin = BinBuilder::default();
    let mut starts = Vec::with_capacity(buffers.len());
    for b in buffers {
        bin.align(16);
        starts.push(bin.bytes.len());
        bin.bytes.extend_from_slice(&b.0);
    }
    let mut views = std::mem::take(array_mut(doc, "bufferViews"));
    for view in &mut views {
        let buffer = usize_at(view, "buffer").unwrap_or(0);
        let offset = usize_at(view, "byteOffset").unwrap_or(0);
        view["buffer"] = json!(0);
        view["byteOffset"] = json!(starts.get(buffer).copied().unwrap_or(0) + offset);
    }
    bin.views = views;
    bin
}

/// Images in external files move into the binary chunk (data URIs stay: a GLB may hold them).
fn embed_images(
    doc: &mut Value,
    bin: &mut BinBuilder,
    base: Option<&Path>,
) -> std::result::Result<(), String> {
    let mut images = std::mem::take(array_mut(doc, "images"));
    for image in &mut images {
        let Some(uri) = image.get("uri").and_then(Value::as_str).map(str::to_owned) else {
            continue;
        };
        if uri.starts_with("data:") {
            continue;
        }
        let file = uri_path(&uri).map_err(|e| format!("its image {e}"))?;
        let path = base.map_or_else(|| file.clone(), |b| b.join(&file));
        let data = read_regular_file(&path).map_err(|e| format!("cannot read its image: {e}"))?;
        let png = file
            .extension()
            .is_some_and(|e| e.eq_ignore_ascii_case("png"));
        let mime = if png { "image/png" } else { "image/jpeg" };
        let view = bin.push(&data, None);
        if let Some(obj) = image.as_object_mut() {
            obj.remove("uri");
            obj.insert("bufferView".into(), json!(view));
            obj.insert("mimeType".into(), json!(mime));
        }
    }
    doc["images"] = Value::Array(images);
    Ok(())
}

impl Writer<'_> {
    /// Gives material `m` its new texture: an embedded PNG read through set `relaid` (a new
    /// layout, clamped) or through the set it used before.
    fn set_texture(
        &mut self,
        m: u32,
        relaid: Option<u32>,
        model: &LoadedModel,
        textures: &BTreeMap<u32, Texture>,
        gltf_materials: usize,
    ) -> Result<()> {
        let scene = &model.prepared.scene;
        let material = &scene.materials[m as usize];
        let Some(texture) = textures.get(&m).or(material.texture.as_ref()) else {
            return Ok(());
        };
        let png = self.pngs.png(texture, &material.name)?;
        let view = self.bin.push(&png, None);
        let images = array_mut(&mut self.doc, "images");
        images.push(json!({ "bufferView": view, "mimeType": "image/png", "name": material.name }));
        let image = images.len() - 1;
        if m as usize >= gltf_materials {
            let index = self.ensure_material(m, model, gltf_materials);
            return self.point_material(index, image, relaid, None, true);
        }
        let m = m as usize;
        let info = self.doc["materials"][m]
            .get("pbrMetallicRoughness")
            .and_then(|p| p.get("baseColorTexture"))
            .cloned();
        let had_texture = info.is_some();
        self.point_material(m, image, relaid, info, !had_texture)
    }

    /// The glTF index of the scene's material `m`: the default material of primitives that
    /// named none (past the file's `gltf_materials`) becomes a real one the first time.
    fn ensure_material(&mut self, m: u32, model: &LoadedModel, gltf_materials: usize) -> usize {
        if (m as usize) < gltf_materials {
            return m as usize;
        }
        let name = model.prepared.scene.materials[m as usize].name.clone();
        if array(&self.doc, "materials").len() > gltf_materials {
            return gltf_materials;
        }
        let materials = array_mut(&mut self.doc, "materials");
        materials.push(json!({ "name": name, "pbrMetallicRoughness": {} }));
        let index = materials.len() - 1;
        for mesh in array_mut(&mut self.doc, "meshes") {
            for prim in array_mut(mesh, "primitives") {
                if prim.get("material").is_none() {
                    prim["material"] = json!(index);
                }
            }
        }
        index
    }

    /// Gives material `m` the channel textures the decals changed (and, relaid through set
    /// `relaid`, its own on the new layout), read like its base colour.
    fn channels_of(
        &mut self,
        m: u32,
        relaid: Option<u32>,
        model: &LoadedModel,
        channels: &BTreeMap<u32, WrittenChannels>,
        gltf_materials: usize,
    ) -> Result<()> {
        let index = self.ensure_material(m, model, gltf_materials);
        let base = self.doc["materials"][index]
            .get("pbrMetallicRoughness")
            .and_then(|p| p.get("baseColorTexture"))
            .cloned();
        let sampler = base
            .as_ref()
            .and_then(|i| usize_at(i, "index"))
            .and_then(|t| self.doc["textures"].get(t))
            .and_then(|t| t.get("sampler"))
            .cloned();
        let set = model
            .prepared
            .scene
            .primitives
            .iter()
            .find(|p| p.material == m)
            .and_then(|p| p.source)
            .map_or(0, |s| s.texcoord_set);
        let info = match (relaid, base) {
            (Some(set), _) => json!({ "texCoord": set }),
            (None, Some(mut info)) => {
                if let Some(obj) = info.as_object_mut() {
                    obj.remove("index");
                }
                info
            }
            (None, None) => json!({ "texCoord": set }),
        };
        self.set_channels(m, index, &info, sampler.as_ref(), model, channels)
    }

    fn point_material(
        &mut self,
        m: usize,
        image: usize,
        relaid: Option<u32>,
        info: Option<Value>,
        factor_baked: bool,
    ) -> Result<()> {
        let old_sampler = info
            .as_ref()
            .and_then(|i| usize_at(i, "index"))
            .and_then(|t| self.doc["textures"].get(t))
            .and_then(|t| t.get("sampler"))
            .cloned();
        let sampler = match (relaid, old_sampler) {
            (Some(_), _) => {
                let samplers = array_mut(&mut self.doc, "samplers");
                samplers.push(
                    json!({ "magFilter": 9729, "minFilter": 9987, "wrapS": 33071, "wrapT": 33071 }),
                );
                Some(json!(samplers.len() - 1))
            }
            (None, s) => s,
        };
        let mut texture = json!({ "source": image });
        if let Some(s) = sampler {
            texture["sampler"] = s;
        }
        let textures = array_mut(&mut self.doc, "textures");
        textures.push(texture);
        let texture_index = textures.len() - 1;
        let new_info = match (relaid, info) {
            (Some(set), _) => json!({ "index": texture_index, "texCoord": set }),
            (None, Some(mut old)) => {
                old["index"] = json!(texture_index);
                old
            }
            (None, None) => json!({ "index": texture_index }),
        };
        let material = &mut self.doc["materials"][m];
        if !material
            .get("pbrMetallicRoughness")
            .is_some_and(Value::is_object)
        {
            material["pbrMetallicRoughness"] = json!({});
        }
        let pbr = &mut material["pbrMetallicRoughness"];
        pbr["baseColorTexture"] = new_info;
        if factor_baked && let Some(obj) = pbr.as_object_mut() {
            // The new texture holds the factor's colour.
            obj.remove("baseColorFactor");
        }
        Ok(())
    }
}
