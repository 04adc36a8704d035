//! The isometry error made visible: texels coloured by their error in decal pixels on a fixed
//! scale (the editor's heat map over parameter space and over the model, with its legend).

use crate::engine::color::encode_srgb16;
use crate::engine::pipeline::MaterialBake;
use crate::engine::scene::Texture;

/// Stops of the colour scale, linear light, from no error to the top of the scale.
const STOPS: [[f32; 3]; 5] = [
    [0.02, 0.05, 0.45],
    [0.0, 0.45, 0.75],
    [0.1, 0.75, 0.15],
    [0.95, 0.75, 0.0],
    [0.85, 0.02, 0.02],
];
/// Top of the heat scale every view and file uses, decal pixels (magenta above): the editor's
/// heat map, its legend and the exported `<map>.error.png`.
pub const HEAT_TOP_PX: f64 = 2.0;

/// Errors above the scale.
const OVER: [f32; 3] = [0.85, 0.0, 0.85];

/// The colour of `value` on a scale from 0 to `top` (linear RGBA, opaque; magenta above the top).
pub fn heat_color(value: f64, top: f64) -> [f32; 4] {
    if !value.is_finite() || value > top {
        return [OVER[0], OVER[1], OVER[2], 1.0];
    }
    let t = (value / top.max(1e-300)).clamp(0.0, 1.0) as f32 * (STOPS.len() - 1) as f32;
    let i = (t as usize).min(STOPS.len() - 2);
    let f = t - i as f32;
    let c: [f32; 3] = std::array::from_fn(|k| STOPS[i][k] + (STOPS[i + 1][k] - STOPS[i][k]) * f);
    [c[0], c[1], c[2], 1.0]
}

/// The footprint's covered texels coloured by their error in decal pixels (`decal_px`: the
/// decal image's width) on a scale from 0 to `top_px`; every other texel transparent.
pub fn heat_texture(m: &MaterialBake, decal_px: f64, top_px: f64) -> Texture {
    let fp = &m.footprint;
    let mut texels = vec![[0u16; 4]; fp.width as usize * fp.height as usize];
    for (k, s) in fp.samples.iter().enumerate() {
        let Some(rs) = m.map[k].filter(|_| m.covered[k]) else {
            continue;
        };
        let error_px = (rs - s.exact).length() * decal_px;
        texels[s.texel as usize] = encode_srgb16(heat_color(error_px, top_px));
    }
    Texture {
        width: fp.width,
        height: fp.height,
        texels,
        sixteen_bit: false,
    }
}

/// `heat` over `base` (same size): heat texels where they are opaque, elsewhere the base dimmed
/// to a third so the colours stand out (the heat map shown on the model).
pub fn heat_over(base: &Texture, heat: &Texture) -> Texture {
    base.combined(heat, |b, h| {
        if h[3] > 0 {
            h
        } else {
            [b[0] / 3, b[1] / 3, b[2] / 3, b[3]]
        }
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn scale_runs_from_blue_to_red_and_marks_what_is_over() {
        let low = heat_color(0.0, 2.0);
        let high = heat_color(2.0, 2.0);
        assert!(low[2] > low[0] && low[2] > low[1], "{low:?}");
        assert!(high[0] > 0.8 && high[1] < 0.1 && high[2] < 0.1, "{high:?}");
        assert_eq!(heat_color(2.5, 2.0)[..3], OVER);
        assert_eq!(heat_color(f64::NAN, 2.0)[..3], OVER);
        // Continuous: neighbouring values give neighbouring colours.
        let (a, b) = (heat_color(0.999, 2.0), heat_color(1.001, 2.0));
        assert!((0..3).all(|k| (a[k] - b[k]).abs() < 0.01));
    }
}
