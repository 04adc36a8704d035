//! The scene: every triangle of the model in world space with its texture coordinates and
//! material, and the materials' base color textures.

pub mod charts;
pub mod tangents;

use glam::{DVec2, DVec3, DVec4};
use rayon::prelude::*;

/// A base color texture as stored in the file: sRGB-encoded RGBA, 16 bits per channel
/// (8-bit sources are widened by ×257, so they round-trip exactly).
#[derive(Debug, PartialEq)]
pub struct Texture {
    /// Width in texels.
    pub width: u32,
    /// Height in texels.
    pub height: u32,
    /// Row-major texels, top row first (glTF: v downward).
    pub texels: Vec<[u16; 4]>,
    /// Whether the source had more than 8 bits per channel (exported as 16-bit PNG then).
    pub sixteen_bit: bool,
}

impl Clone for Texture {
    /// A copy made on every core: a 4096² texture is 128 MB, which one core copied in ~90 ms
    /// into new pages (mostly the kernel handing them out and clearing them), two in 61–66.
    fn clone(&self) -> Self {
        let mut texels = Vec::new();
        self.texels
            .par_iter()
            .copied()
            .collect_into_vec(&mut texels);
        Self {
            width: self.width,
            height: self.height,
            texels,
            sixteen_bit: self.sixteen_bit,
        }
    }
}

impl Texture {
    /// A texture filled with one linear-light colour (a material's base color factor).
    pub fn filled(width: u32, height: u32, linear_rgba: [f32; 4]) -> Self {
        let c = super::color::encode_srgb16(linear_rgba);
        Self {
            width,
            height,
            texels: vec![c; width as usize * height as usize],
            sixteen_bit: false,
        }
    }

    /// A texture of this one's size whose texels are `f(this texel, the other's texel)` (8-bit
    /// output; the editor's overlays).
    pub fn combined(&self, other: &Texture, f: impl Fn([u16; 4], [u16; 4]) -> [u16; 4]) -> Self {
        Self {
            width: self.width,
            height: self.height,
            texels: self
                .texels
                .iter()
                .zip(&other.texels)
                .map(|(a, b)| f(*a, *b))
                .collect(),
            sixteen_bit: false,
        }
    }

    /// The texture reduced `factor` times a side by averaging boxes of texels (edge boxes average
    /// what they hold): the base of a reduced-detail preview.
    pub fn reduced(&self, factor: u32) -> Self {
        let f = factor.max(1);
        if f == 1 {
            return self.clone();
        }
        let (w, h) = (self.width.div_ceil(f), self.height.div_ceil(f));
        let mut texels = Vec::with_capacity(w as usize * h as usize);
        for j in 0..h {
            let rows = j * f..((j + 1) * f).min(self.height);
            for i in 0..w {
                let cols = i * f..((i + 1) * f).min(self.width);
                let mut sum = [0u32; 4];
                for y in rows.clone() {
                    let row = (y * self.width) as usize;
                    for x in cols.clone() {
                        let t = self.texels[row + x as usize];
                        for c in 0..4 {
                            sum[c] += u32::from(t[c]);
                        }
                    }
                }
                let n = rows.len() as u32 * cols.len() as u32;
                texels.push(sum.map(|v| ((v + n / 2) / n) as u16));
            }
        }
        Self {
            width: w,
            height: h,
            texels,
            sixteen_bit: self.sixteen_bit,
        }
    }
}

/// A material of the model.
#[derive(Clone, Debug)]
pub struct Material {
    /// The glTF name, or `material<index>`.
    pub name: String,
    /// The base color factor (linear RGBA).
    pub base_color_factor: [f32; 4],
    /// The base color texture, when the material has one.
    pub texture: Option<Texture>,
    /// Its other channels: normal, occlusion, metallic-roughness, emission.
    pub maps: MaterialMaps,
}

impl Material {
    /// A material of a colour and maybe a base colour texture, its other channels at glTF's
    /// defaults.
    pub fn plain(
        name: impl Into<String>,
        base_color_factor: [f32; 4],
        texture: Option<Texture>,
    ) -> Self {
        Self {
            name: name.into(),
            base_color_factor,
            texture,
            maps: MaterialMaps::default(),
        }
    }
}

/// A material's channels beyond the base colour, as the file has them. Texture texels hold the
/// file's raw values (normal and occlusion/roughness/metallic linear, emission sRGB), 16 bits.
#[derive(Clone, Debug)]
pub struct MaterialMaps {
    /// The tangent-space normal texture and its `scale`.
    pub normal: Option<(Texture, f32)>,
    /// The metallic-roughness texture (G roughness, B metallic).
    pub metallic_roughness: Option<Texture>,
    /// The occlusion texture (R) and its `strength`.
    pub occlusion: Option<(Texture, f32)>,
    /// Whether occlusion and metallic-roughness read one image (an ORM texture).
    pub orm_shared: bool,
    /// The emissive texture.
    pub emissive: Option<Texture>,
    /// `metallicFactor`.
    pub metallic: f32,
    /// `roughnessFactor`.
    pub roughness: f32,
    /// `emissiveFactor` (linear).
    pub emissive_factor: [f32; 3],
    /// Where each channel texture reads, from the UVs the scene holds (the base colour's).
    pub slot_uv: SlotTransforms,
}

/// Per channel texture, the affine map from the base colour's UVs (which the scene holds) to
/// that texture's own (`KHR_texture_transform` on its slot, after the base colour's undone):
/// the identity where both read alike.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SlotTransforms {
    /// The normal texture's.
    pub normal: glam::DMat3,
    /// The metallic-roughness texture's.
    pub metallic_roughness: glam::DMat3,
    /// The occlusion texture's.
    pub occlusion: glam::DMat3,
    /// The emissive texture's.
    pub emissive: glam::DMat3,
}

impl Default for SlotTransforms {
    fn default() -> Self {
        Self {
            normal: glam::DMat3::IDENTITY,
            metallic_roughness: glam::DMat3::IDENTITY,
            occlusion: glam::DMat3::IDENTITY,
            emissive: glam::DMat3::IDENTITY,
        }
    }
}

impl Default for MaterialMaps {
    fn default() -> Self {
        Self {
            normal: None,
            metallic_roughness: None,
            occlusion: None,
            orm_shared: false,
            emissive: None,
            metallic: 1.0,
            roughness: 1.0,
            emissive_factor: [0.0; 3],
            slot_uv: SlotTransforms::default(),
        }
    }
}

/// All triangles of the default scene, node transforms applied (world space).
#[derive(Clone, Debug, Default)]
pub struct Scene {
    /// Vertex positions, world space.
    pub positions: Vec<DVec3>,
    /// Vertex normals, world space, unit (computed from faces when the file has none).
    pub normals: Vec<DVec3>,
    /// Vertex texture coordinates of the set the material's base color texture uses.
    pub uvs: Vec<DVec2>,
    /// Vertex tangents from the file's TANGENT, world space (unit xyz, the bitangent's sign
    /// w); zero where the file has none (made when needed: [`Scene::complete_tangents`]).
    pub tangents: Vec<DVec4>,
    /// Triangles as vertex indices.
    pub triangles: Vec<[u32; 3]>,
    /// Material index of each triangle.
    pub triangle_material: Vec<u32>,
    /// The materials; a primitive without a material gets a default one appended here.
    pub materials: Vec<Material>,
    /// What the import skipped or guessed (points and lines primitives, missing texture
    /// coordinates ...).
    pub warnings: Vec<super::warning::Warning>,
    /// Where each primitive's vertices and triangles lie, in the order they were appended.
    pub primitives: Vec<PrimitiveSpan>,
    /// The file's node and mesh names, by index (empty where unnamed).
    pub parts: PartNames,
}

/// The names of a file's nodes and meshes, by glTF index (empty where the file names none):
/// what a decal's receivers name besides materials.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct PartNames {
    /// Node names.
    pub nodes: Vec<String>,
    /// Mesh names.
    pub meshes: Vec<String>,
}

/// One appended primitive: its vertex and triangle ranges and the glTF primitive it came from.
#[derive(Clone, Debug, PartialEq)]
pub struct PrimitiveSpan {
    /// Scene vertices of this primitive.
    pub vertices: std::ops::Range<u32>,
    /// Scene triangles of this primitive.
    pub triangles: std::ops::Range<u32>,
    /// Its material.
    pub material: u32,
    /// The glTF node, mesh and primitive, for primitives read from a file.
    pub source: Option<PrimitiveSource>,
    /// The node transform that took the primitive to world space (identity for meshes built
    /// in world space).
    pub world: glam::DMat4,
    /// Its [`Scene::tangents`] were made by isodecal, not read from the file (a unique layout
    /// keeps the tangents its normals were made in): `model.glb` adds them.
    pub tangents_made: bool,
}

/// A glTF primitive as drawn by one node.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct PrimitiveSource {
    /// Node index.
    pub node: u32,
    /// Mesh index.
    pub mesh: u32,
    /// Primitive index within the mesh.
    pub primitive: u32,
    /// The texture coordinate set the base color texture reads.
    pub texcoord_set: u32,
}

impl Scene {
    /// The three corners of a triangle.
    #[inline]
    pub fn corners(&self, tri: usize) -> [DVec3; 3] {
        let [a, b, c] = self.triangles[tri];
        [
            self.positions[a as usize],
            self.positions[b as usize],
            self.positions[c as usize],
        ]
    }

    /// The three texture coordinates of a triangle.
    #[inline]
    pub fn uv_corners(&self, tri: usize) -> [DVec2; 3] {
        let [a, b, c] = self.triangles[tri];
        [
            self.uvs[a as usize],
            self.uvs[b as usize],
            self.uvs[c as usize],
        ]
    }

    /// The axis-aligned bounds of all vertices, `(min, max)`.
    pub fn bounds(&self) -> (DVec3, DVec3) {
        let mut lo = DVec3::splat(f64::INFINITY);
        let mut hi = DVec3::splat(f64::NEG_INFINITY);
        for p in &self.positions {
            lo = lo.min(*p);
            hi = hi.max(*p);
        }
        (lo, hi)
    }

    /// The length of the bounding box diagonal (the scene's scale).
    pub fn diagonal(&self) -> f64 {
        let (lo, hi) = self.bounds();
        if self.positions.is_empty() {
            0.0
        } else {
            (hi - lo).length()
        }
    }

    /// Appends a mesh given in world space, with one material for all its triangles.
    pub fn push_mesh(
        &mut self,
        positions: &[DVec3],
        uvs: &[DVec2],
        triangles: &[[u32; 3]],
        material: u32,
    ) {
        self.push_primitive(positions, uvs, triangles, material, None);
    }

    /// Appends a mesh given in world space, recording the glTF primitive it came from.
    pub fn push_primitive(
        &mut self,
        positions: &[DVec3],
        uvs: &[DVec2],
        triangles: &[[u32; 3]],
        material: u32,
        source: Option<PrimitiveSource>,
    ) {
        let base = self.positions.len() as u32;
        let first_triangle = self.triangles.len() as u32;
        self.primitives.push(PrimitiveSpan {
            vertices: base..base + positions.len() as u32,
            triangles: first_triangle..first_triangle + triangles.len() as u32,
            material,
            source,
            world: glam::DMat4::IDENTITY,
            tangents_made: false,
        });
        self.positions.extend_from_slice(positions);
        self.uvs.extend_from_slice(uvs);
        self.triangles.extend(
            triangles
                .iter()
                .map(|t| [t[0] + base, t[1] + base, t[2] + base]),
        );
        self.triangle_material
            .extend(std::iter::repeat_n(material, triangles.len()));
    }

    /// Fills `normals` with area-weighted face normals where they are missing.
    pub fn compute_missing_normals(&mut self) {
        if self.normals.len() == self.positions.len() {
            return;
        }
        let mut n = vec![DVec3::ZERO; self.positions.len()];
        for t in 0..self.triangles.len() {
            let [a, b, c] = self.corners(t);
            let face = (b - a).cross(c - a);
            for v in self.triangles[t] {
                n[v as usize] += face;
            }
        }
        self.normals = n.into_iter().map(|v| v.normalize_or_zero()).collect();
    }

    /// Every vertex's tangent (world space): the file's where [`Scene::tangents`] holds one,
    /// else MikkTSpace run on the primitive in its own space (the node transform undone), so
    /// the tangents `model.glb` adds are the ones the bake encoded its normals in.
    pub fn complete_tangents(&self) -> SceneTangents {
        let mut world = vec![DVec4::ZERO; self.positions.len()];
        let mut generated = vec![None; self.primitives.len()];
        let normals_whole = self.normals.len() == self.positions.len();
        for (k, span) in self.primitives.iter().enumerate() {
            let v = span.vertices.start as usize..span.vertices.end as usize;
            let given = self
                .tangents
                .get(v.clone())
                .filter(|t| t.iter().all(|t| t.w != 0.0));
            let inverse = span.world.inverse();
            let linear = glam::DMat3::from_mat4(span.world);
            if let Some(given) = given {
                world[v].copy_from_slice(given);
                if span.tangents_made {
                    let back = linear.inverse();
                    let local = given.iter().map(|t| {
                        let xyz = (back * t.truncate()).normalize_or_zero().as_vec3();
                        [xyz.x, xyz.y, xyz.z, t.w as f32]
                    });
                    generated[k] = Some(std::sync::Arc::new(local.collect()));
                }
                continue;
            }
            let local: Vec<DVec3> = self.positions[v.clone()]
                .iter()
                .map(|&p| inverse.transform_point3(p))
                .collect();
            let normals: Vec<DVec3> = if normals_whole {
                self.normals[v.clone()]
                    .iter()
                    .map(|&n| (linear.transpose() * n).normalize_or_zero())
                    .collect()
            } else {
                vec![DVec3::Z; local.len()]
            };
            let base = span.vertices.start;
            let tris: Vec<[u32; 3]> = self.triangles
                [span.triangles.start as usize..span.triangles.end as usize]
                .iter()
                .map(|t| t.map(|i| i - base))
                .collect();
            let made = tangents::mikktspace_tangents(&local, &normals, &self.uvs[v.clone()], &tris);
            for (slot, t) in world[v].iter_mut().zip(&made) {
                let xyz = linear * DVec3::new(f64::from(t[0]), f64::from(t[1]), f64::from(t[2]));
                *slot = xyz
                    .normalize_or_zero()
                    .extend(if t[3] < 0.0 { -1.0 } else { 1.0 });
            }
            generated[k] = Some(std::sync::Arc::new(made));
        }
        SceneTangents { world, generated }
    }
}

/// Tangents of every vertex of a scene, and those made for primitives the file gave none.
#[derive(Clone, Debug, Default)]
pub struct SceneTangents {
    /// Per vertex, world space: unit xyz and the bitangent's sign w (B = (N × T)·w).
    pub world: Vec<DVec4>,
    /// Per primitive span, the MikkTSpace tangents made for it in its own space and vertex
    /// order (what `model.glb` adds to it), `None` where the file had TANGENT.
    pub generated: Vec<Option<std::sync::Arc<Vec<[f32; 4]>>>>,
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn reduced_averages_boxes_and_keeps_partial_edges() {
        // 3×2 texels reduced by 2: boxes of 2×2 and, at the right edge, 1×2.
        let texels = [10, 20, 30, 50, 60, 70]
            .iter()
            .map(|&v| [v, v, v, 65535])
            .collect();
        let t = Texture {
            width: 3,
            height: 2,
            texels,
            sixteen_bit: false,
        };
        let r = t.reduced(2);
        assert_eq!((r.width, r.height), (2, 1));
        assert_eq!(r.texels[0][0], 35); // (10 + 20 + 50 + 60) / 4
        assert_eq!(r.texels[1][0], 50); // (30 + 70) / 2
        assert_eq!(r.texels[1][3], 65535);
        assert_eq!(t.reduced(1), t);
    }
}
