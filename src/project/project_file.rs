//! Project file format, version 3: a decal's channels (`image` optional; `normal`,
//! `normal_green`, `normal_strength`, `orm`, `emissive`, `emissive_strength`, `mask`). Versions
//! 2 and 1 (without the decals' `hidden`, `tolerance`, `depth_range` and `angle_limit`, and
//! `unique_layout`) still open: each only adds optional fields.
//!
//! ```ron
//! (
//!     version: 3,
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

use crate::engine::error::{Error, Result};
use crate::engine::frame::FrameSpec;
use crate::engine::geodesic::Mapping;
use crate::engine::network::NetworkSpec;
use crate::engine::pipeline::Method;
use crate::engine::pipeline::auto::DEFAULT_TOLERANCE;
use crate::engine::pipeline::decal_limits::DecalLimits;

/// The format version this build writes.
pub const PROJECT_VERSION: u32 = 3;
/// The oldest format version this build reads.
pub const OLDEST_VERSION: u32 = 1;

fn default_resolution() -> u32 {
    2048
}

fn default_opacity() -> f32 {
    1.0
}

fn one() -> f32 {
    1.0
}

#[allow(clippy::trivially_copy_pass_by_ref, clippy::float_cmp)] // serde's signature
fn is_one(x: &f32) -> bool {
    *x == 1.0
}

/// Which way a normal map's green channel points.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum NormalGreen {
    /// Toward the image's top (glTF, OpenGL, Blender).
    #[default]
    Up,
    /// Toward the image's bottom (DirectX-style maps).
    Down,
}

impl NormalGreen {
    #[allow(clippy::trivially_copy_pass_by_ref)] // serde's signature
    fn is_up(&self) -> bool {
        *self == NormalGreen::Up
    }
}

/// Optional paths written as plain strings (`normal: "relief.png"`), as the project format has
/// them, rather than RON's `Some("relief.png")`.
mod plain_path {
    use serde::{Deserialize, Deserializer, Serializer};

    #[allow(clippy::ref_option)] // serde's signature
    pub fn serialize<S: Serializer>(path: &Option<String>, s: S) -> Result<S::Ok, S::Error> {
        s.serialize_str(path.as_deref().unwrap_or(""))
    }

    pub fn deserialize<'de, D: Deserializer<'de>>(d: D) -> Result<Option<String>, D::Error> {
        let path = String::deserialize(d)?;
        Ok((!path.is_empty()).then_some(path))
    }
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
    /// The base colour image (PNG or JPEG, sRGB, alpha the coverage), relative to the project
    /// file; may be left out when another channel is given.
    #[serde(default, with = "plain_path", skip_serializing_if = "Option::is_none")]
    pub image: Option<String>,
    /// A line of text in place of `image` (SPEC "Text decals").
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub text: Option<crate::engine::composite::text_layout::TextDecal>,
    /// Tangent-space normal map of the decal's relief, in the decal's own frame.
    #[serde(default, with = "plain_path", skip_serializing_if = "Option::is_none")]
    pub normal: Option<String>,
    /// Which way the normal map's green channel points.
    #[serde(default, skip_serializing_if = "NormalGreen::is_up")]
    pub normal_green: NormalGreen,
    /// Scales the decal normal's x and y before renormalising.
    #[serde(default = "one", skip_serializing_if = "is_one")]
    pub normal_strength: f32,
    /// Occlusion (R), roughness (G) and metallic (B), linear.
    #[serde(default, with = "plain_path", skip_serializing_if = "Option::is_none")]
    pub orm: Option<String>,
    /// Emissive colour, sRGB.
    #[serde(default, with = "plain_path", skip_serializing_if = "Option::is_none")]
    pub emissive: Option<String>,
    /// Multiplies the emissive colour.
    #[serde(default = "one", skip_serializing_if = "is_one")]
    pub emissive_strength: f32,
    /// Grey mask multiplying every channel's coverage (default: the base colour's alpha, else
    /// opaque).
    #[serde(default, with = "plain_path", skip_serializing_if = "Option::is_none")]
    pub mask: Option<String>,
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
    /// Projected along V (the default) or wrapped on the surface from its anchor (SPEC
    /// "Wrapped decals").
    #[serde(default, skip_serializing_if = "Mapping::is_projected")]
    pub mapping: Mapping,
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
    /// A twin reflected across this plane, baked right after the decal (SPEC "Mirrored twin").
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub mirror: Option<super::MirrorPlane>,
    /// The twin's image flipped left–right as well: a true mirror image, not a readable twin.
    #[serde(default, skip_serializing_if = "std::ops::Not::not")]
    pub mirror_image: bool,
    /// Material, mesh or node names of the surfaces that take the decal (empty: every surface).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub receivers: Vec<String>,
}

impl Default for DecalSpec {
    /// A colour decal named "decal" without an image yet, a unit frame at the origin looking
    /// along −z, every option at its default.
    fn default() -> Self {
        Self {
            name: "decal".into(),
            image: None,
            text: None,
            normal: None,
            normal_green: NormalGreen::Up,
            normal_strength: 1.0,
            orm: None,
            emissive: None,
            emissive_strength: 1.0,
            mask: None,
            center: [0.0; 3],
            view: [0.0, 0.0, -1.0],
            up: [0.0, 1.0, 0.0],
            size: [1.0, 1.0],
            network: NetworkSpec::default(),
            tolerance: None,
            method: Method::default(),
            mapping: Mapping::Projected,
            opacity: 1.0,
            hidden: false,
            depth_range: None,
            angle_limit: None,
            mirror: None,
            mirror_image: false,
            receivers: Vec::new(),
        }
    }
}

impl DecalSpec {
    /// The decal's image files by field name (`image`, `normal`, `orm`, `emissive`, `mask`),
    /// those given.
    pub fn sources(&self) -> Vec<(&'static str, &str)> {
        [
            ("image", &self.image),
            ("normal", &self.normal),
            ("orm", &self.orm),
            ("emissive", &self.emissive),
            ("mask", &self.mask),
        ]
        .into_iter()
        .filter_map(|(field, p)| p.as_deref().map(|p| (field, p)))
        .collect()
    }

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

    /// The channel fields: some image besides the mask, finite strengths in range.
    ///
    /// # Errors
    /// The field at fault and why, as one line (`normal_strength: ...`).
    pub fn check_channels(&self) -> std::result::Result<(), String> {
        if self.image.is_some() && self.text.is_some() {
            return Err("text: give image or text, not both".into());
        }
        if self.image.is_none()
            && self.text.is_none()
            && self.normal.is_none()
            && self.orm.is_none()
            && self.emissive.is_none()
        {
            return Err(
                "image: the decal has no image: give image, text, normal, orm or emissive".into(),
            );
        }
        if !(self.normal_strength.is_finite() && (0.0..=100.0).contains(&self.normal_strength)) {
            return Err(format!(
                "normal_strength: {} must be between 0 and 100",
                self.normal_strength
            ));
        }
        if !(self.emissive_strength.is_finite()
            && (0.0..=10_000.0).contains(&self.emissive_strength))
        {
            return Err(format!(
                "emissive_strength: {} must be between 0 and 10000",
                self.emissive_strength
            ));
        }
        Ok(())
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
    // Optional fields read with or without `Some(...)`: SPEC writes `text: (string: ...)`.
    let options =
        ron::Options::default().with_default_extension(ron::extensions::Extensions::IMPLICIT_SOME);
    let mut project: Project = options.from_str(text).map_err(|e| err(e.to_string()))?;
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
        if let Err(reason) = d.check_channels() {
            return Err(err(format!("decals[{i}].{reason}")));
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
                image: Some("d.png".into()),
                normal: Some("n.png".into()),
                normal_green: NormalGreen::Down,
                normal_strength: 0.5,
                orm: None,
                emissive: Some("e.png".into()),
                emissive_strength: 4.0,
                mask: Some("m.png".into()),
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
                mapping: Mapping::Wrapped,
                opacity: 0.75,
                text: None,
                mirror: Some(super::super::MirrorPlane {
                    normal: [1.0, 0.0, 0.0],
                    offset: 0.25,
                }),
                mirror_image: true,
                receivers: vec!["body".into(), "door_left".into()],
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
    fn channel_paths_are_plain_strings_and_one_image_is_needed() {
        let v3 = r#"(version: 3, model: "m.glb", decals: [(name: "d", normal: "n.png",
            normal_green: down, orm: "orm.png", center: (0, 0, 1), view: (0, 0, -1),
            up: (0, 1, 0), size: (1, 1))])"#;
        let p = parse(v3, Path::new("v3.ron")).expect("version 3 opens");
        let d = &p.decals[0];
        assert_eq!(d.image, None);
        assert_eq!(d.normal.as_deref(), Some("n.png"));
        assert_eq!(
            (d.normal_green, d.normal_strength),
            (NormalGreen::Down, 1.0)
        );
        assert_eq!(d.sources(), vec![("normal", "n.png"), ("orm", "orm.png")]);
        let text = ron::ser::to_string(&p).expect("serialise");
        assert!(
            text.contains("normal:\"n.png\"") && !text.contains("Some"),
            "{text}"
        );
        let none = v3
            .replace(r#"normal: "n.png","#, "")
            .replace(r#"orm: "orm.png","#, "");
        let e = parse(&none, Path::new("v3.ron")).expect_err("no image");
        assert!(e.to_string().contains("decals[0].image"), "{e}");
    }

    #[test]
    fn optional_fields_read_as_spec_writes_them_with_or_without_some() {
        let text = r#"(version: 3, model: "m.glb", decals: [(name: "d", text: (string: "ACME",
            font: "DejaVu Sans", weight: 700, colour: (200, 30, 30, 255), align: center),
            mirror: Some((normal: (1.0, 0.0, 0.0), offset: 0.0)), depth_range: 0.3,
            receivers: ["Monkey", "door_left"], center: (0, 0, 1), view: (0, 0, -1),
            up: (0, 1, 0), size: (1, 1))])"#;
        let p = parse(text, Path::new("t.ron")).expect("opens");
        let d = &p.decals[0];
        let t = d.text.as_ref().expect("text");
        assert_eq!(
            (t.string.as_str(), t.weight, t.colour),
            ("ACME", 700, [200, 30, 30, 255])
        );
        assert_eq!(d.mirror.map(|m| m.normal), Some([1.0, 0.0, 0.0]));
        assert_eq!(d.depth_range, Some(0.3));
        assert_eq!(d.receivers, ["Monkey", "door_left"]);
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
