//! `model.glb` for a material laid out anew: its primitives' vertices split where the new charts
//! cut them (every attribute copied through the layout's vertex map, with min/max where the
//! spec asks for them), the new texture coordinates in a set of their own where another texture
//! reads the old one, and a mesh drawn by several nodes copied per node.

use std::collections::HashMap;

use serde_json::{Map, Value, json};

use super::glb_binary::floats;
use super::glb_writer::{
    ARRAY_BUFFER, ELEMENT_ARRAY_BUFFER, FLOAT, Writer, array, array_mut, usize_at,
};

/// `componentType` UNSIGNED_INT as the JSON holds it.
const UNSIGNED_INT: u64 = gltf::json::accessor::UNSIGNED_INT as u64;
use crate::engine::import::checks::{component_size, element_layout};
use crate::engine::scene::PrimitiveSource;
use crate::engine::texels::unique_layout::{MaterialLayout, RelaidSpan};

/// Which mesh each node's relaid primitives go into: the first node keeps the mesh, later
/// nodes drawing it get copies of the source mesh.
pub(super) struct MeshCopies {
    source_meshes: Vec<Value>,
    owner: HashMap<u32, u32>,
    copies: HashMap<(u32, u32), usize>,
}

impl MeshCopies {
    pub(super) fn new(doc: &Value) -> Self {
        Self {
            source_meshes: array(doc, "meshes").to_vec(),
            owner: HashMap::new(),
            copies: HashMap::new(),
        }
    }

    pub(super) fn mesh_for(&mut self, doc: &mut Value, s: PrimitiveSource) -> usize {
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

impl Writer<'_> {
    /// The texture coordinate set a relaid material's base colour reads: the set it read
    /// before, unless another of its textures reads that set too (then a new set after the
    /// primitives' last one).
    pub(super) fn layout_set(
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

    /// Rewrites one primitive onto its new vertices and texture coordinates.
    pub(super) fn relay_primitive(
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
            "bufferView": index_view, "componentType": UNSIGNED_INT,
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
    let size = component_size(component_type)? as usize;
    use gltf::json::accessor::{BYTE, SHORT, UNSIGNED_BYTE, UNSIGNED_INT, UNSIGNED_SHORT};
    let kind = u32::try_from(component_type).ok()?;
    let value = |b: &[u8]| -> f64 {
        match kind {
            BYTE => f64::from(b[0] as i8),
            UNSIGNED_BYTE => f64::from(b[0]),
            SHORT => f64::from(i16::from_le_bytes([b[0], b[1]])),
            UNSIGNED_SHORT => f64::from(u16::from_le_bytes([b[0], b[1]])),
            UNSIGNED_INT => f64::from(u32::from_le_bytes([b[0], b[1], b[2], b[3]])),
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
