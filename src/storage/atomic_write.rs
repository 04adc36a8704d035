//! Writes that never leave a half-written file: write beside the target, then rename.

use std::io::Write as _;
use std::path::{Path, PathBuf};

use crate::engine::error::{Error, Result};

fn temp_path(path: &Path) -> PathBuf {
    let name = path
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_default();
    path.with_file_name(format!(".{name}.isodecal-{}.tmp", std::process::id()))
}

fn write_temp(path: &Path, bytes: &[u8]) -> Result<PathBuf> {
    let err = |e: std::io::Error| Error::Write {
        path: path.to_owned(),
        reason: e.to_string(),
    };
    let tmp = temp_path(path);
    let result = (|| {
        let mut f = std::fs::File::create(&tmp)?;
        f.write_all(bytes)?;
        f.sync_all()
    })();
    if let Err(e) = result {
        std::fs::remove_file(&tmp).ok();
        return Err(err(e));
    }
    Ok(tmp)
}

/// Writes one file atomically.
///
/// # Errors
/// [`Error::Write`] naming the file.
pub fn atomic_write(path: &Path, bytes: &[u8]) -> Result<()> {
    let tmp = write_temp(path, bytes)?;
    std::fs::rename(&tmp, path).map_err(|e| {
        std::fs::remove_file(&tmp).ok();
        Error::Write {
            path: path.to_owned(),
            reason: e.to_string(),
        }
    })
}

/// Writes several files into `dir` (created if missing): all are written to temporary files
/// first and renamed only when every write succeeded; on failure the temporaries are removed,
/// and a folder this call created is removed again.
///
/// # Errors
/// [`Error::Write`] naming the file or folder.
pub fn write_all_or_nothing(dir: &Path, files: &[(String, Vec<u8>)]) -> Result<()> {
    let created = !dir.exists();
    std::fs::create_dir_all(dir).map_err(|e| Error::Write {
        path: dir.to_owned(),
        reason: e.to_string(),
    })?;
    let mut temps = Vec::new();
    for (name, bytes) in files {
        match write_temp(&dir.join(name), bytes) {
            Ok(t) => temps.push((t, dir.join(name))),
            Err(e) => {
                for (t, _) in &temps {
                    std::fs::remove_file(t).ok();
                }
                if created {
                    std::fs::remove_dir(dir).ok();
                }
                return Err(e);
            }
        }
    }
    for (tmp, path) in temps {
        std::fs::rename(&tmp, &path).map_err(|e| Error::Write {
            path: path.clone(),
            reason: e.to_string(),
        })?;
    }
    Ok(())
}
