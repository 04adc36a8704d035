//! Text decals, mirrored twins and receivers in the editor, driven through egui_kittest: the
//! Text source with its string typed in place and the frame fitted to the text's box; the
//! Mirror choice adding a twin that a click selects the decal through; the Receivers checkboxes
//! limiting the decal to the ticked parts; every edit undone with Ctrl+Z.
#![cfg(feature = "gui")]

mod common;

use std::path::{Path, PathBuf};

use common::editor::{click, editor, press, settle};
use eframe::egui::{Key, Modifiers};
use egui_kittest::Harness;
use egui_kittest::kittest::Queryable as _;
use isodecal::app::IsodecalApp;
use isodecal::bake::ProjectBake;

/// A copy of the example `name` in `dir`, its asset paths absolute.
fn example(dir: &Path, name: &str) -> PathBuf {
    let repo = common::repo();
    let text = std::fs::read_to_string(repo.join(format!("projects/{name}.ron"))).expect("read");
    let text = text.replace("../assets/", &format!("{}/assets/", repo.display()));
    let p = dir.join(format!("{name}.ron"));
    std::fs::write(&p, text).expect("write");
    p
}

fn covered(bake: &ProjectBake, name: &str) -> usize {
    bake.decals
        .iter()
        .filter(|d| d.spec.name == name)
        .flat_map(|d| &d.bake.materials)
        .map(|m| m.texels_covered)
        .sum()
}

fn undo(h: &mut Harness<'_, IsodecalApp>) {
    h.key_press_modifiers(Modifiers::COMMAND, Key::Z);
    settle(h);
}

#[test]
fn a_text_decal_is_typed_in_place_and_its_frame_fitted_to_the_text() {
    let dir = tempfile::tempdir().expect("dir");
    let mut h = editor(&example(dir.path(), "wineglass"));
    settle(&mut h);
    press(&mut h, "Text");
    settle(&mut h);
    let d = h.state().project().decals[0].clone();
    assert_eq!(d.text.as_ref().map(|t| t.string.as_str()), Some("Label"));
    assert!(d.image.is_none());
    let label = h.state().baked().expect("baked").clone();
    let first = covered(&label, "label");
    println!("'Label' covers {first} texels");
    assert!(first > 1000, "{first}");
    let input = |n: &egui_kittest::kittest::AccessKitNode<'_>| {
        n.role() == eframe::egui::accesskit::Role::TextInput
            && n.value().as_deref() == Some("Label")
    };
    h.get_by(input).focus();
    h.run_steps(1);
    h.key_press_modifiers(Modifiers::COMMAND, Key::A);
    h.get_by(input).type_text("ACME");
    settle(&mut h);
    let text = h.state().project().decals[0].text.clone().expect("text");
    assert_eq!(text.string, "ACME");
    let acme = h.state().baked().expect("baked").clone();
    let changed = label.textures.values().next().expect("texture").texels
        != acme.textures.values().next().expect("texture").texels;
    assert!(changed, "the bake follows the string");
    let before = h.state().project().decals[0].size;
    press(&mut h, "Frame to the text's box");
    settle(&mut h);
    let after = h.state().project().decals[0].size;
    let fonts = isodecal::engine::composite::text_layout::font_database(None);
    let aspect = isodecal::engine::composite::text_layout::layout(&text, fonts)
        .expect("laid out")
        .aspect();
    println!("frame {before:?} -> {after:?}, text box aspect {aspect:.3}");
    assert_eq!(after[0], before[0]);
    assert!((after[0] / after[1] - aspect).abs() < 1e-9);
    undo(&mut h);
    assert_eq!(h.state().project().decals[0].size, before);
}

#[test]
fn the_mirror_adds_a_twin_that_a_click_selects_the_decal_through() {
    let dir = tempfile::tempdir().expect("dir");
    let mut h = editor(&example(dir.path(), "teapot"));
    settle(&mut h);
    assert_eq!(h.state().selected(), 0);
    press(&mut h, "no mirror");
    h.run_steps(2);
    press(&mut h, "z plane");
    settle(&mut h);
    let mirror = h.state().project().decals[0].mirror.expect("a mirror");
    assert_eq!(mirror.normal, [0.0, 0.0, 1.0]);
    let twin = covered(h.state().baked().expect("baked"), "emblem-mirror");
    println!("the twin covers {twin} texels");
    assert!(twin > 10_000, "{twin}");
    // The lid decal selected, a click where the twin lands selects the emblem again.
    press(&mut h, "lid");
    assert_eq!(h.state().selected(), 1);
    let twin_spec = isodecal::project::twin(&h.state().project().decals[0])
        .expect("plane")
        .expect("twin");
    let f = isodecal::engine::frame::Frame::new(&twin_spec.frame_spec()).expect("frame");
    // Seen from the twin's side (the back), a click on the middle of where it lands.
    let path = common::repo().join("assets/teapot.glb");
    let scene = isodecal::engine::import::gltf_scene::scene(&path).expect("teapot");
    let teapot = isodecal::engine::visibility::bvh::Bvh::new(&scene);
    let on_twin = (1..10)
        .flat_map(|i| (1..10).map(move |j| glam::DVec2::new(f64::from(i), f64::from(j)) / 10.0))
        .find_map(|rs| {
            let (t, _) = teapot.first_hit(f.point_at(rs), f.view)?;
            Some(f.point_at(rs) + f.view * t)
        })
        .expect("the twin lands on the teapot");
    h.state_mut().set_camera(isodecal::project::OrbitCamera {
        target: on_twin.to_array(),
        distance: 12.0,
        yaw: std::f64::consts::PI,
        pitch: 0.0,
        fov_y: 0.7,
        orthographic: true,
    });
    h.run_steps(2);
    let pos = h.state().screen_position(on_twin).expect("on screen");
    let emblem = h.state().project().decals[0].clone();
    click(&mut h, pos);
    settle(&mut h);
    assert_eq!(
        h.state().selected(),
        0,
        "the click on the twin selects its decal"
    );
    assert_eq!(h.state().project().decals[0], emblem, "and places nothing");
    // The Mirror choice is one undoable edit.
    undo(&mut h);
    assert!(h.state().project().decals[0].mirror.is_none());
    assert_eq!(
        covered(h.state().baked().expect("baked"), "emblem-mirror"),
        0
    );
}

#[test]
fn unticking_a_receiver_keeps_the_decal_off_that_part() {
    let dir = tempfile::tempdir().expect("dir");
    let mut h = editor(&example(dir.path(), "teapot"));
    settle(&mut h);
    let all = covered(h.state().baked().expect("baked"), "emblem");
    press(&mut h, "Receivers: every surface");
    // The emblem reaches across the body onto the spout: both are listed as under it.
    h.get_by_label("body  (under the decal)");
    press(&mut h, "spout  (under the decal)");
    settle(&mut h);
    let receivers = h.state().project().decals[0].receivers.clone();
    println!("receivers {receivers:?}");
    assert!(receivers.contains(&"body".to_owned()) && !receivers.contains(&"spout".to_owned()));
    let without_spout = covered(h.state().baked().expect("baked"), "emblem");
    println!("the emblem covers {all} texels, {without_spout} without the spout");
    assert!(
        without_spout < all && without_spout > all / 4,
        "{without_spout} of {all}"
    );
    undo(&mut h);
    assert!(h.state().project().decals[0].receivers.is_empty());
    assert_eq!(covered(h.state().baked().expect("baked"), "emblem"), all);
}
