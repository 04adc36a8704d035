//! Padding at chart borders: texels that no triangle of the material uses, next to texels a
//! decal covers, take the decal's colour (a few texels deep), so that bilinear and mip-mapped
//! sampling across a UV seam reads the decal instead of the texture's gutter and shows no seam
//! line. Texels some surface uses are never touched.

use std::collections::HashMap;
use std::sync::{Arc, Mutex};

use rayon::prelude::*;

use super::uv_raster::{Landing, landing, rasterize};
use crate::engine::footprint::Footprint;
use crate::engine::scene::{Scene, Texture};

/// How many texels deep the padding goes.
pub const PADDING_TEXELS: usize = 4;

/// The texels of a `width × height` texture whose centers some triangle of `material` covers
/// (UVs wrapped as sampling wraps them).
pub fn used_texels(scene: &Scene, material: u32, width: u32, height: u32) -> Vec<bool> {
    used_texels_in(scene, material, (width, height), None)
}

/// Texel columns and rows, inclusive: `(x0, x1, y0, y1)`.
pub type TexelRegion = (u32, u32, u32, u32);

/// As [`used_texels`] on a texture of `size`, exact inside `region` where one is given (texels
/// outside it may read unused): a triangle landing, unwrapped, inside the texture but away from
/// the region is not rasterised (a car material's table at 4096² took up to 0.9 s whole).
fn used_texels_in(
    scene: &Scene,
    material: u32,
    size: (u32, u32),
    region: Option<TexelRegion>,
) -> Vec<bool> {
    use std::sync::atomic::{AtomicBool, Ordering::Relaxed};
    let (width, height) = size;
    let used: Vec<AtomicBool> = (0..width as usize * height as usize)
        .into_par_iter()
        .map(|_| AtomicBool::new(false))
        .collect();
    let scale = glam::DVec2::new(f64::from(width), f64::from(height));
    let tile = u64::from(width) * u64::from(height);
    let away = |corners: [glam::DVec2; 3]| {
        let Some((x0, x1, y0, y1)) = region else {
            return false;
        };
        match landing(corners, width, height) {
            Landing::Nowhere => true,
            Landing::Inside(i0, i1, j0, j1) => i1 < x0 || i0 > x1 || j1 < y0 || j0 > y1,
            Landing::Wrapping => false,
        }
    };
    // A triangle spanning the texture many times uses all of it.
    let everywhere = (0..scene.triangles.len())
        .into_par_iter()
        .filter(|&t| scene.triangle_material[t] == material)
        .any(|t| {
            let corners = scene.uv_corners(t).map(|uv| uv * scale);
            !away(corners)
                && !rasterize(corners, width, height, 4 * tile, |texel, _, _| {
                    used[texel as usize].store(true, Relaxed);
                })
        });
    used.into_par_iter()
        .map(|u| everywhere || u.into_inner())
        .collect()
}

/// The texels the gutters of decals with footprints `footprints` on a `width × height`
/// texture can reach: the box of their samples grown by [`PADDING_TEXELS`] and one more.
pub fn gutter_region<'a>(
    footprints: impl Iterator<Item = &'a Footprint>,
    width: u32,
    height: u32,
) -> Option<TexelRegion> {
    let grow = PADDING_TEXELS as u32 + 1;
    footprints
        .flat_map(|fp| {
            let rows = fp.samples.first().zip(fp.samples.last());
            let columns = fp
                .samples
                .par_iter()
                .map(|s| fp.texel_xy(s.texel).0)
                .fold(|| (u32::MAX, 0), |(a, b), x| (a.min(x), b.max(x)))
                .reduce(|| (u32::MAX, 0), |p, q| (p.0.min(q.0), p.1.max(q.1)));
            rows.map(|(a, b)| {
                let (y0, y1) = (fp.texel_xy(a.texel).1, fp.texel_xy(b.texel).1);
                (columns.0, columns.1, y0.min(y1), y0.max(y1))
            })
        })
        .reduce(|p, q| (p.0.min(q.0), p.1.max(q.1), p.2.min(q.2), p.3.max(q.3)))
        .map(|(x0, x1, y0, y1)| {
            (
                x0.saturating_sub(grow),
                x1.saturating_add(grow).min(width.saturating_sub(1)),
                y0.saturating_sub(grow),
                y1.saturating_add(grow).min(height.saturating_sub(1)),
            )
        })
}

/// Texture sizes up to this many texels keep their [`used_texels`] in a [`UsedTexels`] memo (4 MB
/// each at most: an editor's drags at 1024² or 2048²); a larger one is made each time, so an
/// export at 4096² holds no more memory than before.
const MEMO_TEXELS: u64 = 2048 * 2048;

/// [`used_texels`] kept per material and texture size: the scene does not change between the
/// bakes of a drag, and they were ~6 ms of a 1024² wine glass bake's ~10 ms of padding.
#[derive(Debug, Default)]
pub struct UsedTexels {
    kept: Mutex<HashMap<TextureKey, Arc<Vec<bool>>>>,
}

/// A material and a texture size.
type TextureKey = (u32, u32, u32);

impl UsedTexels {
    /// [`used_texels`] of `scene` (the scene this memo belongs to) on a texture of `size`,
    /// exact at least inside `region()` (asked only of a texture past the memo's size, which is
    /// made there only).
    pub fn of(
        &self,
        scene: &Scene,
        material: u32,
        size: (u32, u32),
        region: impl FnOnce() -> TexelRegion,
    ) -> Arc<Vec<bool>> {
        let (width, height) = size;
        if u64::from(width) * u64::from(height) > MEMO_TEXELS {
            return Arc::new(used_texels_in(scene, material, size, Some(region())));
        }
        let key = (material, width, height);
        if let Some(kept) = self.kept.lock().ok().and_then(|k| k.get(&key).cloned()) {
            return kept;
        }
        let used = Arc::new(used_texels(scene, material, width, height));
        if let Ok(mut kept) = self.kept.lock() {
            kept.insert(key, Arc::clone(&used));
        }
        used
    }
}

/// Grows the decorated texels (`decorated`) of `texture` into unused texels (`used` false), one
/// ring per step for [`PADDING_TEXELS`] steps, each new texel the mean of its decorated
/// 4-neighbours. Returns how many texels were padded.
pub fn pad(texture: &mut Texture, used: &[bool], decorated: &[bool]) -> usize {
    let (w, h) = (texture.width as usize, texture.height as usize);
    let mut filled = decorated.to_vec();
    let mut padded = 0;
    // The first ring is found by a scan (rows on every core); a later ring can only hold
    // neighbours of the ring before it, the only texels that gained a filled neighbour.
    let mut candidates: Vec<usize> = (0..h)
        .into_par_iter()
        .flat_map_iter(|j| {
            let filled = &filled;
            (j * w..(j + 1) * w).filter(move |&c| !filled[c] && !used[c])
        })
        .filter(|&c| neighbours(w, h, c).any(|q| filled[q]))
        .collect();
    for _ in 0..PADDING_TEXELS {
        let ring: Vec<(usize, [u16; 4])> = candidates
            .par_iter()
            .filter_map(|&c| {
                let mut sum = [0u32; 4];
                let mut n = 0u32;
                for q in neighbours(w, h, c).filter(|&q| filled[q]) {
                    for (acc, v) in sum.iter_mut().zip(texture.texels[q]) {
                        *acc += u32::from(v);
                    }
                    n += 1;
                }
                (n > 0).then(|| (c, sum.map(|v| ((v + n / 2) / n) as u16)))
            })
            .collect();
        if ring.is_empty() {
            break;
        }
        padded += ring.len();
        for &(c, value) in &ring {
            texture.texels[c] = value;
            filled[c] = true;
        }
        candidates = ring
            .iter()
            .flat_map(|&(c, _)| neighbours(w, h, c))
            .filter(|&q| !filled[q] && !used[q])
            .collect();
        candidates.sort_unstable();
        candidates.dedup();
    }
    padded
}

/// The 4-neighbours of texel `c` in a row-major `w × h` grid.
pub(crate) fn neighbours(w: usize, h: usize, c: usize) -> impl Iterator<Item = usize> {
    let (i, j) = (c % w, c / w);
    [
        (i > 0).then(|| c - 1),
        (i + 1 < w).then(|| c + 1),
        (j > 0).then(|| c - w),
        (j + 1 < h).then(|| c + w),
    ]
    .into_iter()
    .flatten()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn padding_grows_into_unused_texels_only() {
        // 8×1: texels 0..3 used, 2 and 3 decorated; 4.. unused gutter.
        let mut t = Texture {
            width: 8,
            height: 1,
            texels: vec![[100, 100, 100, 65535]; 8],
            sixteen_bit: false,
        };
        t.texels[2] = [1000, 0, 0, 65535];
        t.texels[3] = [2000, 0, 0, 65535];
        let used = [true, true, true, true, false, false, false, false];
        let decorated = [false, false, true, true, false, false, false, false];
        assert_eq!(pad(&mut t, &used, &decorated), 4);
        assert_eq!(t.texels[4], [2000, 0, 0, 65535]);
        assert_eq!(t.texels[7], [2000, 0, 0, 65535]);
        // Used texels outside the decal keep their colour.
        assert_eq!(t.texels[1], [100, 100, 100, 65535]);
    }

    /// One triangle over the lower-left half of the texture.
    fn half_texture_triangle() -> Scene {
        use glam::{DVec2, DVec3};
        let mut scene = Scene::default();
        scene.materials.push(crate::engine::scene::Material {
            name: "half".into(),
            base_color_factor: [1.0; 4],
            texture: None,
            maps: Default::default(),
        });
        let positions = [DVec3::ZERO, DVec3::X, DVec3::Y];
        let uvs = [
            DVec2::new(0.0, 0.0),
            DVec2::new(1.0, 1.0),
            DVec2::new(0.0, 1.0),
        ];
        scene.push_mesh(&positions, &uvs, &[[0, 1, 2]], 0);
        scene
    }

    /// A region holding every texel of the tests' textures.
    const ALL: TexelRegion = (0, u32::MAX, 0, u32::MAX);

    #[test]
    fn used_texels_in_a_region_are_those_of_the_whole_table_there() {
        use glam::{DVec2, DVec3};
        let mut scene = half_texture_triangle();
        // A small triangle far from the region, one wrapped in from the next repetition over
        // it, and one in it.
        let p = [DVec3::ZERO, DVec3::X, DVec3::Y];
        for uv in [
            [(0.80, 0.05), (0.95, 0.05), (0.80, 0.20)],
            [(1.10, 0.30), (1.30, 0.30), (1.10, 0.50)],
            [(0.20, 0.60), (0.35, 0.60), (0.20, 0.75)],
        ] {
            let uv = uv.map(|(u, v)| DVec2::new(u, v));
            scene.push_mesh(&p, &uv, &[[0, 1, 2]], 0);
        }
        let (w, h) = (64, 64);
        let whole = used_texels(&scene, 0, w, h);
        let region = (0, 30, 10, 50);
        let near = used_texels_in(&scene, 0, (w, h), Some(region));
        let at = |x: u32, y: u32| (y * w + x) as usize;
        for y in region.2..=region.3 {
            for x in region.0..=region.1 {
                assert_eq!(near[at(x, y)], whole[at(x, y)], "texel ({x}, {y})");
            }
        }
        // The far triangle was left out, the wrapped one is in.
        assert!(whole[at(55, 6)] && !near[at(55, 6)]);
        assert!(whole[at(10, 25)] && near[at(10, 25)]);
    }

    #[test]
    fn the_memo_gives_the_used_texels_and_keeps_only_small_textures() {
        let scene = half_texture_triangle();
        let memo = UsedTexels::default();
        let want = used_texels(&scene, 0, 64, 32);
        let used = want.iter().filter(|&&u| u).count();
        assert!((900..=1150).contains(&used), "{used} of 2048 texels used");
        let first = memo.of(&scene, 0, (64, 32), || ALL);
        assert_eq!(*first, want);
        assert!(Arc::ptr_eq(&first, &memo.of(&scene, 0, (64, 32), || ALL)));
        // Another size is its own entry, a texture past the memo's limit none.
        assert_eq!(
            *memo.of(&scene, 0, (32, 32), || ALL),
            used_texels(&scene, 0, 32, 32)
        );
        let big = memo.of(&scene, 0, (4096, 2048), || ALL);
        assert!(!Arc::ptr_eq(
            &big,
            &memo.of(&scene, 0, (4096, 2048), || ALL)
        ));
        assert_eq!(memo.kept.lock().map(|k| k.len()).ok(), Some(2));
    }

    /// Padding as a scan of every texel per ring: what [`pad`] must give.
    fn pad_by_scans(texture: &mut Texture, used: &[bool], decorated: &[bool]) -> usize {
        let (w, h) = (texture.width as usize, texture.height as usize);
        let mut filled = decorated.to_vec();
        let mut padded = 0;
        for _ in 0..PADDING_TEXELS {
            let mut ring = Vec::new();
            for c in 0..w * h {
                if filled[c] || used[c] {
                    continue;
                }
                let near: Vec<usize> = neighbours(w, h, c).filter(|&q| filled[q]).collect();
                if !near.is_empty() {
                    let n = near.len() as u32;
                    let sum = near.iter().fold([0u32; 4], |mut a, &q| {
                        a.iter_mut()
                            .zip(texture.texels[q])
                            .for_each(|(a, v)| *a += u32::from(v));
                        a
                    });
                    ring.push((c, sum.map(|v| ((v + n / 2) / n) as u16)));
                }
            }
            padded += ring.len();
            for (c, value) in ring {
                texture.texels[c] = value;
                filled[c] = true;
            }
        }
        padded
    }

    #[test]
    fn rings_grown_from_the_last_ring_equal_rings_found_by_scans() {
        let (w, h) = (41usize, 29usize);
        // Charts: a disc and a bar used, the decal over part of them, the rest gutter.
        let used: Vec<bool> = (0..w * h)
            .map(|c| {
                let (x, y) = ((c % w) as f64, (c / w) as f64);
                (x - 12.0).hypot(y - 14.0) < 9.0 || (27..35).contains(&(c % w)) && y > 3.0
            })
            .collect();
        let decorated: Vec<bool> = (0..w * h).map(|c| used[c] && (c % w) % 7 < 4).collect();
        let mut texture = Texture {
            width: w as u32,
            height: h as u32,
            texels: (0..w * h)
                .map(|c| [(c * 997 % 65536) as u16, (c * 31) as u16, 7, 65535])
                .collect(),
            sixteen_bit: true,
        };
        let mut reference = texture.clone();
        let n = pad(&mut texture, &used, &decorated);
        assert_eq!(n, pad_by_scans(&mut reference, &used, &decorated));
        assert!(n > 100, "{n} texels padded");
        assert_eq!(texture.texels, reference.texels);
    }
}
