//! [`bake_project`]: every shown decal of a project baked (its network fixed or chosen by
//! `auto`, its limits applied) and composited in order into its materials' textures, then
//! continued into the gutters beside their charts. The same computation for whoever asks.

use std::borrow::Cow;
use std::collections::BTreeMap;
use std::path::Path;
use std::sync::Arc;
use std::time::Instant;

use crate::engine::composite::decal_image::DecalImage;
use crate::engine::composite::decal_layers::{
    Channel, DecalLayers, LayerTextures, Surface, composite_layers,
};
use crate::engine::composite::material_channels::base_channel_textures;
use crate::engine::composite::resample::{CoveredTaps, gutter_taps};
use crate::engine::composite::tap_bands::TapList;
use crate::engine::composite::vector_image::needed_width;
use crate::engine::error::{Error, Result};
use crate::engine::frame::Frame;
use crate::engine::geodesic::{Mapping, WrappedMap};
use crate::engine::memory_budget::{BAKE_BYTES_PER_TEXEL, MemoryBudget, TEXTURE_BYTES_PER_TEXEL};
use crate::engine::network::{Network, NetworkSpec};
use crate::engine::pipeline::auto::{AutoOutcome, AutoSettings, bake_decal_auto};
use crate::engine::pipeline::decal_limits;
use crate::engine::pipeline::receivers::Receivers;
use crate::engine::pipeline::{
    BakeControl, DecalBake, Detail, Method, PreparedScene, Stage, bake_decal_mapped,
};
use crate::engine::scene::Texture;
use crate::engine::texels::seam_padding::gutter_region;
use crate::project::{DecalSpec, Project};

use super::decal_sources::DecalSources;
use super::scene_cache::{BakeKey, CachedBake};
use super::shown_decals::{ShownDecal, receivers, shown_decals};
use super::{BakeWarning, LoadedModel, SceneCache};

/// The largest side of a texture a project may ask for.
pub const MAX_RESOLUTION: u32 = 16384;

/// Settings of a bake beyond the project and its detail.
#[derive(Clone, Copy, Debug, Default)]
pub struct BakeOptions {
    /// Overrides the project's resolution for materials without a texture.
    pub resolution: Option<u32>,
    /// The memory the bake may take, bytes (default: [`MemoryBudget::of_machine`]).
    pub max_memory: Option<u64>,
}

/// Wall times of a project bake, milliseconds.
#[derive(Clone, Copy, Debug, Default)]
pub struct BakeTimings {
    /// Reading and preparing the model (BVH, charts, layouts) and reading the images.
    pub load: f64,
    /// Making the unique layouts and re-baking their base colour (part of `load`).
    pub layout: f64,
    /// Continuing the decals into the gutters beside their charts.
    pub padding: f64,
}

/// One decal of the project, baked.
pub struct BakedDecal {
    /// Its index in the project's decals (a mirrored twin's is its decal's).
    pub project_index: usize,
    /// The mirrored twin of that decal, not the decal itself.
    pub twin: bool,
    /// Its parameters as baked.
    pub spec: DecalSpec,
    /// Its curves and maps per material.
    pub bake: Arc<DecalBake>,
    /// The network used (for `auto`, the one chosen).
    pub network: Network,
    /// How `auto` chose the network.
    pub auto: Option<AutoOutcome>,
    /// Width of its image in pixels (errors in decal pixels).
    pub decal_width: u32,
    /// The material channels it changes.
    pub channels: Vec<Channel>,
    /// Time spent compositing it, milliseconds.
    pub resample_ms: f64,
}

impl BakedDecal {
    /// Materials under the decal that it could not decorate, as warnings.
    pub fn warnings(&self, scene: &crate::engine::scene::Scene) -> Vec<BakeWarning> {
        self.bake
            .unmapped
            .iter()
            .map(|&m| BakeWarning::MaterialUndecorated {
                material: scene.materials[m as usize].name.clone(),
            })
            .collect()
    }
}

/// A decal left out of the bake: its image cannot be read.
pub struct LeftOutDecal {
    /// Its index in the project's decals.
    pub project_index: usize,
    /// Its name.
    pub name: String,
    /// Why.
    pub error: Error,
}

/// A project baked, in memory.
pub struct ProjectBake {
    /// The model the decals were baked on.
    pub model: LoadedModel,
    /// The resolution of textureless materials.
    pub resolution: u32,
    /// The detail of the bake.
    pub detail: Detail,
    /// The shown decals, in compositing order.
    pub decals: Vec<BakedDecal>,
    /// The composited base colour texture of every material a decal with a colour reached.
    pub textures: BTreeMap<u32, Texture>,
    /// The composited normal, occlusion/roughness/metallic and emissive textures of every
    /// material a decal with such a channel reached (`colour` unused).
    pub channels: BTreeMap<u32, LayerTextures>,
    /// Decals whose image cannot be read, left out (the others are baked).
    pub left_out: Vec<LeftOutDecal>,
    /// Wall times.
    pub timings: BakeTimings,
}

impl ProjectBake {
    /// The bake of the project's decal `project_index` (none while it is hidden or left out).
    pub fn decal(&self, project_index: usize) -> Option<&BakedDecal> {
        self.decals
            .iter()
            .find(|d| d.project_index == project_index)
    }

    /// The project's index of each baked decal, in compositing order.
    pub fn project_indices(&self) -> Vec<usize> {
        self.decals.iter().map(|d| d.project_index).collect()
    }

    /// The scene the decals were baked on.
    pub fn prepared(&self) -> &Arc<PreparedScene> {
        &self.model.prepared
    }

    /// Every warning of the bake: the model's, then the decals left out.
    pub fn warnings(&self) -> Vec<BakeWarning> {
        self.model
            .warnings()
            .chain(self.left_out.iter().map(|l| BakeWarning::DecalLeftOut {
                project_index: l.project_index,
                name: l.name.clone(),
                reason: l.error.to_string(),
            }))
            .collect()
    }
}

/// The resolution of a bake: the option's, else the project's, checked.
fn resolution(project: &Project, options: &BakeOptions) -> Result<u32> {
    let resolution = options.resolution.unwrap_or(project.resolution);
    if resolution == 0 || resolution > MAX_RESOLUTION {
        return Err(Error::InvalidParameter {
            field: "resolution".into(),
            reason: format!("{resolution} must be between 1 and {MAX_RESOLUTION}"),
        });
    }
    Ok(resolution)
}

/// Bakes every shown decal of `project` (paths relative to `project_path`) at `control`'s detail,
/// taking the model, images and unchanged decals' bakes from `cache` and keeping the new ones
/// there. A decal whose image cannot be read is left out (see [`ProjectBake::left_out`]) unless
/// every one is.
///
/// # Errors
/// Any [`Error`] of loading, parameters or a frame that hits nothing; [`Error::Cancelled`] once
/// `control` says the bake is no longer wanted.
pub fn bake_project(
    project: &Project,
    project_path: &Path,
    cache: &mut SceneCache,
    options: &BakeOptions,
    control: BakeControl<'_>,
) -> Result<ProjectBake> {
    let resolution = resolution(project, options)?;
    let shown = shown_decals(project, project_path)?;
    let t = Instant::now();
    let model_path = Project::resolve(project_path, &project.model);
    let budget = options
        .max_memory
        .map_or_else(MemoryBudget::of_machine, MemoryBudget::new);
    let model = cache.model(&model_path, &project.unique_layout, resolution, budget)?;
    check_texture_budget(
        &model.prepared,
        resolution,
        control.detail,
        shown.len(),
        &budget,
    )?;
    let takes = receivers(&model.prepared, &shown)?;
    let specs: Vec<(usize, &DecalSpec)> = shown.iter().map(|d| (d.index, &*d.spec)).collect();
    let layers = super::decal_sources::decal_sources(cache, project_path, &specs, &budget);
    let mut left_out = Vec::new();
    let mut decals = Vec::new();
    for ((d, layers), takes) in shown.into_iter().zip(layers).zip(takes) {
        match layers {
            Ok(sources) => decals.push((d, sources, takes)),
            Err(error) => left_out.push(LeftOutDecal {
                project_index: d.index,
                name: d.spec.name.clone(),
                error,
            }),
        }
    }
    if decals.is_empty() && !left_out.is_empty() {
        return Err(left_out.swap_remove(0).error);
    }
    let timings = BakeTimings {
        load: t.elapsed().as_secs_f64() * 1e3,
        layout: model.layout_ms,
        padding: 0.0,
    };
    let mut bake = ProjectBake {
        resolution,
        detail: control.detail,
        decals: Vec::new(),
        textures: BTreeMap::new(),
        channels: BTreeMap::new(),
        left_out,
        timings,
        model,
    };
    let prepared = bake.model.prepared.clone();
    let mut kept = Vec::new();
    let mut baked = Vec::new();
    let count = decals.len();
    for (k, (shown, sources, takes)) in decals.into_iter().enumerate() {
        let ShownDecal {
            index: i,
            spec: d,
            frame,
            twin,
            flipped,
        } = shown;
        let key = BakeKey::new(&d, control.detail, resolution);
        // Each decal's stages told with its name and the share of the whole bake done.
        let progress = |stage: &Stage<'_>| {
            control.report(&Stage::Decal {
                index: k,
                count,
                name: &d.name,
                stage,
            });
        };
        let told = BakeControl {
            progress: &progress,
            ..control
        };
        let (decal, network, auto) = match cache.bake(&key) {
            Some(cached) => cached,
            None => bake_decal(&prepared, i, &d, &frame, takes.as_ref(), resolution, told)?,
        };
        kept.push((key, (decal.clone(), network.clone(), auto.clone())));
        let layers = drawn_layers(&sources, &decal, cache);
        let layers = if flipped {
            layers.flipped_left_right()
        } else {
            layers
        };
        baked.push(Baked {
            index: i,
            twin,
            spec: d,
            frame,
            layers,
            bake: decal,
            network,
            auto,
        });
    }
    cache.keep_bakes(kept);
    control.report(&Stage::Compositing);
    let scales = emissive_scales(&prepared.scene, baked.iter().map(|b| (&b.layers, &*b.bake)));
    let mut all_layers = Vec::new();
    for Baked {
        index: i,
        twin,
        spec: d,
        frame,
        layers,
        bake: decal,
        network,
        auto,
    } in baked
    {
        let t = Instant::now();
        for m in &decal.materials {
            let taps = CoveredTaps::new(&m.footprint, &m.map, &m.covered, &m.weights);
            let scale = scales.get(&m.material).copied().unwrap_or(1.0);
            let mut targets = bake.targets(m.material, &layers, scale, control.detail);
            composite_layers(
                &taps,
                &layers,
                surface(&prepared, &layers, &frame, decal.wrapped.as_deref()),
                &mut targets,
            );
            bake.put_back(m.material, targets);
        }
        bake.decals.push(BakedDecal {
            project_index: i,
            twin,
            spec: d.into_owned(),
            bake: decal,
            network,
            auto,
            decal_width: layers.main_image().map_or(1, DecalImage::width),
            channels: layers.channels(),
            resample_ms: t.elapsed().as_secs_f64() * 1e3,
        });
        all_layers.push((layers, frame));
    }
    let t = Instant::now();
    pad_gutters(&prepared, &mut bake, &all_layers);
    bake.timings.padding = t.elapsed().as_secs_f64() * 1e3;
    Ok(bake)
}

/// A decal's layers, its SVG and text channels drawn at the density its texels need.
fn drawn_layers(sources: &DecalSources, bake: &DecalBake, cache: &mut SceneCache) -> DecalLayers {
    let width = sources.vector_aspect().map_or(0, |aspect| {
        needed_width(
            bake.materials
                .iter()
                .map(|m| CoveredTaps::new(&m.footprint, &m.map, &m.covered, &m.weights)),
            aspect,
        )
    });
    sources.realise(width, cache)
}

/// A decal baked and waiting to be composited: its project index and spec, frame, decoded
/// layers, and the bake (fresh or cached) with its network.
struct Baked<'a> {
    index: usize,
    twin: bool,
    spec: Cow<'a, DecalSpec>,
    frame: Frame,
    layers: DecalLayers,
    bake: Arc<DecalBake>,
    network: Network,
    auto: Option<AutoOutcome>,
}

/// Where a decal's layers land: the scene, its tangents (made only for a decal with relief),
/// the decal's frame and, for a wrapped decal, its map.
fn surface<'a>(
    prepared: &'a PreparedScene,
    layers: &DecalLayers,
    frame: &'a Frame,
    wrapped: Option<&'a WrappedMap>,
) -> Surface<'a> {
    Surface {
        scene: &prepared.scene,
        tangents: layers
            .normal
            .as_ref()
            .map_or(&[], |_| prepared.tangents().world.as_slice()),
        frame,
        wrapped,
    }
}

/// What each decorated material's emissive texels are multiplied by: the brightest emissive
/// strength of the decals on it, at least 1.
fn emissive_scales<'a>(
    scene: &crate::engine::scene::Scene,
    baked: impl Iterator<Item = (&'a DecalLayers, &'a DecalBake)>,
) -> BTreeMap<u32, f32> {
    let mut scales = BTreeMap::new();
    for (layers, decal) in baked {
        if let Some((_, strength)) = &layers.emissive {
            for m in &decal.materials {
                // The material's own glow may be brighter than 1 already.
                let own = scene.materials[m.material as usize]
                    .maps
                    .emissive_factor
                    .into_iter()
                    .fold(1.0f32, f32::max);
                let s = scales.entry(m.material).or_insert(own);
                *s = s.max(*strength);
            }
        }
    }
    scales
}

impl ProjectBake {
    /// The textures of `material` the decal `layers` composites into, made from the material
    /// where no decal made them yet.
    fn targets(
        &mut self,
        material: u32,
        layers: &DecalLayers,
        emissive_scale: f32,
        detail: Detail,
    ) -> LayerTextures {
        let prepared = self.model.prepared.clone();
        let (w, h) = prepared.bake_size(material, self.resolution, detail);
        let mut have = self.channels.remove(&material).unwrap_or_default();
        let wanted: Vec<Channel> = layers
            .channels()
            .into_iter()
            .filter(|c| match c {
                Channel::BaseColor => false,
                Channel::Normal => have.normal.is_none(),
                Channel::Emissive => have.emissive.is_none(),
                _ => have.orm.is_none(),
            })
            .collect();
        let mat = &prepared.scene.materials[material as usize];
        let made = base_channel_textures(mat, w, h, &wanted, emissive_scale);
        have.normal = have.normal.or(made.normal);
        have.orm = have.orm.or(made.orm);
        have.emissive = have.emissive.or(made.emissive);
        have.emissive_scale = if have.emissive.is_some() {
            emissive_scale
        } else {
            1.0
        };
        have.colour = if layers.colour.is_some() {
            Some(
                self.textures
                    .remove(&material)
                    .unwrap_or_else(|| base_texture(&prepared, material, self.resolution, detail)),
            )
        } else {
            self.textures.remove(&material)
        };
        have
    }

    /// Keeps the textures [`ProjectBake::targets`] lent.
    fn put_back(&mut self, material: u32, mut targets: LayerTextures) {
        if let Some(colour) = targets.colour.take() {
            self.textures.insert(material, colour);
        }
        if targets.normal.is_some() || targets.orm.is_some() || targets.emissive.is_some() {
            self.channels.insert(material, targets);
        }
    }
}

/// The textures and the decals' per-texel maps must fit `budget`: every material composited at
/// the bake's size, and each decal's maps over the largest texture (an upper bound: a decal's
/// lookup is as large as the texture it lands on).
fn check_texture_budget(
    prepared: &PreparedScene,
    resolution: u32,
    detail: Detail,
    decals: usize,
    budget: &MemoryBudget,
) -> Result<()> {
    let texels: Vec<(u64, u32, u32)> = (0..prepared.scene.materials.len() as u32)
        .map(|m| {
            let (w, h) = prepared.bake_size(m, resolution, detail);
            (u64::from(w) * u64::from(h), w, h)
        })
        .collect();
    let Some(&(largest, w, h)) = texels.iter().max_by_key(|t| t.0) else {
        return Ok(());
    };
    let textures: u64 = texels.iter().map(|t| t.0).sum::<u64>() * TEXTURE_BYTES_PER_TEXEL;
    let maps = (decals as u64).saturating_mul(largest.saturating_mul(BAKE_BYTES_PER_TEXEL));
    budget.check(
        || {
            format!(
                "baking {decals} decal(s) on {} material texture(s) up to {w}×{h} (resolution {resolution})",
                texels.len()
            )
        },
        textures.saturating_add(maps),
    )
}

/// Continues each decal into the gutters beside its charts, in every channel it has, so
/// sampling across a seam shows no line.
fn pad_gutters(prepared: &PreparedScene, bake: &mut ProjectBake, layers: &[(DecalLayers, Frame)]) {
    let materials: std::collections::BTreeSet<u32> = bake
        .textures
        .keys()
        .chain(bake.channels.keys())
        .copied()
        .collect();
    for material in materials {
        let (w, h) = prepared.bake_size(material, bake.resolution, bake.detail);
        let footprints = bake
            .decals
            .iter()
            .flat_map(|d| &d.bake.materials)
            .filter(|m| m.material == material)
            .map(|m| &m.footprint);
        // No footprint, no gutter: the region is then one texel, and nothing reads it.
        let region = || gutter_region(footprints, w, h).unwrap_or_default();
        let used = prepared
            .used_texels
            .of(&prepared.scene, material, (w, h), region);
        let mut targets = bake.channels.remove(&material).unwrap_or_default();
        targets.colour = bake.textures.remove(&material);
        for (decal, (layers, frame)) in bake.decals.iter().zip(layers) {
            for m in decal
                .bake
                .materials
                .iter()
                .filter(|m| m.material == material)
            {
                let taps = gutter_taps(&m.footprint, &m.map, &m.covered, &m.weights, &used);
                let on = surface(prepared, layers, frame, decal.bake.wrapped.as_deref());
                composite_layers(&TapList::new(taps), layers, on, &mut targets);
            }
        }
        bake.put_back(material, targets);
    }
}

/// Bakes decal `i` of the project (its network fixed or chosen by `auto`) and applies its limits.
fn bake_decal(
    prepared: &PreparedScene,
    i: usize,
    d: &DecalSpec,
    frame: &Frame,
    receivers: Option<&Receivers>,
    resolution: u32,
    control: BakeControl<'_>,
) -> Result<CachedBake> {
    let mut limits = d.limits()?;
    // A wrapped decal goes where the surface takes it, facing V or not (SPEC "Wrapped decals").
    if d.mapping == Mapping::Wrapped {
        limits.angle_limit = None;
    }
    let baked = match (d.network, d.method) {
        (NetworkSpec::Auto, Method::Warp) => {
            let settings = AutoSettings {
                tolerance: d.auto_tolerance()?,
                limits,
                mapping: d.mapping,
                ..AutoSettings::default()
            };
            bake_decal_auto(prepared, frame, settings, resolution, control)
                .map(|(b, outcome)| (b, outcome.network.clone(), Some(outcome)))
        }
        // The exact and naive methods use no curves: `auto` bakes them on the boundary.
        (spec, method) => {
            let n = spec
                .uniform_network()
                .unwrap_or_else(|| Network::uniform(2, 2))?;
            let placement = (frame, d.mapping);
            bake_decal_mapped(prepared, placement, &n, method, resolution, control).map(|b| {
                let used = b.network.clone();
                (b, used, None)
            })
        }
    };
    let (mut bake, used, auto) = baked.map_err(|e| match e {
        e @ (Error::FrameHitsNothing | Error::FrameEdgeOn) => Error::InvalidParameter {
            field: format!("decals[{i}] ('{}')", d.name),
            reason: e.to_string(),
        },
        e => e,
    })?;
    control.check()?;
    if !limits.is_off() {
        let first =
            decal_limits::first_depth(prepared, frame, bake.materials.iter().map(|m| &m.footprint));
        for m in &mut bake.materials {
            decal_limits::apply(&limits, prepared, frame, first, m);
        }
    }
    if let Some(r) = receivers {
        r.apply(&mut bake);
    }
    Ok((Arc::new(bake), used, auto))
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
