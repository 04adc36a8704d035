//! What a bake or an import tells the user without failing: typed, so each front end words
//! the remedy its own way (the command line names its flags, the editor its buttons).

/// A warning of the core.
#[derive(Clone, Debug, PartialEq)]
pub enum Warning {
    /// A primitive has no texture coordinates: decals need a unique layout there.
    NoTexcoords {
        /// The primitive, as `mesh 'name' primitive k`.
        primitive: String,
        /// The texture-coordinate set its base colour reads.
        set: u32,
    },
    /// A primitive drawn as points or lines: it was skipped.
    NotTriangles {
        /// The primitive.
        primitive: String,
        /// Its drawing mode.
        mode: String,
    },
    /// Texels under the decal that other surface uses too (mirrored, overlapping or tiled UVs).
    SharedTexels {
        /// Share of the covered texels.
        fraction: f64,
    },
    /// Triangles whose UVs tile the texture too many times to be decorated.
    TiledTriangles {
        /// How many.
        count: usize,
    },
    /// A buffer or image the model reads from a file outside its own folder.
    FileOutsideModel {
        /// Which (`buffers[0]`, `images[2]`).
        what: String,
        /// The URI as the model gives it.
        uri: String,
    },
    /// A material's channel texture reads another texture-coordinate set than its base colour.
    SlotReadsOtherSet {
        /// The material.
        material: String,
        /// The slot (`normal`, `occlusion` ...).
        slot: String,
        /// The set it reads.
        set: u32,
        /// The set the base colour reads.
        base_set: u32,
    },
    /// Part of the visible footprint the guiding curves do not reach.
    CurvesMissFootprint {
        /// Share of the visible footprint.
        fraction: f64,
    },
}

impl Warning {
    /// The sentence, with `unique_layout` (how the front end asks for a unique layout, for
    /// example ` (--unique-layout)`) where the remedy is one.
    pub fn describe(&self, unique_layout: &str) -> String {
        match self {
            Warning::NoTexcoords { primitive, set } => format!(
                "{primitive} has no texture coordinates (TEXCOORD_{set}): decals on it need a unique layout{unique_layout}"
            ),
            Warning::NotTriangles { primitive, mode } => {
                format!("{primitive} is drawn as {mode}, not triangles: skipped")
            }
            Warning::SharedTexels { fraction } => format!(
                "shared texels: {:.1}% of the texels under the decal are also used by other parts of the surface \
                 (mirrored, overlapping or tiled UVs), so the decal shows there too; a unique layout\
                 {unique_layout} gives it texels of its own",
                100.0 * fraction
            ),
            Warning::TiledTriangles { count } => format!(
                "{count} triangles under the frame tile their UVs over the texture more than four times and were left undecorated"
            ),
            Warning::FileOutsideModel { what, uri } => format!(
                "{what} reads '{uri}', a file outside the model's folder (check that you meant it: it is read, and embedded in model.glb)"
            ),
            Warning::SlotReadsOtherSet {
                material,
                slot,
                set,
                base_set,
            } => format!(
                "material '{material}': its {slot} texture reads TEXCOORD_{set} where its base colour reads TEXCOORD_{base_set}; decals reach it through the base colour's coordinates"
            ),
            Warning::CurvesMissFootprint { fraction } => format!(
                "{:.1}% of the visible footprint is not reached by the guiding curves: refine the network",
                100.0 * fraction
            ),
        }
    }
}

impl std::fmt::Display for Warning {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.describe(""))
    }
}
