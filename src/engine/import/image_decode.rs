//! Raster images decoded with the decoder's own allocations capped, and a PNG's compressed
//! ancillary chunks (ICC profile, compressed text) left out before it is read: a few kilobytes
//! of PNG can claim hundreds of megabytes there, which a size read from the header does not
//! show, and isodecal reads raw values whatever colour-space chunks a file carries. Callers
//! check the header's size against their budget first.

use std::borrow::Cow;
use std::io::Cursor;

use image::{DynamicImage, ImageFormat, ImageReader, Limits};

/// The image's format, guessed from its first bytes.
pub fn format_of(bytes: &[u8]) -> Option<ImageFormat> {
    ImageReader::new(Cursor::new(bytes))
        .with_guessed_format()
        .ok()?
        .format()
}

/// The image's width and height, read from its header (the decoder allocating at most
/// `max_alloc` bytes: the chunks before the pixels are inflated to find it).
///
/// # Errors
/// The decoder's message.
pub fn dimensions_of(bytes: &[u8], max_alloc: u64) -> Result<(u32, u32), String> {
    reader(bytes, max_alloc)?
        .into_dimensions()
        .map_err(|e| e.to_string())
}

/// Decodes `bytes`, the decoder allocating at most `max_alloc` bytes.
///
/// # Errors
/// The decoder's message (one saying the limit was reached where it was).
pub fn decode_within(bytes: &[u8], max_alloc: u64) -> Result<DynamicImage, String> {
    let decoder = reader(bytes, max_alloc)?
        .into_decoder()
        .map_err(|e| e.to_string())?;
    DynamicImage::from_decoder(decoder).map_err(|e| e.to_string())
}

/// A reader of `bytes` (a PNG without its compressed ancillary chunks) whose decoder allocates
/// at most `max_alloc` bytes (given to the reader, not to the decoder made from it: the PNG
/// decoder takes its limit for ancillary chunks when it is made).
fn reader(bytes: &[u8], max_alloc: u64) -> Result<ImageReader<Cursor<Cow<'_, [u8]>>>, String> {
    let mut limits = Limits::default();
    limits.max_alloc = Some(max_alloc);
    let mut reader = ImageReader::new(Cursor::new(without_compressed_chunks(bytes)))
        .with_guessed_format()
        .map_err(|e| e.to_string())?;
    reader.limits(limits);
    Ok(reader)
}

/// The PNG signature.
const PNG_SIGNATURE: &[u8; 8] = b"\x89PNG\r\n\x1a\n";

/// Ancillary chunks whose data is compressed and which isodecal does not read.
const COMPRESSED_ANCILLARY: [&[u8; 4]; 3] = [b"iCCP", b"zTXt", b"iTXt"];

/// A PNG's bytes without its iCCP, zTXt and iTXt chunks (any other file, or a PNG whose chunks
/// do not walk to its end, as it is: the decoder reports what is wrong with it).
fn without_compressed_chunks(bytes: &[u8]) -> Cow<'_, [u8]> {
    if !bytes.starts_with(PNG_SIGNATURE) {
        return Cow::Borrowed(bytes);
    }
    let mut kept = PNG_SIGNATURE.to_vec();
    let mut at = PNG_SIGNATURE.len();
    let mut dropped = false;
    while at < bytes.len() {
        let Some(head) = bytes.get(at..at + 8) else {
            return Cow::Borrowed(bytes);
        };
        let len = u32::from_be_bytes([head[0], head[1], head[2], head[3]]) as usize;
        let Some(end) = len
            .checked_add(12)
            .map(|n| at + n)
            .filter(|&e| e <= bytes.len())
        else {
            return Cow::Borrowed(bytes);
        };
        if COMPRESSED_ANCILLARY
            .iter()
            .any(|kind| head[4..8] == kind[..])
        {
            dropped = true;
        } else {
            kept.extend_from_slice(&bytes[at..end]);
        }
        at = end;
    }
    if dropped {
        Cow::Owned(kept)
    } else {
        Cow::Borrowed(bytes)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn chunk(out: &mut Vec<u8>, kind: &[u8; 4], data: &[u8]) {
        out.extend((data.len() as u32).to_be_bytes());
        out.extend(kind);
        out.extend(data);
        out.extend([0; 4]);
    }

    #[test]
    fn compressed_ancillary_chunks_are_left_out_and_the_rest_kept_in_order() {
        let mut png = PNG_SIGNATURE.to_vec();
        chunk(&mut png, b"IHDR", &[1; 13]);
        chunk(&mut png, b"iCCP", &[2; 40]);
        chunk(&mut png, b"IDAT", &[3; 7]);
        chunk(&mut png, b"zTXt", &[4; 9]);
        chunk(&mut png, b"IEND", &[]);
        let mut want = PNG_SIGNATURE.to_vec();
        chunk(&mut want, b"IHDR", &[1; 13]);
        chunk(&mut want, b"IDAT", &[3; 7]);
        chunk(&mut want, b"IEND", &[]);
        assert_eq!(&*without_compressed_chunks(&png), &want[..]);
        // A chunk claiming more bytes than the file has: left as it is.
        let mut cut = png.clone();
        cut.truncate(40);
        assert_eq!(&*without_compressed_chunks(&cut), &cut[..]);
        assert!(matches!(without_compressed_chunks(&want), Cow::Borrowed(_)));
    }
}
