//! What the search keeps of the sampling it measures on, made once and reused by every measure
//! there: the curves of the lines seen, the networks measured from no start, the texels the
//! decal's limits keep. A new sampling starts a new memo.

use super::super::decal_limits::{self, DecalLimits};
use super::super::frame::Frame;
use super::super::network::Network;
use super::super::pipeline::{DecalSampling, PreparedScene};
use super::Measure;
use super::curve_cache::CurveCache;

/// The memo of one sampling.
pub(super) struct SamplingMemo {
    /// Texels of the bake's textures per texel of this sampling.
    pub(super) texel_weight: f64,
    /// The curves of the lines measured.
    pub(super) curves: CurveCache,
    /// The networks measured from no start, where kept (the search textures, on which both
    /// growths start from the frame's boundary).
    cold: Option<Vec<(Network, Measure)>>,
    /// Per footprint, per sample: whether the decal's limits keep it (`None`: not made yet).
    kept: Option<Vec<Vec<bool>>>,
}

impl SamplingMemo {
    /// A memo for a sampling whose texels each stand for `texel_weight` of the bake's; with
    /// `keep_cold`, measures from no start are kept for reuse.
    pub(super) fn new(texel_weight: f64, keep_cold: bool) -> Self {
        Self {
            texel_weight,
            curves: CurveCache::default(),
            cold: keep_cold.then(Vec::new),
            kept: None,
        }
    }

    /// The measure of `network` from no start, if one was kept.
    pub(super) fn cold(&self, network: &Network) -> Option<&Measure> {
        let cold = self.cold.as_ref()?;
        cold.iter().find(|(n, _)| n == network).map(|(_, m)| m)
    }

    /// Keeps a measure of `network` made from no start, where this memo keeps them.
    pub(super) fn keep_cold(&mut self, network: &Network, m: &Measure) {
        if let Some(cold) = self.cold.as_mut() {
            cold.push((network.clone(), m.clone()));
        }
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
