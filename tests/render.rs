//! The paper's claim checked in the pipeline users see: the wine glass rendered by the editor's
//! own renderer along the decal's view, unlit, reproduces the decal image — its grid lines where
//! the decal image has them — while the naive, un-warped mapping does not.
#![cfg(feature = "gui")]

mod common;

use std::path::Path;

use image::RgbaImage;

const SIZE: u32 = 1024;

/// Renders the default project with the given method along its decal; `None` without a GPU
/// adapter (the message says so).
fn render(method: &str, dir: &Path) -> Option<RgbaImage> {
    let repo = common::repo();
    let text = std::fs::read_to_string(repo.join("projects/wineglass.ron")).expect("project");
    let text = text.replace("method: warp", &format!("method: {method}"));
    let text = text.replace("../assets/", &format!("{}/assets/", repo.display()));
    let project = dir.join(format!("{method}.ron"));
    std::fs::write(&project, text).expect("write project");
    common::render_along(&project, "label", SIZE)
}

/// Where the decal's interior grid lines are in the render, against where the decal image has
/// them: per line and per row (or column) crossing it on the surface, the offset of the dark
/// line's centre from the expected position, in pixels.
fn line_offsets(img: &RgbaImage) -> Vec<f64> {
    // Darkness of a pixel: the grid lines are near-black; paper, tint and the blue disc are not.
    let darkness = |x: u32, y: u32| {
        let p = img.get_pixel(x, y).0;
        (140.0 - f64::from(p[0].max(p[1]).max(p[2]))).max(0.0)
    };
    let background = |x: u32, y: u32| {
        let p = img.get_pixel(x, y).0;
        (i32::from(p[0]) - 63).abs() < 6
            && (i32::from(p[1]) - 66).abs() < 6
            && (i32::from(p[2]) - 72).abs() < 6
    };
    let cell = SIZE / 8;
    let window = 24;
    let mut offsets = Vec::new();
    for vertical in [true, false] {
        for k in 1..8 {
            let expected = f64::from(k * cell);
            for t in 0..SIZE {
                // Away from the crossing lines of the other family and from the frame border.
                let along = t % cell;
                if along < 12 || along > cell - 12 || !(16..=SIZE - 16).contains(&t) {
                    continue;
                }
                let at = |d: u32| {
                    if vertical {
                        (k * cell - window + d, t)
                    } else {
                        (t, k * cell - window + d)
                    }
                };
                let span: Vec<(u32, u32)> = (0..2 * window).map(at).collect();
                if span.iter().any(|&(x, y)| background(x, y)) {
                    continue;
                }
                // The darkness-weighted centroid: sub-pixel, and robust to the blur of filtering.
                let (mut sum, mut weight) = (0.0, 0.0);
                for (d, &(x, y)) in span.iter().enumerate() {
                    let w = darkness(x, y);
                    sum += w * (d as f64 + 0.5);
                    weight += w;
                }
                if weight < 100.0 {
                    continue;
                }
                let centre = sum / weight + expected - f64::from(window);
                offsets.push(centre - expected);
            }
        }
    }
    offsets
}

fn summary(offsets: &[f64]) -> (f64, f64, usize) {
    let mut a: Vec<f64> = offsets.iter().map(|v| v.abs()).collect();
    a.sort_by(f64::total_cmp);
    let max = a.last().copied().unwrap_or(f64::INFINITY);
    let p99 = a
        .get(((a.len() as f64) * 0.99) as usize)
        .copied()
        .unwrap_or(max);
    (max, p99, a.len())
}

#[test]
fn warped_decal_reads_true_along_its_view_and_the_naive_one_does_not() {
    let dir = tempfile::tempdir().expect("temp dir");
    let Some(warped) = render("warp", dir.path()) else {
        return;
    };
    let naive = render("naive", dir.path()).expect("naive render");
    let (wmax, wp99, wn) = summary(&line_offsets(&warped));
    let (nmax, np99, nn) = summary(&line_offsets(&naive));
    println!(
        "grid line offsets at {SIZE}²: warp max {wmax:.2} px, p99 {wp99:.2} px over {wn} crossings"
    );
    println!(
        "                        naive max {nmax:.2} px, p99 {np99:.2} px over {nn} crossings"
    );
    assert!(wn > 3000, "too few crossings measured: {wn}");
    assert!(wmax <= 1.5, "pre-warped decal lines off by {wmax:.2} px");
    assert!(
        nmax > 1.5,
        "the naive mapping should fail the measure: {nmax:.2} px"
    );
}
