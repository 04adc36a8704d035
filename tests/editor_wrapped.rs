//! The Projected / Wrapped choice in the editor, driven through egui_kittest: choosing Wrapped
//! on the wine glass's label re-bakes it as a sticker (the bake on screen the same as a fresh
//! bake of the project as edited), and Ctrl+Z brings the projected label back.
#![cfg(feature = "gui")]

mod common;

use common::editor::{editor, press, settle};
use eframe::egui::{Key, Modifiers};
use isodecal::bake::ProjectBake;
use isodecal::engine::geodesic::Mapping;

fn covered(bake: &ProjectBake) -> usize {
    bake.decals
        .iter()
        .flat_map(|d| &d.bake.materials)
        .map(|m| m.texels_covered)
        .sum()
}

#[test]
fn choosing_wrapped_bakes_the_label_as_a_sticker_and_undo_brings_it_back() {
    let dir = tempfile::tempdir().expect("dir");
    let repo = common::repo();
    let text = std::fs::read_to_string(repo.join("projects/wineglass.ron")).expect("read");
    let text = text.replace("../assets/", &format!("{}/assets/", repo.display()));
    let path = dir.path().join("wineglass.ron");
    std::fs::write(&path, text).expect("write");
    let mut h = editor(&path);
    settle(&mut h);
    let projected = covered(h.state().baked().expect("baked"));
    press(&mut h, "Projected");
    h.run_steps(3);
    press(&mut h, "Wrapped");
    settle(&mut h);
    let project = h.state().project().clone();
    assert_eq!(project.decals[0].mapping, Mapping::Wrapped);
    let wrapped = covered(h.state().baked().expect("baked"));
    let fresh = covered(&common::bake(&project, &path));
    println!("the label covers {projected} texels projected, {wrapped} wrapped ({fresh} fresh)");
    assert_eq!(
        wrapped, fresh,
        "the editor shows the bake of the project as edited"
    );
    assert!(
        wrapped != projected && wrapped > projected / 2,
        "{wrapped} vs {projected}"
    );
    h.key_press_modifiers(Modifiers::COMMAND, Key::Z);
    settle(&mut h);
    assert_eq!(h.state().project().decals[0].mapping, Mapping::Projected);
    assert_eq!(covered(h.state().baked().expect("baked")), projected);
}
