//! Texel → sample index over a texture, stored in square tiles so that it costs memory where a
//! footprint lies, not over the whole texture: a decal covering a tenth of a 4096² texture
//! keeps a few megabytes instead of 64 (a car export holds ten such lookups at once). A
//! footprint over an eighth of its texture's tiles or more keeps one dense table instead (one
//! load a lookup: the resample reads a texel's neighbours through it).

use rayon::prelude::*;

use super::divisor::Divisor;

/// Marks a texel with no sample.
pub const NONE: u32 = u32::MAX;

/// Texels a tile side (a power of two).
const TILE_SHIFT: u32 = 5;
const TILE: u32 = 1 << TILE_SHIFT;
const TILE_MASK: u32 = TILE - 1;

/// For each texel of a `width × height` texture, the index of its sample, or [`NONE`].
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct TexelLookup {
    width: u32,
    height: u32,
    tiles_x: u32,
    /// Per tile (row-major), the offset of its block in `blocks`, or [`NONE`] when no texel of
    /// it has a sample (dense: only whether a texel of it has one).
    tiles: Vec<u32>,
    /// `TILE²` entries per held tile, row-major within it; or, dense, one per texel, row-major.
    blocks: Vec<u32>,
    dense: bool,
}

impl TexelLookup {
    /// The lookup of `entries` (texel index, sample index) on a `width × height` texture; texels
    /// outside it are left out, a texel given twice keeps its last entry.
    pub fn new(width: u32, height: u32, entries: impl Iterator<Item = (u32, u32)> + Clone) -> Self {
        let tiles_x = width.div_ceil(TILE);
        let tiles_y = height.div_ceil(TILE);
        let mut tiles = vec![NONE; tiles_x as usize * tiles_y as usize];
        let texels = u64::from(width) * u64::from(height);
        let columns = Divisor::new(width.max(1));
        let inside = |&(texel, _): &(u32, u32)| u64::from(texel) < texels;
        let mut held = 0u32;
        for (texel, _) in entries.clone().filter(inside) {
            let (y, x) = columns.div_rem(texel);
            let t = &mut tiles[tile_index(tiles_x, x, y)];
            if *t == NONE {
                *t = held * TILE * TILE;
                held += 1;
            }
        }
        // Dense where the table costs at most 8 times the tiles (32 bytes per texel of a held
        // tile, beside the ~100 a sample holds): a lookup through tiles is two dependent loads
        // (wine glass 4096², 19% of the tiles held: resample 292 → 346 ms through tiles).
        if u64::from(held) * u64::from(TILE * TILE) * 8 >= texels {
            return Self::dense(width, height, (tiles_x, tiles), entries.filter(inside));
        }
        let mut blocks = vec![NONE; held as usize * (TILE * TILE) as usize];
        for (texel, sample) in entries.filter(inside) {
            let (y, x) = columns.div_rem(texel);
            blocks[block_slot(tiles[tile_index(tiles_x, x, y)], x, y)] = sample;
        }
        Self {
            width,
            height,
            tiles_x,
            tiles,
            blocks,
            dense: false,
        }
    }

    /// As [`TexelLookup::new`] with sample `k` at texel `texels[k]`, the texels ascending and
    /// each once (a footprint's samples), built on all cores one row of tiles each: at 4096²
    /// the serial build was a tenth of the footprint's time.
    pub fn of_sorted(width: u32, height: u32, texels: &[u32]) -> Self {
        let inside = u64::from(width) * u64::from(height);
        let texels = &texels[..texels.partition_point(|&t| u64::from(t) < inside)];
        if texels.is_empty() {
            return Self::new(width, height, std::iter::empty());
        }
        let tiles_x = width.div_ceil(TILE) as usize;
        let tiles_y = height.div_ceil(TILE) as usize;
        // The texels of each row of tiles (`TILE` texture rows).
        let band = u64::from(TILE) * u64::from(width);
        let start = |r: usize| texels.partition_point(|&t| u64::from(t) < r as u64 * band);
        let ranges: Vec<std::ops::Range<usize>> =
            (0..tiles_y).map(|r| start(r)..start(r + 1)).collect();
        let columns = Divisor::new(width.max(1));
        let mut tiles = vec![NONE; tiles_x * tiles_y];
        let held: u64 = tiles
            .par_chunks_mut(tiles_x.max(1))
            .zip(&ranges)
            .map(|(row, range)| {
                let mut held = 0;
                for &t in &texels[range.clone()] {
                    let mark = &mut row[(columns.div_rem(t).1 >> TILE_SHIFT) as usize];
                    if *mark == NONE {
                        (*mark, held) = (0, held + 1);
                    }
                }
                held
            })
            .sum();
        if held * u64::from(TILE * TILE) * 8 < inside {
            let entries = texels.iter().enumerate().map(|(k, &t)| (t, k as u32));
            return Self::new(width, height, entries);
        }
        let mut blocks = Vec::new();
        (0..inside as usize)
            .into_par_iter()
            .map(|_| NONE)
            .collect_into_vec(&mut blocks);
        blocks
            .par_chunks_mut(band as usize)
            .zip(&ranges)
            .enumerate()
            .for_each(|(r, (rows, range))| {
                let first = r as u64 * band;
                for k in range.clone() {
                    rows[(u64::from(texels[k]) - first) as usize] = k as u32;
                }
            });
        Self {
            width,
            height,
            tiles_x: tiles_x as u32,
            tiles,
            blocks,
            dense: true,
        }
    }

    /// One entry per texel, for a footprint over an eighth of its texture's tiles or more;
    /// `tiles` (tiles a row, marks) kept to tell which tiles hold a texel.
    fn dense(
        width: u32,
        height: u32,
        tiles: (u32, Vec<u32>),
        entries: impl Iterator<Item = (u32, u32)>,
    ) -> Self {
        let mut blocks = vec![NONE; width as usize * height as usize];
        for (texel, sample) in entries {
            blocks[texel as usize] = sample;
        }
        // Marks only (held or not): the blocks are not tiled.
        let mut marks = tiles.1;
        marks
            .iter_mut()
            .filter(|m| **m != NONE)
            .for_each(|m| *m = 0);
        Self {
            width,
            height,
            tiles_x: tiles.0,
            tiles: marks,
            blocks,
            dense: true,
        }
    }

    /// The sample at texel column `x`, row `y` ([`NONE`] when none, or outside the texture).
    #[inline]
    pub fn at(&self, x: u32, y: u32) -> u32 {
        if x >= self.width || y >= self.height {
            return NONE;
        }
        if self.dense {
            return self.blocks[(y * self.width + x) as usize];
        }
        match self.tiles[tile_index(self.tiles_x, x, y)] {
            NONE => NONE,
            base => self.blocks[block_slot(base, x, y)],
        }
    }

    /// Whether any texel of rows `rows` may have a sample: false only when none does (a tile
    /// holding one answers for all its texels), so that a writer can pass over empty rows.
    pub fn rows_may_hold(&self, rows: std::ops::Range<u32>) -> bool {
        let rows = rows.start..rows.end.min(self.height);
        !rows.is_empty()
            && self.box_may_hold(
                (0, self.width.saturating_sub(1)),
                (rows.start, rows.end - 1),
            )
    }

    /// Whether any texel of columns `x.0..=x.1` and rows `y.0..=y.1` may have a sample, as
    /// [`TexelLookup::rows_may_hold`]: a triangle landing only on tiles that hold none adds
    /// nothing to the footprint's texels, whatever it covers.
    pub fn box_may_hold(&self, x: (u32, u32), y: (u32, u32)) -> bool {
        let (x1, y1) = (
            x.1.min(self.width.saturating_sub(1)),
            y.1.min(self.height.saturating_sub(1)),
        );
        if self.tiles.is_empty() || x.0 > x1 || y.0 > y1 {
            return false;
        }
        let tiles_x = self.tiles_x as usize;
        let columns = (x.0 >> TILE_SHIFT) as usize..=(x1 >> TILE_SHIFT) as usize;
        ((y.0 >> TILE_SHIFT) as usize..=(y1 >> TILE_SHIFT) as usize).any(|ty| {
            self.tiles[ty * tiles_x + columns.start()..=ty * tiles_x + columns.end()]
                .iter()
                .any(|&t| t != NONE)
        })
    }

    /// Bytes held (for memory figures).
    pub fn bytes(&self) -> usize {
        4 * (self.tiles.len() + self.blocks.len())
    }
}

/// The tile holding texel (`x`, `y`), tiles row-major `tiles_x` a row.
#[inline]
fn tile_index(tiles_x: u32, x: u32, y: u32) -> usize {
    ((y >> TILE_SHIFT) * tiles_x + (x >> TILE_SHIFT)) as usize
}

/// Texel (`x`, `y`)'s entry in `blocks`, its tile's block starting at `base`.
#[inline]
fn block_slot(base: u32, x: u32, y: u32) -> usize {
    (base + ((y & TILE_MASK) << TILE_SHIFT) + (x & TILE_MASK)) as usize
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn finds_what_a_dense_table_holds_and_nothing_else() {
        let (w, h) = (600u32, 400u32);
        // A disc of texels and a few strays, one texel given twice.
        let mut entries: Vec<(u32, u32)> = (0..w * h)
            .filter(|&t| {
                let (x, y) = (f64::from(t % w), f64::from(t / w));
                (x - 40.0).hypot(y - 30.0) < 17.0 || t % 49999 == 0
            })
            .enumerate()
            .map(|(k, t)| (t, k as u32))
            .collect();
        entries.push((entries[3].0, 12345));
        entries.push((w * h + 5, 7));
        let mut dense = vec![NONE; (w * h) as usize];
        for &(t, k) in &entries {
            if t < w * h {
                dense[t as usize] = k;
            }
        }
        let lookup = TexelLookup::new(w, h, entries.iter().copied());
        for y in 0..h + 3 {
            for x in 0..w + 3 {
                let want = if x < w && y < h {
                    dense[(y * w + x) as usize]
                } else {
                    NONE
                };
                assert_eq!(lookup.at(x, y), want, "texel ({x}, {y})");
            }
        }
        assert_eq!(lookup.at(entries[3].0 % w, entries[3].0 / w), 12345);
        // Only the tiles the disc and the strays touch are held.
        assert!(
            lookup.bytes() < (w * h) as usize * 4,
            "{} bytes",
            lookup.bytes()
        );
        assert!(!lookup.dense);
        assert!(TexelLookup::new(w, h, std::iter::empty()).blocks.is_empty());
        rows_may_hold_answers_for_every_row(&lookup, &dense, w, h);
    }

    /// `rows_may_hold` and `box_may_hold` are false exactly where no tile the rows or box touch
    /// holds a texel with a sample (never where a texel in them has one), over runs of rows and
    /// boxes of several sizes.
    fn rows_may_hold_answers_for_every_row(lookup: &TexelLookup, dense: &[u32], w: u32, h: u32) {
        let held = |x: (u32, u32), y: (u32, u32)| {
            (y.0..=y.1.min(h - 1))
                .any(|y| (x.0..=x.1.min(w - 1)).any(|x| dense[(y * w + x) as usize] != NONE))
        };
        let tiled = |x: (u32, u32), y: (u32, u32)| {
            held(
                (x.0 & !TILE_MASK, x.1 | TILE_MASK),
                (y.0 & !TILE_MASK, y.1 | TILE_MASK),
            )
        };
        for len in [1, 5, 16, 40] {
            for start in (0..h).step_by(3) {
                let rows = start..(start + len).min(h);
                let y = (rows.start, rows.end - 1);
                let got = lookup.rows_may_hold(rows.clone());
                assert!(
                    got == tiled((0, w - 1), y) && (got || !held((0, w - 1), y)),
                    "rows {rows:?}"
                );
                for x0 in (0..w).step_by(7) {
                    let x = (x0, x0 + len / 2);
                    let got = lookup.box_may_hold(x, y);
                    assert!(
                        got == tiled(x, y) && (got || !held(x, y)),
                        "box {x:?} {y:?}"
                    );
                }
            }
        }
        assert!(!lookup.rows_may_hold(h..h + 9));
        assert!(!lookup.box_may_hold((w, w + 4), (0, h)));
    }

    #[test]
    fn a_lookup_over_most_of_its_texture_is_dense_and_finds_the_same() {
        let (w, h) = (70u32, 50u32);
        // Two texels in three, none from row 32 (the second row of tiles) on.
        let kept = |t: u32| !t.is_multiple_of(3) && t / w < 32;
        let entries: Vec<(u32, u32)> = (0..w * h)
            .filter(|&t| kept(t))
            .map(|t| (t, t * 7))
            .collect();
        let lookup = TexelLookup::new(w, h, entries.iter().copied());
        assert!(lookup.dense);
        for y in 0..h {
            for x in 0..w {
                let t = y * w + x;
                let want = if kept(t) { t * 7 } else { NONE };
                assert_eq!(lookup.at(x, y), want);
            }
        }
        assert_eq!(lookup.at(w, 0), NONE);
        let dense: Vec<u32> = (0..w * h)
            .map(|t| if kept(t) { t * 7 } else { NONE })
            .collect();
        rows_may_hold_answers_for_every_row(&lookup, &dense, w, h);
    }

    #[test]
    fn sorted_samples_give_the_lookup_of_their_entries_dense_or_not() {
        let (w, h) = (300u32, 170u32);
        let disc = |t: u32| (f64::from(t % w) - 90.0).hypot(f64::from(t / w) - 60.0) < 20.0;
        let most = |t: u32| !t.is_multiple_of(5) && t / w > 40;
        for (kept, dense) in [(&disc as &dyn Fn(u32) -> bool, false), (&most, true)] {
            // A texel past the texture's end is left out by both.
            let mut texels: Vec<u32> = (0..w * h).filter(|&t| kept(t)).collect();
            texels.push(w * h + 3);
            let entries = texels.iter().enumerate().map(|(k, &t)| (t, k as u32));
            let one = TexelLookup::of_sorted(w, h, &texels);
            assert_eq!(one, TexelLookup::new(w, h, entries));
            assert_eq!(one.dense, dense);
            assert_eq!(one.at(texels[7] % w, texels[7] / w), 7);
        }
        assert_eq!(
            TexelLookup::of_sorted(w, h, &[]),
            TexelLookup::new(w, h, std::iter::empty())
        );
    }
}
