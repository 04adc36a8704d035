//! Export: a project's decals baked into textures, maps and a report, written atomically
//! (SPEC "What an export writes").

mod atomic;
mod encode;
mod export_project;
pub mod glb_binary;
mod model_glb;
mod report;

pub use atomic::{atomic_write, write_all_or_nothing};
pub use export_project::{
    Export, ExportOptions, LoadedModel, SHARED_LIMIT, SceneCache, export_project,
    export_project_on, layout_requests, materials_needing_layout, run_export, shared_materials,
};
pub use report::{DecalReport, LayoutReport, MaterialReport, Report};
