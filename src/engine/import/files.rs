//! Files a model or an image names, read only when they are regular files.

use std::path::{Path, PathBuf};

use crate::engine::error::{Error, Result};

/// A file's bytes; a FIFO, a device or a folder is refused rather than read without end.
///
/// # Errors
/// [`Error::Read`], or [`Error::Model`] for what is not a regular file.
pub fn read_regular_file(path: &Path) -> Result<Vec<u8>> {
    let read_err = |source| Error::Read {
        path: path.to_owned(),
        source,
    };
    let meta = std::fs::metadata(path).map_err(read_err)?;
    if !meta.is_file() {
        return Err(Error::Model {
            path: path.to_owned(),
            reason: "not a regular file".into(),
        });
    }
    std::fs::read(path).map_err(read_err)
}

/// As [`read_regular_file`], refusing a file over `max` bytes before reading it.
///
/// # Errors
/// As [`read_regular_file`]; [`Error::Model`] for a file over `max`.
pub fn read_regular_file_within(path: &Path, max: u64) -> Result<Vec<u8>> {
    let len = std::fs::metadata(path).map(|m| m.len()).unwrap_or(0);
    if len > max {
        return Err(Error::Model {
            path: path.to_owned(),
            reason: format!("the file is {len} bytes, over the {max} this kind of file may have"),
        });
    }
    read_regular_file(path)
}

/// The relative path a file URI of a glTF document names, percent-decoded as the `gltf` crate
/// decodes it (so the file checked or embedded is the file that crate reads).
///
/// # Errors
/// The decoder's message, for a URI whose escapes are not UTF-8.
pub fn uri_path(uri: &str) -> std::result::Result<PathBuf, String> {
    urlencoding::decode(uri)
        .map(|decoded| PathBuf::from(decoded.as_ref()))
        .map_err(|e| format!("'{uri}': {e}"))
}
