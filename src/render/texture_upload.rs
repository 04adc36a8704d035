//! Textures to the GPU with their mip chains: colour textures as sRGB (levels averaged in
//! linear light), data textures (normals, occlusion/roughness/metallic) as their raw values.

use eframe::wgpu;
use rayon::prelude::*;

use crate::engine::color::{decode_srgb16, encode_srgb8_fast, to_u8};
use crate::engine::scene::Texture;

/// How a texture's texels are read.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Encoding {
    /// sRGB colour (base colour, emission).
    Srgb,
    /// Raw values (normal, ORM).
    Linear,
}

impl Encoding {
    /// The GPU format.
    pub fn format(self) -> wgpu::TextureFormat {
        match self {
            Encoding::Srgb => wgpu::TextureFormat::Rgba8UnormSrgb,
            Encoding::Linear => wgpu::TextureFormat::Rgba8Unorm,
        }
    }
}

fn mip_count(w: u32, h: u32) -> u32 {
    32 - w.max(h).max(1).leading_zeros()
}

/// Texels per parallel task in the mip chain's passes.
const CHUNK: usize = 1 << 14;

/// 8-bit mip chain of a texture (box filter, in linear light for sRGB), each level made by rows
/// on every core, level 1 straight from the 16-bit texels (a 1024² texture's chain on one core
/// with its texels all decoded first was a third of the editor's upload after a bake).
fn mip_chain(t: &Texture, encoding: Encoding) -> Vec<(u32, u32, Vec<u8>)> {
    let mut level0 = vec![0u8; t.texels.len() * 4];
    level0
        .par_chunks_mut(4 * CHUNK)
        .zip(t.texels.par_chunks(CHUNK))
        .for_each(|(bytes, texels)| {
            for (b, c) in bytes.chunks_exact_mut(4).zip(texels) {
                b.copy_from_slice(&c.map(to_u8));
            }
        });
    let mut levels = vec![(t.width, t.height, level0)];
    let decode = |c: [u16; 4]| match encoding {
        Encoding::Srgb => decode_srgb16(c),
        Encoding::Linear => c.map(|v| f32::from(v) / 65535.0),
    };
    let (mut w, mut h) = (t.width, t.height);
    let mut values: Vec<[f32; 4]> = Vec::new();
    while w > 1 || h > 1 {
        values = if levels.len() == 1 {
            halved(w, h, |i| decode(t.texels[i]))
        } else {
            halved(w, h, |i| values[i])
        };
        (w, h) = ((w / 2).max(1), (h / 2).max(1));
        levels.push((w, h, bytes_of(&values, encoding)));
    }
    levels
}

/// The `w × h` level whose texel `i` is `at(i)` halved (2×2 boxes, clamped at the edges).
fn halved(w: u32, h: u32, at: impl Fn(usize) -> [f32; 4] + Sync) -> Vec<[f32; 4]> {
    let (nw, nh) = ((w / 2).max(1), (h / 2).max(1));
    let mut next = vec![[0.0f32; 4]; (nw * nh) as usize];
    next.par_chunks_mut(nw as usize)
        .enumerate()
        .for_each(|(j, row)| {
            let j = j as u32;
            for (i, out) in (0..nw).zip(row) {
                let mut acc = [0.0f32; 4];
                for (di, dj) in [(0, 0), (1, 0), (0, 1), (1, 1)] {
                    let (x, y) = ((2 * i + di).min(w - 1), (2 * j + dj).min(h - 1));
                    let c = at((y * w + x) as usize);
                    for k in 0..4 {
                        acc[k] += 0.25 * c[k];
                    }
                }
                *out = acc;
            }
        });
    next
}

/// A level's values as 8-bit texels.
fn bytes_of(values: &[[f32; 4]], encoding: Encoding) -> Vec<u8> {
    let unit = |v: f32| (v.clamp(0.0, 1.0) * 255.0 + 0.5) as u8;
    let mut bytes = vec![0u8; values.len() * 4];
    bytes
        .par_chunks_mut(4 * CHUNK)
        .zip(values.par_chunks(CHUNK))
        .for_each(|(bytes, values)| {
            for (b, c) in bytes.chunks_exact_mut(4).zip(values) {
                b.copy_from_slice(&match encoding {
                    Encoding::Srgb => [
                        encode_srgb8_fast(c[0]),
                        encode_srgb8_fast(c[1]),
                        encode_srgb8_fast(c[2]),
                        unit(c[3]),
                    ],
                    Encoding::Linear => c.map(unit),
                });
            }
        });
    bytes
}

/// A GPU texture holding `t` and its mips.
pub fn upload(
    device: &wgpu::Device,
    queue: &wgpu::Queue,
    t: &Texture,
    encoding: Encoding,
) -> wgpu::Texture {
    let texture = device.create_texture(&wgpu::TextureDescriptor {
        label: Some("material texture"),
        size: wgpu::Extent3d {
            width: t.width,
            height: t.height,
            depth_or_array_layers: 1,
        },
        mip_level_count: mip_count(t.width, t.height),
        sample_count: 1,
        dimension: wgpu::TextureDimension::D2,
        format: encoding.format(),
        usage: wgpu::TextureUsages::TEXTURE_BINDING | wgpu::TextureUsages::COPY_DST,
        view_formats: &[],
    });
    write_mips(queue, &texture, t, encoding);
    texture
}

/// Writes `t` and its mips into `texture` (of its size and mip count).
pub fn write_mips(queue: &wgpu::Queue, texture: &wgpu::Texture, t: &Texture, encoding: Encoding) {
    for (level, (w, h, bytes)) in mip_chain(t, encoding).into_iter().enumerate() {
        queue.write_texture(
            wgpu::TexelCopyTextureInfo {
                texture,
                mip_level: level as u32,
                origin: wgpu::Origin3d::ZERO,
                aspect: wgpu::TextureAspect::All,
            },
            &bytes,
            wgpu::TexelCopyBufferLayout {
                offset: 0,
                bytes_per_row: Some(4 * w),
                rows_per_image: Some(h),
            },
            wgpu::Extent3d {
                width: w,
                height: h,
                depth_or_array_layers: 1,
            },
        );
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The chain made the plain way: every texel decoded, each level's boxes in turn.
    fn reference_chain(t: &Texture, encoding: Encoding) -> Vec<(u32, u32, Vec<u8>)> {
        let decode = |c: [u16; 4]| match encoding {
            Encoding::Srgb => decode_srgb16(c),
            Encoding::Linear => c.map(|v| f32::from(v) / 65535.0),
        };
        let bytes0 = t.texels.iter().flat_map(|c| c.map(to_u8));
        let mut levels = vec![(t.width, t.height, bytes0.collect())];
        let (mut w, mut h) = (t.width, t.height);
        let mut values: Vec<[f32; 4]> = t.texels.iter().map(|&c| decode(c)).collect();
        while w > 1 || h > 1 {
            let (nw, nh) = ((w / 2).max(1), (h / 2).max(1));
            let mut next = Vec::new();
            for j in 0..nh {
                for i in 0..nw {
                    let mut acc = [0.0f32; 4];
                    for (di, dj) in [(0, 0), (1, 0), (0, 1), (1, 1)] {
                        let (x, y) = ((2 * i + di).min(w - 1), (2 * j + dj).min(h - 1));
                        let c = values[(y * w + x) as usize];
                        for k in 0..4 {
                            acc[k] += 0.25 * c[k];
                        }
                    }
                    next.push(acc);
                }
            }
            (values, w, h) = (next, nw, nh);
            let unit = |v: f32| (v.clamp(0.0, 1.0) * 255.0 + 0.5) as u8;
            let bytes = values.iter().flat_map(|c| match encoding {
                Encoding::Srgb => [0, 1, 2]
                    .map(|k| encode_srgb8_fast(c[k]))
                    .into_iter()
                    .chain([unit(c[3])])
                    .collect::<Vec<u8>>(),
                Encoding::Linear => c.map(unit).to_vec(),
            });
            levels.push((w, h, bytes.collect()));
        }
        levels
    }

    #[test]
    fn the_chain_made_by_rows_on_every_core_equals_the_plain_one() {
        // Odd sides (edge boxes clamp), one long row, and a texture of several parallel chunks.
        for (w, h) in [(37, 23), (300, 1), (1, 5), (257, 130)] {
            let mut state = 0x2545_f491_u32 ^ (w * 131 + h);
            let mut next = || {
                state ^= state << 13;
                state ^= state >> 17;
                state ^= state << 5;
                (state >> 8) as u16
            };
            let texels = (0..w * h)
                .map(|_| [next(), next(), next(), next()])
                .collect();
            let t = Texture {
                width: w,
                height: h,
                texels,
                sixteen_bit: false,
            };
            for encoding in [Encoding::Srgb, Encoding::Linear] {
                let (got, want) = (mip_chain(&t, encoding), reference_chain(&t, encoding));
                assert_eq!(got.len(), want.len(), "{w}×{h}");
                assert!(got == want, "{w}×{h} {encoding:?}");
            }
        }
    }
}
