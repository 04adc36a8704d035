//! The recent projects, remembered across sessions (best effort: a list that cannot be read or
//! written is simply empty).

use std::path::{Path, PathBuf};

/// How many projects are remembered.
const KEPT: usize = 8;

/// The recent projects, newest first.
#[derive(Default)]
pub struct RecentFiles {
    /// The projects.
    pub paths: Vec<PathBuf>,
}

/// Where the list lives.
fn list_file() -> Option<PathBuf> {
    let base = std::env::var_os("XDG_CONFIG_HOME")
        .map(PathBuf::from)
        .or_else(|| std::env::var_os("HOME").map(|h| PathBuf::from(h).join(".config")))?;
    Some(base.join("isodecal").join("recent-projects"))
}

impl RecentFiles {
    /// The list as last saved.
    pub fn load() -> Self {
        let paths = list_file()
            .and_then(|f| std::fs::read_to_string(f).ok())
            .map_or_else(Vec::new, |t| t.lines().map(PathBuf::from).collect());
        Self { paths }
    }

    /// Puts `path` first and saves the list.
    pub fn remember(&mut self, path: &Path) {
        let path = std::path::absolute(path).unwrap_or_else(|_| path.to_owned());
        self.paths.retain(|p| *p != path);
        self.paths.insert(0, path);
        self.paths.truncate(KEPT);
        if let Some(f) = list_file() {
            let text: Vec<String> = self
                .paths
                .iter()
                .map(|p| p.to_string_lossy().into_owned())
                .collect();
            if let Some(dir) = f.parent() {
                std::fs::create_dir_all(dir).ok();
            }
            crate::storage::atomic_write(&f, text.join("\n").as_bytes()).ok();
        }
    }
}
