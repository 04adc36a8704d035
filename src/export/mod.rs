//! Export: a project's [`crate::bake::ProjectBake`] turned into textures, maps, `model.glb` and
//! a report, written all or nothing (SPEC "What an export writes"). Nothing here bakes.

mod channel_sizes;
pub mod encode;
mod export_project;
mod exr_zip;
mod file_names;
pub mod glb_binary;
mod glb_channels;
mod glb_relayout;
mod glb_writer;
mod model_glb;
mod report;

pub use export_project::{
    Export, ExportOptions, Files, bake_report, export_bake, export_project, export_project_with,
    run_export, run_export_with, write_bake,
};
pub use file_names::{UNIQUE_LAYOUT_REMEDY, file_safe};
pub use report::{DecalReport, DecalTimings, LayoutReport, MaterialReport, Report};
