//! Names for undo steps, read from what changed between two states of the project
//! ("Move 'label'", "Add decal 'emblem'"), for the Edit menu's history.

use crate::project::{DecalSpec, Project};

/// What changed from `before` to `after`, in a few words.
pub fn step_name(before: &Project, after: &Project) -> String {
    if before.model != after.model {
        return "Open model".into();
    }
    if before.unique_layout != after.unique_layout {
        return "Texture space".into();
    }
    let (b, a) = (&before.decals, &after.decals);
    if a.len() > b.len() {
        let new = a.iter().find(|d| !b.contains(d)).unwrap_or(&a[a.len() - 1]);
        return format!("Add decal '{}'", new.name);
    }
    if a.len() < b.len() {
        let gone = b.iter().find(|d| !a.contains(d)).unwrap_or(&b[b.len() - 1]);
        return format!("Delete decal '{}'", gone.name);
    }
    let changed: Vec<(&DecalSpec, &DecalSpec)> = b.iter().zip(a).filter(|(x, y)| x != y).collect();
    match changed.as_slice() {
        [] if before.resolution != after.resolution => "Resolution".into(),
        [] => "Edit".into(),
        [(x, y)] => format!("{} '{}'", decal_change(x, y), y.name),
        _ if b.iter().all(|d| a.contains(d)) => "Reorder decals".into(),
        _ => format!("Edit {} decals", changed.len()),
    }
}

/// The kind of change to one decal.
fn decal_change(x: &DecalSpec, y: &DecalSpec) -> &'static str {
    if x.name != y.name {
        "Rename"
    } else if x.hidden != y.hidden {
        if y.hidden { "Hide" } else { "Show" }
    } else if x.size != y.size {
        "Resize"
    } else if x.up != y.up && x.center == y.center && x.view == y.view {
        "Turn"
    } else if x.center != y.center || x.view != y.view {
        "Move"
    } else if x.sources() != y.sources()
        || x.normal_green != y.normal_green
        || x.normal_strength != y.normal_strength
        || x.emissive_strength != y.emissive_strength
    {
        "Channels of"
    } else if x.mapping != y.mapping {
        "Mapping of"
    } else if x.network != y.network || x.method != y.method || x.tolerance != y.tolerance {
        "Quality of"
    } else if x.opacity != y.opacity {
        "Opacity of"
    } else if x.depth_range != y.depth_range || x.angle_limit != y.angle_limit {
        "Limits of"
    } else {
        "Edit"
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn steps_are_named_by_what_changed() {
        let before = crate::assets_gen::default_project();
        let mut after = before.clone();
        after.decals[0].center[0] += 0.1;
        assert_eq!(step_name(&before, &after), "Move 'label'");
        let mut after = before.clone();
        after.decals[0].size[1] = 2.0;
        assert_eq!(step_name(&before, &after), "Resize 'label'");
        let mut after = before.clone();
        let mut second = after.decals[0].clone();
        second.name = "emblem".into();
        after.decals.push(second);
        assert_eq!(step_name(&before, &after), "Add decal 'emblem'");
        assert_eq!(step_name(&after, &before), "Delete decal 'emblem'");
    }
}
