//! A unique UV layout for materials whose texture space the model reuses (mirrored halves,
//! tiled UVs): the material's primitives are unwrapped into one new atlas (chart segmentation,
//! conformal flattening and packing by `uvunwrap`), the original base color is re-baked into it
//! through the old UVs, and the scene takes the new UVs. Triangles keep their order, so triangle
//! `t` of the new scene is triangle `t` of the old one.

use glam::DVec2;
use rayon::prelude::*;

use super::seam_padding::pad;
use super::uv_raster::rasterize;
use crate::engine::color::{decode_srgb16, encode_srgb16};
use crate::engine::error::{Error, Result};
use crate::engine::scene::{MaterialMaps, Scene, SceneTangents, Texture};

/// Empty texels around each chart of a new layout (charts lie at least twice this apart).
pub const CHART_PADDING: u32 = 4;

/// The new layout of one material.
#[derive(Clone, Debug)]
pub struct MaterialLayout {
    /// Material index.
    pub material: u32,
    /// Side of the new square texture, texels.
    pub side: u32,
    /// Charts in the atlas.
    pub charts: u32,
    /// Fraction of the atlas the charts cover.
    pub utilization: f32,
    /// The material's primitives with their new vertices.
    pub spans: Vec<RelaidSpan>,
}

/// One primitive laid out anew. Indices are local to the primitive.
#[derive(Clone, Debug)]
pub struct RelaidSpan {
    /// Index into the old scene's `primitives`.
    pub span: usize,
    /// For each new vertex, the old vertex (local) it copies.
    pub xref: Vec<u32>,
    /// For each new vertex, its texture coordinate in the new layout.
    pub uvs: Vec<[f32; 2]>,
    /// The primitive's triangles over the new vertices, in the old order.
    pub triangles: Vec<[u32; 3]>,
}

/// A scene with some materials laid out anew.
#[derive(Clone, Debug)]
pub struct Relayout {
    /// The scene over the new layouts, with the re-baked base textures.
    pub scene: Scene,
    /// The materials laid out, in the order asked.
    pub layouts: Vec<MaterialLayout>,
}

/// Lays out each `(material, side)` anew on a `side × side` texture.
///
/// # Errors
/// [`Error::InvalidParameter`] naming the material when it has no triangles or the unwrap fails.
pub fn relayout(scene: &Scene, requests: &[(u32, u32)]) -> Result<Relayout> {
    // Materials unwrap independently, on every core.
    let layouts: Vec<MaterialLayout> = requests
        .par_iter()
        .map(|&(material, side)| unwrap_material(scene, material, side))
        .collect::<Result<_>>()?;
    // Relaid primitives whose material has a normal texture keep the tangents it was made in
    // (others get MikkTSpace on their new UVs when a bake needs them).
    let keeps_frame = requests
        .iter()
        .any(|&(m, _)| scene.materials[m as usize].maps.normal.is_some());
    let tangents = if keeps_frame {
        scene.complete_tangents()
    } else {
        SceneTangents::default()
    };
    let mut new_scene = rebuild(scene, &tangents, &layouts);
    for layout in &layouts {
        let m = layout.material as usize;
        // A textureless material stays so: its colour is its factor at every point, and the
        // bake makes its texture only where a decal lands on it.
        let texture = scene.materials[m]
            .texture
            .as_ref()
            .map(|tex| rebake_base(scene, &new_scene, layout.material, layout.side, tex));
        let maps = rebake_maps(scene, &new_scene, layout.material, layout.side);
        let mat = &mut new_scene.materials[m];
        mat.maps = maps;
        mat.texture = texture;
    }
    Ok(Relayout {
        scene: new_scene,
        layouts,
    })
}

fn layout_error(scene: &Scene, material: u32, reason: String) -> Error {
    let name = scene
        .materials
        .get(material as usize)
        .map_or_else(|| format!("material{material}"), |m| m.name.clone());
    Error::InvalidParameter {
        field: format!("unique_layout ('{name}')"),
        reason,
    }
}

/// The unwrap of `meshes` (positions, triangle indices) onto `side²` pages: charts segmented
/// and flattened, at most `max_chart_area` world units² each (0: no limit), packed
/// [`CHART_PADDING`] apart.
///
/// # Errors
/// The unwrapper's message.
pub fn unwrap_meshes(
    meshes: &[(Vec<[f32; 3]>, Vec<u32>)],
    side: u32,
    max_chart_area: f32,
) -> std::result::Result<uvunwrap::Atlas, uvunwrap::Error> {
    let inputs: Vec<uvunwrap::MeshInput> = meshes
        .iter()
        .map(|(p, i)| uvunwrap::MeshInput::new(p, i))
        .collect();
    let options = uvunwrap::Options {
        density: uvunwrap::Density::Auto { page_size: side },
        padding: CHART_PADDING,
        packing: uvunwrap::Packing::Fast,
        max_chart_area,
        ..Default::default()
    };
    uvunwrap::generate(&inputs, &options)
}

fn unwrap_material(scene: &Scene, material: u32, side: u32) -> Result<MaterialLayout> {
    let spans: Vec<usize> = (0..scene.primitives.len())
        .filter(|&k| scene.primitives[k].material == material)
        .collect();
    if spans.is_empty() {
        return Err(layout_error(
            scene,
            material,
            "no triangle uses this material".into(),
        ));
    }
    let meshes: Vec<(Vec<[f32; 3]>, Vec<u32>)> = spans
        .iter()
        .map(|&k| {
            let span = &scene.primitives[k];
            let base = span.vertices.start;
            let positions = scene.positions
                [span.vertices.start as usize..span.vertices.end as usize]
                .iter()
                .map(|p| p.as_vec3().to_array())
                .collect();
            let indices = scene.triangles
                [span.triangles.start as usize..span.triangles.end as usize]
                .iter()
                .flat_map(|t| t.map(|v| v - base))
                .collect();
            (positions, indices)
        })
        .collect();
    let atlas = unwrap_meshes(&meshes, side, 0.0)
        .map_err(|e| layout_error(scene, material, format!("the unwrap failed: {e}")))?;
    if atlas.page_count != 1 {
        return Err(layout_error(
            scene,
            material,
            format!(
                "the charts need {} pages of {side}²; raise the resolution",
                atlas.page_count
            ),
        ));
    }
    // The page is cropped to the rows it uses; the texture stays square.
    let v_scale = atlas.height as f32 / side as f32;
    let u_scale = atlas.width as f32 / side as f32;
    let relaid = spans
        .iter()
        .zip(atlas.meshes)
        .map(|(&span, out)| RelaidSpan {
            span,
            xref: out.vertices.iter().map(|v| v.xref).collect(),
            uvs: out
                .vertices
                .iter()
                .map(|v| [v.uv[0] * u_scale, v.uv[1] * v_scale])
                .collect(),
            triangles: out
                .indices
                .chunks_exact(3)
                .map(|c| [c[0], c[1], c[2]])
                .collect(),
        })
        .collect();
    Ok(MaterialLayout {
        material,
        side,
        charts: atlas.chart_count,
        utilization: atlas.utilization,
        spans: relaid,
    })
}

/// The scene with the relaid primitives' vertices replaced, everything else copied.
fn rebuild(scene: &Scene, tangents: &SceneTangents, layouts: &[MaterialLayout]) -> Scene {
    let relaid: std::collections::HashMap<usize, &RelaidSpan> = layouts
        .iter()
        .flat_map(|l| l.spans.iter().map(|s| (s.span, s)))
        .collect();
    let mut out = Scene {
        materials: scene.materials.clone(),
        warnings: scene.warnings.clone(),
        parts: scene.parts.clone(),
        ..Default::default()
    };
    for (k, span) in scene.primitives.iter().enumerate() {
        let v0 = span.vertices.start as usize;
        let old_tris = &scene.triangles[span.triangles.start as usize..span.triangles.end as usize];
        let (xref, uvs, tris): (Vec<u32>, Vec<DVec2>, Vec<[u32; 3]>) = match relaid.get(&k) {
            Some(r) => (
                r.xref.clone(),
                r.uvs
                    .iter()
                    .map(|uv| DVec2::new(f64::from(uv[0]), f64::from(uv[1])))
                    .collect(),
                r.triangles.clone(),
            ),
            None => (
                (0..span.vertices.len() as u32).collect(),
                scene.uvs[v0..span.vertices.end as usize].to_vec(),
                old_tris
                    .iter()
                    .map(|t| t.map(|v| v - span.vertices.start))
                    .collect(),
            ),
        };
        let positions: Vec<_> = xref
            .iter()
            .map(|&x| scene.positions[v0 + x as usize])
            .collect();
        out.normals.extend(
            xref.iter()
                .filter_map(|&x| scene.normals.get(v0 + x as usize)),
        );
        // Tangents follow their vertices through the split (`model.glb` copies a file's
        // TANGENT the same way): the material's normal texture, re-baked into the new layout,
        // keeps the frame it was made in.
        let made = relaid.contains_key(&k)
            && scene.materials[span.material as usize]
                .maps
                .normal
                .is_some()
            && tangents.generated.get(k).is_some_and(Option::is_some);
        out.tangents.extend(xref.iter().map(|&x| {
            let from = if made {
                &tangents.world
            } else {
                &scene.tangents
            };
            from.get(v0 + x as usize)
                .copied()
                .unwrap_or(glam::DVec4::ZERO)
        }));
        out.push_primitive(&positions, &uvs, &tris, span.material, span.source);
        if let Some(new) = out.primitives.last_mut() {
            new.world = span.world;
            new.tangents_made = made || span.tangents_made;
        }
    }
    if out.normals.len() != out.positions.len() {
        out.normals.clear();
        out.compute_missing_normals();
    }
    out
}

/// The material's base colour texture `tex`, read through the old UVs, on the new layout;
/// gutters take the colour of the charts beside them.
fn rebake_base(old: &Scene, new: &Scene, material: u32, side: u32, tex: &Texture) -> Texture {
    rebake_with(old, new, material, side, tex.sixteen_bit, |uv| {
        sample_bilinear(tex, uv)
    })
}

/// A `side`² texture on the new layout whose texels are `sample` at the old UVs of the same
/// surface points; gutters take the texels of the charts beside them.
fn rebake_with(
    old: &Scene,
    new: &Scene,
    material: u32,
    side: u32,
    sixteen_bit: bool,
    sample: impl Fn(DVec2) -> [u16; 4] + Sync,
) -> Texture {
    let scale = DVec2::splat(f64::from(side));
    let tris: Vec<usize> = (0..new.triangles.len())
        .filter(|&t| new.triangle_material[t] == material)
        .collect();
    let writes: Vec<(u32, [u16; 4])> = tris
        .par_iter()
        .flat_map_iter(|&t| {
            let old_uv = old.uv_corners(t);
            let mut out = Vec::new();
            let corners = new.uv_corners(t).map(|uv| uv * scale);
            rasterize(corners, side, side, u64::MAX, |texel, _, w| {
                let uv = old_uv[0] * w[0] + old_uv[1] * w[1] + old_uv[2] * w[2];
                out.push((texel, sample(uv)));
            });
            out
        })
        .collect();
    let mut texture = Texture::filled(side, side, [0.0, 0.0, 0.0, 1.0]);
    texture.sixteen_bit = sixteen_bit;
    let mut written = vec![false; side as usize * side as usize];
    for (texel, colour) in writes {
        texture.texels[texel as usize] = colour;
        written[texel as usize] = true;
    }
    // The new layout lies within the texture once, so the texels its triangles use are the
    // ones just written (no second rasterisation).
    pad(&mut texture, &written, &written);
    texture
}

/// The material's normal, occlusion, metallic-roughness and emissive textures, read through
/// the old UVs, on the new layout (raw values; the factors stay as they were).
fn rebake_maps(old: &Scene, new: &Scene, material: u32, side: u32) -> MaterialMaps {
    let m = &old.materials[material as usize].maps;
    // Each read through its slot's own UVs; on the new layout every slot reads alike.
    let again = |t: &Texture, slot: glam::DMat3| {
        rebake_with(old, new, material, side, t.sixteen_bit, |uv| {
            sample_bilinear_raw(t, slot.transform_point2(uv))
        })
    };
    let slots = m.slot_uv;
    MaterialMaps {
        normal: m.normal.as_ref().map(|(t, s)| (again(t, slots.normal), *s)),
        metallic_roughness: m
            .metallic_roughness
            .as_ref()
            .map(|t| again(t, slots.metallic_roughness)),
        occlusion: m
            .occlusion
            .as_ref()
            .map(|(t, s)| (again(t, slots.occlusion), *s)),
        emissive: m.emissive.as_ref().map(|t| again(t, slots.emissive)),
        slot_uv: crate::engine::scene::SlotTransforms::default(),
        ..m.clone()
    }
}

/// Bilinear sample of the raw texel values with repeat wrapping.
fn sample_bilinear_raw(tex: &Texture, uv: DVec2) -> [u16; 4] {
    let (w, h) = (i64::from(tex.width), i64::from(tex.height));
    let x = uv.x * w as f64 - 0.5;
    let y = uv.y * h as f64 - 0.5;
    let (x0, y0) = (x.floor(), y.floor());
    let (fx, fy) = (x - x0, y - y0);
    let at = |i: i64, j: i64| tex.texels[(j.rem_euclid(h) * w + i.rem_euclid(w)) as usize];
    let (i, j) = (x0 as i64, y0 as i64);
    let (a, b, c, d) = (at(i, j), at(i + 1, j), at(i, j + 1), at(i + 1, j + 1));
    std::array::from_fn(|k| {
        let top = f64::from(a[k]) + (f64::from(b[k]) - f64::from(a[k])) * fx;
        let bottom = f64::from(c[k]) + (f64::from(d[k]) - f64::from(c[k])) * fx;
        (top + (bottom - top) * fy).round() as u16
    })
}

/// Bilinear sample in linear light with repeat wrapping (glTF's default sampler).
pub fn sample_bilinear(tex: &Texture, uv: DVec2) -> [u16; 4] {
    let (w, h) = (i64::from(tex.width), i64::from(tex.height));
    let x = uv.x * w as f64 - 0.5;
    let y = uv.y * h as f64 - 0.5;
    let (x0, y0) = (x.floor(), y.floor());
    let (fx, fy) = ((x - x0) as f32, (y - y0) as f32);
    let at = |i: i64, j: i64| {
        let (i, j) = (i.rem_euclid(w), j.rem_euclid(h));
        decode_srgb16(tex.texels[(j * w + i) as usize])
    };
    let (i, j) = (x0 as i64, y0 as i64);
    let (a, b, c, d) = (at(i, j), at(i + 1, j), at(i, j + 1), at(i + 1, j + 1));
    let mut out = [0.0f32; 4];
    for k in 0..4 {
        let top = a[k] + (b[k] - a[k]) * fx;
        let bottom = c[k] + (d[k] - c[k]) * fx;
        out[k] = top + (bottom - top) * fy;
    }
    encode_srgb16(out)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::engine::texels::seam_padding::used_texels;
    use glam::DVec3;

    /// Two unit squares side by side in space, both mapped onto the whole texture (shared UVs).
    fn mirrored_squares() -> Scene {
        let mut scene = Scene {
            materials: vec![crate::engine::scene::Material {
                name: "shared".into(),
                base_color_factor: [1.0; 4],
                texture: Some(Texture {
                    width: 4,
                    height: 1,
                    texels: [[65535, 0, 0, 65535], [0, 0, 65535, 65535]]
                        .into_iter()
                        .flat_map(|c| [c, c])
                        .collect(),
                    sixteen_bit: false,
                }),
                maps: Default::default(),
            }],
            ..Default::default()
        };
        let uvs = [
            DVec2::new(0.0, 0.0),
            DVec2::new(1.0, 0.0),
            DVec2::new(1.0, 1.0),
            DVec2::new(0.0, 1.0),
        ];
        for x in [0.0, 2.0] {
            let p = [
                DVec3::new(x, 0.0, 0.0),
                DVec3::new(x + 1.0, 0.0, 0.0),
                DVec3::new(x + 1.0, 1.0, 0.0),
                DVec3::new(x, 1.0, 0.0),
            ];
            scene.push_mesh(&p, &uvs, &[[0, 1, 2], [0, 2, 3]], 0);
        }
        scene.compute_missing_normals();
        scene
    }

    #[test]
    fn new_layout_separates_shared_texels_and_keeps_the_colours() {
        let scene = mirrored_squares();
        let r = relayout(&scene, &[(0, 64)]).expect("relayout");
        let new = &r.scene;
        assert_eq!(new.triangles.len(), scene.triangles.len());
        // No texel of the new texture is covered by both squares.
        let mut owner = vec![u8::MAX; 64 * 64];
        let mut overlaps = 0;
        for t in 0..new.triangles.len() {
            let square = u8::from(t >= 2);
            let corners = new.uv_corners(t).map(|uv| uv * 64.0);
            rasterize(corners, 64, 64, u64::MAX, |texel, _, _| {
                let o = &mut owner[texel as usize];
                if *o != u8::MAX && *o != square {
                    overlaps += 1;
                }
                *o = square;
            });
        }
        assert_eq!(overlaps, 0);
        let covered = owner.iter().filter(|&&o| o != u8::MAX).count();
        assert!(covered > 64 * 64 / 4, "the squares cover {covered} texels");
        // Each new texel shows the old texture at the same surface point: the left half of each
        // square red, the right half blue (away from where bilinear sampling blends them).
        let tex = new.materials[0].texture.as_ref().expect("texture");
        let mut checked = 0;
        for t in 0..new.triangles.len() {
            let corners = new.uv_corners(t).map(|uv| uv * 64.0);
            let p = new.corners(t);
            rasterize(corners, 64, 64, u64::MAX, |texel, _, w| {
                let x = (p[0] * w[0] + p[1] * w[1] + p[2] * w[2]).x.rem_euclid(2.0);
                let c = tex.texels[texel as usize];
                if (0.15..0.35).contains(&x) {
                    assert!(c[0] > 60000 && c[2] < 5000, "{c:?} at x {x}");
                    checked += 1;
                } else if (0.65..0.85).contains(&x) {
                    assert!(c[2] > 60000 && c[0] < 5000, "{c:?} at x {x}");
                    checked += 1;
                }
            });
        }
        assert!(checked > 200);
    }

    #[test]
    fn textureless_material_keeps_its_factor_and_no_texture() {
        let mut scene = mirrored_squares();
        scene.materials[0].texture = None;
        scene.materials[0].base_color_factor = [0.5, 0.25, 1.0, 1.0];
        let r = relayout(&scene, &[(0, 32)]).expect("relayout");
        let m = &r.scene.materials[0];
        assert_eq!(m.base_color_factor, [0.5, 0.25, 1.0, 1.0]);
        assert!(m.texture.is_none(), "no texture of one colour is made");
        // The new layout is in place all the same: its texels are used once each.
        let used = used_texels(&r.scene, 0, 32, 32);
        assert!(used.iter().filter(|&&u| u).count() > 100);
        assert!(r.layouts[0].charts >= 1);
    }
}
