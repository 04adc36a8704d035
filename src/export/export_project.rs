//! A project exported: its [`ProjectBake`] turned into files (textures, maps, error maps,
//! `model.glb`) and `report.json`, all encoded in memory before anything is written.

use std::collections::BTreeMap;
use std::path::Path;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Instant;

use rayon::prelude::*;

use crate::bake::{BakeOptions, ProjectBake, SceneCache, bake_project};
use crate::engine::composite::error_heat::{HEAT_TOP_PX, heat_texture};
use crate::engine::error::{Error, Result};
use crate::engine::pipeline::{BakeControl, MaterialBake, Stage};
use crate::engine::scene::Texture;
use crate::project::Project;

use super::channel_sizes::{WrittenChannels, written_channels};
use super::encode;
use super::file_names::file_safe;
use super::report::{Report, build_report, material_names};

/// Settings of an export beyond the project.
#[derive(Clone, Debug, Default)]
pub struct ExportOptions {
    /// Overrides the project's resolution for materials without a texture.
    pub resolution: Option<u32>,
    /// Also write `<map name>.error.png` per decal and material: the isometry error of each
    /// covered texel as a heat map from 0 to [`HEAT_TOP_PX`] decal pixels.
    pub error_maps: bool,
    /// Also write `model.glb`: the model with the decorated materials' new textures (and new
    /// layouts) embedded.
    pub glb: bool,
    /// The memory the bake may take, bytes (default: three quarters of what is available).
    pub max_memory: Option<u64>,
    /// Told each stage as the export enters it ("40% · decal 'door' (1 of 3): warp", "encoding
    /// 9 files" ...): the command line's status line.
    pub progress: Option<fn(&str)>,
    /// Once set, the export stops at its next stage and writes nothing (the editor's export when
    /// a newer one replaces it).
    pub cancelled: Option<Arc<AtomicBool>>,
}

impl ExportOptions {
    /// Whether the export was asked to stop.
    fn is_cancelled(&self) -> bool {
        self.cancelled
            .as_ref()
            .is_some_and(|c| c.load(Ordering::Acquire))
    }
}

/// Files of an export: name and bytes, in the order they are written.
pub type Files = Vec<(String, Vec<u8>)>;

/// An export in memory: the files and the report, before anything is written, and the bake
/// they came from.
pub struct Export {
    /// File name and bytes, `report.json` last.
    pub files: Files,
    /// The report.
    pub report: Report,
    /// The bake.
    pub bake: ProjectBake,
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
    export_project_with(project, project_path, options, &mut SceneCache::new())
}

/// As [`export_project`], with the model (and any bakes still valid) from `cache`.
///
/// # Errors
/// As [`export_project`].
pub fn export_project_with(
    project: &Project,
    project_path: &Path,
    options: &ExportOptions,
    cache: &mut SceneCache,
) -> Result<Export> {
    let start = Instant::now();
    let bake_options = BakeOptions {
        resolution: options.resolution,
        max_memory: options.max_memory,
    };
    let tell = |stage: &str| {
        if let Some(progress) = options.progress {
            progress(stage);
        }
    };
    let told = |stage: &Stage<'_>| tell(&stage.to_string());
    let cancelled = || options.is_cancelled();
    let control = BakeControl {
        progress: &told,
        cancelled: &cancelled,
        ..BakeControl::full()
    };
    let mut bake = bake_project(project, project_path, cache, &bake_options, control)?;
    if !bake.left_out.is_empty() {
        return Err(bake.left_out.swap_remove(0).error);
    }
    check_complete(&bake)?;
    tell("encoding the files");
    let model_path = Project::resolve(project_path, &project.model);
    let (files, report) = export_bake(project, &model_path, &bake, options, start)?;
    Ok(Export {
        files,
        report,
        bake,
    })
}

/// An export needs every decal: the first one the bake left out, or one that decorates nothing,
/// fails it.
fn check_complete(bake: &ProjectBake) -> Result<()> {
    // A bake that left a decal out (a missing image ...) is not exported; its error is worded
    // again here, as errors are not copied.
    if let Some(left) = bake.left_out.first() {
        return Err(Error::InvalidParameter {
            field: format!("decals[{}] ('{}')", left.project_index, left.name),
            reason: left.error.to_string(),
        });
    }
    let scene = &bake.model.prepared.scene;
    if let Some(d) = bake.decals.iter().find(|d| d.bake.materials.is_empty()) {
        let names: Vec<String> = d
            .bake
            .unmapped
            .iter()
            .map(|&m| format!("'{}'", scene.materials[m as usize].name))
            .collect();
        return Err(Error::InvalidParameter {
            field: format!("decals[{}] ('{}')", d.project_index, d.spec.name),
            reason: format!(
                "the frame sees only material {} whose texture coordinates cannot carry a decal (missing, collapsed, or tiled or overlapping too many times); give it a unique layout (--unique-layout auto)",
                names.join(", ")
            ),
        });
    }
    Ok(())
}

/// The files of a bake and its report: textures, maps (per material, or per material and decal
/// where several decals share one), error maps and `model.glb` on request, encoded in parallel;
/// `report.json` last. `model_path` is the model file the bake loaded.
///
/// # Errors
/// [`Error::Write`] when a file cannot be encoded; as `model_glb` for `model.glb`.
pub fn export_bake(
    project: &Project,
    model_path: &Path,
    bake: &ProjectBake,
    options: &ExportOptions,
    start: Instant,
) -> Result<(Files, Report)> {
    let names = material_names(&bake.model.prepared);
    let map_names = map_names(bake, &names);
    let t = Instant::now();
    let mut jobs: Vec<(String, Option<usize>, EncodeJob<'_>)> = Vec::new();
    for (&m, texture) in &bake.textures {
        let name = format!("{}.png", names[m as usize]);
        jobs.push((name, None, EncodeJob::Texture(texture)));
    }
    let written = written_channels(bake);
    let channel_textures = channel_files(bake, &written, &names);
    for (name, texture) in channel_textures {
        jobs.push((name, None, EncodeJob::Texture(texture)));
    }
    for (k, decal) in bake.decals.iter().enumerate() {
        for (m, map_name) in decal.bake.materials.iter().zip(&map_names[k]) {
            jobs.push((map_name.clone(), Some(k), EncodeJob::Map(m)));
            if options.error_maps {
                let name = format!("{}.error.png", map_name.trim_end_matches(".map.exr"));
                jobs.push((name, Some(k), EncodeJob::ErrorMap(m, decal.decal_width)));
            }
        }
    }
    let encoded: Vec<Encoded> = jobs
        .par_iter()
        .map(|(name, decal, job)| {
            let t = Instant::now();
            let bytes = job.encode(name);
            (name.clone(), *decal, bytes, t.elapsed().as_secs_f64() * 1e3)
        })
        .collect();
    let mut encode_ms = vec![0.0; bake.decals.len()];
    let mut files = Vec::with_capacity(encoded.len() + 2);
    for (name, decal, bytes, took) in encoded {
        if let Some(ms) = decal.and_then(|k| encode_ms.get_mut(k)) {
            *ms += took;
        }
        files.push((name, bytes?));
    }
    let encode_total = t.elapsed().as_secs_f64() * 1e3;
    let mut glb_ms = 0.0;
    if options.glb {
        let t = Instant::now();
        // The textures' PNGs as just encoded (jobs and files are in one order).
        let pngs = super::encode::EncodedPngs(
            jobs.iter()
                .zip(&files)
                .filter_map(|((_, _, job), (_, bytes))| match job {
                    EncodeJob::Texture(t) => Some((*t, bytes.as_slice())),
                    _ => None,
                })
                .collect(),
        );
        let glb =
            super::model_glb::model_glb(model_path, &bake.model, &bake.textures, &written, &pngs)?;
        files.push(("model.glb".into(), glb));
        glb_ms = t.elapsed().as_secs_f64() * 1e3;
    }
    let mut report = build_report(project, bake, &names, &map_names, &encode_ms);
    report.timings_ms.encode = encode_total;
    report.timings_ms.glb = glb_ms;
    report.timings_ms.total = start.elapsed().as_secs_f64() * 1e3;
    let json = serde_json::to_vec_pretty(&report).map_err(|e| Error::Write {
        path: "report.json".into(),
        reason: e.to_string(),
    })?;
    files.push(("report.json".into(), json));
    Ok((files, report))
}

/// The channel textures of every material a decal changed them on, by file name, each at its
/// source's size: `<material>.normal.png`, `<material>.orm.png` where the material reads
/// occlusion and metallic-roughness from one image (else `<material>.metallic_roughness.png`
/// and `<material>.occlusion.png`), `<material>.emissive.png`.
fn channel_files<'a>(
    bake: &ProjectBake,
    written: &'a BTreeMap<u32, WrittenChannels>,
    names: &[String],
) -> Vec<(String, &'a Texture)> {
    let mut out = Vec::new();
    for (&m, c) in written {
        let name = &names[m as usize];
        let shared = bake.prepared().scene.materials[m as usize].maps.orm_shared;
        let files = [
            ("normal", &c.normal),
            (
                if shared { "orm" } else { "metallic_roughness" },
                &c.metallic_roughness,
            ),
            ("occlusion", if shared { &None } else { &c.occlusion }),
            ("emissive", &c.emissive),
        ];
        for (kind, t) in files {
            if let Some(t) = t {
                out.push((format!("{name}.{kind}.png"), t));
            }
        }
    }
    out
}

/// The report of a bake as `report.json` holds it (without the encoding and `model.glb`
/// timings, which only an export has).
pub fn bake_report(project: &Project, bake: &ProjectBake) -> Report {
    let names = material_names(&bake.model.prepared);
    let map_names = map_names(bake, &names);
    build_report(
        project,
        bake,
        &names,
        &map_names,
        &vec![0.0; bake.decals.len()],
    )
}

/// The map file of each decal on each of its materials: `<material>.map.exr`, or
/// `<material>.<decal>.map.exr` where several decals share the material.
fn map_names(bake: &ProjectBake, names: &[String]) -> Vec<Vec<String>> {
    let mut decals_on = std::collections::BTreeMap::<u32, usize>::new();
    for d in &bake.decals {
        for m in &d.bake.materials {
            *decals_on.entry(m.material).or_default() += 1;
        }
    }
    // Decal names made file-safe may meet ("a b" and "a_b"): the later ones take their index.
    let mut taken = std::collections::HashSet::new();
    bake.decals
        .iter()
        .enumerate()
        .map(|(k, d)| {
            d.bake
                .materials
                .iter()
                .map(|m| {
                    let material = &names[m.material as usize];
                    let mut name = if decals_on[&m.material] > 1 {
                        format!("{material}.{}.map.exr", file_safe(&d.spec.name))
                    } else {
                        format!("{material}.map.exr")
                    };
                    if taken.contains(&name.to_lowercase()) {
                        name = format!("{material}.{}_{k}.map.exr", file_safe(&d.spec.name));
                    }
                    taken.insert(name.to_lowercase());
                    name
                })
                .collect()
        })
        .collect()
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
    run_export_with(project, project_path, out, options, &mut SceneCache::new())
}

/// As [`run_export`], with the model from `cache`.
///
/// # Errors
/// As [`run_export`].
pub fn run_export_with(
    project: &Project,
    project_path: &Path,
    out: &Path,
    options: &ExportOptions,
    cache: &mut SceneCache,
) -> Result<Export> {
    let export = export_project_with(project, project_path, options, cache)?;
    write_files(project, project_path, out, &export.files, options)?;
    Ok(export)
}

/// Encodes `bake`, a full-detail bake of `project` made already (the one the editor shows),
/// and writes it into `out` as [`run_export`] would have: the same checks, files and writes,
/// without baking again. The number of files written.
///
/// # Errors
/// As [`run_export`], but for baking.
pub fn write_bake(
    project: &Project,
    project_path: &Path,
    out: &Path,
    bake: &ProjectBake,
    options: &ExportOptions,
) -> Result<usize> {
    check_complete(bake)?;
    let model_path = Project::resolve(project_path, &project.model);
    let (files, _) = export_bake(project, &model_path, bake, options, Instant::now())?;
    write_files(project, project_path, out, &files, options)?;
    Ok(files.len())
}

/// The export's files written into `out`, all or nothing, unless they would replace an input
/// or the export was cancelled.
fn write_files(
    project: &Project,
    project_path: &Path,
    out: &Path,
    files: &Files,
    options: &ExportOptions,
) -> Result<()> {
    refuse_overwriting_inputs(project, project_path, out, files)?;
    if options.is_cancelled() {
        return Err(Error::Cancelled);
    }
    if let Some(progress) = options.progress {
        progress(&format!("writing {} files", files.len()));
    }
    crate::storage::write_all_or_nothing(out, files)
}

/// An export into the folder of its own inputs must not replace them (`--out` beside the model
/// with `--glb`, a decal image named like a texture).
fn refuse_overwriting_inputs(
    project: &Project,
    project_path: &Path,
    out: &Path,
    files: &Files,
) -> Result<()> {
    let inputs: Vec<std::path::PathBuf> = std::iter::once(&project.model)
        .map(String::as_str)
        .chain(
            project
                .decals
                .iter()
                .flat_map(|d| d.sources().into_iter().map(|(_, p)| p)),
        )
        .filter_map(|p| Project::resolve(project_path, p).canonicalize().ok())
        .collect();
    for (name, _) in files {
        let target = out.join(name);
        if target.canonicalize().is_ok_and(|t| inputs.contains(&t)) {
            return Err(Error::OutputRefused {
                path: target,
                reason: "it is an input of this export (the model or a decal image); export into another folder".into(),
            });
        }
    }
    Ok(())
}

/// A file encoded: its name, the decal it belongs to, its bytes and the time it took (ms).
type Encoded = (String, Option<usize>, Result<Vec<u8>>, f64);

/// A file of the export to encode.
enum EncodeJob<'a> {
    /// A composited texture, as PNG.
    Texture(&'a Texture),
    /// A decal's warp map on a material, as EXR.
    Map(&'a MaterialBake),
    /// A decal's isometry error on a material, as a PNG heat map (decal width in pixels).
    ErrorMap(&'a MaterialBake, u32),
}

impl EncodeJob<'_> {
    fn encode(&self, name: &str) -> Result<Vec<u8>> {
        match self {
            EncodeJob::Texture(t) => encode::png(t, name),
            EncodeJob::Map(m) => Ok(map_exr(m)),
            EncodeJob::ErrorMap(m, width) => {
                encode::png(&heat_texture(m, f64::from(*width), HEAT_TOP_PX), name)
            }
        }
    }
}

/// The map as an OpenEXR file of RGBA float32: r, s, coverage, 1 (SPEC "What an export
/// writes"), each line made from the footprint's lookup as its block is compressed; lines
/// whose lookup tiles hold no texel are not made (they are the blank block).
fn map_exr(m: &MaterialBake) -> Vec<u8> {
    // A texel the decal does not cover.
    const EMPTY: [f32; 4] = [0.0, 0.0, 0.0, 1.0];
    let fp = &m.footprint;
    let empty_lines = |lines: std::ops::Range<usize>| {
        !fp.lookup
            .rows_may_hold(lines.start as u32..lines.end as u32)
    };
    super::exr_zip::rgba_f32(fp.width, fp.height, EMPTY, empty_lines, |y, out| {
        for (x, px) in out.chunks_exact_mut(4).enumerate() {
            let k = fp.lookup.at(x as u32, y as u32) as usize;
            let covered = k < m.covered.len() && m.covered[k];
            px.copy_from_slice(&match (covered, m.map.get(k).copied().flatten()) {
                (true, Some(rs)) => [rs.x as f32, rs.y as f32, 1.0, 1.0],
                _ => EMPTY,
            });
        }
    })
}
