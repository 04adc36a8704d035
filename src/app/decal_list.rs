//! The project's decals as a list in the editor: select, add, duplicate, delete, reorder
//! (later over earlier), hide. Each is an ordinary edit of the project, so undo covers it.

use eframe::egui;

use crate::project::{DecalSpec, Project};

/// One list action.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ListAction {
    /// Select a decal.
    Select(usize),
    /// A new decal beside the selected one.
    Add,
    /// A copy of the selected decal.
    Duplicate,
    /// Remove the selected decal (the last one stays).
    Delete,
    /// Move the selected decal one place toward the top (composited later) or the bottom.
    Move(isize),
    /// Show or hide a decal.
    SetHidden(usize, bool),
}

/// A name not used by any decal of `project`, from `base`.
fn unique_name(project: &Project, base: &str) -> String {
    let taken = |n: &str| project.decals.iter().any(|d| d.name == n);
    if !taken(base) {
        return base.to_owned();
    }
    (2..)
        .map(|k| format!("{base} {k}"))
        .find(|n| !taken(n))
        .unwrap_or_else(|| base.to_owned())
}

/// Applies `action` to `project` with `selected` the current decal; returns the new selection.
pub fn apply(project: &mut Project, selected: usize, action: ListAction) -> usize {
    let n = project.decals.len();
    let selected = selected.min(n.saturating_sub(1));
    match action {
        ListAction::Select(i) => i.min(n.saturating_sub(1)),
        ListAction::Add | ListAction::Duplicate => {
            let Some(source) = project.decals.get(selected) else {
                return selected;
            };
            let mut d: DecalSpec = source.clone();
            if action == ListAction::Add {
                // Beside the selected one, so it is seen at once.
                let right = glam::DVec3::from_array(d.view)
                    .cross(glam::DVec3::from_array(d.up))
                    .normalize_or_zero();
                let c = glam::DVec3::from_array(d.center) + right * (0.6 * d.size[0]);
                d.center = c.to_array();
                d.name = unique_name(project, "decal");
                d.hidden = false;
            } else {
                d.name = unique_name(project, &format!("{} copy", source.name));
            }
            project.decals.insert(selected + 1, d);
            selected + 1
        }
        ListAction::Delete => {
            if n > 1 {
                project.decals.remove(selected);
            }
            selected.min(project.decals.len() - 1)
        }
        ListAction::Move(delta) => {
            let to = selected as isize + delta;
            if to < 0 || to as usize >= n {
                return selected;
            }
            project.decals.swap(selected, to as usize);
            to as usize
        }
        ListAction::SetHidden(i, hidden) => {
            if let Some(d) = project.decals.get_mut(i) {
                d.hidden = hidden;
            }
            selected
        }
    }
}

/// The list, top of the stack first (drawn last over the others); the action the user took.
pub fn list_ui(ui: &mut egui::Ui, project: &Project, selected: usize) -> Option<ListAction> {
    let mut action = None;
    ui.horizontal(|ui| {
        ui.heading("Decals");
        if ui
            .button("Add")
            .on_hover_text("A new decal beside the selected one")
            .clicked()
        {
            action = Some(ListAction::Add);
        }
        if ui.button("Duplicate").clicked() {
            action = Some(ListAction::Duplicate);
        }
        let can_delete = project.decals.len() > 1;
        if ui
            .add_enabled(can_delete, egui::Button::new("Delete"))
            .clicked()
        {
            action = Some(ListAction::Delete);
        }
    });
    for i in (0..project.decals.len()).rev() {
        let d = &project.decals[i];
        ui.horizontal(|ui| {
            let mut shown = !d.hidden;
            if ui.checkbox(&mut shown, "").on_hover_text("Shown").changed() {
                action = Some(ListAction::SetHidden(i, !shown));
            }
            let label = if d.hidden {
                egui::RichText::new(&d.name).weak()
            } else {
                egui::RichText::new(&d.name)
            };
            if ui.selectable_label(i == selected, label).clicked() {
                action = Some(ListAction::Select(i));
            }
            if i == selected {
                if ui
                    .small_button("Up")
                    .on_hover_text("Over the decal above")
                    .clicked()
                {
                    action = Some(ListAction::Move(1));
                }
                if ui.small_button("Down").clicked() {
                    action = Some(ListAction::Move(-1));
                }
            }
        });
    }
    action
}

/// The one decal left when the artist removes the decals for a new model: every setting at its
/// default (no limits, channels, network or opacity carried over from `old`), only its colour
/// image kept (a decal needs one; where `old` had none, its other images), and a frame of the
/// image's aspect (`width / height`, 1 where unknown).
pub fn fresh_decal(old: &DecalSpec, image_aspect: Option<f64>) -> DecalSpec {
    let mut d = DecalSpec {
        image: old.image.clone(),
        ..DecalSpec::default()
    };
    if d.image.is_none() {
        (d.normal, d.orm, d.emissive) = (old.normal.clone(), old.orm.clone(), old.emissive.clone());
    }
    let aspect = image_aspect
        .filter(|a| a.is_finite() && *a > 0.0)
        .unwrap_or(1.0);
    d.size = [aspect, 1.0];
    d
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn add_duplicate_move_hide_delete() {
        let mut p = crate::assets_gen::default_project();
        let s = apply(&mut p, 0, ListAction::Add);
        assert_eq!(
            (s, p.decals.len(), p.decals[1].name.as_str()),
            (1, 2, "decal")
        );
        assert_ne!(p.decals[1].center, p.decals[0].center);
        let s = apply(&mut p, s, ListAction::Duplicate);
        assert_eq!((s, p.decals[2].name.as_str()), (2, "decal copy"));
        assert_eq!(p.decals[2].center, p.decals[1].center);
        let s = apply(&mut p, s, ListAction::Move(-1));
        assert_eq!((s, p.decals[1].name.as_str()), (1, "decal copy"));
        assert_eq!(
            apply(&mut p, 0, ListAction::Move(-1)),
            0,
            "the bottom stays"
        );
        apply(&mut p, s, ListAction::SetHidden(0, true));
        assert!(p.decals[0].hidden);
        let s = apply(&mut p, 2, ListAction::Delete);
        assert_eq!((s, p.decals.len()), (1, 2));
        apply(&mut p, 0, ListAction::Delete);
        let s = apply(&mut p, 0, ListAction::Delete);
        assert_eq!((s, p.decals.len()), (0, 1), "the last decal stays");
    }

    #[test]
    fn a_fresh_decal_keeps_only_its_image_and_takes_its_aspect() {
        let mut old = crate::assets_gen::default_project().decals[0].clone();
        old.name = "logo".into();
        old.angle_limit = Some(80.0);
        old.depth_range = Some(0.2);
        old.normal = Some("relief.png".into());
        old.orm = Some("orm.png".into());
        old.opacity = 0.5;
        let d = super::fresh_decal(&old, Some(2.0));
        assert_eq!(d.image, old.image);
        assert_eq!(d.size, [2.0, 1.0]);
        let expected = DecalSpec {
            image: old.image.clone(),
            size: [2.0, 1.0],
            ..DecalSpec::default()
        };
        assert_eq!(d, expected);
    }
}
