//! `report.json`: per decal and material, coverage, method, network, isometry error, warnings
//! and stage timings (SPEC keys, plus a few more).

use serde::Serialize;

use crate::engine::adaptive_network::AutoOutcome;
use crate::engine::network::Network;

use crate::engine::isometry::ErrorStats;
use crate::engine::pipeline::Timings;

/// The whole report.
#[derive(Clone, Debug, Serialize)]
pub struct Report {
    /// isodecal version that wrote it.
    pub isodecal: String,
    /// The model file.
    pub model: String,
    /// Per decal, in compositing order.
    pub decals: Vec<DecalReport>,
    /// Warnings of the model import.
    pub warnings: Vec<String>,
    /// Materials laid out anew (their textures belong to `model.glb`, not the original model).
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub unique_layout: Vec<LayoutReport>,
    /// Whole-export timings, milliseconds.
    pub timings_ms: ExportTimings,
}

/// Timings of the whole export.
#[derive(Clone, Copy, Debug, Default, Serialize)]
pub struct ExportTimings {
    /// Reading and preparing the model (BVH, charts) and reading the images.
    pub load: f64,
    /// Making the unique layouts and re-baking their base colour (part of `load`).
    pub layout: f64,
    /// Writing `model.glb`.
    pub glb: f64,
    /// Padding chart borders with the decals' colours.
    pub padding: f64,
    /// PNG and EXR encoding.
    pub encode: f64,
    /// Everything.
    pub total: f64,
}

/// A material laid out anew.
#[derive(Clone, Debug, Serialize)]
pub struct LayoutReport {
    /// The material's file-safe name.
    pub material: String,
    /// Charts of the new layout.
    pub charts: u32,
    /// Size of its new texture.
    pub texture_size: [u32; 2],
    /// Fraction of the texture the charts cover.
    pub utilization: f32,
}

/// One decal.
#[derive(Clone, Debug, Serialize)]
pub struct DecalReport {
    /// Its name.
    pub name: String,
    /// `warp` or `exact`.
    pub method: String,
    /// The network used, `NxM` (for `auto`, the one chosen).
    pub network: String,
    /// The network asked for: `NxM` or `auto`.
    pub network_requested: String,
    /// The lines used: r of the vertical lines, s of the horizontal ones (frame fractions).
    pub network_lines: Network,
    /// Number of guiding curves (network lines, both families).
    pub curves: usize,
    /// How `auto` chose the network: tolerance, error reached, whether it met it, time.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub auto: Option<AutoOutcome>,
    /// What the user should know about the decal as a whole.
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub warnings: Vec<String>,
    /// Number of guiding-curve pieces (after clipping and seam cuts).
    pub curve_pieces: usize,
    /// Per material it reaches.
    pub materials: Vec<MaterialReport>,
    /// Stage timings.
    pub timings_ms: Timings,
}

/// One decal on one material.
#[derive(Clone, Debug, Serialize)]
pub struct MaterialReport {
    /// The material's file-safe name.
    pub material: String,
    /// The material's index in the model.
    pub material_index: u32,
    /// The texture file.
    pub texture: String,
    /// The map file.
    pub map: String,
    /// Texture width × height.
    pub texture_size: [u32; 2],
    /// Texels that take the decal.
    pub texels_covered: usize,
    /// Texels held by guiding curves.
    pub texels_constrained: usize,
    /// Isometry error, frame fractions.
    pub error: ErrorStats,
    /// Isometry error, decal pixels.
    pub error_px: ErrorStats,
    /// The naive mapping's error (best affine placement in UV space, no pre-warp), frame fractions.
    pub naive_error: ErrorStats,
    /// Share of covered texels that other surface points also use.
    pub shared_texels_fraction: f64,
    /// What the user should know.
    pub warnings: Vec<String>,
}
