//! Mirrored twins and receivers on the teapot (SPEC "Mirrored twin", "Receivers"): a decal with
//! `mirror` bakes what the project holding the decal and its reflection written out by hand
//! bakes (with `mirror_image`, the hand-made twin's image flipped); with `receivers`, the texels
//! of the other meshes keep the texture as it was and the receiving mesh's are those of the
//! bake without receivers.

mod common;

use isodecal::bake::ProjectBake;
use isodecal::engine::scene::Texture;
use isodecal::project::{DecalSpec, MirrorPlane, Project};

/// The teapot's emblem alone (a fixed network keeps the test short).
fn emblem() -> (Project, std::path::PathBuf) {
    let path = common::repo().join("projects/teapot.ron");
    let mut project = isodecal::project::load(&path).expect("project");
    project.decals.truncate(1);
    project.decals[0].network = isodecal::engine::network::NetworkSpec::DEFAULT;
    (project, path)
}

fn colour(bake: &ProjectBake) -> &Texture {
    bake.textures
        .values()
        .next()
        .expect("the porcelain's texture")
}

/// The largest difference of any channel between two textures, in 16-bit code values.
fn largest_difference(a: &Texture, b: &Texture) -> u16 {
    assert_eq!((a.width, a.height), (b.width, b.height));
    a.texels
        .iter()
        .zip(&b.texels)
        .flat_map(|(p, q)| (0..4).map(move |c| p[c].abs_diff(q[c])))
        .max()
        .unwrap_or(0)
}

/// The decal's reflection across z = 0, written out by hand.
fn hand_made_twin(d: &DecalSpec) -> DecalSpec {
    let flip = |v: [f64; 3]| [v[0], v[1], -v[2]];
    DecalSpec {
        name: format!("{}-mirror", d.name),
        center: flip(d.center),
        view: flip(d.view),
        up: flip(d.up),
        ..d.clone()
    }
}

#[test]
fn a_mirrored_decal_bakes_as_its_hand_made_twin_does() {
    let (mut project, path) = emblem();
    let mut by_hand = project.clone();
    by_hand.decals.push(hand_made_twin(&project.decals[0]));
    project.decals[0].mirror = Some(MirrorPlane {
        normal: [0.0, 0.0, 1.0],
        offset: 0.0,
    });
    let mirrored = common::bake(&project, &path);
    let hand = common::bake(&by_hand, &path);
    let names: Vec<&str> = mirrored
        .decals
        .iter()
        .map(|d| d.spec.name.as_str())
        .collect();
    assert_eq!(names, ["emblem", "emblem-mirror"]);
    assert!(mirrored.decals[1].twin && mirrored.decals[1].project_index == 0);
    let covered: usize = mirrored.decals[1]
        .bake
        .materials
        .iter()
        .map(|m| m.texels_covered)
        .sum();
    println!("the twin covers {covered} texels");
    assert!(covered > 10_000, "{covered}");
    let diff = largest_difference(colour(&mirrored), colour(&hand));
    println!("largest difference to the hand-made twin: {diff} (16-bit)");
    assert!(diff <= 257, "{diff}");
}

#[test]
fn a_true_mirror_image_is_the_twin_of_a_flipped_image() {
    let (mut project, path) = emblem();
    let dir = tempfile::tempdir().expect("temp dir");
    // The image flipped left-right, as an artist would make the twin's by hand.
    let image = common::repo().join("assets/decal-grid.png");
    let flipped = dir.path().join("flipped.png");
    image::open(&image)
        .expect("decal")
        .fliph()
        .save(&flipped)
        .expect("flipped decal");
    let mut by_hand = project.clone();
    let mut twin = hand_made_twin(&project.decals[0]);
    twin.image = Some(flipped.display().to_string());
    by_hand.decals.push(twin);
    project.decals[0].mirror = Some(MirrorPlane {
        normal: [0.0, 0.0, 1.0],
        offset: 0.0,
    });
    project.decals[0].mirror_image = true;
    let mirrored = common::bake(&project, &path);
    let hand = common::bake(&by_hand, &path);
    let diff = largest_difference(colour(&mirrored), colour(&hand));
    println!("largest difference to the hand-made flipped twin: {diff} (16-bit)");
    assert!(diff <= 257, "{diff}");
    // And it is not the readable twin: the flip changes the texture.
    project.decals[0].mirror_image = false;
    let readable = common::bake(&project, &path);
    assert!(largest_difference(colour(&readable), colour(&hand)) > 257 * 16);
}

#[test]
fn receivers_leave_the_other_meshes_as_they_were() {
    let (mut project, path) = emblem();
    // The emblem spans the body and the spout.
    let everywhere = common::bake(&project, &path);
    project.decals[0].receivers = vec!["body".into()];
    let body_only = common::bake(&project, &path);
    let scene = &everywhere.model.prepared.scene;
    let body_mesh = scene
        .parts
        .meshes
        .iter()
        .position(|n| n == "body")
        .expect("a mesh named body") as u32;
    let on_body = |tri: u32| {
        scene
            .primitives
            .iter()
            .any(|p| p.triangles.contains(&tri) && p.source.is_some_and(|s| s.mesh == body_mesh))
    };
    let original = scene.materials[0]
        .texture
        .as_ref()
        .expect("porcelain texture");
    let (all, only) = (colour(&everywhere), colour(&body_only));
    let m = &everywhere.decals[0].bake.materials[0];
    let (mut kept, mut same, mut elsewhere) = (0, 0, 0);
    for (k, s) in m.footprint.samples.iter().enumerate() {
        if !m.covered[k] {
            continue;
        }
        let t = s.texel as usize;
        if on_body(s.tri) {
            assert_eq!(only.texels[t], all.texels[t], "texel {t} of the body");
            same += 1;
        } else {
            assert_eq!(only.texels[t], original.texels[t], "texel {t} off the body");
            kept += 1;
            elsewhere += usize::from(all.texels[t] != original.texels[t]);
        }
    }
    println!(
        "body texels as without receivers: {same}; others as they were: {kept} ({elsewhere} of which the decal changes without receivers)"
    );
    assert!(same > 10_000 && elsewhere > 1_000, "{same} {elsewhere}");
}

#[test]
fn receivers_that_name_nothing_are_refused_by_name() {
    let (mut project, path) = emblem();
    project.decals[0].receivers = vec!["body".into(), "door_left".into()];
    let e = isodecal::bake::bake_project(
        &project,
        &path,
        &mut isodecal::bake::SceneCache::new(),
        &isodecal::bake::BakeOptions::default(),
        isodecal::engine::pipeline::BakeControl::full(),
    )
    .err()
    .expect("an unknown receiver")
    .to_string();
    println!("{e}");
    assert!(
        e.contains("decals[0].receivers") && e.contains("door_left") && e.contains("mesh 'spout'"),
        "{e}"
    );
}
