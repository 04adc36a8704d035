//! A project exported: every decal baked and composited in order into its materials' textures.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::time::Instant;

use rayon::prelude::*;

use crate::engine::adaptive_network::{
    AutoOutcome, AutoSettings, DEFAULT_TOLERANCE, bake_decal_auto,
};
use crate::engine::decal_image::DecalImage;
use crate::engine::decal_limits;
use crate::engine::error::{Error, Result};
use crate::engine::error_heat::heat_texture;
use crate::engine::frame::Frame;
use crate::engine::gltf_import;
use crate::engine::network::{Network, NetworkChoice};
use crate::engine::pipeline::{
    BakeControl, DecalBake, Detail, Method, PreparedScene, bake_decal_under,
};
use crate::engine::resample::{composite, composite_gutter};
use crate::engine::scene::{Scene, Texture};
use crate::engine::seam_padding::used_texels;
use crate::engine::unique_layout::{MaterialLayout, relayout};
use crate::project::Project;

use super::encode;
use super::report::{DecalReport, ExportTimings, LayoutReport, MaterialReport, Report};

/// Settings of an export beyond the project.
#[derive(Clone, Debug, Default)]
pub struct ExportOptions {
    /// Overrides the project's resolution for materials without a texture.
    pub resolution: Option<u32>,
    /// Bake only: no PNG or EXR encoding (the editor's live preview).
    pub bake_only: bool,
    /// Texture sampling (reduced for the editor's preview while dragging).
    pub detail: Detail,
    /// Also write `<map name>.error.png` per decal and material: the isometry error of each
    /// covered texel as a heat map from 0 to [`ERROR_MAP_TOP_PX`] decal pixels.
    pub error_maps: bool,
    /// Also write `model.glb`: the model with the decorated materials' new textures (and new
    /// layouts) embedded.
    pub glb: bool,
}

/// Top of the exported error maps' scale, decal pixels (magenta above).
pub const ERROR_MAP_TOP_PX: f64 = 2.0;

/// An export in memory: the files and the report, before anything is written.
pub struct Export {
    /// File name and bytes, `report.json` last.
    pub files: Vec<(String, Vec<u8>)>,
    /// The report.
    pub report: Report,
    /// Each shown decal's bake (curves and maps), for callers that show them.
    pub bakes: Vec<Arc<DecalBake>>,
    /// The scene the decals were baked on.
    pub prepared: Arc<PreparedScene>,
    /// The model with its unique layouts (the source of `prepared`).
    pub model: LoadedModel,
    /// The composited texture of every material a decal reached.
    pub textures: BTreeMap<u32, Texture>,
    /// Width in pixels of each baked decal's image (errors in decal pixels).
    pub decal_widths: Vec<u32>,
    /// The project's index of the decal of each bake (hidden decals are not baked).
    pub decal_of_bake: Vec<usize>,
    /// Decals a bake for the editor left out, and why (an image that cannot be read).
    pub left_out: Vec<String>,
}

fn ms(t: Instant) -> f64 {
    t.elapsed().as_secs_f64() * 1e3
}

/// A material name made safe for a file name.
pub fn file_safe(name: &str) -> String {
    let s: String = name
        .chars()
        .map(|c| {
            if c.is_ascii_alphanumeric() || c == '-' || c == '_' || c == '.' {
                c
            } else {
                '_'
            }
        })
        .collect();
    let s = s.trim_matches('.').to_owned();
    if s.is_empty() { "unnamed".into() } else { s }
}

fn field(i: usize, e: Error) -> Error {
    match e {
        Error::InvalidParameter { field, reason } => Error::InvalidParameter {
            field: format!("decals[{i}].{field}"),
            reason,
        },
        other => other,
    }
}

/// Bakes and encodes a project (paths relative to `project_path`) without writing anything.
///
/// # Errors
/// Any [`Error`] of loading, parameters or a frame that hits nothing; nothing is written.
pub fn export_project(
    project: &Project,
    project_path: &Path,
    options: &ExportOptions,
) -> Result<Export> {
    export_project_on(project, project_path, options, None, &|| false)
}

/// A file's identity for the caches: its path and modification time.
type FileKey = (PathBuf, Option<std::time::SystemTime>);

fn file_key(path: &Path) -> FileKey {
    let modified = std::fs::metadata(path).and_then(|m| m.modified()).ok();
    (path.to_owned(), modified)
}

/// A decal baked, with the network it used and how `auto` chose it.
type CachedBake = (Arc<DecalBake>, Network, Option<AutoOutcome>);

/// What a decal's bake depends on: its parameters but its name, image and opacity (those only
/// change the composite), the detail and the resolution.
fn bake_key(d: &crate::project::DecalSpec, detail: Detail, resolution: u32) -> BakeKey {
    let mut key = d.clone();
    key.name.clear();
    key.image.clear();
    key.opacity = 1.0;
    (format!("{key:?}|{resolution}"), detail)
}

/// A decal's parameters (as text) and the detail it was baked at.
type BakeKey = (String, Detail);

/// A model loaded and prepared once, decal images decoded once, and each decal's bake kept, reused
/// while their files and parameters are unchanged (the editor's bakes: changing one decal re-bakes
/// that decal and the composite only).
pub struct SceneCache {
    key: Option<FileKey>,
    original: Option<Arc<Scene>>,
    model: Option<(LayoutKey, LoadedModel)>,
    images: BTreeMap<FileKey, Arc<DecalImage>>,
    bakes: Vec<(BakeKey, CachedBake)>,
}

/// The materials given a unique layout and the resolution of textureless ones.
type LayoutKey = (Vec<String>, u32);

/// The model as the decals see it: prepared, with the unique layouts made for it.
#[derive(Clone)]
pub struct LoadedModel {
    /// The scene the decals are baked on (over the new layouts where there are some).
    pub prepared: Arc<PreparedScene>,
    /// The materials laid out anew.
    pub layouts: Arc<Vec<MaterialLayout>>,
    /// The scene as the file has it, when some material was laid out anew.
    pub original: Option<Arc<Scene>>,
    /// Time spent on the layouts, milliseconds.
    pub layout_ms: f64,
}

impl LoadedModel {
    /// Loads `model` and lays out the materials `unique_layout` names.
    ///
    /// # Errors
    /// As [`gltf_import::scene`]; [`Error::InvalidParameter`] when a layout cannot be made.
    /// A material the model does not have is left out with a warning (see [`layout_requests`]).
    pub fn load(model: &Path, unique_layout: &[String], resolution: u32) -> Result<Self> {
        Self::from_scene(
            Arc::new(gltf_import::scene(model)?),
            unique_layout,
            resolution,
        )
    }

    fn from_scene(scene: Arc<Scene>, unique_layout: &[String], resolution: u32) -> Result<Self> {
        if unique_layout.is_empty() {
            let scene = Arc::try_unwrap(scene).unwrap_or_else(|s| (*s).clone());
            return Ok(Self {
                prepared: Arc::new(PreparedScene::new(scene)),
                layouts: Arc::new(Vec::new()),
                original: None,
                layout_ms: 0.0,
            });
        }
        let t = Instant::now();
        let (requests, warnings) = layout_requests(&scene, unique_layout, resolution);
        let relaid = relayout(&scene, &requests)?;
        let layout_ms = ms(t);
        let mut relaid_scene = relaid.scene;
        relaid_scene.warnings.extend(warnings);
        Ok(Self {
            prepared: Arc::new(PreparedScene::new(relaid_scene)),
            layouts: Arc::new(relaid.layouts),
            original: Some(scene),
            layout_ms,
        })
    }
}

/// Each named material's index and the side of its new texture: `resolution`, or its texture's
/// larger side where that is more (a new layout's texture is made anew, at least as sharp as
/// the old one).
///
/// A name the model lacks (it changed since the project was saved) is left out, with a warning
/// naming `unique_layout[i]`: the rest of the project still exports.
pub fn layout_requests(
    scene: &Scene,
    names: &[String],
    resolution: u32,
) -> (Vec<(u32, u32)>, Vec<String>) {
    let mut requests = Vec::new();
    let mut warnings = Vec::new();
    for (i, name) in names.iter().enumerate() {
        let Some(m) = scene.materials.iter().position(|m| &m.name == name) else {
            let known: Vec<&str> = scene.materials.iter().map(|m| m.name.as_str()).collect();
            warnings.push(format!(
                "unique_layout[{i}]: the model has no material '{name}' (it has: {}); left out",
                known.join(", ")
            ));
            continue;
        };
        let side = scene.materials[m]
            .texture
            .as_ref()
            .map_or(resolution, |t| t.width.max(t.height).max(resolution));
        if !requests.iter().any(|&(r, _)| r == m as u32) {
            requests.push((m as u32, side));
        }
    }
    (requests, warnings)
}

impl SceneCache {
    /// An empty cache.
    pub fn new() -> Self {
        Self {
            key: None,
            original: None,
            model: None,
            images: BTreeMap::new(),
            bakes: Vec::new(),
        }
    }

    fn bake(&self, key: &BakeKey) -> Option<CachedBake> {
        self.bakes
            .iter()
            .find(|(k, _)| k == key)
            .map(|(_, b)| b.clone())
    }

    /// Keeps `fresh`, and the bakes at other details of the same decals (a drag's previews do not
    /// push out the full bakes of the decals it leaves alone).
    fn keep_bakes(&mut self, fresh: Vec<(BakeKey, CachedBake)>) {
        let mut kept: Vec<(BakeKey, CachedBake)> = std::mem::take(&mut self.bakes)
            .into_iter()
            .filter(|(k, _)| {
                fresh.iter().any(|(f, _)| f.0 == k.0) && !fresh.iter().any(|(f, _)| f == k)
            })
            .collect();
        kept.extend(fresh);
        self.bakes = kept;
    }

    /// The decal images of `paths`, decoded where the cache does not hold them (each with its
    /// own error); images no longer used are dropped.
    fn images(&mut self, paths: &[PathBuf]) -> Vec<Result<Arc<DecalImage>>> {
        let keys: Vec<FileKey> = paths.iter().map(|p| file_key(p)).collect();
        let mut kept = BTreeMap::new();
        let mut out = Vec::new();
        for key in keys {
            let image = match self.images.get(&key).or_else(|| kept.get(&key)) {
                Some(i) => Ok(Arc::clone(i)),
                None => DecalImage::load(&key.0).map(Arc::new),
            };
            if let Ok(i) = &image {
                kept.insert(key, Arc::clone(i));
            }
            out.push(image);
        }
        self.images = kept;
        out
    }

    /// The model, loaded again only when its file changed, laid out again only when the
    /// layout's materials or resolution changed.
    fn get(
        &mut self,
        model: &Path,
        unique_layout: &[String],
        resolution: u32,
    ) -> Result<LoadedModel> {
        let key = file_key(model);
        if self.key.as_ref() != Some(&key) || self.original.is_none() {
            self.original = Some(Arc::new(gltf_import::scene(model)?));
            self.key = Some(key);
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
}

impl Default for SceneCache {
    fn default() -> Self {
        Self::new()
    }
}

/// As [`export_project`], taking the model from `cache` when it holds it, and stopping between
/// stages once `cancelled` says the result is no longer wanted.
///
/// # Errors
/// As [`export_project`], and [`Error::Cancelled`].
pub fn export_project_on(
    project: &Project,
    project_path: &Path,
    options: &ExportOptions,
    mut cache: Option<&mut SceneCache>,
    cancelled: &(dyn Fn() -> bool + Sync),
) -> Result<Export> {
    let control = BakeControl {
        detail: options.detail,
        cancelled,
    };
    let start = Instant::now();
    let mut timings = ExportTimings::default();
    if project.decals.is_empty() {
        return Err(Error::Project {
            path: project_path.to_owned(),
            reason: "the project has no decals".into(),
        });
    }
    let resolution = options.resolution.unwrap_or(project.resolution);
    if resolution == 0 || resolution > 16384 {
        return Err(Error::InvalidParameter {
            field: "resolution".into(),
            reason: format!("{resolution} must be between 1 and 16384"),
        });
    }
    // Hidden decals stay in the project and out of the bake.
    let shown: Vec<(usize, &crate::project::DecalSpec)> = project
        .decals
        .iter()
        .enumerate()
        .filter(|(_, d)| !d.hidden)
        .collect();
    if shown.is_empty() {
        return Err(Error::Project {
            path: project_path.to_owned(),
            reason: "every decal of the project is hidden".into(),
        });
    }
    // Validate every parameter before the expensive work.
    let mut setups = Vec::new();
    for &(i, d) in &shown {
        let frame = Frame::new(&d.frame_spec()).map_err(|e| field(i, e))?;
        let network = d.parsed_network().map_err(|e| field(i, e))?;
        d.limits().map_err(|e| field(i, e))?;
        setups.push((frame, network));
    }
    let t = Instant::now();
    let model_path = Project::resolve(project_path, &project.model);
    let image_paths: Vec<PathBuf> = shown
        .iter()
        .map(|(_, d)| Project::resolve(project_path, &d.image))
        .collect();
    let (model, loaded) = match cache.as_deref_mut() {
        Some(c) => (
            c.get(&model_path, &project.unique_layout, resolution)?,
            c.images(&image_paths),
        ),
        None => (
            LoadedModel::load(&model_path, &project.unique_layout, resolution)?,
            image_paths
                .iter()
                .map(|p| DecalImage::load(p).map(Arc::new))
                .collect(),
        ),
    };
    // An export needs every image; a bake for the editor leaves out the decals whose image is
    // unreadable (saying which) and shows the others.
    let mut left_out = Vec::new();
    let mut first_error = None;
    let mut images = Vec::new();
    let mut kept_decals = Vec::new();
    let mut kept_setups = Vec::new();
    for ((decal, setup), image) in shown.into_iter().zip(setups).zip(loaded) {
        match image {
            Ok(image) => {
                images.push(image);
                kept_decals.push(decal);
                kept_setups.push(setup);
            }
            Err(e) if options.bake_only => {
                left_out.push(format!(
                    "decals[{}] ('{}') left out: {e}",
                    decal.0, decal.1.name
                ));
                first_error.get_or_insert(e);
            }
            Err(e) => return Err(e),
        }
    }
    if let (true, Some(e)) = (images.is_empty(), first_error) {
        return Err(e);
    }
    let (shown, setups) = (kept_decals, kept_setups);
    timings.load = ms(t);
    timings.layout = model.layout_ms;
    let prepared = model.prepared.clone();

    let names = material_names(&prepared);
    let mut textures: BTreeMap<u32, Texture> = BTreeMap::new();
    let mut bakes = Vec::new();
    let mut networks = Vec::new();
    let mut resample_ms = Vec::new();
    let mut kept = Vec::new();
    let mut decal_reports = Vec::new();
    for (k, (&(i, d), (frame, network))) in shown.iter().zip(&setups).enumerate() {
        let key = bake_key(d, options.detail, resolution);
        let (bake, used, auto) = match cache.as_deref().and_then(|c| c.bake(&key)) {
            Some(cached) => cached,
            None => bake_one(&prepared, i, d, frame, network, resolution, control)?,
        };
        kept.push((key, (bake.clone(), used.clone(), auto.clone())));
        let t = Instant::now();
        for m in &bake.materials {
            let texture = textures
                .entry(m.material)
                .or_insert_with(|| base_texture(&prepared, m.material, resolution, options.detail));
            composite(
                &m.footprint,
                &m.map,
                &m.covered,
                &m.weights,
                &images[k],
                d.opacity,
                texture,
            );
        }
        resample_ms.push(ms(t));
        if bake.materials.is_empty() && !options.bake_only {
            let names: Vec<String> = bake
                .unmapped
                .iter()
                .map(|&m| format!("'{}'", prepared.scene.materials[m as usize].name))
                .collect();
            return Err(Error::InvalidParameter {
                field: format!("decals[{i}] ('{}')", d.name),
                reason: format!(
                    "the frame sees only material {} whose texture coordinates cannot carry a decal (missing, collapsed or tiled too many times); give it a unique layout (--unique-layout auto)",
                    names.join(", ")
                ),
            });
        }
        bakes.push(bake);
        networks.push((used, auto));
    }
    // Continue each decal into the gutters beside its charts, so sampling across a seam shows
    // no line.
    let t = Instant::now();
    for (&material, texture) in &mut textures {
        let used = used_texels(&prepared.scene, material, texture.width, texture.height);
        for (bake, (k, (_, d))) in bakes.iter().zip(shown.iter().enumerate()) {
            for m in bake.materials.iter().filter(|m| m.material == material) {
                composite_gutter(
                    &m.footprint,
                    &m.map,
                    &m.covered,
                    &m.weights,
                    &used,
                    &images[k],
                    d.opacity,
                    texture,
                );
            }
        }
    }
    timings.padding = ms(t);
    // Maps are named per material, or per material and decal where several decals share one.
    let mut decals_on: BTreeMap<u32, usize> = BTreeMap::new();
    for b in &bakes {
        for m in &b.materials {
            *decals_on.entry(m.material).or_default() += 1;
        }
    }
    let t = Instant::now();
    // Files are encoded in parallel once everything is known; jobs keep the files' order.
    let mut jobs: Vec<(String, Option<usize>, EncodeJob<'_>)> = Vec::new();
    for (&m, texture) in textures.iter().filter(|_| !options.bake_only) {
        jobs.push((
            format!("{}.png", names[m as usize]),
            None,
            EncodeJob::Texture(texture),
        ));
    }
    if let Some(c) = cache {
        c.keep_bakes(kept);
    }
    for (k, (((((_, d), bake), image), (used, auto)), resample)) in shown
        .iter()
        .zip(&bakes)
        .zip(&images)
        .zip(networks)
        .zip(resample_ms)
        .enumerate()
    {
        let mut materials = Vec::new();
        for m in &bake.materials {
            let mat = &names[m.material as usize];
            let map_name = if decals_on[&m.material] > 1 {
                format!("{mat}.{}.map.exr", file_safe(&d.name))
            } else {
                format!("{mat}.map.exr")
            };
            let (w, h) = (m.footprint.width, m.footprint.height);
            if !options.bake_only {
                jobs.push((map_name.clone(), Some(k), EncodeJob::Map(m)));
            }
            if options.error_maps && !options.bake_only {
                let name = format!("{}.error.png", map_name.trim_end_matches(".map.exr"));
                jobs.push((name, Some(k), EncodeJob::ErrorMap(m, image.width())));
            }
            let decal_px = f64::from(image.width());
            materials.push(MaterialReport {
                material: mat.clone(),
                material_index: m.material,
                texture: format!("{mat}.png"),
                map: map_name,
                texture_size: [w, h],
                texels_covered: m.texels_covered,
                texels_constrained: m.constrained,
                error: m.error,
                error_px: m.error.scaled(decal_px),
                naive_error: m.naive_error,
                shared_texels_fraction: m.shared_fraction,
                warnings: m.warnings.clone(),
            });
        }
        let mut timings_ms = bake.timings;
        timings_ms.resample = resample;
        let warnings = bake
            .unmapped
            .iter()
            .map(|&m| {
                format!(
                    "material '{}' under the decal is not decorated: its texture coordinates there tile the texture too many times or collapse to no texel; give it a unique layout (--unique-layout)",
                    names[m as usize]
                )
            })
            .collect();
        decal_reports.push(DecalReport {
            warnings,
            name: d.name.clone(),
            method: d.method.name().into(),
            network: used.label(),
            network_requested: d.network.clone(),
            curves: used.line_count(),
            network_lines: used,
            auto,
            curve_pieces: bake.curves.len(),
            materials,
            timings_ms,
        });
    }
    let encoded: Vec<Encoded> = jobs
        .into_par_iter()
        .map(|(name, decal, job)| {
            let t = Instant::now();
            let bytes = job.encode(&name);
            (name, decal, bytes, ms(t))
        })
        .collect();
    let mut files = Vec::with_capacity(encoded.len() + 2);
    for (name, decal, bytes, took) in encoded {
        if let Some(report) = decal.and_then(|k| decal_reports.get_mut(k)) {
            report.timings_ms.encode += took;
        }
        files.push((name, bytes?));
    }
    timings.encode = ms(t);
    if options.glb && !options.bake_only {
        let t = Instant::now();
        files.push((
            "model.glb".into(),
            super::model_glb::model_glb(&model_path, &model, &textures)?,
        ));
        timings.glb = ms(t);
    }
    timings.total = ms(start);
    let report = Report {
        isodecal: env!("CARGO_PKG_VERSION").into(),
        model: project.model.clone(),
        decals: decal_reports,
        warnings: prepared
            .scene
            .warnings
            .iter()
            .chain(&left_out)
            .cloned()
            .collect(),
        unique_layout: model
            .layouts
            .iter()
            .map(|l| LayoutReport {
                material: names[l.material as usize].clone(),
                charts: l.charts,
                texture_size: [l.side, l.side],
                utilization: l.utilization,
            })
            .collect(),
        timings_ms: timings,
    };
    let json = serde_json::to_vec_pretty(&report).map_err(|e| Error::Write {
        path: "report.json".into(),
        reason: e.to_string(),
    })?;
    files.push(("report.json".into(), json));
    Ok(Export {
        decal_widths: images.iter().map(|i| i.width()).collect(),
        decal_of_bake: shown.iter().map(|(i, _)| *i).collect(),
        left_out,
        prepared,
        model,
        textures,
        files,
        report,
        bakes,
    })
}

/// A file encoded: its name, the decal it belongs to, its bytes and the time it took (ms).
type Encoded = (String, Option<usize>, Result<Vec<u8>>, f64);

/// A file of the export to encode.
enum EncodeJob<'a> {
    /// A composited texture, as PNG.
    Texture(&'a Texture),
    /// A decal's warp map on a material, as EXR.
    Map(&'a crate::engine::pipeline::MaterialBake),
    /// A decal's isometry error on a material, as a PNG heat map (decal width in pixels).
    ErrorMap(&'a crate::engine::pipeline::MaterialBake, u32),
}

impl EncodeJob<'_> {
    fn encode(&self, name: &str) -> Result<Vec<u8>> {
        match self {
            EncodeJob::Texture(t) => encode::png(t, name),
            EncodeJob::Map(m) => {
                encode::exr(m.footprint.width, m.footprint.height, map_rgba(m), name)
            }
            EncodeJob::ErrorMap(m, width) => {
                encode::png(&heat_texture(m, f64::from(*width), ERROR_MAP_TOP_PX), name)
            }
        }
    }
}

/// Bakes decal `i` of the project (its network fixed or chosen by `auto`) and applies its limits.
fn bake_one(
    prepared: &PreparedScene,
    i: usize,
    d: &crate::project::DecalSpec,
    frame: &Frame,
    network: &NetworkChoice,
    resolution: u32,
    control: BakeControl<'_>,
) -> Result<CachedBake> {
    let baked = match (network, d.method) {
        (NetworkChoice::Auto, Method::Warp) => {
            let settings = AutoSettings {
                tolerance: d.tolerance.unwrap_or(DEFAULT_TOLERANCE),
                ..AutoSettings::default()
            };
            bake_decal_auto(prepared, frame, settings, resolution, control)
                .map(|(b, outcome)| (b, outcome.network.clone(), Some(outcome)))
        }
        (NetworkChoice::Fixed(n), method) => {
            bake_decal_under(prepared, frame, n, method, resolution, control)
                .map(|b| (b, n.clone(), None))
        }
        // The exact and naive methods use no curves.
        (NetworkChoice::Auto, method) => {
            let n = Network::uniform(2, 2)?;
            bake_decal_under(prepared, frame, &n, method, resolution, control).map(|b| (b, n, None))
        }
    };
    let (mut bake, used, auto) = baked.map_err(|e| match e {
        Error::FrameHitsNothing => Error::InvalidParameter {
            field: format!("decals[{i}] ('{}')", d.name),
            reason: Error::FrameHitsNothing.to_string(),
        },
        e => e,
    })?;
    control.check()?;
    let limits = d.limits()?;
    if !limits.is_off() {
        let first = decal_limits::first_depth(prepared, frame, &bake.materials);
        for m in &mut bake.materials {
            decal_limits::apply(&limits, prepared, frame, first, m);
        }
    }
    Ok((Arc::new(bake), used, auto))
}

/// Share of a decal's covered texels that other surface points use too, above which the
/// material is worth a unique layout.
pub const SHARED_LIMIT: f64 = 0.01;

/// The materials of `export` where a decal lands on texels other surface uses too (mirrored,
/// overlapping or tiled UVs) and that have no unique layout yet, by name.
pub fn materials_needing_layout(export: &Export) -> Vec<String> {
    let scene = &export.prepared.scene;
    let relaid: Vec<u32> = export.model.layouts.iter().map(|l| l.material).collect();
    let mut out: Vec<String> = Vec::new();
    let shared = export.bakes.iter().flat_map(|b| {
        b.materials
            .iter()
            .filter(|m| m.shared_fraction > SHARED_LIMIT || m.footprint.tiled)
            .map(|m| m.material)
            .chain(b.unmapped.iter().copied())
    });
    for m in shared {
        let name = &scene.materials[m as usize].name;
        if !relaid.contains(&m) && !out.contains(name) {
            out.push(name.clone());
        }
    }
    out
}

/// The materials of `project` that need a unique layout (see [`materials_needing_layout`]),
/// found by quick bakes at preview detail, added to those the project already names. Bakes are
/// repeated over the new layouts until no decal finds more (triangles whose UVs tile too many
/// times to rasterise are only reached once their material has a layout of its own).
///
/// # Errors
/// As [`export_project`].
pub fn shared_materials(
    project: &Project,
    project_path: &Path,
    resolution: Option<u32>,
) -> Result<Vec<String>> {
    let options = ExportOptions {
        resolution,
        bake_only: true,
        detail: Detail::Preview(256),
        ..ExportOptions::default()
    };
    let mut project = project.clone();
    let mut cache = SceneCache::new();
    for _ in 0..8 {
        let export =
            export_project_on(&project, project_path, &options, Some(&mut cache), &|| {
                false
            })?;
        let more = materials_needing_layout(&export);
        if more.is_empty() {
            break;
        }
        project.unique_layout.extend(more);
    }
    Ok(project.unique_layout)
}

/// Exports and writes into `out` (all files or none).
///
/// # Errors
/// As [`export_project`], and [`Error::Write`].
pub fn run_export(
    project: &Project,
    project_path: &Path,
    out: &Path,
    options: &ExportOptions,
) -> Result<Export> {
    let export = export_project(project, project_path, options)?;
    super::write_all_or_nothing(out, &export.files)?;
    Ok(export)
}

/// A material's texture before decals, at the bake's size.
fn base_texture(
    prepared: &PreparedScene,
    material: u32,
    resolution: u32,
    detail: Detail,
) -> Texture {
    let m = &prepared.scene.materials[material as usize];
    match &m.texture {
        Some(t) => t.reduced(detail.reduction(t.width, t.height)),
        None => {
            let (w, h) = prepared.bake_size(material, resolution, detail);
            Texture::filled(w, h, m.base_color_factor)
        }
    }
}

/// File-safe material names, made unique.
fn material_names(prepared: &PreparedScene) -> Vec<String> {
    let mut seen = std::collections::HashSet::new();
    prepared
        .scene
        .materials
        .iter()
        .enumerate()
        .map(|(i, m)| {
            let base = file_safe(&m.name);
            let name = if seen.contains(&base) {
                format!("{base}_{i}")
            } else {
                base
            };
            seen.insert(name.clone());
            name
        })
        .collect()
}

fn map_rgba(m: &crate::engine::pipeline::MaterialBake) -> Vec<f32> {
    let fp = &m.footprint;
    let mut out = vec![0.0f32; fp.width as usize * fp.height as usize * 4];
    for px in out.chunks_exact_mut(4) {
        px[3] = 1.0;
    }
    for (k, s) in fp.samples.iter().enumerate() {
        if let (true, Some(rs)) = (m.covered[k], m.map[k]) {
            let o = s.texel as usize * 4;
            out[o] = rs.x as f32;
            out[o + 1] = rs.y as f32;
            out[o + 2] = 1.0;
        }
    }
    out
}
