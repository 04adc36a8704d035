//! The search's warp carried onto the bake's textures: the first solve there starts from it
//! rather than from an affine map (on a smooth surface the two maps differ by little more than
//! what the finer texels show).

use super::super::DecalSampling;
use crate::engine::footprint::NONE;
use crate::engine::warp::WarpMap;

/// Per footprint of `full`: each sample's exact frame coordinates moved by the search warp's
/// offset from the exact map at the search texel over it (same chart and tile), or `None`.
/// `search_warps` are per footprint of `search`. The maps carry no solve statistics.
pub(super) fn carried_start(
    search: &DecalSampling<'_>,
    search_warps: &[WarpMap],
    full: &DecalSampling<'_>,
) -> Vec<WarpMap> {
    full.footprints
        .iter()
        .map(|fp| {
            let found = search
                .footprints
                .iter()
                .zip(search_warps)
                .find(|(s, _)| s.material == fp.material);
            let rs = match found {
                None => vec![None; fp.samples.len()],
                Some((coarse, warp)) => {
                    // Texel (i, j) of the full texture lies in texel (i·w/W, j·h/H) of the search's.
                    let scale = |v: u32, from: u32, to: u32| {
                        (u64::from(v) * u64::from(to) / u64::from(from.max(1))) as u32
                    };
                    fp.samples
                        .iter()
                        .map(|s| {
                            let (i, j) = fp.texel_xy(s.texel);
                            let ci = scale(i, fp.width, coarse.width);
                            let cj = scale(j, fp.height, coarse.height);
                            let k = coarse.lookup.at(ci, cj);
                            let c = coarse.samples.get(k as usize).filter(|_| k != NONE)?;
                            if c.chart != s.chart || c.tile != s.tile {
                                return None;
                            }
                            let rs = (*warp.rs.get(k as usize)?)?;
                            Some(s.exact + (rs - c.exact))
                        })
                        .collect()
                }
            };
            WarpMap {
                rs,
                constrained: 0,
                held: 0,
                stats: Default::default(),
            }
        })
        .collect()
}
