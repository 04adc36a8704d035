//! Rasterisation of triangles into a texture's texel grid (SPEC: texel (i, j) has its center at
//! UV ((i+0.5)/W, (j+0.5)/H)). UVs outside [0,1] wrap, as the REPEAT sampling of glTF does.

use glam::DVec2;

/// Calls `f(texel_index, tile, barycentric)` for every texel center inside the triangle, with
/// the triangle's corners given in texel units (`uv * (W, H)`). Texels are wrapped into the grid;
/// `tile` says which repetition of the texture the unwrapped texel lies in.
/// Returns `false` without visiting anything when the triangle's bounding box spans more than
/// `max_texels` texels (a triangle tiled over the texture many times).
pub fn rasterize(
    corners_px: [DVec2; 3],
    width: u32,
    height: u32,
    max_texels: u64,
    f: impl FnMut(u32, [i32; 2], [f64; 3]),
) -> bool {
    match texel_rows(corners_px, max_texels) {
        Some(rows) => {
            rasterize_rows(corners_px, width, height, rows, f);
            true
        }
        None => false,
    }
}

/// The unwrapped texel rows `(first, last)` a triangle's centres may lie on (`first > last`
/// when it covers no texel centre), or `None` when its bounding box spans more than
/// `max_texels` texels.
pub fn texel_rows(corners_px: [DVec2; 3], max_texels: u64) -> Option<(i64, i64)> {
    if beyond_texel_range(corners_px) {
        return None;
    }
    let Some((i0, i1, j0, j1)) = texel_box(corners_px) else {
        return Some((0, -1));
    };
    if ((i1 - i0 + 1) as u64).saturating_mul((j1 - j0 + 1) as u64) > max_texels {
        return None;
    }
    Some((j0, j1))
}

/// Unwrapped texel coordinates past this magnitude are refused (2^40: a million repetitions of
/// a 16384² texture): their rows and columns would overflow the sums that walk them (UVs read
/// from misaligned bytes reach 1e38).
const MAX_TEXEL_COORD: f64 = (1u64 << 40) as f64;

/// Whether a corner lies past [`MAX_TEXEL_COORD`] (or is not a number).
fn beyond_texel_range(corners_px: [DVec2; 3]) -> bool {
    corners_px
        .iter()
        .any(|c| !(c.x.abs() <= MAX_TEXEL_COORD && c.y.abs() <= MAX_TEXEL_COORD))
}

/// The unwrapped texel columns and rows `(i0, i1, j0, j1)` (inclusive) whose centres lie in the
/// triangle's bounding box; `None` when none do or a corner is not finite.
pub fn texel_box(corners_px: [DVec2; 3]) -> Option<(i64, i64, i64, i64)> {
    let [a, b, c] = corners_px;
    let (lo, hi) = (a.min(b).min(c), a.max(b).max(c));
    if !(lo.is_finite() && hi.is_finite()) || beyond_texel_range(corners_px) {
        return None;
    }
    let (i0, i1) = ((lo.x - 0.5).ceil() as i64, (hi.x - 0.5).floor() as i64);
    let (j0, j1) = ((lo.y - 0.5).ceil() as i64, (hi.y - 0.5).floor() as i64);
    (i0 <= i1 && j0 <= j1).then_some((i0, i1, j0, j1))
}

/// Where a triangle (corners in texel units) lands on a `width × height` texture, unwrapped.
pub enum Landing {
    /// On no texel centre.
    Nowhere,
    /// Inside the texture, on the centres of columns `i0..=i1` and rows `j0..=j1` at most.
    Inside(u32, u32, u32, u32),
    /// Past its edge: its texels wrap in from the texture's other side.
    Wrapping,
}

/// Where the triangle with corners `corners_px` lands (see [`Landing`]).
pub fn landing(corners_px: [DVec2; 3], width: u32, height: u32) -> Landing {
    match texel_box(corners_px) {
        None => Landing::Nowhere,
        Some((i0, i1, j0, j1))
            if i0 >= 0 && j0 >= 0 && i1 < i64::from(width) && j1 < i64::from(height) =>
        {
            Landing::Inside(i0 as u32, i1 as u32, j0 as u32, j1 as u32)
        }
        Some(_) => Landing::Wrapping,
    }
}

/// As [`rasterize`] on the unwrapped rows `rows` (inclusive) only, with no size limit: rows of
/// one triangle visited in pieces visit each texel as one call would.
pub fn rasterize_rows(
    corners_px: [DVec2; 3],
    width: u32,
    height: u32,
    rows: (i64, i64),
    mut f: impl FnMut(u32, [i32; 2], [f64; 3]),
) {
    let Some((i0, i1, j0, j1)) = texel_box(corners_px) else {
        return;
    };
    let (j0, j1) = (j0.max(rows.0), j1.min(rows.1));
    if j1 < j0 {
        return;
    }
    let [a, b, c] = corners_px;
    let area = (b - a).perp_dot(c - a);
    if area.abs() < 1e-300 {
        return;
    }
    let inv = 1.0 / area;
    let (w, h) = (i64::from(width), i64::from(height));
    // A box a few texels wide has little outside the triangle to skip.
    let spans = (i1 - i0 >= NARROW_BOX).then(|| RowSpans::new(corners_px));
    for j in j0..=j1 {
        let y = j as f64 + 0.5;
        let tj = j.rem_euclid(h);
        let tile_y = j.div_euclid(h) as i32;
        let (first, last) = spans.as_ref().map_or((i0, i1), |s| s.at(y, (i0, i1)));
        if first > last {
            continue;
        }
        // The wrapped column and its tile followed along the row (no division per texel).
        let (mut ti, mut tile_x) = (first.rem_euclid(w), first.div_euclid(w) as i32);
        for i in first..=last {
            let p = DVec2::new(i as f64 + 0.5, y);
            let wa = (b - p).perp_dot(c - p) * inv;
            let wb = (c - p).perp_dot(a - p) * inv;
            let wc = 1.0 - wa - wb;
            if wa >= 0.0 && wb >= 0.0 && wc >= 0.0 {
                f((tj * w + ti) as u32, [tile_x, tile_y], [wa, wb, wc]);
            }
            ti += 1;
            if ti == w {
                (ti, tile_x) = (0, tile_x + 1);
            }
        }
    }
}

/// Boxes fewer columns wide than this are scanned whole.
const NARROW_BOX: i64 = 4;

/// Where each row crosses a triangle's edges: per edge its rows' range, a point of it and the
/// change of x per row; a horizontal edge holds its least and greatest x instead, and no change.
struct RowSpans {
    edges: [(f64, f64, DVec2, Option<f64>); 3],
}

impl RowSpans {
    fn new(corners_px: [DVec2; 3]) -> Self {
        let edge = |k: usize| {
            let (p, q) = (corners_px[k], corners_px[(k + 1) % 3]);
            let rows = (p.y.min(q.y), p.y.max(q.y));
            if p.y == q.y {
                (rows.0, rows.1, DVec2::new(p.x.min(q.x), p.x.max(q.x)), None)
            } else {
                (rows.0, rows.1, p, Some((q.x - p.x) / (q.y - p.y)))
            }
        };
        Self {
            edges: [edge(0), edge(1), edge(2)],
        }
    }

    /// The columns of `columns` (inclusive) whose centres on the row at height `y` may lie in
    /// the triangle: where the row crosses its edges, widened by a texel each way so that
    /// rounding never drops a centre the barycentric test keeps (the test still decides each
    /// texel). About half of a triangle's bounding box lies outside it.
    fn at(&self, y: f64, columns: (i64, i64)) -> (i64, i64) {
        let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
        for &(y0, y1, p, slope) in &self.edges {
            if y0 <= y && y <= y1 {
                let (a, b) = match slope {
                    Some(m) => {
                        let x = p.x + (y - p.y) * m;
                        (x, x)
                    }
                    None => (p.x, p.y),
                };
                (lo, hi) = (lo.min(a), hi.max(b));
            }
        }
        if !(lo.is_finite() && hi.is_finite()) {
            return columns;
        }
        let first = ((lo - 0.5).ceil() - 1.0).max(columns.0 as f64) as i64;
        let last = ((hi - 0.5).floor() + 1.0).min(columns.1 as f64) as i64;
        (first, last)
    }
}

/// The area of a triangle given in UV units (1.0 = the whole texture once).
pub fn uv_area(uv: [DVec2; 3]) -> f64 {
    0.5 * (uv[1] - uv[0]).perp_dot(uv[2] - uv[0]).abs()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn two_halves_of_a_square_cover_each_texel_center() {
        let (w, h) = (16, 8);
        let mut count = vec![0; 16 * 8];
        let q = [
            DVec2::new(0.0, 0.0),
            DVec2::new(16.0, 0.0),
            DVec2::new(16.0, 8.0),
            DVec2::new(0.0, 8.0),
        ];
        for tri in [[q[0], q[1], q[2]], [q[0], q[2], q[3]]] {
            rasterize(tri, w, h, u64::MAX, |t, _, bary| {
                assert!((bary.iter().sum::<f64>() - 1.0).abs() < 1e-12);
                count[t as usize] += 1;
            });
        }
        // Every texel is covered; those on the diagonal by both triangles (deduplicated later by point).
        assert!(count.iter().all(|&c| c >= 1));
        assert_eq!(
            count.iter().filter(|&&c| c == 2).count(),
            0,
            "no texel center lies on the diagonal of a 16x8 grid"
        );
    }

    #[test]
    fn wraps_outside_the_unit_square() {
        let mut seen = Vec::new();
        let tri = [
            DVec2::new(-1.0, -1.0),
            DVec2::new(1.0, -1.0),
            DVec2::new(-1.0, 1.0),
        ];
        rasterize(tri, 4, 4, u64::MAX, |t, _, _| seen.push(t));
        // Centers (-0.5,-0.5), (0.5,-0.5) and (-0.5,0.5) wrap to texels (3,3), (0,3) and (3,0).
        seen.sort_unstable();
        assert_eq!(seen, vec![3, 12, 15]);
    }

    #[test]
    fn rows_in_pieces_visit_what_one_call_does() {
        let tri = [
            DVec2::new(-3.2, 1.3),
            DVec2::new(9.7, -6.1),
            DVec2::new(4.4, 12.8),
        ];
        let mut whole = Vec::new();
        assert!(rasterize(tri, 8, 8, u64::MAX, |t, tile, bary| whole
            .push((t, tile, bary))));
        let (first, last) = texel_rows(tri, u64::MAX).expect("rows");
        assert_eq!((first, last), (-6, 12));
        let mut pieces = Vec::new();
        for r0 in (first..=last).step_by(3) {
            rasterize_rows(tri, 8, 8, (r0, r0 + 2), |t, tile, bary| {
                pieces.push((t, tile, bary))
            });
        }
        assert!(whole.len() > 100);
        assert_eq!(whole, pieces);
        assert_eq!(texel_rows(tri, 100), None, "its box spans 13 x 19 texels");
    }

    /// The bounding-box scan the row spans cut short: every centre the barycentric test keeps.
    fn box_scan(tri: [DVec2; 3], w: u32, h: u32) -> Vec<(u32, [i32; 2], [f64; 3])> {
        let mut out = Vec::new();
        let Some((i0, i1, j0, j1)) = texel_box(tri) else {
            return out;
        };
        let [a, b, c] = tri;
        let inv = 1.0 / (b - a).perp_dot(c - a);
        let (wi, hi) = (i64::from(w), i64::from(h));
        for j in j0..=j1 {
            for i in i0..=i1 {
                let p = DVec2::new(i as f64 + 0.5, j as f64 + 0.5);
                let wa = (b - p).perp_dot(c - p) * inv;
                let wb = (c - p).perp_dot(a - p) * inv;
                let wc = 1.0 - wa - wb;
                if wa >= 0.0 && wb >= 0.0 && wc >= 0.0 {
                    let texel = (j.rem_euclid(hi) * wi + i.rem_euclid(wi)) as u32;
                    let tile = [i.div_euclid(wi) as i32, j.div_euclid(hi) as i32];
                    out.push((texel, tile, [wa, wb, wc]));
                }
            }
        }
        out
    }

    #[test]
    fn row_spans_keep_every_centre_of_the_box_scan() {
        // Triangles of all shapes (thin slivers, centres on edges, corners on texel centres,
        // wrapping past the texture) from a fixed linear congruential sequence.
        let mut state = 0x2545_f491_4f6c_dd1d_u64;
        let mut next = |scale: f64| {
            state = state
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            ((state >> 11) as f64 / (1u64 << 53) as f64 - 0.3) * scale
        };
        let mut visited = 0;
        for k in 0..3000 {
            let scale = [3.0, 20.0, 90.0][k % 3];
            let a = DVec2::new(next(scale), next(scale));
            let mut tri = [a, a + DVec2::new(next(scale), next(scale)), a];
            tri[2] = match k % 4 {
                // A sliver: the third corner almost on the first edge.
                0 => tri[0].lerp(tri[1], 0.37) + DVec2::new(next(0.02), next(0.02)),
                // Corners on texel centres: edges through rows of centres.
                1 => {
                    tri = tri.map(|p| p.floor() + DVec2::splat(0.5));
                    a.floor() + DVec2::new(0.5, next(scale).floor() + 0.5)
                }
                _ => a + DVec2::new(next(scale), next(scale)),
            };
            let mut got = Vec::new();
            if (tri[1] - tri[0]).perp_dot(tri[2] - tri[0]).abs() < 1e-300 {
                continue;
            }
            rasterize_rows(tri, 16, 12, (i64::MIN, i64::MAX), |t, tile, w| {
                got.push((t, tile, w))
            });
            let want = box_scan(tri, 16, 12);
            visited += want.len();
            assert_eq!(got, want, "triangle {k}: {tri:?}");
        }
        assert!(visited > 100_000, "{visited} centres");
    }
}
