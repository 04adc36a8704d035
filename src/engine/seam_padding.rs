//! Padding at chart borders: texels that no triangle of the material uses, next to texels a
//! decal covers, take the decal's colour (a few texels deep), so that bilinear and mip-mapped
//! sampling across a UV seam reads the decal instead of the texture's gutter and shows no seam
//! line. Texels some surface uses are never touched.

use super::scene::{Scene, Texture};
use super::uv_raster::rasterize;

/// How many texels deep the padding goes.
pub const PADDING_TEXELS: usize = 4;

/// The texels of a `width × height` texture whose centers some triangle of `material` covers
/// (UVs wrapped as sampling wraps them).
pub fn used_texels(scene: &Scene, material: u32, width: u32, height: u32) -> Vec<bool> {
    let mut used = vec![false; width as usize * height as usize];
    let scale = glam::DVec2::new(f64::from(width), f64::from(height));
    let tile = u64::from(width) * u64::from(height);
    for t in (0..scene.triangles.len()).filter(|&t| scene.triangle_material[t] == material) {
        let corners = scene.uv_corners(t).map(|uv| uv * scale);
        // A triangle spanning the texture many times uses all of it.
        if !rasterize(corners, width, height, 4 * tile, |texel, _, _| {
            used[texel as usize] = true;
        }) {
            used.iter_mut().for_each(|u| *u = true);
            break;
        }
    }
    used
}

/// Grows the decorated texels (`decorated`) of `texture` into unused texels (`used` false), one
/// ring per step for [`PADDING_TEXELS`] steps, each new texel the mean of its decorated
/// 4-neighbours. Returns how many texels were padded.
pub fn pad(texture: &mut Texture, used: &[bool], decorated: &[bool]) -> usize {
    let (w, h) = (texture.width as usize, texture.height as usize);
    let mut filled = decorated.to_vec();
    let mut padded = 0;
    for _ in 0..PADDING_TEXELS {
        let mut ring = Vec::new();
        for j in 0..h {
            for i in 0..w {
                let c = j * w + i;
                if filled[c] || used[c] {
                    continue;
                }
                let mut sum = [0u32; 4];
                let mut n = 0u32;
                let neighbours = [
                    (i > 0).then(|| c - 1),
                    (i + 1 < w).then(|| c + 1),
                    (j > 0).then(|| c - w),
                    (j + 1 < h).then(|| c + w),
                ];
                for q in neighbours.into_iter().flatten().filter(|&q| filled[q]) {
                    for (acc, v) in sum.iter_mut().zip(texture.texels[q]) {
                        *acc += u32::from(v);
                    }
                    n += 1;
                }
                if n > 0 {
                    ring.push((c, sum.map(|v| ((v + n / 2) / n) as u16)));
                }
            }
        }
        if ring.is_empty() {
            break;
        }
        padded += ring.len();
        for (c, value) in ring {
            texture.texels[c] = value;
            filled[c] = true;
        }
    }
    padded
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
}
