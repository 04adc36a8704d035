//! The `.ron` project: a model, its decals and their parameters, paths relative to the project
//! file. Versioned; [`load`] and [`save`] are the only readers and writers.

mod camera;
mod mirror;
mod project_file;

pub use camera::OrbitCamera;
pub use mirror::{MirrorPlane, TWIN_SUFFIX, twin};

pub use project_file::{
    DecalSpec, NormalGreen, PROJECT_VERSION, Project, load, parse, relative_path, save,
};
