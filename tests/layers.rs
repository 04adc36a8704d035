//! The layers point down: each module of `src/` imports only modules of lower layers (and its
//! own), no two source files name each other (a module and its parent aside), and no source file
//! is longer than the house limit.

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
const MAX_LINES: usize = 600;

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

/// The module path of a source file (`engine/scene/tangents.rs` → `["engine", "scene",
/// "tangents"]`; a `mod.rs` is its folder's module).
fn module_of(rel: &Path) -> Vec<String> {
    let mut parts: Vec<String> = rel
        .with_extension("")
        .components()
        .map(|c| c.as_os_str().to_string_lossy().into_owned())
        .collect();
    if parts
        .last()
        .is_some_and(|p| p == "mod" || p == "lib" || p == "main")
    {
        parts.pop();
    }
    parts
}

/// The source file that defines module `path`, if it is a file of its own.
fn file_of(src: &Path, path: &[String]) -> Option<std::path::PathBuf> {
    let base = path.iter().fold(src.to_path_buf(), |p, c| p.join(c));
    [base.with_extension("rs"), base.join("mod.rs")]
        .into_iter()
        .find(|f| !path.is_empty() && f.is_file())
}

/// The text of a file without comments and without its inline test module (tests reach
/// anywhere).
fn code_of(text: &str) -> String {
    let code: String = text
        .lines()
        .map(|l| l.split("//").next().unwrap_or(""))
        .collect::<Vec<_>>()
        .join("\n");
    match code.find("#[cfg(test)]\nmod tests") {
        Some(k) => code[..k].to_string(),
        None => code,
    }
}

/// The files a source file names through `crate::` or `super::` paths (groups `a::{b, c}`
/// taken apart), resolved to the deepest module that is a file.
fn files_named(
    src: &Path,
    rel: &Path,
    code: &str,
) -> std::collections::BTreeSet<std::path::PathBuf> {
    let here = module_of(rel);
    let ident = |c: char| c.is_ascii_alphanumeric() || c == '_' || c == ':';
    let mut paths = Vec::new();
    for start in ["crate::", "super::"] {
        for (k, _) in code.match_indices(start) {
            if k > 0
                && code[..k].ends_with(|c: char| c.is_ascii_alphanumeric() || c == '_' || c == ':')
            {
                continue;
            }
            let path: String = code[k..].chars().take_while(|&c| ident(c)).collect();
            let rest = &code[k + path.len()..];
            if path.ends_with("::") && rest.starts_with('{') {
                let body = &rest[1..rest.find('}').unwrap_or(rest.len())];
                for item in body.split(',') {
                    let item: String = item.trim().chars().take_while(|&c| ident(c)).collect();
                    paths.push(format!("{path}{item}"));
                }
            } else {
                paths.push(path);
            }
        }
    }
    let mut out = std::collections::BTreeSet::new();
    for path in paths {
        let segs: Vec<&str> = path.split("::").filter(|p| !p.is_empty()).collect();
        let (mut base, mut i) = if segs.first() == Some(&"crate") {
            (Vec::new(), 1)
        } else {
            (here.clone(), 0)
        };
        while segs.get(i) == Some(&"super") {
            base.pop();
            i += 1;
        }
        let mut best = None;
        for k in i + 1..=segs.len() {
            let mut m = base.clone();
            m.extend(segs[i..k].iter().map(|s| s.to_string()));
            if let Some(f) = file_of(src, &m) {
                best = Some(f);
            }
        }
        if let Some(f) = best.filter(|f| f != &src.join(rel)) {
            out.insert(f);
        }
    }
    out
}

#[test]
fn no_two_source_files_import_each_other() {
    let src = common::repo().join("src");
    let mut files = Vec::new();
    rust_files(&src, &mut files);
    let named: std::collections::BTreeMap<_, _> = files
        .iter()
        .map(|f| {
            let rel = f.strip_prefix(&src).expect("under src");
            let text = std::fs::read_to_string(f).expect("source");
            (f.clone(), files_named(&src, rel, &code_of(&text)))
        })
        .collect();
    let mut pairs = Vec::new();
    let mut edges = 0;
    for (a, outs) in &named {
        edges += outs.len();
        for b in outs {
            let (ma, mb) = (
                module_of(a.strip_prefix(&src).expect("src")),
                module_of(b.strip_prefix(&src).expect("src")),
            );
            let related = ma.starts_with(&mb) || mb.starts_with(&ma);
            if a < b && !related && named.get(b).is_some_and(|o| o.contains(a)) {
                pairs.push(format!("{} <-> {}", ma.join("/"), mb.join("/")));
            }
        }
    }
    // The check reads real imports: hundreds of them, or it parses nothing.
    assert!(edges > 300, "only {edges} imports found");
    assert!(pairs.is_empty(), "files that import each other: {pairs:#?}");
}
