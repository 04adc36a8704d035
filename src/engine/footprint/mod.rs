//! The decal's footprint in one material's texture: for every texel, the surface point it
//! shows (rasterising the material's triangles in UV space), which of those points the frame
//! sees (the visibility rule), and which texels also belong to other surface points (texture
//! space the model reuses: mirrored halves, tiled UVs).

use std::collections::{HashMap, HashSet};
use std::sync::atomic::{AtomicBool, Ordering};

use glam::{DVec2, DVec3};
use rayon::prelude::*;

use super::frame::inside_frame;
use super::frame_map::FrameMap;
use super::scene::Scene;
use super::texels::divisor::Divisor;
use super::texels::uv_raster::{Landing, landing, rasterize, uv_area};
pub use super::visibility::Visibility;
use front_samples::{BATCH_TEXELS, FrontSamples};

pub use super::texels::texel_lookup::{NONE, TexelLookup};

mod front_samples;
mod texel_slots;

/// How far outside the frame (in frame fractions) texels are kept, so the warp has room to
/// extrapolate past the boundary curves.
const FRAME_MARGIN: f64 = 0.03;

/// The surface behind a texture, near a decal.
#[derive(Clone, Debug)]
pub struct Footprint {
    /// Material index.
    pub material: u32,
    /// Texture width in texels.
    pub width: u32,
    /// Texture height in texels.
    pub height: u32,
    /// Per texel, the index of its sample, or [`NONE`].
    pub lookup: TexelLookup,
    /// Visible samples within the frame and its margin, sorted by texel.
    pub samples: Vec<TexelSample>,
    /// Triangles under the frame left out because their UVs tile over the texture many times.
    pub skipped_triangles: usize,
    /// Whether some triangle of the material spans more than the whole texture (tiled UVs).
    pub tiled: bool,
    /// The width as a divisor: texel to column and row without a division.
    columns: Divisor,
}

/// One texel's surface point.
#[derive(Clone, Copy, Debug)]
pub struct TexelSample {
    /// Texel index, `j * width + i`.
    pub texel: u32,
    /// Scene triangle.
    pub tri: u32,
    /// UV chart of the triangle.
    pub chart: u32,
    /// Which repetition of the texture the texel's unwrapped UV lies in.
    pub tile: [i32; 2],
    /// The connected piece of texture space it belongs to: chart and tile together (dense id).
    pub patch: u32,
    /// World-space point.
    pub point: DVec3,
    /// Exact frame coordinates (projection of `point`).
    pub exact: DVec2,
    /// Whether other surface points map to this texel too.
    pub shared: bool,
}

impl TexelSample {
    /// Whether the exact projection puts this texel inside the frame.
    pub fn inside(&self) -> bool {
        inside_frame(self.exact)
    }
}

/// A patch's key: the chart and the repetition of the texture.
type PatchKey = (u32, [i32; 2]);

/// The texture's lookup and its samples (texel order) from each band's, the patches numbered in
/// order of first appearance; the bands copied into one list on all cores.
fn chosen_samples(
    per_band: Vec<Vec<TexelSample>>,
    w: u32,
    h: u32,
) -> (TexelLookup, Vec<TexelSample>) {
    let patches = patch_numbers(&per_band);
    let mut starts = Vec::with_capacity(per_band.len() + 1);
    starts.push(0);
    for band in &per_band {
        starts.push(starts[starts.len() - 1] + band.len());
    }
    let total = starts[per_band.len()];
    let mut samples = Vec::new();
    (0..total)
        .into_par_iter()
        .with_min_len(1 << 12)
        // A worker's run of indices lies in one band or a few in a row: found once, followed.
        .map_init(
            || (0usize, None::<(PatchKey, u32)>),
            |(band, last), k| {
                if !(starts[*band]..starts[*band + 1]).contains(&k) {
                    *band = starts.partition_point(|&s| s <= k) - 1;
                }
                let mut s = per_band[*band][k - starts[*band]];
                let key = (s.chart, s.tile);
                s.patch = match *last {
                    Some((k, p)) if k == key => p,
                    _ => {
                        let p = patches.get(&key).copied().unwrap_or(0);
                        *last = Some((key, p));
                        p
                    }
                };
                s
            },
        )
        .collect_into_vec(&mut samples);
    drop(per_band);
    let texels: Vec<u32> = samples.par_iter().map(|s| s.texel).collect();
    (TexelLookup::of_sorted(w, h, &texels), samples)
}

/// Each (chart, tile) of the bands' samples numbered as a texel-order scan meets it: each
/// band's keys in order on all cores, then merged in band order.
fn patch_numbers(per_band: &[Vec<TexelSample>]) -> HashMap<PatchKey, u32> {
    let firsts: Vec<Vec<PatchKey>> = per_band
        .par_iter()
        .map(|band| {
            let (mut seen, mut order) = (HashSet::new(), Vec::new());
            let mut last = None;
            for s in band {
                let key = (s.chart, s.tile);
                // Runs of one patch skip the set.
                if last != Some(key) {
                    last = Some(key);
                    if seen.insert(key) {
                        order.push(key);
                    }
                }
            }
            order
        })
        .collect();
    let mut patches = HashMap::new();
    for key in firsts.into_iter().flatten() {
        let next = patches.len() as u32;
        patches.entry(key).or_insert(next);
    }
    patches
}

/// Surface points of one texel closer than this are one point (texture space not shared).
fn same_point_eps(scene: &Scene) -> f64 {
    1e-5 * scene.diagonal()
}

fn barycentric_point(c: [DVec3; 3], w: [f64; 3]) -> DVec3 {
    c[0] * w[0] + c[1] * w[1] + c[2] * w[2]
}

fn texel_corners(scene: &Scene, tri: usize, width: u32, height: u32) -> [DVec2; 3] {
    let scale = DVec2::new(f64::from(width), f64::from(height));
    scene.uv_corners(tri).map(|uv| uv * scale)
}

/// Whether a triangle (corners in texel units) lands, unwrapped, inside the texture and only on
/// tiles of `lookup` that hold no sample, or on no texel centre: rasterising it would find none
/// of the footprint's texels.
fn on_empty_tiles(lookup: &TexelLookup, corners_px: [DVec2; 3], w: u32, h: u32) -> bool {
    match landing(corners_px, w, h) {
        Landing::Nowhere => true,
        Landing::Inside(i0, i1, j0, j1) => !lookup.box_may_hold((i0, i1), (j0, j1)),
        Landing::Wrapping => false,
    }
}

/// The footprint of a frame on one material with a texture of `width × height`; `None` when
/// no visible texel of it lies inside the frame. `visibility` is the rule of a projected decal
/// (`None` for a wrapped one, which goes round the back).
pub fn footprint(
    scene: &Scene,
    charts: &[u32],
    visibility: Option<&Visibility>,
    map: FrameMap,
    material: u32,
    width: u32,
    height: u32,
) -> Option<Footprint> {
    let texture = (material, width, height);
    footprint_batched(scene, charts, visibility, map, texture, BATCH_TEXELS)
}

/// As [`footprint`] (`texture`: material, width, height), rasterising at most `batch_texels`
/// texels at a time.
fn footprint_batched(
    scene: &Scene,
    charts: &[u32],
    visibility: Option<&Visibility>,
    map: FrameMap,
    texture: (u32, u32, u32),
    batch_texels: u64,
) -> Option<Footprint> {
    let (material, width, height) = texture;
    let (w, h) = (width, height);
    let tile = u64::from(w) * u64::from(h);
    let tris: Vec<usize> = (0..scene.triangles.len())
        .filter(|&t| scene.triangle_material[t] == material)
        .collect();
    // Triangles seen edge-on take no projected decal (they still hide what lies behind them).
    let near_frame = |t: usize| !map.edge_on(scene, t) && map.reaches(scene, t, FRAME_MARGIN);
    let (candidates, others): (Vec<usize>, Vec<usize>) =
        tris.par_iter().partition(|&&t| near_frame(t));
    if candidates.is_empty() || front_samples::overlap_too_much(scene, &candidates, w, h) {
        return None;
    }
    // Pass A: texels of the triangles near the frame, kept where visible and near the frame.
    let mut skipped_triangles = 0;
    let pass = FrontSamples::new(scene, charts, visibility, map, (w, h), &candidates);
    let per_band = pass.samples(&candidates, batch_texels, &mut skipped_triangles);
    let (lookup, mut samples) = chosen_samples(per_band, w, h);
    if !samples.iter().any(TexelSample::inside) {
        return None;
    }
    let same_eps = same_point_eps(scene);
    // Pass B: the material's other triangles, wherever they land on the footprint's texels
    // (one landing only on tiles that hold none of them is not rasterised). Once one of them
    // spans the whole texture (tiled UVs) every texel is shared whatever the others cover, so
    // the rest is not rasterised (the car's tiled material: 11 s of rasterising, for nothing).
    let columns = Divisor::new(w);
    let huge = |t: usize| uv_area(scene.uv_corners(t)) >= 1.0;
    let tiled_flag = AtomicBool::new(others.par_iter().any(|&t| huge(t)));
    let hits: Vec<Vec<u32>> = others
        .par_iter()
        .map(|&t| {
            let mut out = Vec::new();
            if tiled_flag.load(Ordering::Relaxed) {
                return out;
            }
            let c = scene.corners(t);
            let corners = texel_corners(scene, t, w, h);
            if on_empty_tiles(&lookup, corners, w, h) {
                return out;
            }
            let ok = rasterize(corners, w, h, tile, |texel, _, bary| {
                let (y, x) = columns.div_rem(texel);
                let k = lookup.at(x, y);
                if k != NONE
                    && (samples[k as usize].point - barycentric_point(c, bary)).length() > same_eps
                {
                    out.push(k);
                }
            });
            if !ok {
                tiled_flag.store(true, Ordering::Relaxed);
            }
            out
        })
        .collect();
    let tiled = tiled_flag.into_inner();
    if tiled {
        samples.iter_mut().for_each(|s| s.shared = true);
    } else {
        for k in hits.into_iter().flatten() {
            samples[k as usize].shared = true;
        }
    }
    Some(Footprint {
        material,
        width: w,
        height: h,
        lookup,
        samples,
        skipped_triangles,
        tiled,
        columns,
    })
}

/// Whether the frame sees triangles of `material` whose UVs cannot carry a decal on a
/// `width × height` texture: spanning it so many times that no footprint can hold them (left
/// out of [`footprint`]), or collapsed to (nearly) no texel. The decal cannot decorate them
/// without a layout of their own.
pub fn unmapped_under_frame(
    scene: &Scene,
    visibility: Option<&Visibility>,
    map: FrameMap,
    material: u32,
    width: u32,
    height: u32,
) -> bool {
    let texels = f64::from(width) * f64::from(height);
    if overlapping_under_frame(scene, map, material, width, height) {
        return true;
    }
    (0..scene.triangles.len())
        .into_par_iter()
        .filter(|&t| scene.triangle_material[t] == material)
        .any(|t| {
            let uv = scene.uv_corners(t);
            let span = uv[0].max(uv[1]).max(uv[2]) - uv[0].min(uv[1]).min(uv[2]);
            let tiled = span.x * span.y > 4.0;
            let collapsed = uv_area(uv) * texels < 0.5;
            let c = scene.corners(t);
            let flat = (c[1] - c[0]).cross(c[2] - c[0]).length() <= 1e-12 * scene.diagonal();
            if !(tiled || collapsed) || flat {
                return false;
            }
            let centroid = (c[0] + c[1] + c[2]) / 3.0;
            map.at(scene, t as u32, centroid).is_some_and(inside_frame)
                && visibility.is_none_or(|v| v.visible(centroid))
        })
}

/// Whether the material's triangles under the frame overlap in texture space past what a
/// footprint rasterises (every quad mapped to the whole texture): [`footprint`] leaves such a
/// material out, and it needs a layout of its own.
fn overlapping_under_frame(
    scene: &Scene,
    map: FrameMap,
    material: u32,
    width: u32,
    height: u32,
) -> bool {
    let under: Vec<usize> = (0..scene.triangles.len())
        .into_par_iter()
        .filter(|&t| scene.triangle_material[t] == material && map.reaches(scene, t, FRAME_MARGIN))
        .collect();
    front_samples::overlap_too_much(scene, &under, width, height)
}

impl Footprint {
    /// Texel column and row of a sample.
    #[inline]
    pub fn texel_xy(&self, texel: u32) -> (u32, u32) {
        let (j, i) = self.columns.div_rem(texel);
        (i, j)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::engine::frame::{Frame, FrameSpec};
    use crate::engine::pipeline::PreparedScene;
    use crate::engine::scene::Material;

    /// A 10×10 grid of quads in z = 0 over [-1, 1]², every quad mapped to the whole texture.
    fn overlapping_quads() -> Scene {
        let (mut positions, mut uvs, mut tris) = (Vec::new(), Vec::new(), Vec::new());
        for j in 0..10 {
            for i in 0..10 {
                let (x, y) = (-1.0 + 0.2 * f64::from(i), -1.0 + 0.2 * f64::from(j));
                let k = positions.len() as u32;
                for (dx, dy, u, v) in [
                    (0.0, 0.0, 0.0, 1.0),
                    (0.2, 0.0, 1.0, 1.0),
                    (0.0, 0.2, 0.0, 0.0),
                    (0.2, 0.2, 1.0, 0.0),
                ] {
                    positions.push(DVec3::new(x + dx, y + dy, 0.0));
                    uvs.push(DVec2::new(u, v));
                }
                tris.push([k, k + 1, k + 2]);
                tris.push([k + 1, k + 3, k + 2]);
            }
        }
        let mut scene = Scene::default();
        scene.materials.push(Material {
            name: "tiles".into(),
            base_color_factor: [1.0; 4],
            texture: None,
            maps: Default::default(),
        });
        scene.push_mesh(&positions, &uvs, &tris, 0);
        scene.compute_missing_normals();
        scene
    }

    #[test]
    fn batches_give_the_footprint_of_one_pass() {
        let prepared = PreparedScene::new(overlapping_quads());
        let frame = Frame::new(&FrameSpec {
            center: [0.0, 0.0, 1.0],
            view: [0.0, 0.0, -1.0],
            up: [0.0, 1.0, 0.0],
            size: [1.6, 1.6],
        })
        .expect("frame");
        let vis = Visibility::new(&prepared.bvh, &prepared.scene, &frame, prepared.diagonal);
        let run = |batch| {
            footprint_batched(
                &prepared.scene,
                &prepared.charts,
                Some(&vis),
                FrameMap::projected(&frame),
                (0, 32, 32),
                batch,
            )
            .expect("footprint")
        };
        let (one, many) = (run(BATCH_TEXELS), run(600));
        assert_eq!(
            front_samples::batches(&prepared.scene, &(0..200).collect::<Vec<_>>(), 32, 32, 600)
                .len(),
            200,
            "one triangle a batch"
        );
        assert_eq!(one.lookup, many.lookup);
        assert_eq!(one.samples.len(), many.samples.len());
        assert!(one.samples.len() > 900, "{}", one.samples.len());
        for (a, b) in one.samples.iter().zip(&many.samples) {
            assert_eq!((a.texel, a.tri, a.shared), (b.texel, b.tri, b.shared));
            assert!((a.point - b.point).length() < 1e-12);
        }
        assert!(
            one.samples.iter().all(|s| s.shared),
            "every texel is used a hundred times"
        );
    }
}
