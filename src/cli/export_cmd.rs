//! `isodecal export`.

use std::io::IsTerminal as _;
use std::path::{Path, PathBuf};

use clap::Args;

use crate::bake::{BakeOptions, BakeWarning, SceneCache, shared_materials};
use crate::engine::geodesic::Mapping;
use crate::engine::network::NetworkSpec;
use crate::engine::pipeline::Method;
use crate::export::{ExportOptions, UNIQUE_LAYOUT_REMEDY, run_export_with};
use crate::project::{self, DecalSpec, PROJECT_VERSION, Project};

use super::Failure;

/// Arguments of `export`.
#[derive(Debug, Args)]
pub struct ExportArgs {
    /// The project to export (omit it to give one decal by flags).
    pub project: Option<PathBuf>,
    /// The output folder.
    #[arg(long)]
    pub out: PathBuf,
    /// The model (one-decal form).
    #[arg(long)]
    pub model: Option<PathBuf>,
    /// The decal's base colour image (one-decal form; optional when another channel is given).
    #[arg(long)]
    pub decal: Option<PathBuf>,
    /// The decal's tangent-space normal map (its relief; green up).
    #[arg(long)]
    pub decal_normal: Option<PathBuf>,
    /// The decal's occlusion (R), roughness (G) and metallic (B) image.
    #[arg(long)]
    pub decal_orm: Option<PathBuf>,
    /// The decal's emissive colour image.
    #[arg(long)]
    pub decal_emissive: Option<PathBuf>,
    /// A grey mask multiplying every channel's coverage.
    #[arg(long)]
    pub decal_mask: Option<PathBuf>,
    /// Frame center x,y,z.
    #[arg(long, allow_hyphen_values = true)]
    pub center: Option<String>,
    /// Viewing direction dx,dy,dz.
    #[arg(long, allow_hyphen_values = true)]
    pub view: Option<String>,
    /// Up vector ux,uy,uz.
    #[arg(long, allow_hyphen_values = true)]
    pub up: Option<String>,
    /// Frame width,height in world units.
    #[arg(long, allow_hyphen_values = true)]
    pub size: Option<String>,
    /// Guiding-curve network NxM, or auto.
    #[arg(long)]
    pub network: Option<NetworkSpec>,
    /// Tolerance of `--network auto` on the max isometry error: a frame fraction (0.001) or a
    /// percentage (0.1%); default 0.1%. With a project, it applies to every decal.
    #[arg(long)]
    pub tolerance: Option<String>,
    /// warp (the biharmonic warp of the guiding curves), exact (each texel projected) or naive
    /// (no pre-warp, the baseline).
    #[arg(long)]
    pub method: Option<Method>,
    /// projected (the decal reads true from its view, the default) or wrapped (laid on the
    /// surface from where the frame's center meets it, as a sticker: true along the surface).
    #[arg(long)]
    pub mapping: Option<Mapping>,
    /// Size of textures created for materials without one.
    #[arg(long)]
    pub resolution: Option<u32>,
    /// How far behind the first surface hit along V the decal reaches (world units).
    #[arg(long, allow_hyphen_values = true)]
    pub depth_range: Option<f64>,
    /// Largest angle (degrees) between the surface normal and -V that takes the decal, faded
    /// over the 10 degrees below it.
    #[arg(long, allow_hyphen_values = true)]
    pub angle_limit: Option<f64>,
    /// Add a mirrored twin reflected across the plane x·n = offset: nx,ny,nz[,offset] (offset
    /// 0 when left out). The twin reads unmirrored from the reflected view.
    #[arg(long, allow_hyphen_values = true)]
    pub mirror: Option<String>,
    /// Flip the twin's image left-right as well: a true mirror image.
    #[arg(long)]
    pub mirror_image: bool,
    /// The material, mesh or node names that take the decal, comma-separated (default: every
    /// surface). The others still hide what is behind them.
    #[arg(long)]
    pub receivers: Option<String>,
    /// Also write `<material>.error.png`: each covered texel's isometry error, 0 (blue) to 2
    /// (red) decal pixels, magenta above.
    #[arg(long)]
    pub error_map: bool,
    /// Give materials a unique UV layout of their own: `auto` (those whose texels under a decal
    /// other surface uses too: mirrored or tiled UVs) or material names, comma-separated. Saved
    /// in the project with --save-project. The textures then belong to `model.glb`.
    #[arg(long)]
    pub unique_layout: Option<String>,
    /// Also write `model.glb`: the model with the decals baked into its textures.
    #[arg(long)]
    pub glb: bool,
    /// The memory the export may take (`512M`, `4G`, `4GiB`, or bytes); the default is three
    /// quarters of what the machine has available. Inputs that need more are refused, naming them.
    #[arg(long)]
    pub max_memory: Option<Bytes>,
    /// Also write the project the flags describe.
    #[arg(long)]
    pub save_project: Option<PathBuf>,
}

/// A size in bytes, as `--max-memory` takes it.
#[derive(Clone, Copy, Debug)]
pub struct Bytes(pub u64);

impl std::str::FromStr for Bytes {
    type Err = String;

    fn from_str(text: &str) -> Result<Self, String> {
        let t = text.trim();
        let digits = t.trim_end_matches(|c: char| c.is_ascii_alphabetic());
        let unit = t[digits.len()..].to_ascii_lowercase();
        let scale: u64 = match unit.as_str() {
            "" | "b" => 1,
            "k" | "kb" | "kib" => 1 << 10,
            "m" | "mb" | "mib" => 1 << 20,
            "g" | "gb" | "gib" => 1 << 30,
            _ => return Err(format!("'{text}': the unit must be K, M or G")),
        };
        let value: f64 = digits
            .trim()
            .parse()
            .map_err(|_| format!("'{text}' is not a size such as 512M or 4G"))?;
        if !(value.is_finite() && value > 0.0) {
            return Err(format!("'{text}' must be above zero"));
        }
        Ok(Self((value * scale as f64) as u64))
    }
}

fn bad(message: String) -> Failure {
    Failure { status: 2, message }
}

fn numbers<const N: usize>(flag: &str, text: Option<&String>) -> Result<[f64; N], Failure> {
    let text = text.ok_or_else(|| bad(format!("--{flag} is required with --model")))?;
    let parts: Vec<&str> = text.split(',').collect();
    let wrong = || {
        bad(format!(
            "--{flag} '{text}': expected {N} comma-separated numbers"
        ))
    };
    if parts.len() != N {
        return Err(wrong());
    }
    let mut out = [0.0f64; N];
    for (o, p) in out.iter_mut().zip(parts) {
        *o = p.trim().parse().map_err(|_| wrong())?;
        if !o.is_finite() {
            return Err(bad(format!("--{flag} '{text}': numbers must be finite")));
        }
    }
    Ok(out)
}

/// `--tolerance`: a fraction of the frame, or a percentage.
fn tolerance(text: Option<&String>) -> Result<Option<f64>, Failure> {
    let Some(text) = text else { return Ok(None) };
    let wrong = || {
        bad(format!(
            "--tolerance '{text}': expected a fraction of the frame (0.001) or a percentage (0.1%) above 0 and below 100%"
        ))
    };
    let t = text.trim();
    let value = match t.strip_suffix('%') {
        Some(p) => p.trim().parse::<f64>().map_err(|_| wrong())? / 100.0,
        None => t.parse::<f64>().map_err(|_| wrong())?,
    };
    if !(value.is_finite() && value > 0.0 && value < 1.0) {
        return Err(wrong());
    }
    Ok(Some(value))
}

fn absolute(p: &Path) -> PathBuf {
    std::path::absolute(p).unwrap_or_else(|_| p.to_owned())
}

/// The project that the one-decal flags describe, with paths relative to `project_path`.
fn flags_project(args: &ExportArgs, project_path: &Path) -> Result<Project, Failure> {
    let model = args
        .model
        .as_ref()
        .ok_or_else(|| bad("give a PROJECT.ron, or --model with --decal".into()))?;
    if args.decal.is_none()
        && args.decal_normal.is_none()
        && args.decal_orm.is_none()
        && args.decal_emissive.is_none()
    {
        return Err(bad(
            "--decal (or --decal-normal, --decal-orm, --decal-emissive) is required with --model"
                .into(),
        ));
    }
    let base = absolute(project_path)
        .parent()
        .map(Path::to_owned)
        .unwrap_or_default();
    let rel = |p: &Path| project::relative_path(p, &base);
    if let Some(r) = args.depth_range
        && !(r.is_finite() && r > 0.0)
    {
        return Err(bad(format!(
            "--depth-range {r}: must be a positive distance"
        )));
    }
    if let Some(a) = args.angle_limit
        && !(a.is_finite() && a > 0.0 && a <= 90.0)
    {
        return Err(bad(format!(
            "--angle-limit {a}: must be an angle above 0 and at most 90 degrees"
        )));
    }
    Ok(Project {
        version: PROJECT_VERSION,
        model: rel(model),
        resolution: args.resolution.unwrap_or(2048),
        decals: vec![DecalSpec {
            name: "decal".into(),
            image: args.decal.as_deref().map(&rel),
            normal: args.decal_normal.as_deref().map(&rel),
            orm: args.decal_orm.as_deref().map(&rel),
            emissive: args.decal_emissive.as_deref().map(&rel),
            mask: args.decal_mask.as_deref().map(&rel),
            center: numbers("center", args.center.as_ref())?,
            view: numbers("view", args.view.as_ref())?,
            up: numbers("up", args.up.as_ref())?,
            size: numbers("size", args.size.as_ref())?,
            network: args.network.unwrap_or_default(),
            tolerance: tolerance(args.tolerance.as_ref())?,
            depth_range: args.depth_range,
            angle_limit: args.angle_limit,
            hidden: false,
            method: args.method.unwrap_or_default(),
            mapping: args.mapping.unwrap_or_default(),
            opacity: 1.0,
            mirror: mirror(args)?,
            mirror_image: args.mirror_image,
            receivers: receivers(args.receivers.as_deref())?,
            ..DecalSpec::default()
        }],
        camera: None,
        unique_layout: Vec::new(),
    })
}

/// `--mirror nx,ny,nz[,offset]`, checked; `--mirror-image` without it is refused.
fn mirror(args: &ExportArgs) -> Result<Option<project::MirrorPlane>, Failure> {
    let Some(text) = &args.mirror else {
        if args.mirror_image {
            return Err(bad("--mirror-image needs --mirror nx,ny,nz[,offset]".into()));
        }
        return Ok(None);
    };
    let with_offset = text.split(',').count() == 4;
    let plane = if with_offset {
        let [x, y, z, offset] = numbers::<4>("mirror", Some(text))?;
        project::MirrorPlane {
            normal: [x, y, z],
            offset,
        }
    } else {
        project::MirrorPlane {
            normal: numbers::<3>("mirror", Some(text))?,
            offset: 0.0,
        }
    };
    plane
        .unit_normal()
        .map_err(|e| bad(format!("--mirror '{text}': {e}")))?;
    Ok(Some(plane))
}

/// `--receivers A,B`: the names, none empty.
fn receivers(text: Option<&str>) -> Result<Vec<String>, Failure> {
    let Some(text) = text else {
        return Ok(Vec::new());
    };
    let names: Vec<String> = text.split(',').map(|n| n.trim().to_owned()).collect();
    if names.iter().any(String::is_empty) {
        return Err(bad(format!(
            "--receivers '{text}': expected material, mesh or node names, comma-separated"
        )));
    }
    Ok(names)
}

/// The materials `--unique-layout` names, or with `auto` those a decal finds shared.
fn unique_layout(
    choice: &str,
    project: &Project,
    project_path: &Path,
    options: &ExportOptions,
    cache: &mut SceneCache,
) -> Result<Vec<String>, Failure> {
    if choice.trim() == "auto" {
        let options = BakeOptions {
            resolution: options.resolution,
            max_memory: options.max_memory,
        };
        return Ok(shared_materials(project, project_path, &options, cache)?);
    }
    let names: Vec<String> = choice
        .split(',')
        .map(|n| n.trim().to_owned())
        .filter(|n| !n.is_empty())
        .collect();
    if names.is_empty() {
        return Err(bad(
            "--unique-layout: expected auto or material names, comma-separated".into(),
        ));
    }
    Ok(names)
}

/// The first one-decal flag that a project's export would otherwise ignore (the frame, network,
/// method and limits belong to each of the project's decals; `--tolerance` and `--resolution`
/// apply to a project as a whole).
fn frame_flag_given(args: &ExportArgs) -> Option<&'static str> {
    [
        ("--center", args.center.is_some()),
        ("--view", args.view.is_some()),
        ("--up", args.up.is_some()),
        ("--size", args.size.is_some()),
        ("--network", args.network.is_some()),
        ("--method", args.method.is_some()),
        ("--mapping", args.mapping.is_some()),
        ("--depth-range", args.depth_range.is_some()),
        ("--angle-limit", args.angle_limit.is_some()),
        ("--mirror", args.mirror.is_some()),
        ("--mirror-image", args.mirror_image),
        ("--receivers", args.receivers.is_some()),
    ]
    .into_iter()
    .find_map(|(flag, given)| given.then_some(flag))
}

/// Runs `export`.
pub fn run(args: &ExportArgs) -> Result<(), Failure> {
    // Checked before anything is baked: a file in the way of the folder would otherwise fail
    // only at the write, as an I/O error (exit 1).
    if args.out.exists() && !args.out.is_dir() {
        return Err(bad(format!(
            "--out {}: a file of that name is in the way of the folder",
            args.out.display()
        )));
    }
    let (project, project_path) = match &args.project {
        Some(path) => {
            let one_decal = [
                &args.decal,
                &args.decal_normal,
                &args.decal_orm,
                &args.decal_emissive,
                &args.decal_mask,
            ];
            if args.model.is_some() || one_decal.iter().any(|p| p.is_some()) {
                return Err(bad(
                    "give either PROJECT.ron or --model/--decal, not both".into()
                ));
            }
            if let Some(flag) = frame_flag_given(args) {
                return Err(bad(format!(
                    "{flag} describes the one-decal form (--model/--decal); with PROJECT.ron, set it on the project's decals"
                )));
            }
            let mut project = project::load(path)?;
            if let Some(t) = tolerance(args.tolerance.as_ref())? {
                project
                    .decals
                    .iter_mut()
                    .for_each(|d| d.tolerance = Some(t));
            }
            (project, path.clone())
        }
        None => {
            let path = args
                .save_project
                .clone()
                .unwrap_or_else(|| PathBuf::from("decal.ron"));
            (flags_project(args, &path)?, path)
        }
    };
    let mut project = project;
    if let (None, Some(save)) = (&args.project, &args.save_project) {
        check_save_path(save)?;
    }
    let options = ExportOptions {
        resolution: if args.project.is_some() {
            args.resolution
        } else {
            None
        },
        error_maps: args.error_map,
        glb: args.glb,
        max_memory: args.max_memory.map(|m| m.0),
        progress: std::io::stderr()
            .is_terminal()
            .then_some(status_line as fn(&str)),
        cancelled: None,
    };
    // The model is loaded once, for the search of `--unique-layout auto` and the export.
    let mut cache = SceneCache::new();
    if let Some(choice) = &args.unique_layout {
        project.unique_layout =
            unique_layout(choice, &project, &project_path, &options, &mut cache)?;
        if !project.unique_layout.is_empty() {
            println!("unique layout for: {}", project.unique_layout.join(", "));
        }
    }
    let export = run_export_with(&project, &project_path, &args.out, &options, &mut cache);
    if options.progress.is_some() {
        // The status line goes before anything else is printed.
        eprint!("\r\x1b[K");
    }
    let export = export?;
    if let (None, Some(save)) = (&args.project, &args.save_project) {
        project::save(&project, save)?;
        println!("wrote project {}", save.display());
    }
    summary(&export, &args.out);
    Ok(())
}

/// The export's stage on one line of a terminal's stderr, rewritten in place (pipelines, whose
/// stderr is no terminal, see none of it).
fn status_line(stage: &str) {
    use std::io::Write as _;
    let mut err = std::io::stderr().lock();
    // Kept to one line of a narrow terminal.
    let text: String = stage.chars().take(100).collect();
    write!(err, "\r\x1b[K{text}").ok();
    err.flush().ok();
}

/// `--save-project` must name a file whose folder exists, checked before the export runs.
fn check_save_path(save: &Path) -> Result<(), Failure> {
    let folder = match save.parent() {
        Some(p) if !p.as_os_str().is_empty() => p,
        _ => Path::new("."),
    };
    if save.is_dir() {
        return Err(bad(format!(
            "--save-project {}: a folder of that name is in the way",
            save.display()
        )));
    }
    if !folder.is_dir() {
        return Err(bad(format!(
            "--save-project {}: the folder {} does not exist",
            save.display(),
            folder.display()
        )));
    }
    // A folder that exists may still refuse files (/proc, read-only, another user's): found out
    // now, with a probe that is removed at once, not after the export was written.
    tempfile::Builder::new()
        .prefix(".isodecal-probe-")
        .tempfile_in(folder)
        .map_err(|e| {
            bad(format!(
                "--save-project {}: cannot write into {}: {e}",
                save.display(),
                folder.display()
            ))
        })?;
    Ok(())
}

fn summary(export: &crate::export::Export, out: &Path) {
    for d in &export.report.decals {
        for w in &d.warnings {
            eprintln!("warning: decal '{}': {w}", d.name);
        }
        if let Some(a) = &d.auto {
            println!(
                "decal '{}': auto network {} ({} curves), error max {:.2e} {} tolerance {:.2e}, chosen in {:.0} ms",
                d.name,
                d.network,
                d.curves,
                a.error_max,
                if a.met {
                    "within"
                } else {
                    "over (curve budget reached)"
                },
                a.tolerance,
                a.time_ms
            );
        }
        for m in &d.materials {
            println!(
                "decal '{}' on '{}': {} texels, {} {}, error max {:.2e} rms {:.2e} ({:.2} / {:.2} decal px)",
                d.name,
                m.material,
                m.texels_covered,
                d.method,
                d.network,
                m.error.max,
                m.error.rms,
                m.error_px.max,
                m.error_px.rms
            );
            for w in &m.warnings {
                eprintln!("warning: decal '{}' on '{}': {w}", d.name, m.material);
            }
        }
    }
    for w in export.bake.warnings() {
        eprintln!("warning: {}", cli_words(&w));
    }
    println!("wrote {} files into {}", export.files.len(), out.display());
    let others = files_not_written(out, &export.files);
    if !others.is_empty() {
        let shown: Vec<&str> = others.iter().take(5).map(String::as_str).collect();
        let more = if others.len() > shown.len() {
            ", …"
        } else {
            ""
        };
        eprintln!(
            "note: {} also holds {} file(s) this export did not write (an earlier export's, or put there): {}{more}; they were left as they were",
            out.display(),
            others.len(),
            shown.join(", ")
        );
    }
}

/// The files in `out` (not hidden ones) that are not among `written`, sorted: left from an
/// earlier export with other materials or decals, which a pipeline might take for this one's.
fn files_not_written(out: &Path, written: &crate::export::Files) -> Vec<String> {
    let Ok(entries) = std::fs::read_dir(out) else {
        return Vec::new();
    };
    let mut others: Vec<String> = entries
        .filter_map(Result::ok)
        .filter(|e| e.file_type().is_ok_and(|t| t.is_file()))
        .map(|e| e.file_name().to_string_lossy().into_owned())
        .filter(|n| !n.starts_with('.') && !written.iter().any(|(w, _)| w == n))
        .collect();
    others.sort();
    others
}

/// A warning as the command line words it: the remedy is its flag.
fn cli_words(w: &BakeWarning) -> String {
    w.describe(UNIQUE_LAYOUT_REMEDY)
}

/// The built-in default project.
pub fn default_project_path() -> PathBuf {
    crate::assets_gen::default_project_path()
}

/// `isodecal` with no arguments when built without the editor: the default project exported
/// into `out/`.
#[cfg(not(feature = "gui"))]
pub fn export_default() -> Result<(), Failure> {
    let path = default_project_path();
    let project = project::load(&path)?;
    let out = PathBuf::from("out");
    let export = crate::export::run_export(&project, &path, &out, &ExportOptions::default())?;
    println!("isodecal: exported the default project {}", path.display());
    summary(&export, &out);
    Ok(())
}
