//! A relief decal seen lit along its view shades as its normal map does on a plane facing the
//! viewer: on the wine glass's curved side and on a flat plane, the relief changes the lit
//! image by the same per-pixel factor.
//!
//! Measure: per pixel, the luminance with the relief over the luminance with a flat normal map
//! (which bakes the surface's own normal), over the middle of the frame where the glass faces
//! the view within ~15°; the glass's and the plane's factors correlate at ≥ 0.9 (Pearson), and
//! where the relief changes the plane's shading by more than 2% they differ by at most 0.08 at
//! the median.

mod common;

use std::path::{Path, PathBuf};

use glam::DVec3;
use isodecal::assets_gen::glb_writer::{MaterialData, MeshData, glb};
use isodecal::assets_gen::pictures::{parameter_grid, png_bytes};

const SIZE: u32 = 256;

fn plane(path: &Path) {
    let n = 8u32;
    let (mut positions, mut normals, mut uvs, mut indices) = (vec![], vec![], vec![], vec![]);
    for j in 0..=n {
        for i in 0..=n {
            let (u, v) = (f64::from(i) / f64::from(n), f64::from(j) / f64::from(n));
            positions.push(
                DVec3::new(2.0 * u - 1.0, 1.0 - 2.0 * v, 0.0)
                    .as_vec3()
                    .to_array(),
            );
            normals.push([0.0, 0.0, 1.0]);
            uvs.push([u as f32, v as f32]);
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
        name: "plane".into(),
        positions,
        normals,
        uvs,
        tangents: Vec::new(),
        indices,
        material: 0,
    };
    let material = MaterialData {
        name: "plane".into(),
        png: png_bytes(&parameter_grid(512, [232, 236, 242])).expect("png"),
        ..Default::default()
    };
    std::fs::write(path, glb(&[mesh], &[material])).expect("plane");
}

fn project(dir: &Path, name: &str, model: &Path, normal: &Path, center: [f64; 3]) -> PathBuf {
    let text = format!(
        r#"(version: 3, model: "{}", resolution: 1024, decals: [(name: "relief", normal: "{}",
        center: ({}, {}, {}), view: (0, 0, -1), up: (0, 1, 0), size: (0.8, 0.8))])"#,
        model.display(),
        normal.display(),
        center[0],
        center[1],
        center[2]
    );
    let path = dir.join(format!("{name}.ron"));
    std::fs::write(&path, text).expect("project");
    path
}

fn luminance(p: image::Rgba<u8>) -> f64 {
    0.2126 * f64::from(p[0]) + 0.7152 * f64::from(p[1]) + 0.0722 * f64::from(p[2])
}

/// Luminance with relief over luminance without, per pixel of the frame's middle.
fn relief_factor(relief: &image::RgbaImage, flat: &image::RgbaImage) -> Vec<f64> {
    let mut out = Vec::new();
    for y in (SIZE / 10)..(SIZE * 9 / 10) {
        for x in (SIZE * 3 / 10)..(SIZE * 7 / 10) {
            let base = luminance(*flat.get_pixel(x, y)).max(1.0);
            out.push(luminance(*relief.get_pixel(x, y)) / base);
        }
    }
    out
}

fn pearson(a: &[f64], b: &[f64]) -> f64 {
    let n = a.len() as f64;
    let (ma, mb) = (a.iter().sum::<f64>() / n, b.iter().sum::<f64>() / n);
    let cov: f64 = a.iter().zip(b).map(|(x, y)| (x - ma) * (y - mb)).sum();
    let va: f64 = a.iter().map(|x| (x - ma).powi(2)).sum();
    let vb: f64 = b.iter().map(|y| (y - mb).powi(2)).sum();
    cov / (va * vb).sqrt()
}

#[test]
fn relief_on_the_glass_shades_like_the_normal_map_on_a_plane() {
    let dir = std::env::temp_dir().join(format!("isodecal-relief-render-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).expect("dir");
    let relief = common::repo().join("assets/panel-normal.png");
    let flat = dir.join("flat.png");
    image::RgbaImage::from_pixel(64, 64, image::Rgba([128, 128, 255, 255]))
        .save(&flat)
        .expect("flat map");
    let glass = common::repo().join("assets/wineglass.glb");
    let plane_path = dir.join("plane.glb");
    plane(&plane_path);
    let mut factors = Vec::new();
    for (name, model, center) in [
        ("glass", &glass, [0.0, 1.95, 2.0]),
        ("plane", &plane_path, [0.0, 0.0, 3.0]),
    ] {
        let with = project(&dir, &format!("{name}-relief"), model, &relief, center);
        let without = project(&dir, &format!("{name}-flat"), model, &flat, center);
        let Some(a) = common::render_along_shaded(&with, "relief", SIZE, true) else {
            return;
        };
        let Some(b) = common::render_along_shaded(&without, "relief", SIZE, true) else {
            return;
        };
        factors.push(relief_factor(&a, &b));
    }
    let r = pearson(&factors[0], &factors[1]);
    // Where the relief shows on the plane (grooves, rivets, their shading).
    let mut diffs: Vec<f64> = factors[0]
        .iter()
        .zip(&factors[1])
        .filter(|(_, b)| (*b - 1.0).abs() > 0.02)
        .map(|(a, b)| (a - b).abs())
        .collect();
    diffs.sort_by(f64::total_cmp);
    let median = diffs[diffs.len() / 2];
    let spread = factors[1]
        .iter()
        .map(|f| (f - 1.0).abs())
        .fold(0.0, f64::max);
    eprintln!(
        "relief factor: correlation {r:.3}, median difference {median:.4} over {} relief pixels, plane's largest change {spread:.2}",
        diffs.len()
    );
    if std::env::var_os("ISODECAL_KEEP").is_some() {
        eprintln!("kept {}", dir.display());
        return;
    }
    assert!(
        spread > 0.2,
        "the relief must change the plane's shading ({spread:.2})"
    );
    assert!(r >= 0.9, "correlation {r:.3}");
    assert!(median <= 0.08, "median difference {median:.4}");
    let _ = std::fs::remove_dir_all(&dir);
}
