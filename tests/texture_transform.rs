//! `KHR_texture_transform` (offset, rotation, scale): a model whose base colour reads its UVs
//! through the extension takes a decal exactly where the same model with the transform already
//! applied to its UVs does, texel for texel.

mod common;

use std::path::Path;

use glam::{DMat3, DVec2};
use serde_json::json;

/// A half cylinder, `n`×`n` quads, facing +z, with UVs `uv_of(u, v)` and a 256² texture; the
/// material's base colour texture carries `transform` when given.
fn half_cylinder(
    path: &Path,
    uv_of: impl Fn(DVec2) -> DVec2,
    transform: Option<serde_json::Value>,
) {
    let n: u32 = 24;
    let (mut bin, mut uvs, mut idx) = (Vec::new(), Vec::new(), Vec::new());
    for j in 0..=n {
        for i in 0..=n {
            let (u, v) = (f64::from(i) / f64::from(n), f64::from(j) / f64::from(n));
            let a = std::f64::consts::PI * (u - 0.5) * 0.8;
            for c in [a.sin(), 1.0 - v, a.cos()] {
                bin.extend((c as f32).to_le_bytes());
            }
            let t = uv_of(DVec2::new(u, v));
            uvs.extend((t.x as f32).to_le_bytes());
            uvs.extend((t.y as f32).to_le_bytes());
        }
    }
    idx.extend(common::grid_indices(n));
    let (pos_len, uv_len, idx_len) = (bin.len(), uvs.len(), idx.len());
    bin.extend(uvs);
    bin.extend(idx);
    let png = common::gradient_png();
    let mut info = json!({ "index": 0 });
    if let Some(t) = transform {
        info["extensions"] = json!({ "KHR_texture_transform": t });
    }
    let count = (n + 1) * (n + 1);
    let doc = json!({
        "asset": {"version": "2.0"}, "extensionsUsed": ["KHR_texture_transform"],
        "scene": 0, "scenes": [{"nodes": [0]}], "nodes": [{"mesh": 0}],
        "meshes": [{"primitives": [{"attributes": {"POSITION": 0, "TEXCOORD_0": 1}, "indices": 2, "material": 0}]}],
        "materials": [{"name": "skin", "pbrMetallicRoughness": {"baseColorTexture": info}}],
        "textures": [{"source": 0}],
        "images": [{"uri": format!("data:image/png;base64,{}", common::base64(&png))}],
        "buffers": [{"byteLength": bin.len(), "uri": format!("data:application/octet-stream;base64,{}", common::base64(&bin))}],
        "bufferViews": [
            {"buffer": 0, "byteOffset": 0, "byteLength": pos_len},
            {"buffer": 0, "byteOffset": pos_len, "byteLength": uv_len},
            {"buffer": 0, "byteOffset": pos_len + uv_len, "byteLength": idx_len}
        ],
        "accessors": [
            {"bufferView": 0, "componentType": 5126, "count": count, "type": "VEC3", "min": [-1, 0, 0], "max": [1, 1, 1]},
            {"bufferView": 1, "componentType": 5126, "count": count, "type": "VEC2"},
            {"bufferView": 2, "componentType": 5125, "count": n * n * 6, "type": "SCALAR"}
        ]
    });
    std::fs::write(path, doc.to_string()).expect("write");
}

#[test]
fn a_transformed_texture_takes_the_decal_where_the_transformed_uvs_put_it() {
    let dir = tempfile::tempdir().expect("temp dir");
    let (offset, rotation, scale) = ([0.1, 0.2], 0.3f64, [0.8, 1.25]);
    let m = DMat3::from_translation(DVec2::from_array(offset))
        * DMat3::from_cols_array(&[
            rotation.cos(),
            rotation.sin(),
            0.0,
            -rotation.sin(),
            rotation.cos(),
            0.0,
            0.0,
            0.0,
            1.0,
        ])
        * DMat3::from_scale(DVec2::from_array(scale));
    // The texture sees UVs in [0.05, 0.95]² either way.
    let seen = |p: DVec2| p * 0.9 + DVec2::splat(0.05);
    let plain = dir.path().join("plain.gltf");
    half_cylinder(&plain, seen, None);
    let transformed = dir.path().join("transformed.gltf");
    let inverse = m.inverse();
    let t = json!({ "offset": offset, "rotation": rotation, "scale": scale });
    half_cylinder(&transformed, |p| inverse.transform_point2(seen(p)), Some(t));
    // The same UVs read without the transform: where a reader ignoring the extension puts it.
    let ignored = dir.path().join("ignored.gltf");
    half_cylinder(&ignored, |p| inverse.transform_point2(seen(p)), None);

    let bake = common::half_cylinder_bake;
    let (a, b) = (bake(&plain), bake(&transformed));
    let (ma, mb) = (
        &a.decals[0].bake.materials[0],
        &b.decals[0].bake.materials[0],
    );
    assert_eq!(
        (ma.footprint.width, ma.footprint.height),
        (mb.footprint.width, mb.footprint.height)
    );
    let (pa, pb) = (common::covered_map(ma), common::covered_map(mb));
    let (both, worst) = common::map_agreement(&pa, &pb);
    println!(
        "covered: {} plain, {} transformed, {both} both; max map difference {worst:.2e}",
        pa.len(),
        pb.len()
    );
    assert!(pa.len() > 5_000, "{}", pa.len());
    // The same texels (but for a few the float UVs put on the other side of a texel centre).
    assert!(both as f64 >= 0.999 * pa.len().max(pb.len()) as f64);
    assert!(worst < 1e-4, "{worst}");
    assert_eq!(a.textures.len(), b.textures.len());
    let c = bake(&ignored);
    let pc = common::covered_map(&c.decals[0].bake.materials[0]);
    let overlap = pa.keys().filter(|t| pc.contains_key(t)).count();
    println!(
        "without the transform: {} covered, {overlap} in common with the plain model",
        pc.len()
    );
    assert!(
        (overlap as f64) < 0.9 * pa.len() as f64,
        "the check could not tell them apart"
    );
}

/// A PNG of one colour, 256².
fn solid_png(rgba: [u8; 4]) -> Vec<u8> {
    let img = image::RgbaImage::from_pixel(256, 256, image::Rgba(rgba));
    let mut png = Vec::new();
    img.write_to(&mut std::io::Cursor::new(&mut png), image::ImageFormat::Png)
        .expect("png");
    png
}

/// The half cylinder with a flat normal texture and a metallic-roughness texture, both reading
/// through `slot_transform` when given (its base colour through none).
fn half_cylinder_with_slots(path: &Path, slot_transform: Option<serde_json::Value>) {
    half_cylinder(path, |p| p * 0.9 + DVec2::splat(0.05), None);
    let mut doc: serde_json::Value =
        serde_json::from_slice(&std::fs::read(path).expect("read")).expect("json");
    let uri = |png: Vec<u8>| format!("data:image/png;base64,{}", common::base64(&png));
    doc["images"].as_array_mut().expect("images").extend([
        json!({"uri": uri(solid_png([128, 128, 255, 255]))}),
        json!({"uri": uri(solid_png([0, 140, 30, 255]))}),
    ]);
    doc["textures"] = json!([{"source": 0}, {"source": 1}, {"source": 2}]);
    let slot = |index: u32| {
        let mut info = json!({ "index": index });
        if let Some(t) = &slot_transform {
            info["extensions"] = json!({ "KHR_texture_transform": t });
        }
        info
    };
    doc["materials"][0]["normalTexture"] = slot(1);
    doc["materials"][0]["pbrMetallicRoughness"]["metallicRoughnessTexture"] = slot(2);
    std::fs::write(path, doc.to_string()).expect("write");
}

/// `isodecal export` of a relief and an ORM decal on the half cylinder, with `model.glb`.
fn export_relief(model: &Path, dir: &Path, out: &Path) {
    let relief = image::RgbaImage::from_fn(64, 64, |x, y| {
        image::Rgba([(64 + 2 * x) as u8, (64 + 2 * y) as u8, 230, 255])
    });
    let (normal, orm) = (dir.join("relief.png"), dir.join("orm.png"));
    relief.save(&normal).expect("relief");
    image::RgbaImage::from_pixel(64, 64, image::Rgba([255, 40, 220, 255]))
        .save(&orm)
        .expect("orm");
    let run = std::process::Command::new(env!("CARGO_BIN_EXE_isodecal"))
        .args(["export", "--model"])
        .arg(model)
        .arg("--decal-normal")
        .arg(&normal)
        .arg("--decal-orm")
        .arg(&orm)
        .args([
            "--center",
            "0,0.5,3",
            "--view=0,0,-1",
            "--up",
            "0,1,0",
            "--size",
            "0.8,0.6",
        ])
        .args(["--glb", "--out"])
        .arg(out)
        .output()
        .expect("isodecal runs");
    assert!(
        run.status.success(),
        "{}",
        String::from_utf8_lossy(&run.stderr)
    );
}

#[test]
fn normal_and_orm_slots_take_the_decal_through_their_own_transform() {
    // Both slots read their UVs shifted by half the texture (Blender writes the extension on
    // every slot; here the base colour has none): their decal texels lie 128 columns over
    // from where the same model without the shift puts them, and nothing else differs.
    let dir = tempfile::tempdir().expect("temp dir");
    let (plain, shifted) = (
        dir.path().join("plain.gltf"),
        dir.path().join("shifted.gltf"),
    );
    half_cylinder_with_slots(&plain, None);
    half_cylinder_with_slots(&shifted, Some(json!({ "offset": [0.5, 0.0] })));
    let (a, b) = (dir.path().join("a"), dir.path().join("b"));
    export_relief(&plain, dir.path(), &a);
    export_relief(&shifted, dir.path(), &b);
    for file in ["skin.normal.png", "skin.metallic_roughness.png"] {
        let read = |d: &Path| image::open(d.join(file)).expect(file).to_rgba16();
        let (pa, pb) = (read(&a), read(&b));
        assert_eq!(pa.dimensions(), (256, 256));
        let flat = pa.get_pixel(5, 5);
        let changed = pa.pixels().filter(|p| *p != flat).count();
        assert!(changed > 2_000, "{file}: {changed} texels took the decal");
        let mut differ = 0;
        for (x, y, p) in pa.enumerate_pixels() {
            if pb.get_pixel((x + 128) % 256, y) != p {
                differ += 1;
            }
        }
        assert_eq!(differ, 0, "{file}: {differ} texels off their shifted place");
    }
    // model.glb keeps each slot's transform (its texture lies on the slot's own UVs).
    let glb = std::fs::read(b.join("model.glb")).expect("model.glb");
    let json_len = u32::from_le_bytes([glb[12], glb[13], glb[14], glb[15]]) as usize;
    let doc: serde_json::Value = serde_json::from_slice(&glb[20..20 + json_len]).expect("json");
    let m = &doc["materials"][0];
    for slot in [
        &m["normalTexture"],
        &m["pbrMetallicRoughness"]["metallicRoughnessTexture"],
    ] {
        assert_eq!(
            slot["extensions"]["KHR_texture_transform"]["offset"],
            json!([0.5, 0.0]),
            "{slot}"
        );
    }
}
