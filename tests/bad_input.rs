//! Bad input gives exit status 2, a one-line message naming what is wrong, no panic and no
//! file written.

mod common;

use std::path::Path;
use std::process::Command;

struct Run {
    status: Option<i32>,
    stderr: String,
    out_exists: bool,
}

fn export(args: &[&str], dir: &Path) -> Run {
    let out = dir.join("out");
    let output = Command::new(env!("CARGO_BIN_EXE_isodecal"))
        .arg("export")
        .args(args)
        .arg("--out")
        .arg(&out)
        .output()
        .expect("runs");
    Run {
        status: output.status.code(),
        stderr: String::from_utf8_lossy(&output.stderr).into_owned(),
        out_exists: out.exists(),
    }
}

fn one_decal(model: &Path, center: &str, view: &str, up: &str, size: &str) -> Vec<String> {
    let decal = common::repo().join("assets/decal-grid.png");
    [
        "--model",
        &model.to_string_lossy(),
        "--decal",
        &decal.to_string_lossy(),
        "--center",
        center,
        "--view",
        view,
        "--up",
        up,
        "--size",
        size,
        "--resolution",
        "128",
    ]
    .iter()
    .map(|s| (*s).to_owned())
    .collect()
}

fn assert_bad(run: &Run, mentions: &str) {
    assert_eq!(run.status, Some(2), "stderr: {}", run.stderr);
    let lines: Vec<&str> = run.stderr.lines().collect();
    assert_eq!(lines.len(), 1, "one line: {:?}", run.stderr);
    assert!(
        run.stderr.to_lowercase().contains(&mentions.to_lowercase()),
        "'{}' should mention '{mentions}'",
        run.stderr
    );
    assert!(!run.stderr.contains("panicked"));
    assert!(!run.out_exists, "nothing may be written");
}

fn check(model: &Path, center: &str, view: &str, up: &str, size: &str, mentions: &str) {
    let dir = tempfile::tempdir().expect("temp dir");
    let args = one_decal(model, center, view, up, size);
    let refs: Vec<&str> = args.iter().map(String::as_str).collect();
    assert_bad(&export(&refs, dir.path()), mentions);
}

fn glass() -> std::path::PathBuf {
    common::repo().join("assets/wineglass.glb")
}

#[test]
fn missing_model() {
    check(
        Path::new("/nonexistent/model.glb"),
        "0,1.35,2",
        "0,0,-1",
        "0,1,0",
        "1,1",
        "model.glb",
    );
}

#[test]
fn corrupt_glb() {
    let dir = tempfile::tempdir().expect("temp dir");
    let bad = dir.path().join("corrupt.glb");
    std::fs::write(&bad, b"glTF\x02\x00\x00\x00garbage that is not a model").expect("write");
    check(&bad, "0,1.35,2", "0,0,-1", "0,1,0", "1,1", "corrupt.glb");
}

#[test]
fn draco_compressed_mesh() {
    let Some(m) = common::shared_model("box-draco.glb") else {
        return;
    };
    check(&m, "0,0,2", "0,0,-1", "0,1,0", "1,1", "extension");
}

#[test]
fn model_without_texture_coordinates() {
    let Some(m) = common::shared_model("box-no-uv.glb") else {
        return;
    };
    check(&m, "0,0,2", "0,0,-1", "0,1,0", "1,1", "texture coordinates");
}

#[test]
fn frame_that_hits_nothing() {
    check(
        &glass(),
        "50,50,2",
        "0,0,-1",
        "0,1,0",
        "1,1",
        "hits nothing",
    );
}

#[test]
fn zero_and_negative_size() {
    check(&glass(), "0,1.35,2", "0,0,-1", "0,1,0", "0,1", "size");
    check(&glass(), "0,1.35,2", "0,0,-1", "0,1,0", "1,-1", "size");
}

#[test]
fn view_parallel_to_up() {
    check(&glass(), "0,1.35,2", "0,-1,0", "0,1,0", "1,1", "parallel");
}

#[test]
fn not_a_number() {
    check(&glass(), "0,NaN,2", "0,0,-1", "0,1,0", "1,1", "--center");
    check(&glass(), "0,1.35,2", "0,0,-1", "0,1,0", "1,x", "--size");
}

#[test]
fn corrupt_decal_image() {
    let dir = tempfile::tempdir().expect("temp dir");
    let bad = dir.path().join("decal.png");
    std::fs::write(&bad, b"\x89PNG\r\n\x1a\nnot really").expect("write");
    let args = [
        "--model",
        &glass().to_string_lossy(),
        "--decal",
        &bad.to_string_lossy(),
        "--center",
        "0,1.35,2",
        "--view",
        "0,0,-1",
        "--up",
        "0,1,0",
        "--size",
        "1,1",
    ]
    .map(|s| s.to_owned());
    let refs: Vec<&str> = args.iter().map(String::as_str).collect();
    assert_bad(&export(&refs, dir.path()), "decal.png");
}

#[test]
fn malformed_project_names_the_file() {
    let dir = tempfile::tempdir().expect("temp dir");
    let p = dir.path().join("broken.ron");
    std::fs::write(&p, "(version: 1, model: \"x.glb\", decals: [ (name: 3) ])").expect("write");
    assert_bad(&export(&[&p.to_string_lossy()], dir.path()), "broken.ron");
}

#[test]
fn unique_layout_naming_a_material_the_model_lost_is_left_out_with_a_warning() {
    let dir = tempfile::tempdir().expect("temp dir");
    let mut args = one_decal(&glass(), "0,1.35,2", "0,0,-1", "0,1,0", "1.1,1.1");
    args.extend(["--unique-layout".to_owned(), "gone".to_owned()]);
    let refs: Vec<&str> = args.iter().map(String::as_str).collect();
    let run = export(&refs, dir.path());
    assert_eq!(run.status, Some(0), "stderr: {}", run.stderr);
    assert!(
        run.stderr.contains("unique_layout[0]") && run.stderr.contains("'gone'"),
        "{}",
        run.stderr
    );
    assert!(run.out_exists, "the rest of the project still exports");
}

/// A one-decal flag given with a project is refused, naming the flag, not ignored with exit 0
/// (`export P.ron --size 1,2` used to write the project's own size).
#[test]
fn one_decal_flags_with_a_project() {
    let dir = tempfile::tempdir().expect("temp dir");
    let project = common::repo().join("projects/wineglass.ron");
    let project = project.to_string_lossy();
    for (flag, value) in [("--size", "1,2"), ("--view", "0,0,1"), ("--network", "4x4")] {
        let run = export(&[&project, flag, value], dir.path());
        assert_bad(&run, flag);
    }
    // What applies to a whole project is still taken.
    let run = export(&[&project, "--tolerance", "0.2%"], dir.path());
    assert_eq!(run.status, Some(0), "{}", run.stderr);
}

/// `--save-project` into a folder that takes no files is refused before the export is written
/// (it used to write `--out` and then fail).
#[test]
fn save_project_where_nothing_can_be_written() {
    let dir = tempfile::tempdir().expect("temp dir");
    let mut args = one_decal(&glass(), "0,1.35,2", "0,0,-1", "0,1,0", "1.1,1.1");
    args.extend([
        "--save-project".to_string(),
        "/proc/isodecal.ron".to_string(),
    ]);
    let args: Vec<&str> = args.iter().map(String::as_str).collect();
    let run = export(&args, dir.path());
    assert_bad(&run, "--save-project");
}

/// `--out` naming a file is bad input (exit 2, naming `--out`), found before the bake, and the
/// file is left as it was.
#[test]
fn out_naming_a_file() {
    let dir = tempfile::tempdir().expect("temp dir");
    let file = dir.path().join("out");
    std::fs::write(&file, b"not a folder").expect("write");
    let args = one_decal(&glass(), "0,1.35,2", "0,0,-1", "0,1,0", "1.1,1.1");
    let args: Vec<&str> = args.iter().map(String::as_str).collect();
    let run = export(&args, dir.path());
    assert_eq!(run.status, Some(2), "{}", run.stderr);
    assert!(run.stderr.contains("--out"), "{}", run.stderr);
    assert_eq!(std::fs::read(&file).expect("read"), b"not a folder");
}
