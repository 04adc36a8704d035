//! glTF import: the default scene's mesh primitives, node transforms applied, with the texture
//! coordinate set their base color texture uses, and the materials' base color textures
//! (embedded in a GLB, in a data URI or in an external file).

use std::path::Path;

use glam::{DMat3, DMat4, DVec2, DVec3, DVec4};
use gltf::mesh::Mode;

use super::accessors::read_components;
use super::files::read_regular_file;
use super::slot_transforms::texture_transform_matrix;
use crate::engine::error::{Error, Result};
use crate::engine::memory_budget::MemoryBudget;
use crate::engine::scene::{Material, MaterialMaps, PrimitiveSource, Scene, Texture};
use crate::engine::warning::Warning;

/// The most triangles a scene may hold, instances counted (about 5 GiB with its BVH and charts;
/// the largest model tested has 1M).
pub const MAX_TRIANGLES: usize = 40_000_000;

/// Loads a `.gltf` or `.glb` file into a [`Scene`].
///
/// # Errors
/// [`Error::Read`] when the file cannot be read, [`Error::Model`] when it is malformed, uses a
/// required extension the loader lacks (Draco ...) or has no triangles. A primitive
/// without texture coordinates loads with all of them at (0, 0) and a warning: only a unique
/// layout lets a decal onto it.
pub fn scene(path: &Path) -> Result<Scene> {
    scene_within(path, MemoryBudget::of_machine())
}

/// As [`scene`], the model's images decoded within `budget`.
///
/// # Errors
/// As [`scene`]; [`Error::Model`] naming the image when the images need more than `budget`.
pub fn scene_within(path: &Path, budget: MemoryBudget) -> Result<Scene> {
    let model_err = |reason: String| Error::Model {
        path: path.to_owned(),
        reason,
    };
    let bytes = model_bytes(path, budget)?;
    // What the gltf crate would panic on is refused first; a panic it still has is caught.
    super::checks::check(&bytes).map_err(model_err)?;
    super::panic_guard::guarded(|| scene_from_bytes(path, &bytes, budget))
        .map_err(|panic| model_err(format!("the glTF reader failed: {panic}")))?
}

/// The files the model's buffers and images name: each must be a regular file (a FIFO or a
/// device would be read without end); one outside the model's folder is a warning.
fn check_external_files(
    doc: &gltf::Document,
    base: &Path,
) -> std::result::Result<Vec<Warning>, String> {
    let buffers = doc.buffers().filter_map(|b| match b.source() {
        gltf::buffer::Source::Uri(uri) => Some((format!("buffers[{}]", b.index()), uri)),
        gltf::buffer::Source::Bin => None,
    });
    let images = doc.images().filter_map(|i| match i.source() {
        gltf::image::Source::Uri { uri, .. } => Some((format!("images[{}]", i.index()), uri)),
        gltf::image::Source::View { .. } => None,
    });
    let mut warnings = Vec::new();
    for (what, uri) in buffers.chain(images) {
        if uri.starts_with("data:") {
            continue;
        }
        let relative = super::files::uri_path(uri).map_err(|e| format!("{what}: {e}"))?;
        let file = base.join(&relative);
        if std::fs::metadata(&file).is_ok_and(|m| !m.is_file()) {
            return Err(format!("{what} names '{uri}', which is not a regular file"));
        }
        let leaves = relative.is_absolute()
            || relative
                .components()
                .any(|c| matches!(c, std::path::Component::ParentDir));
        if leaves {
            warnings.push(Warning::FileOutsideModel {
                what,
                uri: uri.to_owned(),
            });
        }
    }
    Ok(warnings)
}

/// Triangles the nodes draw, their children's and every instance's counted, from the accessors'
/// counts alone (the node graph is a forest: [`super::checks`] made sure).
fn drawn_triangles<'a>(roots: impl Iterator<Item = gltf::Node<'a>>) -> u64 {
    let mut stack: Vec<gltf::Node> = roots.collect();
    let mut total = 0u64;
    while let Some(node) = stack.pop() {
        stack.extend(node.children());
        for prim in node.mesh().iter().flat_map(|m| m.primitives()) {
            let count = prim
                .indices()
                .map(|a| a.count())
                .or_else(|| prim.get(&gltf::Semantic::Positions).map(|a| a.count()));
            total = total.saturating_add(count.unwrap_or(0) as u64 / 3);
        }
    }
    total
}

/// The model file as isodecal reads it: its bytes, with `EXT_meshopt_compression` streams
/// decoded into a plain GLB ([`super::meshopt_streams`]).
///
/// # Errors
/// [`Error::Read`], or [`Error::Model`] for what is not a regular file or a stream that does not
/// decode.
pub fn model_bytes(path: &Path, budget: MemoryBudget) -> Result<Vec<u8>> {
    let bytes = read_regular_file(path)?;
    let base = path.parent().unwrap_or(Path::new("."));
    match super::meshopt_streams::decompressed(&bytes, base, budget) {
        Ok(Some(plain)) => Ok(plain),
        Ok(None) => Ok(bytes),
        Err(reason) => Err(Error::Model {
            path: path.to_owned(),
            reason,
        }),
    }
}

fn scene_from_bytes(path: &Path, bytes: &[u8], budget: MemoryBudget) -> Result<Scene> {
    let model_err = |reason: String| Error::Model {
        path: path.to_owned(),
        reason,
    };
    // KHR_mesh_quantization is read here (gltf_accessors), so the gltf crate need not know it.
    let bytes = &*super::checks::without_required(bytes, super::checks::QUANTIZATION);
    let gltf = gltf::Gltf::from_slice(bytes).map_err(|e| model_err(describe_invalid(bytes, &e)))?;
    let base = path.parent();
    let outside =
        check_external_files(&gltf.document, base.unwrap_or(Path::new("."))).map_err(model_err)?;
    let buffers = gltf::import_buffers(&gltf.document, base, gltf.blob.clone())
        .map_err(|e| model_err(describe(&e)))?;
    let images = super::model_images::decoded(
        &gltf.document,
        base.unwrap_or(Path::new(".")),
        &buffers,
        budget,
    )
    .map_err(model_err)?;
    let doc = &gltf.document;

    let mut out = Scene {
        materials: Vec::new(),
        parts: crate::engine::scene::PartNames {
            nodes: doc
                .nodes()
                .map(|n| n.name().unwrap_or("").to_owned())
                .collect(),
            meshes: doc
                .meshes()
                .map(|m| m.name().unwrap_or("").to_owned())
                .collect(),
        },
        ..Default::default()
    };
    out.warnings.extend(outside);
    for m in doc.materials() {
        let (m, warnings) = material(&m, &images).map_err(|e| match e {
            Error::Model { reason, .. } => model_err(reason),
            e => e,
        })?;
        out.materials.push(m);
        out.warnings.extend(warnings);
    }
    let default_material = out.materials.len() as u32;
    let mut uses_default = false;

    let Some(root) = doc.default_scene().or_else(|| doc.scenes().next()) else {
        return Err(model_err("the file has no scene".into()));
    };
    // Instances multiply a small file into a huge scene: counted before anything is read.
    let drawn = drawn_triangles(root.nodes());
    if drawn > MAX_TRIANGLES as u64 {
        return Err(model_err(format!(
            "the scene draws {drawn} triangles (instances of its meshes counted), more than the {MAX_TRIANGLES} isodecal holds"
        )));
    }
    let mut stack: Vec<(gltf::Node, DMat4)> = root.nodes().map(|n| (n, DMat4::IDENTITY)).collect();
    while let Some((node, parent)) = stack.pop() {
        let local = DMat4::from_cols_array_2d(&node.transform().matrix().map(|c| c.map(f64::from)));
        let world = parent * local;
        stack.extend(node.children().map(|c| (c, world)));
        let Some(mesh) = node.mesh() else { continue };
        for prim in mesh.primitives() {
            let name = format!(
                "mesh {} ('{}') primitive {}",
                mesh.index(),
                mesh.name().unwrap_or(""),
                prim.index()
            );
            let Some(tris) = primitive_triangles(&prim, &buffers, &name, &mut out.warnings)
                .map_err(model_err)?
            else {
                continue;
            };

            let info = prim
                .material()
                .pbr_metallic_roughness()
                .base_color_texture();
            // KHR_texture_transform: the base colour reads its UVs through an affine map (and
            // maybe another set); the scene holds the UVs as the texture sees them.
            let transform = info.as_ref().and_then(|i| i.texture_transform());
            let set = transform
                .as_ref()
                .and_then(|t| t.tex_coord())
                .or_else(|| info.as_ref().map(|i| i.tex_coord()))
                .unwrap_or(0);
            let uv_map = transform
                .as_ref()
                .map_or(DMat3::IDENTITY, texture_transform_matrix);
            let attribute = |semantic: gltf::Semantic| prim.get(&semantic);
            let local: Vec<DVec3> = attribute(gltf::Semantic::Positions)
                .ok_or_else(|| model_err(format!("{name} has no POSITION attribute")))
                .and_then(|a| {
                    read_components::<3>(&a, &buffers).ok_or_else(|| {
                        model_err(format!(
                            "{name}: POSITION cannot be read (sparse or outside its buffer)"
                        ))
                    })
                })?
                .into_iter()
                .map(DVec3::from_array)
                .collect();
            // Without texture coordinates every vertex sits at UV (0, 0): nothing can carry a
            // decal there until the material gets a unique layout.
            let texcoords = attribute(gltf::Semantic::TexCoords(set))
                .and_then(|a| read_components::<2>(&a, &buffers));
            let uvs: Vec<DVec2> = match texcoords {
                Some(t) => t
                    .into_iter()
                    .map(|t| uv_map.transform_point2(DVec2::from_array(t)))
                    .collect(),
                None => {
                    out.warnings.push(Warning::NoTexcoords {
                        primitive: name.clone(),
                        set,
                    });
                    vec![DVec2::ZERO; local.len()]
                }
            };
            if uvs.len() != local.len() {
                return Err(model_err(format!(
                    "{name}: TEXCOORD_{set} and POSITION differ in length"
                )));
            }
            if let Some(i) = tris.iter().flatten().find(|&&i| i as usize >= local.len()) {
                return Err(model_err(format!("{name}: index {i} is out of range")));
            }
            let frames = VertexFrames::read(&prim, &buffers, &local, &tris, world);
            out.normals.extend(frames.normals);
            out.tangents.extend(frames.tangents);
            let positions: Vec<DVec3> = local.iter().map(|&p| world.transform_point3(p)).collect();
            let mat = prim.material().index().map_or_else(
                || {
                    uses_default = true;
                    default_material
                },
                |i| i as u32,
            );
            let source = PrimitiveSource {
                node: node.index() as u32,
                mesh: mesh.index() as u32,
                primitive: prim.index() as u32,
                texcoord_set: set,
            };
            out.push_primitive(&positions, &uvs, &tris, mat, Some(source));
            if let Some(span) = out.primitives.last_mut() {
                span.world = world;
            }
        }
    }
    if uses_default {
        out.materials.push(Material {
            name: "default".into(),
            base_color_factor: [1.0; 4],
            texture: None,
            maps: Default::default(),
        });
    }
    if out.triangles.is_empty() {
        return Err(model_err("the default scene holds no triangles".into()));
    }
    out.compute_missing_normals();
    Ok(out)
}

/// A primitive's vertex normals and tangents in world space.
struct VertexFrames {
    normals: Vec<DVec3>,
    /// Zero where the file has no TANGENT (made when a bake needs them).
    tangents: Vec<DVec4>,
}

impl VertexFrames {
    /// The file's NORMAL and TANGENT where they are whole, else area-weighted normals (and
    /// zero tangents); taken to world space (normals by the inverse transpose, tangents by the
    /// transform, w kept).
    fn read(
        prim: &gltf::Primitive,
        buffers: &[gltf::buffer::Data],
        local: &[DVec3],
        tris: &[[u32; 3]],
        world: DMat4,
    ) -> Self {
        let n = local.len();
        let normals: Vec<DVec3> = prim
            .get(&gltf::Semantic::Normals)
            .and_then(|a| read_components::<3>(&a, buffers))
            .filter(|ns| ns.len() == n)
            .map_or_else(
                || area_weighted_normals(local, tris),
                |ns| ns.into_iter().map(DVec3::from_array).collect(),
            );
        let local_tangents: Vec<[f64; 4]> = prim
            .get(&gltf::Semantic::Tangents)
            .and_then(|a| read_components::<4>(&a, buffers))
            .filter(|ts| ts.len() == n)
            .unwrap_or_else(|| vec![[0.0; 4]; n]);
        let linear = DMat3::from_mat4(world);
        let normal_matrix = linear.inverse().transpose();
        Self {
            normals: normals
                .iter()
                .map(|&v| (normal_matrix * v).normalize_or_zero())
                .collect(),
            tangents: local_tangents
                .iter()
                .map(|t| {
                    let xyz = (linear * DVec3::new(t[0], t[1], t[2])).normalize_or_zero();
                    let w = if t[3] < 0.0 { -1.0 } else { 1.0 };
                    if xyz == DVec3::ZERO {
                        DVec4::ZERO
                    } else {
                        xyz.extend(w)
                    }
                })
                .collect(),
        }
    }
}

/// Vertex normals as the sum of their triangles' area-weighted face normals.
fn area_weighted_normals(positions: &[DVec3], tris: &[[u32; 3]]) -> Vec<DVec3> {
    let mut n = vec![DVec3::ZERO; positions.len()];
    for t in tris {
        let [a, b, c] = t.map(|i| positions[i as usize]);
        let face = (b - a).cross(c - a);
        for &v in t {
            n[v as usize] += face;
        }
    }
    n.into_iter().map(DVec3::normalize_or_zero).collect()
}

/// The triangles of a primitive (strips and fans converted); `None` for points and lines.
fn primitive_triangles(
    prim: &gltf::Primitive,
    buffers: &[gltf::buffer::Data],
    name: &str,
    warnings: &mut Vec<Warning>,
) -> std::result::Result<Option<Vec<[u32; 3]>>, String> {
    let reader = prim.reader(|b| buffers.get(b.index()).map(|d| &d.0[..]));
    let count = prim
        .get(&gltf::Semantic::Positions)
        .map_or(0, |a| a.count());
    let indices: Vec<u32> = match reader.read_indices() {
        Some(i) => i.into_u32().collect(),
        None => (0..count as u32).collect(),
    };
    let tris = match prim.mode() {
        Mode::Triangles => indices
            .chunks_exact(3)
            .map(|c| [c[0], c[1], c[2]])
            .collect(),
        Mode::TriangleStrip => (2..indices.len())
            .map(|i| {
                if i % 2 == 0 {
                    [indices[i - 2], indices[i - 1], indices[i]]
                } else {
                    [indices[i - 1], indices[i - 2], indices[i]]
                }
            })
            .collect(),
        Mode::TriangleFan => (2..indices.len())
            .map(|i| [indices[0], indices[i - 1], indices[i]])
            .collect(),
        mode => {
            warnings.push(Warning::NotTriangles {
                primitive: name.to_owned(),
                mode: format!("{mode:?}"),
            });
            return Ok(None);
        }
    };
    if count == 0 {
        return Err(format!("{name} has no vertices"));
    }
    Ok(Some(tris))
}

fn material(m: &gltf::Material, images: &[Texture]) -> Result<(Material, Vec<Warning>)> {
    let (slot_uv, warnings) = super::slot_transforms::slot_transforms(m);
    let name = m.name().map_or_else(
        || format!("material{}", m.index().unwrap_or(0)),
        str::to_owned,
    );
    let pbr = m.pbr_metallic_roughness();
    let load = |t: gltf::Texture| -> Result<Texture> {
        let index = t.source().index();
        images.get(index).cloned().ok_or_else(|| Error::Model {
            path: Default::default(),
            reason: format!("material '{name}' names image {index}, which does not exist"),
        })
    };
    let texture = pbr
        .base_color_texture()
        .map(|i| load(i.texture()))
        .transpose()?;
    let normal = m
        .normal_texture()
        .map(|n| load(n.texture()).map(|t| (t, n.scale())))
        .transpose()?;
    let mr_info = pbr.metallic_roughness_texture();
    let occlusion_info = m.occlusion_texture();
    let orm_shared = match (&mr_info, &occlusion_info) {
        (Some(a), Some(b)) => a.texture().source().index() == b.texture().source().index(),
        _ => false,
    };
    let metallic_roughness = mr_info.map(|i| load(i.texture())).transpose()?;
    let occlusion = occlusion_info
        .map(|o| load(o.texture()).map(|t| (t, o.strength())))
        .transpose()?;
    let emissive = m
        .emissive_texture()
        .map(|i| load(i.texture()))
        .transpose()?;
    let material = Material {
        base_color_factor: pbr.base_color_factor(),
        texture,
        maps: MaterialMaps {
            slot_uv,
            normal,
            metallic_roughness,
            occlusion,
            orm_shared,
            emissive,
            metallic: pbr.metallic_factor(),
            roughness: pbr.roughness_factor(),
            // KHR_materials_emissive_strength multiplies the factor (brighter than 1).
            emissive_factor: m
                .emissive_factor()
                .map(|f| f * m.emissive_strength().unwrap_or(1.0)),
        },
        name,
    };
    Ok((material, warnings))
}

/// A one-line description of a file that failed validation: the unsupported required
/// extensions by name and primitives without texture coordinates, else the validator's list.
fn describe_invalid(bytes: &[u8], e: &gltf::Error) -> String {
    let Ok(raw) = gltf::Gltf::from_slice_without_validation(bytes) else {
        return describe(e);
    };
    let unsupported: Vec<&str> = raw
        .extensions_required()
        .filter(|x| !gltf::json::extensions::ENABLED_EXTENSIONS.contains(x))
        .collect();
    if unsupported.is_empty() {
        return describe(e);
    }
    let mut parts = vec![format!(
        "it requires the extension {}, which isodecal does not support",
        unsupported.join(", ")
    )];
    for mesh in raw.meshes() {
        for prim in mesh.primitives() {
            if prim.get(&gltf::Semantic::TexCoords(0)).is_none() {
                parts.push(format!(
                    "mesh {} primitive {} has no texture coordinates",
                    mesh.index(),
                    prim.index()
                ));
            }
        }
    }
    parts.join("; ")
}

/// A one-line description of a glTF error.
fn describe(e: &gltf::Error) -> String {
    match e {
        gltf::Error::Validation(list) => {
            let parts: Vec<String> = list
                .iter()
                .map(|(path, err)| match err {
                    gltf::json::validation::Error::Unsupported => {
                        format!("it requires an extension isodecal does not support ({path})")
                    }
                    other => format!("{path}: {other}"),
                })
                .collect();
            parts.join("; ")
        }
        other => other.to_string(),
    }
}
