//! The geometry and warping core: no UI, no GPU.
//!
//! Stages, each a module: [`gltf_import`] (model → [`scene::Scene`]), [`footprint`] (the texels a
//! frame sees, with the visibility rule), [`guiding_curves`] (the network's plane sections in
//! UV space), [`warp`] (the biharmonic grid-distortion warp, solved by [`biharmonic`]; the exact
//! per-texel projection, the reference, is [`pipeline::Method::Exact`]), [`resample`] (the decal
//! through the map into the texture) and [`pipeline`], which chains them. What a stage tells the
//! user without failing is a typed [`warning::Warning`], worded by each front end.

pub mod adaptive_network;
pub mod biharmonic;
pub mod bvh;
pub mod charts;
pub mod color;
pub mod decal_image;
pub mod decal_layers;
pub mod decal_limits;
pub mod divisor;
pub mod error;
pub mod error_heat;
pub mod footprint;
pub mod frame;
pub mod glb_container;
pub mod gltf_accessors;
pub mod gltf_checks;
pub mod gltf_import;
pub mod guiding_curves;
pub mod isometry;
pub mod material_channels;
pub mod memory_budget;
pub mod meshopt_decode;
pub mod multigrid;
pub mod network;
pub mod panic_guard;
pub mod pipeline;
pub mod resample;
pub mod scene;
pub mod seam_padding;
pub mod tangents;
pub mod tap_bands;
pub mod texel_lookup;
pub mod unique_layout;
pub mod uv_raster;
pub mod view_grid;
pub mod visibility;
pub mod warning;
pub mod warp;

pub use error::{Error, Result};
