//! Two decals over the same frame composite in order: the later one wins where it is opaque and
//! blends in linear light where it is translucent.

mod common;

use isodecal::engine::color::decode_srgb16;

fn solid_png(path: &std::path::Path, rgb: [u8; 3]) {
    let img = image::RgbaImage::from_pixel(64, 64, image::Rgba([rgb[0], rgb[1], rgb[2], 255]));
    img.save(path).expect("write png");
}

#[test]
fn the_later_decal_wins_where_opaque_and_blends_where_translucent() {
    let dir = tempfile::tempdir().expect("temp dir");
    let red = dir.path().join("red.png");
    solid_png(&red, [255, 0, 0]);
    let path = common::repo().join("projects/wineglass.ron");
    let base = isodecal::project::load(&path).expect("project");
    let under = common::bake(&base, &path);
    let mut project = base.clone();
    let mut top = project.decals[0].clone();
    top.name = "red".into();
    top.image = Some(red.display().to_string());
    project.decals.push(top);
    let mut texels = 0;
    for opacity in [1.0f32, 0.5] {
        project.decals[1].opacity = opacity;
        let both = common::bake(&project, &path);
        let m = &both.decals[1].bake.materials[0];
        let (a, b) = (&under.textures[&m.material], &both.textures[&m.material]);
        let mut worst: f32 = 0.0;
        for (k, s) in m.footprint.samples.iter().enumerate() {
            // Well inside the decal, where the filter sees only red.
            let inner = (0.05..0.95).contains(&s.exact.x) && (0.05..0.95).contains(&s.exact.y);
            if !m.covered[k] || !inner {
                continue;
            }
            let below = decode_srgb16(a.texels[s.texel as usize]);
            let got = decode_srgb16(b.texels[s.texel as usize]);
            let want = [0, 1, 2].map(|c| {
                let red = if c == 0 { 1.0 } else { 0.0 };
                opacity * red + (1.0 - opacity) * below[c]
            });
            for c in 0..3 {
                worst = worst.max((got[c] - want[c]).abs());
            }
            texels += 1;
        }
        println!("opacity {opacity}: worst channel difference {worst:.2e} (linear)");
        assert!(worst < 2e-3, "opacity {opacity}: {worst}");
    }
    assert!(texels > 10_000);
}
