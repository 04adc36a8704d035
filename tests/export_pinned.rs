//! Exports pinned byte for byte: every example project and the command line's one-decal form
//! write the files whose digests `tests/pinned/export-digests.txt` holds (computed by the
//! export as it stood before the bake layer was split from it). `report.json` is compared
//! without its timings, which vary from run to run.
//!
//! `ISODECAL_PIN_WRITE=1 cargo test --release --test export_pinned` rewrites the file: only do
//! that for a change meant to alter the output, and say so in the commit.

mod common;

use std::collections::BTreeMap;
use std::path::Path;
use std::process::Command;

/// FNV-1a, 64 bits: stable across builds and platforms (std's hasher is not promised to be).
fn digest(bytes: &[u8]) -> String {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for &b in bytes {
        h ^= u64::from(b);
        h = h.wrapping_mul(0x0000_0100_0000_01b3);
    }
    format!("{h:016x}")
}

fn export(case: &str, args: &[&str], out: &Path, digests: &mut BTreeMap<String, String>) {
    let run = Command::new(env!("CARGO_BIN_EXE_isodecal"))
        .arg("export")
        .args(args)
        .arg("--out")
        .arg(out)
        .output()
        .expect("isodecal runs");
    assert!(
        run.status.success(),
        "{case}: {}",
        String::from_utf8_lossy(&run.stderr)
    );
    let mut names: Vec<_> = std::fs::read_dir(out)
        .expect("output folder")
        .map(|e| e.expect("entry").file_name().to_string_lossy().into_owned())
        .collect();
    names.sort();
    for name in names {
        let bytes = std::fs::read(out.join(&name)).expect("file");
        let bytes = if name == "report.json" {
            common::report_without_timings(&bytes)
        } else {
            bytes
        };
        digests.insert(format!("{case}/{name}"), digest(&bytes));
    }
}

#[test]
fn every_example_export_keeps_its_bytes() {
    let repo = common::repo();
    let dir = tempfile::tempdir().expect("temp dir");
    let path = |rel: &str| repo.join(rel).to_string_lossy().into_owned();
    let mut digests = BTreeMap::new();
    let cases: [(&str, Vec<String>); 4] = [
        ("wineglass", vec![path("projects/wineglass.ron")]),
        (
            "teapot-glb",
            vec![path("projects/teapot.ron"), "--glb".into()],
        ),
        (
            "flags-4x32-error-map",
            [
                "--model",
                &path("assets/wineglass.glb"),
                "--decal",
                &path("assets/decal-grid.png"),
                "--center",
                "0,1.35,2",
                "--view=0,0,-1",
                "--up",
                "0,1,0",
                "--size",
                "1.1,1.1",
                "--network",
                "4x32",
                "--resolution",
                "512",
                "--error-map",
            ]
            .map(String::from)
            .to_vec(),
        ),
        (
            "flags-exact-limits",
            [
                "--model",
                &path("assets/teapot.glb"),
                "--decal",
                &path("assets/decal-grid.png"),
                "--center",
                "-0.8,1.2,6",
                "--view=0,0,-1",
                "--up",
                "0,1,0",
                "--size",
                "1.4,1.4",
                "--method",
                "exact",
                "--depth-range",
                "0.6",
                "--angle-limit",
                "75",
                "--resolution",
                "512",
            ]
            .map(String::from)
            .to_vec(),
        ),
    ];
    for (case, args) in &cases {
        let out = dir.path().join(case);
        let args: Vec<&str> = args.iter().map(String::as_str).collect();
        export(case, &args, &out, &mut digests);
    }
    let text: String = digests.iter().map(|(k, v)| format!("{k} {v}\n")).collect();
    let pinned = repo.join("tests/pinned/export-digests.txt");
    if std::env::var_os("ISODECAL_PIN_WRITE").is_some() {
        std::fs::create_dir_all(pinned.parent().expect("folder")).expect("folder");
        std::fs::write(&pinned, &text).expect("write digests");
        return;
    }
    let expected = std::fs::read_to_string(&pinned).expect("tests/pinned/export-digests.txt");
    assert_eq!(
        text, expected,
        "the exports' bytes changed (left: now, right: pinned)"
    );
}
