//! The decal's footprint in one material's texture: for every texel, the surface point it
//! shows (rasterising the material's triangles in UV space), which of those points the frame
//! sees (the visibility rule), and which texels also belong to other surface points (texture
//! space the model reuses: mirrored halves, tiled UVs).

use glam::{DVec2, DVec3};
use rayon::prelude::*;

use super::frame::{Frame, inside_frame};
use super::scene::Scene;
use super::uv_raster::{rasterize, uv_area};
pub use super::visibility::Visibility;

/// No sample at this texel.
pub const NONE: u32 = u32::MAX;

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
    /// Per texel (row-major), the index of its sample, or [`NONE`].
    pub lookup: Vec<u32>,
    /// Visible samples within the frame and its margin, sorted by texel.
    pub samples: Vec<TexelSample>,
    /// Triangles under the frame left out because their UVs tile over the texture many times.
    pub skipped_triangles: usize,
    /// Whether some triangle of the material spans more than the whole texture (tiled UVs).
    pub tiled: bool,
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

struct RawSample {
    texel: u32,
    tile: [i32; 2],
    tri: u32,
    point: DVec3,
}

fn barycentric_point(c: [DVec3; 3], w: [f64; 3]) -> DVec3 {
    c[0] * w[0] + c[1] * w[1] + c[2] * w[2]
}

fn texel_corners(scene: &Scene, tri: usize, width: u32, height: u32) -> [DVec2; 3] {
    let scale = DVec2::new(f64::from(width), f64::from(height));
    scene.uv_corners(tri).map(|uv| uv * scale)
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
    let per_tri: Vec<(Vec<RawSample>, bool)> = candidates
        .par_iter()
        .map(|&t| {
            let c = scene.corners(t);
            let mut out = Vec::new();
            let ok = rasterize(
                texel_corners(scene, t, w, h),
                w,
                h,
                4 * tile,
                |texel, tile, bary| {
                    out.push(RawSample {
                        texel,
                        tile,
                        tri: t as u32,
                        point: barycentric_point(c, bary),
                    });
                },
            );
            (out, ok)
        })
        .collect();
    let skipped_triangles = per_tri.iter().filter(|(_, ok)| !ok).count();
    let mut raw: Vec<RawSample> = per_tri.into_iter().flat_map(|(v, _)| v).collect();
    raw.par_sort_unstable_by_key(|s| s.texel);
    let keep: Vec<Option<bool>> = raw
        .par_iter()
        .map(|s| {
            let rs = frame.frame_coords(s.point);
            let near = rs.x >= lo && rs.x <= hi && rs.y >= lo && rs.y <= hi;
            near.then(|| visibility.visible(s.point))
        })
        .collect();
    let same_eps = 1e-5 * scene.diagonal();
    let mut lookup = vec![NONE; (w as usize) * (h as usize)];
    let mut samples: Vec<TexelSample> = Vec::new();
    let mut patches: std::collections::HashMap<(u32, [i32; 2]), u32> =
        std::collections::HashMap::new();
    let mut start = 0;
    while start < raw.len() {
        let texel = raw[start].texel;
        let mut end = start;
        while end < raw.len() && raw[end].texel == texel {
            end += 1;
        }
        let group = &raw[start..end];
        let flags = &keep[start..end];
        let chosen = (0..group.len())
            .filter(|&k| flags[k] == Some(true))
            .min_by(|&a, &b| {
                frame
                    .depth(group[a].point)
                    .total_cmp(&frame.depth(group[b].point))
            });
        if let Some(k) = chosen {
            let p = group[k].point;
            let shared = group.iter().any(|o| (o.point - p).length() > same_eps);
            lookup[texel as usize] = samples.len() as u32;
            let chart = charts[group[k].tri as usize];
            let next = patches.len() as u32;
            let patch = *patches.entry((chart, group[k].tile)).or_insert(next);
            samples.push(TexelSample {
                texel,
                tri: group[k].tri,
                chart,
                tile: group[k].tile,
                patch,
                point: p,
                exact: frame.frame_coords(p),
                shared,
            });
        }
        start = end;
    }
    if !samples.iter().any(TexelSample::inside) {
        return None;
    }
    // Pass B: the material's other triangles, wherever they land on the footprint's texels.
    let mut tiled = false;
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
                        let k = lookup[texel as usize];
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
        (texel % self.width, texel / self.width)
    }

    /// Number of texels whose exact projection lies inside the frame.
    pub fn inside_count(&self) -> usize {
        self.samples.iter().filter(|s| s.inside()).count()
    }
}
