//! The decal image: PNG (8 or 16 bit) or JPEG, held as linear-light premultiplied RGBA with a
//! mip pyramid for minification.

use std::path::Path;

use crate::engine::color::srgb_to_linear;
use crate::engine::error::{Error, Result};
use crate::engine::import::image_decode;

/// One mip level, row-major, premultiplied linear RGBA.
#[derive(Clone, Debug)]
pub struct MipLevel {
    /// Width in pixels.
    pub width: u32,
    /// Height in pixels.
    pub height: u32,
    /// Pixels.
    pub pixels: Vec<[f32; 4]>,
}

/// How an image's values are read.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum ImageKind {
    /// Base colour: sRGB, alpha the coverage (held linear, premultiplied).
    Colour,
    /// Emissive colour: sRGB, alpha ignored.
    Emissive,
    /// A tangent-space normal map: raw values, RGB required, alpha ignored.
    Normal,
    /// Linear data (occlusion, roughness, metallic): raw values, alpha ignored.
    Data,
    /// A grey mask: luminance of the raw values times alpha, in every channel.
    Mask,
}

/// A decal ready for sampling.
#[derive(Clone, Debug)]
pub struct DecalImage {
    /// Level 0 is the image itself; each next level halves it (box filter), down to 1×1.
    pub levels: Vec<MipLevel>,
}

impl DecalImage {
    /// Loads and decodes an image file.
    ///
    /// # Errors
    /// [`Error::Read`] when it cannot be read, [`Error::Image`] when it cannot be decoded.
    pub fn load(path: &Path) -> Result<Self> {
        Self::load_within(
            path,
            &crate::engine::memory_budget::MemoryBudget::new(u64::MAX),
            "image",
        )
    }

    /// As [`DecalImage::load`], refusing before decoding an image whose decoded pixels (with
    /// their mip levels) would not fit `budget`; `field` names it in that error.
    ///
    /// # Errors
    /// As [`DecalImage::load`], and [`Error::OverBudget`].
    pub fn load_within(
        path: &Path,
        budget: &crate::engine::memory_budget::MemoryBudget,
        field: &str,
    ) -> Result<Self> {
        Self::load_as(path, budget, field, ImageKind::Colour)
    }

    /// As [`DecalImage::load_within`], the values read as `kind` says.
    ///
    /// # Errors
    /// As [`DecalImage::load_within`]; [`Error::InvalidParameter`] naming `field` for a grey
    /// image given as a normal map.
    pub fn load_as(
        path: &Path,
        budget: &crate::engine::memory_budget::MemoryBudget,
        field: &str,
        kind: ImageKind,
    ) -> Result<Self> {
        let bytes = crate::engine::import::files::read_regular_file(path).map_err(|e| match e {
            Error::Model { path, reason } => Error::Image { path, reason },
            e => e,
        })?;
        if let Ok((w, h)) = image_decode::dimensions_of(&bytes, budget.bytes) {
            let need =
                u64::from(w) * u64::from(h) * crate::engine::memory_budget::DECAL_BYTES_PER_PIXEL;
            budget.check(|| format!("{field} ({}, {w}×{h})", path.display()), need)?;
        }
        // The decoder's own allocations (an ICC profile, text chunks) within the budget too.
        let img =
            image_decode::decode_within(&bytes, budget.bytes).map_err(|reason| Error::Image {
                path: path.to_owned(),
                reason,
            })?;
        if img.width() == 0 || img.height() == 0 {
            return Err(Error::Image {
                path: path.to_owned(),
                reason: "the image is empty".into(),
            });
        }
        if kind == ImageKind::Normal && !img.color().has_color() {
            return Err(Error::InvalidParameter {
                field: format!("{field} ({})", path.display()),
                reason: "a normal map needs red, green and blue; this image is grey".into(),
            });
        }
        // 8-bit values divided by 255, 16-bit by 65535; no colour-space chunk is applied.
        let rgba = img.to_rgba32f();
        let (w, h) = (rgba.width(), rgba.height());
        Ok(Self::from_values(
            w,
            h,
            rgba.pixels().map(|p| p.0).collect(),
            kind,
        ))
    }

    /// A decal from an image's values in [0, 1] (straight alpha), read as `kind` says.
    pub fn from_values(width: u32, height: u32, values: Vec<[f32; 4]>, kind: ImageKind) -> Self {
        let pixels = values.into_iter();
        match kind {
            ImageKind::Colour => Self::from_srgb_rgba(width, height, pixels.collect()),
            ImageKind::Emissive => Self::from_srgb_rgba(
                width,
                height,
                pixels.map(|[r, g, b, _]| [r, g, b, 1.0]).collect(),
            ),
            ImageKind::Normal | ImageKind::Data => Self::from_pixels(
                width,
                height,
                pixels.map(|[r, g, b, _]| [r, g, b, 1.0]).collect(),
            ),
            ImageKind::Mask => {
                let grey = |[r, g, b, a]: [f32; 4]| (0.2126 * r + 0.7152 * g + 0.0722 * b) * a;
                Self::from_pixels(width, height, pixels.map(|p| [grey(p); 4]).collect())
            }
        }
    }

    /// The aspect ratio (width over height).
    pub fn aspect(&self) -> f64 {
        f64::from(self.width()) / f64::from(self.height())
    }

    /// A decal whose values are sampled as they are (linear data: normal maps, ORM, masks).
    pub fn from_pixels(width: u32, height: u32, pixels: Vec<[f32; 4]>) -> Self {
        let mut levels = vec![MipLevel {
            width,
            height,
            pixels,
        }];
        while let Some(last) = levels.last() {
            if last.width == 1 && last.height == 1 {
                break;
            }
            let next = half(last);
            levels.push(next);
        }
        Self { levels }
    }

    /// The image flipped left–right, its mip levels made again from the flipped image (so they
    /// are exactly those of a flipped file: a true mirror image's twin).
    pub fn flipped_left_right(&self) -> Self {
        let m = &self.levels[0];
        let w = m.width as usize;
        let pixels = m
            .pixels
            .chunks_exact(w)
            .flat_map(|row| row.iter().rev().copied())
            .collect();
        Self::from_pixels(m.width, m.height, pixels)
    }

    /// A decal from sRGB-encoded straight-alpha RGBA in [0,1].
    pub fn from_srgb_rgba(width: u32, height: u32, srgb: Vec<[f32; 4]>) -> Self {
        Self::from_pixels(width, height, premultiplied_linear(srgb))
    }
}

fn premultiplied_linear(srgb: Vec<[f32; 4]>) -> Vec<[f32; 4]> {
    srgb.into_iter()
        .map(|[r, g, b, a]| {
            let a = a.clamp(0.0, 1.0);
            [
                srgb_to_linear(r) * a,
                srgb_to_linear(g) * a,
                srgb_to_linear(b) * a,
                a,
            ]
        })
        .collect()
}

impl DecalImage {
    /// Width of the image in pixels.
    pub fn width(&self) -> u32 {
        self.levels[0].width
    }

    /// Height of the image in pixels.
    pub fn height(&self) -> u32 {
        self.levels[0].height
    }

    /// Trilinear sample at level-0 pixel coordinates `(x, y)` (pixel centers at +0.5), `lod` in
    /// mip levels; clamp to edge.
    pub fn sample(&self, x: f64, y: f64, lod: f64) -> [f32; 4] {
        let max = (self.levels.len() - 1) as f64;
        let lod = lod.clamp(0.0, max);
        // Truncation is the floor of a value clamped non-negative (and needs no libm call).
        let l0 = lod as usize;
        let t = (lod - l0 as f64) as f32;
        let a = self.bilinear(l0, x, y);
        if t <= 0.0 || l0 + 1 >= self.levels.len() {
            return a;
        }
        let b = self.bilinear(l0 + 1, x, y);
        std::array::from_fn(|k| a[k] + (b[k] - a[k]) * t)
    }

    fn bilinear(&self, level: usize, x: f64, y: f64) -> [f32; 4] {
        let m = &self.levels[level];
        // Level 0's scale is 1 (and its two divisions are worth skipping: most samples of a
        // decal the texture magnifies are there).
        let (sx, sy) = if level == 0 {
            (1.0, 1.0)
        } else {
            (
                f64::from(m.width) / f64::from(self.levels[0].width),
                f64::from(m.height) / f64::from(self.levels[0].height),
            )
        };
        let fx = (x * sx - 0.5).clamp(0.0, f64::from(m.width - 1));
        let fy = (y * sy - 0.5).clamp(0.0, f64::from(m.height - 1));
        let (x0, y0) = (fx as u32, fy as u32);
        let (x1, y1) = ((x0 + 1).min(m.width - 1), (y0 + 1).min(m.height - 1));
        let (tx, ty) = ((fx - f64::from(x0)) as f32, (fy - f64::from(y0)) as f32);
        let at = |i: u32, j: u32| m.pixels[(j * m.width + i) as usize];
        let (p00, p10, p01, p11) = (at(x0, y0), at(x1, y0), at(x0, y1), at(x1, y1));
        std::array::from_fn(|k| {
            let top = p00[k] + (p10[k] - p00[k]) * tx;
            let bottom = p01[k] + (p11[k] - p01[k]) * tx;
            top + (bottom - top) * ty
        })
    }
}

fn half(m: &MipLevel) -> MipLevel {
    let w = (m.width / 2).max(1);
    let h = (m.height / 2).max(1);
    let mut pixels = Vec::with_capacity((w * h) as usize);
    for j in 0..h {
        for i in 0..w {
            let mut acc = [0.0f32; 4];
            let mut n = 0.0;
            for (di, dj) in [(0, 0), (1, 0), (0, 1), (1, 1)] {
                let (x, y) = (
                    (2 * i + di).min(m.width - 1),
                    (2 * j + dj).min(m.height - 1),
                );
                let p = m.pixels[(y * m.width + x) as usize];
                for k in 0..4 {
                    acc[k] += p[k];
                }
                n += 1.0;
            }
            pixels.push(acc.map(|v| v / n));
        }
    }
    MipLevel {
        width: w,
        height: h,
        pixels,
    }
}
