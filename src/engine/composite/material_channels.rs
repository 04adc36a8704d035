//! A material's normal, occlusion/roughness/metallic and emissive textures as the decals
//! composite into them: at the base colour texture's size (the warp map's), factors and the
//! normal scale folded into the texels, flat textures where the material has none.

use glam::{DMat3, DVec2, DVec3};
use rayon::prelude::*;

use super::decal_layers::{Channel, LayerTextures, decode_unit, encode_unit};
use crate::engine::color::{decode_srgb16, encode_srgb16};
use crate::engine::scene::{Material, Texture};

/// glTF's flat normal (128, 128, 255) at 16 bits.
pub const FLAT_NORMAL: [u16; 4] = [128 * 257, 128 * 257, u16::MAX, u16::MAX];

/// The material's textures of `channels` (besides the base colour, which the bake makes) at
/// `w`×`h`, before any decal; emission divided by `emissive_scale`.
pub fn base_channel_textures(
    material: &Material,
    w: u32,
    h: u32,
    channels: &[Channel],
    emissive_scale: f32,
) -> LayerTextures {
    let maps = &material.maps;
    let wants = |c: Channel| channels.contains(&c);
    let normal = wants(Channel::Normal).then(|| match &maps.normal {
        Some((t, scale)) => {
            let mut t = resized_through(t, w, h, maps.slot_uv.normal);
            fold_normal_scale(&mut t, *scale);
            t
        }
        None => filled(w, h, FLAT_NORMAL),
    });
    let orm = [Channel::Occlusion, Channel::Roughness, Channel::Metallic]
        .into_iter()
        .any(wants)
        .then(|| orm_texture(material, w, h));
    let emissive = wants(Channel::Emissive).then(|| {
        let factor = maps.emissive_factor;
        let scaled = move |c: [f32; 4]| -> [u16; 4] {
            encode_srgb16(std::array::from_fn(|k| {
                if k < 3 {
                    c[k] * factor[k] / emissive_scale
                } else {
                    1.0
                }
            }))
        };
        match &maps.emissive {
            Some(t) => {
                let mut t = resized_through(t, w, h, maps.slot_uv.emissive);
                let identity = factor == [1.0; 3] && emissive_scale == 1.0;
                if !identity {
                    t.texels
                        .par_iter_mut()
                        .for_each(|texel| *texel = scaled(decode_srgb16(*texel)));
                }
                t
            }
            None => filled(w, h, scaled([1.0; 4])),
        }
    });
    LayerTextures {
        colour: None,
        normal,
        orm,
        emissive,
        emissive_scale,
    }
}

/// Occlusion (R, its strength folded: 1 + strength·(o − 1)), roughness (G) and metallic (B,
/// their factors folded).
fn orm_texture(material: &Material, w: u32, h: u32) -> Texture {
    let maps = &material.maps;
    if maps.occlusion.is_none() && maps.metallic_roughness.is_none() {
        let q = |x: f32| (x.clamp(0.0, 1.0) * 65535.0).round() as u16;
        return filled(
            w,
            h,
            [u16::MAX, q(maps.roughness), q(maps.metallic), u16::MAX],
        );
    }
    let occlusion = maps
        .occlusion
        .as_ref()
        .map(|(t, s)| (resized_through(t, w, h, maps.slot_uv.occlusion), *s));
    let mr = maps
        .metallic_roughness
        .as_ref()
        .map(|t| resized_through(t, w, h, maps.slot_uv.metallic_roughness));
    let n = w as usize * h as usize;
    let texels = (0..n)
        .map(|i| {
            let o = occlusion.as_ref().map_or(1.0, |(t, s)| {
                1.0 + s * (f32::from(t.texels[i][0]) / 65535.0 - 1.0)
            });
            let (r, m) = mr.as_ref().map_or((1.0, 1.0), |t| {
                let v = t.texels[i];
                (f32::from(v[1]) / 65535.0, f32::from(v[2]) / 65535.0)
            });
            let q = |x: f32| (x.clamp(0.0, 1.0) * 65535.0).round() as u16;
            [q(o), q(r * maps.roughness), q(m * maps.metallic), u16::MAX]
        })
        .collect();
    Texture {
        width: w,
        height: h,
        texels,
        sixteen_bit: occlusion.as_ref().is_some_and(|(t, _)| t.sixteen_bit)
            || mr.as_ref().is_some_and(|t| t.sixteen_bit),
    }
}

/// glTF's normal scale folded into the texels: t' = normalize(t.x·s, t.y·s, t.z).
fn fold_normal_scale(t: &mut Texture, scale: f32) {
    if (scale - 1.0).abs() < 1e-7 {
        return;
    }
    let s = f64::from(scale);
    for texel in &mut t.texels {
        let v = decode_unit(*texel);
        let scaled = DVec3::new(v.x * s, v.y * s, v.z)
            .try_normalize()
            .unwrap_or(DVec3::Z);
        *texel = encode_unit(scaled, texel[3]);
    }
}

fn filled(w: u32, h: u32, texel: [u16; 4]) -> Texture {
    Texture {
        width: w,
        height: h,
        texels: vec![texel; w as usize * h as usize],
        sixteen_bit: false,
    }
}

/// `t` at `w`×`h`: itself, box-reduced by a whole factor, or resampled bilinearly on its raw
/// values (a channel texture of another size than the base colour).
pub fn resized(t: &Texture, w: u32, h: u32) -> Texture {
    if (t.width, t.height) == (w, h) {
        return t.clone();
    }
    let f = t.width / w.max(1);
    if f > 1 && t.width.div_ceil(f) == w && t.height.div_ceil(f) == h {
        return t.reduced(f);
    }
    let texels = (0..h)
        .flat_map(|j| (0..w).map(move |i| (i, j)))
        .map(|(i, j)| {
            let x = (f64::from(i) + 0.5) / f64::from(w) * f64::from(t.width) - 0.5;
            let y = (f64::from(j) + 0.5) / f64::from(h) * f64::from(t.height) - 0.5;
            bilinear_raw(t, x, y)
        })
        .collect();
    Texture {
        width: w,
        height: h,
        texels,
        sixteen_bit: t.sixteen_bit,
    }
}

/// `t` as the texels of a `w`×`h` texture read it through `map` (their UVs to `t`'s, a slot's
/// `KHR_texture_transform` relative to the base colour's), bilinear on raw values, repeating;
/// [`resized`] where `map` is the identity.
pub fn resized_through(t: &Texture, w: u32, h: u32, map: DMat3) -> Texture {
    if map == DMat3::IDENTITY {
        return resized(t, w, h);
    }
    let mut texels = Vec::new();
    (0..w as usize * h as usize)
        .into_par_iter()
        .map(|k| {
            let (i, j) = (k as u32 % w, k as u32 / w);
            let uv = DVec2::new(
                (f64::from(i) + 0.5) / f64::from(w),
                (f64::from(j) + 0.5) / f64::from(h),
            );
            let at = map.transform_point2(uv) * DVec2::new(f64::from(t.width), f64::from(t.height));
            let x = (at.x - 0.5).rem_euclid(f64::from(t.width));
            let y = (at.y - 0.5).rem_euclid(f64::from(t.height));
            bilinear_raw(t, x, y)
        })
        .collect_into_vec(&mut texels);
    Texture {
        width: w,
        height: h,
        texels,
        sixteen_bit: t.sixteen_bit,
    }
}

fn bilinear_raw(t: &Texture, x: f64, y: f64) -> [u16; 4] {
    let cx = x.clamp(0.0, f64::from(t.width - 1));
    let cy = y.clamp(0.0, f64::from(t.height - 1));
    let (x0, y0) = (cx.floor() as u32, cy.floor() as u32);
    let (x1, y1) = ((x0 + 1).min(t.width - 1), (y0 + 1).min(t.height - 1));
    let (fx, fy) = (cx - f64::from(x0), cy - f64::from(y0));
    let at = |i: u32, j: u32| t.texels[(j * t.width + i) as usize];
    let (a, b, c, d) = (at(x0, y0), at(x1, y0), at(x0, y1), at(x1, y1));
    std::array::from_fn(|k| {
        let top = f64::from(a[k]) + (f64::from(b[k]) - f64::from(a[k])) * fx;
        let bottom = f64::from(c[k]) + (f64::from(d[k]) - f64::from(c[k])) * fx;
        (top + (bottom - top) * fy).round() as u16
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_bare_material_gets_flat_normals_and_its_factors() {
        let mut m = Material::plain("m", [1.0; 4], None);
        m.maps.roughness = 0.25;
        m.maps.metallic = 0.5;
        let all = Channel::ALL;
        let t = base_channel_textures(&m, 4, 2, &all, 1.0);
        assert_eq!(t.normal.expect("normal").texels[0], FLAT_NORMAL);
        let orm = t.orm.expect("orm").texels[5];
        assert_eq!(orm[0], 65535);
        assert_eq!(orm[1], (0.25f32 * 65535.0).round() as u16);
        assert_eq!(orm[2], (0.5f32 * 65535.0).round() as u16);
        // No emission: black.
        assert_eq!(t.emissive.expect("emissive").texels[0][..3], [0, 0, 0]);
    }
}
