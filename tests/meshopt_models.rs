//! `EXT_meshopt_compression`, as `gltfpack -c` writes it: every buffer view a meshoptimizer
//! stream in the GLB's chunk, the views' own buffer a fallback without data. A compressed model
//! loads as the model it was made from, takes the decal where its float twin does, and
//! `model.glb` stores it decoded.

mod common;

use std::path::Path;
use std::process::Command;

use base64::Engine as _;
use serde_json::{Value, json};

const MESHOPT: &str = "EXT_meshopt_compression";

/// Meshopt streams of elements of `N` bytes.
fn vertex_stream<const N: usize>(bytes: &[u8]) -> Vec<u8> {
    let elements: Vec<[u8; N]> = bytes
        .chunks_exact(N)
        .map(|c| c.try_into().expect("element"))
        .collect();
    meshopt::encode_vertex_buffer(&elements).expect("encode")
}

/// Floats of `N` components through the exponential filter (24-bit mantissas), then encoded.
fn exponential_stream<const N: usize>(bytes: &[u8]) -> Vec<u8> {
    let floats: Vec<[f32; N]> = bytes
        .chunks_exact(4 * N)
        .map(|c| {
            std::array::from_fn(|k| {
                f32::from_le_bytes(c[4 * k..4 * k + 4].try_into().expect("float"))
            })
        })
        .collect();
    let words = meshopt::encode_filter_exp(&floats, 24, meshopt::EncodeExpMode::Separate);
    meshopt::encode_vertex_buffer(&words).expect("encode")
}

/// `src` (a `.gltf` with one data-URI buffer) written to `dst` compressed as gltfpack does:
/// index views as TRIANGLES, the others as ATTRIBUTES, float attributes through the
/// EXPONENTIAL filter when `filter`.
fn compress(src: &Path, dst: &Path, filter: bool) {
    let mut doc: Value = serde_json::from_slice(&std::fs::read(src).expect("read")).expect("json");
    let uri = doc["buffers"][0]["uri"].as_str().expect("uri").to_owned();
    let (_, encoded) = uri.split_once(";base64,").expect("data uri");
    let data = base64::engine::general_purpose::STANDARD
        .decode(encoded)
        .expect("base64");
    let accessors = doc["accessors"].as_array().expect("accessors").clone();
    let vertices = accessors[0]["count"].as_u64().expect("count") as usize;
    let mut bin: Vec<u8> = Vec::new();
    for (i, view) in doc["bufferViews"]
        .as_array_mut()
        .expect("views")
        .iter_mut()
        .enumerate()
    {
        let accessor = accessors
            .iter()
            .find(|a| a["bufferView"].as_u64() == Some(i as u64))
            .expect("an accessor reads each view");
        let offset = view["byteOffset"].as_u64().unwrap_or(0) as usize;
        let length = view["byteLength"].as_u64().expect("length") as usize;
        let bytes = &data[offset..offset + length];
        let float = accessor["componentType"] == 5126;
        let comps = match accessor["type"].as_str() {
            Some("VEC2") => 2,
            Some("VEC3") => 3,
            _ => 1,
        };
        let size = match accessor["componentType"].as_u64() {
            Some(5122 | 5123) => 2,
            _ => 4,
        };
        let (stream, stride, mode, filter_name) = if accessor["type"] == "SCALAR" {
            let indices: Vec<u32> = bytes
                .chunks_exact(4)
                .map(|c| u32::from_le_bytes(c.try_into().expect("index")))
                .collect();
            let stream = meshopt::encode_index_buffer(&indices, vertices).expect("indices");
            (stream, 4, "TRIANGLES", "NONE")
        } else {
            let stride = view["byteStride"]
                .as_u64()
                .map_or(size * comps, |s| s as usize);
            match (filter && float, stride) {
                (true, 8) => (
                    exponential_stream::<2>(bytes),
                    8,
                    "ATTRIBUTES",
                    "EXPONENTIAL",
                ),
                (true, 12) => (
                    exponential_stream::<3>(bytes),
                    12,
                    "ATTRIBUTES",
                    "EXPONENTIAL",
                ),
                (_, 4) => (vertex_stream::<4>(bytes), 4, "ATTRIBUTES", "NONE"),
                (_, 8) => (vertex_stream::<8>(bytes), 8, "ATTRIBUTES", "NONE"),
                (_, 12) => (vertex_stream::<12>(bytes), 12, "ATTRIBUTES", "NONE"),
                (_, s) => panic!("stride {s}"),
            }
        };
        while !bin.len().is_multiple_of(4) {
            bin.push(0);
        }
        let count = length / stride;
        view["buffer"] = json!(1);
        view["extensions"] = json!({ MESHOPT: {
            "buffer": 0, "byteOffset": bin.len(), "byteLength": stream.len(),
            "byteStride": stride, "count": count, "mode": mode, "filter": filter_name,
        }});
        bin.extend(stream);
    }
    doc["buffers"] = json!([
        { "byteLength": bin.len() },
        { "byteLength": data.len(), "extensions": { MESHOPT: { "fallback": true } } },
    ]);
    let used = doc["extensionsUsed"]
        .as_array()
        .cloned()
        .unwrap_or_default();
    let required = doc["extensionsRequired"]
        .as_array()
        .cloned()
        .unwrap_or_default();
    doc["extensionsUsed"] = Value::Array([used, vec![json!(MESHOPT)]].concat());
    doc["extensionsRequired"] = Value::Array([required, vec![json!(MESHOPT)]].concat());
    let glb = isodecal::engine::import::glb_container::container(&doc, &bin);
    std::fs::write(dst, glb).expect("write");
}

/// The quantised half cylinder compressed in `d`, as its JSON and binary chunk.
fn packed_parts(d: &Path) -> (Value, Vec<u8>) {
    common::half_cylinder_gltf(&d.join("quantized.gltf"), true);
    let model = d.join("packed.glb");
    compress(&d.join("quantized.gltf"), &model, false);
    let glb = std::fs::read(&model).expect("read");
    let parsed = gltf::binary::Glb::from_slice(&glb).expect("glb");
    let doc = serde_json::from_slice(&parsed.json).expect("json");
    (doc, parsed.bin.expect("bin").into_owned())
}

fn scene(path: &Path) -> isodecal::engine::scene::Scene {
    isodecal::engine::import::gltf_scene::scene(path).expect("loads")
}

#[test]
fn a_compressed_model_loads_as_the_model_it_was_made_from() {
    let dir = tempfile::tempdir().expect("temp dir");
    let d = dir.path();
    common::half_cylinder_gltf(&d.join("float.gltf"), false);
    common::half_cylinder_gltf(&d.join("quantized.gltf"), true);
    compress(
        &d.join("quantized.gltf"),
        &d.join("quantized-meshopt.glb"),
        false,
    );
    compress(&d.join("float.gltf"), &d.join("float-meshopt.glb"), true);

    // Without a filter the codec is lossless: the same scene, bit for bit.
    let (plain, packed) = (
        scene(&d.join("quantized.gltf")),
        scene(&d.join("quantized-meshopt.glb")),
    );
    assert_eq!(plain.positions, packed.positions);
    assert_eq!(plain.uvs, packed.uvs);
    assert_eq!(plain.triangles, packed.triangles);
    let compressed = std::fs::metadata(d.join("quantized-meshopt.glb"))
        .expect("size")
        .len();
    println!("meshopt GLB {compressed} bytes");

    // The exponential filter keeps 24-bit mantissas.
    let (float, filtered) = (
        scene(&d.join("float.gltf")),
        scene(&d.join("float-meshopt.glb")),
    );
    assert_eq!(float.triangles, filtered.triangles);
    let worst = float
        .positions
        .iter()
        .zip(&filtered.positions)
        .map(|(a, b)| (*a - *b).abs().max_element())
        .fold(0.0, f64::max);
    println!("filtered positions differ by at most {worst:.2e}");
    assert!(worst < 1e-6, "{worst}");

    // Both take the decal where the float twin does.
    let bake = common::half_cylinder_bake;
    let reference = common::covered_map(&bake(&d.join("float.gltf")).decals[0].bake.materials[0]);
    for model in ["quantized-meshopt.glb", "float-meshopt.glb"] {
        let baked = bake(&d.join(model));
        let map = common::covered_map(&baked.decals[0].bake.materials[0]);
        let (both, worst) = common::map_agreement(&reference, &map);
        println!(
            "{model}: {} covered, {both} as the float twin, max map difference {worst:.2e}",
            map.len()
        );
        assert!(reference.len() > 5_000);
        assert!(both as f64 >= 0.999 * reference.len().max(map.len()) as f64);
        assert!(worst < 1e-4, "{worst}");
    }
}

#[test]
fn model_glb_of_a_compressed_model_holds_it_decoded() {
    let dir = tempfile::tempdir().expect("temp dir");
    let d = dir.path();
    common::half_cylinder_gltf(&d.join("quantized.gltf"), true);
    let model = d.join("packed.glb");
    compress(&d.join("quantized.gltf"), &model, false);
    let decal = common::repo().join("assets/decal-grid.png");
    let out = d.join("out");
    let run = Command::new(env!("CARGO_BIN_EXE_isodecal"))
        .args(["export", "--model"])
        .arg(&model)
        .arg("--decal")
        .arg(&decal)
        .args([
            "--center",
            "0,0.5,2",
            "--view=0,0,-1",
            "--up",
            "0,1,0",
            "--size",
            "0.9,0.6",
        ])
        .args([
            "--resolution",
            "256",
            "--unique-layout",
            "skin",
            "--glb",
            "--out",
        ])
        .arg(&out)
        .output()
        .expect("runs");
    assert!(
        run.status.success(),
        "{}",
        String::from_utf8_lossy(&run.stderr)
    );
    let glb = std::fs::read(out.join("model.glb")).expect("model.glb");
    let text = String::from_utf8_lossy(&glb);
    assert!(
        !text.contains(MESHOPT),
        "model.glb still names the extension"
    );
    // It still requires the quantisation (which the gltf crate does not validate).
    let gltf = gltf::Gltf::from_slice_without_validation(&glb).expect("the gltf crate reads it");
    // The relaid, still quantised POSITION keeps bounds, in its integers.
    let doc: Value =
        serde_json::from_slice(&gltf::binary::Glb::from_slice(&glb).expect("glb").json)
            .expect("json");
    assert_eq!(doc["extensionsRequired"], json!(["KHR_mesh_quantization"]));
    let position = doc["meshes"][0]["primitives"][0]["attributes"]["POSITION"]
        .as_u64()
        .expect("POSITION") as usize;
    let accessor = &doc["accessors"][position];
    assert_eq!(accessor["componentType"], 5123, "{accessor}");
    let (lo, hi) = (&accessor["min"], &accessor["max"]);
    let decoded = scene(&d.join("quantized.gltf"));
    let reloaded = scene(&out.join("model.glb"));
    // Unique layouts split vertices but move none of them.
    let seen = |s: &isodecal::engine::scene::Scene| {
        let mut p: Vec<[i64; 3]> = s
            .positions
            .iter()
            .map(|v| (*v * 1e6).round().as_i64vec3().to_array())
            .collect();
        p.sort();
        p.dedup();
        p
    };
    assert_eq!(seen(&decoded), seen(&reloaded));
    // The tight bounds of the integers, recovered from the world positions (the node maps
    // q to (2q/65535 - 1, q/65535, q/65535)).
    let q = |p: &glam::DVec3| [(p.x + 1.0) / 2.0, p.y, p.z].map(|c| (c * 65535.0).round() as i64);
    let (mut want_lo, mut want_hi) = ([i64::MAX; 3], [i64::MIN; 3]);
    for p in decoded.positions.iter().map(q) {
        for c in 0..3 {
            want_lo[c] = want_lo[c].min(p[c]);
            want_hi[c] = want_hi[c].max(p[c]);
        }
    }
    assert_eq!(lo, &json!(want_lo), "{accessor}");
    assert_eq!(hi, &json!(want_hi), "{accessor}");
    assert!(want_lo[0] > 0, "bounds tighter than the source's [0, 0, 0]");
    drop(gltf);
}

#[test]
fn a_broken_stream_is_refused_naming_the_view() {
    let dir = tempfile::tempdir().expect("temp dir");
    let d = dir.path();
    let (doc, bin) = packed_parts(d);
    type Change = Box<dyn Fn(&mut Value, &mut Vec<u8>)>;
    let cases: Vec<(&str, Change, &str)> = vec![
        (
            "past its buffer",
            Box::new(|doc, _| {
                doc["bufferViews"][0]["extensions"][MESHOPT]["byteLength"] = json!(1 << 30);
            }),
            "bufferViews[0]",
        ),
        (
            "a garbled header",
            Box::new(|doc, bin| {
                let at = doc["bufferViews"][1]["extensions"][MESHOPT]["byteOffset"]
                    .as_u64()
                    .expect("offset") as usize;
                bin[at] = 0x17;
            }),
            "bufferViews[1]",
        ),
        (
            "a filter its stride cannot take",
            Box::new(|doc, _| {
                doc["bufferViews"][1]["extensions"][MESHOPT]["filter"] = json!("QUATERNION");
            }),
            "bufferViews[1]",
        ),
        (
            "more elements than its view holds",
            Box::new(|doc, _| {
                doc["bufferViews"][0]["extensions"][MESHOPT]["count"] = json!(1u64 << 40);
            }),
            "bufferViews[0]",
        ),
    ];
    for (what, change, names) in cases {
        let (mut doc, mut bin) = (doc.clone(), bin.clone());
        change(&mut doc, &mut bin);
        let bad = d.join("bad.glb");
        std::fs::write(
            &bad,
            isodecal::engine::import::glb_container::container(&doc, &bin),
        )
        .expect("write");
        let e = isodecal::engine::import::gltf_scene::scene(&bad).expect_err(what);
        let text = e.to_string();
        assert!(e.is_bad_input(), "{what}: {text}");
        assert!(
            text.contains("bad.glb") && text.contains(names),
            "{what}: {text}"
        );
    }
}

#[test]
fn mutated_compressed_models_never_panic() {
    let dir = tempfile::tempdir().expect("temp dir");
    let d = dir.path();
    let (doc, bin) = packed_parts(d);
    let numbers = [
        0u64,
        1,
        2,
        3,
        4,
        7,
        8,
        12,
        255,
        4096,
        1 << 31,
        u64::from(u32::MAX),
    ];
    let keys = ["byteOffset", "byteLength", "byteStride", "count", "buffer"];
    let mut state = 0x6d65_7368_6f70_7432u64;
    let mut next = move || {
        state ^= state << 13;
        state ^= state >> 7;
        state ^= state << 17;
        state
    };
    let (cases, mut refused, mut caught) = (300, 0, Vec::new());
    for case in 0..cases {
        let (mut doc, mut bin) = (doc.clone(), bin.clone());
        let view = (next() % 3) as usize;
        if next() % 2 == 0 {
            let key = keys[(next() % keys.len() as u64) as usize];
            let value = numbers[(next() % numbers.len() as u64) as usize];
            doc["bufferViews"][view]["extensions"][MESHOPT][key] = json!(value);
        } else {
            for _ in 0..1 + next() % 8 {
                let at = (next() % bin.len() as u64) as usize;
                bin[at] = (next() & 0xff) as u8;
            }
        }
        let file = d.join(format!("mutant-{case}.glb"));
        std::fs::write(
            &file,
            isodecal::engine::import::glb_container::container(&doc, &bin),
        )
        .expect("write");
        if let Err(e) = isodecal::engine::import::gltf_scene::scene(&file) {
            refused += 1;
            if e.to_string().contains("the glTF reader failed") {
                caught.push(e.to_string());
            }
        }
    }
    println!("{cases} compressed mutants: {refused} refused");
    assert!(refused > cases / 10, "the mutations hardly broke anything");
    assert!(caught.is_empty(), "panics the checks missed: {caught:#?}");
}
