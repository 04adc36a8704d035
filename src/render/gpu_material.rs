//! A material on the GPU: base colour, normal, occlusion/roughness/metallic and emissive
//! textures, one sampler and its factors, in one bind group.

use std::num::NonZeroU64;

use eframe::wgpu;
use wgpu::util::DeviceExt as _;

use super::texture_upload::{Encoding, upload, write_mips};
use crate::bake::MaterialShading;
use crate::engine::scene::Texture;

/// The material uniform: base colour factor; emissive scale, relief flag.
#[repr(C)]
#[derive(Clone, Copy, bytemuck::Pod, bytemuck::Zeroable)]
struct MaterialUniform {
    factor: [f32; 4],
    params: [f32; 4],
}

/// The bind group layout every material uses (group 1).
pub fn layout(device: &wgpu::Device) -> wgpu::BindGroupLayout {
    let texture = |binding| wgpu::BindGroupLayoutEntry {
        binding,
        visibility: wgpu::ShaderStages::FRAGMENT,
        ty: wgpu::BindingType::Texture {
            multisampled: false,
            sample_type: wgpu::TextureSampleType::Float { filterable: true },
            view_dimension: wgpu::TextureViewDimension::D2,
        },
        count: None,
    };
    device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
        label: Some("material"),
        entries: &[
            texture(0),
            wgpu::BindGroupLayoutEntry {
                binding: 1,
                visibility: wgpu::ShaderStages::FRAGMENT,
                ty: wgpu::BindingType::Sampler(wgpu::SamplerBindingType::Filtering),
                count: None,
            },
            wgpu::BindGroupLayoutEntry {
                binding: 2,
                visibility: wgpu::ShaderStages::VERTEX | wgpu::ShaderStages::FRAGMENT,
                ty: wgpu::BindingType::Buffer {
                    ty: wgpu::BufferBindingType::Uniform,
                    has_dynamic_offset: false,
                    min_binding_size: NonZeroU64::new(std::mem::size_of::<MaterialUniform>() as u64),
                },
                count: None,
            },
            texture(3),
            texture(4),
            texture(5),
        ],
    })
}

/// One material's GPU resources.
pub struct GpuMaterial {
    base: wgpu::Texture,
    normal: wgpu::Texture,
    orm: wgpu::Texture,
    emissive: wgpu::Texture,
    uniform: wgpu::Buffer,
    /// Group 1 of the mesh pipeline.
    pub bind_group: wgpu::BindGroup,
}

/// What a material is made of.
pub struct MaterialInput<'a> {
    /// Base colour.
    pub base: &'a Texture,
    /// The other channels.
    pub shading: &'a MaterialShading,
    /// Base colour factor.
    pub factor: [f32; 4],
}

impl GpuMaterial {
    /// Uploads a material.
    pub fn new(
        device: &wgpu::Device,
        queue: &wgpu::Queue,
        layout: &wgpu::BindGroupLayout,
        sampler: &wgpu::Sampler,
        input: &MaterialInput<'_>,
    ) -> Self {
        let s = input.shading;
        let uniform = MaterialUniform {
            factor: input.factor,
            params: [
                s.emissive_scale,
                f32::from(u8::from(s.has_relief)),
                0.0,
                0.0,
            ],
        };
        let uniform = device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
            label: Some("material"),
            contents: bytemuck::bytes_of(&uniform),
            usage: wgpu::BufferUsages::UNIFORM,
        });
        let base = upload(device, queue, input.base, Encoding::Srgb);
        let normal = upload(device, queue, &s.normal, Encoding::Linear);
        let orm = upload(device, queue, &s.orm, Encoding::Linear);
        let emissive = upload(device, queue, &s.emissive, Encoding::Srgb);
        let bind_group = bind(
            device,
            layout,
            sampler,
            [&base, &normal, &orm, &emissive],
            &uniform,
        );
        Self {
            base,
            normal,
            orm,
            emissive,
            uniform,
            bind_group,
        }
    }

    /// Writes a new base colour of the same size in place; `false` when the size differs.
    pub fn write_base(&self, queue: &wgpu::Queue, t: &Texture) -> bool {
        let same = self.base.width() == t.width && self.base.height() == t.height;
        if same {
            write_mips(queue, &self.base, t, Encoding::Srgb);
        }
        same
    }

    /// The material with a new base colour of another size, the other channels kept.
    pub fn with_base(
        &self,
        device: &wgpu::Device,
        queue: &wgpu::Queue,
        layout: &wgpu::BindGroupLayout,
        sampler: &wgpu::Sampler,
        t: &Texture,
    ) -> Self {
        let base = upload(device, queue, t, Encoding::Srgb);
        let textures = [&base, &self.normal, &self.orm, &self.emissive];
        let bind_group = bind(device, layout, sampler, textures, &self.uniform);
        Self {
            base,
            normal: self.normal.clone(),
            orm: self.orm.clone(),
            emissive: self.emissive.clone(),
            uniform: self.uniform.clone(),
            bind_group,
        }
    }

    /// The base colour texture (its size decides in-place updates).
    pub fn base(&self) -> &wgpu::Texture {
        &self.base
    }
}

fn bind(
    device: &wgpu::Device,
    layout: &wgpu::BindGroupLayout,
    sampler: &wgpu::Sampler,
    textures: [&wgpu::Texture; 4],
    uniform: &wgpu::Buffer,
) -> wgpu::BindGroup {
    let views = textures.map(|t| t.create_view(&wgpu::TextureViewDescriptor::default()));
    let view = |k: usize| wgpu::BindingResource::TextureView(&views[k]);
    device.create_bind_group(&wgpu::BindGroupDescriptor {
        label: Some("material"),
        layout,
        entries: &[
            wgpu::BindGroupEntry {
                binding: 0,
                resource: view(0),
            },
            wgpu::BindGroupEntry {
                binding: 1,
                resource: wgpu::BindingResource::Sampler(sampler),
            },
            wgpu::BindGroupEntry {
                binding: 2,
                resource: uniform.as_entire_binding(),
            },
            wgpu::BindGroupEntry {
                binding: 3,
                resource: view(1),
            },
            wgpu::BindGroupEntry {
                binding: 4,
                resource: view(2),
            },
            wgpu::BindGroupEntry {
                binding: 5,
                resource: view(3),
            },
        ],
    })
}
