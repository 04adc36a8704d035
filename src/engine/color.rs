//! sRGB transfer functions. Compositing happens in linear light; files hold sRGB.

use std::sync::OnceLock;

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

/// Linear RGBA to a 16-bit sRGB texel.
#[inline]
pub fn encode_srgb16(c: [f32; 4]) -> [u16; 4] {
    let q = |v: f32| (v.clamp(0.0, 1.0) * 65535.0 + 0.5) as u16;
    [
        q(linear_to_srgb(c[0])),
        q(linear_to_srgb(c[1])),
        q(linear_to_srgb(c[2])),
        q(c[3]),
    ]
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
    fn round_trips_every_8bit_value() {
        for v in 0..=255u16 {
            let t = [v * 257, v * 257, v * 257, v * 257];
            let back = encode_srgb16(decode_srgb16(t));
            for c in back {
                assert_eq!((f32::from(c) / 257.0).round() as u16, v);
            }
        }
    }
}
