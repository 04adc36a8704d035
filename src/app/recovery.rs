//! Unsaved work kept across a crash: while the project has unsaved changes, it is written every
//! [`AUTOSAVE_EVERY`] to a recovery file of its own (outside the user's folders, atomically);
//! a clean save or a discard removes it; the next start on the project offers it back.

use std::path::{Path, PathBuf};
use std::time::{Duration, Instant, SystemTime};

use serde::{Deserialize, Serialize};

use crate::engine::import::files::read_regular_file_within;
use crate::project::Project;

/// The largest recovery file read back (a project is a few kilobytes).
const MAX_RECOVERY_BYTES: u64 = 16 << 20;
/// How often unsaved changes are written to the recovery file.
pub const AUTOSAVE_EVERY: Duration = Duration::from_secs(20);

/// What a recovery file holds.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Recovered {
    /// The project file the changes belong to.
    pub project_path: PathBuf,
    /// The project with the unsaved changes (paths relative to `project_path`, as saved).
    pub project: Project,
    /// When it was written, seconds since the Unix epoch.
    pub written_at: u64,
}

/// The recovery files of one user, and the autosave clock.
pub struct Recovery {
    folder: Option<PathBuf>,
    last_written: Option<(Instant, Project)>,
}

/// Where recovery files live by default: the user's state folder.
fn default_folder() -> Option<PathBuf> {
    let base = std::env::var_os("XDG_STATE_HOME")
        .map(PathBuf::from)
        .or_else(|| std::env::var_os("HOME").map(|h| PathBuf::from(h).join(".local/state")))?;
    Some(base.join("isodecal").join("recovery"))
}

/// A file name for a project's recovery, from its absolute path (FNV-1a: stable across runs).
fn file_name(project_path: &Path) -> String {
    let abs = std::path::absolute(project_path).unwrap_or_else(|_| project_path.to_owned());
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for b in abs.to_string_lossy().bytes() {
        h ^= u64::from(b);
        h = h.wrapping_mul(0x0000_0100_0000_01b3);
    }
    let stem = project_path
        .file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_default();
    format!("{}-{h:016x}.ron", crate::export::file_safe(&stem))
}

impl Recovery {
    /// Recovery files in `folder`, or in the user's state folder; `None` turns them off.
    pub fn new(folder: Option<PathBuf>) -> Self {
        Self {
            folder,
            last_written: None,
        }
    }

    /// Recovery files in the user's state folder.
    pub fn in_state_folder() -> Self {
        Self::new(default_folder())
    }

    fn path(&self, project_path: &Path) -> Option<PathBuf> {
        Some(self.folder.as_ref()?.join(file_name(project_path)))
    }

    /// The unsaved changes of `project_path` from an earlier run, when they differ from `on_disk`.
    pub fn offer(&self, project_path: &Path, on_disk: &Project) -> Option<Recovered> {
        // Read only as a regular file of a sane size: a FIFO there hung the editor at start.
        let bytes = read_regular_file_within(&self.path(project_path)?, MAX_RECOVERY_BYTES).ok()?;
        let text = String::from_utf8(bytes).ok()?;
        let r: Recovered = ron::from_str(&text).ok()?;
        let same_file =
            std::path::absolute(&r.project_path).ok() == std::path::absolute(project_path).ok();
        (same_file && r.project != *on_disk).then_some(r)
    }

    /// Writes `project` as the unsaved state of `project_path` when [`AUTOSAVE_EVERY`] passed
    /// since the last write and it changed since; true when it wrote.
    pub fn autosave(&mut self, project_path: &Path, project: &Project, now: Instant) -> bool {
        let due = self
            .last_written
            .as_ref()
            .is_none_or(|(at, p)| now.duration_since(*at) >= AUTOSAVE_EVERY && p != project);
        if !due {
            return false;
        }
        self.write(project_path, project);
        self.last_written = Some((now, project.clone()));
        true
    }

    /// Writes the recovery file now (best effort: a recovery that cannot be written must not
    /// stop the editing).
    pub fn write(&self, project_path: &Path, project: &Project) {
        let Some(path) = self.path(project_path) else {
            return;
        };
        let written_at = SystemTime::now()
            .duration_since(SystemTime::UNIX_EPOCH)
            .map_or(0, |d| d.as_secs());
        let r = Recovered {
            project_path: std::path::absolute(project_path)
                .unwrap_or_else(|_| project_path.to_owned()),
            project: project.clone(),
            written_at,
        };
        let Ok(text) = ron::ser::to_string_pretty(&r, ron::ser::PrettyConfig::new()) else {
            return;
        };
        if let Some(dir) = path.parent() {
            std::fs::create_dir_all(dir).ok();
        }
        crate::storage::atomic_write(&path, text.as_bytes()).ok();
    }

    /// The project was saved or its changes discarded: nothing to recover.
    pub fn clear(&mut self, project_path: &Path) {
        self.last_written = None;
        if let Some(path) = self.path(project_path) {
            std::fs::remove_file(path).ok();
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn unsaved_changes_are_written_on_the_clock_and_offered_back() {
        let dir = tempfile::tempdir().expect("temp dir");
        let mut r = Recovery::new(Some(dir.path().join("recovery")));
        let path = dir.path().join("p.ron");
        let on_disk = crate::assets_gen::default_project();
        let mut edited = on_disk.clone();
        edited.decals[0].opacity = 0.5;
        let t0 = Instant::now();
        assert!(
            r.autosave(&path, &edited, t0),
            "the first change is written at once"
        );
        edited.decals[0].opacity = 0.25;
        assert!(!r.autosave(&path, &edited, t0 + Duration::from_secs(1)));
        assert!(r.autosave(&path, &edited, t0 + AUTOSAVE_EVERY));
        let offered = r.offer(&path, &on_disk).expect("offered");
        assert_eq!(offered.project, edited);
        assert!(
            r.offer(&path, &edited).is_none(),
            "nothing to offer when the file has it"
        );
        assert!(r.offer(&dir.path().join("other.ron"), &on_disk).is_none());
        r.clear(&path);
        assert!(r.offer(&path, &on_disk).is_none());
    }

    #[cfg(unix)]
    #[test]
    fn a_recovery_file_that_is_a_fifo_is_passed_over_not_read() {
        let dir = tempfile::tempdir().expect("temp dir");
        let r = Recovery::new(Some(dir.path().to_owned()));
        let project = dir.path().join("p.ron");
        let fifo = r.path(&project).expect("a recovery path");
        let made = std::process::Command::new("mkfifo").arg(&fifo).status();
        if !made.is_ok_and(|s| s.success()) {
            eprintln!("skipped: mkfifo is missing");
            return;
        }
        let started = Instant::now();
        assert!(
            r.offer(&project, &crate::assets_gen::default_project())
                .is_none()
        );
        assert!(started.elapsed() < Duration::from_secs(5));
    }
}
