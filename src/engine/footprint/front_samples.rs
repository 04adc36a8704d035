//! Pass A of a footprint: the triangles near the frame rasterised into the texture, each texel
//! reduced to its front-most visible sample near the frame (and whether other surface points
//! share it). Triangles go in batches of at most [`BATCH_TEXELS`] rasterised texels, each batch
//! reduced and merged, so memory follows the texture, not how many times its texels overlap (a
//! model whose every quad covers the whole texture); within a batch, bands of rows go to the
//! cores, each reduced in one worker's slots.

use glam::{DVec2, DVec3};
use rayon::prelude::*;

use super::texel_slots::{BandSlots, Candidate, GroupsSoFar, TexelGroup};
use super::{
    FRAME_MARGIN, TexelSample, Visibility, barycentric_point, same_point_eps, texel_corners,
};
use crate::engine::frame_map::FrameMap;
use crate::engine::scene::Scene;
use crate::engine::texels::uv_raster::{rasterize_rows, texel_rows, uv_area};

/// Most texels rasterised in one batch of pass A (about 100 MB of samples).
pub(super) const BATCH_TEXELS: u64 = 1 << 21;

/// Texels of UV bounding box one triangle rasterised by pass A spans: its box's (more than
/// four textures' worth are left out of it, see [`band_pieces`]).
fn box_texels(scene: &Scene, t: usize, w: u32, h: u32) -> u64 {
    let c = texel_corners(scene, t, w, h);
    let size = c[0].max(c[1]).max(c[2]) - c[0].min(c[1]).min(c[2]);
    let n = (size.x.max(0.0) + 1.0) * (size.y.max(0.0) + 1.0);
    if n.is_finite() { n as u64 } else { u64::MAX }
}

/// The most textures' worth of UV bounding box pass A rasterises for one footprint: past it
/// the triangles overlap in texture space so often that no texel can tell them apart (a mesh
/// whose every quad maps to the whole texture: thousands, which ran for minutes and then took
/// no decal), and the material needs a layout of its own. The car's tiled door spans 42.
const MAX_OVERLAP: u64 = 256;

/// The most texels of UV bounding box pass A rasterises for one footprint (about 20 s), or
/// eight textures' worth where that is more (the largest textures).
const MAX_BOX_TEXELS: u64 = 1 << 30;

/// Whether `tris` together span more UV bounding box than pass A rasterises on a `w × h`
/// texture ([`MAX_OVERLAP`] textures, at most [`MAX_BOX_TEXELS`]), counting the triangles it
/// rasterises (not those left out as tiled past four textures).
pub(super) fn overlap_too_much(scene: &Scene, tris: &[usize], w: u32, h: u32) -> bool {
    let texture = u64::from(w) * u64::from(h);
    let limit = (MAX_OVERLAP * texture).min(MAX_BOX_TEXELS.max(8 * texture));
    let total = tris
        .par_iter()
        .map(|&t| box_texels(scene, t, w, h))
        .filter(|&n| n <= 4 * texture)
        .reduce(|| 0, u64::saturating_add);
    total > limit
}

/// The candidate triangles in batches of at most [`BATCH_TEXELS`] texels of UV bounding box
/// (one batch where they all fit together, as on any ordinary model).
pub(super) fn batches(
    scene: &Scene,
    tris: &[usize],
    w: u32,
    h: u32,
    batch_texels: u64,
) -> Vec<Vec<usize>> {
    let sizes: Vec<u64> = tris
        .par_iter()
        .map(|&t| box_texels(scene, t, w, h))
        .collect();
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

/// The fewest texels a triangle covers for its visibility to be proven for all of them at once:
/// the proof costs about what this many rays do (1–2 µs on the wine glass).
const PROOF_TEXELS: f64 = 48.0;

/// Texels per band at most: a band's samples are reduced in one worker's slots (about 90 bytes
/// a texel, so a band stays in the cache) and the bands' texel ranges follow each other.
const BAND_TEXELS: u32 = 1 << 16;

/// Texture rows per band for a texture `width` texels wide.
fn band_rows(width: u32) -> i64 {
    i64::from((BAND_TEXELS / width.max(1)).clamp(1, 32))
}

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
    let band_rows = band_rows(w);
    let mut bands = vec![Vec::new(); (hi as usize).div_ceil(band_rows as usize)];
    for (&t, r) in tris.iter().zip(rows) {
        let Some((first, last)) = r else {
            *skipped += 1;
            continue;
        };
        let mut j = first;
        while j <= last {
            let wrapped = j.rem_euclid(hi);
            let band = wrapped / band_rows;
            let end = last.min(j + ((band + 1) * band_rows).min(hi) - 1 - wrapped);
            bands[band as usize].push((t as u32, (j, end)));
            j = end + 1;
        }
    }
    bands
}

/// How far inside the margin (frame fractions) a triangle's corners lie for its points to be
/// taken as inside without a test: far above the rounding of a convex combination.
const NEAR_SLACK: f64 = 1e-6;

/// What pass A reads: the scene, the frame's visibility, and which triangles are proven to have
/// nothing in front.
pub(super) struct FrontSamples<'a> {
    scene: &'a Scene,
    charts: &'a [u32],
    /// The visibility rule (none for a wrapped decal).
    visibility: Option<&'a Visibility<'a>>,
    map: FrameMap<'a>,
    /// Texture width and height.
    size: (u32, u32),
    /// Per scene triangle: every point of it visible, so its texels need no ray.
    clear: Vec<bool>,
    /// Surface points closer than this are one point.
    same_eps: f64,
}

impl<'a> FrontSamples<'a> {
    /// Pass A over `candidates` (the material's triangles near the frame), on a texture of
    /// `size` texels.
    pub fn new(
        scene: &'a Scene,
        charts: &'a [u32],
        visibility: Option<&'a Visibility<'a>>,
        map: FrameMap<'a>,
        size: (u32, u32),
        candidates: &[usize],
    ) -> Self {
        // Proven for the triangles whose texels cost more rays than the proof costs.
        let texels = f64::from(size.0) * f64::from(size.1);
        let proven: Vec<bool> = candidates
            .par_iter()
            .map(|&t| {
                // A grid cell's walk costs about what a ray does; at most half as many cells.
                let covered = uv_area(scene.uv_corners(t)) * texels;
                visibility.is_none_or(|v| {
                    covered >= PROOF_TEXELS && v.nothing_in_front(&scene.corners(t), 0.5 * covered)
                })
            })
            .collect();
        let mut clear = vec![false; scene.triangles.len()];
        candidates
            .iter()
            .zip(proven)
            .for_each(|(&t, p)| clear[t] = p);
        Self {
            scene,
            charts,
            visibility,
            map,
            size,
            clear,
            same_eps: same_point_eps(scene),
        }
    }

    /// Each band's samples, texel-sorted (the bands follow each other in texel order);
    /// triangles spanning over four textures' texels are left out and counted in `skipped`.
    pub fn samples(
        &self,
        candidates: &[usize],
        batch_texels: u64,
        skipped: &mut usize,
    ) -> Vec<Vec<TexelSample>> {
        let (w, h) = self.size;
        let batches = batches(self.scene, candidates, w, h, batch_texels);
        if let [batch] = batches.as_slice() {
            let bands = band_pieces(self.scene, batch, w, h, skipped);
            return self.reduce(&bands, |slots| {
                // Sized at once: growing the list moved every sample again.
                let mut samples = Vec::with_capacity(slots.visible());
                samples.extend(slots.groups().filter_map(|g| self.sample(g)));
                samples
            });
        }
        // Rare (overlap past a batch): the batches' groups merged into one texel-sorted list.
        let mut groups = GroupsSoFar::new(w as usize * h as usize, self.same_eps);
        for batch in &batches {
            let bands = band_pieces(self.scene, batch, w, h, skipped);
            let reduced = self.reduce(&bands, |slots| slots.groups().copied().collect());
            reduced.into_iter().for_each(|list| groups.absorb(list));
        }
        let groups = groups.into_sorted();
        vec![groups.iter().filter_map(|g| self.sample(g)).collect()]
    }

    /// The texel's sample: its front-most visible one, if any.
    fn sample(&self, g: &TexelGroup) -> Option<TexelSample> {
        let chosen = g.best?;
        let exact = self.map.at(self.scene, chosen.tri, chosen.point)?;
        Some(TexelSample {
            texel: g.texel,
            tri: chosen.tri,
            chart: self.charts[chosen.tri as usize],
            tile: chosen.tile,
            patch: 0,
            point: chosen.point,
            exact,
            shared: g.differs,
        })
    }

    /// Every band's pieces rasterised into one worker's slots, then `emit`ted.
    fn reduce<T: Send>(
        &self,
        bands: &[Vec<(u32, (i64, i64))>],
        emit: impl Fn(&BandSlots) -> Vec<T> + Sync,
    ) -> Vec<Vec<T>> {
        let (w, h) = self.size;
        let rows_per_band = band_rows(w) as u32;
        bands
            .par_iter()
            .enumerate()
            // One set of slots per worker, kept from band to band.
            .map_init(BandSlots::default, |slots, (band, pieces)| {
                if pieces.is_empty() {
                    return Vec::new();
                }
                let first_row = band as u32 * rows_per_band;
                let rows = rows_per_band.min(h - first_row);
                slots.begin(first_row * w, (rows * w) as usize, self.same_eps);
                for &(t, rows) in pieces {
                    self.rasterize(slots, t, rows);
                }
                emit(slots)
            })
            .collect()
    }

    /// One triangle's texels on the unwrapped rows `rows`, into the slots.
    fn rasterize(&self, slots: &mut BandSlots, t: u32, rows: (i64, i64)) {
        let (w, h) = self.size;
        let (lo, hi) = (-FRAME_MARGIN, 1.0 + FRAME_MARGIN);
        let frame = self.map.frame;
        let Some(rs) = self.map.corners(self.scene, t as usize) else {
            return;
        };
        // Inside the frame and its margin, less `slack` each way.
        let near = |rs: DVec2, slack: f64| {
            let (lo, hi) = (lo + slack, hi - slack);
            rs.x >= lo && rs.x <= hi && rs.y >= lo && rs.y <= hi
        };
        let mut hint = None;
        let open = self.clear[t as usize];
        let c = self.scene.corners(t as usize);
        // Frame coordinates are affine across a triangle: one well inside the margin has every
        // point inside, so its texels skip the test.
        let all_near = rs.iter().all(|&p| near(p, NEAR_SLACK));
        let corners = texel_corners(self.scene, t as usize, w, h);
        let projected = self.map.wrapped.is_none();
        let point_rs = |point: DVec3, bary: [f64; 3]| {
            if projected {
                frame.frame_coords(point)
            } else {
                rs[0] * bary[0] + rs[1] * bary[1] + rs[2] * bary[2]
            }
        };
        rasterize_rows(corners, w, h, rows, |texel, tile, bary| {
            let point = barycentric_point(c, bary);
            let seen = (all_near || near(point_rs(point, bary), 0.0))
                && (open
                    || self
                        .visibility
                        .is_none_or(|v| v.visible_hinted(point, &mut hint)));
            let candidate = seen.then(|| Candidate {
                depth: frame.depth(point),
                tri: t,
                tile,
                point,
            });
            slots.add(texel, point, candidate);
        });
    }
}
