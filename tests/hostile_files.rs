//! Malformed and hostile models: each one the `gltf` crate used to panic on (or that looped
//! without end) is rebuilt here and must fail with exit 2, one line naming the file, and no
//! output folder; then a fixed-seed mutation run over a valid model's JSON must never panic.

mod common;

use std::path::Path;
use std::process::Command;
use std::time::{Duration, Instant};

use serde_json::{Value, json};

/// The triangle's buffer: positions, UVs, indices.
fn triangle_bin() -> Vec<u8> {
    let mut bytes = Vec::new();
    for f in [
        0.0f32, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 1.0,
    ] {
        bytes.extend(f.to_le_bytes());
    }
    for i in [0u16, 1, 2, 0] {
        bytes.extend(i.to_le_bytes());
    }
    bytes
}

/// A one-triangle glTF with its buffer in a data URI.
fn triangle() -> Value {
    let bytes = triangle_bin();
    let uri = format!(
        "data:application/octet-stream;base64,{}",
        common::base64(&bytes)
    );
    json!({
        "asset": {"version": "2.0"}, "scene": 0, "scenes": [{"nodes": [0]}],
        "nodes": [{"mesh": 0}],
        "meshes": [{"primitives": [{"attributes": {"POSITION": 0, "TEXCOORD_0": 1}, "indices": 2}]}],
        "buffers": [{"byteLength": bytes.len(), "uri": uri}],
        "bufferViews": [
            {"buffer": 0, "byteOffset": 0, "byteLength": 36},
            {"buffer": 0, "byteOffset": 36, "byteLength": 24},
            {"buffer": 0, "byteOffset": 60, "byteLength": 6}
        ],
        "accessors": [
            {"bufferView": 0, "componentType": 5126, "count": 3, "type": "VEC3", "min": [0, 0, 0], "max": [1, 1, 0]},
            {"bufferView": 1, "componentType": 5126, "count": 3, "type": "VEC2"},
            {"bufferView": 2, "componentType": 5123, "count": 3, "type": "SCALAR"}
        ]
    })
}

/// The malformed models, by name: what each breaks.
fn corpus() -> Vec<(&'static str, Value)> {
    let edit = |f: &dyn Fn(&mut Value)| {
        let mut v = triangle();
        f(&mut v);
        v
    };
    vec![
        (
            "stride-shorter-than-element",
            edit(&|v| v["bufferViews"][0]["byteStride"] = json!(4)),
        ),
        (
            "float-indices",
            edit(&|v| v["accessors"][2]["componentType"] = json!(5126)),
        ),
        (
            "position-accessor-99",
            edit(&|v| v["meshes"][0]["primitives"][0]["attributes"]["POSITION"] = json!(99)),
        ),
        (
            "no-accessors",
            edit(&|v| {
                v.as_object_mut().map(|o| o.remove("accessors"));
            }),
        ),
        (
            "node-its-own-child",
            edit(&|v| v["nodes"][0]["children"] = json!([0])),
        ),
        (
            "node-cycle",
            edit(&|v| v["nodes"] = json!([{"mesh": 0, "children": [1]}, {"children": [0]}])),
        ),
        (
            "count-past-the-view",
            edit(&|v| v["accessors"][0]["count"] = json!(1_000_000)),
        ),
        (
            "view-past-the-buffer",
            edit(&|v| v["bufferViews"][1]["byteLength"] = json!(4096)),
        ),
    ]
}

fn export(model: &Path, out: &Path) -> std::process::Output {
    let decal = common::repo().join("assets/decal-grid.png");
    export_with(
        model,
        &decal,
        &["--resolution".as_ref(), "64".as_ref()],
        out,
    )
}

/// `isodecal export` of one decal over the triangle's middle, with `extra` flags.
fn export_with(
    model: &Path,
    decal: &Path,
    extra: &[&std::ffi::OsStr],
    out: &Path,
) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_isodecal"))
        .args(["export", "--model"])
        .arg(model)
        .arg("--decal")
        .arg(decal)
        .args(["--center", "0.3,0.3,1", "--view=0,0,-1", "--up", "0,1,0"])
        .args(["--size", "0.5,0.5"])
        .args(extra)
        .arg("--out")
        .arg(out)
        .output()
        .expect("isodecal runs")
}

#[test]
fn malformed_models_fail_with_one_line_and_write_nothing() {
    let dir = tempfile::tempdir().expect("temp dir");
    let good = dir.path().join("good.gltf");
    std::fs::write(&good, triangle().to_string()).expect("write");
    let run = export(&good, &dir.path().join("good-out"));
    assert!(
        run.status.success(),
        "{}",
        String::from_utf8_lossy(&run.stderr)
    );
    for (name, model) in corpus() {
        let path = dir.path().join(format!("{name}.gltf"));
        std::fs::write(&path, model.to_string()).expect("write");
        let out = dir.path().join(format!("{name}-out"));
        let t = Instant::now();
        let run = export(&path, &out);
        let stderr = String::from_utf8_lossy(&run.stderr);
        assert_eq!(run.status.code(), Some(2), "{name}: {stderr}");
        assert_eq!(stderr.trim().lines().count(), 1, "{name}: {stderr}");
        assert!(stderr.contains(&format!("{name}.gltf")), "{name}: {stderr}");
        assert!(!out.exists(), "{name}: an output folder was made");
        assert!(
            t.elapsed() < Duration::from_secs(60),
            "{name} took {:?}",
            t.elapsed()
        );
    }
}

#[test]
fn files_that_never_end_are_refused() {
    let dir = tempfile::tempdir().expect("temp dir");
    let out = dir.path().join("out");
    let run = export(Path::new("/dev/zero"), &out);
    let stderr = String::from_utf8_lossy(&run.stderr);
    assert_eq!(run.status.code(), Some(2), "{stderr}");
    assert!(stderr.contains("not a regular file"), "{stderr}");
    assert!(!out.exists());
}

/// xorshift64: a fixed sequence, the same on every run.
struct Rng(u64);

impl Rng {
    fn next(&mut self) -> u64 {
        self.0 ^= self.0 << 13;
        self.0 ^= self.0 >> 7;
        self.0 ^= self.0 << 17;
        self.0
    }

    fn pick<T: Clone>(&mut self, items: &[T]) -> T {
        items[(self.next() % items.len() as u64) as usize].clone()
    }
}

/// Every number in `v`, as a path of keys and indices.
fn number_paths(v: &Value, at: &mut Vec<Value>, out: &mut Vec<Vec<Value>>) {
    match v {
        Value::Number(_) => out.push(at.clone()),
        Value::Array(items) => {
            for (i, item) in items.iter().enumerate() {
                at.push(json!(i));
                number_paths(item, at, out);
                at.pop();
            }
        }
        Value::Object(map) => {
            for (k, item) in map {
                at.push(json!(k));
                number_paths(item, at, out);
                at.pop();
            }
        }
        _ => {}
    }
}

fn at_mut<'a>(v: &'a mut Value, path: &[Value]) -> Option<&'a mut Value> {
    path.iter().try_fold(v, |v, key| match key {
        Value::String(k) => v.get_mut(k.as_str()),
        k => v.get_mut(k.as_u64()? as usize),
    })
}

#[test]
fn mutated_models_never_panic() {
    let dir = tempfile::tempdir().expect("temp dir");
    let base = triangle();
    let mut paths = Vec::new();
    number_paths(&base, &mut Vec::new(), &mut paths);
    let values = [
        json!(0),
        json!(1),
        json!(2),
        json!(3),
        json!(4),
        json!(7),
        json!(99),
        json!(-1),
        json!(5120),
        json!(5126),
        json!(4096),
        json!(4_294_967_295u64),
        json!(1e300),
    ];
    let mut rng = Rng(0x1505_0de5_ca1e_2026);
    let mut failures = 0;
    let mut caught = Vec::new();
    let cases = 2000;
    for case in 0..cases {
        let mut v = base.clone();
        for _ in 0..1 + rng.next() % 3 {
            let path = paths[(rng.next() % paths.len() as u64) as usize].clone();
            if let Some(slot) = at_mut(&mut v, &path) {
                *slot = rng.pick(&values);
            }
        }
        let file = dir.path().join(format!("mutant-{case}.gltf"));
        std::fs::write(&file, v.to_string()).expect("write");
        // An error is what it should give; a panic caught at the boundary means a check is
        // missing before the gltf crate.
        if let Err(e) = isodecal::engine::import::gltf_scene::scene(&file) {
            failures += 1;
            if e.to_string().contains("the glTF reader failed") {
                caught.push(format!("{}: {e}", v));
            }
        }
    }
    println!(
        "{cases} mutants: {failures} refused, {} loaded",
        cases - failures
    );
    assert!(failures > cases / 10, "the mutations hardly broke anything");
    assert!(caught.is_empty(), "panics the checks missed: {caught:#?}");
}

/// A GLB's JSON and binary chunks.
fn glb_parts(bytes: &[u8]) -> (Value, Vec<u8>) {
    let word =
        |at: usize| u32::from_le_bytes(bytes[at..at + 4].try_into().expect("4 bytes")) as usize;
    let json_len = word(12);
    let json = serde_json::from_slice(&bytes[20..20 + json_len]).expect("json chunk");
    let bin_at = 20 + json_len;
    let bin = if bytes.len() > bin_at + 8 {
        bytes[bin_at + 8..bin_at + 8 + word(bin_at)].to_vec()
    } else {
        Vec::new()
    };
    (json, bin)
}

#[test]
fn mutated_teapots_never_panic() {
    let dir = tempfile::tempdir().expect("temp dir");
    let bytes = std::fs::read(common::repo().join("assets/teapot.glb")).expect("teapot");
    let (base, bin) = glb_parts(&bytes);
    let mut paths = Vec::new();
    number_paths(&base, &mut Vec::new(), &mut paths);
    let values = [
        json!(0),
        json!(1),
        json!(3),
        json!(4),
        json!(99),
        json!(-1),
        json!(5121),
        json!(5126),
        json!(1e9),
    ];
    let mut rng = Rng(0x7ea9_07ea_9070_2026);
    let (cases, mut refused, mut caught) = (400, 0, Vec::new());
    for case in 0..cases {
        let mut v = base.clone();
        let path = paths[(rng.next() % paths.len() as u64) as usize].clone();
        if let Some(slot) = at_mut(&mut v, &path) {
            *slot = rng.pick(&values);
        }
        let file = dir.path().join(format!("teapot-{case}.glb"));
        std::fs::write(&file, isodecal::export::glb_binary::container(&v, &bin)).expect("write");
        if let Err(e) = isodecal::engine::import::gltf_scene::scene(&file) {
            refused += 1;
            if e.to_string().contains("the glTF reader failed") {
                caught.push(format!("{path:?}: {e}"));
            }
        }
    }
    println!("{cases} teapot mutants: {refused} refused");
    assert!(refused > cases / 20, "the mutations hardly broke anything");
    assert!(caught.is_empty(), "panics the checks missed: {caught:#?}");
}

#[test]
fn buffer_files_are_checked_before_they_are_read() {
    let dir = tempfile::tempdir().expect("temp dir");
    let models = dir.path().join("models");
    std::fs::create_dir(&models).expect("folder");
    // The triangle's buffer as a file beside the models' folder.
    let mut v = triangle();
    std::fs::write(dir.path().join("outside.bin"), triangle_bin()).expect("bin");
    v["buffers"][0]["uri"] = json!("../outside.bin");
    let outside = models.join("outside.gltf");
    std::fs::write(&outside, v.to_string()).expect("write");
    let run = export(&outside, &dir.path().join("out-a"));
    let stderr = String::from_utf8_lossy(&run.stderr);
    assert!(run.status.success(), "{stderr}");
    assert!(
        stderr.contains("buffers[0] reads '../outside.bin'"),
        "{stderr}"
    );

    v["buffers"][0]["uri"] = json!("/dev/zero");
    let endless = models.join("endless.gltf");
    std::fs::write(&endless, v.to_string()).expect("write");
    let out = dir.path().join("out-b");
    let run = export(&endless, &out);
    let stderr = String::from_utf8_lossy(&run.stderr);
    assert_eq!(run.status.code(), Some(2), "{stderr}");
    assert!(
        stderr.contains("endless.gltf") && stderr.contains("not a regular file"),
        "{stderr}"
    );
    assert!(!out.exists());
}

#[test]
fn a_save_project_that_cannot_be_written_stops_before_the_export() {
    let dir = tempfile::tempdir().expect("temp dir");
    let good = dir.path().join("good.gltf");
    std::fs::write(&good, triangle().to_string()).expect("write");
    let decal = common::repo().join("assets/decal-grid.png");
    let out = dir.path().join("out");
    let save = dir.path().join("no-such-folder/p.ron");
    let run = export_with(
        &good,
        &decal,
        &["--save-project".as_ref(), save.as_os_str()],
        &out,
    );
    let stderr = String::from_utf8_lossy(&run.stderr);
    assert_eq!(run.status.code(), Some(2), "{stderr}");
    assert!(stderr.contains("--save-project"), "{stderr}");
    assert!(!out.exists(), "the export ran anyway");
}

/// A PNG that claims 11,500² pixels (3 GiB once decoded with its mip levels) in a few bytes:
/// its size is read from the header and refused before any pixel is decoded.
fn huge_png(path: &Path) {
    fn chunk(out: &mut Vec<u8>, kind: &[u8; 4], data: &[u8]) {
        out.extend((data.len() as u32).to_be_bytes());
        let start = out.len();
        out.extend(kind);
        out.extend(data);
        out.extend(crc32(&out[start..]).to_be_bytes());
    }
    let mut header = Vec::new();
    header.extend(11_500u32.to_be_bytes());
    header.extend(11_500u32.to_be_bytes());
    header.extend([8, 2, 0, 0, 0]);
    let mut png = b"\x89PNG\r\n\x1a\n".to_vec();
    chunk(&mut png, b"IHDR", &header);
    chunk(&mut png, b"IDAT", &[0x78, 0x01]);
    chunk(&mut png, b"IEND", &[]);
    std::fs::write(path, png).expect("write");
}

fn crc32(bytes: &[u8]) -> u32 {
    let mut c = 0xffff_ffffu32;
    for &b in bytes {
        c ^= u32::from(b);
        for _ in 0..8 {
            c = if c & 1 == 1 {
                0xedb8_8320 ^ (c >> 1)
            } else {
                c >> 1
            };
        }
    }
    !c
}

#[test]
fn inputs_that_need_more_memory_than_the_budget_are_refused_before_allocating() {
    let dir = tempfile::tempdir().expect("temp dir");
    let model = dir.path().join("triangle.gltf");
    std::fs::write(&model, triangle().to_string()).expect("write");
    let run = |decal: &Path, resolution: &str, out: &Path| {
        let extra = ["--resolution", resolution, "--max-memory", "1G"].map(std::ffi::OsStr::new);
        export_with(&model, decal, &extra, out)
    };
    let big = dir.path().join("huge.png");
    huge_png(&big);
    let out = dir.path().join("out-a");
    let t = Instant::now();
    let r = run(&big, "64", &out);
    let stderr = String::from_utf8_lossy(&r.stderr);
    assert_eq!(r.status.code(), Some(2), "{stderr}");
    assert!(
        stderr.contains("huge.png") && stderr.contains("11500×11500"),
        "{stderr}"
    );
    assert!(stderr.contains("--max-memory") && !out.exists(), "{stderr}");
    assert!(t.elapsed() < Duration::from_secs(20));
    // A textureless material at 8192²: 64 Mi texels of texture and maps.
    let decal = common::repo().join("assets/decal-grid.png");
    let out = dir.path().join("out-b");
    let r = run(&decal, "8192", &out);
    let stderr = String::from_utf8_lossy(&r.stderr);
    assert_eq!(r.status.code(), Some(2), "{stderr}");
    assert!(
        stderr.contains("8192×8192") && stderr.contains("memory budget"),
        "{stderr}"
    );
    assert!(!out.exists());
    // Within the budget it exports.
    let r = run(&decal, "256", &dir.path().join("out-c"));
    assert!(r.status.success(), "{}", String::from_utf8_lossy(&r.stderr));
}

#[test]
fn instances_past_the_triangle_limit_are_refused_before_the_scene_is_built() {
    // One 50,000-triangle strip drawn by 1,000 nodes: 50M triangles from a 1.4 MB file.
    let strip = 50_000u32;
    let (mut pos, mut idx) = (Vec::new(), Vec::new());
    for k in 0..strip + 2 {
        for c in [f64::from(k) * 0.001, f64::from(k % 2), 0.0] {
            pos.extend((c as f32).to_le_bytes());
        }
    }
    for k in 0..strip {
        for i in [k, k + 1, k + 2] {
            idx.extend(i.to_le_bytes());
        }
    }
    let (pos_len, idx_len) = (pos.len(), idx.len());
    pos.extend(idx);
    let uri = format!(
        "data:application/octet-stream;base64,{}",
        common::base64(&pos)
    );
    let nodes: Vec<Value> = (0..1000).map(|_| json!({"mesh": 0})).collect();
    let doc = json!({
        "asset": {"version": "2.0"}, "scene": 0, "scenes": [{"nodes": (0..1000).collect::<Vec<_>>()}],
        "nodes": nodes,
        "meshes": [{"primitives": [{"attributes": {"POSITION": 0}, "indices": 1}]}],
        "buffers": [{"byteLength": pos.len(), "uri": uri}],
        "bufferViews": [{"buffer": 0, "byteLength": pos_len}, {"buffer": 0, "byteOffset": pos_len, "byteLength": idx_len}],
        "accessors": [
            {"bufferView": 0, "componentType": 5126, "count": strip + 2, "type": "VEC3", "min": [0, 0, 0], "max": [50, 1, 0]},
            {"bufferView": 1, "componentType": 5125, "count": strip * 3, "type": "SCALAR"}
        ]
    });
    let dir = tempfile::tempdir().expect("temp dir");
    let path = dir.path().join("instances.gltf");
    std::fs::write(&path, doc.to_string()).expect("write");
    let t = Instant::now();
    let e = isodecal::engine::import::gltf_scene::scene(&path).expect_err("refused");
    assert!(e.to_string().contains("draws 50000000 triangles"), "{e}");
    assert!(t.elapsed() < Duration::from_secs(5), "{:?}", t.elapsed());
}

#[test]
fn broken_model_images_are_named_by_their_index() {
    let dir = tempfile::tempdir().expect("temp dir");
    let good = common::gradient_png();
    let mut bad_chunk = good.clone();
    bad_chunk[37..41].copy_from_slice(b"z#zz");
    let cases: [(&str, Vec<u8>, &str); 3] = [
        (
            "not-a-png",
            b"GIF89a, or anything else".to_vec(),
            "not a PNG or JPEG",
        ),
        ("cut-short", good[..good.len() / 2].to_vec(), "images[1]"),
        ("bad-chunk", bad_chunk, "images[1]"),
    ];
    for (name, bytes, says) in cases {
        let mut model = triangle();
        let uri = |b: &[u8]| format!("data:image/png;base64,{}", common::base64(b));
        // Image 0 is sound and unused; image 1, the material's, is broken.
        model["images"] = json!([{"uri": uri(&good)}, {"uri": uri(&bytes)}]);
        model["textures"] = json!([{"source": 1}]);
        model["materials"] =
            json!([{"name": "m", "pbrMetallicRoughness": {"baseColorTexture": {"index": 0}}}]);
        model["meshes"][0]["primitives"][0]["material"] = json!(0);
        let path = dir.path().join(format!("{name}.gltf"));
        std::fs::write(&path, model.to_string()).expect("write");
        let out = dir.path().join(format!("{name}-out"));
        let run = export(&path, &out);
        let stderr = String::from_utf8_lossy(&run.stderr);
        assert_eq!(run.status.code(), Some(2), "{name}: {stderr}");
        assert_eq!(stderr.trim().lines().count(), 1, "{name}: {stderr}");
        assert!(
            stderr.contains(&format!("{name}.gltf")) && stderr.contains("images[1] (data URI)"),
            "{name}: {stderr}"
        );
        assert!(stderr.contains(says), "{name}: {stderr}");
        assert!(!out.exists(), "{name}");
    }
}
