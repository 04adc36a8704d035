//! Frames and views a user may give that the method must not misread: a frame many times wider
//! than the model (its network laid over the part the model fills) and a view that runs along
//! the surface (refused, not smeared).

mod common;

use std::path::Path;
use std::process::{Command, Output};

use serde_json::{Value, json};

/// `isodecal export` of one decal with the given placement flags.
fn export(model: &Path, placement: &[&str], out: &Path) -> Output {
    Command::new(env!("CARGO_BIN_EXE_isodecal"))
        .args(["export", "--model"])
        .arg(model)
        .arg("--decal")
        .arg(common::repo().join("assets/decal-grid.png"))
        .args(placement)
        .arg("--out")
        .arg(out)
        .output()
        .expect("isodecal runs")
}

/// Texels covered and max error of the first decal's first material in `out`'s report.
fn covered_and_error(out: &Path) -> (u64, f64) {
    let report: Value =
        serde_json::from_slice(&std::fs::read(out.join("report.json")).expect("report"))
            .expect("report parses");
    let m = &report["decals"][0]["materials"][0];
    (
        m["texels_covered"].as_u64().expect("texels"),
        m["error"]["max"].as_f64().expect("error"),
    )
}

#[test]
fn a_frame_far_wider_than_the_model_covers_it() {
    let model = common::repo().join("assets/teapot.glb");
    let dir = tempfile::tempdir().expect("temp dir");
    let run = |size: &str, network: &str, method: &str| {
        let out = dir.path().join(format!("{size}-{network}-{method}"));
        let placement = [
            "--center",
            "0,1.5,8",
            "--view=0,0,-1",
            "--up",
            "0,1,0",
            "--size",
            size,
            "--network",
            network,
            "--method",
            method,
        ];
        let r = export(&model, &placement, &out);
        assert!(
            r.status.success(),
            "{size} {network} {method}: {}",
            String::from_utf8_lossy(&r.stderr)
        );
        covered_and_error(&out)
    };
    for size in ["50,50", "1000,1000"] {
        let (exact, _) = run(size, "8x8", "exact");
        assert!(exact > 390_000, "{size}: the teapot's front: {exact}");
        // The 8×8 network over what the frame sees: before, none of its lines met the teapot.
        let (fixed, error) = run(size, "8x8", "warp");
        assert!(fixed * 1000 >= exact * 999, "{size}: {fixed} of {exact}");
        assert!(error < 1e-2, "{size} 8x8: {error}");
        let (auto, error) = run(size, "auto", "warp");
        assert!(auto * 1000 >= exact * 999, "{size}: {auto} of {exact}");
        assert!(error <= 1e-3, "{size} auto: {error}");
    }
}

/// A unit quad in z = 0, UVs over the whole texture.
fn quad() -> Value {
    let mut bytes = Vec::new();
    for f in [
        -1.0f32, -1.0, 0.0, 1.0, -1.0, 0.0, 1.0, 1.0, 0.0, -1.0, 1.0, 0.0, // positions
        0.0, 1.0, 1.0, 1.0, 1.0, 0.0, 0.0, 0.0, // UVs
    ] {
        bytes.extend(f.to_le_bytes());
    }
    for i in [0u16, 1, 2, 0, 2, 3] {
        bytes.extend(i.to_le_bytes());
    }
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
            {"buffer": 0, "byteOffset": 0, "byteLength": 48},
            {"buffer": 0, "byteOffset": 48, "byteLength": 32},
            {"buffer": 0, "byteOffset": 80, "byteLength": 12}
        ],
        "accessors": [
            {"bufferView": 0, "componentType": 5126, "count": 4, "type": "VEC3", "min": [-1, -1, 0], "max": [1, 1, 0]},
            {"bufferView": 1, "componentType": 5126, "count": 4, "type": "VEC2"},
            {"bufferView": 2, "componentType": 5123, "count": 6, "type": "SCALAR"}
        ]
    })
}

#[test]
fn a_view_along_the_surface_is_refused_not_smeared() {
    let dir = tempfile::tempdir().expect("temp dir");
    let model = dir.path().join("quad.gltf");
    std::fs::write(&model, quad().to_string()).expect("write");
    let placement = |view: &'static str| {
        [
            "--center",
            "-3,0,0",
            "--view",
            view,
            "--up",
            "0,0,1",
            "--size",
            "2,2",
            "--resolution",
            "128",
        ]
    };
    // Along the quad's own plane: every texel would read the image's middle row.
    let out = dir.path().join("edge-on");
    let r = export(&model, &placement("1,0,0"), &out);
    let stderr = String::from_utf8_lossy(&r.stderr);
    assert_eq!(r.status.code(), Some(2), "{stderr}");
    assert!(
        stderr.contains("edge-on") && stderr.contains("decals[0]"),
        "{stderr}"
    );
    assert_eq!(stderr.trim().lines().count(), 1, "{stderr}");
    assert!(!out.exists());
    // Turned 3° toward it, the quad takes the decal (steeply foreshortened, but a projection).
    let out = dir.path().join("turned");
    let r = export(&model, &placement("1,0,-0.0524"), &out);
    assert!(r.status.success(), "{}", String::from_utf8_lossy(&r.stderr));
    let (covered, error) = covered_and_error(&out);
    assert_eq!(covered, 128 * 128);
    assert!(error < 1e-6, "{error}");
}
