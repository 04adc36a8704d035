//! `isodecal bench`: per-stage medians (ms) on the wine glass, the duck and the can, at 1024²
//! and 4096², 8×8 and 4×32, the exact method, and a ~1M-triangle wine glass; printed as JSON.

use std::path::Path;
use std::time::Instant;

use clap::Args;
use glam::DVec3;
use serde_json::{Value, json};

use crate::assets_gen::{default_project, wineglass};
use crate::engine::composite::decal_image::DecalImage;
use crate::engine::composite::resample::composite;
use crate::engine::frame::Frame;
use crate::engine::import::gltf_scene;
use crate::engine::network::NetworkSpec;
use crate::engine::pipeline::auto::{AutoSettings, bake_decal_auto};
use crate::engine::pipeline::{BakeControl, Method, PreparedScene, bake_decal};
use crate::engine::scene::{Scene, Texture};

use super::Failure;
use super::bench_figures::{fail, median, peak_memory_mib};

/// Arguments of `bench`.
#[derive(Debug, Args)]
pub struct BenchArgs {
    /// Repetitions per case (the median is reported).
    #[arg(long, default_value_t = 5)]
    pub repeat: usize,
    /// Only the 1024² cases (quicker).
    #[arg(long)]
    pub quick: bool,
    /// Only cases whose name contains this text.
    #[arg(long, default_value = "")]
    pub only: String,
}

fn with_texture_size(mut scene: Scene, texels: u32) -> Scene {
    for m in &mut scene.materials {
        m.texture = Some(Texture::filled(texels, texels, [0.8, 0.8, 0.8, 1.0]));
    }
    scene
}

fn network_spec(text: &str) -> Result<NetworkSpec, Failure> {
    text.parse()
        .map_err(|e: crate::engine::Error| fail(e.to_string()))
}

struct Case<'a> {
    name: String,
    prepared: &'a PreparedScene,
    frame: Frame,
    network: NetworkSpec,
    method: Method,
}

/// Whether `--only` asks for the case `name`.
fn wanted(name: &str) -> bool {
    name.contains(ONLY.get().map_or("", String::as_str))
}

fn run_case(case: &Case, decal: &DecalImage, repeat: usize) -> Result<Value, Failure> {
    if !wanted(&case.name) {
        return Ok(Value::Null);
    }
    let mut chosen = None;
    let mut stages: [Vec<f64>; 6] = Default::default();
    let mut texels = 0;
    let mut error = 0.0;
    for _ in 0..repeat.max(1) {
        let t = Instant::now();
        let bake = match case.network.uniform_network() {
            Some(network) => {
                let network = network.map_err(|e| fail(e.to_string()))?;
                bake_decal(case.prepared, &case.frame, &network, case.method, 1024)
            }
            None => bake_decal_auto(
                case.prepared,
                &case.frame,
                AutoSettings::default(),
                1024,
                BakeControl::full(),
            )
            .map(|(bake, outcome)| {
                chosen = Some(outcome);
                bake
            }),
        }
        .map_err(|e| fail(format!("{}: {e}", case.name)))?;
        let t_resample = Instant::now();
        let mut textures = Vec::new();
        for m in &bake.materials {
            let mut tex = case.prepared.scene.materials[m.material as usize]
                .texture
                .clone()
                .unwrap_or_else(|| Texture::filled(1024, 1024, [1.0; 4]));
            composite(
                &m.footprint,
                &m.map,
                &m.covered,
                &m.weights,
                decal,
                1.0,
                &mut tex,
            );
            textures.push(tex);
        }
        let resample = t_resample.elapsed().as_secs_f64() * 1e3;
        let before_encode = t.elapsed().as_secs_f64() * 1e3;
        // The export's own encoder, as `isodecal export` writes the textures.
        let t_encode = Instant::now();
        for tex in &textures {
            crate::export::encode::png(tex, &case.name).map_err(|e| fail(e.to_string()))?;
        }
        let encode = t_encode.elapsed().as_secs_f64() * 1e3;
        let tm = bake.timings;
        for (k, v) in [
            tm.sections,
            tm.visibility,
            tm.warp,
            resample,
            encode,
            before_encode,
        ]
        .into_iter()
        .enumerate()
        {
            stages[k].push(v);
        }
        texels = bake
            .materials
            .iter()
            .map(|m| m.texels_covered)
            .sum::<usize>();
        error = bake
            .materials
            .iter()
            .map(|m| m.error.max)
            .fold(0.0, f64::max);
    }
    let [sections, visibility, warp, resample, encode, pipeline] = stages.map(median);
    Ok(json!({
        "case": case.name, "network": case.network.to_string(), "method": case.method.name(),
        "triangles": case.prepared.scene.triangles.len(), "texels_covered": texels, "error_max": error,
        "median_ms": { "sections": sections, "visibility": visibility, "warp_solve": warp, "resample": resample,
                        "encode": encode, "pipeline_before_encode": pipeline },
        "auto": chosen.map(|o| json!({ "network": o.network.label(), "curves": o.network.line_count(),
                                       "curve_length": o.network.curve_length(), "cells": o.network.cells.len(),
                                       "met": o.met, "rounds": o.rounds, "evaluations": o.evaluations })),
        "target_ms": targets(&case.name, &case.network.to_string(), case.method),
    }))
}

/// The speed targets (issue 12) of a case's stages, ms; `null` where none is set.
fn targets(name: &str, network: &str, method: Method) -> Value {
    match (name, network, method) {
        ("wineglass 1024", "8x8", Method::Warp) => {
            json!({ "pipeline_before_encode": 100, "warp_solve": 60 })
        }
        ("wineglass 4096", "8x8", Method::Warp) => {
            json!({ "pipeline_before_encode": 1000, "resample": 100 })
        }
        ("wineglass 4096", _, Method::Exact) => json!({ "pipeline_before_encode": 300 }),
        _ => Value::Null,
    }
}

/// The editor's figures on the wine glass and the duck: frame time of the renderer orbiting at
/// 1280×800, and the time from a frame move to a new picture on screen (bake in the
/// background, texture update, one frame), for the reduced-detail preview while dragging and
/// for the full detail when the drag ends.
#[cfg(feature = "gui")]
fn editor_figures(repeat: usize) -> Result<(), Failure> {
    let gpu = match crate::render::offscreen::Headless::new() {
        Ok(g) => g,
        Err(message) => {
            println!("{}", json!({ "editor": "skipped", "reason": message }));
            return Ok(());
        }
    };
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let glass_path = root.join("projects/wineglass.ron");
    let glass = crate::project::load(&glass_path).map_err(|e| fail(e.to_string()))?;
    editor_case(&gpu, "wineglass", &glass, &glass_path, repeat)?;
    // The label wrapped round the bowl: its drag re-walks the surface from each new anchor.
    let wrapped_path = root.join("projects/wineglass-wrapped.ron");
    let wrapped = crate::project::load(&wrapped_path).map_err(|e| fail(e.to_string()))?;
    editor_case(&gpu, "wineglass wrapped", &wrapped, &wrapped_path, repeat)?;
    let duck = root.join("../shared/models/duck.glb");
    if let Ok(scene) = gltf_scene::scene(&duck) {
        // A decal on the duck's side, 0.3 of its size, looking along -z.
        let (lo, hi) = scene.bounds();
        let (center, extent) = ((lo + hi) * 0.5, (hi - lo).length());
        let mut project = glass.clone();
        project.model = duck.display().to_string();
        let d = &mut project.decals[0];
        d.image = Some(root.join("assets/decal-grid.png").display().to_string());
        d.view = [0.0, 0.0, -1.0];
        d.up = [0.0, 1.0, 0.0];
        d.center = (center + glam::DVec3::Z * extent).to_array();
        d.size = [0.3 * extent, 0.3 * extent];
        editor_case(&gpu, "duck", &project, &glass_path, repeat)?;
    }
    Ok(())
}

/// One model's editor figures, printed as a JSON line.
#[cfg(feature = "gui")]
fn editor_case(
    gpu: &crate::render::offscreen::Headless,
    name: &str,
    project: &crate::project::Project,
    project_path: &Path,
    repeat: usize,
) -> Result<(), Failure> {
    use crate::engine::pipeline::Detail;
    let (full_ms, full) = drag_bakes(project, project_path, Detail::Full, repeat)?;
    let preview_side = crate::app::PREVIEW_SIDE;
    let (preview_ms, preview) =
        drag_bakes(project, project_path, Detail::Preview(preview_side), repeat)?;
    let scene = &full.prepared().scene;
    let base = crate::bake::material_textures(scene, &std::collections::BTreeMap::new());
    // What a drag step no longer does since the editor's bake is not an export: build and
    // serialise `report.json`.
    let mut report_ms = Vec::new();
    for _ in 0..repeat.max(5) {
        let t = Instant::now();
        let report = crate::export::bake_report(project, &preview);
        let json = serde_json::to_vec_pretty(&report).map_err(|e| fail(e.to_string()))?;
        std::hint::black_box(json);
        report_ms.push(t.elapsed().as_secs_f64() * 1e3);
    }
    let updates = |b: &crate::bake::ProjectBake| -> Vec<(usize, Texture)> {
        b.textures
            .iter()
            .map(|(&m, t)| (m as usize, t.clone()))
            .collect()
    };
    let (frames, full_update) = gpu.frame_times(scene, &base, &updates(&full), [1280, 800], 30);
    let (_, preview_update) = gpu.frame_times(scene, &base, &updates(&preview), [1280, 800], 3);
    println!(
        "{}",
        json!({ "editor": name, "adapter": gpu.adapter,
                "orbit_frame_ms_median_1280x800": median(frames),
                "preview_side": preview_side,
                "move_to_preview_ms_median": preview_ms + preview_update,
                "preview_bake_ms_median": preview_ms, "preview_upload_and_frame_ms": preview_update,
                "preview_report_json_ms_median": median(report_ms),
                "preview_last_stages_ms": preview.decals[0].bake.timings,
                "preview_error_px": error_px(&preview),
                "full_error_px": error_px(&full),
                "drag_end_to_full_ms_median": full_ms + full_update,
                "full_bake_ms_median": full_ms, "full_upload_and_frame_ms": full_update,
                "target_ms": { "drag_end_to_full_ms_median": 120 } })
    );
    Ok(())
}

/// The first decal's isometry error on its first material, decal pixels.
#[cfg(feature = "gui")]
fn error_px(bake: &crate::bake::ProjectBake) -> Option<crate::engine::isometry::ErrorStats> {
    let d = bake.decals.first()?;
    let m = d.bake.materials.first()?;
    Some(m.error.scaled(f64::from(d.decal_width)))
}

/// Bakes along a drag (the frame moving by 1% of its width per step) as the editor's worker
/// does, the model loaded once; the median bake time and the last bake. A full-detail step is
/// the drag's end: the preview of its position (untimed) comes before it, as the drag's last
/// step does before the artist lets go.
#[cfg(feature = "gui")]
fn drag_bakes(
    project: &crate::project::Project,
    project_path: &Path,
    detail: crate::engine::pipeline::Detail,
    repeat: usize,
) -> Result<(f64, crate::bake::ProjectBake), Failure> {
    use crate::bake::{BakeOptions, SceneCache, bake_project};
    use crate::engine::pipeline::Detail;
    let control = |detail| BakeControl {
        detail,
        cancelled: &|| false,
        progress: &|_| {},
    };
    let bake_at = |detail, project: &crate::project::Project, cache: &mut SceneCache| {
        bake_project(
            project,
            project_path,
            cache,
            &BakeOptions::default(),
            control(detail),
        )
        .map_err(|e| fail(e.to_string()))
    };
    let bake = |project: &crate::project::Project, cache: &mut SceneCache| {
        if detail == Detail::Full {
            bake_at(Detail::Preview(crate::app::PREVIEW_SIDE), project, cache)?;
        }
        let t = Instant::now();
        bake_at(detail, project, cache).map(|b| (b, t.elapsed().as_secs_f64() * 1e3))
    };
    let mut project = project.clone();
    let spec = project.decals[0].frame_spec();
    let frame = Frame::new(&spec).map_err(|e| fail(e.to_string()))?;
    let mut cache = SceneCache::new();
    // The model load is not part of a drag step.
    bake(&project, &mut cache)?;
    let mut times = Vec::new();
    let mut last = None;
    for k in 1..=repeat.max(5) {
        let c = frame.center + frame.right * (0.01 * k as f64 * frame.width);
        project.decals[0].center = c.to_array();
        let (baked, ms) = bake(&project, &mut cache)?;
        times.push(ms);
        last = Some(baked);
    }
    let baked = last.ok_or_else(|| fail("no bake"))?;
    Ok((median(times), baked))
}

fn print_case(r: Value) {
    if !r.is_null() {
        println!("{r}");
    }
}

static ONLY: std::sync::OnceLock<String> = std::sync::OnceLock::new();

/// Runs the benchmark.
pub fn run(args: &BenchArgs) -> Result<(), Failure> {
    ONLY.set(args.only.clone()).ok();
    let decal =
        DecalImage::load(&Path::new(env!("CARGO_MANIFEST_DIR")).join("assets/decal-grid.png"))
            .map_err(|e| fail(e.to_string()))?;
    let glass_frame =
        Frame::new(&default_project().decals[0].frame_spec()).map_err(|e| fail(e.to_string()))?;
    let sizes: &[u32] = if args.quick { &[1024] } else { &[1024, 4096] };
    for &size in sizes {
        // Scenes are made only for the cases asked for (a case's memory is then its own).
        if !["wineglass", "duck.glb", "can.glb"]
            .iter()
            .any(|n| wanted(&format!("{n} {size}")))
        {
            continue;
        }
        let glass = PreparedScene::new(wineglass::scene(
            crate::assets_gen::WINEGLASS_AROUND,
            crate::assets_gen::WINEGLASS_ALONG,
            size,
        ));
        let mut before_encode = std::collections::BTreeMap::new();
        for (network, method) in [
            ("8x8", Method::Warp),
            ("4x32", Method::Warp),
            ("auto", Method::Warp),
            ("8x8", Method::Exact),
        ] {
            let case = Case {
                name: format!("wineglass {size}"),
                prepared: &glass,
                frame: glass_frame,
                network: network_spec(network)?,
                method,
            };
            let r = run_case(&case, &decal, args.repeat)?;
            if method == Method::Warp {
                before_encode.insert(network, r["median_ms"]["pipeline_before_encode"].as_f64());
            }
            print_case(r);
        }
        if let (Some(Some(auto)), Some(Some(uniform))) =
            (before_encode.get("auto"), before_encode.get("8x8"))
        {
            println!(
                "{}",
                json!({ "case": format!("wineglass {size}"), "auto_over_uniform_8x8_time": auto / uniform,
                        "target": 2.0 })
            );
        }
        let shared = Path::new(env!("CARGO_MANIFEST_DIR")).join("../shared/models");
        for (file, fraction) in [("duck.glb", 0.3), ("can.glb", 0.25)] {
            let Ok(scene) = gltf_scene::scene(&shared.join(file)) else {
                continue;
            };
            let prepared = PreparedScene::new(with_texture_size(scene, size));
            let (lo, hi) = prepared.scene.bounds();
            let extent = (hi - lo).length();
            let view = DVec3::NEG_Z;
            let spec = crate::engine::frame::FrameSpec {
                center: ((lo + hi) * 0.5 - view * extent).to_array(),
                view: view.to_array(),
                up: [0.0, 1.0, 0.0],
                size: [fraction * extent; 2],
            };
            let frame = Frame::new(&spec).map_err(|e| fail(e.to_string()))?;
            for network in ["8x8", "4x32"] {
                let case = Case {
                    name: format!("{file} {size}"),
                    prepared: &prepared,
                    frame,
                    network: network_spec(network)?,
                    method: Method::Warp,
                };
                print_case(run_case(&case, &decal, args.repeat)?);
            }
        }
    }
    rough_models(&decal, args.repeat)?;
    #[cfg(feature = "gui")]
    if "editor".contains(args.only.as_str()) || args.only == "editor" {
        editor_figures(args.repeat)?;
    }
    if "channels wineglass 1024".contains(args.only.as_str()) {
        println!("{}", super::bench_channels::channel_cost(args.repeat)?);
    }
    if "svg decal wineglass 1024 4096".contains(args.only.as_str()) {
        for row in super::bench_vector::vector_cost(args.repeat, args.quick)? {
            println!("{row}");
        }
    }
    if wanted("car project 4096") {
        if args.only.is_empty() {
            super::bench_car::car_in_own_process("car project 4096", args.repeat)?;
        } else {
            super::bench_car::car_export(4096)?;
        }
    }
    if wanted(super::bench_car::CAR_SHARED) {
        if args.only.is_empty() {
            super::bench_car::car_in_own_process(super::bench_car::CAR_SHARED, args.repeat)?;
        } else {
            super::bench_car::car_shared_layout(args.repeat)?;
        }
    }
    // About a million triangles: 708 × 708 quads.
    for size in [1024, 4096] {
        let name = format!("wineglass 1M triangles {size}");
        if !name.contains(args.only.as_str()) || (args.quick && size > 1024) {
            continue;
        }
        let t = Instant::now();
        let big = PreparedScene::new(wineglass::scene(708, 708, size));
        let prepare_ms = t.elapsed().as_secs_f64() * 1e3;
        let case = Case {
            name,
            prepared: &big,
            frame: glass_frame,
            network: NetworkSpec::DEFAULT,
            method: Method::Warp,
        };
        let mut r = run_case(&case, &decal, args.repeat)?;
        r["prepare_ms"] = json!(prepare_ms);
        if size == 4096 {
            r["target_ms"] = json!({ "prepare_plus_pipeline_before_encode": 2000 });
        }
        print_case(r);
    }
    println!("{}", json!({ "peak_memory_mib": peak_memory_mib() }));
    Ok(())
}

/// `auto` against the uniform 8×8 on the generated rough models (their own 1024² atlases,
/// their projects' frames): the time of each and their ratio (target ≤ 3, issue 13).
fn rough_models(decal: &DecalImage, repeat: usize) -> Result<(), Failure> {
    let repo = Path::new(env!("CARGO_MANIFEST_DIR"));
    for (name, project) in [
        ("rock", crate::assets_gen::rough::rock_project()),
        ("terrain", crate::assets_gen::rough::terrain_project()),
    ] {
        let case_name = format!("{name} 1024");
        if !wanted(&case_name) {
            continue;
        }
        let model = repo.join(format!("assets/{name}.glb"));
        let scene = gltf_scene::scene(&model).map_err(|e| fail(e.to_string()))?;
        let prepared = PreparedScene::new(scene);
        let frame = Frame::new(&project.decals[0].frame_spec()).map_err(|e| fail(e.to_string()))?;
        let mut times = Vec::new();
        for network in ["8x8", "auto"] {
            let case = Case {
                name: case_name.clone(),
                prepared: &prepared,
                frame,
                network: network_spec(network)?,
                method: Method::Warp,
            };
            let r = run_case(&case, decal, repeat)?;
            times.push(r["median_ms"]["pipeline_before_encode"].as_f64());
            print_case(r);
        }
        if let [Some(uniform), Some(auto)] = times[..] {
            println!(
                "{}",
                json!({ "case": case_name, "auto_over_uniform_8x8_time": auto / uniform, "target": 3.0 })
            );
        }
    }
    Ok(())
}
