//! sRGB transfer functions. Compositing happens in linear light; files hold sRGB.

use std::sync::OnceLock;

use rayon::prelude::*;

/// sRGB-encoded value in [0,1] to linear light.
#[inline]
pub fn srgb_to_linear(c: f32) -> f32 {
    if c <= 0.04045 {
        c / 12.92
    } else {
        ((c + 0.055) / 1.055).powf(2.4)
    }
}

/// Linear light in [0,1] to sRGB encoding.
#[inline]
pub fn linear_to_srgb(c: f32) -> f32 {
    let c = c.clamp(0.0, 1.0);
    if c <= 0.003_130_8 {
        c * 12.92
    } else {
        1.055 * c.powf(1.0 / 2.4) - 0.055
    }
}

fn decode_table() -> &'static [f32] {
    static TABLE: OnceLock<Vec<f32>> = OnceLock::new();
    TABLE.get_or_init(|| {
        (0..=u16::MAX)
            .map(|v| srgb_to_linear(f32::from(v) / 65535.0))
            .collect()
    })
}

/// A 16-bit sRGB texel to linear RGBA (alpha is linear already).
#[inline]
pub fn decode_srgb16(t: [u16; 4]) -> [f32; 4] {
    let table = decode_table();
    [
        table[t[0] as usize],
        table[t[1] as usize],
        table[t[2] as usize],
        f32::from(t[3]) / 65535.0,
    ]
}

/// Linear light in [0,1] to an 8-bit sRGB value through a 4096-entry table (display uploads,
/// where the table's quantisation is far below one 8-bit step).
#[inline]
pub fn encode_srgb8_fast(c: f32) -> u8 {
    static TABLE: OnceLock<Vec<u8>> = OnceLock::new();
    let table = TABLE.get_or_init(|| {
        (0..4096)
            .map(|i| (linear_to_srgb(i as f32 / 4095.0) * 255.0 + 0.5) as u8)
            .collect()
    });
    table[(c.clamp(0.0, 1.0) * 4095.0 + 0.5) as usize]
}

/// A 16-bit code as the nearest 8-bit one (v · 255 / 65535, rounded): the exported PNGs, the
/// viewport's textures and the parameter-space view all show the same byte for a texel.
#[inline]
pub fn to_u8(v: u16) -> u8 {
    ((u32::from(v) + 128) / 257) as u8
}

/// A value in [0, 1] to 16 bits.
#[inline]
fn quantise16(v: f32) -> u16 {
    (v.clamp(0.0, 1.0) * 65535.0 + 0.5) as u16
}

/// Linear RGBA to a 16-bit sRGB texel.
#[inline]
pub fn encode_srgb16(c: [f32; 4]) -> [u16; 4] {
    [
        encode_channel16(c[0]),
        encode_channel16(c[1]),
        encode_channel16(c[2]),
        quantise16(c[3]),
    ]
}

/// The encoding's table covers [2⁻⁹, 1): below it the curve is linear (cheap), above it clamped.
const TABLE_FROM: f32 = 1.0 / 512.0;
/// Consecutive f32 values per bucket, as a shift of the bits.
const BUCKET_SHIFT: u32 = 10;

/// A run of 2¹⁰ consecutive f32 values: the code at its first, and the first values at which
/// the code steps up once and twice (∞ where it does not); `direct` where it steps more often.
#[derive(Clone, Copy)]
struct Bucket {
    code: u16,
    direct: bool,
    steps: [f32; 2],
}

/// The exact 16-bit encoding of one linear channel.
fn encode_exact(c: f32) -> u16 {
    quantise16(linear_to_srgb(c))
}

fn encode_table() -> &'static [Bucket] {
    static TABLE: OnceLock<Vec<Bucket>> = OnceLock::new();
    TABLE.get_or_init(|| {
        let (from, to) = (TABLE_FROM.to_bits(), 1.0f32.to_bits());
        let at = |bits: u32| encode_exact(f32::from_bits(bits));
        ((from >> BUCKET_SHIFT)..(to >> BUCKET_SHIFT))
            .into_par_iter()
            .map(|b| {
                let (first, last) = (b << BUCKET_SHIFT, ((b + 1) << BUCKET_SHIFT) - 1);
                let code = at(first);
                let mut steps = [f32::INFINITY; 2];
                let direct = at(last) - code > 2;
                if !direct {
                    for (n, step) in (1..=at(last) - code).zip(&mut steps) {
                        // The first value whose code reaches code + n (the curve rises).
                        let (mut lo, mut hi) = (first, last);
                        while lo < hi {
                            let mid = lo + (hi - lo) / 2;
                            if at(mid) >= code + n {
                                hi = mid;
                            } else {
                                lo = mid + 1;
                            }
                        }
                        *step = f32::from_bits(lo);
                    }
                }
                Bucket {
                    code,
                    direct,
                    steps,
                }
            })
            .collect()
    })
}

/// Linear light to a 16-bit sRGB code, equal to [`encode_exact`] for every f32 (the unit test
/// checks each one of [2⁻⁹, 1)) but by a table lookup and two comparisons where the curve
/// needs a `powf`: three per texel were a fifth of compositing a decal.
#[inline]
fn encode_channel16(c: f32) -> u16 {
    // NaN, the linear part and values past 1 are cheap already.
    if !(TABLE_FROM..1.0).contains(&c) {
        return encode_exact(c);
    }
    let b = encode_table()[((c.to_bits() - TABLE_FROM.to_bits()) >> BUCKET_SHIFT) as usize];
    if b.direct {
        return encode_exact(c);
    }
    b.code + u16::from(c >= b.steps[0]) + u16::from(c >= b.steps[1])
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn fast_8bit_encoding_is_within_one_step() {
        for i in 0..=1000 {
            let v = i as f32 / 1000.0;
            let exact = linear_to_srgb(v) * 255.0;
            assert!(
                (f32::from(encode_srgb8_fast(v)) - exact).abs() <= 1.0,
                "{v}"
            );
        }
    }

    #[test]
    fn table_encoding_equals_the_curve_for_every_f32() {
        let (from, to) = (TABLE_FROM.to_bits(), 1.0f32.to_bits());
        let direct = encode_table().iter().filter(|b| b.direct).count();
        // The steepest part of the curve (just above its linear part) steps too often.
        assert!(
            direct < encode_table().len() / 32,
            "{direct} buckets direct"
        );
        let wrong = (from - 4096..to + 4096)
            .into_par_iter()
            .filter(|&bits| {
                let c = f32::from_bits(bits);
                encode_channel16(c) != encode_exact(c)
            })
            .count();
        assert_eq!(wrong, 0);
        for c in [
            f32::NAN,
            -1.0,
            -0.0,
            0.0,
            1e-6,
            0.003,
            1.0,
            1.5,
            f32::INFINITY,
        ] {
            assert_eq!(encode_channel16(c), encode_exact(c), "{c}");
        }
    }

    #[test]
    fn round_trips_every_8bit_value() {
        for v in 0..=255u16 {
            let t = [v * 257, v * 257, v * 257, v * 257];
            let back = encode_srgb16(decode_srgb16(t));
            for c in back {
                assert_eq!((f32::from(c) / 257.0).round() as u16, v);
            }
        }
    }

    #[test]
    fn a_16_bit_code_becomes_the_nearest_8_bit_one() {
        for v in 0..=u16::MAX {
            let exact = f64::from(v) * 255.0 / 65535.0;
            assert_eq!(super::to_u8(v), exact.round() as u8, "{v}");
        }
    }
}
