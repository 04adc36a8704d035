//! Three decals on the car (`../shared/models/car.glb`: 14 materials without textures whose UVs
//! tile thousands of times, node transforms, coordinates in the hundreds): the materials under
//! them are found shared and given unique layouts, the export's `model.glb` re-imports with the
//! `gltf` crate, and its textures show each decal where its frame is (exact projection of the
//! frame's cell centres), while the source model is left as it was.

mod common;

use isodecal::assets_gen::car::car_project;
use isodecal::engine::import::gltf_scene;
use isodecal::export::{ExportOptions, export_project};

#[test]
fn car_decals_land_where_their_frames_are_in_the_exported_glb() {
    let Some(car) = common::shared_model("car.glb") else {
        return;
    };
    let repo = common::repo();
    let image_path = repo.join("assets/decal-grid.png");
    let mut project = car_project(
        &car.display().to_string(),
        &image_path.display().to_string(),
    );
    // Fixed networks keep the test short; `auto` is the bench's.
    for d in &mut project.decals {
        d.network = isodecal::engine::network::NetworkSpec::DEFAULT;
    }
    let dir = tempfile::tempdir().expect("temp dir");
    let path = dir.path().join("car.ron");

    // On the source layout every decal lands on texels the rest of the car uses too.
    let names = common::shared_materials(&project, &path);
    println!("unique layout for {names:?}");
    assert!(names.len() >= 3, "{names:?}");
    project.unique_layout = names;

    let options = ExportOptions {
        glb: true,
        ..Default::default()
    };
    let export = export_project(&project, &path, &options).expect("export");
    let t = &export.report.timings_ms;
    println!(
        "export: total {:.0} ms (load {:.0}, layout {:.0}, padding {:.0}, glb {:.0}, encode {:.0})",
        t.total, t.load, t.layout, t.padding, t.glb, t.encode
    );
    for d in &export.report.decals {
        for m in &d.materials {
            println!(
                "{} on {}: {} texels, shared {:.4}, error max {:.2} px",
                d.name, m.material, m.texels_covered, m.shared_texels_fraction, m.error_px.max
            );
            assert!(
                m.shared_texels_fraction <= 0.01,
                "{} on {}",
                d.name,
                m.material
            );
        }
    }
    let glb = &export
        .files
        .iter()
        .find(|(n, _)| n == "model.glb")
        .expect("model.glb")
        .1;
    let glb_path = dir.path().join("model.glb");
    std::fs::write(&glb_path, glb).expect("write");

    // The gltf crate reads it back, with one embedded image per decorated material.
    let (doc, _buffers, images) = gltf::import(&glb_path).expect("gltf re-import");
    let source = gltf::Gltf::open(&car).expect("source");
    assert_eq!(doc.materials().count(), source.materials().count());
    assert_eq!(doc.nodes().count(), source.nodes().count());
    let textured = doc
        .materials()
        .filter(|m| m.pbr_metallic_roughness().base_color_texture().is_some())
        .count();
    assert_eq!(textured, export.bake.textures.len());
    assert_eq!(images.len(), export.bake.textures.len());

    // Each decal's cell centres, projected exactly onto the re-imported model, read the decal.
    let scene = gltf_scene::scene(&glb_path).expect("our importer reads it too");
    assert_eq!(
        scene.triangles.len(),
        export.bake.model.prepared.scene.triangles.len()
    );
    let decal = image::open(&image_path).expect("decal").to_rgba8();
    for d in &project.decals {
        let frame = common::frame(d.center, d.view, d.up, d.size);
        // The angle limit fades the decal over the 10° below it.
        let fade_from = d.angle_limit.map_or(90.0, |a| a - 10.0);
        let p = common::placement(&scene, &frame, &decal, fade_from);
        println!(
            "{}: {} of 64 cell centres on the car, {} wrong, worst {:.3}",
            d.name, p.checked, p.wrong, p.worst
        );
        for (rs, angle, depth) in &p.wrong_at {
            println!("  wrong at {rs:.3}: angle {angle:.1}, depth {depth:.1}");
        }
        assert!(p.checked >= 24, "{}: {} hits", d.name, p.checked);
        assert_eq!(p.wrong, 0, "{}: worst {:.3}", d.name, p.worst);
    }
    // Elsewhere the car keeps its colours: the source (black) base colour away from the decals.
    let original = gltf_scene::scene(&car).expect("source");
    let away = common::frame(
        [0.0, 70.0, -300.0],
        [0.0, 0.0, 1.0],
        [0.0, 1.0, 0.0],
        [70.0, 70.0],
    );
    let p = common::placement(&scene, &away, &decal, 90.0);
    assert!(
        p.checked >= 30 && p.wrong == p.checked,
        "far door: {} of {}",
        p.wrong,
        p.checked
    );
    assert_eq!(original.materials.len(), scene.materials.len());
}

/// The example livery (`projects/car-livery.ron`): the text on the near door, mirrored across
/// the car's middle onto the far door, reads the same from each door's own view (a readable
/// twin, not a mirror image): the two renders along the decals agree, and one of them flipped
/// left–right does not.
#[test]
fn the_mirrored_livery_reads_the_same_on_both_doors() {
    let Some(car) = common::shared_model("car.glb") else {
        return;
    };
    let dir = tempfile::tempdir().expect("temp dir");
    let text = std::fs::read_to_string(common::repo().join("projects/car-livery.ron"))
        .expect("the example");
    let project = dir.path().join("car-livery.ron");
    std::fs::write(
        &project,
        text.replace("../../shared/models/car.glb", &car.display().to_string()),
    )
    .expect("write");
    let Some(near) = common::render_along(&project, "door", 240) else {
        return;
    };
    let far = common::render_along(&project, "door-mirror", 240).expect("the twin renders");
    let flipped = image::imageops::flip_horizontal(&far);
    let differ = |a: &image::RgbaImage, b: &image::RgbaImage| {
        a.pixels()
            .zip(b.pixels())
            .filter(|(p, q)| (0..3).any(|k| p[k].abs_diff(q[k]) > 48))
            .count() as f64
            / f64::from(a.width() * a.height())
    };
    let red = near.pixels().filter(|p| p[0] > 120 && p[1] < 80).count() as f64
        / f64::from(near.width() * near.height());
    let (same, mirrored) = (differ(&near, &far), differ(&near, &flipped));
    println!(
        "text covers {:.1}% of the view; the doors differ at {:.1}%, flipped {:.1}%",
        red * 100.0,
        same * 100.0,
        mirrored * 100.0
    );
    assert!(red > 0.2, "the text shows: {red}");
    assert!(same < 0.05, "{same}");
    assert!(mirrored > 4.0 * same.max(0.02), "{mirrored} vs {same}");
}
