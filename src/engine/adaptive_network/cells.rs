//! Local refinement: the leaves of the network that miss the tolerance get lines of their own,
//! ending on the lines around them, or have their texels held where the surface is too faceted
//! for lines to help.

use glam::DVec2;

use super::super::frame::Frame;
use super::super::network::{Network, RefinedCell};
use super::Measure;
use super::length_profiles::LengthProfiles;

/// How a search grows the network.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(super) enum Growth {
    /// Whole lines across the frame while they lower the error, then cells.
    WholeLines,
    /// Cells only, from the frame's boundary on: lines where the error is.
    Cells,
}

/// Most refined cells a network may hold.
pub const MAX_CELLS: usize = 4096;

/// A leaf with at most this many texels (of the bake's textures) is held rather than split:
/// lines across it would hold about as many texels as it has.
const HOLD_TEXELS: u32 = 16;

/// A cell more than this many times longer (on the surface) one way than the other is cut
/// across its long side only.
const ELONGATED: f64 = 1.5;

/// A leaf erring more than this many times the target is cut twice over in one round (its
/// children too), saving a round where one cut could not be enough.
const FAR_OFF: f64 = 8.0;

/// A leaf cut last round whose error is still this fraction of its parent's is held when small:
/// the lines did not reach what errs there (a texel between nodes of the solve grid on a
/// crease; a smooth miss falls to a quarter per cut, a kink to a half).
const STUCK: f64 = 0.8;

/// The most texels (of the bake's textures) a leaf held for a cut in vain may have (larger ones
/// are cut again: one cut seldom reaches the worst texel of a large leaf).
const STUCK_HOLD_TEXELS: u32 = 64;

/// One round of local refinement: every leaf over `target` cut by lines of its own (where the
/// surface under it halves in length; across its long side only when it is elongated, else
/// both ways), or held when it has too few texels for lines to help or when its cut did not
/// lower its error (`before`: the measure of the network before the last round). `None` when
/// nothing is left to refine or the budget of cells is spent. `texel_weight`: texels of the
/// bake's textures per texel measured (more than 1 on reduced search textures).
pub(super) fn refined_locally(
    network: &Network,
    current: &Measure,
    before: Option<&Measure>,
    target: f64,
    profiles: &LengthProfiles,
    frame: &Frame,
    texel_weight: f64,
) -> Option<Network> {
    let mut next = network.clone();
    for (k, leaf) in current.leaves.leaves.iter().enumerate() {
        if leaf.held || current.leaf_max[k] <= target {
            continue;
        }
        let texels = f64::from(current.leaf_texels[k]) * texel_weight;
        if texels <= f64::from(STUCK_HOLD_TEXELS)
            && before.is_some_and(|b| cut_in_vain(leaf.cell, current.leaf_max[k], b))
        {
            next.cells.push(leaf.cell);
            continue;
        }
        let levels = if current.leaf_max[k] > FAR_OFF * target {
            2
        } else {
            1
        };
        cut_cell(&mut next.cells, leaf.cell, texels, levels, profiles, frame);
    }
    (next.cells.len() > network.cells.len() && next.cells.len() <= MAX_CELLS).then_some(next)
}

/// Whether `cell`, erring `max`, is a new leaf (cut from a leaf of `before`) whose error is not
/// much below its parent's.
fn cut_in_vain(cell: RefinedCell, max: f64, before: &Measure) -> bool {
    let centre = DVec2::new(0.5 * (cell.r[0] + cell.r[1]), 0.5 * (cell.s[0] + cell.s[1]));
    let parent = before.leaves.locate(centre);
    before.leaves.leaves[parent].cell != cell && max >= STUCK * before.leaf_max[parent]
}

/// Pushes `c` cut (or held, with `texels` or fewer), then its children cut `levels − 1` more
/// times (their texels estimated as an even share).
fn cut_cell(
    cells: &mut Vec<RefinedCell>,
    c: RefinedCell,
    texels: f64,
    levels: u32,
    profiles: &LengthProfiles,
    frame: &Frame,
) {
    if texels <= f64::from(HOLD_TEXELS) {
        cells.push(c);
        return;
    }
    let extent = |profile: &[f64], range: [f64; 2]| {
        LengthProfiles::length_at(profile, range[1]) - LengthProfiles::length_at(profile, range[0])
    };
    let along_r = extent(&profiles.r, c.r) * frame.width;
    let along_s = extent(&profiles.s, c.s) * frame.height;
    let r_line = (along_r * ELONGATED >= along_s)
        .then(|| LengthProfiles::split(&profiles.r, c.r[0], c.r[1]));
    let s_line = (along_s * ELONGATED >= along_r)
        .then(|| LengthProfiles::split(&profiles.s, c.s[0], c.s[1]));
    let cut = RefinedCell {
        r_line,
        s_line,
        ..c
    };
    cells.push(cut);
    if levels > 1 {
        let children = cut.children();
        let share = texels / children.len() as f64;
        for child in children {
            cut_cell(cells, child, share, levels - 1, profiles, frame);
        }
    }
}
