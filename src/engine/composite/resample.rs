//! Resampling (the paper's last step): the decal image through the per-texel frame coordinates
//! into the texture, filtered where the map minifies the decal (mip levels and up to eight taps
//! along the major axis of an anisotropic footprint), composited over the base texture in linear
//! light.

use std::collections::HashMap;
use std::ops::Range;

use glam::DVec2;
use rayon::prelude::*;

use super::decal_image::DecalImage;
pub use super::tap_bands::Tap;
use super::tap_bands::{TapList, TapSource, in_bands};
use crate::engine::color::{decode_srgb16, encode_srgb16};
use crate::engine::footprint::{Footprint, NONE, TexelSample};
use crate::engine::scene::Texture;
use crate::engine::texels::seam_padding::neighbours;

/// The footprint's covered texels as taps (`map[k]` holds the frame coordinates of sample `k`,
/// `covered[k]` whether it takes the decal, `weights[k]` how strongly; missing weights count as
/// 1), made band by band as they are read: the 72-byte taps of a 4096² bake are never all in
/// memory, and made and read a band at a time they stay in the cache (profiled at 4096², a
/// list of them, ~200 MB, was a third of compositing, much of it the kernel handing out pages).
pub struct CoveredTaps<'a> {
    fp: &'a Footprint,
    map: &'a [Option<DVec2>],
    covered: &'a [bool],
    weights: &'a [f32],
}

impl<'a> CoveredTaps<'a> {
    /// The covered texels of `fp`.
    pub fn new(
        fp: &'a Footprint,
        map: &'a [Option<DVec2>],
        covered: &'a [bool],
        weights: &'a [f32],
    ) -> Self {
        Self {
            fp,
            map,
            covered,
            weights,
        }
    }

    /// Texels of the footprint's texture.
    pub fn texel_count(&self) -> usize {
        self.fp.width as usize * self.fp.height as usize
    }

    /// Texels of a row of the footprint's texture.
    pub fn row_length(&self) -> usize {
        self.fp.width as usize
    }

    /// Whether sample `k` takes the decal.
    fn takes(&self, k: usize) -> bool {
        self.covered.get(k).copied().unwrap_or(false)
            && self.map.get(k).is_some_and(Option::is_some)
    }

    /// Sample `k` as a tap, its neighbours a row up and down found by `rows`.
    fn tap(&self, k: usize, rows: &mut RowCursors) -> Tap {
        let (dx, dy) = derivatives(self.fp, self.map, k, rows);
        let s = self.fp.samples[k];
        Tap {
            texel: s.texel,
            tri: s.tri,
            tile: s.tile,
            rs: self.map[k].unwrap_or_default(),
            dx,
            dy,
            weight: self.weights.get(k).copied().unwrap_or(1.0),
        }
    }
}

impl TapSource for CoveredTaps<'_> {
    fn read(&self, texels: Range<usize>, f: &mut dyn FnMut(&[Tap])) {
        let samples = &self.fp.samples;
        let at = |texel: usize| samples.partition_point(|s| (s.texel as usize) < texel);
        let w = self.fp.width as usize;
        let mut rows = RowCursors {
            up: at(texels.start.saturating_sub(w)),
            down: at(texels.start.saturating_add(w)),
        };
        // A footprint's samples are in texel order, one a texel: a sample out of order or
        // outside the band (a footprint made wrong) is passed over, not written elsewhere.
        let mut last = None;
        let band = at(texels.start)..at(texels.end);
        // Sized for every sample of the band at once: growing it moved each tap again.
        let mut taps = Vec::with_capacity(band.len());
        taps.extend(
            band.filter(|&k| {
                let t = samples[k].texel;
                let next = texels.contains(&(t as usize)) && last.is_none_or(|l| t > l);
                last = last.max(Some(t));
                next && self.takes(k)
            })
            .map(|k| self.tap(k, &mut rows)),
        );
        if !taps.is_empty() {
            f(&taps);
        }
    }
}

/// Where the samples a row above and a row below the last one asked for lie: the texels asked
/// for only grow, so both move forward through the samples (in texel order) and the neighbours
/// of a band are found in one pass over its rows, not through the lookup (profiled at 4096²,
/// the lookup's reads into other rows were most of the time a tap took).
pub(crate) struct RowCursors {
    up: usize,
    down: usize,
}

impl RowCursors {
    /// The sample at `texel` from `cursor` on (moved up to it), if one is there.
    fn find(samples: &[TexelSample], cursor: &mut usize, texel: u32) -> Option<usize> {
        while samples.get(*cursor).is_some_and(|s| s.texel < texel) {
            *cursor += 1;
        }
        samples
            .get(*cursor)
            .is_some_and(|s| s.texel == texel)
            .then_some(*cursor)
    }
}

/// The decal's colour at a tap (premultiplied linear RGBA, filtered over its footprint).
pub fn colour_at(decal: &DecalImage, tap: &Tap) -> [f32; 4] {
    let scale = DVec2::new(f64::from(decal.width()), f64::from(decal.height()));
    filtered_sample(decal, tap.rs * scale, tap.dx * scale, tap.dy * scale)
}

/// `c` (premultiplied) at `alpha` over the sRGB-encoded texel `base`.
pub fn colour_over(c: [f32; 4], alpha: f32, base: [u16; 4]) -> [u16; 4] {
    // Opaque over anything is itself: `over` gives `c` bit for bit there (the base's terms are
    // multiplied by zero, the alpha is one), so the base is not decoded (an opaque label's
    // every texel; profiled at 4096², decoding and "over" were an eighth of compositing).
    if alpha == 1.0 && c[3] == 1.0 {
        return encode_srgb16([c[0], c[1], c[2], 1.0]);
    }
    encode_srgb16(over(c, alpha, decode_srgb16(base)))
}

/// Composites a decal into `texture` at the footprint's covered texels (see [`CoveredTaps`]).
pub fn composite(
    fp: &Footprint,
    map: &[Option<DVec2>],
    covered: &[bool],
    weights: &[f32],
    decal: &DecalImage,
    opacity: f32,
    texture: &mut Texture,
) {
    composite_from(
        &CoveredTaps::new(fp, map, covered, weights),
        decal,
        opacity,
        texture,
    );
}

/// Composites a decal's colour into `texture` at `taps` (sorted by texel, one a texel).
pub fn composite_taps(taps: &[Tap], decal: &DecalImage, opacity: f32, texture: &mut Texture) {
    composite_from(&TapList::new(taps), decal, opacity, texture);
}

/// Composites a decal's colour into `texture` at the taps of `taps`.
fn composite_from(taps: &dyn TapSource, decal: &DecalImage, opacity: f32, texture: &mut Texture) {
    let (w, h) = (texture.width, texture.height);
    in_bands(
        taps,
        w,
        h,
        [Some(&mut texture.texels[..])],
        |band, first, texels| {
            let [Some(texels)] = texels else {
                return;
            };
            for tap in band {
                let c = colour_at(decal, tap);
                let texel = &mut texels[(tap.texel - first) as usize];
                *texel = colour_over(c, opacity * tap.weight, *texel);
            }
        },
    );
}

/// Continues a decal into the gutter around its covered texels (see [`gutter_taps`]); returns
/// how many gutter texels took the decal.
#[allow(clippy::too_many_arguments)]
pub fn composite_gutter(
    fp: &Footprint,
    map: &[Option<DVec2>],
    covered: &[bool],
    weights: &[f32],
    used: &[bool],
    decal: &DecalImage,
    opacity: f32,
    texture: &mut Texture,
) -> usize {
    let taps = gutter_taps(fp, map, covered, weights, used);
    composite_taps(&taps, decal, opacity, texture);
    taps.len()
}

/// The gutter around a decal's covered texels (texels no triangle uses, `used` false),
/// [`PADDING_TEXELS`] rings deep, as taps: each gutter texel's frame coordinates extend the map
/// of the texels inward linearly (from the neighbour and the one beyond it), so that bilinear
/// and mip-mapped sampling across a chart border reads the decal's continuation, not a repeated
/// edge. Sorted by texel.
///
/// [`PADDING_TEXELS`]: crate::engine::texels::seam_padding::PADDING_TEXELS
pub fn gutter_taps(
    fp: &Footprint,
    map: &[Option<DVec2>],
    covered: &[bool],
    weights: &[f32],
    used: &[bool],
) -> Vec<Tap> {
    let (w, h) = (fp.width as usize, fp.height as usize);
    let mut grid = Grid {
        fp,
        map,
        covered,
        weights,
        gutter: HashMap::new(),
    };
    let mut gutter = Vec::new();
    // Each ring grows from the last one (the covered texels first): work near the decal only.
    let mut frontier: Vec<usize> = (0..fp.samples.len())
        .into_par_iter()
        .filter_map(|k| grid.decal(k).map(|_| fp.samples[k].texel as usize))
        .collect();
    for _ in 0..crate::engine::texels::seam_padding::PADDING_TEXELS {
        let mut candidates: Vec<usize> = frontier
            .par_iter()
            .flat_map_iter(|&p| neighbours(w, h, p))
            .filter(|&q| !used[q] && grid.get(q).is_none())
            .collect();
        candidates.par_sort_unstable();
        candidates.dedup();
        let ring: Vec<(usize, GridTexel)> = candidates
            .into_par_iter()
            .filter_map(|q| extended(&grid, w, h, q).map(|g| (q, g)))
            .collect();
        if ring.is_empty() {
            break;
        }
        for &(q, g) in &ring {
            grid.gutter.insert(q, g);
        }
        frontier = ring.iter().map(|r| r.0).collect();
        gutter.extend(ring);
    }
    let mut taps: Vec<Tap> = gutter
        .par_iter()
        .map(|&(q, g)| {
            let step = |di, dj| {
                neighbour(w, h, q, di, dj)
                    .and_then(|n| grid.get(n))
                    .map(|g| g.rs)
            };
            let rs = g.rs;
            let dx = step(1, 0)
                .or(step(-1, 0).map(|m| 2.0 * rs - m))
                .map_or(DVec2::ZERO, |m| m - rs);
            let dy = step(0, 1)
                .or(step(0, -1).map(|m| 2.0 * rs - m))
                .map_or(DVec2::ZERO, |m| m - rs);
            Tap {
                texel: q as u32,
                tri: g.from.0,
                tile: g.from.1,
                rs,
                dx: dx.abs(),
                dy: dy.abs(),
                weight: g.weight,
            }
        })
        .collect();
    taps.par_sort_unstable_by_key(|t| t.texel);
    taps
}

/// A texel of the decal while the gutter grows: its frame coordinates, weight, and the
/// triangle and tile of the chart texel it continues.
#[derive(Clone, Copy)]
struct GridTexel {
    rs: DVec2,
    weight: f32,
    from: (u32, [i32; 2]),
}

/// The decal's texels while the gutter grows: the footprint's covered ones, read through its
/// lookup, and the gutter's rings so far (few: a ring is as long as the decal's outline).
struct Grid<'a> {
    fp: &'a Footprint,
    map: &'a [Option<DVec2>],
    covered: &'a [bool],
    weights: &'a [f32],
    gutter: HashMap<usize, GridTexel>,
}

impl Grid<'_> {
    /// Sample `k` as a texel of the decal, if it takes the decal.
    fn decal(&self, k: usize) -> Option<GridTexel> {
        let weight = self.weights.get(k).copied().unwrap_or(1.0);
        let rs = self.map.get(k).copied().flatten()?;
        let s = self.fp.samples.get(k)?;
        (self.covered[k] && weight > 0.0).then_some(GridTexel {
            rs,
            weight,
            from: (s.tri, s.tile),
        })
    }

    /// Texel `q` of the texture, if the decal has it (covered or grown into the gutter).
    fn get(&self, q: usize) -> Option<GridTexel> {
        let (x, y) = self.fp.texel_xy(q as u32);
        match self.fp.lookup.at(x, y) {
            NONE => None,
            k => self.decal(k as usize),
        }
        .or_else(|| self.gutter.get(&q).copied())
    }
}

/// The texel `(di, dj)` from `q` in a row-major `w × h` grid.
fn neighbour(w: usize, h: usize, q: usize, di: isize, dj: isize) -> Option<usize> {
    let (x, y) = ((q % w) as isize + di, (q / w) as isize + dj);
    (x >= 0 && y >= 0 && (x as usize) < w && (y as usize) < h).then(|| y as usize * w + x as usize)
}

/// Frame coordinates for gutter texel `q`, extended from its filled 4-neighbours (mean over
/// them), with the largest of their weights and the first one's triangle.
fn extended(grid: &Grid<'_>, w: usize, h: usize, q: usize) -> Option<GridTexel> {
    let mut sum = DVec2::ZERO;
    let mut n = 0.0;
    let mut weight = 0.0f32;
    let mut from = None;
    for (di, dj) in [(1, 0), (-1, 0), (0, 1), (0, -1)] {
        let Some(near) = neighbour(w, h, q, di, dj).and_then(|p| grid.get(p)) else {
            continue;
        };
        let beyond = neighbour(w, h, q, 2 * di, 2 * dj)
            .and_then(|p2| grid.get(p2))
            .map(|g| g.rs);
        sum += beyond.map_or(near.rs, |b| 2.0 * near.rs - b);
        n += 1.0;
        weight = weight.max(near.weight);
        from = from.or(Some(near.from));
    }
    Some(GridTexel {
        rs: sum / n,
        weight,
        from: from?,
    })
}

/// `c` (premultiplied) × opacity over `base` (straight alpha), both linear.
fn over(c: [f32; 4], opacity: f32, base: [f32; 4]) -> [f32; 4] {
    let ca = c[3] * opacity;
    let out_a = ca + base[3] * (1.0 - ca);
    if out_a <= 1e-8 {
        return [0.0; 4];
    }
    let mut out = [0.0; 4];
    for k in 0..3 {
        out[k] = (c[k] * opacity + base[k] * base[3] * (1.0 - ca)) / out_a;
    }
    out[3] = out_a;
    out
}

/// Derivatives of the map per texel step in x and y (central where both neighbours exist),
/// from the neighbours of the same patch; those a row away are found by `rows`.
fn derivatives(
    fp: &Footprint,
    map: &[Option<DVec2>],
    k: usize,
    rows: &mut RowCursors,
) -> (DVec2, DVec2) {
    let s = fp.samples[k];
    let (i, j) = fp.texel_xy(s.texel);
    let w = fp.width;
    // Samples are sorted by texel, one a texel: a row neighbour, if any, is the sample beside
    // this one.
    let same_patch = |n: usize| (fp.samples[n].patch == s.patch).then_some(map[n]).flatten();
    let beside = |n: Option<usize>, texel: Option<u32>| -> Option<DVec2> {
        let (n, texel) = (n?, texel?);
        (fp.samples.get(n)?.texel == texel)
            .then(|| same_patch(n))
            .flatten()
    };
    let left = beside(k.checked_sub(1), (i > 0).then(|| s.texel - 1));
    let right = beside(Some(k + 1), (i + 1 < w).then(|| s.texel + 1));
    let up = (j > 0)
        .then(|| RowCursors::find(&fp.samples, &mut rows.up, s.texel - w))
        .flatten()
        .and_then(same_patch);
    let down = (j + 1 < fp.height)
        .then(|| RowCursors::find(&fp.samples, &mut rows.down, s.texel + w))
        .flatten()
        .and_then(same_patch);
    let center = map[k].unwrap_or_default();
    let diff = |minus: Option<DVec2>, plus: Option<DVec2>| match (minus, plus) {
        (Some(a), Some(b)) => (b - a) * 0.5,
        (None, Some(b)) => b - center,
        (Some(a), None) => center - a,
        (None, None) => DVec2::ZERO,
    };
    (diff(left, right), diff(up, down))
}

/// A sample of the decal over the parallelogram spanned by `dx`, `dy` (decal pixels).
pub fn filtered_sample(decal: &DecalImage, center: DVec2, dx: DVec2, dy: DVec2) -> [f32; 4] {
    // A footprint within a pixel both ways is one bilinear tap at level 0, as below, without
    // the two square roots and the division (profiled at 4096², where the texture magnifies the
    // decal, they were most of this function's time).
    if dx.length_squared() <= 1.0 && dy.length_squared() <= 1.0 {
        return decal.sample(center.x, center.y, 0.0);
    }
    let (lx, ly) = (dx.length(), dy.length());
    let (major, minor, axis) = if lx >= ly { (lx, ly, dx) } else { (ly, lx, dy) };
    // As many taps as the footprint is longer than wide, no closer than a pixel apart: a
    // footprint under a pixel (the texture magnifies the decal) is one bilinear tap.
    // (`ceil` and `log2` are calls on the baseline x86-64 target: skipped where the answer is
    // known, as it is wherever the texture magnifies the decal.)
    let ratio = major / minor.max(1.0);
    let taps = if ratio <= 1.0 {
        1.0
    } else {
        ratio.ceil().min(8.0)
    };
    let spacing = (major / taps).max(1.0);
    let lod = if spacing == 1.0 { 0.0 } else { spacing.log2() };
    let n = taps as usize;
    let mut acc = [0.0f32; 4];
    for t in 0..n {
        let offset = if n == 1 {
            0.0
        } else {
            (t as f64 + 0.5) / taps - 0.5
        };
        let p = center + axis * offset;
        let c = decal.sample(p.x, p.y, lod);
        for k in 0..4 {
            acc[k] += c[k];
        }
    }
    acc.map(|v| v / n as f32)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn an_opaque_colour_over_any_base_is_what_over_gives() {
        // Opaque decal colours over bases of every alpha, the slow path beside the fast one.
        let mut state = 0x9e37_79b9_u32;
        let mut next = || {
            state ^= state << 13;
            state ^= state >> 17;
            state ^= state << 5;
            state
        };
        for _ in 0..20_000 {
            let c = [0, 1, 2].map(|_| (next() % 10_001) as f32 / 10_000.0);
            let c = [c[0], c[1], c[2], 1.0];
            let base = [0, 1, 2, 3].map(|_| (next() % 65_536) as u16);
            let slow = encode_srgb16(over(c, 1.0, decode_srgb16(base)));
            assert_eq!(colour_over(c, 1.0, base), slow, "{c:?} over {base:?}");
        }
        // Not opaque (the decal's alpha or the opacity): the base shows through.
        let base = [40_000, 1_000, 20_000, 65_535];
        let c = [0.5, 0.25, 0.0, 1.0];
        assert_ne!(colour_over(c, 0.5, base), colour_over(c, 1.0, base));
        assert_ne!(
            colour_over([0.25, 0.125, 0.0, 0.5], 1.0, base),
            colour_over(c, 1.0, base)
        );
    }
}
