//! isodecal: decals on 3D models that look undistorted from a chosen view, by the isometric
//! texture mapping of Arad & Elber (1995).
//!
//! ```text
//! project.ron ─▶ Project ─▶ gltf_import::scene ─▶ Scene
//! Scene + Decal ─▶ footprint (texels the frame sees) ─▶ guiding_curves (UV polylines)
//!               ─▶ warp (biharmonic grid distortion) ─▶ resample (pre-warped texture)
//!               ─▶ export (PNG, EXR map, report.json)
//! ```

#[cfg(feature = "gui")]
pub mod app;
pub mod assets_gen;
pub mod cli;
pub mod engine;
pub mod export;
pub mod project;
#[cfg(feature = "gui")]
pub mod render;
