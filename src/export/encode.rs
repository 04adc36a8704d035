//! Encoding textures (PNG) into memory (the warp maps' OpenEXR: [`super::exr_zip`]).

use image::codecs::png::{CompressionType, FilterType, PngEncoder};
use image::{ExtendedColorType, ImageEncoder as _};

use crate::engine::color::to_u8;
use crate::engine::error::{Error, Result};
use crate::engine::scene::Texture;

fn encode_error(name: &str, e: &image::ImageError) -> Error {
    Error::Write {
        path: name.into(),
        reason: e.to_string(),
    }
}

/// A texture as PNG: 16-bit where the source was, else 8-bit RGBA.
pub fn png(texture: &Texture, name: &str) -> Result<Vec<u8>> {
    let mut out = Vec::new();
    let encoder =
        PngEncoder::new_with_quality(&mut out, CompressionType::Fast, FilterType::Adaptive);
    let (w, h) = (texture.width, texture.height);
    if texture.sixteen_bit {
        let bytes: Vec<u8> = channels(texture).flat_map(u16::to_be_bytes).collect();
        encoder
            .write_image(&bytes, w, h, ExtendedColorType::Rgba16)
            .map_err(|e| encode_error(name, &e))?;
    } else {
        let bytes: Vec<u8> = channels(texture).map(to_u8).collect();
        encoder
            .write_image(&bytes, w, h, ExtendedColorType::Rgba8)
            .map_err(|e| encode_error(name, &e))?;
    }
    Ok(out)
}

/// Every channel of every texel in order: a flat iterator of known length, so the encoders'
/// bytes are collected into one allocation (a 4096² texture's 64 MB, not regrown by doubling).
fn channels(texture: &Texture) -> impl ExactSizeIterator<Item = u16> + '_ {
    texture.texels.as_flattened().iter().copied()
}

/// The PNGs an export has encoded, by the texture each holds, so that `model.glb` embeds those
/// bytes instead of encoding the same textures again.
#[derive(Default)]
pub struct EncodedPngs<'a>(pub Vec<(&'a Texture, &'a [u8])>);

impl EncodedPngs<'_> {
    /// `texture` as PNG: the bytes already encoded for it, or encoded now.
    ///
    /// # Errors
    /// As [`png`].
    pub fn png(&self, texture: &Texture, name: &str) -> Result<std::borrow::Cow<'_, [u8]>> {
        match self.0.iter().find(|(t, _)| std::ptr::eq(*t, texture)) {
            Some((_, bytes)) => Ok(std::borrow::Cow::Borrowed(bytes)),
            None => png(texture, name).map(std::borrow::Cow::Owned),
        }
    }
}
