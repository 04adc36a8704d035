//! The duck (`../shared/models/duck.glb`), whose two halves share one mirrored UV layout: a decal
//! there is found shared, and with a unique layout (a) a decal seen from the front, across the
//! seam between the halves, renders along V as the decal image with no gap or doubled strip,
//! (b) a decal on one side leaves the other side undecorated, where the shared layout mirrors it
//! there, and (c) the exported `model.glb` carries the new layout and shows the decal where its
//! frame is; models without texture coordinates and meshes drawn by several nodes get layouts too.
#![cfg(feature = "gui")]

mod common;

use glam::DVec2;
use image::RgbaImage;
use isodecal::engine::frame::Frame;
use isodecal::engine::import::gltf_scene;
use isodecal::engine::visibility::bvh::Bvh;
use isodecal::export::{ExportOptions, export_project};
use isodecal::project::{DecalSpec, PROJECT_VERSION, Project};

const SIZE: u32 = 512;

fn decal(name: &str, center: [f64; 3], view: [f64; 3], side: f64, image: &str) -> DecalSpec {
    DecalSpec {
        name: name.into(),
        image: Some(image.into()),
        center,
        view,
        up: [0.0, 1.0, 0.0],
        size: [side, side],
        network: isodecal::engine::network::NetworkSpec::Uniform { n_r: 16, n_s: 16 },
        tolerance: None,
        method: Default::default(),
        opacity: 1.0,
        hidden: false,
        depth_range: None,
        angle_limit: None,
        ..DecalSpec::default()
    }
}

fn project_on(duck: &std::path::Path, decals: Vec<DecalSpec>) -> Project {
    Project {
        version: PROJECT_VERSION,
        model: duck.display().to_string(),
        resolution: 2048,
        decals,
        camera: None,
        unique_layout: Vec::new(),
    }
}

fn save(project: &Project, dir: &std::path::Path, name: &str) -> std::path::PathBuf {
    let path = dir.join(format!("{name}.ron"));
    isodecal::project::save(project, &path).expect("save");
    path
}

/// Box blur of one channel over `(2r+1)²` pixels.
fn blurred(get: impl Fn(u32, u32) -> f64, size: u32, r: i64) -> Vec<f64> {
    let n = size as i64;
    let mut out = vec![0.0; (size * size) as usize];
    for y in 0..n {
        for x in 0..n {
            let mut sum = 0.0;
            let mut count = 0.0;
            for dy in -r..=r {
                for dx in -r..=r {
                    let (u, v) = (x + dx, y + dy);
                    if (0..n).contains(&u) && (0..n).contains(&v) {
                        sum += get(u as u32, v as u32);
                        count += 1.0;
                    }
                }
            }
            out[(y * n + x) as usize] = sum / count;
        }
    }
    out
}

/// Pixels of the render along `frame` that see the duck facing V within 60°, at least `margin`
/// pixels from any pixel that does not.
fn facing_mask(scene: &isodecal::engine::scene::Scene, frame: &Frame, margin: i64) -> Vec<bool> {
    let bvh = Bvh::new(scene);
    let d = scene.diagonal();
    let facing: Vec<bool> = (0..SIZE * SIZE)
        .map(|k| {
            let rs = DVec2::new(
                (f64::from(k % SIZE) + 0.5) / f64::from(SIZE),
                (f64::from(k / SIZE) + 0.5) / f64::from(SIZE),
            );
            let origin = frame.point_at(rs) - frame.view * d;
            bvh.first_hit(origin, frame.view).is_some_and(|(_, t)| {
                let [a, b, c] = scene.corners(t as usize);
                (b - a).cross(c - a).normalize().dot(-frame.view).abs() > 60f64.to_radians().cos()
            })
        })
        .collect();
    let n = SIZE as i64;
    (0..n * n)
        .map(|k| {
            let (x, y) = (k % n, k / n);
            (-margin..=margin).all(|dy| {
                (-margin..=margin).all(|dx| {
                    let (u, v) = (x + dx, y + dy);
                    (0..n).contains(&u) && (0..n).contains(&v) && facing[(v * n + u) as usize]
                })
            })
        })
        .collect()
}

/// The largest difference (0–1, any channel, 9×9 box blur of both) between the render along V
/// and the decal image over `mask`: a gap (the duck's yellow) or a doubled strip at a seam
/// shows as a local difference the blur does not remove.
fn largest_difference(render: &RgbaImage, decal: &RgbaImage, mask: &[bool]) -> f64 {
    let mut worst = 0.0f64;
    let mut at = (0, 0);
    for c in 0..3 {
        let a = blurred(|x, y| f64::from(render.get_pixel(x, y)[c]) / 255.0, SIZE, 4);
        let b = blurred(
            |x, y| {
                let px = decal.get_pixel(x * decal.width() / SIZE, y * decal.height() / SIZE);
                f64::from(px[c]) / 255.0
            },
            SIZE,
            4,
        );
        for k in 0..a.len() {
            if mask[k] && (a[k] - b[k]).abs() > worst {
                worst = (a[k] - b[k]).abs();
                at = (k as u32 % SIZE, k as u32 / SIZE);
            }
        }
    }
    println!("  largest difference {worst:.3} at pixel {at:?}");
    worst
}

/// Pixels of `mask`, away from the decal's red border and orange corner cell, that show the
/// duck's yellow (bright red and green, little blue): none of the decal's colours or their mixes.
fn yellow_pixels(render: &RgbaImage, mask: &[bool]) -> usize {
    let border = SIZE / 32 + 4;
    let corner = SIZE / 8 + 4;
    (0..SIZE * SIZE)
        .filter(|&k| {
            let (x, y) = (k % SIZE, k / SIZE);
            let inner =
                (border..SIZE - border).contains(&x) && (border..SIZE - border).contains(&y);
            let p = render.get_pixel(x, y);
            let [r, g, b] = [p[0], p[1], p[2]].map(|c| f64::from(c) / 255.0);
            mask[k as usize]
                && inner
                && !(x < corner && y < corner)
                && r > 0.6
                && g > 0.5
                && b < 0.4
        })
        .count()
}

#[test]
fn duck_with_a_unique_layout_shows_the_decal_once_and_without_seams() {
    let Some(duck) = common::shared_model("duck.glb") else {
        return;
    };
    let repo = common::repo();
    let image_path = repo.join("assets/decal-grid.png");
    let image = image_path.display().to_string();
    let decal_image = image::open(&image_path).expect("decal").to_rgba8();
    let dir = tempfile::tempdir().expect("temp dir");

    // (a) From the front, across the plane where the mirrored halves meet.
    // The exact projection: what remains of the difference is the seams' and the texture's.
    let mut front = decal("front", [2.0, 0.55, 0.0], [-1.0, 0.0, 0.0], 0.5, &image);
    front.method = isodecal::engine::pipeline::Method::Exact;
    let mut project = project_on(&duck, vec![front.clone()]);
    let path = dir.path().join("front.ron");
    let names = common::shared_materials(&project, &path);
    assert_eq!(names, vec!["blinn3-fx".to_string()]);
    let shared = export_project(&project, &path, &ExportOptions::default()).expect("export");
    let before = shared.report.decals[0].materials[0].shared_texels_fraction;
    project.unique_layout = names;
    let export = export_project(&project, &path, &ExportOptions::default()).expect("export");
    let m = &export.report.decals[0].materials[0];
    println!(
        "front: shared texels {:.3} -> {:.4}, {} texels, error max {:.2} px",
        before, m.shared_texels_fraction, m.texels_covered, m.error_px.max
    );
    assert!(before > 0.3, "{before}");
    assert!(m.shared_texels_fraction <= 0.01);

    let frame = common::frame(front.center, front.view, front.up, front.size);
    let mask = facing_mask(&export.bake.model.prepared.scene, &frame, 4);
    let masked = mask.iter().filter(|&&m| m).count();
    assert!(masked > 20_000, "{masked} pixels face the view");
    let unique_path = save(&project, dir.path(), "front-unique");
    let Some(unique) = common::render_along(&unique_path, "front", SIZE) else {
        return;
    };
    project.unique_layout.clear();
    let shared_path = save(&project, dir.path(), "front-shared");
    let shared_render = common::render_along(&shared_path, "front", SIZE).expect("render");
    let (d_unique, d_shared) = (
        largest_difference(&unique, &decal_image, &mask),
        largest_difference(&shared_render, &decal_image, &mask),
    );
    println!(
        "front render vs decal image over {masked} pixels: largest blurred difference {d_unique:.3} (unique layout), {d_shared:.3} (shared layout)"
    );
    // Blurred differences left on the unique layout come from the texture's resolution where
    // the surface turns away (lines a few texels wide); a mirrored copy differs far more.
    assert!(d_unique < 0.25, "{d_unique}");
    assert!(
        d_shared > 0.5,
        "the check must see the shared layout's doubling: {d_shared}"
    );
    // A gap shows the duck's yellow through the decal, a colour the decal does not have.
    let gaps = yellow_pixels(&unique, &mask);
    let shared_gaps = yellow_pixels(&shared_render, &mask);
    println!(
        "yellow (base texture) pixels inside the decal: {gaps} (shared layout: {shared_gaps})"
    );
    assert_eq!(gaps, 0);

    // (b) On the left side; the right side, seen from there, against the duck without decal.
    let left = decal("left", [0.1, 0.9, 2.0], [0.0, 0.0, -1.0], 0.8, &image);
    let mut right = decal("right", [0.1, 0.9, -2.0], [0.0, 0.0, 1.0], 1.6, &image);
    right.hidden = true;
    let changed = |unique: bool, opacity: f32| {
        let mut l = left.clone();
        l.opacity = opacity;
        let mut p = project_on(&duck, vec![l, right.clone()]);
        if unique {
            p.unique_layout = vec!["blinn3-fx".into()];
        }
        let name = format!("side-{unique}-{opacity}");
        common::render_along(&save(&p, dir.path(), &name), "right", SIZE).expect("render")
    };
    // Only the surface facing the right view (within 60°) faces away from the left decal; near
    // the outline both decals' views see the same surface.
    let right_frame = common::frame(right.center, right.view, right.up, right.size);
    let right_mask = facing_mask(&export.bake.model.prepared.scene, &right_frame, 2);
    let differing = |a: &RgbaImage, b: &RgbaImage| {
        a.pixels()
            .zip(b.pixels())
            .zip(&right_mask)
            .filter(|((p, q), m)| **m && (0..3).any(|c| p[c].abs_diff(q[c]) > 24))
            .count()
    };
    let unique_changed = differing(&changed(true, 1.0), &changed(true, 0.0));
    let shared_changed = differing(&changed(false, 1.0), &changed(false, 0.0));
    println!(
        "right side: {unique_changed} pixels change with the left decal on the unique layout, {shared_changed} on the shared one"
    );
    assert_eq!(unique_changed, 0);
    assert!(shared_changed > 2_000);

    // (c) model.glb: the new layout travels with the model, the decal where its frame is.
    project.unique_layout = vec!["blinn3-fx".into()];
    let options = ExportOptions {
        glb: true,
        ..Default::default()
    };
    let export = export_project(&project, &path, &options).expect("export");
    let glb = &export
        .files
        .iter()
        .find(|(n, _)| n == "model.glb")
        .expect("glb")
        .1;
    let glb_path = dir.path().join("duck-decal.glb");
    std::fs::write(&glb_path, glb).expect("write");
    gltf::import(&glb_path).expect("gltf re-import");
    let scene = gltf_scene::scene(&glb_path).expect("reads back");
    let p = common::placement(&scene, &frame, &decal_image, 60.0);
    println!(
        "model.glb: {} cell centres checked, {} wrong",
        p.checked, p.wrong
    );
    assert!(p.checked >= 30);
    assert_eq!(p.wrong, 0, "worst {:.3}", p.worst);
}

/// A `nu × nv` grid of quads over `point(u, v)`, (u, v) ∈ [0,1]²: positions, UVs, triangles.
type Grid = (Vec<[f32; 3]>, Vec<[f32; 2]>, Vec<u32>);

fn grid(nu: u32, nv: u32, point: impl Fn(f32, f32) -> [f32; 3]) -> Grid {
    let (mut positions, mut uvs) = (Vec::new(), Vec::new());
    for j in 0..=nv {
        for i in 0..=nu {
            let (u, v) = (i as f32 / nu as f32, j as f32 / nv as f32);
            positions.push(point(u, v));
            uvs.push([u, v]);
        }
    }
    let row = nu + 1;
    let mut indices = Vec::new();
    for j in 0..nv {
        for i in 0..nu {
            let a = j * row + i;
            indices.extend([a, a + row, a + 1, a + 1, a + row, a + row + 1]);
        }
    }
    (positions, uvs, indices)
}

/// A half cylinder as a GLB with positions and triangles only: no texture coordinates at all.
fn uvless_glb(path: &std::path::Path) {
    use isodecal::export::glb_binary::{BinBuilder, container, floats};
    let (positions, _, indices) = grid(48, 24, |u, v| {
        let a = std::f32::consts::PI * u;
        [-a.cos(), 2.0 * v - 1.0, a.sin()]
    });
    let mut bin = BinBuilder::default();
    let pv = bin.push(&floats(&positions), Some(34962));
    let idx: Vec<u8> = indices.iter().flat_map(|i| i.to_le_bytes()).collect();
    let iv = bin.push(&idx, Some(34963));
    let doc = serde_json::json!({
        "asset": { "version": "2.0" },
        "scene": 0,
        "scenes": [{ "nodes": [0] }],
        "nodes": [{ "mesh": 0 }],
        "meshes": [{ "primitives": [{ "attributes": { "POSITION": 0 }, "indices": 1, "material": 0 }] }],
        "materials": [{ "name": "plaster", "pbrMetallicRoughness": { "baseColorFactor": [0.8, 0.8, 0.8, 1.0] } }],
        "accessors": [
            { "bufferView": pv, "componentType": 5126, "count": positions.len(), "type": "VEC3",
              "min": [-1.0, -1.0, 0.0], "max": [1.0, 1.0, 1.0] },
            { "bufferView": iv, "componentType": 5125, "count": indices.len(), "type": "SCALAR" }
        ],
        "bufferViews": bin.views,
        "buffers": [{ "byteLength": bin.bytes.len() }]
    });
    std::fs::write(path, container(&doc, &bin.bytes)).expect("write");
}

#[test]
fn a_model_without_texture_coordinates_takes_a_decal_through_a_unique_layout() {
    let dir = tempfile::tempdir().expect("temp dir");
    let model = dir.path().join("uvless.glb");
    uvless_glb(&model);
    let image_path = common::repo().join("assets/decal-grid.png");
    let run = |extra: &[&str]| {
        let out = dir.path().join(format!("out{}", extra.len()));
        let o = std::process::Command::new(env!("CARGO_BIN_EXE_isodecal"))
            .args(["export", "--model", &model.to_string_lossy(), "--decal"])
            .arg(&image_path)
            .args(["--center", "0,0,3", "--view", "0,0,-1", "--up", "0,1,0"])
            .args([
                "--size",
                "1.2,1.2",
                "--resolution",
                "512",
                "--network",
                "16x16",
            ])
            .arg("--out")
            .arg(&out)
            .args(extra)
            .output()
            .expect("runs");
        (o, out)
    };
    // On its own layout (none) the decal has nowhere to go: a clear message naming the fix.
    let (o, _) = run(&[]);
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{stderr}");
    assert!(
        stderr.contains("texture coordinates") && stderr.contains("--unique-layout"),
        "{stderr}"
    );
    // With a unique layout it lands, and model.glb carries the new coordinates.
    let (o, out) = run(&["--unique-layout", "auto", "--glb"]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let glb = out.join("model.glb");
    let (doc, _, _) = gltf::import(&glb).expect("gltf re-import");
    let prim = doc
        .meshes()
        .next()
        .and_then(|m| m.primitives().next())
        .expect("primitive");
    assert!(prim.get(&gltf::Semantic::TexCoords(0)).is_some());
    let scene = gltf_scene::scene(&glb).expect("reads back");
    let frame = common::frame(
        [0.0, 0.0, 3.0],
        [0.0, 0.0, -1.0],
        [0.0, 1.0, 0.0],
        [1.2, 1.2],
    );
    let decal = image::open(&image_path).expect("decal").to_rgba8();
    let p = common::placement(&scene, &frame, &decal, 60.0);
    println!(
        "uv-less half cylinder: {} cell centres, {} wrong",
        p.checked, p.wrong
    );
    assert!(p.checked >= 40);
    assert_eq!(p.wrong, 0, "worst {:.3}", p.worst);
}

/// One textured square mesh drawn by two nodes side by side: both instances share its texels.
fn instanced_glb(path: &std::path::Path) {
    use isodecal::export::glb_binary::{BinBuilder, container, floats};
    let (positions, uvs, indices) = grid(16, 16, |u, v| [u - 0.5, 0.5 - v, 0.0]);
    let grey = image::RgbaImage::from_pixel(64, 64, image::Rgba([200, 200, 200, 255]));
    let mut png = std::io::Cursor::new(Vec::new());
    grey.write_to(&mut png, image::ImageFormat::Png)
        .expect("png");
    let mut bin = BinBuilder::default();
    let pv = bin.push(&floats(&positions), Some(34962));
    let tv = bin.push(&floats(&uvs), Some(34962));
    let idx: Vec<u8> = indices.iter().flat_map(|i| i.to_le_bytes()).collect();
    let iv = bin.push(&idx, Some(34963));
    let img = bin.push(png.get_ref(), None);
    let doc = serde_json::json!({
        "asset": { "version": "2.0" },
        "scene": 0,
        "scenes": [{ "nodes": [0, 1] }],
        "nodes": [
            { "name": "left", "mesh": 0, "translation": [-0.75, 0.0, 0.0] },
            { "name": "right", "mesh": 0, "translation": [0.75, 0.0, 0.0] }
        ],
        "meshes": [{ "name": "tile", "primitives": [{ "attributes": { "POSITION": 0, "TEXCOORD_0": 1 }, "indices": 2, "material": 0 }] }],
        "materials": [{ "name": "tile", "pbrMetallicRoughness": { "baseColorTexture": { "index": 0 } } }],
        "textures": [{ "source": 0 }],
        "images": [{ "bufferView": img, "mimeType": "image/png" }],
        "accessors": [
            { "bufferView": pv, "componentType": 5126, "count": positions.len(), "type": "VEC3",
              "min": [-0.5, -0.5, 0.0], "max": [0.5, 0.5, 0.0] },
            { "bufferView": tv, "componentType": 5126, "count": uvs.len(), "type": "VEC2" },
            { "bufferView": iv, "componentType": 5125, "count": indices.len(), "type": "SCALAR" }
        ],
        "bufferViews": bin.views,
        "buffers": [{ "byteLength": bin.bytes.len() }]
    });
    std::fs::write(path, container(&doc, &bin.bytes)).expect("write");
}

#[test]
fn instances_of_one_mesh_get_layouts_of_their_own_in_model_glb() {
    let dir = tempfile::tempdir().expect("temp dir");
    let model = dir.path().join("tiles.glb");
    instanced_glb(&model);
    let image_path = common::repo().join("assets/decal-grid.png");
    let mut left = decal(
        "left",
        [-0.75, 0.0, 1.0],
        [0.0, 0.0, -1.0],
        0.8,
        &image_path.display().to_string(),
    );
    left.network = isodecal::engine::network::NetworkSpec::Uniform { n_r: 4, n_s: 4 };
    let mut project = project_on(&model, vec![left.clone()]);
    project.resolution = 512;
    let path = dir.path().join("tiles.ron");
    let names = common::shared_materials(&project, &path);
    assert_eq!(
        names,
        vec!["tile".to_string()],
        "the instances share the texels"
    );
    project.unique_layout = names;
    let options = ExportOptions {
        glb: true,
        ..Default::default()
    };
    let export = export_project(&project, &path, &options).expect("export");
    assert!(export.report.decals[0].materials[0].shared_texels_fraction <= 0.01);
    let glb = &export
        .files
        .iter()
        .find(|(n, _)| n == "model.glb")
        .expect("glb")
        .1;
    let glb_path = dir.path().join("tiles-decal.glb");
    std::fs::write(&glb_path, glb).expect("write");
    let (doc, _, _) = gltf::import(&glb_path).expect("gltf re-import");
    let meshes: Vec<usize> = doc
        .nodes()
        .filter_map(|n| n.mesh().map(|m| m.index()))
        .collect();
    assert_eq!(meshes.len(), 2);
    assert_ne!(
        meshes[0], meshes[1],
        "the second node draws a copy of the mesh"
    );
    let scene = gltf_scene::scene(&glb_path).expect("reads back");
    let decal_image = image::open(&image_path).expect("decal").to_rgba8();
    let frame = common::frame(left.center, left.view, left.up, left.size);
    let on = common::placement(&scene, &frame, &decal_image, 60.0);
    let other = common::frame([0.75, 0.0, 1.0], left.view, left.up, left.size);
    let off = common::placement(&scene, &other, &decal_image, 60.0);
    println!(
        "instances: left {} of {} cell centres right, right instance {} of {} plain",
        on.checked - on.wrong,
        on.checked,
        off.wrong,
        off.checked
    );
    assert!(on.checked == 64 && on.wrong == 0, "worst {:.3}", on.worst);
    assert!(
        off.checked == 64 && off.wrong == 64,
        "the right instance stays undecorated"
    );
}
