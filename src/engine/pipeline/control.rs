//! How a bake is asked for: the method that finds the texels' frame coordinates, the detail it
//! samples at, and what it runs under (cancellation and the stage it tells the people waiting).

use serde::{Deserialize, Serialize};

use crate::engine::error::{Error, Result};
use crate::engine::warp::WarpOptions;
use crate::engine::warp::biharmonic::SolveOptions;

/// How the frame coordinates of texels are found.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Method {
    /// The paper's biharmonic grid-distortion warp of the guiding curves.
    #[default]
    Warp,
    /// Per texel, its 3D point projected into the frame (the reference).
    Exact,
    /// No pre-warp: the decal placed in parameter space by the best affine map (a UV-space
    /// decal, the baseline the paper improves on).
    Naive,
}

impl std::str::FromStr for Method {
    type Err = Error;

    /// Parses `warp`, `exact` or `naive` (the names of [`Method::name`]).
    fn from_str(text: &str) -> Result<Self> {
        Self::ALL
            .into_iter()
            .find(|m| m.name() == text.trim())
            .ok_or_else(|| Error::InvalidParameter {
                field: "method".into(),
                reason: format!("'{text}' is not one of warp, exact or naive"),
            })
    }
}

impl std::fmt::Display for Method {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

impl Method {
    /// Every method, in the order menus list them.
    pub const ALL: [Method; 3] = [Method::Warp, Method::Exact, Method::Naive];

    /// The name used on the command line and in reports.
    pub fn name(self) -> &'static str {
        match self {
            Method::Warp => "warp",
            Method::Exact => "exact",
            Method::Naive => "naive",
        }
    }
}

/// How finely a bake samples the textures.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub enum Detail {
    /// Every texel of every texture (exports, the editor at rest).
    #[default]
    Full,
    /// Textures reduced by a power of two to at most this many texels a side, and coarser
    /// visibility maps: the editor's live preview while the user drags.
    Preview(u32),
}

impl Detail {
    /// The factor a `w`×`h` texture is reduced by a side (1 at full detail).
    pub fn reduction(self, w: u32, h: u32) -> u32 {
        match self {
            Detail::Full => 1,
            Detail::Preview(side) => {
                let mut f = 1u32;
                while w.max(h).div_ceil(f) > side.max(1) && f < 1 << 16 {
                    f *= 2;
                }
                f
            }
        }
    }

    /// The warp's solve: a coarser grid and a looser tolerance for the preview (its error is
    /// still measured and shown).
    pub fn warp_options(self) -> WarpOptions {
        match self {
            Detail::Full => WarpOptions::default(),
            Detail::Preview(_) => WarpOptions {
                solve: SolveOptions {
                    tolerance: PREVIEW_TOLERANCE,
                    ..SolveOptions::default()
                },
                max_solve_nodes: PREVIEW_SOLVE_NODES,
                ..WarpOptions::default()
            },
        }
    }

    pub(super) fn visibility_map_size(self) -> usize {
        match self {
            Detail::Full => crate::engine::visibility::MAP_SIZE,
            Detail::Preview(side) => (side as usize).min(crate::engine::visibility::MAP_SIZE),
        }
    }
}

/// The preview's solver tolerance (full bakes: 1e-6).
const PREVIEW_TOLERANCE: f64 = 1e-4;
/// The preview's solve grid, nodes a side at most.
const PREVIEW_SOLVE_NODES: u32 = 96;

/// What a bake runs under beyond the decal: its detail and a question asked between stages,
/// "has this bake been replaced?", that stops it with [`Error::Cancelled`].
#[derive(Clone, Copy)]
pub struct BakeControl<'a> {
    /// Texture sampling.
    pub detail: Detail,
    /// True once the bake's result is no longer wanted.
    pub cancelled: &'a (dyn Fn() -> bool + Sync),
    /// Told the stage a bake enters, for the people waiting.
    pub progress: &'a (dyn Fn(&Stage<'_>) + Sync),
}

impl BakeControl<'_> {
    /// A full-detail bake that runs to the end.
    pub fn full() -> BakeControl<'static> {
        BakeControl {
            detail: Detail::Full,
            cancelled: &|| false,
            progress: &|_| {},
        }
    }

    /// Says which stage the bake enters.
    pub fn report(&self, stage: &Stage<'_>) {
        (self.progress)(stage);
    }

    /// [`Error::Cancelled`] once the bake is no longer wanted.
    ///
    /// # Errors
    /// [`Error::Cancelled`].
    pub fn check(&self) -> Result<()> {
        if (self.cancelled)() {
            Err(Error::Cancelled)
        } else {
            Ok(())
        }
    }
}

/// The stage a bake enters, as the people waiting are told it (its `Display`) and as the share
/// of the bake done is judged.
#[derive(Clone, Debug, PartialEq)]
pub enum Stage<'a> {
    /// Which texels the frame sees: the footprint and the visibility rule.
    Visibility,
    /// `network: auto` measuring a network: its label and its error over the tolerance.
    ChoosingNetwork {
        /// The network measured (`3x43` ...).
        network: String,
        /// Its largest error as a multiple of the tolerance.
        over_tolerance: f64,
    },
    /// The network's guiding curves: plane sections.
    GuidingCurves,
    /// The warp solve.
    Warp,
    /// The per-texel projection of the exact and naive methods.
    Projection,
    /// One decal's stage in a bake of several.
    Decal {
        /// Which decal, from 0, in the order they bake.
        index: usize,
        /// How many decals the bake holds.
        count: usize,
        /// The decal's name.
        name: &'a str,
        /// The decal's own stage.
        stage: &'a Stage<'a>,
    },
    /// The decals composited into the textures.
    Compositing,
}

impl Stage<'_> {
    /// About how far into its bake the stage begins, 0 to 1.
    pub fn share(&self) -> f64 {
        match self {
            Stage::Visibility => 0.0,
            // The network search comes before the final curves and warp.
            Stage::ChoosingNetwork { .. } => 0.3,
            Stage::GuidingCurves => 0.45,
            Stage::Warp | Stage::Projection => 0.55,
            Stage::Decal {
                index,
                count,
                stage,
                ..
            } => (*index as f64 + stage.share()) / (*count).max(1) as f64,
            Stage::Compositing => 0.9,
        }
    }
}

impl std::fmt::Display for Stage<'_> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Stage::Visibility => f.write_str("visibility"),
            Stage::ChoosingNetwork {
                network,
                over_tolerance,
            } => write!(
                f,
                "choosing the network ({network}, {over_tolerance:.1}× the tolerance)"
            ),
            Stage::GuidingCurves => f.write_str("guiding curves"),
            Stage::Warp => f.write_str("warp"),
            Stage::Projection => f.write_str("projection"),
            Stage::Decal {
                index,
                count,
                name,
                stage,
            } => write!(
                f,
                "{:.0}% · decal '{name}' ({} of {count}): {stage}",
                100.0 * self.share(),
                index + 1
            ),
            Stage::Compositing => f.write_str("compositing the textures"),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::Stage;

    #[test]
    fn a_decal_stage_reads_as_its_share_of_the_whole_bake() {
        let search = Stage::ChoosingNetwork {
            network: "3x43".into(),
            over_tolerance: 1.25,
        };
        let told = Stage::Decal {
            index: 1,
            count: 4,
            name: "emblem",
            stage: &search,
        };
        // (1 + 0.3) / 4 of the whole bake.
        assert!((told.share() - 0.325).abs() < 1e-12);
        assert_eq!(
            told.to_string(),
            "32% · decal 'emblem' (2 of 4): choosing the network (3x43, 1.2× the tolerance)"
        );
    }
}
