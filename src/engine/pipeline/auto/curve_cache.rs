//! The guiding curves of the lines measured so far on one sampling, and the texels each holds:
//! a round of refinement adds a few lines to a network of many, and only those need plane
//! sections and rasterising.

use std::collections::HashMap;

use rayon::prelude::*;

use crate::engine::frame::Frame;
use crate::engine::network::guiding_curves::GuidingCurve;
use crate::engine::network::{Network, NetworkLine};
use crate::engine::pipeline::{DecalSampling, PreparedScene, sampled_line_curves};
use crate::engine::warp::curve_texels;

/// A line as a key: its axis and the bits of its value and extent.
type LineKey = (usize, u64, u64, u64);

fn key(line: &NetworkLine) -> LineKey {
    (
        line.axis,
        line.value.to_bits(),
        line.range[0].to_bits(),
        line.range[1].to_bits(),
    )
}

/// Curves per line, for one sampling (its visibility decides what the curves keep): a new
/// sampling takes a new cache.
#[derive(Default)]
pub(super) struct CurveCache {
    lines: HashMap<LineKey, LineCurves>,
}

/// One line's curves and, per footprint, the samples they hold.
struct LineCurves {
    curves: Vec<GuidingCurve>,
    texels: Vec<Vec<u32>>,
}

impl CurveCache {
    /// The guiding curves of `network` on `sampling` and, per footprint, per sample, whether
    /// one of them holds it; only the lines not seen before are sectioned and rasterised.
    pub(super) fn curves(
        &mut self,
        prepared: &PreparedScene,
        sampling: &DecalSampling<'_>,
        frame: &Frame,
        network: &Network,
    ) -> (Vec<GuidingCurve>, Vec<Vec<bool>>) {
        let lines = network.lines();
        let missing: Vec<NetworkLine> = lines
            .iter()
            .filter(|l| !self.lines.contains_key(&key(l)))
            .copied()
            .collect();
        if !missing.is_empty() {
            let found: Vec<LineCurves> = sampled_line_curves(prepared, sampling, frame, &missing)
                .into_par_iter()
                .map(|curves| LineCurves {
                    texels: sampling
                        .footprints
                        .iter()
                        .map(|fp| curve_texels(fp, &curves))
                        .collect(),
                    curves,
                })
                .collect();
            for (line, found) in missing.iter().zip(found) {
                self.lines.insert(key(line), found);
            }
        }
        let known: Vec<&LineCurves> = lines
            .iter()
            .filter_map(|l| self.lines.get(&key(l)))
            .collect();
        let curves = known.iter().flat_map(|l| &l.curves).cloned().collect();
        let held = sampling
            .footprints
            .iter()
            .enumerate()
            .map(|(k, fp)| {
                let mut fixed = vec![false; fp.samples.len()];
                for t in known.iter().flat_map(|l| &l.texels[k]) {
                    fixed[*t as usize] = true;
                }
                fixed
            })
            .collect();
        (curves, held)
    }
}
