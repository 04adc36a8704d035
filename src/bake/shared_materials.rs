//! Which materials need a unique layout: those where a decal lands on texels other surface uses
//! too (mirrored, overlapping or tiled UVs), or that the frame sees but cannot decorate.

use std::path::Path;

use crate::engine::error::Result;
use crate::engine::pipeline::{BakeControl, Detail, SHARED_LIMIT};
use crate::project::Project;

use super::{BakeOptions, ProjectBake, SceneCache, bake_project};

/// The detail of the search's quick bakes.
const SEARCH_DETAIL: Detail = Detail::Preview(256);
/// Rounds of the search at most (each lays out what the previous one found).
const SEARCH_ROUNDS: usize = 8;

/// The materials of `bake` that need a unique layout and have none yet, by name.
pub fn materials_needing_layout(bake: &ProjectBake) -> Vec<String> {
    let scene = &bake.model.prepared.scene;
    let relaid: Vec<u32> = bake.model.layouts.iter().map(|l| l.material).collect();
    let mut out: Vec<String> = Vec::new();
    let shared = bake.decals.iter().flat_map(|d| {
        d.bake
            .materials
            .iter()
            .filter(|m| m.shared_fraction > SHARED_LIMIT || m.footprint.tiled)
            .map(|m| m.material)
            .chain(d.bake.unmapped.iter().copied())
    });
    for m in shared {
        let name = &scene.materials[m as usize].name;
        if !relaid.contains(&m) && !out.contains(name) {
            out.push(name.clone());
        }
    }
    out
}

/// The materials of `project` that need a unique layout (see [`materials_needing_layout`]),
/// found by quick bakes at preview detail, added to those the project already names. Bakes are
/// repeated over the new layouts until no decal finds more (triangles whose UVs tile too many
/// times to rasterise are only reached once their material has a layout of its own). The model
/// stays in `cache`, so the export that follows does not load it again.
///
/// # Errors
/// As [`bake_project`].
pub fn shared_materials(
    project: &Project,
    project_path: &Path,
    options: &BakeOptions,
    cache: &mut SceneCache,
) -> Result<Vec<String>> {
    let mut project = project.clone();
    let control = BakeControl {
        detail: SEARCH_DETAIL,
        cancelled: &|| false,
        progress: &|_| {},
    };
    for _ in 0..SEARCH_ROUNDS {
        let bake = bake_project(&project, project_path, cache, options, control)?;
        let more = materials_needing_layout(&bake);
        if more.is_empty() {
            break;
        }
        project.unique_layout.extend(more);
    }
    Ok(project.unique_layout)
}
