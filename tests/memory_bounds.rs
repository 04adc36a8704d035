//! Exports of hostile inputs stay within `--max-memory` (plus 10%): each one's peak resident
//! memory is read from `/proc` while it runs (Linux only; elsewhere the exit status alone is
//! checked).

mod common;

use std::io::Write as _;
use std::path::Path;
use std::process::{Command, Output, Stdio};
use std::time::Duration;

use serde_json::json;

/// Runs `cmd`, polling its peak resident set (`VmHWM`, monotonic) every few milliseconds:
/// its output and that peak in bytes (0 where `/proc` cannot be read).
fn run_with_peak(cmd: &mut Command) -> (Output, u64) {
    let mut child = cmd
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("isodecal runs");
    let status = format!("/proc/{}/status", child.id());
    let mut peak = 0;
    while child.try_wait().expect("wait").is_none() {
        if let Ok(text) = std::fs::read_to_string(&status)
            && let Some(kib) = text
                .lines()
                .find_map(|l| l.strip_prefix("VmHWM:"))
                .and_then(|v| v.trim().trim_end_matches("kB").trim().parse::<u64>().ok())
        {
            peak = peak.max(kib * 1024);
        }
        std::thread::sleep(Duration::from_millis(2));
    }
    (child.wait_with_output().expect("output"), peak)
}

/// A PNG chunk with its CRC.
fn chunk(out: &mut Vec<u8>, kind: &[u8; 4], data: &[u8]) {
    out.extend((data.len() as u32).to_be_bytes());
    let mut crc = flate2::Crc::new();
    crc.update(kind);
    crc.update(data);
    out.extend(kind);
    out.extend(data);
    out.extend(crc.sum().to_be_bytes());
}

fn zlib(data: &[u8]) -> Vec<u8> {
    let mut z = flate2::write::ZlibEncoder::new(Vec::new(), flate2::Compression::best());
    z.write_all(data).expect("deflate");
    z.finish().expect("deflate")
}

/// A 64² grey PNG whose ICC profile inflates to 400 MiB from 400 KB.
fn icc_bomb_png() -> Vec<u8> {
    let mut header = Vec::new();
    header.extend(64u32.to_be_bytes());
    header.extend(64u32.to_be_bytes());
    header.extend([8, 2, 0, 0, 0]);
    let mut profile = b"bomb\0\0".to_vec();
    profile.extend(zlib(&vec![0u8; 400 << 20]));
    let rows: Vec<u8> = (0..64)
        .flat_map(|_| std::iter::once(0).chain(std::iter::repeat_n(0x80, 64 * 3)))
        .collect();
    let mut png = b"\x89PNG\r\n\x1a\n".to_vec();
    chunk(&mut png, b"IHDR", &header);
    chunk(&mut png, b"iCCP", &profile);
    chunk(&mut png, b"IDAT", &zlib(&rows));
    chunk(&mut png, b"IEND", &[]);
    png
}

/// A one-triangle glTF whose base colour texture is `png`, in a data URI.
fn textured_triangle(png: &[u8]) -> serde_json::Value {
    let mut bin = Vec::new();
    for f in [
        0.0f32, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 1.0, 1.0, 1.0, 0.0, 0.0,
    ] {
        bin.extend(f.to_le_bytes());
    }
    let uri = |mime: &str, b: &[u8]| format!("data:{mime};base64,{}", common::base64(b));
    json!({
        "asset": {"version": "2.0"}, "scene": 0, "scenes": [{"nodes": [0]}],
        "nodes": [{"mesh": 0}],
        "meshes": [{"primitives": [{"attributes": {"POSITION": 0, "TEXCOORD_0": 1}, "material": 0}]}],
        "materials": [{"name": "paper", "pbrMetallicRoughness": {"baseColorTexture": {"index": 0}}}],
        "textures": [{"source": 0}],
        "images": [{"uri": uri("image/png", png)}],
        "buffers": [{"byteLength": bin.len(), "uri": uri("application/octet-stream", &bin)}],
        "bufferViews": [
            {"buffer": 0, "byteOffset": 0, "byteLength": 36},
            {"buffer": 0, "byteOffset": 36, "byteLength": 24}
        ],
        "accessors": [
            {"bufferView": 0, "componentType": 5126, "count": 3, "type": "VEC3", "min": [0, 0, 0], "max": [1, 1, 0]},
            {"bufferView": 1, "componentType": 5126, "count": 3, "type": "VEC2"}
        ]
    })
}

/// `isodecal export` of one decal over the triangle's middle under `--max-memory 100M`.
fn export_small(model: &Path, decal: &Path, out: &Path) -> (Output, u64) {
    run_with_peak(
        Command::new(env!("CARGO_BIN_EXE_isodecal"))
            .args(["export", "--model"])
            .arg(model)
            .arg("--decal")
            .arg(decal)
            .args(["--center", "0.3,0.3,1", "--view=0,0,-1", "--up", "0,1,0"])
            .args(["--size", "0.5,0.5", "--max-memory", "100M", "--out"])
            .arg(out),
    )
}

/// What `--max-memory 100M` allows, with the 10% the issue grants.
const SMALL_BOUND: u64 = 110 << 20;

#[test]
fn compressed_png_chunks_do_not_inflate_past_the_budget() {
    let dir = tempfile::tempdir().expect("temp dir");
    let bomb = dir.path().join("bomb.png");
    std::fs::write(&bomb, icc_bomb_png()).expect("write");
    let plain = dir.path().join("triangle.gltf");
    std::fs::write(
        &plain,
        textured_triangle(&common::gradient_png()).to_string(),
    )
    .expect("write");
    let bombed = dir.path().join("bombed.gltf");
    std::fs::write(&bombed, textured_triangle(&icc_bomb_png()).to_string()).expect("write");
    let decal = common::repo().join("assets/decal-grid.png");
    // The bomb as the decal, then as the model's texture: each read as the plain image it is.
    for (name, model, decal) in [("decal", &plain, &bomb), ("model", &bombed, &decal)] {
        let out = dir.path().join(name);
        let (run, peak) = export_small(model, decal, &out);
        let stderr = String::from_utf8_lossy(&run.stderr);
        assert!(run.status.success(), "{name}: {stderr}");
        assert!(peak <= SMALL_BOUND, "{name}: peak {} MiB", peak >> 20);
    }
}

/// A mesh of `n`² triangles in z = 0 over [-1, 1]², with UVs `uv(k)` for vertex `k`, and
/// `extra` merged into its base colour material.
fn triangles_gltf(n: u32, uv: impl Fn(u32) -> [f32; 2], material: serde_json::Value) -> String {
    let (mut pos, mut uvs) = (Vec::new(), Vec::new());
    let d = 2.0 / n as f32;
    for j in 0..n {
        for i in 0..n {
            let (x, y) = (-1.0 + d * i as f32, -1.0 + d * j as f32);
            for (dx, dy) in [(0.0, 0.0), (d, 0.0), (0.0, d), (d, 0.0), (d, d), (0.0, d)] {
                let k = (pos.len() / 12) as u32;
                pos.extend(
                    [x + dx, y + dy, 0.0f32]
                        .iter()
                        .flat_map(|f| f.to_le_bytes()),
                );
                uvs.extend(uv(k).iter().flat_map(|f| f.to_le_bytes()));
            }
        }
    }
    let count = pos.len() / 12;
    let (pos_len, uv_len) = (pos.len(), uvs.len());
    pos.extend(uvs);
    json!({
        "asset": {"version": "2.0"}, "scene": 0, "scenes": [{"nodes": [0]}],
        "nodes": [{"mesh": 0}],
        "extensionsUsed": ["KHR_texture_transform"],
        "meshes": [{"primitives": [{"attributes": {"POSITION": 0, "TEXCOORD_0": 1}, "material": 0}]}],
        "materials": [material],
        "buffers": [{"byteLength": pos.len(), "uri": format!("data:application/octet-stream;base64,{}", common::base64(&pos))}],
        "bufferViews": [
            {"buffer": 0, "byteOffset": 0, "byteLength": pos_len},
            {"buffer": 0, "byteOffset": pos_len, "byteLength": uv_len}
        ],
        "accessors": [
            {"bufferView": 0, "componentType": 5126, "count": count, "type": "VEC3", "min": [-1, -1, 0], "max": [1, 1, 0]},
            {"bufferView": 1, "componentType": 5126, "count": count, "type": "VEC2"}
        ]
    })
    .to_string()
}

/// Runs an export of a decal over the middle of the [-1, 1]² meshes above with `extra` flags,
/// under `--max-memory 200M`: its output, peak and seconds.
fn export_plane(model: &Path, out: &Path, extra: &[&str]) -> (Output, u64, f64) {
    let t = std::time::Instant::now();
    let (run, peak) = run_with_peak(
        Command::new(env!("CARGO_BIN_EXE_isodecal"))
            .args(["export", "--model"])
            .arg(model)
            .arg("--decal")
            .arg(common::repo().join("assets/decal-grid.png"))
            .args([
                "--center",
                "0,0,3",
                "--view=0,0,-1",
                "--up",
                "0,1,0",
                "--size",
                "1.5,1.5",
            ])
            .args(["--resolution", "1024", "--max-memory", "200M"])
            .args(extra)
            .arg("--out")
            .arg(out),
    );
    (run, peak, t.elapsed().as_secs_f64())
}

#[test]
fn uvs_of_garbage_or_endless_overlap_are_refused_quickly_within_the_budget() {
    let dir = tempfile::tempdir().expect("temp dir");
    let plain = json!({"name": "m", "pbrMetallicRoughness": {"baseColorFactor": [1, 1, 1, 1]}});
    // Each case ran for minutes and grew to gigabytes before: UVs as a misread accessor gives
    // them (up to 2.5e38); a texture transform scaling them by 1e30; 8,192 triangles each
    // mapped over the whole texture (a quad mesh with one UV square per quad); 20,000 slivers
    // with random UVs.
    let garbage = |k: u32| [2.5e38 * ((k % 7) as f32 - 3.0) / 3.0, 1e37 * (k % 5) as f32];
    let whole = |k: u32| [[0.0, 1.0], [1.0, 1.0], [0.0, 0.0]][(k % 3) as usize];
    let mut seed = 0x9e37_79b9_7f4a_7c15u64;
    let random: Vec<[f32; 2]> = (0..6 * 64 * 64)
        .map(|_| {
            let mut next = || {
                seed ^= seed << 13;
                seed ^= seed >> 7;
                seed ^= seed << 17;
                (seed >> 40) as f32 / (1u64 << 24) as f32
            };
            [next(), next()]
        })
        .collect();
    let scaled = json!({"name": "m", "pbrMetallicRoughness": {"baseColorTexture": {
        "index": 0, "extensions": {"KHR_texture_transform": {"scale": [1e30, 1e30]}}}}});
    let mut cases = vec![
        ("garbage-uvs", triangles_gltf(16, garbage, plain.clone())),
        (
            "whole-texture-quads",
            triangles_gltf(64, whole, plain.clone()),
        ),
        (
            "random-uvs",
            triangles_gltf(64, |k| random[k as usize], plain.clone()),
        ),
    ];
    let mut transformed: serde_json::Value =
        serde_json::from_str(&triangles_gltf(16, whole, scaled)).expect("json");
    transformed["textures"] = json!([{"source": 0}]);
    transformed["images"] = json!([{"uri": format!("data:image/png;base64,{}",
        common::base64(&common::gradient_png()))}]);
    cases.push(("transform-1e30", transformed.to_string()));
    for (name, text) in cases {
        let model = dir.path().join(format!("{name}.gltf"));
        std::fs::write(&model, text).expect("write");
        let out = dir.path().join(name);
        let (run, peak, seconds) = export_plane(&model, &out, &[]);
        let stderr = String::from_utf8_lossy(&run.stderr);
        println!(
            "{name}: exit {:?} in {seconds:.2} s, peak {} MiB",
            run.status.code(),
            peak >> 20
        );
        assert!(matches!(run.status.code(), Some(0 | 2)), "{name}: {stderr}");
        assert!(seconds < 60.0, "{name}: {seconds:.1} s");
        assert!(peak <= 220 << 20, "{name}: peak {} MiB", peak >> 20);
        if run.status.code() == Some(2) {
            assert!(stderr.contains("unique layout"), "{name}: {stderr}");
        }
    }
    // The overlapping quads get texels of their own with a unique layout.
    let model = dir.path().join("whole-texture-quads.gltf");
    let (run, _, _) = export_plane(
        &model,
        &dir.path().join("laid-out"),
        &["--unique-layout", "auto"],
    );
    assert!(
        run.status.success(),
        "{}",
        String::from_utf8_lossy(&run.stderr)
    );
}

#[test]
fn the_default_budget_stays_inside_the_address_space_limit() {
    // Under `ulimit -v` 3 GB a 8192² texture (4.5 GiB of bake) is refused by the budget with
    // exit 2; the budget once came from the machine's memory alone and the run aborted.
    let dir = tempfile::tempdir().expect("temp dir");
    let model = dir.path().join("plane.gltf");
    let plain = json!({"name": "m", "pbrMetallicRoughness": {"baseColorFactor": [1, 1, 1, 1]}});
    std::fs::write(
        &model,
        triangles_gltf(4, |k| [(k % 2) as f32, (k % 3) as f32 / 2.0], plain),
    )
    .expect("write");
    let script = format!(
        "ulimit -v 3000000 && exec '{}' export --model '{}' --decal '{}' --center 0,0,3 \
         --view=0,0,-1 --up 0,1,0 --size 1.5,1.5 --resolution 8192 --out '{}'",
        env!("CARGO_BIN_EXE_isodecal"),
        model.display(),
        common::repo().join("assets/decal-grid.png").display(),
        dir.path().join("out").display()
    );
    let run = Command::new("sh")
        .args(["-c", &script])
        .output()
        .expect("sh runs");
    let stderr = String::from_utf8_lossy(&run.stderr);
    assert_eq!(run.status.code(), Some(2), "{stderr}");
    assert!(stderr.contains("memory budget"), "{stderr}");
}
