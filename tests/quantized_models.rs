//! `KHR_mesh_quantization` (as `gltfpack` writes it): positions and UVs as normalised 16-bit
//! integers, dequantised by the node's transform, take a decal where the same model in floats
//! does.

mod common;

use std::path::Path;

use serde_json::json;

/// A half cylinder of `n`×`n` quads over [-1, 1] × [0, 1] × [0, 1]: in floats, or quantised
/// (u16 normalised positions in the unit cube, scaled back by the node; u16 normalised UVs).
fn half_cylinder(path: &Path, quantized: bool) {
    let n: u32 = 24;
    let q = |x: f64| (x.clamp(0.0, 1.0) * 65535.0).round() as u16;
    let (mut pos, mut uvs, mut idx) = (Vec::new(), Vec::new(), Vec::new());
    for j in 0..=n {
        for i in 0..=n {
            let (u, v) = (f64::from(i) / f64::from(n), f64::from(j) / f64::from(n));
            let a = std::f64::consts::PI * (u - 0.5) * 0.8;
            // In the unit cube: x from [-1, 1], y and z from [0, 1].
            let unit = [(a.sin() + 1.0) / 2.0, 1.0 - v, a.cos()];
            let qu = unit.map(q);
            let uv = [0.05 + 0.9 * u, 0.05 + 0.9 * v].map(q);
            if quantized {
                for c in qu {
                    pos.extend(c.to_le_bytes());
                }
                pos.extend([0, 0]); // 4-byte aligned elements
                for c in uv {
                    uvs.extend(c.to_le_bytes());
                }
            } else {
                let world = [
                    f64::from(qu[0]) / 65535.0 * 2.0 - 1.0,
                    f64::from(qu[1]) / 65535.0,
                    f64::from(qu[2]) / 65535.0,
                ];
                for c in world {
                    pos.extend((c as f32).to_le_bytes());
                }
                for c in uv {
                    uvs.extend(((f64::from(c) / 65535.0) as f32).to_le_bytes());
                }
            }
        }
    }
    let row = n + 1;
    for j in 0..n {
        for i in 0..n {
            let a = j * row + i;
            for k in [a, a + row, a + 1, a + 1, a + row, a + row + 1] {
                idx.extend(k.to_le_bytes());
            }
        }
    }
    let (pos_len, uv_len, idx_len) = (pos.len(), uvs.len(), idx.len());
    let mut bin = pos;
    bin.extend(uvs);
    bin.extend(idx);
    let texture =
        image::RgbaImage::from_fn(256, 256, |x, y| image::Rgba([x as u8, y as u8, 128, 255]));
    let mut png = Vec::new();
    texture
        .write_to(&mut std::io::Cursor::new(&mut png), image::ImageFormat::Png)
        .expect("png");
    let count = row * row;
    let (pos_accessor, uv_accessor, node) = if quantized {
        (
            json!({"bufferView": 0, "componentType": 5123, "normalized": true, "count": count, "type": "VEC3", "min": [0, 0, 0], "max": [65535, 65535, 65535]}),
            json!({"bufferView": 1, "componentType": 5123, "normalized": true, "count": count, "type": "VEC2"}),
            json!({"mesh": 0, "translation": [-1.0, 0.0, 0.0], "scale": [2.0, 1.0, 1.0]}),
        )
    } else {
        (
            json!({"bufferView": 0, "componentType": 5126, "count": count, "type": "VEC3", "min": [-1, 0, 0], "max": [1, 1, 1]}),
            json!({"bufferView": 1, "componentType": 5126, "count": count, "type": "VEC2"}),
            json!({"mesh": 0}),
        )
    };
    let stride = if quantized { json!(8) } else { json!(12) };
    let mut doc = json!({
        "asset": {"version": "2.0"}, "scene": 0, "scenes": [{"nodes": [0]}], "nodes": [node],
        "meshes": [{"primitives": [{"attributes": {"POSITION": 0, "TEXCOORD_0": 1}, "indices": 2, "material": 0}]}],
        "materials": [{"name": "skin", "pbrMetallicRoughness": {"baseColorTexture": {"index": 0}}}],
        "textures": [{"source": 0}],
        "images": [{"uri": format!("data:image/png;base64,{}", common::base64(&png))}],
        "buffers": [{"byteLength": bin.len(), "uri": format!("data:application/octet-stream;base64,{}", common::base64(&bin))}],
        "bufferViews": [
            {"buffer": 0, "byteOffset": 0, "byteLength": pos_len, "byteStride": stride},
            {"buffer": 0, "byteOffset": pos_len, "byteLength": uv_len},
            {"buffer": 0, "byteOffset": pos_len + uv_len, "byteLength": idx_len}
        ],
        "accessors": [pos_accessor, uv_accessor,
            {"bufferView": 2, "componentType": 5125, "count": n * n * 6, "type": "SCALAR"}]
    });
    if quantized {
        doc["extensionsUsed"] = json!(["KHR_mesh_quantization"]);
        doc["extensionsRequired"] = json!(["KHR_mesh_quantization"]);
    }
    std::fs::write(path, doc.to_string()).expect("write");
}

#[test]
fn a_quantized_model_takes_the_decal_where_its_float_twin_does() {
    let dir = tempfile::tempdir().expect("temp dir");
    let (float, quantized) = (
        dir.path().join("float.gltf"),
        dir.path().join("quantized.gltf"),
    );
    half_cylinder(&float, false);
    half_cylinder(&quantized, true);
    let bake = common::half_cylinder_bake;
    let (a, b) = (bake(&float), bake(&quantized));
    let (pa, pb) = (
        common::covered_map(&a.decals[0].bake.materials[0]),
        common::covered_map(&b.decals[0].bake.materials[0]),
    );
    let (both, worst) = common::map_agreement(&pa, &pb);
    println!(
        "covered: {} float, {} quantised, {both} both; max map difference {worst:.2e}",
        pa.len(),
        pb.len()
    );
    assert!(pa.len() > 5_000, "{}", pa.len());
    assert!(both as f64 >= 0.999 * pa.len().max(pb.len()) as f64);
    assert!(worst < 1e-4, "{worst}");
}
