//! A scene made ready for decals: what every decal's bake on it reads, built once per model.

use std::sync::Arc;

use glam::DVec3;

use super::Detail;
use crate::engine::frame::Frame;
use crate::engine::geodesic::WrappedMap;
use crate::engine::scene::Scene;

/// A frame and its wrapped map.
type WrappedMemo = (Frame, Arc<WrappedMap>);
use crate::engine::scene::charts::{triangle_charts, welded_vertices};
use crate::engine::visibility::bvh::Bvh;

/// A scene with what every decal on it needs: the BVH, the UV charts, the welded vertices.
pub struct PreparedScene {
    /// The scene.
    pub scene: Scene,
    /// Triangles' BVH for visibility.
    pub bvh: Bvh,
    /// UV chart per triangle.
    pub charts: Vec<u32>,
    /// Welded vertex ids.
    pub welded: Vec<u32>,
    /// Scene scale.
    pub diagonal: f64,
    /// The middle of the scene's bounding box (the renderer's origin).
    pub center: DVec3,
    tangents: std::sync::OnceLock<crate::engine::scene::SceneTangents>,
    mesh_edges: std::sync::OnceLock<crate::engine::geodesic::mesh_edges::MeshEdges>,
    /// The wrapped map of the frame last wrapped: `auto`'s search and its full bake, and a drag's
    /// last preview and its full bake, walk the surface once.
    wrapped_memo: std::sync::Mutex<Option<WrappedMemo>>,
    /// The texels each material's triangles use, per texture size (the seam padding's).
    pub used_texels: crate::engine::texels::seam_padding::UsedTexels,
    /// The view grids of the frames last previewed.
    pub view_grids: crate::engine::visibility::view_grid::GridMemo,
}

impl PreparedScene {
    /// Builds the acceleration structures.
    pub fn new(scene: Scene) -> Self {
        let bvh = Bvh::new(&scene);
        let charts = triangle_charts(&scene);
        let welded = welded_vertices(&scene);
        let (lo, hi) = scene.bounds();
        let diagonal = if scene.positions.is_empty() {
            0.0
        } else {
            (hi - lo).length()
        };
        Self {
            scene,
            bvh,
            charts,
            welded,
            diagonal,
            center: (lo + hi) * 0.5,
            tangents: std::sync::OnceLock::new(),
            mesh_edges: std::sync::OnceLock::new(),
            wrapped_memo: std::sync::Mutex::new(None),
            used_texels: crate::engine::texels::seam_padding::UsedTexels::default(),
            view_grids: crate::engine::visibility::view_grid::GridMemo::default(),
        }
    }

    /// Every vertex's tangent, made on first use (MikkTSpace costs about 1.7 µs a triangle:
    /// only normal decals, the lit viewport and `model.glb` need them).
    pub fn tangents(&self) -> &crate::engine::scene::SceneTangents {
        self.tangents.get_or_init(|| self.scene.complete_tangents())
    }

    /// The welded mesh's edges, made on first use (only wrapped decals walk the surface).
    pub fn mesh_edges(&self) -> &crate::engine::geodesic::mesh_edges::MeshEdges {
        self.mesh_edges.get_or_init(|| {
            crate::engine::geodesic::mesh_edges::MeshEdges::new(&self.scene, &self.welded)
        })
    }

    /// The wrapped map of `frame`: the last one made when it was for the same frame, else
    /// `make`'s (kept for the next).
    ///
    /// # Errors
    /// `make`'s.
    pub fn wrapped_map(
        &self,
        frame: &Frame,
        make: impl FnOnce() -> crate::engine::error::Result<WrappedMap>,
    ) -> crate::engine::error::Result<Arc<WrappedMap>> {
        let memo = |m: &mut Option<WrappedMemo>| {
            m.as_ref().filter(|(f, _)| f == frame).map(|m| m.1.clone())
        };
        if let Some(map) = self.wrapped_memo.lock().ok().and_then(|mut m| memo(&mut m)) {
            return Ok(map);
        }
        let map = Arc::new(make()?);
        if let Ok(mut m) = self.wrapped_memo.lock() {
            *m = Some((*frame, map.clone()));
        }
        Ok(map)
    }

    /// Texture size of a material: its own texture's, else `resolution` square.
    pub fn texture_size(&self, material: u32, resolution: u32) -> (u32, u32) {
        match self
            .scene
            .materials
            .get(material as usize)
            .and_then(|m| m.texture.as_ref())
        {
            Some(t) => (t.width, t.height),
            None => (resolution, resolution),
        }
    }

    /// Size a bake at `detail` samples a material's texture at.
    pub fn bake_size(&self, material: u32, resolution: u32, detail: Detail) -> (u32, u32) {
        let (w, h) = self.texture_size(material, resolution);
        let f = detail.reduction(w, h);
        (w.div_ceil(f), h.div_ceil(f))
    }
}
