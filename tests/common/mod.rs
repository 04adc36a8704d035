//! Shared helpers of the integration tests: synthetic scenes and frames.
#![allow(dead_code)]

use std::path::PathBuf;

use glam::{DVec2, DVec3};
use isodecal::engine::frame::{Frame, FrameSpec};
use isodecal::engine::scene::{Material, Scene, Texture};

/// The repository root.
pub fn repo() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

/// `../shared/models/<name>` when that folder exists.
pub fn shared_model(name: &str) -> Option<PathBuf> {
    let p = repo().join("../shared/models").join(name);
    p.exists().then_some(p)
}

/// A one-material scene from a grid `(u, v) -> point`, with UV = (u, v) over `[0,1]²`.
pub fn grid_scene(nu: usize, nv: usize, texture: u32, point: impl Fn(f64, f64) -> DVec3) -> Scene {
    let mut positions = Vec::new();
    let mut uvs = Vec::new();
    for j in 0..=nv {
        for i in 0..=nu {
            let (u, v) = (i as f64 / nu as f64, j as f64 / nv as f64);
            positions.push(point(u, v));
            uvs.push(DVec2::new(u, v));
        }
    }
    let row = nu as u32 + 1;
    let mut tris = Vec::new();
    for j in 0..nv as u32 {
        for i in 0..nu as u32 {
            let a = j * row + i;
            tris.push([a, a + row, a + 1]);
            tris.push([a + 1, a + row, a + row + 1]);
        }
    }
    let mut scene = Scene::default();
    scene.materials.push(Material {
        name: "surface".into(),
        base_color_factor: [1.0; 4],
        texture: Some(Texture::filled(texture, texture, [0.8, 0.8, 0.8, 1.0])),
    });
    scene.push_mesh(&positions, &uvs, &tris, 0);
    scene.compute_missing_normals();
    scene
}

/// A frame from its parts.
pub fn frame(center: [f64; 3], view: [f64; 3], up: [f64; 3], size: [f64; 2]) -> Frame {
    Frame::new(&FrameSpec {
        center,
        view,
        up,
        size,
    })
    .expect("valid frame")
}
