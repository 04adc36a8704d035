//! `model.glb`: a copy of the source model whose decorated materials use the new textures.
//!
//! The source JSON is edited as JSON, so nodes, meshes, other materials, extras and extensions
//! stay as the file had them. All buffers are gathered into the GLB's binary chunk and external
//! images embedded. Primitives of a material laid out anew get their vertices split where the
//! new charts cut them (every attribute copied through the layout's vertex map), their new
//! texture coordinates and a triangle list; a mesh drawn by several nodes is copied per node, as
//! each instance has a layout of its own.

use std::collections::{BTreeMap, HashMap};
use std::path::Path;

use serde_json::{Map, Value, json};

use super::channel_sizes::WrittenChannels;
use crate::engine::error::{Error, Result};
use crate::engine::import::files::{read_regular_file, uri_path};
use crate::engine::scene::{PrimitiveSource, Texture};
use crate::engine::texels::unique_layout::{MaterialLayout, RelaidSpan};

use super::encode;
use super::glb_binary::{BinBuilder, container, floats};
use crate::bake::LoadedModel;

pub(super) const ARRAY_BUFFER: u32 = 34962;
const ELEMENT_ARRAY_BUFFER: u32 = 34963;
pub(super) const FLOAT: u64 = 5126;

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
    let decoded = crate::engine::import::gltf_scene::model_bytes(model_path)?;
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

fn array<'a>(doc: &'a Value, key: &str) -> &'a [Value] {
    doc.get(key)
        .and_then(Value::as_array)
        .map_or(&[], Vec::as_slice)
}

pub(super) fn array_mut<'a>(doc: &'a mut Value, key: &str) -> &'a mut Vec<Value> {
    if !doc.get(key).is_some_and(Value::is_array) {
        doc[key] = json!([]);
    }
    match doc.get_mut(key) {
        Some(Value::Array(a)) => a,
        _ => unreachable!("just made an array"),
    }
}

fn usize_at(v: &Value, key: &str) -> Option<usize> {
    v.get(key).and_then(Value::as_u64).map(|x| x as usize)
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

/// Which mesh each node's relaid primitives go into: the first node keeps the mesh, later
/// nodes drawing it get copies of the source mesh.
struct MeshCopies {
    source_meshes: Vec<Value>,
    owner: HashMap<u32, u32>,
    copies: HashMap<(u32, u32), usize>,
}

impl MeshCopies {
    fn new(doc: &Value) -> Self {
        Self {
            source_meshes: array(doc, "meshes").to_vec(),
            owner: HashMap::new(),
            copies: HashMap::new(),
        }
    }

    fn mesh_for(&mut self, doc: &mut Value, s: PrimitiveSource) -> usize {
        let owner = *self.owner.entry(s.mesh).or_insert(s.node);
        if owner == s.node {
            return s.mesh as usize;
        }
        if let Some(&m) = self.copies.get(&(s.node, s.mesh)) {
            return m;
        }
        let copy = self.source_meshes[s.mesh as usize].clone();
        let meshes = array_mut(doc, "meshes");
        meshes.push(copy);
        let index = meshes.len() - 1;
        doc["nodes"][s.node as usize]["mesh"] = json!(index);
        self.copies.insert((s.node, s.mesh), index);
        index
    }
}

pub(super) struct Writer<'a> {
    pub(super) doc: Value,
    pub(super) bin: BinBuilder,
    /// The export's PNGs, embedded as they are.
    pub(super) pngs: &'a encode::EncodedPngs<'a>,
}

/// Bytes per component and components per element of an accessor.
fn element_layout(accessor: &Value) -> Option<(usize, usize)> {
    let size = match accessor.get("componentType")?.as_u64()? {
        5120 | 5121 => 1,
        5122 | 5123 => 2,
        5125 | 5126 => 4,
        _ => return None,
    };
    let comps = match accessor.get("type")?.as_str()? {
        "SCALAR" => 1,
        "VEC2" => 2,
        "VEC3" => 3,
        "VEC4" | "MAT2" => 4,
        "MAT3" => 9,
        "MAT4" => 16,
        _ => return None,
    };
    Some((size, comps))
}

impl Writer<'_> {
    /// The texture coordinate set a relaid material's base colour reads: the set it read
    /// before, unless another of its textures reads that set too (then a new set after the
    /// primitives' last one).
    fn layout_set(
        &self,
        layout: &MaterialLayout,
        scene: &crate::engine::scene::Scene,
        gltf_materials: usize,
    ) -> u32 {
        let mut old = 0;
        let mut highest = 0;
        for span in &layout.spans {
            if let Some(s) = scene.primitives[span.span].source {
                old = s.texcoord_set;
                let prim = &self.doc["meshes"][s.mesh as usize]["primitives"][s.primitive as usize];
                let sets = prim
                    .get("attributes")
                    .and_then(Value::as_object)
                    .map_or(0, |a| {
                        a.keys().filter(|k| k.starts_with("TEXCOORD_")).count() as u32
                    });
                highest = highest.max(sets);
            }
        }
        let m = layout.material as usize;
        let shared = m < gltf_materials && {
            // Its base colour and channel textures all move to the new layout.
            let mut material = self.doc["materials"][m].clone();
            if let Some(pbr) = material
                .get_mut("pbrMetallicRoughness")
                .and_then(Value::as_object_mut)
            {
                pbr.remove("baseColorTexture");
                pbr.remove("metallicRoughnessTexture");
            }
            if let Some(obj) = material.as_object_mut() {
                for key in ["normalTexture", "occlusionTexture", "emissiveTexture"] {
                    obj.remove(key);
                }
            }
            texture_sets(&material).contains(&old)
        };
        if shared { highest } else { old }
    }

    /// Copies accessor `index` through `xref` into a new accessor; returns its index.
    fn remap_accessor(&mut self, index: usize, xref: &[u32]) -> std::result::Result<usize, String> {
        let accessor = self.doc["accessors"][index].clone();
        if accessor.get("sparse").is_some() {
            return Err(format!(
                "accessor {index} is sparse, which a new UV layout cannot carry"
            ));
        }
        let (size, comps) = element_layout(&accessor)
            .ok_or_else(|| format!("accessor {index} has an unknown component type or type"))?;
        let elem = size * comps;
        let padded = elem.next_multiple_of(4);
        let mut data = vec![0u8; padded * xref.len()];
        if let Some(view_index) = usize_at(&accessor, "bufferView") {
            let view = &self.bin.views[view_index];
            let stride = usize_at(view, "byteStride").unwrap_or(elem);
            let start = usize_at(view, "byteOffset").unwrap_or(0)
                + usize_at(&accessor, "byteOffset").unwrap_or(0);
            for (k, &x) in xref.iter().enumerate() {
                let from = start + x as usize * stride;
                let src = self
                    .bin
                    .bytes
                    .get(from..from + elem)
                    .ok_or_else(|| format!("accessor {index} reads past its buffer"))?;
                data[k * padded..k * padded + elem].copy_from_slice(src);
            }
        }
        let view = self.bin.push(&data, Some(ARRAY_BUFFER));
        if padded != elem {
            self.bin.views[view]["byteStride"] = json!(padded);
        }
        let mut out = accessor;
        let obj = out.as_object_mut().ok_or("an accessor is not an object")?;
        obj.remove("byteOffset");
        obj.insert("bufferView".into(), json!(view));
        obj.insert("count".into(), json!(xref.len()));
        if obj.contains_key("min") || obj.contains_key("max") {
            obj.remove("min");
            obj.remove("max");
            let kind = obj.get("componentType").and_then(Value::as_u64);
            if let Some((lo, hi)) = kind.and_then(|k| bounds(&data, padded, comps, k)) {
                obj.insert("min".into(), Value::Array(lo));
                obj.insert("max".into(), Value::Array(hi));
            }
        }
        Ok(self.push_accessor(out))
    }

    pub(super) fn push_accessor_value(&mut self, accessor: Value) -> usize {
        self.push_accessor(accessor)
    }

    fn push_accessor(&mut self, accessor: Value) -> usize {
        let accessors = array_mut(&mut self.doc, "accessors");
        accessors.push(accessor);
        accessors.len() - 1
    }

    /// Rewrites one primitive onto its new vertices and texture coordinates.
    fn relay_primitive(
        &mut self,
        mesh: usize,
        primitive: usize,
        span: &RelaidSpan,
        set: u32,
    ) -> std::result::Result<(), String> {
        let prim = self.doc["meshes"][mesh]["primitives"][primitive].clone();
        let mut attributes = Map::new();
        for (name, acc) in prim
            .get("attributes")
            .and_then(Value::as_object)
            .into_iter()
            .flatten()
        {
            let index = acc
                .as_u64()
                .ok_or("an attribute is not an accessor index")? as usize;
            attributes.insert(name.clone(), json!(self.remap_accessor(index, &span.xref)?));
        }
        let uv_view = self.bin.push(&floats(&span.uvs), Some(ARRAY_BUFFER));
        let uv = self.push_accessor(json!({
            "bufferView": uv_view, "componentType": FLOAT, "count": span.uvs.len(), "type": "VEC2"
        }));
        attributes.insert(format!("TEXCOORD_{set}"), json!(uv));
        // Sets are numbered without gaps.
        for k in 0..set {
            attributes
                .entry(format!("TEXCOORD_{k}"))
                .or_insert_with(|| json!(uv));
        }
        let mut targets = Vec::new();
        for target in prim
            .get("targets")
            .and_then(Value::as_array)
            .into_iter()
            .flatten()
        {
            let mut t = Map::new();
            for (name, acc) in target.as_object().into_iter().flatten() {
                let index = acc
                    .as_u64()
                    .ok_or("a morph target is not an accessor index")?;
                t.insert(
                    name.clone(),
                    json!(self.remap_accessor(index as usize, &span.xref)?),
                );
            }
            targets.push(Value::Object(t));
        }
        let indices: Vec<u8> = span
            .triangles
            .iter()
            .flatten()
            .flat_map(|i| i.to_le_bytes())
            .collect();
        let index_view = self.bin.push(&indices, Some(ELEMENT_ARRAY_BUFFER));
        let index_accessor = self.push_accessor(json!({
            "bufferView": index_view, "componentType": 5125,
            "count": span.triangles.len() * 3, "type": "SCALAR"
        }));
        let out = &mut self.doc["meshes"][mesh]["primitives"][primitive];
        out["attributes"] = Value::Object(attributes);
        out["indices"] = json!(index_accessor);
        if !targets.is_empty() {
            out["targets"] = Value::Array(targets);
        }
        if let Some(obj) = out.as_object_mut() {
            obj.remove("mode");
        }
        Ok(())
    }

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

/// The texture coordinate sets any texture of a material reads (texture infos anywhere in it).
fn texture_sets(v: &Value) -> Vec<u32> {
    let mut out = Vec::new();
    match v {
        Value::Object(obj) => {
            if obj.contains_key("index") && obj.get("index").is_some_and(Value::is_u64) {
                out.push(obj.get("texCoord").and_then(Value::as_u64).unwrap_or(0) as u32);
            }
            for child in obj.values() {
                out.extend(texture_sets(child));
            }
        }
        Value::Array(a) => a.iter().for_each(|c| out.extend(texture_sets(c))),
        _ => {}
    }
    out
}

/// The per-component least and greatest values of elements of `comps` components of
/// `component_type` (a quantised accessor's in its integers, as glTF stores them); `None` for no
/// elements or an unknown type.
fn bounds(
    data: &[u8],
    stride: usize,
    comps: usize,
    component_type: u64,
) -> Option<(Vec<Value>, Vec<Value>)> {
    let size = match component_type {
        5120 | 5121 => 1,
        5122 | 5123 => 2,
        5125 | FLOAT => 4,
        _ => return None,
    };
    let value = |b: &[u8]| -> f64 {
        match component_type {
            5120 => f64::from(b[0] as i8),
            5121 => f64::from(b[0]),
            5122 => f64::from(i16::from_le_bytes([b[0], b[1]])),
            5123 => f64::from(u16::from_le_bytes([b[0], b[1]])),
            5125 => f64::from(u32::from_le_bytes([b[0], b[1], b[2], b[3]])),
            _ => f64::from(f32::from_le_bytes([b[0], b[1], b[2], b[3]])),
        }
    };
    let mut lo = vec![f64::INFINITY; comps];
    let mut hi = vec![f64::NEG_INFINITY; comps];
    for elem in data.chunks_exact(stride) {
        for c in 0..comps {
            let v = value(elem.get(size * c..size * (c + 1))?);
            lo[c] = lo[c].min(v);
            hi[c] = hi[c].max(v);
        }
    }
    if lo.iter().any(|v| !v.is_finite()) {
        return None;
    }
    // Integers stay integers in the JSON; floats are the f32 values they are.
    let json_of = |v: f64| {
        if component_type == FLOAT {
            json!(v as f32)
        } else {
            json!(v as i64)
        }
    };
    Some((
        lo.into_iter().map(json_of).collect(),
        hi.into_iter().map(json_of).collect(),
    ))
}
