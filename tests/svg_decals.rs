//! SVG decals against an independent SVG renderer (SPEC "SVG decals"): an SVG decal mapped 1:1
//! onto a plane's 1024² texture bakes what librsvg's `rsvg-convert` draws at 1024² — hairlines
//! half a texel wide, a checker off the texel grid, curves, and text of 16 px and up — within a
//! few code values, with no edge blurred by an intermediate raster.

mod common;

use std::path::{Path, PathBuf};
use std::process::Command;

use isodecal::assets_gen::glb_writer::{MaterialData, MeshData, glb};

/// Side of the plane's texture, texels.
const SIDE: u32 = 1024;

/// A square plane over [-1, 1]² at z = 0 facing +z, its texture `SIDE`² and grey.
fn plane_glb(path: &Path) {
    let grey = image::RgbaImage::from_pixel(SIDE, SIDE, image::Rgba([128, 128, 128, 255]));
    let mut png = Vec::new();
    grey.write_to(&mut std::io::Cursor::new(&mut png), image::ImageFormat::Png)
        .expect("png");
    let mesh = MeshData {
        name: "plane".into(),
        positions: vec![
            [-1.0, 1.0, 0.0],
            [1.0, 1.0, 0.0],
            [1.0, -1.0, 0.0],
            [-1.0, -1.0, 0.0],
        ],
        normals: vec![[0.0, 0.0, 1.0]; 4],
        uvs: vec![[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0]],
        tangents: Vec::new(),
        indices: vec![0, 3, 2, 0, 2, 1],
        material: 0,
    };
    let material = MaterialData {
        name: "sign".into(),
        png,
        ..Default::default()
    };
    std::fs::write(path, glb(&[mesh], &[material])).expect("write the plane");
}

/// Hairlines 0.5 and 1.3 px wide at fractional positions, a checker of 7.3 px squares rotated
/// off the grid, circles and a cubic curve, and (when `text`) lines of DejaVu Sans at 16, 24
/// and 48 px: on white, opaque everywhere (so no compositing rule decides the comparison).
fn test_svg(text: bool) -> String {
    let mut body = String::new();
    for k in 0..40 {
        let x = 20.3 + 11.7 * f64::from(k);
        let width = if k % 2 == 0 { 0.5 } else { 1.3 };
        body += &format!(
            r##"<line x1="{x}" y1="10" x2="{}" y2="300" stroke="#102080" stroke-width="{width}"/>"##,
            x + 37.0
        );
    }
    body += r##"<g transform="translate(540 40) rotate(17)">"##;
    for i in 0..40 {
        for j in 0..40 {
            if (i + j) % 2 == 0 {
                body += &format!(
                    r##"<rect x="{}" y="{}" width="7.3" height="7.3" fill="#c02020"/>"##,
                    7.3 * f64::from(i),
                    7.3 * f64::from(j)
                );
            }
        }
    }
    body += "</g>";
    for r in [30.25, 61.7, 97.1, 140.4] {
        body += &format!(
            r##"<circle cx="250.5" cy="600.3" r="{r}" fill="none" stroke="#207020" stroke-width="2.2"/>"##
        );
    }
    body += r##"<path d="M 40 1000 C 300 700, 500 1020, 1000 760" fill="none" stroke="#000" stroke-width="3.1"/>"##;
    body += r##"<ellipse cx="760" cy="560" rx="180" ry="90" fill="#e0a000" transform="rotate(-23 760 560)"/>"##;
    if text {
        for (k, size) in [16, 24, 48].iter().enumerate() {
            body += &format!(
                r##"<text x="470" y="{}" font-family="DejaVu Sans" font-size="{size}" fill="#000">Isodecal 16px AVATAR wave</text>"##,
                720 + 70 * k
            );
        }
    }
    format!(
        r##"<svg xmlns="http://www.w3.org/2000/svg" width="1024" height="1024" viewBox="0 0 1024 1024"><rect width="1024" height="1024" fill="#fff"/>{body}</svg>"##
    )
}

/// `rsvg-convert`'s drawing of `svg` at `SIDE`², or none where it is not installed.
fn rsvg(svg: &Path, out: &Path) -> Option<image::RgbaImage> {
    let run = Command::new("rsvg-convert")
        .args(["-w", &SIDE.to_string(), "-h", &SIDE.to_string(), "-o"])
        .arg(out)
        .arg(svg)
        .output();
    match run {
        Ok(run) if run.status.success() => Some(image::open(out).expect("png").to_rgba8()),
        _ => common::missing("rsvg-convert (librsvg2-bin)", "ISODECAL_REQUIRE_RSVG"),
    }
}

/// The plane's texture baked with `svg` as its decal, covering it 1:1, as 8-bit RGBA.
fn baked(dir: &Path, svg: &Path) -> image::RgbaImage {
    let model = dir.join("plane.glb");
    plane_glb(&model);
    let mut project = isodecal::assets_gen::default_project();
    project.model = model.display().to_string();
    project.resolution = SIDE;
    let d = &mut project.decals[0];
    d.image = Some(svg.display().to_string());
    (d.center, d.view, d.up, d.size) = (
        [0.0, 0.0, 1.0],
        [0.0, 0.0, -1.0],
        [0.0, 1.0, 0.0],
        [2.0, 2.0],
    );
    let bake = common::bake(&project, &dir.join("project.ron"));
    let texture = bake.textures.values().next().expect("the plane's texture");
    assert_eq!((texture.width, texture.height), (SIDE, SIDE));
    let bytes = texture
        .texels
        .iter()
        .flat_map(|p| p.map(|v| ((f32::from(v) / 257.0).round()) as u8))
        .collect();
    image::RgbaImage::from_raw(SIDE, SIDE, bytes).expect("size")
}

/// Mean and largest difference over RGB, code values; and the mean over texels whose
/// neighbourhood is not flat in the reference (the edges, where blurring would show).
fn differences(a: &image::RgbaImage, b: &image::RgbaImage) -> (f64, u8, f64) {
    let (mut sum, mut worst, mut edge_sum, mut edges) = (0u64, 0u8, 0u64, 0u64);
    for (x, y, p) in a.enumerate_pixels() {
        let q = b.get_pixel(x, y);
        let d: u32 = (0..3).map(|c| u32::from(p[c].abs_diff(q[c]))).sum();
        sum += u64::from(d);
        worst = worst.max((0..3).map(|c| p[c].abs_diff(q[c])).max().unwrap_or(0));
        let r = b.get_pixel(x.saturating_sub(1), y);
        if (0..3).any(|c| r[c] != q[c]) {
            edge_sum += u64::from(d);
            edges += 1;
        }
    }
    let n = f64::from(SIDE * SIDE) * 3.0;
    (
        sum as f64 / n,
        worst,
        edge_sum as f64 / (edges.max(1) as f64 * 3.0),
    )
}

fn compare(text: bool) {
    let dir = tempfile::tempdir().expect("dir");
    let svg: PathBuf = dir.path().join("logo.svg");
    std::fs::write(&svg, test_svg(text)).expect("svg");
    let Some(reference) = rsvg(&svg, &dir.path().join("rsvg.png")) else {
        return;
    };
    let ours = baked(dir.path(), &svg);
    let (mean, worst, edge_mean) = differences(&ours, &reference);
    println!(
        "text {text}: mean difference {mean:.3} code values, at edges {edge_mean:.2}, largest {worst}"
    );
    // What an intermediate raster 2/3 as fine gives, for scale.
    let coarse =
        image::imageops::resize(&reference, 683, 683, image::imageops::FilterType::Triangle);
    let coarse =
        image::imageops::resize(&coarse, SIDE, SIDE, image::imageops::FilterType::Triangle);
    let (coarse_mean, _, coarse_edges) = differences(&coarse, &reference);
    println!("through a 683² raster: mean {coarse_mean:.3}, at edges {coarse_edges:.2}");
    assert!(mean < 3.0, "mean {mean}");
    assert!(
        edge_mean < coarse_edges / 3.0,
        "edges {edge_mean} vs {coarse_edges}"
    );
}

#[test]
fn an_svg_decal_bakes_what_an_independent_renderer_draws() {
    compare(false);
}

#[test]
fn text_in_an_svg_decal_bakes_what_an_independent_renderer_draws() {
    compare(true);
}
