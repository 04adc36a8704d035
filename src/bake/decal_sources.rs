//! A decal's images read as its channels: base colour and emission as sRGB, the normal map,
//! ORM and mask as raw values; every channel of one decal of one aspect, so that they all fill
//! the same frame. SVG files and text are held as vector images until the decal is baked, then
//! drawn at the density its texels need ([`DecalSources::realise`]).

use std::path::{Path, PathBuf};
use std::sync::Arc;

use crate::engine::composite::decal_image::{DecalImage, ImageKind};
use crate::engine::composite::decal_layers::{DecalLayers, NormalLayer};
use crate::engine::composite::text_layout::TextDecal;
use crate::engine::composite::vector_image::VectorImage;
use crate::engine::error::{Error, Result};
use crate::engine::memory_budget::MemoryBudget;
use crate::project::{DecalSpec, NormalGreen, Project};

use super::SceneCache;

/// Widths over heights may differ by this share and still count as one aspect (rounding of
/// image sizes).
const ASPECT_TOLERANCE: f64 = 0.01;

/// Where a channel's image comes from.
pub(super) enum Request {
    /// An image or SVG file.
    File(PathBuf),
    /// A line of text, fonts also looked for in the folder given.
    Text(TextDecal, PathBuf),
}

/// A channel's image as read: pixels, or a vector image to draw once the density is known.
#[derive(Clone)]
pub(super) enum Source {
    Raster(Arc<DecalImage>),
    Vector(Arc<VectorImage>),
}

impl Source {
    fn aspect(&self) -> f64 {
        match self {
            Source::Raster(i) => i.aspect(),
            Source::Vector(v) => v.aspect(),
        }
    }

    fn size(&self) -> String {
        match self {
            Source::Raster(i) => format!("{}×{}", i.width(), i.height()),
            Source::Vector(v) => format!("an SVG of aspect {:.3}", v.aspect()),
        }
    }
}

/// One decal's images, by field, as read.
type Loaded<'a> = Vec<(&'a str, Result<Source>)>;

fn kind(field: &str) -> ImageKind {
    match field {
        "image" => ImageKind::Colour,
        "emissive" => ImageKind::Emissive,
        "normal" => ImageKind::Normal,
        "mask" => ImageKind::Mask,
        _ => ImageKind::Data,
    }
}

/// A decal's channels: the raster ones as layers, the vector ones still to draw.
#[derive(Clone)]
pub(super) struct DecalSources {
    raster: DecalLayers,
    vectors: Vec<(&'static str, Arc<VectorImage>)>,
    normal_green_down: bool,
    normal_strength: f32,
    emissive_strength: f32,
}

impl DecalSources {
    /// The aspect every channel shares, if a vector one sets it.
    pub(super) fn vector_aspect(&self) -> Option<f64> {
        self.vectors.first().map(|(_, v)| v.aspect())
    }

    /// The layers with every vector channel drawn `width` pixels wide (the cache keeps the
    /// drawings of the last bake: an unchanged decal is not drawn again).
    pub(super) fn realise(&self, width: u32, cache: &mut SceneCache) -> DecalLayers {
        let mut layers = self.raster.clone();
        for (field, vector) in &self.vectors {
            let image = cache.drawn(vector, kind(field), width);
            self.place(&mut layers, field, image);
        }
        layers
    }

    fn place(&self, layers: &mut DecalLayers, field: &str, image: Arc<DecalImage>) {
        match field {
            "image" => layers.colour = Some(image),
            "normal" => {
                layers.normal = Some(NormalLayer {
                    image,
                    green_down: self.normal_green_down,
                    strength: self.normal_strength,
                });
            }
            "orm" => layers.orm = Some(image),
            "emissive" => layers.emissive = Some((image, self.emissive_strength)),
            _ => layers.mask = Some(image),
        }
    }
}

/// The channels of each decal `(project index, spec)`, its images taken from `cache` or read;
/// a decal whose image cannot be read, or whose images differ in aspect, gets the error
/// naming the field (`decals[1].mask`).
pub(super) fn decal_sources(
    cache: &mut SceneCache,
    project_path: &Path,
    decals: &[(usize, &DecalSpec)],
    budget: &MemoryBudget,
) -> Vec<Result<DecalSources>> {
    let mut requests: Vec<(Request, String, ImageKind)> = Vec::new();
    let mut owners = Vec::new();
    let folder = project_path.parent().unwrap_or(Path::new(".")).to_owned();
    for (k, (i, d)) in decals.iter().enumerate() {
        if let Some(text) = &d.text {
            requests.push((
                Request::Text(text.clone(), folder.clone()),
                format!("decals[{i}].text"),
                ImageKind::Colour,
            ));
            owners.push((k, "image"));
        }
        for (field, path) in d.sources() {
            requests.push((
                Request::File(Project::resolve(project_path, path)),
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
        Error::InvalidParameter { field, reason } if field.starts_with("text.") => {
            Error::InvalidParameter {
                field: format!("decals[{i}].{field}"),
                reason,
            }
        }
        e => e,
    }
}

fn assemble(i: usize, d: &DecalSpec, loaded: Loaded<'_>) -> Result<DecalSources> {
    let mut sources = DecalSources {
        raster: DecalLayers {
            opacity: d.opacity,
            ..DecalLayers::default()
        },
        vectors: Vec::new(),
        normal_green_down: d.normal_green == NormalGreen::Down,
        normal_strength: d.normal_strength,
        emissive_strength: d.emissive_strength,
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
                        "its image is {}, of another aspect than decals[{i}].{main} (width / height {:.3} against {aspect:.3}); every channel of a decal fills the same frame",
                        image.size(),
                        image.aspect()
                    ),
                });
            }
            Some(_) => {}
        }
        let field = match field {
            "image" => "image",
            "normal" => "normal",
            "orm" => "orm",
            "emissive" => "emissive",
            _ => "mask",
        };
        match image {
            Source::Raster(image) => {
                let mut layers = std::mem::take(&mut sources.raster);
                sources.place(&mut layers, field, image);
                sources.raster = layers;
            }
            Source::Vector(v) => sources.vectors.push((field, v)),
        }
    }
    Ok(sources)
}
