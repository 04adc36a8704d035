//! Typed errors of the engine. Each message names the file or field at fault.

use std::path::PathBuf;

/// Everything that can go wrong between a project and its textures.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum Error {
    /// A file could not be read.
    #[error("cannot read {path}: {source}")]
    Read {
        /// The file.
        path: PathBuf,
        /// The cause.
        source: std::io::Error,
    },
    /// The glTF file is malformed or uses something the loader does not support.
    #[error("cannot load model {path}: {reason}")]
    Model {
        /// The model file.
        path: PathBuf,
        /// What is wrong.
        reason: String,
    },
    /// An image could not be decoded.
    #[error("cannot decode image {path}: {reason}")]
    Image {
        /// The image file.
        path: PathBuf,
        /// What is wrong.
        reason: String,
    },
    /// A decal or project parameter is out of range.
    #[error("invalid {field}: {reason}")]
    InvalidParameter {
        /// The parameter, as the user names it (`--size`, `decals[0].view` ...).
        field: String,
        /// What is wrong with it.
        reason: String,
    },
    /// The frame, swept along the view, reaches no visible surface.
    #[error(
        "the decal frame hits nothing: no visible surface of the model lies inside it along the view direction"
    )]
    FrameHitsNothing,
    /// The frame reaches surface only seen edge-on along the view (its plane along V).
    #[error(
        "the decal frame sees the surface only edge-on: the view runs along it, so the decal would smear one row of its image across it; turn the view toward the surface"
    )]
    FrameEdgeOn,
    /// Writing the export failed.
    #[error("cannot write {path}: {reason}")]
    Write {
        /// The file or folder.
        path: PathBuf,
        /// What failed.
        reason: String,
    },
    /// The export cannot go where it was asked to: a folder or other non-file holds one of its
    /// names, two of its files would share a name, or a file it would replace is one of its
    /// inputs. The input's fault, unlike [`Error::Write`]; nothing was written.
    #[error("cannot write {path}: {reason}")]
    OutputRefused {
        /// The file in the way.
        path: PathBuf,
        /// Why it cannot be written.
        reason: String,
    },
    /// The work was cancelled because a newer request replaced it (the editor's live bakes).
    #[error("cancelled")]
    Cancelled,
    /// The input asks for more memory than the bake may take.
    #[error("{what} needs {}, over the memory budget of {}", gib(*need), gib(*budget))]
    OverBudget {
        /// What needs it, as the user names it (`decals[0].image`, `resolution` ...).
        what: String,
        /// Bytes it needs.
        need: u64,
        /// Bytes the budget allows.
        budget: u64,
    },
    /// A project file is malformed.
    #[error("cannot load project {path}: {reason}")]
    Project {
        /// The project file.
        path: PathBuf,
        /// What is wrong.
        reason: String,
    },
}

impl Error {
    /// Whether the error is the user's input at fault (exit status 2) rather than the system.
    pub fn is_bad_input(&self) -> bool {
        !matches!(self, Error::Write { .. })
    }
}

/// Result with the engine's error.
pub type Result<T> = std::result::Result<T, Error>;

/// Bytes in GiB with two decimals for messages (MiB below a tenth of a GiB, which would read
/// as 0.00).
pub fn gib(bytes: u64) -> String {
    let b = bytes as f64;
    if bytes < (1u64 << 30) / 10 {
        format!("{:.1} MiB", b / f64::from(1u32 << 20))
    } else {
        format!("{:.2} GiB", b / f64::from(1u32 << 30))
    }
}
