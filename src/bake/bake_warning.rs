//! What a project bake tells the user without failing, typed so that each front end words it.

use crate::engine::warning::Warning;

/// A warning of a project bake.
#[derive(Clone, Debug, PartialEq)]
pub enum BakeWarning {
    /// A warning of the core (the import, a decal on a material).
    Engine(Warning),
    /// `unique_layout[index]` names a material the model does not have: left out.
    LayoutMaterialMissing {
        /// Its place in the project's `unique_layout`.
        index: usize,
        /// The name asked for.
        name: String,
        /// The model's materials.
        known: Vec<String>,
    },
    /// A decal left out of the bake (its image cannot be read); the others are baked.
    DecalLeftOut {
        /// Its index in the project.
        project_index: usize,
        /// Its name.
        name: String,
        /// Why.
        reason: String,
    },
    /// A material under the decal that it cannot decorate: its UVs there tile the texture too
    /// many times or collapse to no texel.
    MaterialUndecorated {
        /// The material's name.
        material: String,
    },
}

impl BakeWarning {
    /// The sentence, with `unique_layout` (how the front end asks for a unique layout, for
    /// example ` (--unique-layout)`) where the remedy is one.
    pub fn describe(&self, unique_layout: &str) -> String {
        match self {
            BakeWarning::Engine(w) => w.describe(unique_layout),
            BakeWarning::LayoutMaterialMissing { index, name, known } => format!(
                "unique_layout[{index}]: the model has no material '{name}' (it has: {}); left out",
                known.join(", ")
            ),
            BakeWarning::DecalLeftOut {
                project_index,
                name,
                reason,
            } => format!("decals[{project_index}] ('{name}') left out: {reason}"),
            BakeWarning::MaterialUndecorated { material } => format!(
                "material '{material}' under the decal is not decorated: its texture coordinates there tile the texture too many times or collapse to no texel; give it a unique layout{unique_layout}"
            ),
        }
    }
}

impl std::fmt::Display for BakeWarning {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.describe(""))
    }
}
