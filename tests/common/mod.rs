//! Shared helpers of the integration tests: synthetic scenes and frames.
#![allow(dead_code)]

use std::path::PathBuf;

use glam::{DVec2, DVec3};
use isodecal::engine::frame::{Frame, FrameSpec};
use isodecal::engine::scene::{Material, Scene, Texture};

/// The repository root.
pub fn repo() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

/// What a test does when an input it needs is missing: on a developer's machine it says so and
/// passes as skipped; where the variable `require` names is set (`.ci/run` sets
/// `ISODECAL_REQUIRE_ADAPTER`, and `ISODECAL_REQUIRE_MODELS` where `../shared` is checked out)
/// it fails, so a check cannot pass there by not running.
pub fn missing<T>(what: &str, require: &str) -> Option<T> {
    assert!(
        std::env::var_os(require).is_none(),
        "{what} is missing, and {require} asks for it"
    );
    eprintln!("skipped: {what} is missing");
    None
}

/// `../shared/models/<name>` when that folder has it (else [`missing`]).
pub fn shared_model(name: &str) -> Option<PathBuf> {
    let p = repo().join("../shared/models").join(name);
    if p.exists() {
        Some(p)
    } else {
        missing(
            &format!("../shared/models/{name}"),
            "ISODECAL_REQUIRE_MODELS",
        )
    }
}

/// A one-material scene from a grid `(u, v) -> point`, with UV = (u, v) over `[0,1]²`.
pub fn grid_scene(nu: usize, nv: usize, texture: u32, point: impl Fn(f64, f64) -> DVec3) -> Scene {
    let mut positions = Vec::new();
    let mut uvs = Vec::new();
    for j in 0..=nv {
        for i in 0..=nu {
            let (u, v) = (i as f64 / nu as f64, j as f64 / nv as f64);
            positions.push(point(u, v));
            uvs.push(DVec2::new(u, v));
        }
    }
    let row = nu as u32 + 1;
    let mut tris = Vec::new();
    for j in 0..nv as u32 {
        for i in 0..nu as u32 {
            let a = j * row + i;
            tris.push([a, a + row, a + 1]);
            tris.push([a + 1, a + row, a + row + 1]);
        }
    }
    let mut scene = Scene::default();
    scene.materials.push(Material {
        name: "surface".into(),
        base_color_factor: [1.0; 4],
        texture: Some(Texture::filled(texture, texture, [0.8, 0.8, 0.8, 1.0])),
        maps: Default::default(),
    });
    scene.push_mesh(&positions, &uvs, &tris, 0);
    scene.compute_missing_normals();
    scene
}

/// A frame from its parts.
pub fn frame(center: [f64; 3], view: [f64; 3], up: [f64; 3], size: [f64; 2]) -> Frame {
    Frame::new(&FrameSpec {
        center,
        view,
        up,
        size,
    })
    .expect("valid frame")
}

/// Where a decal landed in an exported model: for the centre of each of the decal grid's 8×8
/// cells (colour constant far around it), the front-most surface point on the viewing line
/// through that frame point (the exact projection), its texture coordinates in the model and
/// the colour its material's texture holds there, against the decal image's colour.
pub struct Placement {
    /// Cell centres whose viewing line hits the model.
    pub checked: usize,
    /// Of those, texels whose colour differs from the decal's by more than 8/255.
    pub wrong: usize,
    /// The largest difference, 0–1.
    pub worst: f64,
    /// The wrong ones: frame coordinates, angle (degrees) between the normal and −V, depth.
    pub wrong_at: Vec<(DVec2, f64, f64)>,
}

/// Checks a decal's placement in `scene` (loaded from an exported model) along `frame`; points
/// whose surface turns from −V by more than `fade_from` degrees (where an angle limit fades the
/// decal) are left out.
pub fn placement(
    scene: &Scene,
    frame: &Frame,
    decal: &image::RgbaImage,
    fade_from: f64,
) -> Placement {
    let bvh = isodecal::engine::visibility::bvh::Bvh::new(scene);
    let diagonal = scene.diagonal();
    let mut out = Placement {
        checked: 0,
        wrong: 0,
        worst: 0.0,
        wrong_at: Vec::new(),
    };
    for j in 0..8 {
        for i in 0..8 {
            let rs = DVec2::new((i as f64 + 0.5) / 8.0, (j as f64 + 0.5) / 8.0);
            let origin = frame.point_at(rs) - frame.view * diagonal;
            let Some((t, tri)) = bvh.first_hit(origin, frame.view) else {
                continue;
            };
            let p = origin + frame.view * t;
            let [a, b, c] = scene.corners(tri as usize);
            let w = barycentric(p, a, b, c);
            let normal = (b - a).cross(c - a).normalize();
            let angle = normal.dot(-frame.view).abs().acos().to_degrees();
            if angle > fade_from {
                continue;
            }
            let [ua, ub, uc] = scene.uv_corners(tri as usize);
            let uv = ua * w[0] + ub * w[1] + uc * w[2];
            let material = &scene.materials[scene.triangle_material[tri as usize] as usize];
            let Some(texture) = &material.texture else {
                out.checked += 1;
                out.wrong += 1;
                out.worst = 1.0;
                out.wrong_at.push((rs, angle, frame.depth(p)));
                continue;
            };
            let got = isodecal::engine::texels::unique_layout::sample_bilinear(texture, uv);
            let px = decal.get_pixel(
                (rs.x * f64::from(decal.width())) as u32,
                (rs.y * f64::from(decal.height())) as u32,
            );
            let diff = (0..3)
                .map(|k| (f64::from(got[k]) / 65535.0 - f64::from(px[k]) / 255.0).abs())
                .fold(0.0, f64::max);
            out.checked += 1;
            if diff > 8.0 / 255.0 {
                out.wrong += 1;
                out.wrong_at.push((rs, angle, frame.depth(p)));
            }
            out.worst = out.worst.max(diff);
        }
    }
    out
}

fn barycentric(p: DVec3, a: DVec3, b: DVec3, c: DVec3) -> [f64; 3] {
    let (v0, v1, v2) = (b - a, c - a, p - a);
    let (d00, d01, d11) = (v0.dot(v0), v0.dot(v1), v1.dot(v1));
    let (d20, d21) = (v2.dot(v0), v2.dot(v1));
    let den = d00 * d11 - d01 * d01;
    let v = (d11 * d20 - d01 * d21) / den;
    let w = (d00 * d21 - d01 * d20) / den;
    [1.0 - v - w, v, w]
}

/// Renders `project` through `isodecal render` along decal `decal`, unlit, `size`² pixels;
/// `None` without a graphics adapter (the message says so).
pub fn render_along(project: &std::path::Path, decal: &str, size: u32) -> Option<image::RgbaImage> {
    render_along_shaded(project, decal, size, false)
}

/// As [`render_along`], lit (the default key light) when `lit`.
pub fn render_along_shaded(
    project: &std::path::Path,
    decal: &str,
    size: u32,
    lit: bool,
) -> Option<image::RgbaImage> {
    let out = project.with_extension(format!("{decal}.png"));
    let mut args = vec![
        "render".to_string(),
        project.to_string_lossy().into_owned(),
        "--out".into(),
        out.to_string_lossy().into_owned(),
        "--size".into(),
        format!("{size}x{size}"),
        "--along-decal".into(),
        decal.into(),
    ];
    if !lit {
        args.push("--unlit".into());
    }
    let run = std::process::Command::new(env!("CARGO_BIN_EXE_isodecal"))
        .args(&args)
        .output()
        .expect("runs");
    let stderr = String::from_utf8_lossy(&run.stderr);
    if !run.status.success() {
        assert!(
            stderr.contains("no graphics adapter"),
            "render failed: {stderr}"
        );
        return missing(
            &format!("a graphics adapter ({})", stderr.trim()),
            "ISODECAL_REQUIRE_ADAPTER",
        );
    }
    Some(image::open(&out).expect("png").to_rgba8())
}

/// A project baked at full detail with a fresh cache (what the editor shows, no files).
pub fn bake(
    project: &isodecal::project::Project,
    path: &std::path::Path,
) -> isodecal::bake::ProjectBake {
    use isodecal::bake::{BakeOptions, SceneCache, bake_project};
    use isodecal::engine::pipeline::BakeControl;
    bake_project(
        project,
        path,
        &mut SceneCache::new(),
        &BakeOptions::default(),
        BakeControl::full(),
    )
    .expect("bake")
}

/// The materials of `project` that need a unique layout, as `--unique-layout auto` finds them.
pub fn shared_materials(
    project: &isodecal::project::Project,
    path: &std::path::Path,
) -> Vec<String> {
    use isodecal::bake::{BakeOptions, SceneCache};
    isodecal::bake::shared_materials(
        project,
        path,
        &BakeOptions::default(),
        &mut SceneCache::new(),
    )
    .expect("detection")
}

/// Standard base64 of `bytes`, for the data URIs of the glTF files tests write.
pub fn base64(bytes: &[u8]) -> String {
    const A: &[u8; 64] = b"ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
    let mut out = String::new();
    for chunk in bytes.chunks(3) {
        let b = [
            chunk[0],
            *chunk.get(1).unwrap_or(&0),
            *chunk.get(2).unwrap_or(&0),
        ];
        let n = (u32::from(b[0]) << 16) | (u32::from(b[1]) << 8) | u32::from(b[2]);
        for k in 0..4 {
            let c = if k <= chunk.len() {
                A[(n >> (18 - 6 * k) & 63) as usize]
            } else {
                b'='
            };
            out.push(c as char);
        }
    }
    out
}

/// The frame coordinates of each covered texel of a decal on a material.
pub fn covered_map(
    m: &isodecal::engine::pipeline::MaterialBake,
) -> std::collections::HashMap<u32, DVec2> {
    m.footprint
        .samples
        .iter()
        .enumerate()
        .filter_map(|(k, s)| m.map[k].filter(|_| m.covered[k]).map(|rs| (s.texel, rs)))
        .collect()
}

/// Of two covered maps: the texels both cover, and the largest difference between them there.
pub fn map_agreement(
    a: &std::collections::HashMap<u32, DVec2>,
    b: &std::collections::HashMap<u32, DVec2>,
) -> (usize, f64) {
    let both = a.keys().filter(|t| b.contains_key(t)).count();
    let worst = a
        .iter()
        .filter_map(|(t, ra)| Some((*ra - *b.get(t)?).length()))
        .fold(0.0, f64::max);
    (both, worst)
}

/// The decal of the textured half-cylinder tests (0.9 × 0.6, from +z, over the middle) baked on
/// `model`.
pub fn half_cylinder_bake(model: &std::path::Path) -> isodecal::bake::ProjectBake {
    let mut project = isodecal::assets_gen::default_project();
    project.model = model.display().to_string();
    let d = &mut project.decals[0];
    d.image = Some(repo().join("assets/decal-grid.png").display().to_string());
    (d.center, d.view, d.up, d.size) = (
        [0.0, 0.5, 2.0],
        [0.0, 0.0, -1.0],
        [0.0, 1.0, 0.0],
        [0.9, 0.6],
    );
    let path = model.with_file_name("project.ron");
    bake(&project, &path)
}

/// A half cylinder of `n`×`n` quads over [-1, 1] × [0, 1] × [0, 1]: in floats, or quantised
/// (u16 normalised positions in the unit cube, scaled back by the node; u16 normalised UVs).
pub fn half_cylinder_gltf(path: &std::path::Path, quantized: bool) {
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
    idx.extend(grid_indices(n));
    let (pos_len, uv_len, idx_len) = (pos.len(), uvs.len(), idx.len());
    let mut bin = pos;
    bin.extend(uvs);
    bin.extend(idx);
    let png = gradient_png();
    let count = row * row;
    let (pos_accessor, uv_accessor, node) = if quantized {
        (
            serde_json::json!({"bufferView": 0, "componentType": 5123, "normalized": true, "count": count, "type": "VEC3", "min": [0, 0, 0], "max": [65535, 65535, 65535]}),
            serde_json::json!({"bufferView": 1, "componentType": 5123, "normalized": true, "count": count, "type": "VEC2"}),
            serde_json::json!({"mesh": 0, "translation": [-1.0, 0.0, 0.0], "scale": [2.0, 1.0, 1.0]}),
        )
    } else {
        (
            serde_json::json!({"bufferView": 0, "componentType": 5126, "count": count, "type": "VEC3", "min": [-1, 0, 0], "max": [1, 1, 1]}),
            serde_json::json!({"bufferView": 1, "componentType": 5126, "count": count, "type": "VEC2"}),
            serde_json::json!({"mesh": 0}),
        )
    };
    let stride = if quantized {
        serde_json::json!(8)
    } else {
        serde_json::json!(12)
    };
    let mut doc = serde_json::json!({
        "asset": {"version": "2.0"}, "scene": 0, "scenes": [{"nodes": [0]}], "nodes": [node],
        "meshes": [{"primitives": [{"attributes": {"POSITION": 0, "TEXCOORD_0": 1}, "indices": 2, "material": 0}]}],
        "materials": [{"name": "skin", "pbrMetallicRoughness": {"baseColorTexture": {"index": 0}}}],
        "textures": [{"source": 0}],
        "images": [{"uri": format!("data:image/png;base64,{}", base64(&png))}],
        "buffers": [{"byteLength": bin.len(), "uri": format!("data:application/octet-stream;base64,{}", base64(&bin))}],
        "bufferViews": [
            {"buffer": 0, "byteOffset": 0, "byteLength": pos_len, "byteStride": stride},
            {"buffer": 0, "byteOffset": pos_len, "byteLength": uv_len},
            {"buffer": 0, "byteOffset": pos_len + uv_len, "byteLength": idx_len}
        ],
        "accessors": [pos_accessor, uv_accessor,
            {"bufferView": 2, "componentType": 5125, "count": n * n * 6, "type": "SCALAR"}]
    });
    if quantized {
        doc["extensionsUsed"] = serde_json::json!(["KHR_mesh_quantization"]);
        doc["extensionsRequired"] = serde_json::json!(["KHR_mesh_quantization"]);
    }
    std::fs::write(path, doc.to_string()).expect("write");
}

/// `report.json` without the keys that hold wall times.
pub fn report_without_timings(bytes: &[u8]) -> Vec<u8> {
    fn strip(v: &mut serde_json::Value) {
        match v {
            serde_json::Value::Object(map) => {
                map.remove("timings_ms");
                map.remove("time_ms");
                map.values_mut().for_each(strip);
            }
            serde_json::Value::Array(items) => items.iter_mut().for_each(strip),
            _ => {}
        }
    }
    let mut v: serde_json::Value = serde_json::from_slice(bytes).expect("report.json parses");
    strip(&mut v);
    serde_json::to_vec_pretty(&v).expect("serialises")
}

/// The u32 little-endian indices of an `n`×`n` grid of quads (two triangles each) over
/// `(n + 1)²` row-major vertices.
pub fn grid_indices(n: u32) -> Vec<u8> {
    let row = n + 1;
    let mut idx = Vec::new();
    for j in 0..n {
        for i in 0..n {
            let a = j * row + i;
            for k in [a, a + row, a + 1, a + 1, a + row, a + row + 1] {
                idx.extend(k.to_le_bytes());
            }
        }
    }
    idx
}

/// A 256² PNG whose texel (x, y) holds red x, green y: where a UV lands is readable.
pub fn gradient_png() -> Vec<u8> {
    let texture =
        image::RgbaImage::from_fn(256, 256, |x, y| image::Rgba([x as u8, y as u8, 128, 255]));
    let mut png = Vec::new();
    texture
        .write_to(&mut std::io::Cursor::new(&mut png), image::ImageFormat::Png)
        .expect("png");
    png
}

/// The isometry error of an exported map, measured anew from the files alone.
#[derive(Clone, Copy, Debug, Default)]
pub struct ReadBack {
    /// Texels the map covers (B = 1).
    pub covered: usize,
    /// Of those, texels whose surface point the frame does not see (should be none).
    pub hidden: usize,
    /// Covered texels with no surface point of the material at their centre.
    pub unmapped: usize,
    /// Largest distance between the map's (R, G) and the exact projection, frame fractions.
    pub max: f64,
}

/// Reads `<material>.map.exr` back and measures it against the exact projection at texel
/// centres, independently of the bake: every triangle of material `material` of `scene` is
/// rasterised at texel centres here (UVs in [0, 1]); a texel's surface point is the front-most
/// along V of those at its centre that lie near the frame and that the frame sees (a texel
/// shared by mirrored halves has one point on each); its exact frame coordinates are its
/// projection. A covered texel none of whose points the frame sees counts as hidden.
pub fn read_back_error(
    scene: &Scene,
    material: u32,
    frame: &Frame,
    map: &std::path::Path,
) -> ReadBack {
    let map = image::open(map).expect("map").to_rgba32f();
    let (w, h) = map.dimensions();
    // Per texel: depth along V and point of every candidate.
    let mut best: Vec<Vec<(f64, DVec3)>> = vec![Vec::new(); (w * h) as usize];
    let size = DVec2::new(f64::from(w), f64::from(h));
    for t in 0..scene.triangles.len() {
        if scene.triangle_material[t] != material {
            continue;
        }
        let p = scene.corners(t);
        let uv = scene.uv_corners(t).map(|u| u * size);
        let lo = uv[0].min(uv[1]).min(uv[2]);
        let hi = uv[0].max(uv[1]).max(uv[2]);
        let area = (uv[1] - uv[0]).perp_dot(uv[2] - uv[0]);
        if area.abs() < 1e-300 {
            continue;
        }
        let i0 = (lo.x - 0.5).ceil().max(0.0) as u32;
        let j0 = (lo.y - 0.5).ceil().max(0.0) as u32;
        let i1 = ((hi.x - 0.5).floor().min(f64::from(w) - 1.0)).max(-1.0);
        let j1 = ((hi.y - 0.5).floor().min(f64::from(h) - 1.0)).max(-1.0);
        if i1 < 0.0 || j1 < 0.0 {
            continue;
        }
        for j in j0..=j1 as u32 {
            for i in i0..=i1 as u32 {
                let c = DVec2::new(f64::from(i) + 0.5, f64::from(j) + 0.5);
                let a = (uv[1] - c).perp_dot(uv[2] - c) / area;
                let b = (uv[2] - c).perp_dot(uv[0] - c) / area;
                let g = 1.0 - a - b;
                if a < 0.0 || b < 0.0 || g < 0.0 {
                    continue;
                }
                let point = p[0] * a + p[1] * b + p[2] * g;
                let rs = frame.frame_coords(point);
                if !(-0.03..=1.03).contains(&rs.x) || !(-0.03..=1.03).contains(&rs.y) {
                    continue;
                }
                best[(j * w + i) as usize].push((frame.depth(point), point));
            }
        }
    }
    let bvh = isodecal::engine::visibility::bvh::Bvh::new(scene);
    let diagonal = scene.diagonal();
    let mut out = ReadBack::default();
    for (k, px) in map.pixels().enumerate() {
        if px.0[2] != 1.0 {
            continue;
        }
        out.covered += 1;
        let candidates = &mut best[k];
        if candidates.is_empty() {
            out.unmapped += 1;
            continue;
        }
        candidates.sort_by(|a, b| a.0.total_cmp(&b.0));
        let seen = |point: DVec3| {
            let origin = frame.point_at(frame.frame_coords(point)) - frame.view * diagonal;
            bvh.first_hit(origin, frame.view)
                .is_some_and(|(t, _)| (origin + frame.view * t - point).length() < 1e-5 * diagonal)
        };
        let Some(&(_, point)) = candidates.iter().find(|(_, p)| seen(*p)) else {
            out.hidden += 1;
            continue;
        };
        let exact = frame.frame_coords(point);
        let got = DVec2::new(f64::from(px.0[0]), f64::from(px.0[1]));
        out.max = out.max.max((got - exact).length());
    }
    out
}

#[cfg(feature = "gui")]
pub mod editor;
