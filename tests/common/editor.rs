//! The editor under egui_kittest with the wgpu renderer, for the UI tests.

use std::path::Path;
use std::time::{Duration, Instant};

use egui_kittest::Harness;
use egui_kittest::kittest::Queryable as _;
use isodecal::app::IsodecalApp;

/// The editor on `project`, its recovery files in a folder of the test run's own.
pub fn editor(project: &Path) -> Harness<'static, IsodecalApp> {
    // Recovery files of the tests' projects stay out of the user's state folder.
    let folder = std::env::temp_dir().join(format!("isodecal-ui-recovery-{}", std::process::id()));
    editor_recovering(project, &folder)
}

/// Steps until the background bake has caught up with the document.
pub fn settle(h: &mut Harness<'_, IsodecalApp>) {
    let start = Instant::now();
    loop {
        h.step();
        if !h.state().busy() && (h.state().baked().is_some() || h.state().error().is_some()) {
            break;
        }
        assert!(
            start.elapsed() < Duration::from_secs(180),
            "the bake did not finish"
        );
        std::thread::sleep(Duration::from_millis(20));
    }
    h.run_steps(2);
}

/// The editor on `project`, keeping recovery files in `folder`.
pub fn editor_recovering(project: &Path, folder: &Path) -> Harness<'static, IsodecalApp> {
    let (path, folder) = (project.to_owned(), folder.to_owned());
    Harness::builder()
        .with_size([1480.0, 860.0])
        .with_accessibility_check(false)
        .wgpu()
        .build_eframe(move |cc| {
            let recovery = isodecal::app::recovery::Recovery::new(Some(folder));
            IsodecalApp::with_recovery(cc, path, recovery)
        })
}

/// Moves the pointer to `pos`, then presses or releases the primary button there if asked.
pub fn pointer(h: &mut Harness<'_, IsodecalApp>, pos: eframe::egui::Pos2, pressed: Option<bool>) {
    h.event(eframe::egui::Event::PointerMoved(pos));
    if let Some(pressed) = pressed {
        h.event(eframe::egui::Event::PointerButton {
            pos,
            button: eframe::egui::PointerButton::Primary,
            pressed,
            modifiers: eframe::egui::Modifiers::NONE,
        });
    }
    h.run_steps(1);
}

/// A click (press and release) at `pos`.
pub fn click(h: &mut Harness<'_, IsodecalApp>, pos: eframe::egui::Pos2) {
    for pressed in [None, Some(true), Some(false)] {
        pointer(h, pos, pressed);
    }
}

/// The widget labelled (or, for a combo box, showing) `label`.
pub fn widget<'h>(h: &'h Harness<'_, IsodecalApp>, label: &'h str) -> egui_kittest::Node<'h> {
    h.query_by_label(label)
        .or_else(|| h.query_by_value(label))
        .unwrap_or_else(|| panic!("no widget '{label}'"))
}

/// Scrolls the widget labelled `label` into view and clicks it with the pointer.
pub fn press(h: &mut Harness<'_, IsodecalApp>, label: &str) {
    widget(h, label).scroll_to_me();
    // The panel scrolls smoothly: wait until the widget has stayed put for a few frames.
    let mut at = widget(h, label).rect().center();
    let mut still = 0;
    for _ in 0..240 {
        h.run_steps(1);
        let now = widget(h, label).rect().center();
        still = if now == at { still + 1 } else { 0 };
        at = now;
        if still == 10 {
            break;
        }
    }
    click(h, at);
}
