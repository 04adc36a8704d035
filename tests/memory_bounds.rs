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
