//! What an export writes into its folder: names that meet once made file-safe are told apart,
//! a name taken by a folder or an input of the export stops it before anything is written, and
//! nothing of a failed export (file or temporary) is left.

mod common;

use std::path::Path;
use std::process::Command;

fn listing(dir: &Path) -> Vec<String> {
    let mut names: Vec<String> = std::fs::read_dir(dir)
        .map(|d| {
            d.map(|e| e.expect("entry").file_name().to_string_lossy().into_owned())
                .collect()
        })
        .unwrap_or_default();
    names.sort();
    names
}

fn isodecal(args: &[&std::ffi::OsStr]) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_isodecal"))
        .args(args)
        .output()
        .expect("runs")
}

/// `isodecal export PROJECT --out OUT`.
fn export_into(project: &Path, out: &Path) -> std::process::Output {
    isodecal(&[
        "export".as_ref(),
        project.as_os_str(),
        "--out".as_ref(),
        out.as_os_str(),
    ])
}

/// The teapot project in `dir` with its decals renamed, paths made absolute.
fn teapot_named(dir: &Path, names: [&str; 3]) -> std::path::PathBuf {
    let repo = common::repo();
    let path = repo.join("projects/teapot.ron");
    let mut project = isodecal::project::load(&path).expect("project");
    project.model = repo.join("assets/teapot.glb").display().to_string();
    for (d, name) in project.decals.iter_mut().zip(names) {
        d.name = name.into();
        d.image = Some(repo.join("assets/decal-grid.png").display().to_string());
        d.network = isodecal::engine::network::NetworkSpec::DEFAULT;
    }
    project.resolution = 256;
    let out = dir.join("named.ron");
    isodecal::project::save(&project, &out).expect("save");
    out
}

#[test]
fn decal_names_that_meet_once_file_safe_get_files_of_their_own() {
    let dir = tempfile::tempdir().expect("temp dir");
    let project = teapot_named(dir.path(), ["a b", "a_b", "a/b"]);
    let out = dir.path().join("out");
    let run = export_into(&project, &out);
    assert!(
        run.status.success(),
        "{}",
        String::from_utf8_lossy(&run.stderr)
    );
    let files = listing(&out);
    let report: serde_json::Value =
        serde_json::from_slice(&std::fs::read(out.join("report.json")).expect("report"))
            .expect("json");
    let mut maps: Vec<String> = report["decals"]
        .as_array()
        .expect("decals")
        .iter()
        .flat_map(|d| d["materials"].as_array().expect("materials").iter())
        .map(|m| m["map"].as_str().expect("map").to_owned())
        .collect();
    maps.sort();
    let distinct: std::collections::BTreeSet<&String> = maps.iter().collect();
    assert_eq!(distinct.len(), maps.len(), "{maps:?}");
    for m in &maps {
        assert!(files.contains(m), "{m} not written: {files:?}");
    }
    assert!(files.iter().all(|f| !f.starts_with('.')), "{files:?}");
}

#[test]
fn a_name_taken_by_a_folder_or_an_input_stops_the_export_untouched() {
    let dir = tempfile::tempdir().expect("temp dir");
    let project = teapot_named(dir.path(), ["emblem", "lid", "glaze"]);
    let out = dir.path().join("out");
    std::fs::create_dir_all(out.join("porcelain.png")).expect("a folder in the way");
    std::fs::write(out.join("notes.txt"), "mine").expect("user file");
    let before = listing(&out);
    let run = export_into(&project, &out);
    let stderr = String::from_utf8_lossy(&run.stderr);
    // The input's fault, not the system's: exit 2, as for any bad input.
    assert_eq!(run.status.code(), Some(2), "{stderr}");
    assert!(
        stderr.contains("porcelain.png") && stderr.contains("folder"),
        "{stderr}"
    );
    assert_eq!(listing(&out), before, "the folder changed");

    // Exporting model.glb beside the model it reads would replace its own source.
    let model_dir = dir.path().join("model");
    std::fs::create_dir(&model_dir).expect("folder");
    let model = model_dir.join("model.glb");
    std::fs::copy(common::repo().join("assets/teapot.glb"), &model).expect("copy");
    let source = std::fs::read(&model).expect("model");
    let decal = common::repo().join("assets/decal-grid.png");
    let args: Vec<&std::ffi::OsStr> = vec![
        "export".as_ref(),
        "--model".as_ref(),
        model.as_os_str(),
        "--decal".as_ref(),
        decal.as_os_str(),
        "--center".as_ref(),
        "-0.8,1.2,6".as_ref(),
        "--view=0,0,-1".as_ref(),
        "--up".as_ref(),
        "0,1,0".as_ref(),
        "--size".as_ref(),
        "1.4,1.4".as_ref(),
        "--resolution".as_ref(),
        "128".as_ref(),
        "--glb".as_ref(),
        "--out".as_ref(),
        model_dir.as_os_str(),
    ];
    let run = isodecal(&args);
    let stderr = String::from_utf8_lossy(&run.stderr);
    assert_eq!(run.status.code(), Some(2), "{stderr}");
    assert!(
        stderr.contains("model.glb") && stderr.contains("input"),
        "{stderr}"
    );
    assert_eq!(std::fs::read(&model).expect("model"), source);
    assert_eq!(listing(&model_dir), vec!["model.glb".to_string()]);
}

fn snapshot(dir: &Path) -> Vec<(String, Vec<u8>)> {
    listing(dir)
        .into_iter()
        .map(|n| {
            let bytes = std::fs::read(dir.join(&n)).unwrap_or_default();
            (n, bytes)
        })
        .collect()
}

/// A folder's files with `report.json`'s wall times taken out (they differ from run to run).
fn comparable(mut files: Vec<(String, Vec<u8>)>) -> Vec<(String, Vec<u8>)> {
    for (name, bytes) in &mut files {
        if name == "report.json" {
            *bytes = common::report_without_timings(bytes);
        }
    }
    files
}

/// Waits until the export `child` into `out` writes: its staging folder (beside `out`) or a
/// temporary (in it) appears.
fn wait_for_write_phase(out: &Path, child: &std::process::Child) {
    let parent = out.parent().expect("parent");
    let mark = format!("{}{}-", isodecal::storage::STAGE_MARK, child.id());
    let start = std::time::Instant::now();
    loop {
        let staging = listing(parent).iter().any(|n| n.contains(&mark));
        let temporary = listing(out)
            .iter()
            .any(|n| n.contains(isodecal::storage::TEMP_MARK));
        if staging || temporary {
            return;
        }
        assert!(
            start.elapsed() < std::time::Duration::from_secs(120),
            "no write phase"
        );
        std::thread::sleep(std::time::Duration::from_millis(2));
    }
}

#[test]
fn kill_9_at_any_moment_of_the_write_leaves_the_old_set_or_the_new() {
    let dir = tempfile::tempdir().expect("temp dir");
    // Two projects whose exports differ in every file; each try exports the one the folder
    // does not hold, and is killed at a moment of its write phase.
    let a = teapot_named(dir.path(), ["emblem", "lid", "glaze"]);
    let b = dir.path().join("moved.ron");
    let mut moved = isodecal::project::load(&a).expect("project");
    moved.decals[0].center[0] += 0.1;
    isodecal::project::save(&moved, &b).expect("save");
    let sets: Vec<Vec<(String, Vec<u8>)>> = [&a, &b]
        .iter()
        .enumerate()
        .map(|(i, p)| {
            let out = dir.path().join(format!("reference-{i}"));
            assert!(export_into(p, &out).status.success());
            comparable(snapshot(&out))
        })
        .collect();
    assert_ne!(sets[0], sets[1]);
    let out = dir.path().join("out");
    assert!(export_into(&a, &out).status.success());
    let mut holds = 0;
    let mut outcomes = [0usize; 2];
    // The write phase lasts about 5 files × 120 ms here; the kills fall before, inside and
    // after the swap.
    for (k, delay_ms) in [0u64, 60, 150, 280, 400, 520, 640, 760, 900]
        .into_iter()
        .enumerate()
    {
        let next = 1 - holds;
        let mut child = Command::new(env!("CARGO_BIN_EXE_isodecal"))
            .arg("export")
            .arg([&a, &b][next])
            .arg("--out")
            .arg(&out)
            .env("ISODECAL_TEST_WRITE_DELAY_MS", "120")
            .stderr(std::process::Stdio::null())
            .spawn()
            .expect("starts");
        wait_for_write_phase(&out, &child);
        std::thread::sleep(std::time::Duration::from_millis(delay_ms));
        child.kill().expect("kill -9");
        child.wait().expect("ends");
        let now = comparable(snapshot(&out));
        let which = sets.iter().position(|s| *s == now);
        let Some(which) = which else {
            panic!(
                "try {k} (kill after {delay_ms} ms) left a mixed folder: {:?}",
                listing(&out)
            );
        };
        outcomes[usize::from(which == next)] += 1;
        holds = which;
    }
    println!(
        "kills leaving the old set: {}, the new set: {}",
        outcomes[0], outcomes[1]
    );
    assert!(outcomes[0] > 0 && outcomes[1] > 0, "{outcomes:?}");
    // The staging folder a kill may leave beside `out` goes with the next export.
    assert!(export_into(&a, &out).status.success());
    assert_eq!(comparable(snapshot(&out)), sets[0]);
    let leftovers: Vec<String> = listing(dir.path())
        .into_iter()
        .filter(|n| n.contains(isodecal::storage::STAGE_MARK))
        .collect();
    assert!(leftovers.is_empty(), "{leftovers:?}");
}

#[test]
fn an_interrupt_while_writing_leaves_the_folder_as_it_was() {
    let dir = tempfile::tempdir().expect("temp dir");
    let project = teapot_named(dir.path(), ["emblem", "lid", "glaze"]);
    let out = dir.path().join("out");
    let first = export_into(&project, &out);
    assert!(
        first.status.success(),
        "{}",
        String::from_utf8_lossy(&first.stderr)
    );
    let before = snapshot(&out);
    // The same project moved: every file would change.
    let mut moved = isodecal::project::load(&project).expect("project");
    moved.decals[0].center[0] += 0.1;
    isodecal::project::save(&moved, &project).expect("save");
    let mut child = Command::new(env!("CARGO_BIN_EXE_isodecal"))
        .arg("export")
        .arg(&project)
        .arg("--out")
        .arg(&out)
        .env("ISODECAL_TEST_WRITE_DELAY_MS", "400")
        .stderr(std::process::Stdio::piped())
        .spawn()
        .expect("starts");
    wait_for_write_phase(&out, &child);
    let term = Command::new("kill")
        .args(["-TERM", &child.id().to_string()])
        .status()
        .expect("kill");
    assert!(term.success());
    let status = child.wait().expect("ends");
    assert_eq!(status.code(), Some(130));
    assert_eq!(snapshot(&out), before, "the folder changed");
}

#[test]
fn names_longer_than_a_file_name_may_be_still_export() {
    let dir = tempfile::tempdir().expect("temp dir");
    let long = "ü".repeat(150) + &"n".repeat(300);
    let project = teapot_named(dir.path(), [long.as_str(), long.as_str(), "glaze"]);
    let out = dir.path().join("out");
    let run = export_into(&project, &out);
    assert!(
        run.status.success(),
        "{}",
        String::from_utf8_lossy(&run.stderr)
    );
    let files = listing(&out);
    assert!(files.iter().all(|f| f.len() <= 255), "{files:?}");
    assert_eq!(
        files.iter().filter(|f| f.ends_with(".map.exr")).count(),
        3,
        "{files:?}"
    );
}

#[test]
fn an_export_into_the_working_folder_keeps_what_is_written_after_it() {
    let dir = tempfile::tempdir().expect("temp dir");
    let out = dir.path().join("out");
    std::fs::create_dir(&out).expect("folder");
    let repo = common::repo();
    let run = Command::new(env!("CARGO_BIN_EXE_isodecal"))
        .current_dir(&out)
        .args(["export", "--model"])
        .arg(repo.join("assets/teapot.glb"))
        .arg("--decal")
        .arg(repo.join("assets/decal-grid.png"))
        .args([
            "--center",
            "-0.8,1.2,6",
            "--view=0,0,-1",
            "--up",
            "0,1,0",
            "--size",
            "1.4,1.4",
        ])
        .args([
            "--resolution",
            "128",
            "--save-project",
            "p.ron",
            "--out",
            ".",
        ])
        .output()
        .expect("runs");
    assert!(
        run.status.success(),
        "{}",
        String::from_utf8_lossy(&run.stderr)
    );
    // The project saved after the export, by a path relative to the working folder.
    let files = listing(&out);
    assert!(files.contains(&"p.ron".to_string()), "{files:?}");
    assert!(files.contains(&"report.json".to_string()), "{files:?}");
}

#[test]
fn files_an_earlier_export_left_are_named_and_kept() {
    // The teapot's decals renamed: the first export's per-decal maps are not the second's.
    let dir = tempfile::tempdir().expect("temp dir");
    let out = dir.path().join("out");
    let first = teapot_named(dir.path(), ["one", "two", "three"]);
    assert!(export_into(&first, &out).status.success());
    let before = listing(&out);
    let second = teapot_named(dir.path(), ["four", "five", "six"]);
    let run = export_into(&second, &out);
    let stderr = String::from_utf8_lossy(&run.stderr);
    assert!(run.status.success(), "{stderr}");
    let stale: Vec<&String> = before.iter().filter(|f| f.contains(".one.")).collect();
    assert!(!stale.is_empty(), "{before:?}");
    assert!(
        stderr.contains("note:") && stderr.contains("3 file(s) this export did not write"),
        "{stderr}"
    );
    for f in stale {
        assert!(
            stderr.contains(f.as_str()) && out.join(f).is_file(),
            "{f}: {stderr}"
        );
    }
    // They stay named on every later export; a fresh folder gets no note.
    let again = export_into(&second, &out);
    let stderr = String::from_utf8_lossy(&again.stderr);
    assert!(
        stderr.contains("3 file(s)"),
        "the old maps are still there: {stderr}"
    );
    let fresh = dir.path().join("fresh");
    let clean = export_into(&second, &fresh);
    assert!(!String::from_utf8_lossy(&clean.stderr).contains("note:"));
}
