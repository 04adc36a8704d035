//! The bake: a project's decals baked and composited into their materials' textures, in memory.
//! Writes no files. The editor's background worker and `isodecal export` both call
//! [`bake_project`]; the export turns the [`ProjectBake`] into files, the editor into views.
//!
//! The [`SceneCache`] owns the loaded model (scene, BVH, unique layouts), the decoded decal
//! images and each decal's bake, kept across calls while their inputs are unchanged: the
//! editor's drags, the `--unique-layout auto` search and the export that follows it load the
//! model once.

mod bake_warning;
mod decal_sources;
mod loaded_model;
mod material_textures;
mod project_bake;
mod scene_cache;
mod shared_materials;
mod shown_decals;

pub use bake_warning::BakeWarning;
pub use loaded_model::LoadedModel;
pub use material_textures::{MaterialShading, material_shading, material_textures, shading_of};
pub use project_bake::{
    BakeOptions, BakeTimings, BakedDecal, LeftOutDecal, ProjectBake, bake_project,
};
pub use scene_cache::SceneCache;
pub use shared_materials::{materials_needing_layout, shared_materials};
