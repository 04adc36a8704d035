//! Rendering without a window (`isodecal render`): a headless device, the scene renderer, and
//! the offscreen target read back into an image.

use std::sync::mpsc::channel;
use std::time::Duration;

use eframe::wgpu;
use image::RgbaImage;

use super::scene_renderer::{LineVertex, SceneRenderer, View};
use crate::engine::scene::{Scene, Texture};

/// A headless GPU device (on machines without a GPU, a software Vulkan driver such as lavapipe).
pub struct Headless {
    device: wgpu::Device,
    queue: wgpu::Queue,
    /// The adapter's name, for reports.
    pub adapter: String,
}

impl Headless {
    /// Opens the first adapter that can render offscreen.
    ///
    /// # Errors
    /// A message when no adapter or device is available.
    pub fn new() -> Result<Self, String> {
        let instance = wgpu::Instance::new(wgpu::InstanceDescriptor {
            backends: wgpu::Backends::PRIMARY,
            ..wgpu::InstanceDescriptor::new_without_display_handle()
        });
        let adapter = pollster::block_on(instance.request_adapter(&wgpu::RequestAdapterOptions {
            compatible_surface: None,
            ..Default::default()
        }))
        .map_err(|e| format!("no graphics adapter for offscreen rendering ({e}); install a Vulkan driver such as mesa-vulkan-drivers"))?;
        let info = adapter.get_info();
        let (device, queue) = pollster::block_on(adapter.request_device(&wgpu::DeviceDescriptor {
            label: Some("isodecal offscreen"),
            required_limits: wgpu::Limits::downlevel_defaults().using_resolution(adapter.limits()),
            ..Default::default()
        }))
        .map_err(|e| format!("cannot open the graphics device {}: {e}", info.name))?;
        Ok(Self {
            device,
            queue,
            adapter: format!("{} ({:?})", info.name, info.backend),
        })
    }

    /// Renders a scene with its materials into an image; `view` is given the renderer's origin.
    pub fn render(
        &self,
        input: &RenderScene<'_>,
        lines: &[LineVertex],
        view: impl FnOnce(glam::DVec3) -> View,
    ) -> Result<RgbaImage, String> {
        let mut renderer = SceneRenderer::new(&self.device);
        renderer.set_scene(
            &self.device,
            &self.queue,
            input.scene,
            input.textures,
            input.shading,
            input.tangents,
        );
        renderer.set_lines(&self.device, lines);
        let view = view(renderer.origin);
        let mut encoder = self
            .device
            .create_command_encoder(&wgpu::CommandEncoderDescriptor {
                label: Some("render"),
            });
        renderer.render(&self.device, &self.queue, &mut encoder, &view);
        self.queue.submit(std::iter::once(encoder.finish()));
        let texture = renderer.color_texture().ok_or("nothing was rendered")?;
        read_back(&self.device, &self.queue, texture)
    }
}

/// What an offscreen render draws: the scene, per material its base colour and other
/// channels, and the vertex tangents where a material has relief.
pub struct RenderScene<'a> {
    /// The scene.
    pub scene: &'a Scene,
    /// Base colour per material.
    pub textures: &'a [Texture],
    /// The other channels per material.
    pub shading: &'a [crate::bake::MaterialShading],
    /// Vertex tangents (world).
    pub tangents: Option<&'a [glam::DVec4]>,
}

impl Headless {
    /// Frame times (ms) of `frames` renders orbiting the scene at `size`, each waited for, and
    /// the time to replace the textures in `updates` and render once more.
    pub fn frame_times(
        &self,
        scene: &Scene,
        textures: &[Texture],
        updates: &[(usize, Texture)],
        size: [u32; 2],
        frames: usize,
    ) -> (Vec<f64>, f64) {
        let mut renderer = SceneRenderer::new(&self.device);
        let shading = crate::bake::material_shading(scene, &std::collections::BTreeMap::new());
        renderer.set_scene(&self.device, &self.queue, scene, textures, &shading, None);
        let (lo, hi) = scene.bounds();
        let mut camera = crate::project::OrbitCamera::framing(lo, hi);
        let aspect = f64::from(size[0]) / f64::from(size[1]);
        let frame = |renderer: &mut SceneRenderer, camera: &crate::project::OrbitCamera| {
            let t = std::time::Instant::now();
            let mut encoder = self
                .device
                .create_command_encoder(&wgpu::CommandEncoderDescriptor {
                    label: Some("frame"),
                });
            let view = View {
                size,
                clip_from_world: camera.clip_from_world(aspect, renderer.origin),
                light_dir: camera.forward().as_vec3(),
                unlit: false,
            };
            renderer.render(&self.device, &self.queue, &mut encoder, &view);
            let index = self.queue.submit(std::iter::once(encoder.finish()));
            self.device
                .poll(wgpu::PollType::Wait {
                    submission_index: Some(index),
                    timeout: Some(Duration::from_secs(60)),
                })
                .ok();
            t.elapsed().as_secs_f64() * 1e3
        };
        frame(&mut renderer, &camera);
        let times = (0..frames)
            .map(|k| {
                camera.yaw = k as f64 * 0.05;
                frame(&mut renderer, &camera)
            })
            .collect();
        let t = std::time::Instant::now();
        for (m, tex) in updates {
            renderer.update_texture(&self.device, &self.queue, *m, tex);
        }
        frame(&mut renderer, &camera);
        (times, t.elapsed().as_secs_f64() * 1e3)
    }
}

/// Copies an RGBA8 texture into an image.
fn read_back(
    device: &wgpu::Device,
    queue: &wgpu::Queue,
    texture: &wgpu::Texture,
) -> Result<RgbaImage, String> {
    let (w, h) = (texture.width(), texture.height());
    let align = wgpu::COPY_BYTES_PER_ROW_ALIGNMENT;
    let row = (4 * w).div_ceil(align) * align;
    let buffer = device.create_buffer(&wgpu::BufferDescriptor {
        label: Some("read back"),
        size: u64::from(row) * u64::from(h),
        usage: wgpu::BufferUsages::MAP_READ | wgpu::BufferUsages::COPY_DST,
        mapped_at_creation: false,
    });
    let mut encoder = device.create_command_encoder(&wgpu::CommandEncoderDescriptor {
        label: Some("read back"),
    });
    encoder.copy_texture_to_buffer(
        texture.as_image_copy(),
        wgpu::TexelCopyBufferInfo {
            buffer: &buffer,
            layout: wgpu::TexelCopyBufferLayout {
                offset: 0,
                bytes_per_row: Some(row),
                rows_per_image: None,
            },
        },
        wgpu::Extent3d {
            width: w,
            height: h,
            depth_or_array_layers: 1,
        },
    );
    let index = queue.submit(std::iter::once(encoder.finish()));
    let slice = buffer.slice(..);
    let (tx, rx) = channel();
    slice.map_async(wgpu::MapMode::Read, move |r| {
        tx.send(r).ok();
    });
    device
        .poll(wgpu::PollType::Wait {
            submission_index: Some(index),
            timeout: Some(Duration::from_secs(60)),
        })
        .map_err(|e| format!("the graphics device did not finish: {e}"))?;
    rx.recv()
        .map_err(|e| e.to_string())?
        .map_err(|e| e.to_string())?;
    let data = slice.get_mapped_range().map_err(|e| format!("{e:?}"))?;
    let pixels: Vec<u8> = data
        .chunks_exact(row as usize)
        .flat_map(|r| r[..(4 * w) as usize].iter().copied())
        .collect();
    RgbaImage::from_raw(w, h, pixels).ok_or_else(|| "read back size mismatch".into())
}
