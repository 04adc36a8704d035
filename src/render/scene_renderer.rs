//! The renderer: the model with its (pre-warped) textures mapped the ordinary way, simply lit,
//! and overlay lines, drawn into an offscreen colour and depth target of its own. The editor's
//! viewport composites that target into egui; `isodecal render` reads it back.

use std::num::NonZeroU64;

use eframe::wgpu;
use glam::{DVec3, Mat4, Vec3};
use wgpu::util::DeviceExt as _;

use super::gpu_material::{GpuMaterial, MaterialInput};
use crate::bake::MaterialShading;
use crate::engine::scene::{Scene, Texture};

/// Colour format of the offscreen target (sRGB: shading happens in linear light).
pub const COLOR_FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::Rgba8UnormSrgb;
const DEPTH_FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::Depth32Float;

#[repr(C)]
#[derive(Clone, Copy, bytemuck::Pod, bytemuck::Zeroable)]
struct Globals {
    clip_from_world: [[f32; 4]; 4],
    light_dir: [f32; 4],
    params: [f32; 4],
    /// The camera: its position (w = 1), or for an orthographic view the direction toward
    /// it (w = 0).
    eye: [f32; 4],
}

#[repr(C)]
#[derive(Clone, Copy, bytemuck::Pod, bytemuck::Zeroable)]
struct MeshVertex {
    position: [f32; 3],
    normal: [f32; 3],
    uv: [f32; 2],
}

/// A vertex of an overlay line.
#[repr(C)]
#[derive(Clone, Copy, Debug, bytemuck::Pod, bytemuck::Zeroable)]
pub struct LineVertex {
    /// World position relative to the renderer's origin.
    pub position: [f32; 3],
    /// Linear RGBA.
    pub color: [f32; 4],
}

struct GpuMesh {
    vertices: wgpu::Buffer,
    /// Per vertex xyz and the bitangent's sign (zero where the scene has none yet).
    tangents: wgpu::Buffer,
    indices: wgpu::Buffer,
    /// Per material: index range.
    draws: Vec<(usize, std::ops::Range<u32>)>,
}

struct Target {
    size: [u32; 2],
    color: wgpu::Texture,
    depth: wgpu::TextureView,
}

/// How to draw one image: its size, camera, light and shading.
#[derive(Clone, Copy, Debug)]
pub struct View {
    /// Size in pixels.
    pub size: [u32; 2],
    /// Clip-from-world, world taken relative to the renderer's origin.
    pub clip_from_world: Mat4,
    /// Direction the light travels.
    pub light_dir: Vec3,
    /// Texture colours without lighting.
    pub unlit: bool,
}

/// Where the camera is, from the clip matrix: its position for a perspective view (w = 1), else
/// the direction toward the viewer (w = 0).
fn eye_of(clip_from_world: Mat4) -> glam::Vec4 {
    let inv = clip_from_world.inverse();
    let e = inv * glam::Vec4::new(0.0, 0.0, 1.0, 0.0);
    if e.w.abs() > 1e-6 * e.truncate().length().max(1e-30) {
        (e.truncate() / e.w).extend(1.0)
    } else {
        let near = inv.project_point3(Vec3::new(0.0, 0.0, 0.0));
        let far = inv.project_point3(Vec3::new(0.0, 0.0, 1.0));
        (near - far).normalize_or_zero().extend(0.0)
    }
}

/// Pipelines, the uploaded scene and the offscreen target.
pub struct SceneRenderer {
    mesh_pipeline: wgpu::RenderPipeline,
    line_pipeline: wgpu::RenderPipeline,
    material_layout: wgpu::BindGroupLayout,
    sampler: wgpu::Sampler,
    globals: wgpu::Buffer,
    globals_bind: wgpu::BindGroup,
    mesh: Option<GpuMesh>,
    materials: Vec<GpuMaterial>,
    /// The base colour factor of each material (kept for texture replacements).
    factors: Vec<[f32; 4]>,
    lines: Option<(wgpu::Buffer, u32)>,
    target: Option<Target>,
    /// World point all positions are taken relative to (precision with large coordinates).
    pub origin: DVec3,
}

/// Bind group layout entries 0 and 1: a filterable 2D texture and its sampler (fragment stage).
pub fn texture_and_sampler_entries() -> [wgpu::BindGroupLayoutEntry; 2] {
    [
        wgpu::BindGroupLayoutEntry {
            binding: 0,
            visibility: wgpu::ShaderStages::FRAGMENT,
            ty: wgpu::BindingType::Texture {
                multisampled: false,
                sample_type: wgpu::TextureSampleType::Float { filterable: true },
                view_dimension: wgpu::TextureViewDimension::D2,
            },
            count: None,
        },
        wgpu::BindGroupLayoutEntry {
            binding: 1,
            visibility: wgpu::ShaderStages::FRAGMENT,
            ty: wgpu::BindingType::Sampler(wgpu::SamplerBindingType::Filtering),
            count: None,
        },
    ]
}

/// Bind group entries 0 and 1 matching [`texture_and_sampler_entries`].
pub fn texture_and_sampler_bindings<'a>(
    view: &'a wgpu::TextureView,
    sampler: &'a wgpu::Sampler,
) -> [wgpu::BindGroupEntry<'a>; 2] {
    [
        wgpu::BindGroupEntry {
            binding: 0,
            resource: wgpu::BindingResource::TextureView(view),
        },
        wgpu::BindGroupEntry {
            binding: 1,
            resource: wgpu::BindingResource::Sampler(sampler),
        },
    ]
}

impl SceneRenderer {
    /// Creates the pipelines.
    pub fn new(device: &wgpu::Device) -> Self {
        let shader = device.create_shader_module(wgpu::ShaderModuleDescriptor {
            label: Some("isodecal scene"),
            source: wgpu::ShaderSource::Wgsl(include_str!("shaders/scene.wgsl").into()),
        });
        let uniform_entry = |binding, size: usize| wgpu::BindGroupLayoutEntry {
            binding,
            visibility: wgpu::ShaderStages::VERTEX | wgpu::ShaderStages::FRAGMENT,
            ty: wgpu::BindingType::Buffer {
                ty: wgpu::BufferBindingType::Uniform,
                has_dynamic_offset: false,
                min_binding_size: NonZeroU64::new(size as u64),
            },
            count: None,
        };
        let globals_layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("globals"),
            entries: &[uniform_entry(0, std::mem::size_of::<Globals>())],
        });
        let material_layout = super::gpu_material::layout(device);
        let layout = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
            label: Some("scene"),
            bind_group_layouts: &[Some(&globals_layout), Some(&material_layout)],
            immediate_size: 0,
        });
        let line_layout = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
            label: Some("lines"),
            bind_group_layouts: &[Some(&globals_layout)],
            immediate_size: 0,
        });
        let depth = |write: bool| wgpu::DepthStencilState {
            format: DEPTH_FORMAT,
            depth_write_enabled: Some(write),
            depth_compare: Some(wgpu::CompareFunction::LessEqual),
            stencil: wgpu::StencilState::default(),
            bias: wgpu::DepthBiasState::default(),
        };
        let pipeline = |label,
                        layout: &wgpu::PipelineLayout,
                        vs,
                        fs,
                        buffers: &[Option<wgpu::VertexBufferLayout>],
                        topology,
                        write| {
            device.create_render_pipeline(&wgpu::RenderPipelineDescriptor {
                label: Some(label),
                layout: Some(layout),
                vertex: wgpu::VertexState {
                    module: &shader,
                    entry_point: Some(vs),
                    buffers,
                    compilation_options: wgpu::PipelineCompilationOptions::default(),
                },
                primitive: wgpu::PrimitiveState {
                    topology,
                    cull_mode: None,
                    ..Default::default()
                },
                depth_stencil: Some(depth(write)),
                multisample: wgpu::MultisampleState::default(),
                fragment: Some(wgpu::FragmentState {
                    module: &shader,
                    entry_point: Some(fs),
                    targets: &[Some(wgpu::ColorTargetState {
                        format: COLOR_FORMAT,
                        blend: Some(wgpu::BlendState::ALPHA_BLENDING),
                        write_mask: wgpu::ColorWrites::ALL,
                    })],
                    compilation_options: wgpu::PipelineCompilationOptions::default(),
                }),
                multiview_mask: None,
                cache: None,
            })
        };
        let mesh_attrs = wgpu::vertex_attr_array![0 => Float32x3, 1 => Float32x3, 2 => Float32x2];
        let tangent_attrs = wgpu::vertex_attr_array![3 => Float32x4];
        let line_attrs = wgpu::vertex_attr_array![0 => Float32x3, 1 => Float32x4];
        let mesh_pipeline = pipeline(
            "mesh",
            &layout,
            "vs_mesh",
            "fs_mesh",
            &[
                Some(wgpu::VertexBufferLayout {
                    array_stride: std::mem::size_of::<MeshVertex>() as u64,
                    step_mode: wgpu::VertexStepMode::Vertex,
                    attributes: &mesh_attrs,
                }),
                Some(wgpu::VertexBufferLayout {
                    array_stride: 16,
                    step_mode: wgpu::VertexStepMode::Vertex,
                    attributes: &tangent_attrs,
                }),
            ],
            wgpu::PrimitiveTopology::TriangleList,
            true,
        );
        let line_pipeline = pipeline(
            "lines",
            &line_layout,
            "vs_line",
            "fs_line",
            &[Some(wgpu::VertexBufferLayout {
                array_stride: std::mem::size_of::<LineVertex>() as u64,
                step_mode: wgpu::VertexStepMode::Vertex,
                attributes: &line_attrs,
            })],
            wgpu::PrimitiveTopology::LineList,
            false,
        );
        let globals = device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("globals"),
            size: std::mem::size_of::<Globals>() as u64,
            usage: wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        });
        let globals_bind = device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("globals"),
            layout: &globals_layout,
            entries: &[wgpu::BindGroupEntry {
                binding: 0,
                resource: globals.as_entire_binding(),
            }],
        });
        let sampler = device.create_sampler(&wgpu::SamplerDescriptor {
            label: Some("base color"),
            address_mode_u: wgpu::AddressMode::Repeat,
            address_mode_v: wgpu::AddressMode::Repeat,
            mag_filter: wgpu::FilterMode::Linear,
            min_filter: wgpu::FilterMode::Linear,
            mipmap_filter: wgpu::MipmapFilterMode::Linear,
            ..Default::default()
        });
        Self {
            mesh_pipeline,
            line_pipeline,
            material_layout,
            sampler,
            globals,
            globals_bind,
            mesh: None,
            materials: Vec::new(),
            factors: Vec::new(),
            lines: None,
            target: None,
            origin: DVec3::ZERO,
        }
    }

    /// Uploads a scene's geometry (with `tangents` per vertex when a material has relief),
    /// and per material its base colour `textures[m]` and `shading[m]`.
    pub fn set_scene(
        &mut self,
        device: &wgpu::Device,
        queue: &wgpu::Queue,
        scene: &Scene,
        textures: &[Texture],
        shading: &[MaterialShading],
        tangents: Option<&[glam::DVec4]>,
    ) {
        let (lo, hi) = scene.bounds();
        self.origin = (lo + hi) * 0.5;
        let origin = self.origin;
        let vertices: Vec<MeshVertex> = (0..scene.positions.len())
            .map(|v| MeshVertex {
                position: (scene.positions[v] - origin).as_vec3().to_array(),
                normal: scene
                    .normals
                    .get(v)
                    .map_or(Vec3::Z, |n| n.as_vec3())
                    .to_array(),
                uv: scene.uvs[v].as_vec2().to_array(),
            })
            .collect();
        // Triangles grouped by material.
        let mut order: Vec<usize> = (0..scene.triangles.len()).collect();
        order.sort_by_key(|&t| scene.triangle_material[t]);
        let mut indices = Vec::with_capacity(order.len() * 3);
        let mut draws: Vec<(usize, std::ops::Range<u32>)> = Vec::new();
        for t in order {
            let m = scene.triangle_material[t] as usize;
            let start = indices.len() as u32;
            indices.extend_from_slice(&scene.triangles[t]);
            match draws.last_mut() {
                Some((lm, r)) if *lm == m => r.end = start + 3,
                _ => draws.push((m, start..start + 3)),
            }
        }
        let vertices = device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
            label: Some("mesh vertices"),
            contents: bytemuck::cast_slice(&vertices),
            usage: wgpu::BufferUsages::VERTEX,
        });
        let indices = device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
            label: Some("mesh indices"),
            contents: bytemuck::cast_slice(&indices),
            usage: wgpu::BufferUsages::INDEX,
        });
        let zero = vec![glam::DVec4::ZERO; scene.positions.len()];
        let tangents = tangent_buffer(device, tangents.unwrap_or(&zero));
        self.mesh = Some(GpuMesh {
            vertices,
            tangents,
            indices,
            draws,
        });
        // A texture made for a material without one already holds its factor.
        self.factors = scene
            .materials
            .iter()
            .map(|m| {
                if m.texture.is_some() {
                    m.base_color_factor
                } else {
                    [1.0; 4]
                }
            })
            .collect();
        self.materials = (0..scene.materials.len())
            .filter_map(|m| {
                let input = MaterialInput {
                    base: textures.get(m)?,
                    shading: shading.get(m)?,
                    factor: self.factors[m],
                };
                Some(GpuMaterial::new(
                    device,
                    queue,
                    &self.material_layout,
                    &self.sampler,
                    &input,
                ))
            })
            .collect();
    }

    /// Replaces the vertex tangents (a bake brought relief to a scene uploaded without them).
    pub fn set_tangents(&mut self, device: &wgpu::Device, tangents: &[glam::DVec4]) {
        if let Some(mesh) = &mut self.mesh {
            mesh.tangents = tangent_buffer(device, tangents);
        }
    }

    /// Replaces a material's base colour: in place when the size is unchanged, else by a new
    /// GPU texture (a reduced-detail preview and back).
    pub fn update_texture(
        &mut self,
        device: &wgpu::Device,
        queue: &wgpu::Queue,
        material: usize,
        t: &Texture,
    ) {
        let Some(m) = self.materials.get(material) else {
            return;
        };
        if !m.write_base(queue, t) {
            let new = m.with_base(device, queue, &self.material_layout, &self.sampler, t);
            self.materials[material] = new;
        }
    }

    /// Replaces a material's base colour and its other channels.
    pub fn update_material(
        &mut self,
        device: &wgpu::Device,
        queue: &wgpu::Queue,
        material: usize,
        base: &Texture,
        shading: &MaterialShading,
    ) {
        let Some(&factor) = self.factors.get(material) else {
            return;
        };
        let input = MaterialInput {
            base,
            shading,
            factor,
        };
        self.materials[material] =
            GpuMaterial::new(device, queue, &self.material_layout, &self.sampler, &input);
    }

    /// Replaces the overlay lines (pairs of vertices).
    pub fn set_lines(&mut self, device: &wgpu::Device, lines: &[LineVertex]) {
        self.lines = (!lines.is_empty()).then(|| {
            let buf = device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
                label: Some("lines"),
                contents: bytemuck::cast_slice(lines),
                usage: wgpu::BufferUsages::VERTEX,
            });
            (buf, lines.len() as u32)
        });
    }

    /// The offscreen colour texture of the last render.
    pub fn color_texture(&self) -> Option<&wgpu::Texture> {
        self.target.as_ref().map(|t| &t.color)
    }

    fn ensure_target(&mut self, device: &wgpu::Device, size: [u32; 2]) {
        if self.target.as_ref().is_some_and(|t| t.size == size) {
            return;
        }
        let extent = wgpu::Extent3d {
            width: size[0].max(1),
            height: size[1].max(1),
            depth_or_array_layers: 1,
        };
        let color = device.create_texture(&wgpu::TextureDescriptor {
            label: Some("viewport colour"),
            size: extent,
            mip_level_count: 1,
            sample_count: 1,
            dimension: wgpu::TextureDimension::D2,
            format: COLOR_FORMAT,
            usage: wgpu::TextureUsages::RENDER_ATTACHMENT
                | wgpu::TextureUsages::COPY_SRC
                | wgpu::TextureUsages::TEXTURE_BINDING,
            view_formats: &[wgpu::TextureFormat::Rgba8Unorm],
        });
        let depth = device
            .create_texture(&wgpu::TextureDescriptor {
                label: Some("viewport depth"),
                size: extent,
                mip_level_count: 1,
                sample_count: 1,
                dimension: wgpu::TextureDimension::D2,
                format: DEPTH_FORMAT,
                usage: wgpu::TextureUsages::RENDER_ATTACHMENT,
                view_formats: &[],
            })
            .create_view(&wgpu::TextureViewDescriptor::default());
        self.target = Some(Target { size, color, depth });
    }

    /// Renders into the offscreen target of `size` pixels.
    pub fn render(
        &mut self,
        device: &wgpu::Device,
        queue: &wgpu::Queue,
        encoder: &mut wgpu::CommandEncoder,
        view: &View,
    ) {
        let View {
            size,
            clip_from_world,
            light_dir,
            unlit,
        } = *view;
        self.ensure_target(device, size);
        let globals = Globals {
            clip_from_world: clip_from_world.to_cols_array_2d(),
            light_dir: light_dir.normalize_or_zero().extend(0.0).to_array(),
            params: [if unlit { 1.0 } else { 0.0 }, 0.0, 0.0, 0.0],
            eye: eye_of(clip_from_world).to_array(),
        };
        queue.write_buffer(&self.globals, 0, bytemuck::bytes_of(&globals));
        let Some(target) = &self.target else { return };
        let view = target
            .color
            .create_view(&wgpu::TextureViewDescriptor::default());
        let mut pass = encoder.begin_render_pass(&wgpu::RenderPassDescriptor {
            label: Some("scene"),
            color_attachments: &[Some(wgpu::RenderPassColorAttachment {
                view: &view,
                resolve_target: None,
                ops: wgpu::Operations {
                    load: wgpu::LoadOp::Clear(wgpu::Color {
                        r: 0.05,
                        g: 0.055,
                        b: 0.065,
                        a: 1.0,
                    }),
                    store: wgpu::StoreOp::Store,
                },
                depth_slice: None,
            })],
            depth_stencil_attachment: Some(wgpu::RenderPassDepthStencilAttachment {
                view: &target.depth,
                depth_ops: Some(wgpu::Operations {
                    load: wgpu::LoadOp::Clear(1.0),
                    store: wgpu::StoreOp::Store,
                }),
                stencil_ops: None,
            }),
            ..Default::default()
        });
        pass.set_bind_group(0, &self.globals_bind, &[]);
        if let Some(mesh) = &self.mesh {
            pass.set_pipeline(&self.mesh_pipeline);
            pass.set_vertex_buffer(0, mesh.vertices.slice(..));
            pass.set_vertex_buffer(1, mesh.tangents.slice(..));
            pass.set_index_buffer(mesh.indices.slice(..), wgpu::IndexFormat::Uint32);
            for (m, range) in &mesh.draws {
                if let Some(mat) = self.materials.get(*m) {
                    pass.set_bind_group(1, &mat.bind_group, &[]);
                    pass.draw_indexed(range.clone(), 0, 0..1);
                }
            }
        }
        if let Some((buf, count)) = &self.lines {
            pass.set_pipeline(&self.line_pipeline);
            pass.set_vertex_buffer(0, buf.slice(..));
            pass.draw(0..*count, 0..1);
        }
    }
}

fn tangent_buffer(device: &wgpu::Device, tangents: &[glam::DVec4]) -> wgpu::Buffer {
    let data: Vec<[f32; 4]> = tangents.iter().map(|t| t.as_vec4().to_array()).collect();
    device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
        label: Some("mesh tangents"),
        contents: bytemuck::cast_slice(&data),
        usage: wgpu::BufferUsages::VERTEX,
    })
}
