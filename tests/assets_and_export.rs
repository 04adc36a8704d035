//! The committed assets are what the generator makes, and the command line's two export forms
//! agree: a project, and one decal by flags with `--save-project`.

mod common;

use std::process::Command;

#[test]
fn committed_assets_equal_the_generator_output() {
    let repo = common::repo();
    for (rel, bytes) in isodecal::assets_gen::files(&repo).expect("generate") {
        let committed = std::fs::read(repo.join(&rel)).unwrap_or_default();
        assert!(
            committed == bytes,
            "{rel} differs from the generator's output: run `isodecal generate-assets`"
        );
    }
}

fn isodecal(args: &[&str]) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_isodecal"))
        .args(args)
        .output()
        .expect("runs")
}

#[test]
fn flags_export_equals_the_project_it_saves() {
    let dir = tempfile::tempdir().expect("temp dir");
    let d = dir.path();
    let repo = common::repo();
    let model = repo.join("assets/wineglass.glb");
    let decal = repo.join("assets/decal-grid.png");
    let saved = d.join("saved.ron");
    let a = d.join("a");
    let out = isodecal(&[
        "export",
        "--model",
        &model.to_string_lossy(),
        "--decal",
        &decal.to_string_lossy(),
        "--center",
        "0,1.35,2",
        "--view=0,0,-1",
        "--up",
        "0,1,0",
        "--size",
        "1.1,1.1",
        "--network",
        "4x32",
        "--save-project",
        &saved.to_string_lossy(),
        "--out",
        &a.to_string_lossy(),
    ]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let b = d.join("b");
    let out = isodecal(&[
        "export",
        &saved.to_string_lossy(),
        "--out",
        &b.to_string_lossy(),
    ]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    for f in ["glass.png", "glass.map.exr"] {
        let (x, y) = (
            std::fs::read(a.join(f)).expect("a"),
            std::fs::read(b.join(f)).expect("b"),
        );
        assert!(
            x == y,
            "{f} differs between the flag export and its saved project"
        );
    }
    let report: serde_json::Value =
        serde_json::from_slice(&std::fs::read(b.join("report.json")).expect("report"))
            .expect("json");
    let m = &report["decals"][0]["materials"][0];
    assert_eq!(report["decals"][0]["name"], "decal");
    assert_eq!(report["decals"][0]["network"], "4x32");
    assert!(m["texels_covered"].as_u64().expect("count") > 50_000);
    for key in ["max", "p99", "rms"] {
        let v = m["error"][key].as_f64().expect("error");
        let px = m["error_px"][key].as_f64().expect("error px");
        assert!(
            v.is_finite() && v < 1e-3 && (px - v * 512.0).abs() < 1e-9,
            "{key}: {v} {px}"
        );
    }
    for key in ["sections", "warp", "resample"] {
        assert!(report["decals"][0]["timings_ms"][key].as_f64().is_some());
    }
    // The EXR map holds r, s and coverage: decode it and compare with the texture's size.
    let map = image::open(b.join("glass.map.exr"))
        .expect("exr")
        .to_rgba32f();
    assert_eq!(map.dimensions(), (1024, 1024));
    let covered = map.pixels().filter(|p| p.0[2] == 1.0).count() as u64;
    assert_eq!(covered, m["texels_covered"].as_u64().expect("count"));
    assert!(
        map.pixels()
            .filter(|p| p.0[2] == 1.0)
            .all(|p| (0.0..=1.0).contains(&p.0[0]) && (0.0..=1.0).contains(&p.0[1]))
    );
}

#[test]
fn the_teapot_project_exports_three_decals_into_one_material() {
    let repo = common::repo();
    let out = tempfile::tempdir().expect("temp dir");
    let o = isodecal(&[
        "export",
        repo.join("projects/teapot.ron").to_str().expect("path"),
        "--out",
        out.path().to_str().expect("path"),
        "--glb",
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let report: serde_json::Value =
        serde_json::from_slice(&std::fs::read(out.path().join("report.json")).expect("report"))
            .expect("json");
    let decals = report["decals"].as_array().expect("decals");
    let names: Vec<&str> = decals.iter().filter_map(|d| d["name"].as_str()).collect();
    assert_eq!(names, ["emblem", "lid", "glaze"]);
    assert_eq!(decals[0]["network_requested"], "auto");
    assert_eq!(decals[0]["auto"]["met"], true);
    for d in decals {
        let map = d["materials"][0]["map"].as_str().expect("map");
        assert_eq!(
            map,
            format!("porcelain.{}.map.exr", d["name"].as_str().expect("name"))
        );
        assert!(out.path().join(map).exists(), "{map}");
    }
    assert!(out.path().join("porcelain.png").exists());
    // model.glb: the teapot with the composited texture embedded, the emblem where its frame is.
    let glb = out.path().join("model.glb");
    let (doc, _, images) = gltf::import(&glb).expect("gltf re-import");
    let source = gltf::Gltf::open(repo.join("assets/teapot.glb")).expect("source");
    assert_eq!(doc.meshes().count(), source.meshes().count());
    assert_eq!(doc.nodes().count(), source.nodes().count());
    let scene = isodecal::engine::import::gltf_scene::scene(&glb).expect("reads back");
    let png = image::open(out.path().join("porcelain.png"))
        .expect("png")
        .to_rgba8();
    let embedded = scene.materials[0].texture.as_ref().expect("texture");
    assert_eq!((embedded.width, embedded.height), png.dimensions());
    assert!(
        embedded
            .texels
            .iter()
            .zip(png.pixels())
            .all(|(t, p)| (0..4).all(|c| t[c] == u16::from(p[c]) * 257)),
        "the embedded texture is the exported one"
    );
    assert!(!images.is_empty());
    let project = isodecal::project::load(&repo.join("projects/teapot.ron")).expect("project");
    let emblem = &project.decals[0];
    let frame = common::frame(emblem.center, emblem.view, emblem.up, emblem.size);
    let decal = image::open(repo.join("assets/decal-grid.png"))
        .expect("decal")
        .to_rgba8();
    let p = common::placement(&scene, &frame, &decal, 70.0);
    println!(
        "teapot model.glb: emblem {} cell centres, {} wrong",
        p.checked, p.wrong
    );
    assert!(p.checked >= 24 && p.wrong == 0, "worst {:.3}", p.worst);
}

#[test]
fn changing_one_decal_rebakes_that_decal_only() {
    use isodecal::bake::{BakeOptions, SceneCache, bake_project};
    use isodecal::engine::pipeline::BakeControl;
    use std::sync::Arc;
    let path = common::repo().join("projects/teapot.ron");
    let mut project = isodecal::project::load(&path).expect("project");
    let mut cache = SceneCache::new();
    let mut run = |p: &isodecal::project::Project| {
        let t = std::time::Instant::now();
        let options = BakeOptions::default();
        let e = bake_project(p, &path, &mut cache, &options, BakeControl::full()).expect("bake");
        (e, t.elapsed().as_secs_f64() * 1e3)
    };
    let (first, first_ms) = run(&project);
    // Opacity only changes the composite: no decal is baked again.
    project.decals[2].opacity = 0.8;
    let (second, second_ms) = run(&project);
    for k in 0..3 {
        assert!(
            Arc::ptr_eq(&first.decals[k].bake, &second.decals[k].bake),
            "decal {k} re-baked"
        );
    }
    let m = first.decals[2].bake.materials[0].material;
    assert_ne!(
        first.textures[&m], second.textures[&m],
        "the composite follows the opacity"
    );
    // Moving the lid decal re-bakes it alone.
    project.decals[1].center[0] += 0.05;
    let (third, third_ms) = run(&project);
    assert!(Arc::ptr_eq(&second.decals[0].bake, &third.decals[0].bake));
    assert!(!Arc::ptr_eq(&second.decals[1].bake, &third.decals[1].bake));
    assert!(Arc::ptr_eq(&second.decals[2].bake, &third.decals[2].bake));
    println!(
        "teapot, three decals: first {first_ms:.0} ms, opacity change {second_ms:.0} ms, lid moved {third_ms:.0} ms"
    );
    // And the result is what a fresh export of the same project gives.
    let fresh = common::bake(&project, &path);
    assert_eq!(fresh.textures[&m], third.textures[&m]);
}
