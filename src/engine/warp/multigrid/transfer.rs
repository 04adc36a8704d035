//! Moving vectors between a level and the next coarser one from grid positions alone, with no
//! stored weights: restriction (Pᵀ) gathers each coarse unknown's 4×4 fine children,
//! prolongation (P) adds each fine unknown's four bilinear parents (see
//! [`super::galerkin::parents_of`]).

use super::GridFrame;

/// Weights of a coarse node X's fine children 2X − 1 … 2X + 2 along one axis.
const CHILD_WEIGHTS: [f64; 4] = [0.25, 0.75, 0.75, 0.25];

/// A run of unknowns at consecutive grid indices: the first one's slot and grid position, and
/// the count.
#[derive(Clone, Copy, Debug)]
pub(super) struct Run {
    pub(super) slot: usize,
    pub(super) pos: [i32; 2],
    pub(super) len: usize,
}

/// Runs of consecutive grid indices in increasing `slots`: (first, count).
pub(super) fn consecutive_runs(slots: &[u32]) -> Vec<(u32, u32)> {
    let mut runs: Vec<(u32, u32)> = Vec::new();
    for (k, &g) in slots.iter().enumerate() {
        match runs.last_mut() {
            Some((first, count)) if slots[(*first + *count - 1) as usize] + 1 == g => *count += 1,
            _ => runs.push((k as u32, 1)),
        }
    }
    runs
}

/// `coarse[c] = Σ_children w · fine[child]` at each coarse unknown (the runs `coarse_runs`),
/// from `fine` on the grid `fine_frame` (zero off its unknowns).
pub(super) fn restrict(
    fine_frame: GridFrame,
    fine: &[f64],
    coarse_runs: &[Run],
    coarse: &mut [f64],
) {
    let (fw, fh) = (fine_frame.width as i64, fine_frame.height as i64);
    for run in coarse_runs {
        // The first child of the run's first unknown, in the fine frame's rows and columns.
        let fx = i64::from(2 * run.pos[0] - 1 - fine_frame.origin[0]);
        let fy = i64::from(2 * run.pos[1] - 1 - fine_frame.origin[1]);
        let span = 2 * run.len as i64 + 2;
        let out = &mut coarse[run.slot..run.slot + run.len];
        if fx >= 0 && fy >= 0 && fx + span <= fw && fy + 4 <= fh {
            let row = |b: i64| {
                let start = ((fy + b) * fw + fx) as usize;
                &fine[start..start + span as usize]
            };
            let rows = [row(0), row(1), row(2), row(3)];
            for (j, o) in out.iter_mut().enumerate() {
                let mut sum = 0.0;
                for (r, wy) in rows.iter().zip(CHILD_WEIGHTS) {
                    let v = &r[2 * j..2 * j + 4];
                    sum += wy * ((0.25 * v[0] + 0.75 * v[1]) + (0.75 * v[2] + 0.25 * v[3]));
                }
                *o = sum;
            }
        } else {
            // Children past the fine frame's edge are no unknowns: they add nothing.
            for (j, o) in out.iter_mut().enumerate() {
                let mut sum = 0.0;
                for (b, wy) in CHILD_WEIGHTS.iter().enumerate() {
                    for (a, wx) in CHILD_WEIGHTS.iter().enumerate() {
                        let (x, y) = (fx + 2 * j as i64 + a as i64, fy + b as i64);
                        if (0..fw).contains(&x) && (0..fh).contains(&y) {
                            sum += wy * wx * fine[(y * fw + x) as usize];
                        }
                    }
                }
                *o = sum;
            }
        }
    }
}

/// Bilinear place of fine coordinate `p` among the coarse nodes: the lower parent and the
/// weight of the upper one.
#[inline]
fn parent(p: i32) -> (i32, f64) {
    (
        (p - 1).div_euclid(2),
        if p.rem_euclid(2) == 1 { 0.25 } else { 0.75 },
    )
}

/// `fine[f] += Σ_parents w · coarse[parent]` at each fine unknown (the runs `fine_runs`), from
/// `coarse` on the grid `coarse_frame` (which holds every parent).
pub(super) fn prolong_add(
    coarse_frame: GridFrame,
    coarse: &[f64],
    fine_runs: &[Run],
    fine: &mut [f64],
) {
    let cw = coarse_frame.width;
    for run in fine_runs {
        let (cy, ty) = parent(run.pos[1]);
        let row0 = (cy - coarse_frame.origin[1]) as usize * cw;
        let (lower, upper) = (&coarse[row0..row0 + cw], &coarse[row0 + cw..row0 + 2 * cw]);
        for (j, f) in fine[run.slot..run.slot + run.len].iter_mut().enumerate() {
            let (cx, tx) = parent(run.pos[0] + j as i32);
            let c = (cx - coarse_frame.origin[0]) as usize;
            let along = |row: &[f64]| (1.0 - tx) * row[c] + tx * row[c + 1];
            *f += (1.0 - ty) * along(lower) + ty * along(upper);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::super::galerkin::{PARENT_STEPS, parents_of};
    use super::*;

    /// An irregular set of fine unknowns (positions) on a frame with a two-node border, and
    /// the coarse frame holding all their parents (as the window operator lays it out).
    fn layout() -> (GridFrame, Vec<[i32; 2]>, GridFrame, Vec<[i32; 2]>) {
        let fine_frame = GridFrame {
            width: 40,
            height: 31,
            origin: [0, 0],
        };
        let fine: Vec<[i32; 2]> = (0..40 * 31)
            .map(|g| [g % 40, g / 40])
            .filter(|&[x, y]| {
                (2..38).contains(&x) && (2..29).contains(&y) && (x * 7 + y * 13) % 11 != 0
            })
            .collect();
        let mut coarse: Vec<[i32; 2]> = fine
            .iter()
            .flat_map(|&p| {
                let c = parents_of(p).0;
                PARENT_STEPS.map(|d| [c[0] + d[0], c[1] + d[1]])
            })
            .collect();
        coarse.sort_by_key(|p| (p[1], p[0]));
        coarse.dedup();
        let (lo, hi) = (coarse[0], coarse[coarse.len() - 1]);
        let lo_x = coarse.iter().map(|p| p[0]).min().unwrap_or(lo[0]);
        let hi_x = coarse.iter().map(|p| p[0]).max().unwrap_or(hi[0]);
        let coarse_frame = GridFrame {
            width: (hi_x - lo_x + 5) as usize,
            height: (hi[1] - lo[1] + 5) as usize,
            origin: [lo_x - 2, lo[1] - 2],
        };
        (fine_frame, fine, coarse_frame, coarse)
    }

    fn runs_at(frame: GridFrame, pos: &[[i32; 2]]) -> Vec<Run> {
        let slots: Vec<u32> = pos.iter().map(|&p| frame.slot(p) as u32).collect();
        consecutive_runs(&slots)
            .into_iter()
            .map(|(k, len)| Run {
                slot: slots[k as usize] as usize,
                pos: pos[k as usize],
                len: len as usize,
            })
            .collect()
    }

    #[test]
    fn transfers_match_the_bilinear_parents() {
        let (ff, fine, cf, coarse) = layout();
        let value = |p: [i32; 2]| (f64::from(p[0]) * 0.37).sin() + f64::from(p[1]) * 0.05;
        let mut fine_v = vec![0.0; ff.width * ff.height];
        for &p in &fine {
            fine_v[ff.slot(p)] = value(p);
        }
        let mut coarse_v = vec![0.0; cf.width * cf.height];
        for &p in &coarse {
            coarse_v[cf.slot(p)] = value([p[1], p[0]]);
        }
        // Pᵀ and P written out from each fine unknown's parents and weights.
        let (mut restricted, mut prolonged) = (vec![0.0; coarse_v.len()], vec![0.0; fine_v.len()]);
        for &p in &fine {
            let (c, w) = parents_of(p);
            for (d, w) in PARENT_STEPS.iter().zip(w) {
                let q = cf.slot([c[0] + d[0], c[1] + d[1]]);
                restricted[q] += w * fine_v[ff.slot(p)];
                prolonged[ff.slot(p)] += w * coarse_v[q];
            }
        }
        let mut gathered = vec![0.0; coarse_v.len()];
        restrict(ff, &fine_v, &runs_at(cf, &coarse), &mut gathered);
        let mut added = vec![0.0; fine_v.len()];
        prolong_add(cf, &coarse_v, &runs_at(ff, &fine), &mut added);
        let worst = |a: &[f64], b: &[f64]| {
            a.iter()
                .zip(b)
                .map(|(x, y)| (x - y).abs())
                .fold(0.0, f64::max)
        };
        assert!(worst(&gathered, &restricted) < 1e-12);
        assert!(worst(&added, &prolonged) < 1e-12);
        assert!(restricted.iter().filter(|&&v| v != 0.0).count() > 200);
    }
}
