//! SVG and text decals (SPEC "SVG decals", "Text decals"): a vector image parsed once and drawn
//! for each bake at the density its texels need, never through a fixed-size raster. The
//! drawing is resvg's (usvg parses, shaping text through its font database); bands of rows are
//! drawn on every core, resvg itself drawing on one.

use std::path::Path;
use std::sync::Arc;

use rayon::prelude::*;
use resvg::tiny_skia::{Pixmap, Transform};
use resvg::usvg;

use super::decal_image::{DecalImage, ImageKind};
use super::resample::{CoveredTaps, Tap};
use super::tap_bands::TapSource;
use crate::engine::error::{Error, Result};
use crate::engine::import::files::read_regular_file_within;

/// Rows of a band drawn on one core.
const BAND_ROWS: u32 = 64;
/// The largest side an SVG decal is drawn at, pixels (a 4096² texture's decal at 1:1).
pub const MAX_SIDE: u32 = 4096;
/// The largest SVG file read, bytes: larger is refused before parsing.
pub const MAX_SVG_BYTES: u64 = 64 << 20;

/// A vector image and the rectangle of its user space that is the decal.
pub struct VectorImage {
    tree: usvg::Tree,
    /// Left, top, width, height of the decal's rectangle in the tree's user units.
    view: [f32; 4],
}

impl std::fmt::Debug for VectorImage {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("VectorImage")
            .field("view", &self.view)
            .finish_non_exhaustive()
    }
}

impl VectorImage {
    /// Parses an SVG file; text in it is shaped with `fonts`.
    ///
    /// # Errors
    /// [`Error::Image`] naming `path` for a file that is not SVG, or draws nothing of any size.
    pub fn parse(bytes: &[u8], path: &Path, fonts: Arc<usvg::fontdb::Database>) -> Result<Self> {
        let bad = |reason: String| Error::Image {
            path: path.to_owned(),
            reason,
        };
        let tree = parse_tree(bytes, path.parent(), fonts)
            .map_err(|e| bad(format!("not a valid SVG file: {e}")))?;
        let size = tree.size();
        Ok(Self {
            view: [0.0, 0.0, size.width(), size.height()],
            tree,
        })
    }

    /// A parsed tree whose decal is the rectangle `view` (left, top, width, height).
    pub(crate) fn with_view(tree: usvg::Tree, view: [f32; 4]) -> Self {
        Self { tree, view }
    }

    /// Width over height of the decal's rectangle.
    pub fn aspect(&self) -> f64 {
        f64::from(self.view[2]) / f64::from(self.view[3])
    }

    /// The height that goes with `width` pixels at the image's aspect (at least 1).
    pub fn height_for(&self, width: u32) -> u32 {
        ((f64::from(width) / self.aspect()).round() as u32).max(1)
    }

    /// The image drawn `width` pixels wide (its height at its aspect), read as `kind` reads an
    /// image file's values: straight-alpha sRGB RGBA in [0, 1] as an SVG renderer writes it.
    pub fn draw(&self, width: u32, kind: ImageKind) -> DecalImage {
        let (w, h) = (width.max(1), self.height_for(width));
        let [left, top, vw, vh] = self.view;
        let (sx, sy) = (w as f32 / vw, h as f32 / vh);
        let bands: Vec<u32> = (0..h.div_ceil(BAND_ROWS)).collect();
        let rows: Vec<Vec<[f32; 4]>> = bands
            .par_iter()
            .map(|&b| {
                let y0 = b * BAND_ROWS;
                let rows = BAND_ROWS.min(h - y0);
                // A pixmap of a positive size always exists; none is an empty band.
                let Some(mut pixmap) = Pixmap::new(w, rows) else {
                    return Vec::new();
                };
                let t = Transform::from_row(sx, 0.0, 0.0, sy, -left * sx, -top * sy - y0 as f32);
                resvg::render(&self.tree, t, &mut pixmap.as_mut());
                pixmap
                    .pixels()
                    .iter()
                    .map(|p| straight(p.demultiply()))
                    .collect()
            })
            .collect();
        let pixels: Vec<[f32; 4]> = rows.into_iter().flatten().collect();
        DecalImage::from_values(w, h, pixels, kind)
    }
}

/// Texel rows read at a time while measuring the density.
const MEASURE_ROWS: usize = 256;
/// The share of texels finer than the density drawn at: the finest few (at grazing angles, or
/// slivers) do not set the size of the whole drawing.
const FINEST_SHARE: f64 = 0.05;

/// How many pixels wide a vector image of `aspect` must be drawn for the texels of `taps`: so
/// that a pixel is as fine as the step of the resampler's footprint filter at all but the
/// finest [`FINEST_SHARE`] of texels (the filter takes up to 8 taps along a footprint's major
/// axis, so a step is the larger of the minor axis and an eighth of the major). A decal mapped
/// 1:1 onto a 1024² texture is drawn 1024 wide. At most [`MAX_SIDE`] on either side.
pub fn needed_width<'a>(taps: impl IntoIterator<Item = CoveredTaps<'a>>, aspect: f64) -> u32 {
    let mut steps: Vec<f32> = Vec::new();
    for source in taps {
        let texels = source.texel_count();
        let band = MEASURE_ROWS * source.row_length();
        for start in (0..texels).step_by(band.max(1)) {
            source.read(start..(start + band).min(texels), &mut |taps: &[Tap]| {
                steps.extend(taps.iter().filter_map(|t| step(t, aspect)));
            });
        }
    }
    let most = (f64::from(MAX_SIDE) * aspect.min(1.0)).floor().max(1.0);
    if steps.is_empty() {
        return most as u32;
    }
    let k = ((steps.len() as f64 * FINEST_SHARE) as usize).min(steps.len() - 1);
    let (_, finest, _) = steps.select_nth_unstable_by(k, f32::total_cmp);
    (1.0 / f64::from(*finest)).round().clamp(1.0, most) as u32
}

/// A tap's filter step in widths of the decal (its footprint measured in pixels of a drawing
/// one pixel wide), none for a footprint of no size.
fn step(t: &Tap, aspect: f64) -> Option<f32> {
    let pixels = |d: glam::DVec2| glam::DVec2::new(d.x, d.y / aspect).length();
    let (a, b) = (pixels(t.dx), pixels(t.dy));
    let (major, minor) = (a.max(b), a.min(b));
    let s = minor.max(major / 8.0);
    (s > 0.0 && s.is_finite()).then_some(s as f32)
}

/// An SVG document parsed, relative files found in `dir`, text shaped with `fonts`.
pub fn parse_tree(
    bytes: &[u8],
    dir: Option<&Path>,
    fonts: Arc<usvg::fontdb::Database>,
) -> std::result::Result<usvg::Tree, usvg::Error> {
    let options = usvg::Options {
        resources_dir: dir.map(Path::to_owned),
        ..usvg::Options::default()
    };
    let resolver = usvg::FontdbResolver::new(move || fonts);
    let resolvers = usvg::Resolvers {
        font: &resolver,
        image_href: bounded_images(),
    };
    usvg::Tree::from_data(bytes, &options, &resolvers)
}

/// The largest image file an SVG links to, bytes.
const MAX_LINKED_BYTES: u64 = 64 << 20;
/// The most pixels an image inside an SVG may claim (a 4096² image).
const MAX_LINKED_PIXELS: u64 = 4096 * 4096;

/// Images an SVG embeds or links to, bounded as hostile files must be: a linked file is read
/// only when it is a regular file under [`MAX_LINKED_BYTES`] (never a device or a pipe), and a
/// PNG or JPEG whose header claims more than [`MAX_LINKED_PIXELS`] is left out before resvg
/// decodes it; embedded SVGs go through the same rules.
fn bounded_images<'a>() -> usvg::ImageHrefResolver<'a> {
    let data = usvg::ImageHrefResolver::default_data_resolver();
    usvg::ImageHrefResolver {
        resolve_data: Box::new(move |mime, bytes, options, resolvers| {
            small_enough(&bytes).then(|| data(mime, bytes, options, resolvers))?
        }),
        resolve_string: Box::new(|href, options, _| {
            let path = options.get_abs_path(Path::new(href));
            let bytes = read_regular_file_within(&path, MAX_LINKED_BYTES).ok()?;
            if !small_enough(&bytes) {
                return None;
            }
            match image::guess_format(&bytes).ok()? {
                image::ImageFormat::Png => Some(usvg::ImageKind::PNG(Arc::new(bytes))),
                image::ImageFormat::Jpeg => Some(usvg::ImageKind::JPEG(Arc::new(bytes))),
                _ => None,
            }
        }),
    }
}

/// Whether an embedded or linked image claims few enough pixels to decode (anything that is
/// not a raster image resvg decodes passes: an SVG is parsed under the same bounds).
fn small_enough(bytes: &[u8]) -> bool {
    let reader = image::ImageReader::new(std::io::Cursor::new(bytes)).with_guessed_format();
    match reader.ok().filter(|r| r.format().is_some()) {
        Some(r) => r
            .into_dimensions()
            .is_ok_and(|(w, h)| u64::from(w) * u64::from(h) <= MAX_LINKED_PIXELS),
        None => true,
    }
}

/// A demultiplied 8-bit pixel as values in [0, 1].
fn straight(c: resvg::tiny_skia::ColorU8) -> [f32; 4] {
    [c.red(), c.green(), c.blue(), c.alpha()].map(|v| f32::from(v) / 255.0)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::engine::composite::text_layout::font_database;

    fn svg(body: &str) -> String {
        format!(
            r#"<svg xmlns="http://www.w3.org/2000/svg" xmlns:xlink="http://www.w3.org/1999/xlink" width="40" height="20">{body}</svg>"#
        )
    }

    #[test]
    fn the_svg_size_sets_the_aspect_and_a_drawing_is_as_wide_as_asked() {
        let v = VectorImage::parse(
            svg(r##"<rect x="0" y="0" width="20" height="20" fill="#ff0000"/>"##).as_bytes(),
            Path::new("a.svg"),
            font_database(None),
        )
        .expect("parses");
        assert_eq!(v.aspect(), 2.0);
        let img = v.draw(200, ImageKind::Colour);
        assert_eq!((img.width(), img.height()), (200, 100));
        let px = &img.levels[0].pixels;
        // The left half red and opaque, the right half empty; drawn in bands, no seam between.
        assert!(px[50 * 200 + 10][3] > 0.99 && px[50 * 200 + 10][0] > 0.99);
        assert!(px[50 * 200 + 150][3] < 0.01);
        assert!((0..100).all(|y| px[y * 200 + 99][3] > 0.99));
    }

    #[test]
    fn linked_devices_and_oversized_images_are_left_out_unread() {
        let dir = tempfile::tempdir().expect("dir");
        // A header claiming 100000 × 100000 pixels.
        let mut png = b"\x89PNG\r\n\x1a\n\0\0\0\rIHDR".to_vec();
        png.extend(100_000u32.to_be_bytes());
        png.extend(100_000u32.to_be_bytes());
        png.extend([8, 6, 0, 0, 0, 0, 0, 0, 0]);
        std::fs::write(dir.path().join("huge.png"), &png).expect("write");
        assert!(!small_enough(&png));
        let body = r#"<image xlink:href="/dev/zero" width="40" height="20"/><image xlink:href="huge.png" width="40" height="20"/>"#;
        let started = std::time::Instant::now();
        let v = VectorImage::parse(
            svg(body).as_bytes(),
            &dir.path().join("a.svg"),
            font_database(None),
        )
        .expect("parses, the images left out");
        let img = v.draw(40, ImageKind::Colour);
        assert!(img.levels[0].pixels.iter().all(|p| p[3] == 0.0));
        assert!(started.elapsed().as_secs() < 10);
    }

    #[test]
    fn a_file_that_is_not_svg_is_named() {
        let e = VectorImage::parse(
            b"not svg at all",
            Path::new("logo.svg"),
            font_database(None),
        )
        .expect_err("not svg")
        .to_string();
        assert!(e.contains("logo.svg") && e.contains("SVG"), "{e}");
    }
}
