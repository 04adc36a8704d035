//! What a file dialog, a menu entry or a dropped file asks for: which file, and for a decal's
//! image, which of its channels.

use std::path::Path;

use crate::project::DecalSpec;

/// Which file a dialog asks for.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum PathKind {
    /// A project to open.
    OpenProject,
    /// Where to save the project.
    SaveProjectAs,
    /// The model.
    Model,
    /// One of the selected decal's images.
    DecalImage(ImageField),
    /// A folder to export into.
    ExportFolder,
    /// A folder to export into, with `model.glb`.
    ExportGlb,
}

impl PathKind {
    /// The dialog's title, also the menu entry.
    pub fn title(self) -> &'static str {
        match self {
            PathKind::OpenProject => "Open project",
            PathKind::SaveProjectAs => "Save project as",
            PathKind::Model => "Open model",
            PathKind::DecalImage(field) => field.title(),
            PathKind::ExportFolder => "Export into folder",
            PathKind::ExportGlb => "Export model.glb into folder",
        }
    }

    /// The kind a dropped file is used as, by its extension.
    pub fn of_dropped(path: &Path) -> Option<Self> {
        let ext = path
            .extension()
            .map(|e| e.to_string_lossy().to_lowercase())
            .unwrap_or_default();
        match ext.as_str() {
            "ron" => Some(PathKind::OpenProject),
            "glb" | "gltf" => Some(PathKind::Model),
            "png" | "jpg" | "jpeg" | "svg" => Some(PathKind::DecalImage(ImageField::Image)),
            _ => None,
        }
    }
}

/// Which image of a decal.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ImageField {
    /// Base colour.
    Image,
    /// Normal map.
    Normal,
    /// Occlusion, roughness, metallic.
    Orm,
    /// Emission.
    Emissive,
    /// Coverage mask.
    Mask,
}

impl ImageField {
    /// Every field, in the panel's order.
    pub const ALL: [ImageField; 5] = [
        ImageField::Image,
        ImageField::Normal,
        ImageField::Orm,
        ImageField::Emissive,
        ImageField::Mask,
    ];

    /// The panel's label.
    pub fn label(self) -> &'static str {
        match self {
            ImageField::Image => "Colour",
            ImageField::Normal => "Relief (normal)",
            ImageField::Orm => "Occl./rough./metal",
            ImageField::Emissive => "Glow (emissive)",
            ImageField::Mask => "Mask",
        }
    }

    /// The file dialog's title.
    pub fn title(self) -> &'static str {
        match self {
            ImageField::Image => "Choose decal image",
            ImageField::Normal => "Choose the decal's normal map",
            ImageField::Orm => "Choose the decal's occlusion/roughness/metallic image",
            ImageField::Emissive => "Choose the decal's emissive image",
            ImageField::Mask => "Choose the decal's mask",
        }
    }

    /// The field's path in `d`.
    pub fn slot(self, d: &mut DecalSpec) -> &mut Option<String> {
        match self {
            ImageField::Image => &mut d.image,
            ImageField::Normal => &mut d.normal,
            ImageField::Orm => &mut d.orm,
            ImageField::Emissive => &mut d.emissive,
            ImageField::Mask => &mut d.mask,
        }
    }
}
