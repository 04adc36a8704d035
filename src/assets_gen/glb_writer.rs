//! A minimal GLB writer for the generated assets: triangle meshes with normals and one UV set,
//! each mesh with a material whose base color texture is an embedded PNG.

use serde_json::{Value, json};

use crate::export::glb_binary::{BinBuilder, container, floats};

/// One mesh of a generated model.
pub struct MeshData {
    /// Node and mesh name.
    pub name: String,
    /// Positions.
    pub positions: Vec<[f32; 3]>,
    /// Unit normals.
    pub normals: Vec<[f32; 3]>,
    /// Texture coordinates (glTF: v downward).
    pub uvs: Vec<[f32; 2]>,
    /// Tangents (xyz, w the bitangent's sign); empty for none.
    pub tangents: Vec<[f32; 4]>,
    /// Triangles.
    pub indices: Vec<u32>,
    /// Index into the model's materials.
    pub material: usize,
}

/// A material with an embedded PNG base color texture (and maybe others).
#[derive(Default)]
pub struct MaterialData {
    /// Name.
    pub name: String,
    /// PNG bytes.
    pub png: Vec<u8>,
    /// PNG bytes of a normal texture.
    pub normal_png: Option<Vec<u8>>,
    /// PNG bytes of a metallic-roughness texture.
    pub metallic_roughness_png: Option<Vec<u8>>,
}

/// The GLB bytes of a model.
pub fn glb(meshes: &[MeshData], materials: &[MaterialData]) -> Vec<u8> {
    let mut bin = BinBuilder::default();
    let mut accessors = Vec::new();
    let mut gltf_meshes = Vec::new();
    for m in meshes {
        let (mut lo, mut hi) = ([f32::MAX; 3], [f32::MIN; 3]);
        for p in &m.positions {
            for k in 0..3 {
                lo[k] = lo[k].min(p[k]);
                hi[k] = hi[k].max(p[k]);
            }
        }
        let n = m.positions.len();
        let pv = bin.push(&floats(&m.positions), Some(34962));
        accessors.push(json!({ "bufferView": pv, "componentType": 5126, "count": n, "type": "VEC3", "min": lo, "max": hi }));
        let nv = bin.push(&floats(&m.normals), Some(34962));
        accessors
            .push(json!({ "bufferView": nv, "componentType": 5126, "count": n, "type": "VEC3" }));
        let tv = bin.push(&floats(&m.uvs), Some(34962));
        accessors
            .push(json!({ "bufferView": tv, "componentType": 5126, "count": n, "type": "VEC2" }));
        let idx: Vec<u8> = m.indices.iter().flat_map(|i| i.to_le_bytes()).collect();
        let iv = bin.push(&idx, Some(34963));
        accessors.push(json!({ "bufferView": iv, "componentType": 5125, "count": m.indices.len(), "type": "SCALAR" }));
        let a = accessors.len() - 4;
        let mut attributes = json!({ "POSITION": a, "NORMAL": a + 1, "TEXCOORD_0": a + 2 });
        if !m.tangents.is_empty() {
            let v = bin.push(&floats(&m.tangents), Some(34962));
            accessors.push(json!({ "bufferView": v, "componentType": 5126, "count": m.tangents.len(), "type": "VEC4" }));
            attributes["TANGENT"] = json!(accessors.len() - 1);
        }
        gltf_meshes.push(json!({
            "name": m.name,
            "primitives": [{
                "attributes": attributes,
                "indices": a + 3,
                "material": m.material,
                "mode": 4
            }]
        }));
    }
    let mut images = Vec::new();
    let mut gltf_materials = Vec::new();
    for mat in materials {
        let mut image = |png: &[u8]| {
            let v = bin.push(png, None);
            images.push(json!({ "bufferView": v, "mimeType": "image/png" }));
            images.len() - 1
        };
        let base = image(&mat.png);
        let mut m = json!({
            "name": mat.name,
            "pbrMetallicRoughness": { "baseColorTexture": { "index": base }, "metallicFactor": 0.0, "roughnessFactor": 0.6 }
        });
        if let Some(png) = &mat.normal_png {
            m["normalTexture"] = json!({ "index": image(png) });
        }
        if let Some(png) = &mat.metallic_roughness_png {
            m["pbrMetallicRoughness"]["metallicRoughnessTexture"] = json!({ "index": image(png) });
        }
        gltf_materials.push(m);
    }
    bin.align(4);
    let textures: Vec<Value> = (0..images.len())
        .map(|i| json!({ "sampler": 0, "source": i }))
        .collect();
    let nodes: Vec<Value> = meshes
        .iter()
        .enumerate()
        .map(|(i, m)| json!({ "name": m.name, "mesh": i }))
        .collect();
    let doc = json!({
        "asset": { "version": "2.0", "generator": "isodecal asset generator" },
        "scene": 0,
        "scenes": [{ "nodes": (0..meshes.len()).collect::<Vec<_>>() }],
        "nodes": nodes,
        "meshes": gltf_meshes,
        "accessors": accessors,
        "bufferViews": bin.views,
        "buffers": [{ "byteLength": bin.bytes.len() }],
        "materials": gltf_materials,
        "textures": textures,
        "images": images,
        "samplers": [{ "magFilter": 9729, "minFilter": 9987, "wrapS": 10497, "wrapT": 10497 }]
    });
    container(&doc, &bin.bytes)
}
