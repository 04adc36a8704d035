//! A decal's images read as its channels: base colour and emission as sRGB, the normal map,
//! ORM and mask as raw values; every channel of one decal of one aspect, so that they all fill
//! the same frame.

use std::path::{Path, PathBuf};
use std::sync::Arc;

use crate::engine::composite::decal_image::{DecalImage, ImageKind};
use crate::engine::composite::decal_layers::{DecalLayers, NormalLayer};
use crate::engine::error::{Error, Result};
use crate::engine::memory_budget::MemoryBudget;
use crate::project::{DecalSpec, NormalGreen, Project};

use super::SceneCache;

/// Widths over heights may differ by this share and still count as one aspect (rounding of
/// image sizes).
const ASPECT_TOLERANCE: f64 = 0.01;

/// One decal's images, by field, as read.
type Loaded<'a> = Vec<(&'a str, Result<Arc<DecalImage>>)>;

fn kind(field: &str) -> ImageKind {
    match field {
        "image" => ImageKind::Colour,
        "emissive" => ImageKind::Emissive,
        "normal" => ImageKind::Normal,
        "mask" => ImageKind::Mask,
        _ => ImageKind::Data,
    }
}

/// The layers of each decal `(project index, spec)`, its images taken from `cache` or decoded;
/// a decal whose image cannot be read, or whose images differ in aspect, gets the error
/// naming the field (`decals[1].mask`).
pub(super) fn decal_layers(
    cache: &mut SceneCache,
    project_path: &Path,
    decals: &[(usize, &DecalSpec)],
    budget: &MemoryBudget,
) -> Vec<Result<DecalLayers>> {
    let mut requests: Vec<(PathBuf, String, ImageKind)> = Vec::new();
    let mut owners = Vec::new();
    for (k, (i, d)) in decals.iter().enumerate() {
        for (field, path) in d.sources() {
            requests.push((
                Project::resolve(project_path, path),
                format!("decals[{i}].{field}"),
                kind(field),
            ));
            owners.push((k, field));
        }
    }
    let mut images: Vec<Loaded<'_>> = decals.iter().map(|_| Vec::new()).collect();
    for ((k, field), image) in owners.into_iter().zip(cache.images(&requests, budget)) {
        images[k].push((field, image));
    }
    decals
        .iter()
        .zip(images)
        .map(|(&(i, d), loaded)| assemble(i, d, loaded))
        .collect()
}

/// A decal image's read or decode error with the field that names the file.
fn named(i: usize, field: &str, e: Error) -> Error {
    let field = |path: &Path| format!("decals[{i}].{field} ({})", path.display());
    match e {
        Error::Read { path, source } => Error::InvalidParameter {
            field: field(&path),
            reason: format!("cannot read the file: {source}"),
        },
        Error::Image { path, reason } => Error::InvalidParameter {
            field: field(&path),
            reason: format!("cannot decode the image: {reason}"),
        },
        e => e,
    }
}

fn assemble(i: usize, d: &DecalSpec, loaded: Loaded<'_>) -> Result<DecalLayers> {
    let mut layers = DecalLayers {
        opacity: d.opacity,
        ..DecalLayers::default()
    };
    let mut first: Option<(&str, f64)> = None;
    for (field, image) in loaded {
        let image = image.map_err(|e| named(i, field, e))?;
        match first {
            None => first = Some((field, image.aspect())),
            Some((main, aspect)) if (image.aspect() / aspect - 1.0).abs() > ASPECT_TOLERANCE => {
                return Err(Error::InvalidParameter {
                    field: format!("decals[{i}].{field}"),
                    reason: format!(
                        "its image is {}×{}, of another aspect than decals[{i}].{main} (width / height {:.3} against {aspect:.3}); every channel of a decal fills the same frame",
                        image.width(),
                        image.height(),
                        image.aspect()
                    ),
                });
            }
            Some(_) => {}
        }
        match field {
            "image" => layers.colour = Some(image),
            "normal" => {
                layers.normal = Some(NormalLayer {
                    image,
                    green_down: d.normal_green == NormalGreen::Down,
                    strength: d.normal_strength,
                });
            }
            "orm" => layers.orm = Some(image),
            "emissive" => layers.emissive = Some((image, d.emissive_strength)),
            _ => layers.mask = Some(image),
        }
    }
    Ok(layers)
}
