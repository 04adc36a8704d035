//! The guiding curves of the lines measured so far on one sampling: a round of refinement adds
//! a few lines to a network of many, and only those need plane sections.

use std::collections::HashMap;

use super::super::frame::Frame;
use super::super::guiding_curves::GuidingCurve;
use super::super::network::{Network, NetworkLine};
use super::super::pipeline::{DecalSampling, PreparedScene, sampled_line_curves};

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
    lines: HashMap<LineKey, Vec<GuidingCurve>>,
}

impl CurveCache {
    /// The guiding curves of `network` on `sampling`, sectioning only the lines not seen before.
    pub(super) fn curves(
        &mut self,
        prepared: &PreparedScene,
        sampling: &DecalSampling<'_>,
        frame: &Frame,
        network: &Network,
    ) -> Vec<GuidingCurve> {
        let lines = network.lines();
        let missing: Vec<NetworkLine> = lines
            .iter()
            .filter(|l| !self.lines.contains_key(&key(l)))
            .copied()
            .collect();
        if !missing.is_empty() {
            let found = sampled_line_curves(prepared, sampling, frame, &missing);
            for (line, curves) in missing.iter().zip(found) {
                self.lines.insert(key(line), curves);
            }
        }
        lines
            .iter()
            .filter_map(|l| self.lines.get(&key(l)))
            .flatten()
            .cloned()
            .collect()
    }
}
