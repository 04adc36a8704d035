//! The editor driven through egui_kittest with the wgpu renderer: open the default project,
//! change the network, undo and redo (keyboard and menu), save, reopen and compare, export and
//! compare with `isodecal export`; bad input shows an error and keeps the user's work.
#![cfg(feature = "gui")]

mod common;

use common::editor::{editor, editor_recovering, pointer, settle};

use std::path::Path;
use std::process::Command;

use eframe::egui::{Key, Modifiers};
use egui_kittest::Harness;
use egui_kittest::kittest::Queryable as _;
use isodecal::app::IsodecalApp;
use isodecal::engine::network::NetworkSpec;

fn network(h: &Harness<'_, IsodecalApp>) -> String {
    h.state().project().decals[0].network.to_string()
}

fn default_project(dir: &Path) -> std::path::PathBuf {
    // A copy beside the assets, so saving never touches the repository's file.
    let repo = common::repo();
    let text = std::fs::read_to_string(repo.join("projects/wineglass.ron")).expect("project");
    let text = text.replace("../assets/", &format!("{}/assets/", repo.display()));
    let p = dir.join("wineglass.ron");
    std::fs::write(&p, text).expect("write");
    p
}

/// The editor on a copy of the default project, its first bake done.
fn started() -> (
    tempfile::TempDir,
    std::path::PathBuf,
    Harness<'static, IsodecalApp>,
) {
    let dir = tempfile::tempdir().expect("temp dir");
    let project = default_project(dir.path());
    let mut h = editor(&project);
    settle(&mut h);
    (dir, project, h)
}

/// A copy of `project` at `dest` with one piece of its text replaced.
fn variant(project: &Path, dest: &Path, from: &str, to: &str) {
    let text = std::fs::read_to_string(project).expect("read");
    std::fs::write(dest, text.replace(from, to)).expect("write");
}

#[test]
fn edit_undo_save_reopen_export() {
    let (dir, _project, mut h) = started();
    assert!(h.state().error().is_none(), "{:?}", h.state().error());
    assert_eq!(network(&h), "8x8");
    assert!(!h.state().unsaved());
    let first_texels = h.state().baked().expect("baked").decals[0].bake.materials[0].texels_covered;
    assert!(first_texels > 50_000);

    h.state_mut().set_network(4, 32);
    settle(&mut h);
    assert!(h.state().unsaved() && h.state().title().ends_with('•'));
    assert_eq!(
        h.state().baked().expect("baked").decals[0].network.label(),
        "4x32"
    );

    h.key_press_modifiers(Modifiers::COMMAND, Key::Z);
    settle(&mut h);
    assert_eq!(network(&h), "8x8", "Ctrl+Z undoes the network change");

    h.get_by_label("Edit").click();
    h.run_steps(2);
    h.get_by_label("Redo").click();
    settle(&mut h);
    assert_eq!(network(&h), "4x32", "Edit ▸ Redo restores it");

    let saved = dir.path().join("saved.ron");
    h.state_mut().save_to(&saved).expect("save");
    assert!(!h.state().unsaved());
    let mut reopened = editor(&saved);
    settle(&mut reopened);
    assert_eq!(
        *reopened.state().project(),
        *h.state().project(),
        "reopening reproduces the project"
    );
    settle(&mut h);
    let (a, b) = (
        h.state().baked().expect("a"),
        reopened.state().baked().expect("b"),
    );
    assert!(
        a.textures == b.textures,
        "reopening reproduces the textures"
    );

    let out = dir.path().join("editor-export");
    h.state_mut().export_to(&out, true).expect("export");
    let cli = dir.path().join("cli-export");
    let run = Command::new(env!("CARGO_BIN_EXE_isodecal"))
        .args([
            "export",
            &saved.to_string_lossy(),
            "--out",
            &cli.to_string_lossy(),
            "--glb",
        ])
        .output()
        .expect("cli");
    assert!(
        run.status.success(),
        "{}",
        String::from_utf8_lossy(&run.stderr)
    );
    for f in ["glass.png", "glass.map.exr", "model.glb"] {
        let (x, y) = (
            std::fs::read(out.join(f)).expect("editor file"),
            std::fs::read(cli.join(f)).expect("cli file"),
        );
        assert!(
            x == y,
            "{f}: the editor's export differs from isodecal export"
        );
    }
}

#[test]
fn bad_input_shows_an_error_and_keeps_the_work() {
    let (dir, project, mut h) = started();
    let good = h.state().baked().cloned().expect("baked");

    // A corrupt decal image.
    let bad_png = dir.path().join("corrupt.png");
    std::fs::write(&bad_png, b"\x89PNG\r\n\x1a\nbroken").expect("write");
    h.state_mut().project_mut().decals[0].image = Some(bad_png.to_string_lossy().into_owned());
    settle(&mut h);
    let e = h.state().error().expect("an error is shown");
    assert!(e.contains("corrupt.png"), "{e}");
    assert!(
        std::sync::Arc::ptr_eq(h.state().baked().expect("kept"), &good),
        "the last good result stays"
    );
    h.state_mut().undo();
    settle(&mut h);
    assert!(
        h.state().error().is_none(),
        "undo brings the good image back"
    );

    // A frame that misses the model.
    h.state_mut().project_mut().decals[0].center = [40.0, 40.0, 2.0];
    settle(&mut h);
    assert!(h.state().error().expect("error").contains("hits nothing"));
    h.state_mut().undo();
    settle(&mut h);

    // A project whose model is missing: the error is shown, the open project stays.
    let missing = dir.path().join("missing.ron");
    variant(&project, &missing, "wineglass.glb", "nothing-here.glb");
    let before = h.state().project().clone();
    h.state_mut()
        .open(&missing)
        .expect("the project file itself is fine");
    settle(&mut h);
    assert!(
        h.state()
            .error()
            .expect("error")
            .contains("nothing-here.glb")
    );
    // A damaged project file does not replace the open one.
    let damaged = dir.path().join("damaged.ron");
    std::fs::write(&damaged, "(version: 1, model: ").expect("write");
    let open_now = h.state().project().clone();
    assert!(h.state_mut().open(&damaged).is_err());
    assert_eq!(*h.state().project(), open_now);
    assert_ne!(open_now, before);
}

#[test]
fn opening_with_unsaved_changes_asks_first() {
    let dir = tempfile::tempdir().expect("temp dir");
    let project = default_project(dir.path());
    let other = dir.path().join("other.ron");
    variant(&project, &other, "8x8", "6x6");
    let mut h = editor(&project);
    settle(&mut h);
    h.state_mut().set_network(3, 3);
    h.run_steps(2);
    h.state_mut().open_asking(other.clone());
    h.run_steps(2);
    h.get_by_label("Cancel").click();
    h.run_steps(2);
    assert_eq!(network(&h), "3x3", "Cancel keeps the unsaved work");
    h.state_mut().open_asking(other);
    h.run_steps(2);
    h.get_by_label("Discard").click();
    settle(&mut h);
    assert_eq!(network(&h), "6x6", "Discard opens the other project");
    assert!(!h.state().unsaved());
}

#[test]
fn clicking_the_model_places_the_frame_facing_it() {
    let (_dir, _project, mut h) = started();
    let before = h.state().project().decals[0].clone();
    // On the bowl, in the 3D view between the properties and the parameter-space panels.
    let pos = eframe::egui::pos2(780.0, 250.0);
    for pressed in [None, Some(true), Some(false)] {
        pointer(&mut h, pos, pressed);
    }
    settle(&mut h);
    let after = h.state().project().decals[0].clone();
    assert_ne!(after.center, before.center, "the frame moved to the click");
    let v = glam::DVec3::from_array(after.view);
    assert!(
        (v.length() - 1.0).abs() < 1e-9 && v.z < -0.5,
        "it looks into the glass from the front: {v:?}"
    );
    assert!(h.state().error().is_none(), "{:?}", h.state().error());
    h.key_press_modifiers(Modifiers::COMMAND, Key::Z);
    settle(&mut h);
    assert_eq!(h.state().project().decals[0], before, "Ctrl+Z puts it back");
}

/// Presses at `corner` and drags off the diagonal in eight steps, the button still held.
fn press_and_drag(h: &mut Harness<'_, IsodecalApp>, corner: eframe::egui::Pos2) {
    pointer(h, corner, None);
    pointer(h, corner, Some(true));
    for k in 1..=8 {
        pointer(
            h,
            corner + eframe::egui::vec2(5.0 * k as f32, 4.0 * k as f32),
            None,
        );
    }
}

#[test]
fn dragging_a_corner_previews_then_bakes_in_full_and_undoes_in_one_step() {
    use isodecal::app::{FrameHandle, PREVIEW_SIDE};
    use isodecal::engine::pipeline::Detail;
    let (_dir, _project, mut h) = started();
    // Unlocked, the corner follows the pointer; locked (the default), see the end.
    h.get_by_label("lock aspect").click();
    h.run_steps(2);
    let before = h.state().project().decals[0].clone();
    let corner = h
        .state()
        .handle_position(FrameHandle::Corner(2))
        .expect("the bottom-right corner is on screen");
    press_and_drag(&mut h, corner);
    // Still holding the button: what is on screen is the reduced preview.
    settle(&mut h);
    let grown = h.state().project().decals[0].size;
    assert!(
        grown[0] > before.size[0] * 1.05 && grown[1] > before.size[1] * 1.05,
        "{:?} -> {grown:?}",
        before.size
    );
    assert_eq!(h.state().shown_detail(), Detail::Preview(PREVIEW_SIDE));
    let shown = &h.state().baked().expect("baked").decals[0].bake.materials[0];
    assert!(shown.footprint.width <= PREVIEW_SIDE && shown.footprint.height <= PREVIEW_SIDE);
    let end = corner + eframe::egui::vec2(40.0, 32.0);
    pointer(&mut h, end, Some(false));
    settle(&mut h);
    // Released: the full detail, the frame's corner where the pointer let go.
    assert_eq!(h.state().shown_detail(), Detail::Full);
    let full = &h.state().baked().expect("baked").decals[0].bake.materials[0];
    assert_eq!(full.footprint.width, 1024);
    let now = h
        .state()
        .handle_position(FrameHandle::Corner(2))
        .expect("corner");
    assert!(
        (now - end).length() < 1.5,
        "corner at {now:?}, pointer at {end:?}"
    );
    assert!(h.state().error().is_none(), "{:?}", h.state().error());
    h.key_press_modifiers(Modifiers::COMMAND, Key::Z);
    settle(&mut h);
    assert_eq!(
        h.state().project().decals[0],
        before,
        "one drag, one undo step"
    );
    // Locked, the same drag off the diagonal keeps width : height.
    h.get_by_label("lock aspect").click();
    h.run_steps(2);
    press_and_drag(&mut h, corner);
    pointer(&mut h, end, Some(false));
    settle(&mut h);
    let size = h.state().project().decals[0].size;
    assert!(size[0] > before.size[0] * 1.05, "{size:?}");
    let (aspect, was) = (size[0] / size[1], before.size[0] / before.size[1]);
    assert!((aspect - was).abs() < 1e-9, "aspect {was} -> {aspect}");
}

#[test]
fn starting_on_a_damaged_project_shows_the_error_and_the_default_project() {
    let dir = tempfile::tempdir().expect("temp dir");
    let damaged = dir.path().join("damaged.ron");
    std::fs::write(&damaged, "(version: 1, model: ").expect("write");
    let mut h = editor(&damaged);
    settle(&mut h);
    let e = h.state().error().expect("an error is shown");
    assert!(e.contains("damaged.ron"), "{e}");
    // The default project's files are found beside it: its bake succeeded.
    let baked = h.state().baked().expect("the default project is baked");
    assert!(baked.decals[0].bake.materials[0].texels_covered > 50_000);
    assert_eq!(
        h.state().project_path(),
        common::repo().join("projects/wineglass.ron")
    );
    assert_eq!(
        std::fs::read_to_string(&damaged).expect("read"),
        "(version: 1, model: "
    );
}

#[test]
fn auto_network_reports_its_choice_and_the_heat_map_shows_the_error() {
    use isodecal::engine::color::encode_srgb16;
    use isodecal::engine::composite::error_heat::heat_color;
    let (_dir, _project, mut h) = started();
    h.state_mut().project_mut().decals[0].network = NetworkSpec::Auto;
    settle(&mut h);
    let auto_bake = h.state().baked().cloned().expect("baked");
    let report = &auto_bake.decals[0];
    let auto = report.auto.clone().expect("auto outcome");
    assert!(auto.met, "{auto:?}");
    assert_ne!(report.network.label(), "auto");
    assert_eq!(report.network.line_count(), auto.network.line_count());
    assert!(report.bake.materials[0].error.max <= 1e-3);
    h.state_mut().set_heat_map(true);
    h.run_steps(2);
    let export = h.state().baked().cloned().expect("baked");
    let m = &export.decals[0].bake.materials[0];
    let shown = h
        .state()
        .shown_texture(m.material as usize)
        .expect("texture");
    let width = f64::from(export.decals[0].decal_width);
    // A covered texel shows its error's colour; a texel off the decal, the dimmed texture.
    let k = m.covered.iter().position(|&c| c).expect("covered texel");
    let s = &m.footprint.samples[k];
    let error_px = (m.map[k].expect("map") - s.exact).length() * width;
    assert_eq!(
        shown.texels[s.texel as usize],
        encode_srgb16(heat_color(error_px, 2.0))
    );
    let fp = &m.footprint;
    let off = (0..fp.width * fp.height)
        .find(|&t| fp.lookup.at(t % fp.width, t / fp.width) == u32::MAX)
        .expect("a texel off the decal") as usize;
    let base = export.textures[&m.material].texels[off];
    assert_eq!(
        shown.texels[off],
        [base[0] / 3, base[1] / 3, base[2] / 3, base[3]]
    );
    if let Ok(path) = std::env::var("ISODECAL_UI_SHOT") {
        h.run_steps(3);
        h.render().expect("render").save(path).expect("save shot");
    }
    h.state_mut().set_heat_map(false);
    h.run_steps(2);
    let plain = h
        .state()
        .shown_texture(m.material as usize)
        .expect("texture");
    assert_eq!(*plain, export.textures[&m.material]);
}

#[test]
fn decals_are_added_hidden_reordered_and_undone_as_edits() {
    use isodecal::app::ListAction;
    let (_dir, _project, mut h) = started();
    let one = h.state().baked().cloned().expect("baked");
    h.state_mut().decal_action(ListAction::Add);
    settle(&mut h);
    assert_eq!(h.state().project().decals.len(), 2);
    assert_eq!(h.state().selected(), 1);
    let two = h.state().baked().cloned().expect("baked");
    assert_eq!(two.project_indices(), vec![0, 1]);
    let m = two.decals[0].bake.materials[0].material;
    assert_ne!(
        two.textures[&m], one.textures[&m],
        "the second decal is composited"
    );
    h.state_mut().decal_action(ListAction::SetHidden(0, true));
    settle(&mut h);
    let hidden = h.state().baked().cloned().expect("baked");
    assert_eq!(hidden.project_indices(), vec![1]);
    h.state_mut().decal_action(ListAction::Move(-1));
    settle(&mut h);
    assert_eq!(h.state().project().decals[0].name, "decal");
    assert_eq!(h.state().selected(), 0);
    // Undo walks back through each edit: the move, the hiding, the addition.
    for expected in [2, 2, 1] {
        h.key_press_modifiers(Modifiers::COMMAND, Key::Z);
        settle(&mut h);
        assert_eq!(h.state().project().decals.len(), expected);
    }
    let back = h.state().baked().cloned().expect("baked");
    assert_eq!(back.textures[&m], one.textures[&m]);
}

#[test]
fn shared_texels_are_offered_a_unique_layout_shown_before_and_after() {
    let Some(duck) = common::shared_model("duck.glb") else {
        return;
    };
    let repo = common::repo();
    let dir = tempfile::tempdir().expect("temp dir");
    let project = dir.path().join("duck.ron");
    let text = format!(
        r#"(version: 2, model: "{}", resolution: 1024, decals: [(name: "side",
        image: "{}/assets/decal-grid.png", center: (0.1, 0.9, 2.0), view: (0.0, 0.0, -1.0),
        up: (0.0, 1.0, 0.0), size: (0.8, 0.8), network: "8x8")])"#,
        duck.display(),
        repo.display()
    );
    std::fs::write(&project, text).expect("write");
    let mut h = editor(&project);
    settle(&mut h);
    let before = h.state().baked().cloned().expect("baked");
    let shared = before.decals[0].bake.materials[0].shared_fraction;
    assert!(shared > 0.5, "{shared}");
    // The editor says so and offers the layout; one click gives it.
    h.get_by_label("Give 'blinn3-fx' a unique layout").click();
    settle(&mut h);
    assert_eq!(
        h.state().project().unique_layout,
        vec!["blinn3-fx".to_string()]
    );
    let after = h.state().baked().cloned().expect("baked");
    let m = &after.decals[0].bake.materials[0];
    println!(
        "editor: shared texels {shared:.3} -> {:.4}, texture {:?}",
        m.shared_fraction,
        [m.footprint.width, m.footprint.height]
    );
    assert!(m.shared_fraction <= 0.01);
    assert!(after.model.original.is_some());
    // The parameter-space view switches to the model's own layout and back.
    h.get_by_label("Parameter space: show the model's own layout (before)")
        .click();
    h.run_steps(2);
    assert!(h.query_by_label("Before: the model's layout").is_some());
    // Undone like any edit.
    h.key_press_modifiers(Modifiers::COMMAND, Key::Z);
    settle(&mut h);
    assert!(h.state().project().unique_layout.is_empty());
}

#[test]
fn angle_limit_and_depth_range_are_shown_on_the_model() {
    let (_dir, _project, mut h) = started();
    h.state_mut().project_mut().decals[0].angle_limit = Some(45.0);
    settle(&mut h);
    let export = h.state().baked().cloned().expect("baked");
    let m = &export.decals[0].bake.materials[0];
    let baked = &export.textures[&m.material];
    let shown = h
        .state()
        .shown_texture(m.material as usize)
        .expect("on the GPU");
    let (mut fading, mut cut, mut full, mut tinted, mut kept) = (0, 0, 0, 0, 0);
    for (k, s) in m.footprint.samples.iter().enumerate() {
        if !s.inside() {
            continue;
        }
        let t = s.texel as usize;
        let differs = shown.texels[t] != baked.texels[t];
        let w = m.weights[k];
        let (i, j) = m.footprint.texel_xy(s.texel);
        // Hatching: only texels on its stripes are tinted.
        if w < 1.0 && !isodecal::engine::pipeline::decal_limits::on_hatch(i, j, w <= 0.0) {
            kept += usize::from(!differs);
            full += 1;
            continue;
        }
        if w >= 1.0 {
            full += 1;
            kept += usize::from(!differs);
        } else {
            if w <= 0.0 {
                cut += 1;
            } else {
                fading += 1;
            }
            tinted += usize::from(differs);
        }
    }
    println!(
        "angle limit 45°: {full} texels full, {fading} fading, {cut} cut; {tinted} tinted, {kept} unchanged"
    );
    assert!(fading > 1000 && cut > 1000, "{fading} {cut}");
    assert_eq!(
        kept, full,
        "texels the limits leave alone are shown as baked"
    );
    // Nearly all: a faint fade can round to the same 16-bit texel.
    assert!(
        tinted * 100 >= (fading + cut) * 99,
        "{tinted} of {}",
        fading + cut
    );
    // The tint goes with the option.
    h.state_mut().set_limits_shown(false);
    h.run_steps(2);
    let plain = h
        .state()
        .shown_texture(m.material as usize)
        .expect("on the GPU");
    assert_eq!(plain.texels, baked.texels);
}

#[test]
fn a_decal_whose_image_went_missing_is_left_out_and_the_others_stay() {
    let repo = common::repo();
    let dir = tempfile::tempdir().expect("temp dir");
    let text = std::fs::read_to_string(repo.join("projects/teapot.ron")).expect("project");
    let text = text.replace("../assets/", &format!("{}/assets/", repo.display()));
    // The second decal's (the lid's) image names a file that does not exist; the first and
    // third keep theirs.
    let text = text.replacen(
        &format!("{}/assets/decal-grid.png", repo.display()),
        "KEEP",
        1,
    );
    let text = text.replacen(
        &format!("{}/assets/decal-grid.png", repo.display()),
        &dir.path().join("gone.png").display().to_string(),
        1,
    );
    let text = text.replace("KEEP", &format!("{}/assets/decal-grid.png", repo.display()));
    let project = dir.path().join("teapot.ron");
    std::fs::write(&project, text).expect("write");
    let mut h = editor(&project);
    settle(&mut h);
    let baked = h
        .state()
        .baked()
        .cloned()
        .expect("the other decals are baked");
    assert_eq!(baked.project_indices(), vec![0, 2]);
    let e = h.state().error().expect("the missing image is named");
    assert!(e.contains("gone.png") && e.contains("'lid'"), "{e}");
    assert_eq!(
        h.state().project().decals.len(),
        3,
        "the project keeps the decal"
    );
}

/// Pixels of the 3D view (between the side panels) that differ from its background.
fn model_pixels(h: &mut Harness<'_, IsodecalApp>) -> usize {
    let image = h.render().expect("render");
    let (w, hgt) = image.dimensions();
    // The middle third of the window lies in the 3D view at the default panel sizes.
    let (x0, x1, y0, y1) = (w * 2 / 5, w * 3 / 5, hgt / 5, hgt * 4 / 5);
    let background = *image.get_pixel(x0 + 4, y1 - 4);
    let mut differing = 0;
    for y in y0..y1 {
        for x in x0..x1 {
            let p = image.get_pixel(x, y);
            let d: u32 = (0..3)
                .map(|c| u32::from(p[c].abs_diff(background[c])))
                .sum();
            differing += usize::from(d > 24);
        }
    }
    differing
}

#[test]
fn a_bake_error_leaves_the_model_on_screen() {
    let dir = tempfile::tempdir().expect("temp dir");
    let project = default_project(dir.path());
    // The only decal hidden from the start: no bake ever succeeds.
    variant(
        &project,
        &project.clone(),
        "opacity: 1.0,",
        "opacity: 1.0, hidden: true,",
    );
    let mut h = editor(&project);
    settle(&mut h);
    let e = h.state().error().expect("the bake says why");
    assert!(e.contains("hidden"), "{e}");
    assert!(h.state().baked().is_none(), "nothing was baked");
    assert!(h.state().shows_model(), "the model is loaded for the view");
    let hidden_from_start = model_pixels(&mut h);
    // Shown, baked, then hidden again: the model stays, only the decal goes.
    h.state_mut()
        .decal_action(isodecal::app::ListAction::SetHidden(0, false));
    settle(&mut h);
    let with_decal = model_pixels(&mut h);
    h.state_mut()
        .decal_action(isodecal::app::ListAction::SetHidden(0, true));
    settle(&mut h);
    let hidden_again = model_pixels(&mut h);
    println!(
        "3D view pixels off the background: hidden from the start {hidden_from_start}, with the decal {with_decal}, hidden again {hidden_again}"
    );
    assert!(hidden_from_start > 5_000, "{hidden_from_start}");
    assert!(hidden_again > 5_000, "{hidden_again}");
    assert!(h.state().error().is_some_and(|e| e.contains("hidden")));
}

#[test]
fn unsaved_changes_are_recovered_after_the_editor_dies() {
    let dir = tempfile::tempdir().expect("temp dir");
    let project = default_project(dir.path());
    let folder = dir.path().join("recovery");
    let on_disk = std::fs::read(&project).expect("project");
    {
        let mut h = editor_recovering(&project, &folder);
        settle(&mut h);
        h.state_mut().set_network(3, 3);
        settle(&mut h);
        assert!(h.state().unsaved());
        // The editor goes away without saving or asking (as a crash or a kill would).
    }
    assert_eq!(std::fs::read(&project).expect("project"), on_disk);
    let mut h = editor_recovering(&project, &folder);
    settle(&mut h);
    assert_eq!(
        network(&h),
        "8x8",
        "the file as it is on disk, until the user says"
    );
    h.get_by_label("Recover").click();
    settle(&mut h);
    assert_eq!(network(&h), "3x3", "the unsaved change is back");
    assert!(h.state().unsaved());
    h.key_press_modifiers(Modifiers::COMMAND, Key::Z);
    settle(&mut h);
    assert_eq!(network(&h), "8x8", "one undo step away from the file");
    h.key_press_modifiers(Modifiers::COMMAND | Modifiers::SHIFT, Key::Z);
    h.key_press_modifiers(Modifiers::COMMAND, Key::S);
    settle(&mut h);
    assert!(!h.state().unsaved());
    drop(h);
    // Saved: nothing is offered any more.
    let mut h = editor_recovering(&project, &folder);
    settle(&mut h);
    assert!(h.query_by_label("Recover").is_none());
    assert_eq!(network(&h), "3x3");
}

#[test]
fn a_relief_decal_is_baked_lit_and_its_channel_cleared_and_undone() {
    let repo = common::repo();
    let dir = tempfile::tempdir().expect("temp dir");
    let text = std::fs::read_to_string(repo.join("projects/relief.ron")).expect("project");
    let text = text.replace("../assets/", &format!("{}/assets/", repo.display()));
    let project = dir.path().join("relief.ron");
    std::fs::write(&project, text).expect("write");
    let mut h = editor(&project);
    settle(&mut h);
    let baked = h.state().baked().cloned().expect("baked");
    let relief = |b: &isodecal::bake::ProjectBake| b.channels.values().any(|c| c.normal.is_some());
    assert!(relief(&baked), "the panel's relief is baked");
    assert_eq!(h.state().selected(), 0);
    assert!(h.state().project().decals[0].normal.is_some());
    let lit_with = h.render().expect("render");
    // The first Clear of the panel's channels is its relief's.
    h.get_all_by_label("Clear")
        .next()
        .expect("a Clear button")
        .click();
    settle(&mut h);
    assert!(
        h.state().project().decals[0].normal.is_none(),
        "relief cleared"
    );
    assert!(
        !relief(h.state().baked().expect("baked")),
        "no relief baked"
    );
    let lit_without = h.render().expect("render");
    let changed = lit_with
        .pixels()
        .zip(lit_without.pixels())
        .filter(|(a, b)| (0..3).any(|k| a[k].abs_diff(b[k]) > 8))
        .count();
    println!("pixels the relief changes in the lit view: {changed}");
    assert!(
        changed > 500,
        "the relief shows in the 3D view ({changed} pixels)"
    );
    h.key_press_modifiers(Modifiers::COMMAND, Key::Z);
    settle(&mut h);
    assert!(
        h.state().project().decals[0].normal.is_some(),
        "undo brings it back"
    );
    assert!(relief(h.state().baked().expect("baked")));
}

#[test]
fn another_model_asks_what_to_do_with_the_decals_and_fits_them() {
    let (_dir, _project, mut h) = started();
    let before = h.state().project().decals[0].clone();
    let teapot = common::repo().join("assets/teapot.glb");
    h.state_mut().apply(isodecal::app::AppCommand::UsePath(
        isodecal::app::path_kind::PathKind::Model,
        teapot,
    ));
    settle(&mut h);
    // The question waits in a window; the decal is where it was.
    h.get_by_label("Fit to the new model").click();
    h.run_steps(2);
    settle(&mut h);
    let after = h.state().project().decals[0].clone();
    let scale = after.size[0] / before.size[0];
    println!(
        "fitted: size ×{scale:.2}, centre {:?} -> {:?}",
        before.center, after.center
    );
    // The teapot's box is about 2.7 times the wine glass's.
    assert!(scale > 1.5 && scale < 5.0, "scaled {scale}");
    assert!((after.size[1] / after.size[0] - before.size[1] / before.size[0]).abs() < 1e-9);
    let bake = h.state().baked().expect("baked on the teapot");
    assert!(bake.decals[0].bake.materials[0].texels_covered > 1000);
}

/// An editor left alone after its bake asks for no more passes: it repaints on input, a running
/// bake or an animation only (it used to resend its title every pass, and each resend asked for
/// the next pass: a whole core, idle).
#[test]
fn an_idle_editor_stops_repainting() {
    let (_dir, _project, mut h) = started();
    let steps = h.try_run();
    assert!(
        steps.is_ok(),
        "the idle editor still asks for passes: {steps:?}"
    );
}

/// Opening any example project changes nothing in it: with each of its decals selected in turn
/// (the properties then show its fields) the project stays as the file has it and is not marked
/// unsaved (the teapot lid's view straight down used to be rewritten to −89.9° on open).
#[test]
fn opening_an_example_project_leaves_it_unchanged() {
    let repo = common::repo();
    for name in [
        "wineglass",
        "teapot",
        "teapot-logo",
        "relief",
        "rock",
        "terrain",
    ] {
        let dir = tempfile::tempdir().expect("temp dir");
        let project = dir.path().join(format!("{name}.ron"));
        variant(
            &repo.join(format!("projects/{name}.ron")),
            &project,
            "../assets/",
            &format!("{}/assets/", repo.display()),
        );
        let on_disk = isodecal::project::load(&project).expect("the example loads");
        let mut h = editor(&project);
        settle(&mut h);
        for decal in &on_disk.decals {
            h.get_by_label(&decal.name).click();
            h.run_steps(3);
            assert!(
                !h.state().unsaved(),
                "{name}: marked unsaved with '{}'",
                decal.name
            );
            assert_eq!(
                h.state().project(),
                &on_disk,
                "{name}: changed with '{}'",
                decal.name
            );
        }
    }
}
