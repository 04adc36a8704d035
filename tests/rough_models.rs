//! `auto` at 0.1% where the surface is rough: the generated rock and terrain (irregular
//! triangles, noise, atlases of many small charts), and beside them the wine glass, the teapot
//! and the shared models. Each decal is exported through the command line and its map read back
//! from `<material>.map.exr`, measured against the exact projection independently of the bake
//! (`common::read_back_error`): `auto` reports the tolerance met, the read-back max is within
//! it, and the report's max is the read-back max within 25%.

mod common;

use std::path::{Path, PathBuf};
use std::process::Command;

use glam::DVec3;
use isodecal::engine::frame::Frame;
use isodecal::engine::import::gltf_scene;
use isodecal::engine::network::NetworkSpec;
use isodecal::project::Project;

const TOLERANCE: f64 = 1e-3;
/// The map holds f32: its values round by up to about 6e-8 of the frame.
const F32_SLACK: f64 = 2e-7;

/// A project with one `auto` decal of the default decal image on `model`, looking along `view`
/// at the middle of its bounds, `fraction` of its extent wide.
fn centred_project(model: &Path, view: DVec3, fraction: f64) -> Project {
    let scene = gltf_scene::scene(model).expect("model");
    let (lo, hi) = scene.bounds();
    let (center, extent) = ((lo + hi) * 0.5, (hi - lo).length());
    let mut p = isodecal::assets_gen::default_project();
    p.model = model.to_string_lossy().into_owned();
    let d = &mut p.decals[0];
    d.image = Some(
        common::repo()
            .join("assets/decal-grid.png")
            .to_string_lossy()
            .into_owned(),
    );
    d.center = (center - view * extent).to_array();
    d.view = view.to_array();
    d.up = [0.0, 1.0, 0.0];
    d.size = [fraction * extent; 2];
    d.network = NetworkSpec::Auto;
    p
}

/// Writes `project` into `dir` (paths absolute) and returns its file.
fn written(dir: &Path, name: &str, project: &Project) -> PathBuf {
    let path = dir.join(format!("{name}.ron"));
    let text = ron::ser::to_string_pretty(project, ron::ser::PrettyConfig::new()).expect("ron");
    std::fs::write(&path, text).expect("write project");
    path
}

struct Case {
    name: &'static str,
    project: PathBuf,
    /// The decal measured (an `auto` one).
    decal: usize,
}

fn cases(dir: &Path) -> Vec<Case> {
    let repo = common::repo();
    let mut glass = isodecal::assets_gen::default_project();
    glass.decals[0].network = NetworkSpec::Auto;
    glass.model = repo.join("assets/wineglass.glb").to_string_lossy().into();
    glass.decals[0].image = Some(repo.join("assets/decal-grid.png").to_string_lossy().into());
    // The glass with a tight angle limit: its sides, where the warp errs most, are faded out,
    // and `auto` must measure only what the limit keeps.
    let mut limited = glass.clone();
    limited.decals[0].angle_limit = Some(40.0);
    let mut cases = vec![
        Case {
            name: "glass, angle limit 40°",
            project: written(dir, "limited", &limited),
            decal: 0,
        },
        Case {
            name: "rock",
            project: repo.join("projects/rock.ron"),
            decal: 0,
        },
        Case {
            name: "terrain",
            project: repo.join("projects/terrain.ron"),
            decal: 0,
        },
        Case {
            name: "wine glass",
            project: written(dir, "glass", &glass),
            decal: 0,
        },
        Case {
            name: "teapot",
            project: repo.join("projects/teapot.ron"),
            decal: 0,
        },
    ];
    for (name, file, fraction) in [("duck", "duck.glb", 0.5), ("can", "can.glb", 0.45)] {
        if let Some(model) = common::shared_model(file) {
            let p = centred_project(&model, DVec3::new(0.0, 0.0, -1.0), fraction);
            cases.push(Case {
                name,
                project: written(dir, name, &p),
                decal: 0,
            });
        }
    }
    cases
}

#[test]
fn auto_meets_the_tolerance_read_back_from_the_written_maps() {
    let dir = tempfile::tempdir().expect("temp dir");
    println!(
        "| model | network | curve length | cells (held) | held texels | report max | read-back max | covered | hidden | auto ms |"
    );
    println!("|---|---|---|---|---|---|---|---|---|---|");
    let mut failures = Vec::new();
    for case in cases(dir.path()) {
        let out = dir
            .path()
            .join(format!("out-{}", case.name.replace(' ', "-")));
        let run = Command::new(env!("CARGO_BIN_EXE_isodecal"))
            .args(["export", case.project.to_str().expect("path"), "--out"])
            .arg(&out)
            .output()
            .expect("runs");
        assert!(
            run.status.success(),
            "{}: {}",
            case.name,
            String::from_utf8_lossy(&run.stderr)
        );
        let report: serde_json::Value =
            serde_json::from_slice(&std::fs::read(out.join("report.json")).expect("report"))
                .expect("json");
        let d = &report["decals"][case.decal];
        let project = isodecal::project::load(&case.project).expect("project");
        let spec = &project.decals[case.decal];
        let frame = Frame::new(&spec.frame_spec()).expect("frame");
        let scene =
            gltf_scene::scene(&Project::resolve(&case.project, &project.model)).expect("model");
        // What `auto` says it reached is what the maps hold (the limits applied).
        let auto_max = d["auto"]["error_max"].as_f64().expect("auto max");
        let maps_max = d["materials"]
            .as_array()
            .expect("materials")
            .iter()
            .filter_map(|m| m["error"]["max"].as_f64())
            .fold(0.0, f64::max);
        if (auto_max - maps_max).abs() > 1e-12 {
            failures.push(format!(
                "{}: auto reports {auto_max:.4e}, its maps {maps_max:.4e}",
                case.name
            ));
        }
        for m in d["materials"].as_array().expect("materials") {
            let reported = m["error"]["max"].as_f64().expect("max");
            let material = m["material_index"].as_u64().expect("index") as u32;
            let map = out.join(m["map"].as_str().expect("map"));
            let back = common::read_back_error(&scene, material, &frame, &map);
            println!(
                "| {} | {} | {:.2} | {} ({}) | {} | {reported:.3e} | {:.3e} | {} | {} | {:.0} |",
                case.name,
                d["network"].as_str().unwrap_or("?"),
                d["curve_length"].as_f64().unwrap_or(0.0),
                d["cells"],
                d["cells_held"],
                m["texels_held"],
                back.max,
                back.covered,
                back.hidden,
                d["auto"]["time_ms"].as_f64().unwrap_or(0.0),
            );
            if d["auto"]["met"] != true {
                failures.push(format!("{}: auto did not meet {TOLERANCE}", case.name));
            }
            if back.max > TOLERANCE + F32_SLACK {
                failures.push(format!("{}: read back {:.3e}", case.name, back.max));
            }
            let ratio = reported / back.max.max(1e-300);
            if !(0.8..=1.25).contains(&ratio) {
                failures.push(format!(
                    "{}: report {reported:.3e} against read-back {:.3e}",
                    case.name, back.max
                ));
            }
            if back.hidden > 0 || back.unmapped > 0 {
                failures.push(format!(
                    "{}: {} hidden, {} unmapped of {} covered",
                    case.name, back.hidden, back.unmapped, back.covered
                ));
            }
        }
    }
    assert!(failures.is_empty(), "{failures:#?}");
}
