//! The warp maps' OpenEXR files: one scanline part of four float32 channels, ZIP-compressed 16
//! lines a block (OpenEXR's own scheme: bytes split in halves, deltas, zlib), the blocks on
//! every core, each line made when its block is. A 4096² map is 268 MB of floats that are
//! mostly the same empty texel, so the file is small and is written without the whole image
//! ever being held as floats.

use rayon::prelude::*;

/// Lines per block of OpenEXR's ZIP compression.
const BLOCK_LINES: usize = 16;

/// OpenEXR's code for ZIP compression (16-line blocks).
const ZIP_COMPRESSION: u8 = 3;

/// OpenEXR's code for 32-bit float channels.
const FLOAT: i32 = 2;

/// An OpenEXR file of `width × height` RGBA float32 pixels; `line(y, out)` fills row `y` of it,
/// `4 × width` values, RGBA interleaved. `blank_lines(lines)` answers true only when every
/// pixel of `lines` is `blank` (a map's texels without the decal): those lines are not made.
/// Whole blocks of `blank` are compressed once and that block repeated.
pub fn rgba_f32(
    width: u32,
    height: u32,
    blank: [f32; 4],
    blank_lines: impl Fn(std::ops::Range<usize>) -> bool + Sync,
    line: impl Fn(usize, &mut [f32]) + Sync,
) -> Vec<u8> {
    let (w, h) = (width as usize, height as usize);
    let blank_block = std::sync::OnceLock::new();
    let blank_pixels = |lines: usize| blank.repeat(w * lines);
    let blocks: Vec<std::sync::Arc<Vec<u8>>> = (0..h.div_ceil(BLOCK_LINES))
        .into_par_iter()
        .map(|b| {
            let lines = b * BLOCK_LINES..((b + 1) * BLOCK_LINES).min(h);
            let full = lines.len() == BLOCK_LINES;
            let same = |p: &[f32]| {
                p.iter()
                    .zip(&blank)
                    .all(|(a, b)| a.to_bits() == b.to_bits())
            };
            // Lines known blank are not made; the others are checked.
            let made = (!blank_lines(lines.clone())).then(|| pixels(w, lines.clone(), &line));
            let is_blank = made
                .as_ref()
                .is_none_or(|rgba| rgba.chunks_exact(4).all(same));
            if full && is_blank {
                // Made once, as small as zlib can: it stands for most of a map's blocks.
                let best = || block(w, &blank_pixels(BLOCK_LINES), flate2::Compression::best());
                return blank_block
                    .get_or_init(|| std::sync::Arc::new(best()))
                    .clone();
            }
            let rgba = made.unwrap_or_else(|| blank_pixels(lines.len()));
            std::sync::Arc::new(block(w, &rgba, flate2::Compression::fast()))
        })
        .collect();
    let mut out = header(width, height);
    let table_end = out.len() + 8 * blocks.len();
    let mut offset = table_end as u64;
    for data in &blocks {
        out.extend_from_slice(&offset.to_le_bytes());
        offset += 8 + data.len() as u64;
    }
    for (b, data) in blocks.iter().enumerate() {
        out.extend_from_slice(&((b * BLOCK_LINES) as i32).to_le_bytes());
        out.extend_from_slice(&(data.len() as i32).to_le_bytes());
        out.extend_from_slice(data);
    }
    out
}

/// The RGBA pixels of `lines`, `w` a line.
fn pixels(w: usize, lines: std::ops::Range<usize>, line: &impl Fn(usize, &mut [f32])) -> Vec<f32> {
    let mut rgba = vec![0.0f32; 4 * w * lines.len()];
    for (y, out) in lines.zip(rgba.chunks_exact_mut(4 * w)) {
        line(y, out);
    }
    rgba
}

/// One block's data from its RGBA pixels (`w` a line): channels in name order (A, B, G, R) a
/// line at a time, ZIP compressed (or as they are, where compressing would not make them
/// smaller, as OpenEXR reads them).
fn block(w: usize, rgba: &[f32], level: flate2::Compression) -> Vec<u8> {
    let mut raw = Vec::with_capacity(4 * rgba.len());
    for line in rgba.chunks_exact(4 * w) {
        for channel in [3, 2, 1, 0] {
            raw.extend(
                line.chunks_exact(4)
                    .flat_map(|px| px[channel].to_le_bytes()),
            );
        }
    }
    let zipped = zip(&raw, level);
    if zipped.len() < raw.len() {
        zipped
    } else {
        raw
    }
}

/// OpenEXR's ZIP scheme: the bytes reordered (even-indexed first, then odd), each replaced by
/// its difference from the one before plus 128, then zlib.
fn zip(raw: &[u8], level: flate2::Compression) -> Vec<u8> {
    let half = raw.len().div_ceil(2);
    let mut t = vec![0u8; raw.len()];
    let (even, odd) = t.split_at_mut(half);
    for ((pair, e), o) in raw.chunks_exact(2).zip(even.iter_mut()).zip(odd.iter_mut()) {
        (*e, *o) = (pair[0], pair[1]);
    }
    if raw.len() % 2 == 1 {
        even[half - 1] = raw[raw.len() - 1];
    }
    let mut previous = t.first().copied().unwrap_or(0);
    for v in t.iter_mut().skip(1) {
        let d = v.wrapping_sub(previous).wrapping_add(128);
        previous = *v;
        *v = d;
    }
    let mut z = flate2::write::ZlibEncoder::new(Vec::with_capacity(raw.len() / 8), level);
    // Writing into memory cannot fail.
    match std::io::Write::write_all(&mut z, &t).and_then(|()| z.finish()) {
        Ok(bytes) => bytes,
        Err(_) => raw.to_vec(),
    }
}

/// The file's magic number, version and header (channels A, B, G, R as float32, ZIP, the data
/// and display windows of the whole image, increasing lines).
fn header(width: u32, height: u32) -> Vec<u8> {
    let mut out = Vec::new();
    out.extend_from_slice(&20_000_630_i32.to_le_bytes());
    out.extend_from_slice(&2_u32.to_le_bytes());
    let mut channels = Vec::new();
    for name in ["A", "B", "G", "R"] {
        channels.extend_from_slice(name.as_bytes());
        channels.push(0);
        channels.extend_from_slice(&FLOAT.to_le_bytes());
        channels.extend_from_slice(&[0, 0, 0, 0]);
        channels.extend_from_slice(&1_i32.to_le_bytes());
        channels.extend_from_slice(&1_i32.to_le_bytes());
    }
    channels.push(0);
    let window: Vec<u8> = [0, 0, width as i32 - 1, height as i32 - 1]
        .iter()
        .flat_map(|v: &i32| v.to_le_bytes())
        .collect();
    let attribute = |out: &mut Vec<u8>, name: &str, kind: &str, value: &[u8]| {
        for s in [name, kind] {
            out.extend_from_slice(s.as_bytes());
            out.push(0);
        }
        out.extend_from_slice(&(value.len() as i32).to_le_bytes());
        out.extend_from_slice(value);
    };
    attribute(&mut out, "channels", "chlist", &channels);
    attribute(&mut out, "compression", "compression", &[ZIP_COMPRESSION]);
    attribute(&mut out, "dataWindow", "box2i", &window);
    attribute(&mut out, "displayWindow", "box2i", &window);
    attribute(&mut out, "lineOrder", "lineOrder", &[0]);
    attribute(
        &mut out,
        "pixelAspectRatio",
        "float",
        &1.0_f32.to_le_bytes(),
    );
    attribute(&mut out, "screenWindowCenter", "v2f", &[0; 8]);
    attribute(
        &mut out,
        "screenWindowWidth",
        "float",
        &1.0_f32.to_le_bytes(),
    );
    out.push(0);
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Reads a file back with the `image` crate's OpenEXR decoder (the `exr` crate).
    fn read(bytes: &[u8]) -> (u32, u32, Vec<f32>) {
        let img = image::load_from_memory_with_format(bytes, image::ImageFormat::OpenExr)
            .expect("an OpenEXR file")
            .into_rgba32f();
        (img.width(), img.height(), img.into_raw())
    }

    #[test]
    fn an_independent_reader_gets_every_value_back() {
        // 37 × 53: a last block of 5 lines; smooth values (blocks that compress) and, from line
        // 40, scrambled bits (blocks stored as they are).
        let (w, h) = (37u32, 53u32);
        let value = |x: usize, y: usize, c: usize| -> f32 {
            if y >= 40 {
                let bits = ((x * 7919 + y * 104_729 + c * 15_485_863) as u32)
                    .wrapping_mul(2_654_435_761)
                    .rotate_left(13);
                f32::from_bits((bits & 0x3fff_ffff) | 0x0080_0000)
            } else {
                (x as f32 * 0.01 + y as f32 * 0.37 + c as f32) * if c == 2 { -1.0 } else { 1.0 }
            }
        };
        let bytes = rgba_f32(
            w,
            h,
            [0.0, 0.0, 0.0, 1.0],
            |_| false,
            |y, out| {
                for (x, px) in out.chunks_exact_mut(4).enumerate() {
                    for (c, v) in px.iter_mut().enumerate() {
                        *v = value(x, y, c);
                    }
                }
            },
        );
        let (rw, rh, back) = read(&bytes);
        assert_eq!((rw, rh), (w, h));
        for y in 0..h as usize {
            for x in 0..w as usize {
                for c in 0..4 {
                    let got = back[(y * w as usize + x) * 4 + c];
                    assert_eq!(
                        got.to_bits(),
                        value(x, y, c).to_bits(),
                        "({x}, {y}) channel {c}"
                    );
                }
            }
        }
    }

    #[test]
    fn an_empty_map_compresses_to_a_sliver_of_its_floats() {
        let (w, h) = (512u32, 512u32);
        let blank = [0.0, 0.0, 0.0, 1.0];
        let mark_line = |y: usize, out: &mut [f32]| {
            for (x, px) in out.chunks_exact_mut(4).enumerate() {
                // One texel of the decal in the middle: that block is compressed on its own.
                let mark = (x, y) == (300, 250);
                px.copy_from_slice(if mark { &[0.5, 0.25, 1.0, 1.0] } else { &blank });
            }
        };
        // Told which lines are blank, the writer makes only the marked block's lines, and the
        // file is the one it writes when it makes and checks every line.
        let made = std::sync::atomic::AtomicUsize::new(0);
        let bytes = rgba_f32(
            w,
            h,
            blank,
            |lines| !lines.contains(&250),
            |y, out| {
                made.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
                mark_line(y, out);
            },
        );
        assert_eq!(made.into_inner(), BLOCK_LINES);
        assert_eq!(bytes, rgba_f32(w, h, blank, |_| false, mark_line));
        let floats = (w * h * 16) as usize;
        assert!(
            bytes.len() * 100 < floats,
            "{} bytes for {floats}",
            bytes.len()
        );
        let (_, _, back) = read(&bytes);
        let marked = (250 * 512 + 300) * 4;
        assert_eq!(back[marked..marked + 4], [0.5, 0.25, 1.0, 1.0]);
        let others = back
            .chunks_exact(4)
            .enumerate()
            .filter(|&(k, _)| k != 250 * 512 + 300);
        assert!(others.into_iter().all(|(_, p)| p == blank));
    }
}
