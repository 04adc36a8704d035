//! isodecal: decals on 3D models that look undistorted from a chosen view, by the isometric
//! texture mapping of Arad & Elber (1995).
//!
//! ```text
//! project.ron ─▶ project::Project ─▶ bake::SceneCache (the model loaded once: Scene, BVH, layouts)
//!             ─▶ bake::bake_project: per decal footprint ─▶ guiding_curves ─▶ warp ─▶ resample
//!             ─▶ bake::ProjectBake ─┬─▶ export (PNG, EXR maps, report.json, model.glb)
//!                                   └─▶ app / render (the editor's views)
//! ```
//!
//! Layers, each importing only those below it: `engine` (the geometry and warping core) and
//! `storage` (atomic writes); `project`; `bake`; `export`; `render`; `app` and `cli` on top.

#[cfg(feature = "gui")]
pub mod app;
pub mod assets_gen;
pub mod bake;
pub mod cli;
pub mod engine;
pub mod export;
pub mod project;
#[cfg(feature = "gui")]
pub mod render;
pub mod storage;
