//! Textures to the GPU with their mip chains: colour textures as sRGB (levels averaged in
//! linear light), data textures (normals, occlusion/roughness/metallic) as their raw values.

use eframe::wgpu;

use crate::engine::color::{decode_srgb16, encode_srgb8_fast};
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

/// 8-bit mip chain of a texture (box filter, in linear light for sRGB).
fn mip_chain(t: &Texture, encoding: Encoding) -> Vec<(u32, u32, Vec<u8>)> {
    let mut levels = vec![(
        t.width,
        t.height,
        t.texels
            .iter()
            .flat_map(|c| c.map(|v| (v >> 8) as u8))
            .collect(),
    )];
    let (mut w, mut h) = (t.width, t.height);
    let decode = |c: [u16; 4]| match encoding {
        Encoding::Srgb => decode_srgb16(c),
        Encoding::Linear => c.map(|v| f32::from(v) / 65535.0),
    };
    let mut values: Vec<[f32; 4]> = t.texels.iter().map(|&c| decode(c)).collect();
    while w > 1 || h > 1 {
        let (nw, nh) = ((w / 2).max(1), (h / 2).max(1));
        let mut next = Vec::with_capacity((nw * nh) as usize);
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
        values = next;
        w = nw;
        h = nh;
        let unit = |v: f32| (v.clamp(0.0, 1.0) * 255.0 + 0.5) as u8;
        let bytes = values
            .iter()
            .flat_map(|c| match encoding {
                Encoding::Srgb => [
                    encode_srgb8_fast(c[0]),
                    encode_srgb8_fast(c[1]),
                    encode_srgb8_fast(c[2]),
                    unit(c[3]),
                ],
                Encoding::Linear => c.map(unit),
            })
            .collect();
        levels.push((w, h, bytes));
    }
    levels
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
