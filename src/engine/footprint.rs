//! The decal's footprint in one material's texture: for every texel, the surface point it
//! shows (rasterising the material's triangles in UV space), which of those points the frame
//! sees (the visibility rule), and which texels also belong to other surface points (texture
//! space the model reuses: mirrored halves, tiled UVs).

use glam::{DVec2, DVec3};
use rayon::prelude::*;

use super::divisor::Divisor;
use super::frame::{Frame, inside_frame};
use super::scene::Scene;
use super::uv_raster::{rasterize, rasterize_rows, texel_rows, uv_area};
pub use super::visibility::Visibility;

pub use super::texel_lookup::{NONE, TexelLookup};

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

#[derive(Clone, Copy)]
struct RawSample {
    texel: u32,
    tile: [i32; 2],
    tri: u32,
    point: DVec3,
    /// Whether the frame sees the point (`None`: too far outside the frame to ask).
    keep: Option<bool>,
}

/// The samples of one texel, reduced: the nearest visible one near the frame (with its depth
/// along V), and whether the texel holds surface points apart from each other (texture space
/// shared by other surface).
struct TexelGroup {
    texel: u32,
    best: Option<(f64, RawSample)>,
    first: DVec3,
    differs: bool,
}

/// Most texels rasterised in one batch of pass A (about 100 MB of samples).
const BATCH_TEXELS: u64 = 1 << 21;

/// The candidate triangles in batches of at most [`BATCH_TEXELS`] texels of UV bounding box
/// (one batch where they all fit together, as on any ordinary model).
fn batches(scene: &Scene, tris: &[usize], w: u32, h: u32, batch_texels: u64) -> Vec<Vec<usize>> {
    let texels = |t: usize| {
        let c = texel_corners(scene, t, w, h);
        let size = c[0].max(c[1]).max(c[2]) - c[0].min(c[1]).min(c[2]);
        let n = (size.x.max(0.0) + 1.0) * (size.y.max(0.0) + 1.0);
        if n.is_finite() { n as u64 } else { u64::MAX }
    };
    let sizes: Vec<u64> = tris.par_iter().map(|&t| texels(t)).collect();
    let total = sizes.iter().fold(0u64, |a, &b| a.saturating_add(b));
    // Up to four times the texture (any ordinary model) the samples all fit at once.
    let at_once = if batch_texels == BATCH_TEXELS {
        BATCH_TEXELS.max(4 * u64::from(w) * u64::from(h))
    } else {
        batch_texels
    };
    if total <= at_once {
        return vec![tris.to_vec()];
    }
    let mut out = vec![Vec::new()];
    let mut filled = 0u64;
    for (&t, &n) in tris.iter().zip(&sizes) {
        if filled > 0 && filled.saturating_add(n) > batch_texels {
            out.push(Vec::new());
            filled = 0;
        }
        filled = filled.saturating_add(n);
        if let Some(last) = out.last_mut() {
            last.push(t);
        }
    }
    out
}

/// The order of `raw` by (texel, triangle, tile), as a full sort would order it, by one counting
/// pass over the texels it spans (most hold one or two samples) and a sort of each texel's few:
/// profiled at 4096², the general sort of millions of samples was 6% of a bake. Indices, so the
/// samples themselves are not moved.
fn texel_order(raw: &[RawSample]) -> Vec<u32> {
    let (Some(lo), Some(hi)) = (
        raw.iter().map(|s| s.texel).min(),
        raw.iter().map(|s| s.texel).max(),
    ) else {
        return Vec::new();
    };
    let mut starts = vec![0u32; (hi - lo) as usize + 2];
    for s in raw {
        starts[(s.texel - lo) as usize + 1] += 1;
    }
    for k in 1..starts.len() {
        starts[k] += starts[k - 1];
    }
    let mut fill = starts.clone();
    let mut order = vec![0u32; raw.len()];
    for (i, s) in raw.iter().enumerate() {
        let slot = &mut fill[(s.texel - lo) as usize];
        order[*slot as usize] = i as u32;
        *slot += 1;
    }
    for w in starts.windows(2) {
        let group = &mut order[w[0] as usize..w[1] as usize];
        if group.len() > 1 {
            group.sort_unstable_by_key(|&i| (raw[i as usize].tri, raw[i as usize].tile));
        }
    }
    order
}

/// Samples taken in `order` (by texel), reduced to one group per texel.
fn reduce(raw: &[RawSample], order: &[u32], frame: &Frame, eps: f64) -> Vec<TexelGroup> {
    let eps2 = eps * eps;
    let mut out: Vec<TexelGroup> = Vec::new();
    for s in order.iter().map(|&i| raw[i as usize]) {
        let candidate = (s.keep == Some(true)).then(|| (frame.depth(s.point), s));
        match out.last_mut() {
            Some(g) if g.texel == s.texel => {
                if !g.differs {
                    g.differs = (s.point - g.first).length_squared() > eps2;
                }
                if let Some(c) = candidate
                    && g.best.is_none_or(|(d, _)| c.0 < d)
                {
                    g.best = Some(c);
                }
            }
            _ => out.push(TexelGroup {
                texel: s.texel,
                best: candidate,
                first: s.point,
                differs: false,
            }),
        }
    }
    out
}

/// Two texel-sorted group lists merged into one (earlier batches win ties).
fn merge(a: Vec<TexelGroup>, b: Vec<TexelGroup>, eps: f64) -> Vec<TexelGroup> {
    let mut out = Vec::with_capacity(a.len().max(b.len()));
    let (mut a, mut b) = (a.into_iter().peekable(), b.into_iter().peekable());
    loop {
        let next = match (a.peek(), b.peek()) {
            (Some(x), Some(y)) if x.texel == y.texel => {
                let (mut x, y) = (a.next(), b.next());
                if let (Some(x), Some(y)) = (x.as_mut(), y) {
                    x.differs |= y.differs || (y.first - x.first).length() > eps;
                    if let Some(c) = y.best
                        && x.best.is_none_or(|(d, _)| c.0 < d)
                    {
                        x.best = Some(c);
                    }
                }
                x
            }
            (Some(x), Some(y)) if x.texel < y.texel => a.next(),
            (Some(_), Some(_)) | (None, Some(_)) => b.next(),
            (Some(_), None) => a.next(),
            (None, None) => break,
        };
        out.extend(next);
    }
    out
}

fn flatten(lists: Vec<Vec<TexelGroup>>) -> Vec<TexelGroup> {
    let mut all = Vec::with_capacity(lists.iter().map(Vec::len).sum());
    lists.into_iter().for_each(|list| all.extend(list));
    all
}

/// The texture's lookup and its samples (texel order) from each band's texel-sorted groups: the
/// front-most visible sample of each texel, its patch numbered in order of first appearance.
fn chosen_samples(
    groups: Vec<Vec<TexelGroup>>,
    charts: &[u32],
    frame: &Frame,
    w: u32,
    h: u32,
) -> (TexelLookup, Vec<TexelSample>) {
    let per_band: Vec<Vec<TexelSample>> = groups
        .into_par_iter()
        .map(|band| {
            band.into_iter()
                .filter_map(|g| {
                    let (_, chosen) = g.best?;
                    Some(TexelSample {
                        texel: g.texel,
                        tri: chosen.tri,
                        chart: charts[chosen.tri as usize],
                        tile: chosen.tile,
                        patch: 0,
                        point: chosen.point,
                        exact: frame.frame_coords(chosen.point),
                        shared: g.differs,
                    })
                })
                .collect()
        })
        .collect();
    let mut samples = Vec::with_capacity(per_band.iter().map(Vec::len).sum());
    per_band.into_iter().for_each(|band| samples.extend(band));
    // Patches numbered as a texel-order scan meets them; runs of one patch skip the map.
    let mut patches: std::collections::HashMap<(u32, [i32; 2]), u32> =
        std::collections::HashMap::new();
    let mut last: Option<((u32, [i32; 2]), u32)> = None;
    for s in &mut samples {
        let key = (s.chart, s.tile);
        s.patch = match last {
            Some((k, p)) if k == key => p,
            _ => {
                let next = patches.len() as u32;
                let p = *patches.entry(key).or_insert(next);
                last = Some((key, p));
                p
            }
        };
    }
    let entries = samples.iter().enumerate().map(|(k, s)| (s.texel, k as u32));
    (TexelLookup::new(w, h, entries), samples)
}

fn barycentric_point(c: [DVec3; 3], w: [f64; 3]) -> DVec3 {
    c[0] * w[0] + c[1] * w[1] + c[2] * w[2]
}

fn texel_corners(scene: &Scene, tri: usize, width: u32, height: u32) -> [DVec2; 3] {
    let scale = DVec2::new(f64::from(width), f64::from(height));
    scene.uv_corners(tri).map(|uv| uv * scale)
}

/// Texture rows per band: a band's samples are gathered, sorted and reduced together, in cache
/// and on every core, and the bands' texel ranges follow each other.
const BAND_ROWS: i64 = 32;

/// Each band's pieces of `tris`: a triangle and the unwrapped rows of it that wrap into the
/// band. Triangles whose bounding box spans over four textures' texels are left out and counted
/// in `skipped`.
fn band_pieces(
    scene: &Scene,
    tris: &[usize],
    w: u32,
    h: u32,
    skipped: &mut usize,
) -> Vec<Vec<(u32, (i64, i64))>> {
    let (hi, limit) = (i64::from(h), 4 * u64::from(w) * u64::from(h));
    let rows: Vec<Option<(i64, i64)>> = tris
        .par_iter()
        .map(|&t| texel_rows(texel_corners(scene, t, w, h), limit))
        .collect();
    let mut bands = vec![Vec::new(); (hi as usize).div_ceil(BAND_ROWS as usize)];
    for (&t, r) in tris.iter().zip(rows) {
        let Some((first, last)) = r else {
            *skipped += 1;
            continue;
        };
        let mut j = first;
        while j <= last {
            let wrapped = j.rem_euclid(hi);
            let band = wrapped / BAND_ROWS;
            let end = last.min(j + ((band + 1) * BAND_ROWS).min(hi) - 1 - wrapped);
            bands[band as usize].push((t as u32, (j, end)));
            j = end + 1;
        }
    }
    bands
}

/// The footprint of a frame on one material with a texture of `width × height`; `None` when
/// no visible texel of it lies inside the frame.
pub fn footprint(
    scene: &Scene,
    charts: &[u32],
    visibility: &Visibility,
    frame: &Frame,
    material: u32,
    width: u32,
    height: u32,
) -> Option<Footprint> {
    let texture = (material, width, height);
    footprint_batched(scene, charts, visibility, frame, texture, BATCH_TEXELS)
}

/// As [`footprint`] (`texture`: material, width, height), rasterising at most `batch_texels`
/// texels at a time.
fn footprint_batched(
    scene: &Scene,
    charts: &[u32],
    visibility: &Visibility,
    frame: &Frame,
    texture: (u32, u32, u32),
    batch_texels: u64,
) -> Option<Footprint> {
    let (material, width, height) = texture;
    let (w, h) = (width, height);
    let tile = u64::from(w) * u64::from(h);
    let tris: Vec<usize> = (0..scene.triangles.len())
        .filter(|&t| scene.triangle_material[t] == material)
        .collect();
    let lo = -FRAME_MARGIN;
    let hi = 1.0 + FRAME_MARGIN;
    let near_frame = |t: usize| {
        let rs = scene.corners(t).map(|p| frame.frame_coords(p));
        let mn = rs[0].min(rs[1]).min(rs[2]);
        let mx = rs[0].max(rs[1]).max(rs[2]);
        mx.x >= lo && mn.x <= hi && mx.y >= lo && mn.y <= hi
    };
    let (candidates, others): (Vec<usize>, Vec<usize>) =
        tris.par_iter().partition(|&&t| near_frame(t));
    if candidates.is_empty() {
        return None;
    }
    // Pass A: texels of the triangles near the frame, kept where visible and near the frame.
    // Triangles go in batches of at most BATCH_TEXELS rasterised texels, each batch reduced to
    // one group per texel and merged, so memory follows the texture, not how many times its
    // texels overlap (a model whose every quad covers the whole texture).
    let same_eps = 1e-5 * scene.diagonal();
    let mut skipped_triangles = 0;
    // Each band's groups, texel-sorted; bands follow each other in texel order.
    let mut groups: Vec<Vec<TexelGroup>> = Vec::new();
    // Triangles with nothing in front need no ray per texel.
    let mut clear = vec![false; scene.triangles.len()];
    let proven: Vec<bool> = candidates
        .par_iter()
        .map(|&t| visibility.nothing_in_front(&scene.corners(t)))
        .collect();
    candidates
        .iter()
        .zip(proven)
        .for_each(|(&t, p)| clear[t] = p);
    for batch in batches(scene, &candidates, w, h, batch_texels) {
        let bands = band_pieces(scene, &batch, w, h, &mut skipped_triangles);
        let near = |p: DVec3| {
            let rs = frame.frame_coords(p);
            rs.x >= lo && rs.x <= hi && rs.y >= lo && rs.y <= hi
        };
        let reduced: Vec<Vec<TexelGroup>> = bands
            .par_iter()
            // One sample buffer per worker, kept from band to band.
            .map_init(Vec::new, |raw, pieces| {
                raw.clear();
                for &(t, rows) in pieces {
                    let mut hint = None;
                    let open = clear[t as usize];
                    let c = scene.corners(t as usize);
                    let corners = texel_corners(scene, t as usize, w, h);
                    rasterize_rows(corners, w, h, rows, |texel, tile, bary| {
                        let point = barycentric_point(c, bary);
                        let keep = near(point)
                            .then(|| open || visibility.visible_hinted(point, &mut hint));
                        raw.push(RawSample {
                            texel,
                            tile,
                            tri: t,
                            point,
                            keep,
                        });
                    });
                }
                // Fully ordered, so ties in depth go the same way on every run.
                reduce(raw, &texel_order(raw), frame, same_eps)
            })
            .collect();
        groups = if groups.is_empty() {
            reduced
        } else {
            // Rare (overlap past a batch): one texel-sorted list of both.
            vec![merge(flatten(groups), flatten(reduced), same_eps)]
        };
    }
    let (lookup, mut samples) = chosen_samples(groups, charts, frame, w, h);
    if !samples.iter().any(TexelSample::inside) {
        return None;
    }
    // Pass B: the material's other triangles, wherever they land on the footprint's texels.
    let mut tiled = false;
    let columns = Divisor::new(w);
    let hits: Vec<(Vec<u32>, bool)> = others
        .par_iter()
        .map(|&t| {
            let c = scene.corners(t);
            let mut out = Vec::new();
            let huge = uv_area(scene.uv_corners(t)) >= 1.0;
            let ok = !huge
                && rasterize(
                    texel_corners(scene, t, w, h),
                    w,
                    h,
                    tile,
                    |texel, _, bary| {
                        let (y, x) = columns.div_rem(texel);
                        let k = lookup.at(x, y);
                        if k != NONE
                            && (samples[k as usize].point - barycentric_point(c, bary)).length()
                                > same_eps
                        {
                            out.push(k);
                        }
                    },
                );
            (out, !ok)
        })
        .collect();
    for (ks, over) in hits {
        tiled |= over;
        for k in ks {
            samples[k as usize].shared = true;
        }
    }
    if tiled {
        samples.iter_mut().for_each(|s| s.shared = true);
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
    visibility: &Visibility,
    frame: &Frame,
    material: u32,
    width: u32,
    height: u32,
) -> bool {
    let texels = f64::from(width) * f64::from(height);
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
            inside_frame(frame.frame_coords(centroid)) && visibility.visible(centroid)
        })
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
    use crate::engine::frame::FrameSpec;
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
                &vis,
                &frame,
                (0, 32, 32),
                batch,
            )
            .expect("footprint")
        };
        let (one, many) = (run(BATCH_TEXELS), run(600));
        assert_eq!(
            batches(&prepared.scene, &(0..200).collect::<Vec<_>>(), 32, 32, 600).len(),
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
