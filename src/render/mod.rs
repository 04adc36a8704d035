//! The renderer (wgpu): the model with its pre-warped textures, overlays, cameras; used
//! offscreen by `isodecal render` and inside the editor's viewport.

pub mod camera;
pub mod egui_callback;
pub mod gpu_material;
pub mod offscreen;
pub mod overlays;
pub mod scene_renderer;
pub mod texture_upload;
