//! Which parts of the model take the decal (SPEC "Receivers"): a checkbox for each part, those
//! under the decal first. All ticked is every surface (an empty list); a name the project gives
//! that the model lacks stays listed, so that it can be unticked.

use eframe::egui;
use glam::DVec2;

use crate::bake::LoadedModel;
use crate::engine::frame::Frame;
use crate::engine::pipeline::receivers::{part_of, parts};
use crate::project::DecalSpec;

/// Rays across the frame each way that find the parts under it.
const PROBES: usize = 12;

/// The parts the frame's rays meet first (a sample of `PROBES`² rays along V).
pub fn parts_under(model: &LoadedModel, frame: &Frame) -> Vec<String> {
    let scene = &model.prepared.scene;
    let mut out: Vec<String> = Vec::new();
    for i in 0..PROBES {
        for j in 0..PROBES {
            let at = DVec2::new(
                (i as f64 + 0.5) / PROBES as f64,
                (j as f64 + 0.5) / PROBES as f64,
            );
            let hit = model.prepared.bvh.first_hit(frame.point_at(at), frame.view);
            if let Some(name) = hit.and_then(|(_, tri)| part_of(scene, tri))
                && !out.iter().any(|o| o == name)
            {
                out.push(name.to_owned());
            }
        }
    }
    out
}

/// The checkboxes, editing `d.receivers`; `under` are the parts under the decal.
pub fn receivers_ui(ui: &mut egui::Ui, d: &mut DecalSpec, model: &LoadedModel, under: &[String]) {
    let all = parts(&model.prepared.scene);
    let mut listed: Vec<String> = under.to_vec();
    listed.extend(all.iter().filter(|p| !under.contains(p)).cloned());
    listed.extend(
        d.receivers
            .iter()
            .filter(|r| !all.contains(r))
            .cloned()
            .collect::<Vec<_>>(),
    );
    let mut on: Vec<bool> = listed
        .iter()
        .map(|p| d.receivers.is_empty() || d.receivers.contains(p))
        .collect();
    let summary = if d.receivers.is_empty() {
        "every surface".to_owned()
    } else {
        format!("{} of {} parts", d.receivers.len(), all.len())
    };
    egui::CollapsingHeader::new(format!("Receivers: {summary}"))
        .id_salt("receivers")
        .show(ui, |ui| {
            let mut changed = false;
            for (k, name) in listed.iter().enumerate() {
                let mut label = name.clone();
                if under.contains(name) {
                    label.push_str("  (under the decal)");
                } else if !all.contains(name) {
                    label.push_str("  (not in the model)");
                }
                changed |= ui.checkbox(&mut on[k], label).changed();
            }
            if changed {
                // Nothing ticked would read as every surface: the last tick stays.
                if let Some(r) = chosen(&listed, &on, &all) {
                    d.receivers = r;
                }
            }
        });
}

/// The receivers list the ticks give: empty when every part of the model is ticked; none when
/// nothing is.
fn chosen(listed: &[String], on: &[bool], all: &[String]) -> Option<Vec<String>> {
    let ticked: Vec<String> = listed
        .iter()
        .zip(on)
        .filter(|(_, t)| **t)
        .map(|(n, _)| n.clone())
        .collect();
    if ticked.is_empty() {
        None
    } else if ticked.len() == all.len() && all.iter().all(|p| ticked.contains(p)) {
        Some(Vec::new())
    } else {
        Some(ticked)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn names(v: &[&str]) -> Vec<String> {
        v.iter().map(|s| (*s).to_owned()).collect()
    }

    #[test]
    fn all_ticked_is_every_surface_and_one_unticked_lists_the_rest() {
        let all = names(&["body", "lid", "spout"]);
        assert_eq!(chosen(&all, &[true, true, true], &all), Some(Vec::new()));
        assert_eq!(
            chosen(&all, &[true, false, true], &all),
            Some(names(&["body", "spout"]))
        );
        assert_eq!(chosen(&all, &[false, false, false], &all), None);
        // A name the model lacks, still ticked, keeps the list from meaning every surface.
        let listed = names(&["body", "lid", "spout", "door"]);
        assert_eq!(
            chosen(&listed, &[true, true, true, true], &all),
            Some(names(&["body", "lid", "spout", "door"]))
        );
        assert_eq!(
            chosen(&listed, &[true, true, true, false], &all),
            Some(Vec::new())
        );
    }
}
