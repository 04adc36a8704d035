//! What the search keeps of the sampling it measures on, made once and reused by every measure
//! there: the curves of the lines seen and the texels they hold, the solve grids, the warps solved (by the ground the network's lines
//! cover), the texels the decal's limits keep. A new sampling starts a new memo.

use std::collections::HashMap;

use super::super::decal_limits::{self, DecalLimits};
use super::curve_cache::CurveCache;
use crate::engine::frame::Frame;
use crate::engine::network::Network;
use crate::engine::pipeline::{DecalSampling, PreparedScene, Warped};
use crate::engine::warp::{WarpGrid, WarpOptions};

/// The memo of one sampling.
pub(super) struct SamplingMemo {
    /// Texels of the bake's textures per texel of this sampling.
    pub(super) texel_weight: f64,
    /// The curves of the lines measured.
    pub(super) curves: CurveCache,
    /// The warps solved, by the [`cover`] of their network, where kept (the search textures:
    /// both growths start from the frame's boundary, and the whole lines of one often lie
    /// where the cells of the other put theirs).
    warped: Option<HashMap<Vec<u64>, Warped>>,
    /// Per footprint, per sample: whether the decal's limits keep it (`None`: not made yet).
    kept: Option<Vec<Vec<bool>>>,
    /// Per footprint, its solve grid (`None`: not made yet).
    grids: Option<Vec<WarpGrid>>,
}

impl SamplingMemo {
    /// A memo for a sampling whose texels each stand for `texel_weight` of the bake's; with
    /// `keep_warps`, the warps solved are kept for reuse.
    pub(super) fn new(texel_weight: f64, keep_warps: bool) -> Self {
        Self {
            texel_weight,
            curves: CurveCache::default(),
            warped: keep_warps.then(HashMap::new),
            kept: None,
            grids: None,
        }
    }

    /// A warp kept of a network covering what `network` does.
    pub(super) fn warped(&self, network: &Network) -> Option<&Warped> {
        self.warped.as_ref()?.get(&cover(network))
    }

    /// Keeps `warped`, the warp of `network`, where this memo keeps them.
    pub(super) fn keep_warped(&mut self, network: &Network, warped: &Warped) {
        if let Some(kept) = self.warped.as_mut() {
            kept.insert(cover(network), warped.clone());
        }
    }

    /// Per footprint of `sampling`, its solve grid for `options` (the same for every measure on
    /// one sampling), made on first use.
    pub(super) fn grids(
        &mut self,
        sampling: &DecalSampling<'_>,
        options: WarpOptions,
    ) -> &[WarpGrid] {
        self.grids.get_or_insert_with(|| {
            sampling
                .footprints
                .iter()
                .map(|fp| WarpGrid::new(fp, options))
                .collect()
        })
    }

    /// Per footprint, per sample of `sampling`: whether `limits` keep it (all where they are
    /// off), made on first use.
    pub(super) fn kept(
        &mut self,
        prepared: &PreparedScene,
        sampling: &DecalSampling<'_>,
        frame: &Frame,
        limits: &DecalLimits,
    ) -> &[Vec<bool>] {
        self.kept.get_or_insert_with(|| {
            let first = (!limits.is_off())
                .then(|| decal_limits::first_depth(prepared, frame, &sampling.footprints));
            sampling
                .footprints
                .iter()
                .map(|fp| {
                    fp.samples
                        .iter()
                        .map(|s| {
                            first.is_none_or(|first| {
                                decal_limits::sample_weight(limits, prepared, frame, first, s) > 0.0
                            })
                        })
                        .collect()
                })
                .collect()
        })
    }
}

/// What a network's warp holds, as a key: per axis and value its lines' extents merged (a whole
/// line and the cell lines that continue one another cover the same ground), then its held
/// cells, all by their bits. Two networks of one cover differ only in how their lines are cut
/// into pieces.
pub(super) fn cover(network: &Network) -> Vec<u64> {
    let mut lines: Vec<(usize, u64, [f64; 2])> = network
        .lines()
        .iter()
        .map(|l| (l.axis, l.value.to_bits(), l.range))
        .collect();
    lines.sort_by(|a, b| (a.0, a.1).cmp(&(b.0, b.1)).then(a.2[0].total_cmp(&b.2[0])));
    let mut key = Vec::with_capacity(4 * lines.len());
    let mut open: Option<(usize, u64, [f64; 2])> = None;
    let close = |key: &mut Vec<u64>, (axis, value, range): (usize, u64, [f64; 2])| {
        key.extend([axis as u64, value, range[0].to_bits(), range[1].to_bits()]);
    };
    for line in lines {
        open = match open {
            Some(o) if (o.0, o.1) == (line.0, line.1) && line.2[0] <= o.2[1] => {
                Some((o.0, o.1, [o.2[0], o.2[1].max(line.2[1])]))
            }
            Some(o) => {
                close(&mut key, o);
                Some(line)
            }
            None => Some(line),
        };
    }
    if let Some(o) = open {
        close(&mut key, o);
    }
    let mut held: Vec<[u64; 4]> = network
        .held_cells()
        .map(|c| [c.r[0], c.r[1], c.s[0], c.s[1]].map(f64::to_bits))
        .collect();
    held.sort_unstable();
    key.push(u64::MAX);
    key.extend(held.into_iter().flatten());
    key
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::engine::network::RefinedCell;

    #[test]
    fn networks_whose_lines_cover_the_same_ground_share_a_cover() {
        // Whole lines at r = 0.25, 0.5 and s = 0.5 ...
        let whole = Network {
            r_lines: vec![0.0, 0.25, 0.5, 1.0],
            s_lines: vec![0.0, 0.5, 1.0],
            cells: Vec::new(),
        };
        // ... and the frame's cell cut at r = s = 0.5, its left children cut at r = 0.25: the
        // same lines, in pieces.
        let mut cells = Network::uniform(2, 2).expect("network");
        let frame_cell = RefinedCell {
            r_line: Some(0.5),
            s_line: Some(0.5),
            ..RefinedCell::leaf([0.0, 1.0], [0.0, 1.0])
        };
        cells.cells.push(frame_cell);
        for s in [[0.0, 0.5], [0.5, 1.0]] {
            cells.cells.push(RefinedCell {
                r_line: Some(0.25),
                ..RefinedCell::leaf([0.0, 0.5], s)
            });
        }
        assert_eq!(cover(&whole), cover(&cells));
        // One piece fewer leaves a gap; a held cell is more ground held.
        let mut gap = cells.clone();
        gap.cells.pop();
        assert_ne!(cover(&gap), cover(&whole));
        let mut held = cells.clone();
        held.cells.push(RefinedCell::leaf([0.5, 1.0], [0.0, 0.5]));
        assert_ne!(cover(&held), cover(&cells));
    }
}
