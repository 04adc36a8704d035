//! The geometry and warping core: no UI, no GPU.
//!
//! A bake runs through the stages in the order of these folders: [`import`] (a glTF file →
//! [`scene::Scene`], its tangents and charts), [`visibility`] (the triangles binned along V, the
//! front-most rule), [`footprint`] (the texels a frame sees, with the surface point of each),
//! [`network`] (the guiding-curve network and its plane sections in UV space), [`warp`] (the
//! biharmonic grid-distortion warp and its multigrid solver), [`composite`] (the decal's channels
//! resampled into the textures) and [`texels`] (rasterising, lookups, seam gutters, unique
//! layouts) under them all; [`pipeline`] chains them for one decal (with the `auto` network
//! search and the decal's limits). What a stage tells the user without failing is a typed
//! [`warning::Warning`], worded by each front end; what fails is an [`Error`].

pub mod color;
pub mod composite;
pub mod error;
pub mod footprint;
pub mod frame;
pub mod frame_map;
pub mod geodesic;
pub mod import;
pub mod isometry;
pub mod memory_budget;
pub mod network;
pub mod pipeline;
pub mod scene;
pub mod texels;
pub mod visibility;
pub mod warning;
pub mod warp;

pub use error::{Error, Result};
