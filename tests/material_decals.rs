//! Material decals against the SPEC's definitions, read back from what an export writes:
//! `model.glb`'s normal texture decoded with its own TANGENT and NORMAL attributes (glTF 2.0:
//! B = (N × T)·w) gives, where the decal covers the surface, the world normal
//! normalize(dz·N + dx·R_p + dy·U_p) of the decal's normal map at the texel's exact frame
//! coordinates, and the model's own normal elsewhere; ORM and emission composite linearly.

mod common;

use std::path::{Path, PathBuf};
use std::process::Command;

use glam::{DVec2, DVec3};
use isodecal::assets_gen::glb_writer::{MaterialData, MeshData, glb};
use isodecal::assets_gen::pictures::png_bytes;

const TEXTURE: u32 = 256;

/// A surface `point(u, v)` over (u, v) in [0, 1]² as an `n`×`n` grid (v downward in the image),
/// normals from the surface, tangents `tangent(u, v)` when given, a grey 256² texture.
fn model(
    path: &Path,
    n: u32,
    point: impl Fn(f64, f64) -> DVec3,
    tangent: Option<&dyn Fn(f64, f64) -> [f32; 4]>,
) {
    let grey = image::RgbaImage::from_pixel(TEXTURE, TEXTURE, image::Rgba([180, 180, 180, 255]));
    let material = MaterialData {
        name: "surface".into(),
        png: png_bytes(&grey).expect("png"),
        ..Default::default()
    };
    model_with(path, n, point, tangent, material);
}

/// As [`model`], with its material given.
fn model_with(
    path: &Path,
    n: u32,
    point: impl Fn(f64, f64) -> DVec3,
    tangent: Option<&dyn Fn(f64, f64) -> [f32; 4]>,
    material: MaterialData,
) {
    let (mut positions, mut normals, mut uvs, mut tangents, mut indices) =
        (vec![], vec![], vec![], vec![], vec![]);
    let e = 1e-5;
    for j in 0..=n {
        for i in 0..=n {
            let (u, v) = (f64::from(i) / f64::from(n), f64::from(j) / f64::from(n));
            let p = point(u, v);
            let du = point(u + e, v) - point(u - e, v);
            let dv = point(u, v + e) - point(u, v - e);
            // v runs downward: the outward normal is dv × du.
            let normal = dv.cross(du).normalize();
            positions.push(p.as_vec3().to_array());
            normals.push(normal.as_vec3().to_array());
            uvs.push([u as f32, v as f32]);
            if let Some(t) = tangent {
                tangents.push(t(u, v));
            }
        }
    }
    let row = n + 1;
    for j in 0..n {
        for i in 0..n {
            let a = j * row + i;
            indices.extend_from_slice(&[a, a + row, a + 1, a + 1, a + row, a + row + 1]);
        }
    }
    let mesh = MeshData {
        name: "surface".into(),
        positions,
        normals,
        uvs,
        tangents,
        indices,
        material: 0,
    };
    std::fs::write(path, glb(&[mesh], &[material])).expect("write model");
}

/// A smooth relief: the normal map of h = 0.04·sin(2πx)·cos(2π·1.5y) over the decal (green up).
fn relief_map(size: u32, green_down: bool) -> image::RgbaImage {
    image::RgbaImage::from_fn(size, size, |i, j| {
        let d = decal_normal_at(
            (f64::from(i) + 0.5) / f64::from(size),
            (f64::from(j) + 0.5) / f64::from(size),
        );
        let q = |v: f64| ((v + 1.0) * 0.5 * 255.0).round() as u8;
        let g = if green_down { q(-d.y) } else { q(d.y) };
        image::Rgba([q(d.x), g, q(d.z), 255])
    })
}

/// The relief's normal at frame point (r, s): x toward growing r, y toward the top (−s).
fn decal_normal_at(r: f64, s: f64) -> DVec3 {
    let tau = std::f64::consts::TAU;
    let dhdr = 0.8 * tau * (tau * r).cos() * (1.5 * tau * s).cos() * 0.3;
    let dhds = -0.8 * 1.5 * tau * (tau * r).sin() * (1.5 * tau * s).sin() * 0.3;
    DVec3::new(-dhdr, dhds, 1.0).normalize()
}

/// The decal's frame: centre, right R, up U, width and height.
struct Frame {
    center: DVec3,
    right: DVec3,
    up: DVec3,
    size: DVec2,
}

impl Frame {
    fn coords(&self, p: DVec3) -> DVec2 {
        let d = p - self.center;
        DVec2::new(
            d.dot(self.right) / self.size.x + 0.5,
            0.5 - d.dot(self.up) / self.size.y,
        )
    }
}

fn isodecal(args: &[&str]) {
    let out = Command::new(env!("CARGO_BIN_EXE_isodecal"))
        .args(args)
        .output()
        .expect("run isodecal");
    assert!(
        out.status.success(),
        "isodecal {args:?} failed: {}",
        String::from_utf8_lossy(&out.stderr)
    );
}

fn export_one(model: &Path, normal: &Path, out: &Path, size: [f64; 2]) {
    let size = format!("{},{}", size[0], size[1]);
    isodecal(&[
        "export",
        "--model",
        &model.display().to_string(),
        "--decal-normal",
        &normal.display().to_string(),
        "--center",
        "0,0,3",
        "--view",
        "0,0,-1",
        "--up",
        "0,1,0",
        "--size",
        &size,
        "--resolution",
        "256",
        "--glb",
        "--out",
        &out.display().to_string(),
    ]);
}

/// What the glTF reader finds in an exported `model.glb`: one primitive's attributes and its
/// material's decoded normal texture.
struct Decoded {
    positions: Vec<DVec3>,
    normals: Vec<DVec3>,
    tangents: Vec<[f64; 4]>,
    uvs: Vec<DVec2>,
    triangles: Vec<[usize; 3]>,
    normal_texture: image::RgbaImage,
}

fn decode(glb_path: &Path) -> Decoded {
    let (doc, buffers, images) = gltf::import(glb_path).expect("model.glb re-imports");
    let prim = doc
        .meshes()
        .next()
        .and_then(|m| m.primitives().next())
        .expect("a primitive");
    let reader = prim.reader(|b| Some(&buffers[b.index()].0[..]));
    let v3 = |p: [f32; 3]| DVec3::new(p[0].into(), p[1].into(), p[2].into());
    let positions = reader
        .read_positions()
        .expect("positions")
        .map(v3)
        .collect();
    let normals = reader.read_normals().expect("normals").map(v3).collect();
    let tangents = reader
        .read_tangents()
        .expect("model.glb carries TANGENT")
        .map(|t| t.map(f64::from))
        .collect();
    let uvs = reader
        .read_tex_coords(0)
        .expect("uvs")
        .into_f32()
        .map(|t| DVec2::new(t[0].into(), t[1].into()))
        .collect();
    let idx: Vec<usize> = reader
        .read_indices()
        .expect("indices")
        .into_u32()
        .map(|i| i as usize)
        .collect();
    let triangles = idx.chunks(3).map(|c| [c[0], c[1], c[2]]).collect();
    let normal = prim
        .material()
        .normal_texture()
        .expect("the material has a normal texture");
    assert_eq!(normal.scale(), 1.0);
    let data = &images[normal.texture().source().index()];
    assert_eq!(data.format, gltf::image::Format::R8G8B8A8, "8-bit RGBA");
    let normal_texture =
        image::RgbaImage::from_raw(data.width, data.height, data.pixels.clone()).expect("rgba");
    Decoded {
        positions,
        normals,
        tangents,
        uvs,
        triangles,
        normal_texture,
    }
}

/// Per texel whose centre lies on the surface: its world point, the glTF-decoded world normal
/// and the interpolated vertex normal.
fn decoded_normals(d: &Decoded) -> Vec<(DVec3, DVec3, DVec3)> {
    let (w, h) = d.normal_texture.dimensions();
    let mut out = Vec::new();
    for t in &d.triangles {
        let uv = t.map(|k| d.uvs[k] * DVec2::new(f64::from(w), f64::from(h)));
        let lo = uv[0].min(uv[1]).min(uv[2]);
        let hi = uv[0].max(uv[1]).max(uv[2]);
        for j in (lo.y - 0.5).ceil().max(0.0) as u32..=((hi.y - 0.5).floor() as u32).min(h - 1) {
            for i in (lo.x - 0.5).ceil().max(0.0) as u32..=((hi.x - 0.5).floor() as u32).min(w - 1)
            {
                let p = DVec2::new(f64::from(i) + 0.5, f64::from(j) + 0.5);
                let (e1, e2, q) = (uv[1] - uv[0], uv[2] - uv[0], p - uv[0]);
                let det = e1.perp_dot(e2);
                let b = q.perp_dot(e2) / det;
                let c = e1.perp_dot(q) / det;
                let a = 1.0 - b - c;
                if a < -1e-9 || b < -1e-9 || c < -1e-9 {
                    continue;
                }
                let wts = [a, b, c];
                let mix = |f: &dyn Fn(usize) -> DVec3| -> DVec3 {
                    (0..3).map(|k| f(t[k]) * wts[k]).sum()
                };
                let point = mix(&|v| d.positions[v]);
                let n = mix(&|v| d.normals[v]).normalize();
                let tan =
                    mix(&|v| DVec3::new(d.tangents[v][0], d.tangents[v][1], d.tangents[v][2]))
                        .normalize();
                let b = n.cross(tan) * d.tangents[t[0]][3];
                let px = d.normal_texture.get_pixel(i, j).0;
                let tv = DVec3::new(
                    2.0 * f64::from(px[0]) / 255.0 - 1.0,
                    2.0 * f64::from(px[1]) / 255.0 - 1.0,
                    2.0 * f64::from(px[2]) / 255.0 - 1.0,
                );
                let world = (tv.x * tan + tv.y * b + tv.z * n).normalize();
                out.push((point, world, n));
            }
        }
    }
    out
}

/// The SPEC's world normal of the decal at a surface point of shading normal `n`.
fn spec_normal(f: &Frame, rs: DVec2, n: DVec3) -> DVec3 {
    let d = decal_normal_at(rs.x, rs.y);
    let rp = f.right - f.right.dot(n) * n;
    let up = f.up - f.up.dot(n) * n;
    (d.z * n + d.x * rp + d.y * up).normalize()
}

/// Degrees between the decoded normals and the SPEC's inside the frame (away from its edge,
/// where coverage blends), p99 and max; and the largest angle to the vertex normal outside.
fn angles(d: &Decoded, f: &Frame) -> (f64, f64, f64, usize) {
    let mut inside = Vec::new();
    let mut outside: f64 = 0.0;
    for (p, world, n) in decoded_normals(d) {
        let rs = f.coords(p);
        let margin = 0.03;
        if rs.min_element() > margin && rs.max_element() < 1.0 - margin {
            inside.push(world.angle_between(spec_normal(f, rs, n)).to_degrees());
        } else if rs.min_element() < -margin || rs.max_element() > 1.0 + margin {
            outside = outside.max(world.angle_between(n).to_degrees());
        }
    }
    inside.sort_by(f64::total_cmp);
    let p99 = inside[(inside.len() as f64 * 0.99) as usize];
    let max = *inside.last().expect("texels inside");
    (p99, max, outside, inside.len())
}

fn scratch(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("isodecal-material-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).expect("scratch dir");
    dir
}

fn relief_png(dir: &Path, green_down: bool) -> PathBuf {
    let path = dir.join(if green_down {
        "relief-dx.png"
    } else {
        "relief.png"
    });
    relief_map(256, green_down)
        .save(&path)
        .expect("save relief");
    path
}

fn check(
    name: &str,
    point: impl Fn(f64, f64) -> DVec3,
    tangent: Option<&dyn Fn(f64, f64) -> [f32; 4]>,
    size: [f64; 2],
) {
    let dir = scratch(name);
    let glb_path = dir.join("model.glb");
    model(&glb_path, 24, point, tangent);
    let normal = relief_png(&dir, false);
    let out = dir.join("out");
    export_one(&glb_path, &normal, &out, size);
    let decoded = decode(&out.join("model.glb"));
    let frame = Frame {
        center: DVec3::new(0.0, 0.0, 3.0),
        right: DVec3::X,
        up: DVec3::Y,
        size: DVec2::from_array(size),
    };
    let (p99, max, outside, n) = angles(&decoded, &frame);
    eprintln!("{name}: {n} texels inside, p99 {p99:.2}°, max {max:.2}°, outside max {outside:.2}°");
    assert!(n > 5_000, "{name}: only {n} texels inside the frame");
    assert!(p99 < 2.0, "{name}: p99 {p99:.2}° from the SPEC's normal");
    assert!(
        outside < 1.0,
        "{name}: {outside:.2}° from the model's normal outside the decal"
    );
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn plane_with_rotated_tangents_decodes_to_the_spec_normal() {
    // Tangents 35° off the decal's right; bitangent flipped (w = −1) for good measure.
    let (c, s) = (35f32.to_radians().cos(), 35f32.to_radians().sin());
    let tangent = move |_: f64, _: f64| [c, s, 0.0, -1.0];
    check(
        "rotated",
        |u, v| DVec3::new(2.0 * u - 1.0, 1.0 - 2.0 * v, 0.0),
        Some(&tangent),
        [1.4, 1.4],
    );
}

#[test]
fn tilted_plane_takes_the_relief_projected_along_v() {
    let tilt = 40f64.to_radians();
    check(
        "tilted",
        move |u, v| {
            let y = 1.0 - 2.0 * v;
            DVec3::new(2.0 * u - 1.0, y * tilt.cos(), y * tilt.sin())
        },
        None,
        [1.4, 1.0],
    );
}

#[test]
fn cylinder_without_tangents_gets_mikktspace_ones_in_model_glb() {
    check(
        "cylinder",
        |u, v| {
            let a = std::f64::consts::PI * (u - 0.5) * 0.9;
            DVec3::new(a.sin(), 1.0 - 2.0 * v, a.cos())
        },
        None,
        [1.2, 1.4],
    );
}

#[test]
fn green_down_maps_bake_like_their_green_up_twins() {
    let dir = scratch("green");
    let glb_path = dir.join("model.glb");
    model(
        &glb_path,
        16,
        |u, v| DVec3::new(2.0 * u - 1.0, 1.0 - 2.0 * v, 0.0),
        None,
    );
    let up = relief_png(&dir, false);
    let down = relief_png(&dir, true);
    let project = |normal: &Path, green: &str| {
        format!(
            r#"(version: 3, model: "model.glb", resolution: 256, decals: [(name: "relief",
            normal: "{}", normal_green: {green}, center: (0, 0, 3), view: (0, 0, -1),
            up: (0, 1, 0), size: (1.4, 1.4))])"#,
            normal.display()
        )
    };
    let mut textures = Vec::new();
    for (name, text) in [
        ("up", project(&up, "up")),
        ("down", project(&down, "down")),
        ("wrong", project(&down, "up")),
    ] {
        let p = dir.join(format!("{name}.ron"));
        std::fs::write(&p, text).expect("project");
        let out = dir.join(name);
        isodecal(&[
            "export",
            &p.display().to_string(),
            "--out",
            &out.display().to_string(),
        ]);
        textures.push(
            image::open(out.join("surface.normal.png"))
                .expect("normal texture")
                .to_rgba8(),
        );
    }
    let differ = |a: &image::RgbaImage, b: &image::RgbaImage| {
        a.pixels()
            .zip(b.pixels())
            .map(|(p, q)| (0..3).map(|k| p[k].abs_diff(q[k])).max().unwrap_or(0))
            .max()
            .unwrap_or(0)
    };
    // 8-bit rounding of the flipped map: one code value at most.
    assert!(
        differ(&textures[0], &textures[1]) <= 2,
        "green down differs from green up"
    );
    assert!(
        differ(&textures[0], &textures[2]) > 20,
        "reading a DirectX map as green up must show"
    );
    let _ = std::fs::remove_dir_all(&dir);
}

fn solid_png(dir: &Path, name: &str, w: u32, h: u32, rgba: [u8; 4]) -> PathBuf {
    let path = dir.join(name);
    image::RgbaImage::from_pixel(w, h, image::Rgba(rgba))
        .save(&path)
        .expect("save image");
    path
}

/// A plane decal with a flat ORM image and a flat emissive image at `opacity`: the texels it
/// covers (its frame's middle, the model's texel centres exactly) read back per channel.
fn orm_and_emission(
    dir: &Path,
    opacity: f64,
) -> (image::RgbaImage, image::RgbaImage, image::RgbaImage) {
    let glb_path = dir.join("model.glb");
    if !glb_path.exists() {
        model(
            &glb_path,
            8,
            |u, v| DVec3::new(2.0 * u - 1.0, 1.0 - 2.0 * v, 0.0),
            None,
        );
    }
    let orm = solid_png(dir, "orm.png", 32, 32, [51, 179, 230, 255]);
    let glow = solid_png(dir, "glow.png", 32, 32, [200, 100, 50, 255]);
    let text = format!(
        r#"(version: 3, model: "model.glb", resolution: 256, decals: [(name: "d",
        orm: "{}", emissive: "{}", opacity: {opacity}, center: (0, 0, 3), view: (0, 0, -1),
        up: (0, 1, 0), size: (1, 1))])"#,
        orm.display(),
        glow.display()
    );
    let p = dir.join(format!("p{opacity}.ron"));
    std::fs::write(&p, text).expect("project");
    let out = dir.join(format!("out{opacity}"));
    isodecal(&[
        "export",
        &p.display().to_string(),
        "--out",
        &out.display().to_string(),
        "--glb",
    ]);
    let read = |name: &str| image::open(out.join(name)).expect(name).to_rgba8();
    assert!(
        !out.join("surface.png").exists(),
        "no colour: no base colour texture"
    );
    let (doc, _, _) = gltf::import(out.join("model.glb")).expect("model.glb re-imports");
    let m = doc.materials().next().expect("material");
    let pbr = m.pbr_metallic_roughness();
    assert!(pbr.metallic_roughness_texture().is_some() && m.occlusion_texture().is_some());
    assert!(m.emissive_texture().is_some());
    assert_eq!(
        (pbr.metallic_factor(), pbr.roughness_factor()),
        (1.0, 1.0),
        "factors folded"
    );
    assert_eq!(m.emissive_factor(), [1.0; 3]);
    (
        read("surface.occlusion.png"),
        read("surface.metallic_roughness.png"),
        read("surface.emissive.png"),
    )
}

fn srgb_to_linear(c: f64) -> f64 {
    if c <= 0.04045 {
        c / 12.92
    } else {
        ((c + 0.055) / 1.055).powf(2.4)
    }
}

#[test]
fn orm_and_emission_take_the_decal_where_opaque_and_blend_linearly_at_half() {
    let dir = scratch("orm");
    // The frame's middle on the plane (u, v in [0.25, 0.75]); the model: occlusion 1,
    // roughness 0.6, metallic 0, no emission.
    let middle = |img: &image::RgbaImage| *img.get_pixel(TEXTURE / 2, TEXTURE / 2);
    let (occ, mr, glow) = orm_and_emission(&dir, 1.0);
    assert_eq!(middle(&occ)[0], 51, "occlusion where opaque");
    assert_eq!(
        (middle(&mr)[1], middle(&mr)[2]),
        (179, 230),
        "roughness, metallic"
    );
    assert_eq!(
        &middle(&glow).0[..3],
        &[200, 100, 50],
        "emission where opaque"
    );
    // Far outside the frame the model's own values.
    let corner = |img: &image::RgbaImage| *img.get_pixel(4, 4);
    assert_eq!(
        (corner(&occ)[0], corner(&mr)[1], corner(&mr)[2]),
        (255, 153, 0)
    );
    assert_eq!(&corner(&glow).0[..3], &[0, 0, 0]);

    let (occ, mr, glow) = orm_and_emission(&dir, 0.5);
    let half = |a: f64, b: f64| ((a + b) / 2.0).round() as i32;
    let near = |got: u8, want: i32| (i32::from(got) - want).abs() <= 1;
    assert!(
        near(middle(&occ)[0], half(255.0, 51.0)),
        "occlusion at 50%: {}",
        middle(&occ)[0]
    );
    assert!(near(middle(&mr)[1], half(153.0, 179.0)), "roughness at 50%");
    assert!(near(middle(&mr)[2], half(0.0, 230.0)), "metallic at 50%");
    // Emission blends in linear light: half of the colour's linear value, encoded sRGB.
    for (k, c) in [200.0, 100.0, 50.0].into_iter().enumerate() {
        let lin = srgb_to_linear(c / 255.0) * 0.5;
        let enc = if lin <= 0.0031308 {
            lin * 12.92
        } else {
            1.055 * lin.powf(1.0 / 2.4) - 0.055
        };
        let want = (enc * 255.0).round() as i32;
        assert!(
            near(middle(&glow)[k], want),
            "emission channel {k}: {} against {want}",
            middle(&glow)[k]
        );
    }
    let _ = std::fs::remove_dir_all(&dir);
}

fn exit_of(args: &[&str]) -> (i32, String) {
    let out = Command::new(env!("CARGO_BIN_EXE_isodecal"))
        .args(args)
        .output()
        .expect("run isodecal");
    (
        out.status.code().unwrap_or(-1),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

#[test]
fn bad_channel_images_exit_2_naming_the_field() {
    let dir = scratch("bad");
    let glb_path = dir.join("model.glb");
    model(
        &glb_path,
        4,
        |u, v| DVec3::new(2.0 * u - 1.0, 1.0 - 2.0 * v, 0.0),
        None,
    );
    let grey_path = dir.join("grey.png");
    image::GrayImage::from_pixel(16, 16, image::Luma([128]))
        .save(&grey_path)
        .expect("grey");
    let normal = relief_png(&dir, false);
    let wide = solid_png(&dir, "wide.png", 64, 32, [255; 4]);
    let m = glb_path.display().to_string();
    let base = [
        "export", "--model", &m, "--center", "0,0,3", "--view", "0,0,-1", "--up", "0,1,0",
        "--size", "1,1",
    ];
    for (flags, field) in [
        (
            vec![
                "--decal-normal".to_string(),
                grey_path.display().to_string(),
            ],
            "decals[0].normal",
        ),
        (
            vec![
                "--decal-normal".to_string(),
                normal.display().to_string(),
                "--decal-mask".to_string(),
                wide.display().to_string(),
            ],
            "decals[0].mask",
        ),
        (
            vec![
                "--decal-orm".to_string(),
                dir.join("missing.png").display().to_string(),
            ],
            "decals[0].orm",
        ),
    ] {
        let out = dir.join("out");
        let mut args: Vec<&str> = base.to_vec();
        args.extend(flags.iter().map(String::as_str));
        let o = out.display().to_string();
        args.extend(["--out", &o]);
        let (code, stderr) = exit_of(&args);
        assert_eq!(code, 2, "{flags:?}: {stderr}");
        assert!(
            stderr.contains(field) && stderr.lines().count() == 1,
            "{flags:?}: {stderr}"
        );
        assert!(!out.exists(), "nothing written for {flags:?}");
    }
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn the_relief_project_exports_a_model_glb_with_every_channel_and_tangents() {
    let dir = scratch("relief");
    let project = common::repo().join("projects/relief.ron");
    isodecal(&[
        "export",
        &project.display().to_string(),
        "--out",
        &dir.display().to_string(),
        "--glb",
    ]);
    for name in [
        "porcelain.png",
        "porcelain.normal.png",
        "porcelain.metallic_roughness.png",
        "porcelain.occlusion.png",
        "porcelain.emissive.png",
    ] {
        assert!(dir.join(name).exists(), "{name} written");
    }
    let (doc, buffers, _) = gltf::import(dir.join("model.glb")).expect("model.glb re-imports");
    let m = doc.materials().next().expect("material");
    assert!(m.normal_texture().is_some() && m.occlusion_texture().is_some());
    assert!(m.emissive_texture().is_some());
    assert!(
        m.pbr_metallic_roughness()
            .metallic_roughness_texture()
            .is_some()
    );
    // The sign glows at strength 4: more than a texture holds.
    assert_eq!(m.emissive_strength(), Some(4.0));
    for mesh in doc.meshes() {
        for prim in mesh.primitives() {
            let reader = prim.reader(|b| Some(&buffers[b.index()].0[..]));
            let n = reader.read_positions().expect("positions").count();
            let t: Vec<[f32; 4]> = reader
                .read_tangents()
                .expect("TANGENT on every primitive")
                .collect();
            assert_eq!(t.len(), n);
            assert!(t.iter().all(|t| (t[3].abs() - 1.0).abs() < 1e-6));
        }
    }
    let report: serde_json::Value =
        serde_json::from_slice(&std::fs::read(dir.join("report.json")).expect("report"))
            .expect("json");
    let channels = &report["decals"][0]["materials"][0]["channels"];
    assert_eq!(
        channels,
        &serde_json::json!(["normal", "occlusion", "roughness", "metallic"])
    );
    let _ = std::fs::remove_dir_all(&dir);
}

/// The can of `../shared/models` has its own normal map (and no tangents): the decal's relief
/// sits on the can's, N being the can's normal-mapped normal (decoded with the tangents
/// `model.glb` carries); outside the decal the baked texture still decodes to the can's own.
#[test]
fn a_relief_decal_sits_on_the_models_own_normal_map() {
    let Some(can) = common::shared_model("can.glb") else {
        return;
    };
    let dir = scratch("can");
    let normal = relief_png(&dir, false);
    let out = dir.join("out");
    isodecal(&[
        "export",
        "--model",
        &can.display().to_string(),
        "--decal-normal",
        &normal.display().to_string(),
        "--center",
        "0,0.005,0.1",
        "--view",
        "0,0,-1",
        "--up",
        "0,1,0",
        "--size",
        "0.04,0.06",
        "--glb",
        "--out",
        &out.display().to_string(),
    ]);
    let baked = decode(&out.join("model.glb"));
    // The can's own normal texture, texel for texel (same size), read with the same tangents.
    let (doc, _, images) = gltf::import(&can).expect("can");
    let source = doc
        .materials()
        .next()
        .and_then(|m| m.normal_texture())
        .map(|n| &images[n.texture().source().index()])
        .expect("the can has a normal map");
    assert_eq!(
        (source.width, source.height),
        baked.normal_texture.dimensions()
    );
    let rgb = |i: usize| source.pixels[3 * i..3 * i + 3].to_vec();
    let mut own = baked.normal_texture.clone();
    for (i, p) in own.pixels_mut().enumerate() {
        let c = rgb(i);
        *p = image::Rgba([c[0], c[1], c[2], 255]);
    }
    let own_decoded = decoded_normals(&Decoded {
        normal_texture: own,
        positions: baked.positions.clone(),
        normals: baked.normals.clone(),
        tangents: baked.tangents.clone(),
        uvs: baked.uvs.clone(),
        triangles: baked.triangles.clone(),
    });
    let frame = Frame {
        center: DVec3::new(0.0, 0.005, 0.1),
        right: DVec3::X,
        up: DVec3::Y,
        size: DVec2::new(0.04, 0.06),
    };
    let mut inside = Vec::new();
    let mut outside: Vec<f64> = Vec::new();
    for ((p, world, _), (_, n_own, _)) in decoded_normals(&baked).into_iter().zip(own_decoded) {
        let rs = frame.coords(p);
        // Only the front: the back of the can is hidden along V.
        if p.z < 0.0 {
            continue;
        }
        if rs.min_element() > 0.03 && rs.max_element() < 0.97 {
            inside.push(
                world
                    .angle_between(spec_normal(&frame, rs, n_own))
                    .to_degrees(),
            );
        } else if rs.min_element() < -0.03 || rs.max_element() > 1.03 {
            outside.push(world.angle_between(n_own).to_degrees());
        }
    }
    for v in [&mut inside, &mut outside] {
        v.sort_by(f64::total_cmp);
    }
    let p99 = |v: &[f64]| v[(v.len() as f64 * 0.99) as usize];
    eprintln!(
        "can: {} texels inside, p99 {:.2}°; {} outside, p99 {:.2}°",
        inside.len(),
        p99(&inside),
        outside.len(),
        p99(&outside)
    );
    assert!(inside.len() > 5_000, "{} texels inside", inside.len());
    assert!(p99(&inside) < 2.0, "p99 {:.2}° inside", p99(&inside));
    assert!(p99(&outside) < 1.0, "p99 {:.2}° outside", p99(&outside));
    let _ = std::fs::remove_dir_all(&dir);
}

/// Channel textures of other sizes than the base colour (a 128² normal map, a 512²
/// metallic-roughness, the 256² base colour) are written at their own sizes; the relief sits on
/// the plane's own (tilted) normal map, and untouched texels keep the source's values.
#[test]
fn channel_textures_keep_their_own_sizes() {
    let dir = scratch("sizes");
    let glb_path = dir.join("model.glb");
    // The plane's own normal map tilts every normal toward +x.
    let tilt = DVec3::new(0.25, 0.0, 1.0).normalize();
    let q = |v: f64| ((v + 1.0) * 0.5 * 255.0).round() as u8;
    let own_normal = image::RgbaImage::from_pixel(
        128,
        128,
        image::Rgba([q(tilt.x), q(tilt.y), q(tilt.z), 255]),
    );
    let own_mr = image::RgbaImage::from_pixel(512, 512, image::Rgba([0, 100, 50, 255]));
    let grey = image::RgbaImage::from_pixel(TEXTURE, TEXTURE, image::Rgba([180, 180, 180, 255]));
    let material = MaterialData {
        name: "surface".into(),
        png: png_bytes(&grey).expect("png"),
        normal_png: Some(png_bytes(&own_normal).expect("png")),
        metallic_roughness_png: Some(png_bytes(&own_mr).expect("png")),
    };
    model_with(
        &glb_path,
        8,
        |u, v| DVec3::new(2.0 * u - 1.0, 1.0 - 2.0 * v, 0.0),
        None,
        material,
    );
    let normal = relief_png(&dir, false);
    let orm = solid_png(&dir, "orm.png", 32, 32, [51, 179, 230, 255]);
    let out = dir.join("out");
    isodecal(&[
        "export",
        "--model",
        &glb_path.display().to_string(),
        "--decal-normal",
        &normal.display().to_string(),
        "--decal-orm",
        &orm.display().to_string(),
        "--center",
        "0,0,3",
        "--view",
        "0,0,-1",
        "--up",
        "0,1,0",
        "--size",
        "1.4,1.4",
        "--glb",
        "--out",
        &out.display().to_string(),
    ]);
    let size = |name: &str| image::image_dimensions(out.join(name)).expect(name);
    assert_eq!(size("surface.normal.png"), (128, 128));
    assert_eq!(size("surface.metallic_roughness.png"), (512, 512));
    assert_eq!(
        size("surface.occlusion.png"),
        (TEXTURE, TEXTURE),
        "no source: the base colour's size"
    );
    let mr = image::open(out.join("surface.metallic_roughness.png"))
        .expect("mr")
        .to_rgba8();
    // The source's values with its factors (roughness 0.6, metallic 0) folded in.
    assert_eq!(
        &mr.get_pixel(4, 4).0[1..3],
        &[60, 0],
        "untouched texels keep the source's"
    );
    assert_eq!(
        &mr.get_pixel(256, 256).0[1..3],
        &[179, 230],
        "the decal's where it is opaque"
    );
    let decoded = decode(&out.join("model.glb"));
    assert_eq!(decoded.normal_texture.dimensions(), (128, 128));
    let frame = Frame {
        center: DVec3::new(0.0, 0.0, 3.0),
        right: DVec3::X,
        up: DVec3::Y,
        size: DVec2::new(1.4, 1.4),
    };
    let mut inside = Vec::new();
    let mut outside: f64 = 0.0;
    for (p, world, n_g) in decoded_normals(&decoded) {
        // The plane's shading normal: its own map decoded in the (x, y, z) frame MikkTSpace gives.
        let n = (tilt.x * DVec3::X + tilt.y * DVec3::Y + tilt.z * n_g).normalize();
        let rs = frame.coords(p);
        if rs.min_element() > 0.05 && rs.max_element() < 0.95 {
            inside.push(world.angle_between(spec_normal(&frame, rs, n)).to_degrees());
        } else if rs.min_element() < -0.05 || rs.max_element() > 1.05 {
            outside = outside.max(world.angle_between(n).to_degrees());
        }
    }
    inside.sort_by(f64::total_cmp);
    let p99 = inside[(inside.len() as f64 * 0.99) as usize];
    eprintln!(
        "128² normal map: {} texels inside, p99 {p99:.2}°, outside max {outside:.2}°",
        inside.len()
    );
    assert!(
        inside.len() > 4_000 && p99 < 2.0,
        "p99 {p99:.2}° over {}",
        inside.len()
    );
    assert!(outside < 1.0, "outside {outside:.2}°");
    let _ = std::fs::remove_dir_all(&dir);
}

/// A mirrored plane (both halves on one UV half, as the duck has) with its own varying normal
/// map, given a unique layout: `model.glb`'s re-laid normal texture decodes, with the tangents
/// it carries, to the plane's own relief everywhere and to the decal's on top of it inside the
/// frame; nothing reads the old UVs.
#[test]
fn a_unique_layout_re_bakes_the_models_own_normal_map() {
    let dir = scratch("relaid");
    let glb_path = dir.join("model.glb");
    // Own relief: n = normalize(0.35·sin(2πu), 0, 1) in tangent space, over the shared UVs.
    let own_at =
        |u: f64| DVec3::new(0.35 * (std::f64::consts::TAU * u).sin(), 0.0, 1.0).normalize();
    let q = |v: f64| ((v + 1.0) * 0.5 * 255.0).round() as u8;
    let own_map = image::RgbaImage::from_fn(TEXTURE, TEXTURE, |i, _| {
        let n = own_at((f64::from(i) + 0.5) / f64::from(TEXTURE));
        image::Rgba([q(n.x), q(n.y), q(n.z), 255])
    });
    let grey = image::RgbaImage::from_pixel(TEXTURE, TEXTURE, image::Rgba([180, 180, 180, 255]));
    let material = MaterialData {
        name: "surface".into(),
        png: png_bytes(&grey).expect("png"),
        normal_png: Some(png_bytes(&own_map).expect("png")),
        ..Default::default()
    };
    // u_old = |x| over x in [-1, 1]: the left half mirrors the right one in texture space.
    mirrored_plane(&glb_path, material);
    let normal = relief_png(&dir, false);
    let out = dir.join("out");
    isodecal(&[
        "export",
        "--model",
        &glb_path.display().to_string(),
        "--decal-normal",
        &normal.display().to_string(),
        "--center",
        "0.5,0,3",
        "--view",
        "0,0,-1",
        "--up",
        "0,1,0",
        "--size",
        "0.8,1.2",
        "--unique-layout",
        "auto",
        "--glb",
        "--out",
        &out.display().to_string(),
    ]);
    let report = std::fs::read_to_string(out.join("report.json")).expect("report");
    assert!(
        report.contains("\"unique_layout\": [\n    {"),
        "a unique layout was made: {report}"
    );
    let decoded = decode(&out.join("model.glb"));
    let frame = Frame {
        center: DVec3::new(0.5, 0.0, 3.0),
        right: DVec3::X,
        up: DVec3::Y,
        size: DVec2::new(0.8, 1.2),
    };
    let (mut inside, mut outside) = (Vec::new(), Vec::new());
    for (p, world, n_g) in decoded_normals(&decoded) {
        // The own map's normal at the point's old UV, in the frame the file's tangents span
        // there (MikkTSpace: +x on the right half, −x mirrored on the left).
        let t = if p.x >= 0.0 { DVec3::X } else { -DVec3::X };
        let o = own_at(p.x.abs().min(1.0));
        let n = (o.x * t + o.y * n_g.cross(t) * if p.x >= 0.0 { 1.0 } else { -1.0 } + o.z * n_g)
            .normalize();
        let rs = frame.coords(p);
        if p.x.abs() < 0.05 {
            continue; // the mirror seam, where the tangent frame flips
        }
        if rs.min_element() > 0.05 && rs.max_element() < 0.95 {
            inside.push(world.angle_between(spec_normal(&frame, rs, n)).to_degrees());
        } else if rs.min_element() < -0.05 || rs.max_element() > 1.05 {
            outside.push(world.angle_between(n).to_degrees());
        }
    }
    for v in [&mut inside, &mut outside] {
        v.sort_by(f64::total_cmp);
    }
    let p99 = |v: &[f64]| v[(v.len() as f64 * 0.99) as usize];
    eprintln!(
        "relaid: {} texels inside, p99 {:.2}°; {} outside, p99 {:.2}°",
        inside.len(),
        p99(&inside),
        outside.len(),
        p99(&outside)
    );
    assert!(inside.len() > 2_000 && outside.len() > 2_000);
    assert!(p99(&inside) < 2.0, "inside p99 {:.2}°", p99(&inside));
    assert!(p99(&outside) < 2.0, "outside p99 {:.2}°", p99(&outside));
    let _ = std::fs::remove_dir_all(&dir);
}

/// A 2×2 plane facing +z whose left half mirrors its right half in texture space.
fn mirrored_plane(path: &Path, material: MaterialData) {
    let n = 16u32;
    let (mut positions, mut normals, mut uvs, mut indices) = (vec![], vec![], vec![], vec![]);
    for j in 0..=n {
        for i in 0..=n {
            let (x, y) = (
                2.0 * f64::from(i) / f64::from(n) - 1.0,
                1.0 - 2.0 * f64::from(j) / f64::from(n),
            );
            positions.push([x as f32, y as f32, 0.0]);
            normals.push([0.0, 0.0, 1.0]);
            uvs.push([x.abs() as f32, ((1.0 - y) / 2.0) as f32]);
        }
    }
    let row = n + 1;
    for j in 0..n {
        for i in 0..n {
            let a = j * row + i;
            indices.extend_from_slice(&[a, a + row, a + 1, a + 1, a + row, a + row + 1]);
        }
    }
    let mesh = MeshData {
        name: "surface".into(),
        positions,
        normals,
        uvs,
        tangents: Vec::new(),
        indices,
        material: 0,
    };
    std::fs::write(path, glb(&[mesh], &[material])).expect("write model");
}

#[test]
fn materials_named_a_and_a_dot_normal_both_take_a_normal_decal() {
    // Material `a`'s normal texture is `a.normal.png`: the material named `a.normal` writes
    // under `a_normal` instead of failing the export on a shared name.
    let dir = scratch("a-and-a-normal");
    let grey = image::RgbaImage::from_pixel(64, 64, image::Rgba([180, 180, 180, 255]));
    let half = |x0: f32, material: usize| MeshData {
        name: format!("half{material}"),
        positions: vec![
            [x0, -1.0, 0.0],
            [x0 + 1.0, -1.0, 0.0],
            [x0, 1.0, 0.0],
            [x0 + 1.0, 1.0, 0.0],
        ],
        normals: vec![[0.0, 0.0, 1.0]; 4],
        uvs: vec![[0.0, 1.0], [1.0, 1.0], [0.0, 0.0], [1.0, 0.0]],
        tangents: Vec::new(),
        indices: vec![0, 1, 2, 1, 3, 2],
        material,
    };
    let material = |name: &str| MaterialData {
        name: name.into(),
        png: png_bytes(&grey).expect("png"),
        ..Default::default()
    };
    let model = dir.join("two.glb");
    std::fs::write(
        &model,
        glb(
            &[half(-1.0, 0), half(0.0, 1)],
            &[material("a"), material("a.normal")],
        ),
    )
    .expect("write model");
    let out = dir.join("out");
    export_one(&model, &relief_png(&dir, false), &out, [1.8, 1.8]);
    for name in ["a.normal.png", "a_normal.normal.png", "model.glb"] {
        assert!(out.join(name).is_file(), "{name} missing");
    }
    let report: serde_json::Value =
        serde_json::from_slice(&std::fs::read(out.join("report.json")).expect("report"))
            .expect("report parses");
    let mut names: Vec<&str> = report["decals"][0]["materials"]
        .as_array()
        .expect("materials")
        .iter()
        .filter_map(|m| m["material"].as_str())
        .collect();
    names.sort_unstable();
    assert_eq!(names, ["a", "a_normal"]);
    let _ = std::fs::remove_dir_all(&dir);
}
