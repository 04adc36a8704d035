//! Export: a project's decals baked into textures, maps and a report, written atomically
//! (SPEC "What an export writes").

mod atomic;
mod encode;
mod export_project;
mod report;

pub use atomic::{atomic_write, write_all_or_nothing};
pub use export_project::{
    Export, ExportOptions, SceneCache, export_project, export_project_on, run_export,
};
pub use report::{DecalReport, MaterialReport, Report};
