//! `report.json`: per decal and material, coverage, method, network, isometry error, warnings
//! and stage timings (SPEC keys, plus a few more).

use serde::Serialize;

use crate::engine::composite::decal_layers::Channel;

use crate::bake::{BakeWarning, ProjectBake};
use crate::engine::isometry::ErrorStats;
use crate::engine::network::Network;
use crate::engine::pipeline::auto::AutoOutcome;
use crate::engine::pipeline::{PreparedScene, Timings};
use crate::project::Project;

use super::file_names::{UNIQUE_LAYOUT_REMEDY, file_safe};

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
    /// Reading and preparing the model (BVH, charts, layouts) and reading the images, in this
    /// export (near zero where the `--unique-layout auto` search before it loaded the model).
    pub load: f64,
    /// Making the unique layouts and re-baking their base colour, when they were made (by this
    /// export, or by the search before it).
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
    /// `projected` or `wrapped`.
    pub mapping: String,
    /// The network used, `NxM` (for `auto`, the one chosen).
    pub network: String,
    /// The network asked for: `NxM` or `auto`.
    pub network_requested: String,
    /// The lines used: r of the vertical lines, s of the horizontal ones (frame fractions), and
    /// the cells refined locally (`cells`: each cell's r and s ranges and its own lines,
    /// `r_line` and/or `s_line`, neither where its texels are held at their exact coordinates).
    pub network_lines: Network,
    /// Number of guiding curves (whole network lines, both families).
    pub curves: usize,
    /// Length of all the network's lines, frame fractions (a whole line is 1).
    pub curve_length: f64,
    /// Cells refined locally.
    pub cells: usize,
    /// Cells whose texels are held at their exact coordinates.
    pub cells_held: usize,
    /// How `auto` chose the network: tolerance, error reached, whether it met it, time.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub auto: Option<AutoOutcome>,
    /// The decal this one is the mirrored twin of.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub mirror_of: Option<String>,
    /// The material, mesh or node names that take the decal (absent: every surface).
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub receivers: Vec<String>,
    /// What the user should know about the decal as a whole.
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub warnings: Vec<String>,
    /// Number of guiding-curve pieces (after clipping and seam cuts).
    pub curve_pieces: usize,
    /// Per material it reaches.
    pub materials: Vec<MaterialReport>,
    /// Stage timings.
    pub timings_ms: DecalTimings,
}

/// A decal's stage timings: the bake's, and the encoding of its files.
#[derive(Clone, Copy, Debug, Default, Serialize)]
pub struct DecalTimings {
    /// The bake's stages.
    #[serde(flatten)]
    pub stages: Timings,
    /// Encoding the decal's maps.
    pub encode: f64,
}

/// One decal on one material.
#[derive(Clone, Debug, Serialize)]
pub struct MaterialReport {
    /// The material's file-safe name.
    pub material: String,
    /// The material's index in the model.
    pub material_index: u32,
    /// The base colour texture file (absent when the decal has no colour).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub texture: Option<String>,
    /// The material channels the decal changes (`base_color`, `normal`, `occlusion`,
    /// `roughness`, `metallic`, `emissive`).
    pub channels: Vec<&'static str>,
    /// The map file.
    pub map: String,
    /// Texture width × height.
    pub texture_size: [u32; 2],
    /// Texels that take the decal.
    pub texels_covered: usize,
    /// Texels held by guiding curves (and by held cells).
    pub texels_constrained: usize,
    /// Texels held at their exact coordinates by held cells (where the surface is too faceted
    /// for a smooth warp).
    pub texels_held: usize,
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

/// File-safe material names, made unique.
pub(super) fn material_names(prepared: &PreparedScene) -> Vec<String> {
    let bases: Vec<String> = prepared
        .scene
        .materials
        .iter()
        .map(|m| file_safe(&m.name))
        .collect();
    // Every file of material `a` is `a.<something>`: a material named `a.normal` would write
    // `a`'s normal texture's name, so a name that begins with another's and a dot has its dots
    // made `_`.
    let lower: Vec<String> = bases
        .iter()
        .map(|b| format!("{}.", b.to_lowercase()))
        .collect();
    let mut seen = std::collections::HashSet::new();
    bases
        .iter()
        .enumerate()
        .map(|(i, base)| {
            let low = base.to_lowercase();
            let base = if lower.iter().any(|prefix| low.starts_with(prefix.as_str())) {
                base.replace('.', "_")
            } else {
                base.clone()
            };
            // Unique whatever the case, as the file systems that ignore it need.
            let name = if seen.contains(&base.to_lowercase()) {
                format!("{base}_{i}")
            } else {
                base
            };
            seen.insert(name.to_lowercase());
            name
        })
        .collect()
}

/// The report of a bake: `names` the materials' file names, `map_names` each decal's map files
/// per material, `encode_ms` the time spent encoding each decal's files. Whole-export timings
/// but the bake's are the caller's to fill in.
pub(super) fn build_report(
    project: &Project,
    bake: &ProjectBake,
    names: &[String],
    map_names: &[Vec<String>],
    encode_ms: &[f64],
) -> Report {
    let words = |w: &BakeWarning| w.describe(UNIQUE_LAYOUT_REMEDY);
    let decals = bake
        .decals
        .iter()
        .zip(map_names)
        .zip(encode_ms)
        .map(|((d, maps), &encode)| {
            let decal_px = f64::from(d.decal_width);
            let materials = d
                .bake
                .materials
                .iter()
                .zip(maps)
                .map(|(m, map)| {
                    let material = &names[m.material as usize];
                    MaterialReport {
                        material: material.clone(),
                        material_index: m.material,
                        texture: d
                            .channels
                            .contains(&Channel::BaseColor)
                            .then(|| format!("{material}.png")),
                        channels: d.channels.iter().map(|c| c.name()).collect(),
                        map: map.clone(),
                        texture_size: [m.footprint.width, m.footprint.height],
                        texels_covered: m.texels_covered,
                        texels_constrained: m.constrained,
                        texels_held: m.texels_held,
                        error: m.error,
                        error_px: m.error.scaled(decal_px),
                        naive_error: m.naive_error,
                        shared_texels_fraction: m.shared_fraction,
                        warnings: m
                            .warnings
                            .iter()
                            .map(|w| w.describe(UNIQUE_LAYOUT_REMEDY))
                            .collect(),
                    }
                })
                .collect();
            let mut stages = d.bake.timings;
            stages.resample = d.resample_ms;
            let warnings = d
                .bake
                .unmapped
                .iter()
                .map(|&m| {
                    words(&BakeWarning::MaterialUndecorated {
                        material: names[m as usize].clone(),
                    })
                })
                .collect();
            DecalReport {
                name: d.spec.name.clone(),
                method: d.spec.method.name().into(),
                mapping: d.spec.mapping.name().into(),
                network: d.network.label(),
                network_requested: d.spec.network.to_string(),
                curves: d.network.line_count(),
                curve_length: d.network.curve_length(),
                cells: d.network.cells.len(),
                cells_held: d.network.held_cells().count(),
                network_lines: d.network.clone(),
                auto: d.auto.clone(),
                mirror_of: d
                    .twin
                    .then(|| project.decals.get(d.project_index).map(|p| p.name.clone()))
                    .flatten(),
                receivers: d.spec.receivers.clone(),
                warnings,
                curve_pieces: d.bake.curves.len(),
                materials,
                timings_ms: DecalTimings { stages, encode },
            }
        })
        .collect();
    Report {
        isodecal: env!("CARGO_PKG_VERSION").into(),
        model: project.model.clone(),
        decals,
        warnings: bake.warnings().iter().map(words).collect(),
        unique_layout: bake
            .model
            .layouts
            .iter()
            .map(|l| LayoutReport {
                material: names[l.material as usize].clone(),
                charts: l.charts,
                texture_size: [l.side, l.side],
                utilization: l.utilization,
            })
            .collect(),
        timings_ms: ExportTimings {
            load: bake.timings.load,
            layout: bake.timings.layout,
            padding: bake.timings.padding,
            ..ExportTimings::default()
        },
    }
}
