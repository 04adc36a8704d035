//! Receivers (SPEC "Receivers"): the surfaces a decal may land on, by material, mesh or node
//! name. The others still hide what lies behind them (visibility is computed on the whole
//! scene) and keep their textures exactly as they were (their bakes are dropped).

use crate::engine::error::{Error, Result};
use crate::engine::pipeline::DecalBake;
use crate::engine::scene::{PrimitiveSpan, Scene};

/// Which triangles take a decal.
#[derive(Clone, Debug, PartialEq)]
pub struct Receivers {
    takes: Vec<bool>,
    /// Materials with at least one receiving triangle.
    materials: Vec<bool>,
}

impl Receivers {
    /// The triangles whose material, mesh or node is named in `names`; `None` for an empty list
    /// (every surface receives).
    ///
    /// # Errors
    /// [`Error::InvalidParameter`] naming `receivers` for a name that matches no material, mesh
    /// or node, with the names the model has.
    pub fn of(scene: &Scene, names: &[String]) -> Result<Option<Self>> {
        if names.is_empty() {
            return Ok(None);
        }
        let named = |n: &str| names.iter().any(|x| x == n);
        let materials: Vec<bool> = scene.materials.iter().map(|m| named(&m.name)).collect();
        let mut takes: Vec<bool> = scene
            .triangle_material
            .iter()
            .map(|&m| materials.get(m as usize).copied().unwrap_or(false))
            .collect();
        for span in &scene.primitives {
            let Some(src) = span.source else { continue };
            let part = |list: &[String], i: u32| list.get(i as usize).is_some_and(|n| named(n));
            if part(&scene.parts.meshes, src.mesh) || part(&scene.parts.nodes, src.node) {
                let range = span.triangles.start as usize..span.triangles.end as usize;
                takes
                    .get_mut(range)
                    .into_iter()
                    .flatten()
                    .for_each(|t| *t = true);
            }
        }
        let known = |n: &String| {
            scene.materials.iter().any(|m| &m.name == n)
                || scene.parts.meshes.contains(n)
                || scene.parts.nodes.contains(n)
        };
        if let Some(missing) = names.iter().find(|n| !known(n)) {
            return Err(Error::InvalidParameter {
                field: "receivers".into(),
                reason: format!(
                    "'{missing}' names no material, mesh or node of the model (it has {})",
                    part_list(scene)
                ),
            });
        }
        let mut receiving = vec![false; scene.materials.len()];
        for (&m, _) in scene
            .triangle_material
            .iter()
            .zip(&takes)
            .filter(|(_, t)| **t)
        {
            if let Some(r) = receiving.get_mut(m as usize) {
                *r = true;
            }
        }
        Ok(Some(Self {
            takes,
            materials: receiving,
        }))
    }

    /// Whether triangle `tri` takes the decal.
    pub fn takes(&self, tri: u32) -> bool {
        self.takes.get(tri as usize).copied().unwrap_or(false)
    }

    /// Leaves in `bake` only what lands on receivers: materials without a receiving triangle
    /// are dropped, and in the others the texels of other surfaces are no longer covered (nor
    /// counted in the error).
    pub fn apply(&self, bake: &mut DecalBake) {
        bake.materials.retain(|m| {
            self.materials
                .get(m.material as usize)
                .copied()
                .unwrap_or(false)
        });
        bake.unmapped
            .retain(|&m| self.materials.get(m as usize).copied().unwrap_or(false));
        for m in &mut bake.materials {
            for (k, s) in m.footprint.samples.iter().enumerate() {
                if !self.takes(s.tri) {
                    m.covered[k] = false;
                }
            }
            m.recount();
        }
    }
}

/// The name a part of the scene goes by in a receivers list: its mesh's, else its node's, else
/// (for files that name neither) its material's.
fn span_part<'a>(scene: &'a Scene, span: &PrimitiveSpan) -> Option<&'a str> {
    let named = |list: &'a [String], i: u32| {
        list.get(i as usize)
            .map(String::as_str)
            .filter(|n| !n.is_empty())
    };
    let by_source = span.source.and_then(|src| {
        named(&scene.parts.meshes, src.mesh).or_else(|| named(&scene.parts.nodes, src.node))
    });
    by_source.or_else(|| {
        scene
            .materials
            .get(span.material as usize)
            .map(|m| m.name.as_str())
    })
}

/// The scene's parts as a receivers list names them (see [`part_of`]), in file order, each once:
/// what the editor offers a checkbox for.
pub fn parts(scene: &Scene) -> Vec<String> {
    let mut out: Vec<String> = Vec::new();
    for span in &scene.primitives {
        if let Some(n) = span_part(scene, span)
            && !out.iter().any(|o| o == n)
        {
            out.push(n.to_owned());
        }
    }
    out
}

/// The part triangle `tri` belongs to: its mesh's name, else its node's, else its material's.
pub fn part_of(scene: &Scene, tri: u32) -> Option<&str> {
    let span = scene
        .primitives
        .iter()
        .find(|s| s.triangles.contains(&tri))?;
    span_part(scene, span)
}

/// The model's material, mesh and node names, for an error message (at most a dozen).
fn part_list(scene: &Scene) -> String {
    let mut names: Vec<String> = Vec::new();
    let lists = [
        (
            "material",
            scene
                .materials
                .iter()
                .map(|m| m.name.clone())
                .collect::<Vec<_>>(),
        ),
        ("mesh", scene.parts.meshes.clone()),
        ("node", scene.parts.nodes.clone()),
    ];
    for (kind, list) in lists {
        for n in list.into_iter().filter(|n| !n.is_empty()) {
            let entry = format!("{kind} '{n}'");
            if !names.contains(&entry) {
                names.push(entry);
            }
        }
    }
    let more = names.len().saturating_sub(12);
    names.truncate(12);
    let mut s = names.join(", ");
    if more > 0 {
        s.push_str(&format!(" and {more} more"));
    }
    if s.is_empty() {
        s = "no names".into();
    }
    s
}
