//! The decals as a bake sees them (SPEC "Mirrored twin", "Receivers"): the project's shown
//! decals, each mirrored one followed by its twin, with their frames and receivers, every
//! parameter checked before the expensive work.

use std::borrow::Cow;
use std::path::Path;

use crate::engine::error::{Error, Result};
use crate::engine::frame::Frame;
use crate::engine::pipeline::PreparedScene;
use crate::engine::pipeline::receivers::Receivers;
use crate::project::{DecalSpec, Project};

/// The decal's index put before a field's name in a parameter error.
fn field(i: usize, e: Error) -> Error {
    match e {
        Error::InvalidParameter { field, reason } => Error::InvalidParameter {
            field: format!("decals[{i}].{field}"),
            reason,
        },
        other => other,
    }
}

/// A decal as the bake sees it: the project's own, or the mirrored twin added after it.
pub(super) struct ShownDecal<'p> {
    /// Its project index (a twin shares its decal's: selecting it selects the decal).
    pub index: usize,
    pub spec: Cow<'p, DecalSpec>,
    pub frame: Frame,
    /// The mirrored twin of the project's decal `index`.
    pub twin: bool,
    /// A twin whose images are flipped left–right (`mirror_image`).
    pub flipped: bool,
}

/// The shown decals of a project with their frames, each mirrored decal followed by its twin,
/// every parameter checked before the expensive work.
pub(super) fn shown_decals<'p>(
    project: &'p Project,
    project_path: &Path,
) -> Result<Vec<ShownDecal<'p>>> {
    let project_error = |reason: &str| Error::Project {
        path: project_path.to_owned(),
        reason: reason.into(),
    };
    if project.decals.is_empty() {
        return Err(project_error("the project has no decals"));
    }
    // Hidden decals stay in the project and out of the bake.
    let mut shown = Vec::new();
    for (i, d) in project.decals.iter().enumerate().filter(|(_, d)| !d.hidden) {
        let frame = Frame::new(&d.frame_spec()).map_err(|e| field(i, e))?;
        d.auto_tolerance().map_err(|e| field(i, e))?;
        if let Some(n) = d.network.uniform_network() {
            n.map_err(|e| field(i, e))?;
        }
        d.limits().map_err(|e| field(i, e))?;
        let twin = crate::project::twin(d).map_err(|e| field(i, e))?;
        shown.push(ShownDecal {
            index: i,
            spec: Cow::Borrowed(d),
            frame,
            twin: false,
            flipped: false,
        });
        if let Some(t) = twin {
            shown.push(ShownDecal {
                index: i,
                frame: Frame::new(&t.frame_spec()).map_err(|e| field(i, e))?,
                spec: Cow::Owned(t),
                twin: true,
                flipped: d.mirror_image,
            });
        }
    }
    if shown.is_empty() {
        return Err(project_error("every decal of the project is hidden"));
    }
    Ok(shown)
}

/// Each shown decal's receivers on the model, names checked before anything is baked.
pub(super) fn receivers(
    prepared: &PreparedScene,
    shown: &[ShownDecal<'_>],
) -> Result<Vec<Option<Receivers>>> {
    shown
        .iter()
        .map(|d| Receivers::of(&prepared.scene, &d.spec.receivers).map_err(|e| field(d.index, e)))
        .collect()
}
