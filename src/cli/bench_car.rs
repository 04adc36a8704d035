//! `isodecal bench` on the car (`../shared/models/car.glb`, skipped without it): the whole
//! car project on unique layouts at 4096², and one door decal on the model's own tiled layout
//! (what a new user tries first), each in a process of its own so that its peak memory is its
//! own.

use std::path::Path;
use std::time::Instant;

use serde_json::{Value, json};

use super::Failure;
use super::bench_figures::{fail, median, peak_memory_mib};
use crate::engine::network::NetworkSpec;

/// The car case run as `bench --only "car project 4096"` in a process of its own, its line
/// printed: its peak memory is the export's, not what the cases before it left behind.
pub(super) fn car_in_own_process(case: &str, repeat: usize) -> Result<(), Failure> {
    let exe = std::env::current_exe().map_err(|e| fail(format!("the bench's own program: {e}")))?;
    let out = std::process::Command::new(exe)
        .args(["bench", "--only", case, "--repeat"])
        .arg(repeat.to_string())
        .stderr(std::process::Stdio::inherit())
        .output()
        .map_err(|e| fail(format!("running the car case: {e}")))?;
    if !out.status.success() {
        return Err(fail(format!("the car case failed ({})", out.status)));
    }
    let text = String::from_utf8_lossy(&out.stdout);
    for line in text.lines().filter(|l| l.contains(&format!("\"{case}"))) {
        println!("{line}");
    }
    Ok(())
}

/// The car project with the grid decal, when `../shared/models/car.glb` is there.
fn car_project() -> Option<crate::project::Project> {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let car = root.join("../shared/models/car.glb");
    let image = root.join("assets/decal-grid.png");
    car.exists().then(|| {
        crate::assets_gen::car::car_project(
            &car.display().to_string(),
            &image.display().to_string(),
        )
    })
}

/// The car project (three decals, `auto` networks, unique layouts found as `--unique-layout
/// auto` finds them, `model.glb`) exported whole at `size`², with the report's stage figures.
pub(super) fn car_export(size: u32) -> Result<(), Failure> {
    let Some(mut project) = car_project() else {
        return Ok(());
    };
    project.resolution = size;
    let path = std::env::temp_dir().join("isodecal-bench-car.ron");
    let t = Instant::now();
    // As `isodecal export --unique-layout auto --glb`: one cache for the search and the export.
    let mut cache = crate::bake::SceneCache::new();
    project.unique_layout = crate::bake::shared_materials(
        &project,
        &path,
        &crate::bake::BakeOptions::default(),
        &mut cache,
    )
    .map_err(|e| fail(e.to_string()))?;
    let detect_ms = t.elapsed().as_secs_f64() * 1e3;
    let options = crate::export::ExportOptions {
        glb: true,
        ..Default::default()
    };
    let t_export = Instant::now();
    let export = crate::export::export_project_with(&project, &path, &options, &mut cache)
        .map_err(|e| fail(e.to_string()))?;
    let decals: Vec<Value> = export
        .report
        .decals
        .iter()
        .map(|d| {
            json!({
                "name": d.name, "network": d.network,
                "auto_ms": d.auto.as_ref().map(|a| a.time_ms),
                "stages_ms": d.timings_ms,
                "materials": d.materials.len(),
                "error_px_max": d.materials.iter().map(|m| m.error_px.max).fold(0.0, f64::max),
            })
        })
        .collect();
    println!(
        "{}",
        json!({
            "case": format!("car project {size}"),
            "unique_layout": project.unique_layout,
            "detect_shared_ms": detect_ms,
            "export_ms": export.report.timings_ms,
            "decals": decals,
            "total_ms": detect_ms + t_export.elapsed().as_secs_f64() * 1e3,
            "peak_memory_mib": peak_memory_mib(),
            "target": { "total_ms": 8000, "peak_memory_mib": 1536, "encode_ms": 800 },
        })
    );
    Ok(())
}

/// The case of the car's door decal on the model's own (tiled, shared) layout.
pub(super) const CAR_SHARED: &str = "car shared layout 2048";

/// What a new user tries first on the car: one 146 × 73 decal (8×8) on the door, a 2048²
/// project, the model's own layout (its UVs tile thousands of times), exported whole; median
/// of `repeat` exports, the process's peak memory (run in a process of its own).
pub(super) fn car_shared_layout(repeat: usize) -> Result<(), Failure> {
    let Some(mut project) = car_project() else {
        return Ok(());
    };
    project.decals.truncate(1);
    let d = &mut project.decals[0];
    (d.size, d.network, d.depth_range, d.angle_limit) =
        ([146.0, 73.0], NetworkSpec::DEFAULT, None, None);
    let path = std::env::temp_dir().join("isodecal-bench-car-shared.ron");
    let mut times = Vec::new();
    for _ in 0..repeat.max(1) {
        let t = Instant::now();
        crate::export::export_project(&project, &path, &crate::export::ExportOptions::default())
            .map_err(|e| fail(e.to_string()))?;
        times.push(t.elapsed().as_secs_f64() * 1e3);
    }
    println!(
        "{}",
        json!({
            "case": CAR_SHARED,
            "total_ms": median(times),
            "peak_memory_mib": peak_memory_mib(),
            "target": { "total_ms": 5000, "peak_memory_mib": 1536 },
        })
    );
    Ok(())
}
