//! Writes that never leave a half-written file: each file is written to a temporary beside its
//! target (an unpredictable name, created exclusively, so a planted file or symlink is never
//! followed), synced, then renamed over the target. A set of files goes in all together or not
//! at all: names are checked before anything is written, files they replace are kept aside until
//! every rename succeeded and put back if one fails.

use std::io::Write as _;
use std::path::{Path, PathBuf};
use std::time::SystemTime;

use tempfile::NamedTempFile;

use crate::engine::error::{Error, Result};

use super::write_control::{STALE_AFTER, Writing, interrupted, test_delay, write_error};

/// What every temporary's name holds, so stale ones of interrupted runs are recognised.
pub const TEMP_MARK: &str = ".isodecal-tmp-";
fn refused(path: &Path, reason: &str) -> Error {
    Error::OutputRefused {
        path: path.to_owned(),
        reason: reason.to_owned(),
    }
}

/// A temporary beside `path` holding `bytes`, synced to disk.
fn write_temp(path: &Path, bytes: &[u8]) -> Result<NamedTempFile> {
    let dir = match path.parent() {
        Some(d) if !d.as_os_str().is_empty() => d,
        _ => Path::new("."),
    };
    let name = path
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_default();
    let prefix = format!(".{name}{TEMP_MARK}");
    let mut builder = tempfile::Builder::new();
    builder.prefix(&prefix);
    // The file gets the permissions any new file would (the umask applies), or those of the
    // file it replaces; not the temporary's private 0600.
    #[cfg(unix)]
    {
        use std::os::unix::fs::PermissionsExt as _;
        let mode = std::fs::metadata(path).map_or(0o666, |m| m.permissions().mode() & 0o777);
        builder.permissions(std::fs::Permissions::from_mode(mode));
    }
    let mut tmp = builder.tempfile_in(dir).map_err(|e| write_error(path, e))?;
    tmp.write_all(bytes)
        .and_then(|()| tmp.as_file().sync_all())
        .map_err(|e| write_error(path, e))?;
    Ok(tmp)
}

/// A target that is a folder (or anything but a file) cannot be replaced by a file.
fn check_replaceable(path: &Path) -> Result<()> {
    match std::fs::symlink_metadata(path) {
        Ok(m) if m.is_dir() => Err(refused(path, "a folder of that name is in the way")),
        Ok(m) if !m.is_file() && !m.file_type().is_symlink() => {
            Err(refused(path, "something other than a file is in the way"))
        }
        _ => Ok(()),
    }
}

/// Makes the renames in `dir` durable (best effort: not every platform can sync a folder).
fn sync_dir(dir: &Path) {
    if let Ok(d) = std::fs::File::open(dir) {
        d.sync_all().ok();
    }
}

/// Writes one file atomically: on failure the previous file is as it was.
///
/// # Errors
/// [`Error::Write`] naming the file.
pub fn atomic_write(path: &Path, bytes: &[u8]) -> Result<()> {
    check_replaceable(path)?;
    let tmp = write_temp(path, bytes)?;
    tmp.persist(path).map_err(|e| write_error(path, e.error))?;
    if let Some(dir) = path.parent() {
        sync_dir(dir);
    }
    Ok(())
}

/// Removes temporaries of earlier, interrupted runs from `dir` (those not touched for
/// [`STALE_AFTER`]); the number removed.
fn remove_stale_temporaries(dir: &Path) -> usize {
    let Ok(entries) = std::fs::read_dir(dir) else {
        return 0;
    };
    let now = SystemTime::now();
    let mut removed = 0;
    for entry in entries.flatten() {
        let name = entry.file_name().to_string_lossy().into_owned();
        if !(name.starts_with('.') && name.contains(TEMP_MARK)) {
            continue;
        }
        let Ok(meta) = entry.metadata() else { continue };
        let old = meta
            .modified()
            .ok()
            .and_then(|m| now.duration_since(m).ok())
            .is_some_and(|age| age > STALE_AFTER);
        if meta.is_file() && old && std::fs::remove_file(entry.path()).is_ok() {
            removed += 1;
        }
    }
    removed
}

/// The names of a set of files, checked: plain file names, none twice.
fn check_names(dir: &Path, files: &[(String, Vec<u8>)]) -> Result<()> {
    let mut seen = std::collections::HashSet::new();
    for (name, _) in files {
        let plain = Path::new(name)
            .file_name()
            .is_some_and(|n| n == name.as_str());
        if !plain || name.starts_with('.') {
            return Err(refused(&dir.join(name), "not a plain file name"));
        }
        if !seen.insert(name.to_lowercase()) {
            return Err(refused(
                &dir.join(name),
                "two files of the export would have this name",
            ));
        }
        check_replaceable(&dir.join(name))?;
    }
    Ok(())
}

/// A file put in place, and the one it replaced, kept aside until the whole set is in.
struct Placed {
    path: PathBuf,
    previous: Option<PathBuf>,
}

/// Undoes the renames of `placed`: the new files go, the previous ones come back.
fn roll_back(placed: Vec<Placed>) {
    for p in placed.into_iter().rev() {
        match p.previous {
            Some(previous) => {
                std::fs::rename(&previous, &p.path).ok();
            }
            None => {
                std::fs::remove_file(&p.path).ok();
            }
        }
    }
}

/// Puts `tmp` at `path`, keeping a file already there aside (as a temporary of its own).
fn place(tmp: NamedTempFile, path: &Path) -> Result<Placed> {
    let previous = if std::fs::symlink_metadata(path).is_ok() {
        let aside = write_temp(path, &[])?
            .into_temp_path()
            .keep()
            .map_err(|e| write_error(path, e.error))?;
        std::fs::rename(path, &aside).map_err(|e| {
            std::fs::remove_file(&aside).ok();
            write_error(path, e)
        })?;
        Some(aside)
    } else {
        None
    };
    match tmp.persist(path) {
        Ok(_) => Ok(Placed {
            path: path.to_owned(),
            previous,
        }),
        Err(e) => {
            if let Some(previous) = &previous {
                std::fs::rename(previous, path).ok();
            }
            Err(write_error(path, e.error))
        }
    }
}

/// Writes several files into `dir` (created if missing), all or none: the names are checked
/// first (plain, distinct, not taken by a folder). On Linux the folder's next state is staged
/// beside it and swapped in at one instant ([`super::folder_swap`]), so even a kill leaves it
/// whole; elsewhere, or where it cannot be staged, every file is written to a temporary and the
/// temporaries are renamed only when all were written, a failed rename putting back what the
/// earlier ones replaced. Temporaries of earlier, interrupted runs are removed. On failure the
/// folder is as it was (and removed again when this call created it).
///
/// # Errors
/// [`Error::Write`] naming the file or folder.
pub fn write_all_or_nothing(dir: &Path, files: &[(String, Vec<u8>)]) -> Result<()> {
    write_all_or_nothing_with(dir, files, Strategy::Swap)
}

/// How [`write_all_or_nothing`] puts the files in.
#[derive(Clone, Copy, PartialEq, Eq)]
enum Strategy {
    /// A staged folder swapped in where possible, else renames.
    Swap,
    /// Renames file by file; the given one fails (tests of the rollback).
    #[cfg(test)]
    RenamesFailingAt(Option<usize>),
}

fn write_all_or_nothing_with(
    dir: &Path,
    files: &[(String, Vec<u8>)],
    strategy: Strategy,
) -> Result<()> {
    let created = !dir.exists();
    std::fs::create_dir_all(dir).map_err(|e| write_error(dir, e))?;
    let result = write_set(dir, files, strategy);
    if result.is_err() && created {
        std::fs::remove_dir(dir).ok();
    }
    result
}

fn write_set(dir: &Path, files: &[(String, Vec<u8>)], strategy: Strategy) -> Result<()> {
    let _writing = Writing::start();
    check_names(dir, files)?;
    remove_stale_temporaries(dir);
    #[cfg(target_os = "linux")]
    if strategy == Strategy::Swap && super::folder_swap::write_swapped(dir, files)? {
        return Ok(());
    }
    let fail_at = match strategy {
        Strategy::Swap => None,
        #[cfg(test)]
        Strategy::RenamesFailingAt(k) => k,
    };
    write_by_renames(dir, files, fail_at)
}

fn write_by_renames(dir: &Path, files: &[(String, Vec<u8>)], fail_at: Option<usize>) -> Result<()> {
    let mut temps = Vec::with_capacity(files.len());
    for (name, bytes) in files {
        // A failure (or an interrupt) drops the temporaries written so far, which removes them.
        interrupted(dir)?;
        temps.push(write_temp(&dir.join(name), bytes)?);
        test_delay();
    }
    let mut placed = Vec::with_capacity(files.len());
    for (k, (tmp, (name, _))) in temps.into_iter().zip(files).enumerate() {
        let path = dir.join(name);
        let result = if fail_at == Some(k) {
            Err(write_error(&path, "rename refused (test)"))
        } else {
            interrupted(dir).and_then(|()| place(tmp, &path))
        };
        match result {
            Ok(p) => placed.push(p),
            Err(e) => {
                roll_back(placed);
                return Err(e);
            }
        }
    }
    for p in &placed {
        if let Some(previous) = &p.previous {
            std::fs::remove_file(previous).ok();
        }
    }
    sync_dir(dir);
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::time::Duration;

    fn listing(dir: &Path) -> Vec<(String, Vec<u8>)> {
        let mut out: Vec<(String, Vec<u8>)> = std::fs::read_dir(dir)
            .expect("folder")
            .map(|e| {
                let e = e.expect("entry");
                let bytes = std::fs::read(e.path()).unwrap_or_default();
                (e.file_name().to_string_lossy().into_owned(), bytes)
            })
            .collect();
        out.sort();
        out
    }

    fn files(names: &[&str], content: &str) -> Vec<(String, Vec<u8>)> {
        names
            .iter()
            .map(|n| ((*n).to_owned(), content.as_bytes().to_vec()))
            .collect()
    }

    #[cfg(unix)]
    #[test]
    fn written_files_get_ordinary_permissions_and_replaced_ones_keep_theirs() {
        use std::os::unix::fs::PermissionsExt as _;
        let dir = tempfile::tempdir().expect("temp dir");
        let mode = |p: &Path| std::fs::metadata(p).expect("metadata").permissions().mode() & 0o777;
        // What the umask makes of a new file here.
        let plain = dir.path().join("plain");
        std::fs::write(&plain, b"x").expect("plain file");
        let new = dir.path().join("new.png");
        atomic_write(&new, b"png").expect("write");
        assert_eq!(
            mode(&new),
            mode(&plain),
            "a new file is not the temporary's 0600"
        );
        std::fs::set_permissions(&new, std::fs::Permissions::from_mode(0o640)).expect("chmod");
        atomic_write(&new, b"png again").expect("replace");
        assert_eq!(mode(&new), 0o640, "a replaced file keeps its permissions");
    }

    #[test]
    fn a_failed_rename_puts_every_earlier_file_back() {
        let dir = tempfile::tempdir().expect("temp dir");
        let d = dir.path();
        write_all_or_nothing(d, &files(&["a.png", "b.exr", "report.json"], "old")).expect("first");
        let before = listing(d);
        let new = files(&["a.png", "b.exr", "c.exr", "report.json"], "new");
        for k in 0..new.len() {
            let renames = Strategy::RenamesFailingAt(Some(k));
            assert!(write_all_or_nothing_with(d, &new, renames).is_err());
            assert_eq!(listing(d), before, "failing at file {k} changed the folder");
        }
        write_all_or_nothing(d, &new).expect("second");
        assert_eq!(listing(d), {
            let mut n = new.clone();
            n.sort();
            n
        });
    }

    #[test]
    fn names_are_checked_before_anything_is_written() {
        let dir = tempfile::tempdir().expect("temp dir");
        let d = dir.path();
        std::fs::create_dir(d.join("b.exr")).expect("a folder in the way");
        std::fs::write(d.join("keep.txt"), "mine").expect("user file");
        let before = listing(d);
        for bad in [
            files(&["a.png", "b.exr"], "x"),
            files(&["a.png", "A.PNG"], "x"),
            files(&["../a.png"], "x"),
            files(&["sub/a.png"], "x"),
        ] {
            let e = write_all_or_nothing(d, &bad).expect_err("refused");
            assert!(e.to_string().contains(d.to_string_lossy().as_ref()), "{e}");
            assert_eq!(listing(d), before);
        }
    }

    #[test]
    fn stale_temporaries_go_and_planted_links_are_not_followed() {
        let dir = tempfile::tempdir().expect("temp dir");
        let d = dir.path();
        let stale = d.join(format!(".a.png{TEMP_MARK}abc123"));
        std::fs::write(&stale, "left by a killed run").expect("stale");
        let old = SystemTime::now() - Duration::from_secs(3600);
        std::fs::File::options()
            .write(true)
            .open(&stale)
            .and_then(|f| f.set_modified(old))
            .expect("age it");
        let fresh = d.join(format!(".b.png{TEMP_MARK}def456"));
        std::fs::write(&fresh, "another run, now").expect("fresh");
        // Where older builds put their temporaries: a link there must not be written through.
        let victim = dir.path().join("victim.txt");
        std::fs::write(&victim, "precious").expect("victim");
        let planted = d.join(format!(".report.json.isodecal-{}.tmp", std::process::id()));
        #[cfg(unix)]
        std::os::unix::fs::symlink(&victim, &planted).expect("plant a link");
        write_all_or_nothing(d, &files(&["report.json"], "{}")).expect("write");
        assert!(!stale.exists() && fresh.exists());
        assert_eq!(
            std::fs::read_to_string(&victim).expect("victim"),
            "precious"
        );
        assert_eq!(
            std::fs::read_to_string(d.join("report.json")).expect("report"),
            "{}"
        );
    }

    #[test]
    fn a_single_file_replaces_atomically_and_refuses_a_folder() {
        let dir = tempfile::tempdir().expect("temp dir");
        let p = dir.path().join("p.ron");
        atomic_write(&p, b"one").expect("write");
        atomic_write(&p, b"two").expect("replace");
        assert_eq!(std::fs::read(&p).expect("read"), b"two");
        let folder = dir.path().join("folder.ron");
        std::fs::create_dir(&folder).expect("folder");
        assert!(atomic_write(&folder, b"x").is_err());
        assert_eq!(listing(dir.path()).len(), 2, "no temporary left");
    }
}
