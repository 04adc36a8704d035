//! `isodecal bench` on SVG decals: the wine glass's label as the example logo (`logo.svg`)
//! against the same logo as a 1024² PNG, on the glass textured at 1024² and 4096². Each bake is
//! a first bake (fresh caches: the SVG parsed and drawn at the density its texels need, the PNG
//! decoded and mip-mapped); medians, their ratio, and the width the SVG was drawn at.

use std::path::Path;
use std::time::Instant;

use serde_json::{Value, json};

use crate::assets_gen::{
    WINEGLASS_ALONG, WINEGLASS_AROUND, default_project, glb_writer, logo_svg, pictures, wineglass,
};
use crate::bake::{BakeOptions, SceneCache, bake_project};
use resvg::tiny_skia::{Pixmap, Transform};

use crate::engine::composite::text_layout::font_database;
use crate::engine::composite::vector_image::parse_tree;
use crate::engine::pipeline::BakeControl;

use super::Failure;
use super::bench_figures::median;

fn failure(e: impl std::fmt::Display) -> Failure {
    super::bench_figures::fail(e.to_string())
}

/// The logo drawn by resvg at 1024² as PNG bytes.
fn logo_png(svg: &str) -> Result<Vec<u8>, Failure> {
    let tree = parse_tree(svg.as_bytes(), None, font_database(None)).map_err(failure)?;
    let mut pixmap = Pixmap::new(1024, 1024).ok_or_else(|| failure("no pixmap"))?;
    let scale = 1024.0 / tree.size().width();
    resvg::render(
        &tree,
        Transform::from_scale(scale, scale),
        &mut pixmap.as_mut(),
    );
    pixmap.encode_png().map_err(failure)
}

/// The wine glass textured at `side`², the logo as SVG and as PNG, written into `dir`.
fn write_inputs(dir: &Path, side: u32) -> Result<(), Failure> {
    let texture =
        pictures::png_bytes(&pictures::parameter_grid(side, [232, 236, 242])).map_err(failure)?;
    let glass = wineglass::mesh(WINEGLASS_AROUND, WINEGLASS_ALONG);
    let material = glb_writer::MaterialData {
        name: "glass".into(),
        png: texture,
        ..Default::default()
    };
    let write = |name: &str, bytes: &[u8]| {
        std::fs::write(dir.join(name), bytes).map_err(|e| failure(format!("{name}: {e}")))
    };
    write("glass.glb", &glb_writer::glb(&[glass], &[material]))?;
    let svg = logo_svg::logo_svg();
    write("logo.svg", svg.as_bytes())?;
    write("logo.png", &logo_png(&svg)?)?;
    Ok(())
}

/// The medians of first bakes of the label as SVG and as PNG at 1024² and 4096².
pub fn vector_cost(repeat: usize, quick: bool) -> Result<Vec<Value>, Failure> {
    let mut rows = Vec::new();
    for side in [1024, 4096] {
        if quick && side > 1024 {
            continue;
        }
        let dir = tempfile::tempdir().map_err(failure)?;
        write_inputs(dir.path(), side)?;
        let path = dir.path().join("bench.ron");
        let mut medians = Vec::new();
        let mut drawn_width = 0;
        for image in ["logo.svg", "logo.png"] {
            let mut project = default_project();
            project.model = "glass.glb".into();
            project.decals[0].image = Some(image.into());
            let mut times = Vec::new();
            for _ in 0..repeat.max(1) {
                let t = Instant::now();
                let bake = bake_project(
                    &project,
                    &path,
                    &mut SceneCache::new(),
                    &BakeOptions::default(),
                    BakeControl::full(),
                )?;
                times.push(t.elapsed().as_secs_f64() * 1e3);
                if image.ends_with(".svg") {
                    drawn_width = bake.decals.first().map_or(0, |d| d.decal_width);
                }
            }
            medians.push(median(times));
        }
        rows.push(json!({
            "case": format!("svg decal wineglass {side}"),
            "svg_first_bake_ms": medians[0],
            "png_1024_first_bake_ms": medians[1],
            "ratio": medians[0] / medians[1].max(1e-9),
            "svg_drawn_width": drawn_width,
        }));
    }
    Ok(rows)
}
