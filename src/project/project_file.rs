//! Project file format, version 2 (version 1, the same without the decals' `hidden`, `tolerance`,
//! `depth_range` and `angle_limit`, still opens). `unique_layout` names the materials given a
//! unique UV layout of their own (an optional field of version 2).
//!
//! ```ron
//! (
//!     version: 2,
//!     model: "../assets/wineglass.glb",
//!     resolution: 2048,
//!     decals: [
//!         (
//!             name: "label",
//!             image: "../assets/decal-grid.png",
//!             center: (0.0, 0.0, 1.0),
//!             view: (0.0, 0.0, -1.0),
//!             up: (0.0, 1.0, 0.0),
//!             size: (1.0, 1.0),
//!             network: "8x8",
//!             method: warp,
//!             opacity: 1.0,
//!         ),
//!     ],
//! )
//! ```

use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

use crate::engine::adaptive_network::DEFAULT_TOLERANCE;
use crate::engine::decal_limits::DecalLimits;
use crate::engine::error::{Error, Result};
use crate::engine::frame::FrameSpec;
use crate::engine::network::NetworkSpec;
use crate::engine::pipeline::Method;

/// The format version this build writes.
pub const PROJECT_VERSION: u32 = 2;
/// The oldest format version this build reads.
pub const OLDEST_VERSION: u32 = 1;

fn default_resolution() -> u32 {
    2048
}

fn default_opacity() -> f32 {
    1.0
}

/// A project as stored.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Project {
    /// Format version.
    pub version: u32,
    /// The glTF model, relative to the project file.
    pub model: String,
    /// Size of the textures created for materials that have none.
    #[serde(default = "default_resolution")]
    pub resolution: u32,
    /// The decals, composited in order (later over earlier).
    pub decals: Vec<DecalSpec>,
    /// Materials (by name) laid out anew for the decals, because the model's UVs share or tile
    /// their texture space; the export's textures then belong to its `model.glb`.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub unique_layout: Vec<String>,
    /// The camera of the 3D view when the project was saved.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub camera: Option<super::OrbitCamera>,
}

/// One decal's parameters.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct DecalSpec {
    /// Name, used in reports and map file names.
    pub name: String,
    /// The decal image (PNG or JPEG), relative to the project file.
    pub image: String,
    /// Frame center C, world space.
    pub center: [f64; 3],
    /// Viewing direction V.
    pub view: [f64; 3],
    /// Up vector U.
    pub up: [f64; 3],
    /// Width and height, world units.
    pub size: [f64; 2],
    /// The guiding-curve network, `NxM`, or `auto` (lines inserted until the error is within
    /// `tolerance`).
    #[serde(default)]
    pub network: NetworkSpec,
    /// The `auto` network's tolerance on the max isometry error, in frame fractions (default
    /// 0.001: about one decal pixel at 1024).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub tolerance: Option<f64>,
    /// Warp or exact projection.
    #[serde(default)]
    pub method: Method,
    /// Opacity in [0, 1].
    #[serde(default = "default_opacity")]
    pub opacity: f32,
    /// Left out of bakes and exports (kept in the project).
    #[serde(default, skip_serializing_if = "std::ops::Not::not")]
    pub hidden: bool,
    /// How far behind the first surface hit along V the decal reaches, world units (off when
    /// absent).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub depth_range: Option<f64>,
    /// Largest angle between the surface normal and −V that takes the decal, degrees, faded over
    /// the 10° below it (off when absent).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub angle_limit: Option<f64>,
}

impl DecalSpec {
    /// The frame part of the parameters.
    pub fn frame_spec(&self) -> FrameSpec {
        FrameSpec {
            center: self.center,
            view: self.view,
            up: self.up,
            size: self.size,
        }
    }

    /// The projection limits.
    ///
    /// # Errors
    /// [`crate::engine::Error::InvalidParameter`] for a depth range that is not positive or an
    /// angle limit outside (0°, 90°].
    pub fn limits(&self) -> Result<DecalLimits> {
        let bad = |field: &str, reason: String| crate::engine::Error::InvalidParameter {
            field: field.into(),
            reason,
        };
        if let Some(r) = self.depth_range
            && !(r.is_finite() && r > 0.0)
        {
            return Err(bad(
                "depth_range",
                format!("{r} must be a positive distance"),
            ));
        }
        if let Some(a) = self.angle_limit
            && !(a.is_finite() && a > 0.0 && a <= 90.0)
        {
            return Err(bad(
                "angle_limit",
                format!("{a} must be an angle in (0, 90] degrees"),
            ));
        }
        Ok(DecalLimits {
            depth_range: self.depth_range,
            angle_limit: self.angle_limit,
        })
    }

    /// The `auto` network's tolerance, the default where none is given.
    ///
    /// # Errors
    /// [`Error::InvalidParameter`] naming `tolerance` when it is not a fraction in (0, 1).
    pub fn auto_tolerance(&self) -> Result<f64> {
        match self.tolerance {
            Some(t) if !(t.is_finite() && t > 0.0 && t < 1.0) => {
                Err(crate::engine::Error::InvalidParameter {
                    field: "tolerance".into(),
                    reason: format!("{t} must be a fraction of the frame between 0 and 1"),
                })
            }
            t => Ok(t.unwrap_or(DEFAULT_TOLERANCE)),
        }
    }
}

impl Project {
    /// A path of the project resolved against the project file's folder.
    pub fn resolve(project_path: &Path, relative: &str) -> PathBuf {
        let base = project_path.parent().unwrap_or(Path::new("."));
        base.join(relative)
    }
}

/// `target` written relative to the folder `base` (both made absolute) where they share a
/// prefix, else absolute; forward slashes, as project files store paths.
pub fn relative_path(target: &Path, base: &Path) -> String {
    let t = lexically_absolute(target);
    let b = lexically_absolute(base);
    let tc: Vec<_> = t.components().collect();
    let bc: Vec<_> = b.components().collect();
    let common = tc.iter().zip(&bc).take_while(|(x, y)| x == y).count();
    if common == 0 {
        return t.to_string_lossy().into_owned();
    }
    let mut out = PathBuf::new();
    for _ in common..bc.len() {
        out.push("..");
    }
    for c in &tc[common..] {
        out.push(c);
    }
    if out.as_os_str().is_empty() {
        // The folder itself.
        return ".".into();
    }
    out.to_string_lossy().replace('\\', "/")
}

/// `path` made absolute with its `.` and `..` folded away (`/a/b/../c` is `/a/c`), so that
/// components compare as the folders they name.
fn lexically_absolute(path: &Path) -> PathBuf {
    let abs = std::path::absolute(path).unwrap_or_else(|_| path.to_owned());
    let mut out = PathBuf::new();
    for c in abs.components() {
        match c {
            std::path::Component::ParentDir => {
                out.pop();
            }
            std::path::Component::CurDir => {}
            c => out.push(c),
        }
    }
    out
}

/// Parses project text; `path` names the file in errors.
///
/// # Errors
/// [`Error::Project`] with the line and column at fault, or a version this build cannot read.
pub fn parse(text: &str, path: &Path) -> Result<Project> {
    let err = |reason: String| Error::Project {
        path: path.to_owned(),
        reason,
    };
    let mut project: Project = ron::from_str(text).map_err(|e| err(e.to_string()))?;
    if !(OLDEST_VERSION..=PROJECT_VERSION).contains(&project.version) {
        return Err(err(format!(
            "format version {} is not supported (this build reads versions {OLDEST_VERSION} to {PROJECT_VERSION})",
            project.version
        )));
    }
    // Older versions read as the current one: it only adds optional fields.
    project.version = PROJECT_VERSION;
    if project.resolution == 0 || project.resolution > 16384 {
        return Err(err(format!(
            "resolution {} must be between 1 and 16384",
            project.resolution
        )));
    }
    for (i, d) in project.decals.iter().enumerate() {
        if !(0.0..=1.0).contains(&d.opacity) {
            return Err(err(format!(
                "decals[{i}].opacity {} must be between 0 and 1",
                d.opacity
            )));
        }
    }
    Ok(project)
}

/// Loads a project file.
///
/// # Errors
/// [`Error::Read`] or [`Error::Project`].
pub fn load(path: &Path) -> Result<Project> {
    let text = std::fs::read_to_string(path).map_err(|source| Error::Read {
        path: path.to_owned(),
        source,
    })?;
    parse(&text, path)
}

/// Saves a project atomically: a failed save leaves the previous file as it was.
///
/// # Errors
/// [`Error::Write`].
pub fn save(project: &Project, path: &Path) -> Result<()> {
    let text =
        ron::ser::to_string_pretty(project, ron::ser::PrettyConfig::new().struct_names(false))
            .map_err(|e| Error::Write {
                path: path.to_owned(),
                reason: e.to_string(),
            })?;
    crate::storage::atomic_write(path, text.as_bytes())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn sample() -> Project {
        Project {
            version: PROJECT_VERSION,
            model: "m.glb".into(),
            resolution: 512,
            decals: vec![DecalSpec {
                name: "d".into(),
                image: "d.png".into(),
                center: [0.1, -2.0, 3.5],
                view: [0.0, 0.0, -1.0],
                up: [0.0, 1.0, 0.0],
                size: [1.25, 0.5],
                network: NetworkSpec::Uniform { n_r: 4, n_s: 32 },
                tolerance: Some(0.002),
                depth_range: Some(0.5),
                angle_limit: Some(70.0),
                hidden: true,
                method: Method::Exact,
                opacity: 0.75,
            }],
            camera: None,
            unique_layout: Vec::new(),
        }
    }

    #[test]
    fn save_then_load_is_equal() {
        let dir = tempfile::tempdir().expect("temp dir");
        let path = dir.path().join("p.ron");
        save(&sample(), &path).expect("save");
        assert_eq!(load(&path).expect("load"), sample());
    }

    #[test]
    fn relative_paths_fold_parent_folders() {
        let base = Path::new("/work/main/projects/..");
        assert_eq!(
            relative_path(Path::new("/work/main/assets/m.glb"), base),
            "assets/m.glb"
        );
        assert_eq!(
            relative_path(Path::new("/work/assets/m.glb"), base),
            "../assets/m.glb"
        );
        assert_eq!(relative_path(Path::new("/work/main"), base), ".");
    }

    #[test]
    fn errors_name_the_file_and_place() {
        let e = parse("(version: 1, model: 3)", Path::new("x.ron")).expect_err("malformed");
        let text = e.to_string();
        assert!(text.contains("x.ron") && text.contains("1:"), "{text}");
        let e = parse("(version: 7, model: \"a\", decals: [])", Path::new("x.ron"))
            .expect_err("version");
        assert!(e.to_string().contains("version 7"));
    }

    #[test]
    fn version_1_projects_open_as_version_2() {
        let v1 = r#"(version: 1, model: "m.glb", decals: [(name: "d", image: "d.png",
            center: (0, 0, 1), view: (0, 0, -1), up: (0, 1, 0), size: (1, 1))])"#;
        let p = parse(v1, Path::new("old.ron")).expect("version 1 opens");
        assert_eq!(p.version, PROJECT_VERSION);
        let d = &p.decals[0];
        assert!(!d.hidden && d.tolerance.is_none() && d.limits().expect("limits").is_off());
        assert_eq!((d.network, d.opacity), (NetworkSpec::DEFAULT, 1.0));
    }
}
