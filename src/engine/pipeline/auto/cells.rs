//! Local refinement: the leaves of the network that miss the tolerance get lines of their own,
//! ending on the lines around them, or have their texels held where the surface is too faceted
//! for lines to help.

use glam::DVec2;

use super::Measure;
use super::length_profiles::LengthProfiles;
use crate::engine::frame::Frame;
use crate::engine::network::{Network, RefinedCell};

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

/// When the leaves that still miss hold this many texels (of the bake's textures) or fewer in
/// all, they are all held at once: the last misses of a faceted surface fall by a third or less
/// per cut (a crease between triangles is no smoother in a smaller cell), so cutting them costs
/// a round of full warps each time for a few texels that end up held anyway.
const FEW_TEXELS: f64 = 4096.0;

/// One round of local refinement: every leaf over `target` cut by lines of its own (where the
/// surface under it halves in length; across its long side only when it is elongated, else
/// both ways), or held when it has too few texels for lines to help or when its cut did not
/// lower its error (`before`: the measure of the network before the last round); all of them
/// held when they are few ([`FEW_TEXELS`]). `None` when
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
    let missing = |k: usize| !current.leaves.leaves[k].held && current.leaf_max[k] > target;
    let texels_of = |k: usize| f64::from(current.leaf_texels[k]) * texel_weight;
    let few = (0..current.leaves.leaves.len())
        .filter(|&k| missing(k))
        .map(texels_of)
        .sum::<f64>()
        <= FEW_TEXELS;
    for (k, leaf) in current.leaves.leaves.iter().enumerate() {
        if !missing(k) {
            continue;
        }
        let texels = texels_of(k);
        if few {
            next.cells.push(leaf.cell);
            continue;
        }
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

#[cfg(test)]
mod tests {
    use super::super::leaves::Leaves;
    use super::super::length_profiles::PROFILE_BINS;
    use super::*;
    use crate::engine::frame::FrameSpec;

    /// A measure of `network` with the given per-leaf errors and texel counts.
    fn measured(network: &Network, leaf_max: Vec<f64>, leaf_texels: Vec<u32>) -> Measure {
        Measure {
            max: leaf_max.iter().copied().fold(0.0, f64::max),
            band_r: vec![0.0; network.r_lines.len() - 1],
            band_s: vec![0.0; network.s_lines.len() - 1],
            leaves: Leaves::new(network),
            leaf_max,
            leaf_texels,
            warped: Default::default(),
        }
    }

    #[test]
    fn a_small_leaf_whose_cut_did_not_lower_its_error_is_held() {
        let frame = Frame::new(&FrameSpec {
            center: [0.0, 0.0, 0.0],
            view: [0.0, 0.0, -1.0],
            up: [0.0, 1.0, 0.0],
            size: [1.0, 1.0],
        })
        .expect("frame");
        let flat: Vec<f64> = (0..=PROFILE_BINS)
            .map(|i| i as f64 / PROFILE_BINS as f64)
            .collect();
        let profiles = LengthProfiles {
            r: flat.clone(),
            s: flat,
        };
        let whole = Network::uniform(2, 2).expect("network");
        let before = measured(&whole, vec![1e-2], vec![160]);
        let mut cut = whole.clone();
        cut.cells.push(RefinedCell {
            r_line: Some(0.5),
            s_line: Some(0.5),
            ..RefinedCell::leaf([0.0, 1.0], [0.0, 1.0])
        });
        // Children by s then r: the first kept 90% of its parent's error, the second (a large
        // one) fell to 30%, the others meet the target.
        let now = measured(&cut, vec![9e-3, 3e-3, 1e-4, 1e-4], vec![40, 5000, 40, 40]);
        let refine = |weight| {
            refined_locally(&cut, &now, Some(&before), 1e-3, &profiles, &frame, weight)
                .expect("refined")
        };
        let next = refine(1.0);
        let added = &next.cells[cut.cells.len()..];
        assert_eq!(added.len(), 2);
        assert!(added[0].is_held(), "cut in vain: held");
        assert_eq!(added[0].r, [0.0, 0.5]);
        assert!(!added[1].is_held(), "its error fell: cut again");
        // Measured on textures 4× smaller a side, the same leaf stands for 640 texels: too many
        // to hold, so it is cut again.
        let next = refine(16.0);
        assert!(next.cells[cut.cells.len()..].iter().all(|c| !c.is_held()));
        // Without a measure before, nothing is known to be in vain: the leaf is cut (twice over,
        // 9× the target; its grandchildren of 10 texels each are then held).
        let next =
            refined_locally(&cut, &now, None, 1e-3, &profiles, &frame, 1.0).expect("refined");
        let first = next.cells[cut.cells.len()];
        assert_eq!(first.r, [0.0, 0.5]);
        assert!(!first.is_held());
        // Few texels missing in all: every leaf that misses is held at once.
        let few = measured(&cut, vec![9e-3, 3e-3, 1e-4, 1e-4], vec![40; 4]);
        let next =
            refined_locally(&cut, &few, None, 1e-3, &profiles, &frame, 1.0).expect("refined");
        let added = &next.cells[cut.cells.len()..];
        assert_eq!(added.len(), 2);
        assert!(added.iter().all(RefinedCell::is_held));
    }
}
