//! The whole method for one decal: footprint, guiding curves, warp (or exact projection) and the
//! isometry error, per material the frame reaches. Compositing into textures is
//! [`super::composite::resample::composite`], called by the export so several decals can layer.

pub mod auto;
mod control;
pub mod decal_limits;
mod occupied;
mod prepared_scene;
pub mod receivers;

pub use control::{BakeControl, Detail, Method, Stage};
pub use prepared_scene::PreparedScene;

use std::sync::Arc;
use std::time::Instant;

use glam::DVec2;
use rayon::prelude::*;
use serde::Serialize;

use super::error::{Error, Result};
use super::footprint::{Footprint, Visibility, footprint, unmapped_under_frame};
use super::frame::{Frame, inside_frame};
use super::frame_map::FrameMap;
use super::geodesic::{Mapping, WrappedMap};
use super::isometry::{ErrorStats, naive_affine_error, naive_affine_fit};
use super::network::guiding_curves::{GuidingCurve, SectionInput, curves_per_line};
use super::network::{Network, NetworkLine, RefinedCell};
use super::warning::Warning;
use super::warp::{WarpMap, WarpOptions, grid_warp};

/// Wall-clock time of each stage, milliseconds.
#[derive(Clone, Copy, Debug, Default, Serialize)]
pub struct Timings {
    /// Plane sections, stitching and clipping of the guiding curves.
    pub sections: f64,
    /// The depth maps, rasterising the footprint and the visibility rule per texel.
    pub visibility: f64,
    /// The warp solve (zero for the exact method).
    pub warp: f64,
    /// Resampling and compositing the decal.
    pub resample: f64,
}

/// The decal on one material.
pub struct MaterialBake {
    /// Material index.
    pub material: u32,
    /// The footprint (texel samples).
    pub footprint: Footprint,
    /// Frame coordinates per footprint sample.
    pub map: Vec<Option<DVec2>>,
    /// Whether each sample takes the decal.
    pub covered: Vec<bool>,
    /// The decal's weight per sample (1; less where a decal limit fades it out).
    pub weights: Vec<f32>,
    /// Number of covered texels.
    pub texels_covered: usize,
    /// Isometry error of the map against the exact projection.
    pub error: ErrorStats,
    /// The error of the naive mapping (the best affine placement in UV space, no pre-warp).
    pub naive_error: ErrorStats,
    /// Share of covered texels that other surface points use too.
    pub shared_fraction: f64,
    /// Texels held by guiding curves.
    pub constrained: usize,
    /// Texels held at their exact coordinates by held cells of the network (where the surface
    /// is too faceted for a smooth warp).
    pub texels_held: usize,
    /// What the user should know.
    pub warnings: Vec<Warning>,
}

impl MaterialBake {
    /// `texels_covered` and `error` counted again from `covered` and `map`, after a stage
    /// uncovered texels (the limits, the receivers).
    pub fn recount(&mut self) {
        let mut distances = Vec::new();
        let mut covered = 0;
        for (k, s) in self.footprint.samples.iter().enumerate() {
            if self.covered[k] {
                covered += 1;
                if let Some(rs) = self.map[k] {
                    distances.push((rs - s.exact).length());
                }
            }
        }
        self.texels_covered = covered;
        self.error = ErrorStats::of(distances);
    }
}

/// Share of a decal's covered texels that other surface points use too, above which the
/// material is worth a unique layout (and a warning says so).
pub const SHARED_LIMIT: f64 = 0.01;

/// One decal baked: its curves and its maps per material.
pub struct DecalBake {
    /// The guiding curves (all materials).
    pub curves: Vec<GuidingCurve>,
    /// Per material the frame reaches.
    pub materials: Vec<MaterialBake>,
    /// Materials the frame sees but cannot decorate: their UVs there tile the texture too many
    /// times or collapse to no texel (they need a unique layout).
    pub unmapped: Vec<u32>,
    /// Stage timings (resample is filled in by the caller, which composites).
    pub timings: Timings,
    /// A wrapped decal's map (its relief's axes on the surface follow it).
    pub wrapped: Option<Arc<WrappedMap>>,
    /// The network the curves were laid on: the one asked for, over the part of the frame the
    /// surface fills ([`DecalSampling::occupied`]).
    pub network: Network,
}

fn ms(t: Instant) -> f64 {
    t.elapsed().as_secs_f64() * 1e3
}

/// Bakes one decal's maps.
///
/// # Errors
/// [`Error::FrameHitsNothing`] when no visible texel of any material lies inside the frame.
pub fn bake_decal(
    prepared: &PreparedScene,
    frame: &Frame,
    network: &Network,
    method: Method,
    resolution: u32,
) -> Result<DecalBake> {
    bake_decal_under(
        prepared,
        frame,
        network,
        method,
        resolution,
        BakeControl::full(),
    )
}

/// As [`bake_decal`] at `control`'s detail, stopping between stages once it is cancelled.
///
/// # Errors
/// As [`bake_decal`], and [`Error::Cancelled`].
pub fn bake_decal_under(
    prepared: &PreparedScene,
    frame: &Frame,
    network: &Network,
    method: Method,
    resolution: u32,
    control: BakeControl<'_>,
) -> Result<DecalBake> {
    bake_decal_mapped(
        prepared,
        (frame, Mapping::Projected),
        network,
        method,
        resolution,
        control,
    )
}

/// As [`bake_decal_under`] for a frame laid on the surface by `placement`'s mapping.
///
/// # Errors
/// As [`bake_decal_under`].
pub fn bake_decal_mapped(
    prepared: &PreparedScene,
    placement: (&Frame, Mapping),
    network: &Network,
    method: Method,
    resolution: u32,
    control: BakeControl<'_>,
) -> Result<DecalBake> {
    let (frame, mapping) = placement;
    let sampling = sample_decal_mapped(prepared, frame, mapping, resolution, control)?;
    let warp = control.detail.warp_options();
    bake_sampled(prepared, sampling, frame, network, method, warp, control)
}

/// What a decal's bake needs that does not depend on its network: visibility along V and the
/// footprint on every material the frame reaches.
pub struct DecalSampling<'a> {
    /// The visibility rule for the frame's view (none for a wrapped decal).
    pub visibility: Option<Visibility<'a>>,
    /// A wrapped decal's map (none for a projected one).
    pub wrapped: Option<Arc<WrappedMap>>,
    /// One footprint per material reached, in material order.
    pub footprints: Vec<Footprint>,
    /// Materials the frame sees whose UVs there cannot carry the decal (tiled too many times,
    /// or collapsed).
    pub unmapped: Vec<u32>,
    /// Time spent (visibility).
    pub timings: Timings,
}

impl DecalSampling<'_> {
    /// How this sampling finds frame coordinates for `frame` (the frame it was made for).
    pub fn map<'b>(&'b self, frame: &'b Frame) -> FrameMap<'b> {
        FrameMap {
            frame,
            wrapped: self.wrapped.as_deref(),
        }
    }
}

/// The visibility maps and the footprints of a projected frame at `control`'s detail.
///
/// # Errors
/// [`Error::Cancelled`].
pub fn sample_decal<'a>(
    prepared: &'a PreparedScene,
    frame: &Frame,
    resolution: u32,
    control: BakeControl<'_>,
) -> Result<DecalSampling<'a>> {
    sample_decal_mapped(prepared, frame, Mapping::Projected, resolution, control)
}

/// As [`sample_decal`] for a frame laid on the surface by `mapping`.
///
/// # Errors
/// [`Error::Cancelled`]; [`Error::FrameHitsNothing`] when a wrapped frame's center sees no
/// surface; [`Error::FrameEdgeOn`] when the frame sees surface only edge-on.
pub fn sample_decal_mapped<'a>(
    prepared: &'a PreparedScene,
    frame: &Frame,
    mapping: Mapping,
    resolution: u32,
    control: BakeControl<'_>,
) -> Result<DecalSampling<'a>> {
    let mut timings = Timings::default();
    let t = Instant::now();
    control.report(&Stage::Visibility);
    let (visibility, wrapped) = match mapping {
        Mapping::Projected => (Some(projected_visibility(prepared, frame, control)), None),
        // No visibility rule: the texels the walk from the anchor reaches.
        Mapping::Wrapped => {
            let wrapped = prepared.wrapped_map(frame, || {
                let (scene, edges) = (&prepared.scene, prepared.mesh_edges());
                WrappedMap::new(scene, &prepared.bvh, &prepared.welded, edges, frame, &[])
            })?;
            (None, Some(wrapped))
        }
    };
    control.check()?;
    let map = FrameMap {
        frame,
        wrapped: wrapped.as_deref(),
    };
    let scene = &prepared.scene;
    let mut footprints = Vec::new();
    let mut unmapped = Vec::new();
    for m in 0..scene.materials.len() as u32 {
        control.check()?;
        let (w, h) = prepared.bake_size(m, resolution, control.detail);
        let vis = visibility.as_ref();
        if let Some(fp) = footprint(scene, &prepared.charts, vis, map, m, w, h) {
            footprints.push(fp);
        } else if unmapped_under_frame(scene, vis, map, m, w, h) {
            unmapped.push(m);
        }
    }
    timings.visibility = ms(t);
    if footprints.is_empty() && unmapped.is_empty() && map.sees_edge_on(scene) {
        return Err(Error::FrameEdgeOn);
    }
    Ok(DecalSampling {
        visibility,
        wrapped,
        footprints,
        unmapped,
        timings,
    })
}

/// The visibility rule along a projected frame's view at `control`'s detail.
fn projected_visibility<'a>(
    prepared: &'a PreparedScene,
    frame: &Frame,
    control: BakeControl<'_>,
) -> Visibility<'a> {
    // A preview's grid is kept for the bakes of its frame after it (the drag's end).
    let preview = matches!(control.detail, Detail::Preview(_));
    let grid = prepared
        .view_grids
        .grid(frame, preview, || Visibility::grid_of(&prepared.bvh, frame));
    Visibility::with_grid(
        &prepared.bvh,
        &prepared.scene,
        frame,
        prepared.diagonal,
        control.detail.visibility_map_size(),
        grid,
    )
}

/// The guiding curves of `network` over the sampled frame.
pub fn sampled_curves(
    prepared: &PreparedScene,
    sampling: &DecalSampling<'_>,
    frame: &Frame,
    network: &Network,
) -> Vec<GuidingCurve> {
    sampled_line_curves(prepared, sampling, frame, &network.lines())
        .into_iter()
        .flatten()
        .collect()
}

/// The guiding curves of each of `lines` on a sampling, in their order.
pub fn sampled_line_curves(
    prepared: &PreparedScene,
    sampling: &DecalSampling<'_>,
    frame: &Frame,
    lines: &[NetworkLine],
) -> Vec<Vec<GuidingCurve>> {
    let input = SectionInput {
        scene: &prepared.scene,
        charts: &prepared.charts,
        welded: &prepared.welded,
    };
    curves_per_line(
        &input,
        sampling.visibility.as_ref(),
        sampling.map(frame),
        lines,
    )
}

/// Finishes a bake on its sampling: the curves of `network`, the maps and their errors.
///
/// # Errors
/// [`Error::FrameHitsNothing`] when no texel is covered, [`Error::Cancelled`].
pub fn bake_sampled(
    prepared: &PreparedScene,
    sampling: DecalSampling<'_>,
    frame: &Frame,
    network: &Network,
    method: Method,
    warp: WarpOptions,
    control: BakeControl<'_>,
) -> Result<DecalBake> {
    let mut timings = sampling.timings;
    let t = Instant::now();
    control.report(&Stage::GuidingCurves);
    let (r, s) = sampling.occupied();
    let network = &network.fitted(r, s);
    let curves = if method == Method::Warp {
        sampled_curves(prepared, &sampling, frame, network)
    } else {
        Vec::new()
    };
    timings.sections = ms(t);
    let mut materials = Vec::new();
    let unmapped = sampling.unmapped;
    control.report(if method == Method::Warp {
        &Stage::Warp
    } else {
        &Stage::Projection
    });
    let held: Vec<_> = network.held_cells().copied().collect();
    for fp in sampling.footprints {
        control.check()?;
        let t = Instant::now();
        let bake = material_bake(fp, &curves, &held, method, warp);
        timings.warp += ms(t);
        if bake.texels_covered > 0 {
            materials.push(bake);
        }
    }
    if materials.is_empty() && unmapped.is_empty() {
        return Err(Error::FrameHitsNothing);
    }
    Ok(DecalBake {
        curves,
        materials,
        unmapped,
        timings,
        wrapped: sampling.wrapped,
        network: network.clone(),
    })
}

/// A network's curves and warps already made on a sampling (by the `auto` search), with the
/// time they took.
#[derive(Clone, Default)]
pub struct Warped {
    /// The guiding curves.
    pub curves: Vec<GuidingCurve>,
    /// One warp per footprint of the sampling, in order.
    pub warps: Vec<WarpMap>,
    /// Time of the curves, ms.
    pub sections_ms: f64,
    /// Time of the warps, ms.
    pub warp_ms: f64,
}

/// Finishes a warp bake on its sampling from curves and warps already made on `network`.
///
/// # Errors
/// [`Error::FrameHitsNothing`] when no texel is covered.
pub fn bake_warped(
    sampling: DecalSampling<'_>,
    warped: Warped,
    network: &Network,
) -> Result<DecalBake> {
    let mut timings = sampling.timings;
    timings.sections = warped.sections_ms;
    timings.warp = warped.warp_ms;
    let materials: Vec<MaterialBake> = sampling
        .footprints
        .into_iter()
        .zip(warped.warps)
        .map(|(fp, warp)| mapped_bake(fp, warp.rs, warp.constrained, warp.held, Method::Warp))
        .filter(|m| m.texels_covered > 0)
        .collect();
    if materials.is_empty() && sampling.unmapped.is_empty() {
        return Err(Error::FrameHitsNothing);
    }
    Ok(DecalBake {
        curves: warped.curves,
        materials,
        unmapped: sampling.unmapped,
        timings,
        wrapped: sampling.wrapped,
        network: network.clone(),
    })
}

/// The naive map: the affine fit of the exact coordinates over the texels inside the frame.
fn naive_map(fp: &Footprint) -> Vec<Option<DVec2>> {
    let texel_pos = |texel: u32| {
        let (i, j) = fp.texel_xy(texel);
        DVec2::new(f64::from(i) + 0.5, f64::from(j) + 0.5)
    };
    let inside: Vec<_> = fp.samples.iter().filter(|s| s.inside()).collect();
    let uv: Vec<DVec2> = inside.iter().map(|s| texel_pos(s.texel)).collect();
    let exact: Vec<DVec2> = inside.iter().map(|s| s.exact).collect();
    match naive_affine_fit(&uv, &exact) {
        Some(fit) => fp
            .samples
            .iter()
            .map(|s| Some(fit.eval(texel_pos(s.texel))))
            .collect(),
        None => vec![None; fp.samples.len()],
    }
}

fn material_bake(
    fp: Footprint,
    curves: &[GuidingCurve],
    held: &[RefinedCell],
    method: Method,
    options: WarpOptions,
) -> MaterialBake {
    let (map, constrained, texels_held) = match method {
        Method::Exact => (
            fp.samples
                .par_iter()
                .map(|s| Some(s.exact))
                .collect::<Vec<_>>(),
            0,
            0,
        ),
        Method::Warp => {
            let warp = grid_warp(&fp, curves, held, options);
            (warp.rs, warp.constrained, warp.held)
        }
        Method::Naive => (naive_map(&fp), 0, 0),
    };
    mapped_bake(fp, map, constrained, texels_held, method)
}

/// The decal on one material from its map (`constrained` and `texels_held` texels held by the
/// warp): coverage, errors, warnings.
fn mapped_bake(
    fp: Footprint,
    map: Vec<Option<DVec2>>,
    constrained: usize,
    texels_held: usize,
    method: Method,
) -> MaterialBake {
    let mut warnings = Vec::new();
    let covered: Vec<bool> = map
        .par_iter()
        .map(|m| m.is_some_and(inside_frame))
        .collect();
    let kept: Vec<usize> = (0..covered.len())
        .into_par_iter()
        .filter(|&k| covered[k])
        .collect();
    // Samples are 72 bytes: at 4096² each pass over millions of them costs ~10 ms, so each is
    // read twice here (its texel and exact point; its flags), not once per statistic.
    let (mut uv, mut exact) = (Vec::new(), Vec::new());
    kept.par_iter()
        .map(|&k| {
            let s = &fp.samples[k];
            let (i, j) = fp.texel_xy(s.texel);
            (DVec2::new(f64::from(i) + 0.5, f64::from(j) + 0.5), s.exact)
        })
        .unzip_into_vecs(&mut uv, &mut exact);
    let distances: Vec<f64> = kept
        .par_iter()
        .zip(&exact)
        .map(|(&k, e)| (map[k].unwrap_or_default() - *e).length())
        .collect();
    let (shared, inside_exact) = fp
        .samples
        .par_iter()
        .zip(&covered)
        .map(|(s, &c)| (usize::from(c && s.shared), usize::from(s.inside())))
        .reduce(|| (0, 0), |a, b| (a.0 + b.0, a.1 + b.1));
    let texels_covered = distances.len();
    let shared_fraction = if texels_covered > 0 {
        shared as f64 / texels_covered as f64
    } else {
        0.0
    };
    if shared_fraction > SHARED_LIMIT {
        warnings.push(Warning::SharedTexels {
            fraction: shared_fraction,
        });
    }
    if fp.skipped_triangles > 0 {
        warnings.push(Warning::TiledTriangles {
            count: fp.skipped_triangles,
        });
    }
    if method == Method::Warp && inside_exact > 0 {
        let missed = inside_exact.saturating_sub(texels_covered) as f64 / inside_exact as f64;
        if missed > 0.02 {
            warnings.push(Warning::CurvesMissFootprint { fraction: missed });
        }
    }
    // Both statistics select a percentile of millions of texels at 4096²: one on each core.
    let (error, naive_error) = rayon::join(
        || ErrorStats::of(distances),
        || naive_affine_error(&uv, &exact),
    );
    MaterialBake {
        weights: vec![1.0; fp.samples.len()],
        material: fp.material,
        error,
        naive_error,
        footprint: fp,
        map,
        covered,
        texels_covered,
        shared_fraction,
        constrained,
        texels_held,
        warnings,
    }
}
