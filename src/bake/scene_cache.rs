//! What bakes keep between calls: the model (loaded again only when its file changes, laid out
//! again only when the layouts asked for change), the decoded decal images and each decal's
//! bake, keyed by a hash of the parameters it depends on.

use std::collections::BTreeMap;
use std::hash::{Hash as _, Hasher as _};
use std::path::{Path, PathBuf};
use std::sync::Arc;

use crate::engine::composite::decal_image::{DecalImage, ImageKind};
use crate::engine::composite::text_layout::{TextDecal, font_database, layout};
use crate::engine::composite::vector_image::VectorImage;
use crate::engine::error::{Error, Result};
use crate::engine::import::gltf_scene;
use crate::engine::memory_budget::MemoryBudget;
use crate::engine::network::Network;
use crate::engine::pipeline::auto::AutoOutcome;
use crate::engine::pipeline::{DecalBake, Detail};
use crate::engine::scene::Scene;
use crate::project::DecalSpec;

use super::LoadedModel;
use super::decal_sources::{Request, Source};

/// A file's identity for the cache: its path and modification time.
type FileKey = (PathBuf, Option<std::time::SystemTime>);

fn file_key(path: &Path) -> FileKey {
    let modified = std::fs::metadata(path).and_then(|m| m.modified()).ok();
    (path.to_owned(), modified)
}

/// What an image is read from: a file, or a text and the folder its fonts may be in.
#[derive(Clone, Debug, PartialEq, Eq, PartialOrd, Ord)]
enum SourceKey {
    File(FileKey),
    Text(TextKey, FileKey),
}

/// A text decal, ordered by its fields.
type TextKey = TextDecal;

/// Whether a decal's file is an SVG (by its name: `.svg`, any case).
fn is_svg(path: &Path) -> bool {
    path.extension()
        .and_then(|e| e.to_str())
        .is_some_and(|e| e.eq_ignore_ascii_case("svg"))
}

/// The vector image a request names: an SVG file parsed, or a text laid out.
fn read_vector(request: &Request) -> Result<VectorImage> {
    match request {
        Request::File(path) => {
            let bytes = crate::engine::import::files::read_regular_file_within(
                path,
                crate::engine::composite::vector_image::MAX_SVG_BYTES,
            )
            .map_err(|e| match e {
                Error::Model { path, reason } => Error::Image { path, reason },
                e => e,
            })?;
            VectorImage::parse(&bytes, path, font_database(path.parent()))
        }
        Request::Text(text, dir) => layout(text, font_database(Some(dir))),
    }
}

/// A decal baked, with the network it used and how `auto` chose it.
pub(super) type CachedBake = (Arc<DecalBake>, Network, Option<AutoOutcome>);

/// What a decal's bake depends on: a hash of its parameters but its name, image and opacity
/// (those only change the composite) and of the resolution, and the detail it was baked at
/// (kept apart: a drag's previews do not push out the decal's full bake).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(super) struct BakeKey {
    parameters: u64,
    detail: Detail,
}

impl BakeKey {
    pub(super) fn new(d: &DecalSpec, detail: Detail, resolution: u32) -> Self {
        // Every field named, none skipped by `..`: a field added to DecalSpec does not compile
        // here until it is either hashed or said to change the composite only.
        let DecalSpec {
            // The composite only: the decal's images and how they blend over the texture.
            name: _,
            image: _,
            text: _,
            normal: _,
            normal_green: _,
            normal_strength: _,
            orm: _,
            emissive: _,
            emissive_strength: _,
            mask: _,
            opacity: _,
            // A hidden decal is not baked at all.
            hidden: _,
            // The twin is a decal of its own, with its own key.
            mirror: _,
            mirror_image: _,
            // The bake: where the decal lands and how its map is made.
            center,
            view,
            up,
            size,
            network,
            tolerance,
            method,
            mapping,
            depth_range,
            angle_limit,
            receivers,
        } = d;
        let mut h = std::collections::hash_map::DefaultHasher::new();
        let floats = center
            .iter()
            .chain(view)
            .chain(up)
            .chain(size)
            .chain(tolerance.iter())
            .chain(depth_range.iter())
            .chain(angle_limit.iter());
        for x in floats {
            x.to_bits().hash(&mut h);
        }
        // Options are told apart from each other by their presence.
        (tolerance.is_some(), depth_range.is_some()).hash(&mut h);
        angle_limit.is_some().hash(&mut h);
        (network, method, mapping, resolution, receivers).hash(&mut h);
        Self {
            parameters: h.finish(),
            detail,
        }
    }
}

/// A model loaded and prepared once, decal images decoded once, and each decal's bake kept,
/// reused while their files and parameters are unchanged (changing one decal re-bakes that decal
/// and the composite only).
#[derive(Default)]
pub struct SceneCache {
    file: Option<FileKey>,
    original: Option<Arc<Scene>>,
    model: Option<(LayoutKey, LoadedModel)>,
    images: BTreeMap<(SourceKey, ImageKind), Arc<DecalImage>>,
    vectors: BTreeMap<SourceKey, Arc<VectorImage>>,
    drawn: Vec<(Arc<VectorImage>, ImageKind, u32, Arc<DecalImage>)>,
    bakes: Vec<(BakeKey, CachedBake)>,
}

/// The materials given a unique layout and the resolution of textureless ones.
type LayoutKey = (Vec<String>, u32);

impl SceneCache {
    /// An empty cache.
    pub fn new() -> Self {
        Self::default()
    }

    /// The model at `path` with the layouts `unique_layout` asks for (its images decoded within
    /// `budget`): read again only when its
    /// file changed, laid out again only when the layouts or the resolution changed.
    ///
    /// # Errors
    /// As [`LoadedModel::load`].
    pub fn model(
        &mut self,
        path: &Path,
        unique_layout: &[String],
        resolution: u32,
        budget: MemoryBudget,
    ) -> Result<LoadedModel> {
        let key = file_key(path);
        if self.file.as_ref() != Some(&key) || self.original.is_none() {
            self.original = Some(Arc::new(gltf_scene::scene_within(path, budget)?));
            self.file = Some(key);
            self.model = None;
            self.bakes.clear();
        }
        let layout_key = (unique_layout.to_vec(), resolution);
        if let Some((k, loaded)) = &self.model
            && *k == layout_key
        {
            return Ok(loaded.clone());
        }
        let original = self.original.clone().ok_or(Error::Cancelled)?;
        let loaded = LoadedModel::from_scene(original, unique_layout, resolution)?;
        self.model = Some((layout_key, loaded.clone()));
        self.bakes.clear();
        Ok(loaded)
    }

    /// The decal images `requests` ask for (each read as its kind says; SVG files and text as
    /// vector images), read where the cache does not hold them (each with its own error);
    /// images no longer used are dropped.
    pub(super) fn images(
        &mut self,
        requests: &[(Request, String, ImageKind)],
        budget: &MemoryBudget,
    ) -> Vec<Result<Source>> {
        let mut kept = BTreeMap::new();
        let mut kept_vectors = BTreeMap::new();
        let mut out = Vec::new();
        for (request, field, kind) in requests {
            let (key, vector) = match request {
                Request::File(path) if is_svg(path) => (SourceKey::File(file_key(path)), true),
                Request::File(path) => (SourceKey::File(file_key(path)), false),
                Request::Text(text, dir) => (SourceKey::Text(text.clone(), file_key(dir)), true),
            };
            let image = if vector {
                let found = self.vectors.get(&key).or_else(|| kept_vectors.get(&key));
                let v = match found {
                    Some(v) => Ok(Arc::clone(v)),
                    None => read_vector(request).map(Arc::new),
                };
                if let Ok(v) = &v {
                    kept_vectors.insert(key, Arc::clone(v));
                }
                v.map(Source::Vector)
            } else {
                let key = (key, *kind);
                let image = match self.images.get(&key).or_else(|| kept.get(&key)) {
                    Some(i) => Ok(Arc::clone(i)),
                    None => match request {
                        Request::File(path) => {
                            DecalImage::load_as(path, budget, field, *kind).map(Arc::new)
                        }
                        Request::Text(..) => Err(Error::Cancelled),
                    },
                };
                if let Ok(i) = &image {
                    kept.insert(key, Arc::clone(i));
                }
                image.map(Source::Raster)
            };
            out.push(image);
        }
        self.images = kept;
        self.vectors = kept_vectors;
        out
    }

    /// `vector` drawn `width` pixels wide as `kind` reads it, drawn again only when the last
    /// bake did not draw it so.
    pub(super) fn drawn(
        &mut self,
        vector: &Arc<VectorImage>,
        kind: ImageKind,
        width: u32,
    ) -> Arc<DecalImage> {
        if let Some((_, _, _, image)) = self
            .drawn
            .iter()
            .find(|(v, k, w, _)| Arc::ptr_eq(v, vector) && *k == kind && *w == width)
        {
            return Arc::clone(image);
        }
        let image = Arc::new(vector.draw(width, kind));
        // The drawings of other vector images and widths stay while the cache holds them.
        self.drawn.retain(|(v, k, _, _)| {
            !(Arc::ptr_eq(v, vector) && *k == kind) && Arc::strong_count(v) > 1
        });
        self.drawn
            .push((Arc::clone(vector), kind, width, Arc::clone(&image)));
        image
    }

    pub(super) fn bake(&self, key: &BakeKey) -> Option<CachedBake> {
        self.bakes
            .iter()
            .find(|(k, _)| k == key)
            .map(|(_, b)| b.clone())
    }

    /// Keeps `fresh`, and the bakes at other details of the same decals (a drag's previews do not
    /// push out the full bakes of the decals it leaves alone).
    pub(super) fn keep_bakes(&mut self, fresh: Vec<(BakeKey, CachedBake)>) {
        let mut kept: Vec<(BakeKey, CachedBake)> = std::mem::take(&mut self.bakes)
            .into_iter()
            .filter(|(k, _)| {
                fresh.iter().any(|(f, _)| f.parameters == k.parameters)
                    && !fresh.iter().any(|(f, _)| f == k)
            })
            .collect();
        kept.extend(fresh);
        self.bakes = kept;
    }
}
