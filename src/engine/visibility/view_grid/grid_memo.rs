//! The view grids of the frames a scene's previews were baked at, kept for the bakes after
//! them: when the artist lets go of a decal, the full-detail bake at that spot finds the grid
//! of the last preview (the same frame: the grid does not depend on the detail), and the
//! previews of the decals not being dragged find theirs. Only previews leave grids here, so an
//! export keeps none.

use std::sync::{Arc, Mutex};

use super::ViewGrid;
use crate::engine::frame::Frame;

/// Most grids kept (the dragged decal's last one and the others' of a few-decal project), and
/// the most bytes they hold together (the newest is kept whatever its size).
const KEPT: usize = 4;
const KEPT_BYTES: usize = 32 << 20;

/// The grids of the last frames previewed, the newest first.
#[derive(Default)]
pub struct GridMemo {
    kept: Mutex<Vec<(Frame, Option<Arc<ViewGrid>>)>>,
}

impl GridMemo {
    /// The grid of `frame`: kept (then the newest), else `make`'s (then kept when `keep`).
    pub fn grid(
        &self,
        frame: &Frame,
        keep: bool,
        make: impl FnOnce() -> Option<Arc<ViewGrid>>,
    ) -> Option<Arc<ViewGrid>> {
        if let Ok(mut kept) = self.kept.lock()
            && let Some(k) = kept.iter().position(|(f, _)| f == frame)
        {
            // The newest first: the grids still asked for stay.
            let found = kept.remove(k);
            let grid = found.1.clone();
            kept.insert(0, found);
            return grid;
        }
        let grid = make();
        if keep && let Ok(mut kept) = self.kept.lock() {
            kept.retain(|(f, _)| f != frame);
            kept.insert(0, (*frame, grid.clone()));
            let mut bytes = 0;
            let mut count = 0;
            for (_, g) in kept.iter() {
                bytes += g.as_ref().map_or(0, |g| g.bytes());
                if count > 0 && (count == KEPT || bytes > KEPT_BYTES) {
                    break;
                }
                count += 1;
            }
            kept.truncate(count);
        }
        grid
    }

    /// How many grids are kept.
    #[cfg(test)]
    pub fn len(&self) -> usize {
        self.kept.lock().map_or(0, |k| k.len())
    }

    /// Whether none is.
    #[cfg(test)]
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }
}

#[cfg(test)]
mod tests {
    use glam::{DVec2, DVec3};

    use crate::engine::frame::{Frame, FrameSpec};
    use crate::engine::pipeline::{BakeControl, Detail, PreparedScene, sample_decal};
    use crate::engine::scene::{Material, Scene};

    /// Two layers of quads facing +z, the back one hidden behind the front one.
    fn layers() -> PreparedScene {
        let mut scene = Scene::default();
        scene.materials.push(Material {
            name: "layers".into(),
            base_color_factor: [1.0; 4],
            texture: None,
            maps: Default::default(),
        });
        for (z, v0) in [(0.0, 0.0), (-0.5, 0.5)] {
            let (mut positions, mut uvs, mut tris) = (Vec::new(), Vec::new(), Vec::new());
            for j in 0..=8 {
                for i in 0..=8 {
                    let (u, v) = (f64::from(i) / 8.0, f64::from(j) / 8.0);
                    positions.push(DVec3::new(2.0 * u - 1.0, 1.0 - 2.0 * v, z));
                    uvs.push(DVec2::new(u, v0 + 0.5 * v));
                }
            }
            for j in 0..8u32 {
                for i in 0..8u32 {
                    let a = j * 9 + i;
                    tris.push([a, a + 9, a + 1]);
                    tris.push([a + 1, a + 9, a + 10]);
                }
            }
            scene.push_mesh(&positions, &uvs, &tris, 0);
        }
        scene.compute_missing_normals();
        PreparedScene::new(scene)
    }

    fn frame(x: f64) -> Frame {
        Frame::new(&FrameSpec {
            center: [x, 0.0, 2.0],
            view: [0.0, 0.0, -1.0],
            up: [0.0, 1.0, 0.0],
            size: [1.2, 1.2],
        })
        .expect("frame")
    }

    #[test]
    fn a_full_bake_after_a_preview_of_its_frame_shares_its_grid_and_bakes_the_same() {
        let control = |detail| BakeControl {
            detail,
            ..BakeControl::full()
        };
        fn full<'a>(
            prepared: &'a PreparedScene,
            f: &Frame,
        ) -> crate::engine::pipeline::DecalSampling<'a> {
            sample_decal(prepared, f, 256, BakeControl::full()).expect("sampling")
        }
        let (prepared, fresh) = (layers(), layers());
        // Full bakes keep nothing (an export holds no grids).
        full(&prepared, &frame(0.1));
        assert!(prepared.view_grids.is_empty());
        sample_decal(&prepared, &frame(0.1), 256, control(Detail::Preview(64))).expect("preview");
        sample_decal(&prepared, &frame(0.2), 256, control(Detail::Preview(64))).expect("preview");
        assert_eq!(prepared.view_grids.len(), 2);
        let (kept, made) = (full(&prepared, &frame(0.1)), full(&fresh, &frame(0.1)));
        let kept_grid = prepared
            .view_grids
            .grid(&frame(0.1), false, || unreachable!());
        assert!(kept_grid.is_some(), "the preview's grid is the frame's");
        assert_eq!(kept.footprints.len(), 1);
        let (a, b) = (&kept.footprints[0], &made.footprints[0]);
        assert_eq!(a.lookup, b.lookup);
        assert!(a.samples.len() > 1000, "{} samples", a.samples.len());
        // Only the front layer is seen (its half of the texture).
        assert!(a.samples.iter().all(|s| s.texel < 256 * 128));
        for (s, t) in a.samples.iter().zip(&b.samples) {
            assert_eq!((s.texel, s.tri, s.point), (t.texel, t.tri, t.point));
        }
    }

    #[test]
    fn keeps_the_newest_grids_up_to_its_bounds() {
        let prepared = layers();
        let memo = super::GridMemo::default();
        let make = |f: &Frame| crate::engine::visibility::Visibility::grid_of(&prepared.bvh, f);
        for k in 0..12 {
            let f = frame(0.01 * f64::from(k));
            memo.grid(&f, true, || make(&f));
        }
        assert_eq!(memo.len(), super::KEPT);
        // The newest is kept, the oldest made again.
        let newest = frame(0.11);
        assert!(memo.grid(&newest, false, || unreachable!()).is_some());
        let mut made = false;
        let oldest = frame(0.0);
        memo.grid(&oldest, false, || {
            made = true;
            make(&oldest)
        });
        assert!(made);
        // A grid asked for again is the newest: two more frames later it is still kept.
        let again = frame(0.08);
        assert!(memo.grid(&again, false, || unreachable!()).is_some());
        for k in [20, 21] {
            let f = frame(0.01 * f64::from(k));
            memo.grid(&f, true, || make(&f));
        }
        assert!(memo.grid(&again, false, || unreachable!()).is_some());
    }
}
