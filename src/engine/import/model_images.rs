//! The model's images, decoded one at a time within the memory budget: each one's size read
//! from its header and checked before its pixels are decoded, the decoder's own allocations
//! capped (a PNG whose compressed ICC profile inflates to hundreds of megabytes), and every
//! failure naming `images[i]` and where its bytes came from.

use std::path::Path;

use super::files::{read_regular_file, uri_path};
use super::image_decode::{decode_within, dimensions_of, format_of};
use crate::engine::memory_budget::MemoryBudget;
use crate::engine::scene::Texture;

/// Bytes one pixel of a model image takes while it is read: the decoder's buffer (up to 8),
/// the 16-bit RGBA copy and the texels made from it (8 each).
const BYTES_PER_PIXEL: u64 = 24;

/// Every image of `doc` as a texture (16-bit RGBA, 8-bit values times 257), in index order.
///
/// # Errors
/// One line naming the image: its bytes missing or not a PNG or JPEG, its decode failing, or
/// the images together needing more than `budget`.
pub(super) fn decoded(
    doc: &gltf::Document,
    base: &Path,
    buffers: &[gltf::buffer::Data],
    budget: MemoryBudget,
) -> Result<Vec<Texture>, String> {
    let mut total = 0u64;
    doc.images()
        .map(|image| {
            let what = format!("images[{}]", image.index());
            let (bytes, from) =
                encoded(&image, base, buffers).map_err(|e| format!("{what}: {e}"))?;
            let at = format!("{what} ({from})");
            let texture = decode(&bytes, budget, &mut total).map_err(|e| format!("{at}: {e}"))?;
            Ok(texture)
        })
        .collect()
}

/// The image's encoded bytes and where they came from (its buffer view, a data URI, a file).
fn encoded(
    image: &gltf::Image<'_>,
    base: &Path,
    buffers: &[gltf::buffer::Data],
) -> Result<(Vec<u8>, String), String> {
    match image.source() {
        gltf::image::Source::View { view, .. } => {
            let from = format!("bufferViews[{}]", view.index());
            let data = buffers
                .get(view.buffer().index())
                .ok_or_else(|| format!("{from} names a buffer that was not read"))?;
            let end = view.offset().checked_add(view.length());
            let bytes = end
                .and_then(|end| data.0.get(view.offset()..end))
                .ok_or_else(|| format!("{from} runs past the end of its buffer"))?;
            Ok((bytes.to_vec(), from))
        }
        gltf::image::Source::Uri { uri, .. } => {
            if let Some(rest) = uri.strip_prefix("data:") {
                let (_, payload) = rest
                    .split_once(";base64,")
                    .ok_or("a data URI that is not base64")?;
                use base64::Engine as _;
                let bytes = base64::engine::general_purpose::STANDARD
                    .decode(payload)
                    .map_err(|e| format!("its data URI is not valid base64: {e}"))?;
                return Ok((bytes, "data URI".into()));
            }
            let file = base.join(uri_path(uri)?);
            let bytes = read_regular_file(&file).map_err(|e| e.to_string())?;
            Ok((bytes, file.display().to_string()))
        }
    }
}

/// Decodes one PNG or JPEG, its pixels counted into `total` against `budget` before any is
/// decoded.
fn decode(bytes: &[u8], budget: MemoryBudget, total: &mut u64) -> Result<Texture, String> {
    match format_of(bytes) {
        Some(image::ImageFormat::Png | image::ImageFormat::Jpeg) => {}
        _ => return Err("not a PNG or JPEG image (glTF's two image formats)".into()),
    }
    let (w, h) = dimensions_of(bytes, budget.bytes)?;
    if w == 0 || h == 0 {
        return Err("the image is empty".into());
    }
    *total += u64::from(w) * u64::from(h) * BYTES_PER_PIXEL;
    budget
        .check(|| format!("{w}×{h} pixels"), *total)
        .map_err(|e| e.to_string())?;
    let image = decode_within(bytes, budget.bytes)?;
    let sixteen_bit = image.color().bytes_per_pixel() > image.color().channel_count();
    let rgba = image.into_rgba16();
    let texels = rgba
        .as_raw()
        .chunks_exact(4)
        .map(|c| [c[0], c[1], c[2], c[3]])
        .collect();
    Ok(Texture {
        width: w,
        height: h,
        texels,
        sixteen_bit,
    })
}
