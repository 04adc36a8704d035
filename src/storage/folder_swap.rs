//! A set of files put into a folder at one instant, so that even `kill -9` cannot leave half of
//! them: the folder's next state is built in a fresh sibling (the files it keeps hard-linked,
//! the new ones written and synced), the two folders are exchanged by one
//! `renameat2(RENAME_EXCHANGE)`, and the old state, now in the sibling, is removed. A kill at any
//! moment leaves the folder as it was or as the export made it; the sibling it may leave behind
//! is recognised by its name and removed by the next export into that folder.
//!
//! Linux only. Where the folder cannot be staged (it holds a subfolder, it is someone else's or
//! the process's working folder, the file system links or exchanges nothing) nothing is changed
//! and the caller renames file by file instead.

use std::io::Write as _;
use std::path::{Path, PathBuf};
use std::time::SystemTime;

use super::write_control::{STALE_AFTER, interrupted, test_delay, write_error};
use crate::engine::error::Result;

/// What the name of every staging folder holds, followed by the process id that made it.
pub const STAGE_MARK: &str = ".isodecal-stage-";

/// Whether the files went in by a swap (`true`), or the folder cannot be staged and is
/// untouched (`false`).
///
/// # Errors
/// [`crate::engine::Error::Write`] when writing the staged files fails or an interrupt asked the
/// write to stop; the folder is then as it was.
pub fn write_swapped(dir: &Path, files: &[(String, Vec<u8>)]) -> Result<bool> {
    let Some(target) = Target::of(dir) else {
        return Ok(false);
    };
    // The process's own working folder stays the folder it names: what it writes after the
    // export by a relative path (`--save-project p.ron --out .`) must not land in the old one.
    let cwd = std::env::current_dir().and_then(std::fs::canonicalize);
    if cwd.is_ok_and(|c| c == target.path) {
        return Ok(false);
    }
    target.remove_stale_stages();
    let Some(kept) = target.kept_entries(files) else {
        return Ok(false);
    };
    let Ok(stage) = target.new_stage() else {
        return Ok(false);
    };
    for name in &kept {
        if std::fs::hard_link(target.path.join(name), stage.path().join(name)).is_err() {
            return Ok(false);
        }
    }
    for (name, bytes) in files {
        interrupted(dir)?;
        write_new(&stage.path().join(name), &target.path.join(name), bytes)
            .map_err(|e| write_error(&dir.join(name), e))?;
        test_delay();
    }
    sync_dir(stage.path());
    interrupted(dir)?;
    if !exchange(stage.path(), &target.path) {
        return Ok(false);
    }
    // The stage now holds the folder's old state; dropping it removes that.
    drop(stage);
    sync_dir(&target.parent);
    Ok(true)
}

/// The folder to swap, by its real path.
struct Target {
    path: PathBuf,
    parent: PathBuf,
    name: String,
}

impl Target {
    fn of(dir: &Path) -> Option<Self> {
        let path = std::fs::canonicalize(dir).ok()?;
        let parent = path.parent()?.to_owned();
        let name = path.file_name()?.to_str()?.to_owned();
        Some(Self { path, parent, name })
    }

    /// The folder's entries that stay (those not replaced); `None` when one
    /// cannot be linked into a stage (a subfolder, a device) or the folder is another user's.
    fn kept_entries(&self, files: &[(String, Vec<u8>)]) -> Option<Vec<std::ffi::OsString>> {
        use std::os::unix::fs::MetadataExt as _;
        let own = std::fs::metadata(&self.path).ok()?;
        if own.uid() != rustix::process::geteuid().as_raw() {
            return None;
        }
        let mut kept = Vec::new();
        for entry in std::fs::read_dir(&self.path).ok()? {
            let entry = entry.ok()?;
            let name = entry.file_name();
            let replaced = files.iter().any(|(n, _)| name == n.as_str());
            let kind = entry.file_type().ok()?;
            if replaced && (kind.is_file() || kind.is_symlink()) {
                continue;
            }
            if !(kind.is_file() || kind.is_symlink()) {
                return None;
            }
            // Another run's temporaries too: its renames must still find them.
            kept.push(name);
        }
        Some(kept)
    }

    /// A fresh, empty sibling with the folder's permissions.
    fn new_stage(&self) -> std::io::Result<tempfile::TempDir> {
        use std::os::unix::fs::PermissionsExt as _;
        let prefix = format!(".{}{STAGE_MARK}{}-", self.name, std::process::id());
        let stage = tempfile::Builder::new()
            .prefix(&prefix)
            .tempdir_in(&self.parent)?;
        let mode = std::fs::metadata(&self.path)?.permissions().mode() & 0o7777;
        std::fs::set_permissions(stage.path(), std::fs::Permissions::from_mode(mode))?;
        Ok(stage)
    }

    /// Removes the stages of earlier runs that were killed: their process is gone, or they are
    /// older than any export takes.
    fn remove_stale_stages(&self) {
        let Ok(entries) = std::fs::read_dir(&self.parent) else {
            return;
        };
        let prefix = format!(".{}{STAGE_MARK}", self.name);
        for entry in entries.flatten() {
            let name = entry.file_name().to_string_lossy().into_owned();
            let Some(rest) = name.strip_prefix(&prefix) else {
                continue;
            };
            let pid = rest.split('-').next().and_then(|p| p.parse::<u32>().ok());
            let alive = pid.is_some_and(|p| Path::new(&format!("/proc/{p}")).exists());
            let old = entry
                .metadata()
                .ok()
                .and_then(|m| m.modified().ok())
                .and_then(|m| SystemTime::now().duration_since(m).ok())
                .is_some_and(|age| age > STALE_AFTER);
            let is_dir = entry.file_type().is_ok_and(|t| t.is_dir());
            if is_dir && (!alive || old) {
                std::fs::remove_dir_all(entry.path()).ok();
            }
        }
    }
}

/// Writes `bytes` to the new file `path` in the stage, with the permissions of the file it
/// replaces (`previous`) or those any new file gets.
fn write_new(path: &Path, previous: &Path, bytes: &[u8]) -> std::io::Result<()> {
    use std::os::unix::fs::{OpenOptionsExt as _, PermissionsExt as _};
    let mut options = std::fs::File::options();
    options.write(true).create_new(true);
    if let Ok(m) = std::fs::metadata(previous) {
        options.mode(m.permissions().mode() & 0o777);
    }
    let mut file = options.open(path)?;
    file.write_all(bytes)?;
    file.sync_all()
}

fn sync_dir(dir: &Path) {
    if let Ok(d) = std::fs::File::open(dir) {
        d.sync_all().ok();
    }
}

/// Exchanges two folders of one file system in one step; `false` where that is not possible.
fn exchange(a: &Path, b: &Path) -> bool {
    use rustix::fs::{CWD, RenameFlags, renameat_with};
    renameat_with(CWD, a, CWD, b, RenameFlags::EXCHANGE).is_ok()
}
