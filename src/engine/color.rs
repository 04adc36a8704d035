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
