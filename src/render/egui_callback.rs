//! The 3D view inside egui (an `egui_wgpu` paint callback): `prepare` uploads what changed and
//! renders the scene offscreen with its own depth buffer; `paint` composites that image into
//! egui's pass. The GPU resources live in the renderer's callback resources.

use std::sync::Arc;

use eframe::egui_wgpu::{self, CallbackResources, CallbackTrait, ScreenDescriptor};
use eframe::wgpu;
use glam::{DVec4, Mat4, Vec3};

use super::scene_renderer::{
    LineVertex, SceneRenderer, View, texture_and_sampler_bindings, texture_and_sampler_entries,
};
use crate::bake::MaterialShading;
use crate::engine::scene::{Scene, Texture};

/// A scene to upload, tagged so it is uploaded once.
pub struct SceneUpload {
    /// Changes whenever the model changes.
    pub generation: u64,
    /// The scene.
    pub scene: Arc<Scene>,
    /// One base colour texture per material.
    pub textures: Vec<Arc<Texture>>,
    /// The other channels, per material.
    pub shading: Vec<Arc<MaterialShading>>,
    /// Vertex tangents, where a material has relief.
    pub tangents: Option<Arc<Vec<DVec4>>>,
}

/// Textures to replace in place, tagged so they are written once.
pub struct TextureUpdate {
    /// Changes with every new bake.
    pub generation: u64,
    /// (material, base colour texture).
    pub textures: Vec<(usize, Arc<Texture>)>,
    /// (material, its other channels) where they changed.
    pub shading: Vec<(usize, Arc<MaterialShading>)>,
    /// Vertex tangents, when a bake brought the first relief.
    pub tangents: Option<Arc<Vec<DVec4>>>,
}

/// What one frame of the viewport needs.
pub struct ViewportCallback {
    /// The scene (uploaded when its generation changes).
    pub scene: Option<Arc<SceneUpload>>,
    /// New pre-warped textures.
    pub textures: Option<Arc<TextureUpdate>>,
    /// Overlay lines.
    pub lines: Arc<Vec<LineVertex>>,
    /// Camera.
    pub clip_from_world: Mat4,
    /// Light direction.
    pub light_dir: Vec3,
    /// Size in physical pixels.
    pub size: [u32; 2],
}

/// The viewport's GPU state.
pub struct ViewportResources {
    renderer: SceneRenderer,
    composite: wgpu::RenderPipeline,
    layout: wgpu::BindGroupLayout,
    sampler: wgpu::Sampler,
    bind_group: Option<(wgpu::Texture, wgpu::BindGroup)>,
    view_format: wgpu::TextureFormat,
    scene_generation: u64,
    texture_generation: u64,
    /// The overlay lines on the GPU: held weakly, so their address cannot be reused by newer
    /// lines while it is compared (a plain address could be).
    lines: std::sync::Weak<Vec<LineVertex>>,
}

impl ViewportResources {
    /// Creates the pipelines for egui's target format and registers them.
    pub fn install(state: &egui_wgpu::RenderState) {
        let device = &state.device;
        let shader = device.create_shader_module(wgpu::ShaderModuleDescriptor {
            label: Some("composite"),
            source: wgpu::ShaderSource::Wgsl(include_str!("shaders/composite.wgsl").into()),
        });
        let layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("composite"),
            entries: &texture_and_sampler_entries(),
        });
        let pipeline_layout = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
            label: Some("composite"),
            bind_group_layouts: &[Some(&layout)],
            immediate_size: 0,
        });
        let composite = device.create_render_pipeline(&wgpu::RenderPipelineDescriptor {
            label: Some("composite"),
            layout: Some(&pipeline_layout),
            vertex: wgpu::VertexState {
                module: &shader,
                entry_point: Some("vs_main"),
                buffers: &[],
                compilation_options: wgpu::PipelineCompilationOptions::default(),
            },
            primitive: wgpu::PrimitiveState::default(),
            depth_stencil: None,
            multisample: wgpu::MultisampleState::default(),
            fragment: Some(wgpu::FragmentState {
                module: &shader,
                entry_point: Some("fs_main"),
                targets: &[Some(wgpu::ColorTargetState {
                    format: state.target_format,
                    blend: None,
                    write_mask: wgpu::ColorWrites::ALL,
                })],
                compilation_options: wgpu::PipelineCompilationOptions::default(),
            }),
            multiview_mask: None,
            cache: None,
        });
        let sampler = device.create_sampler(&wgpu::SamplerDescriptor {
            mag_filter: wgpu::FilterMode::Linear,
            min_filter: wgpu::FilterMode::Linear,
            ..Default::default()
        });
        // egui writes gamma-encoded colours to a non-sRGB target: show the raw sRGB bytes there.
        let view_format = if state.target_format.is_srgb() {
            wgpu::TextureFormat::Rgba8UnormSrgb
        } else {
            wgpu::TextureFormat::Rgba8Unorm
        };
        let resources = Self {
            renderer: SceneRenderer::new(device),
            composite,
            layout,
            sampler,
            bind_group: None,
            view_format,
            scene_generation: u64::MAX,
            texture_generation: u64::MAX,
            lines: std::sync::Weak::new(),
        };
        state.renderer.write().callback_resources.insert(resources);
    }
}

impl CallbackTrait for ViewportCallback {
    fn prepare(
        &self,
        device: &wgpu::Device,
        queue: &wgpu::Queue,
        _screen: &ScreenDescriptor,
        encoder: &mut wgpu::CommandEncoder,
        resources: &mut CallbackResources,
    ) -> Vec<wgpu::CommandBuffer> {
        let Some(r) = resources.get_mut::<ViewportResources>() else {
            return Vec::new();
        };
        if let Some(up) = &self.scene
            && up.generation != r.scene_generation
        {
            let textures: Vec<Texture> = up.textures.iter().map(|t| (**t).clone()).collect();
            let shading: Vec<MaterialShading> = up.shading.iter().map(|s| (**s).clone()).collect();
            let tangents = up.tangents.as_deref().map(Vec::as_slice);
            r.renderer
                .set_scene(device, queue, &up.scene, &textures, &shading, tangents);
            r.scene_generation = up.generation;
            r.texture_generation = u64::MAX;
        }
        if let Some(up) = &self.textures
            && up.generation != r.texture_generation
        {
            if let Some(t) = &up.tangents {
                r.renderer.set_tangents(device, t);
            }
            for (m, t) in &up.textures {
                match up.shading.iter().find(|(k, _)| k == m) {
                    Some((_, s)) => r.renderer.update_material(device, queue, *m, t, s),
                    None => r.renderer.update_texture(device, queue, *m, t),
                }
            }
            r.texture_generation = up.generation;
        }
        if !std::sync::Weak::ptr_eq(&r.lines, &Arc::downgrade(&self.lines)) {
            r.renderer.set_lines(device, &self.lines);
            r.lines = Arc::downgrade(&self.lines);
        }
        let view = View {
            size: self.size,
            clip_from_world: self.clip_from_world,
            light_dir: self.light_dir,
            unlit: false,
        };
        r.renderer.render(device, queue, encoder, &view);
        if let Some(color) = r.renderer.color_texture() {
            let stale = r.bind_group.as_ref().is_none_or(|(t, _)| t != color);
            if stale {
                let view = color.create_view(&wgpu::TextureViewDescriptor {
                    format: Some(r.view_format),
                    ..Default::default()
                });
                let bind = device.create_bind_group(&wgpu::BindGroupDescriptor {
                    label: Some("composite"),
                    layout: &r.layout,
                    entries: &texture_and_sampler_bindings(&view, &r.sampler),
                });
                r.bind_group = Some((color.clone(), bind));
            }
        }
        Vec::new()
    }

    fn paint(
        &self,
        _info: eframe::egui::PaintCallbackInfo,
        pass: &mut wgpu::RenderPass<'static>,
        resources: &CallbackResources,
    ) {
        let Some(r) = resources.get::<ViewportResources>() else {
            return;
        };
        let Some((_, bind)) = &r.bind_group else {
            return;
        };
        pass.set_pipeline(&r.composite);
        pass.set_bind_group(0, bind, &[]);
        pass.draw(0..3, 0..1);
    }
}
