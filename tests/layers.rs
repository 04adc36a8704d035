//! The layers point down: each module of `src/` imports only modules of lower layers (and its
//! own), and no source file is longer than the house limit.

mod common;

use std::path::Path;

/// Each top-level module and its layer; a module may use those of a lower or the same number
/// only where they are the same module (storage and engine are both the ground floor and do not
/// use each other but as listed).
const LAYERS: [(&str, u32); 9] = [
    ("engine", 0),
    ("storage", 1),
    ("project", 2),
    ("bake", 3),
    ("export", 4),
    ("render", 4),
    ("assets_gen", 5),
    ("app", 6),
    ("cli", 7),
];

/// The longest a source file may be, in lines.
const MAX_LINES: usize = 700;

fn layer(name: &str) -> Option<u32> {
    LAYERS.iter().find(|(n, _)| *n == name).map(|&(_, l)| l)
}

fn rust_files(dir: &Path, out: &mut Vec<std::path::PathBuf>) {
    for entry in std::fs::read_dir(dir).expect("source folder") {
        let path = entry.expect("entry").path();
        if path.is_dir() {
            rust_files(&path, out);
        } else if path.extension().is_some_and(|e| e == "rs") {
            out.push(path);
        }
    }
}

#[test]
fn modules_import_only_from_layers_below_and_files_stay_short() {
    let src = common::repo().join("src");
    let mut files = Vec::new();
    rust_files(&src, &mut files);
    let mut wrong = Vec::new();
    let mut checked = 0;
    for file in &files {
        let rel = file.strip_prefix(&src).expect("under src");
        let Some(own) = rel.components().next().and_then(|c| c.as_os_str().to_str()) else {
            continue;
        };
        let text = std::fs::read_to_string(file).expect("source");
        let lines = text.lines().count();
        if lines > MAX_LINES {
            wrong.push(format!("{}: {lines} lines", rel.display()));
        }
        let Some(own_layer) = layer(own) else {
            continue;
        };
        checked += 1;
        for (k, _) in text.match_indices("crate::") {
            let used: String = text[k + 7..]
                .chars()
                .take_while(|c| c.is_ascii_alphanumeric() || *c == '_')
                .collect();
            if used == own {
                continue;
            }
            match layer(&used) {
                Some(l) if l < own_layer => {}
                _ => wrong.push(format!("{} uses crate::{used}", rel.display())),
            }
        }
    }
    assert!(checked > 50, "only {checked} files checked");
    assert!(wrong.is_empty(), "{wrong:#?}");
}
