//! `isodecal render`: the project through the editor's own renderer, offscreen.

use std::path::PathBuf;

use clap::Args;

use crate::bake::{BakeOptions, SceneCache, bake_project};
use crate::engine::frame::Frame;
use crate::engine::pipeline::BakeControl;
use crate::project::{self, OrbitCamera};
use crate::render::camera::{DEFAULT_LIGHT, along_decal, key_light};
use crate::render::offscreen::{Headless, RenderScene};
use crate::render::scene_renderer::View;

use super::Failure;

/// Arguments of `render`.
#[derive(Debug, Args)]
pub struct RenderArgs {
    /// The project.
    pub project: PathBuf,
    /// The PNG to write.
    #[arg(long)]
    pub out: PathBuf,
    /// Image size WxH.
    #[arg(long, default_value = "1024x1024")]
    pub size: String,
    /// Look along this decal's V with its up, spanning exactly its frame (orthographic).
    #[arg(long)]
    pub along_decal: Option<String>,
    /// Texture colours without lighting.
    #[arg(long)]
    pub unlit: bool,
}

fn bad(message: String) -> Failure {
    Failure { status: 2, message }
}

fn parse_size(text: &str) -> Result<[u32; 2], Failure> {
    let wrong = || {
        bad(format!(
            "--size '{text}': expected WxH, for example 1024x1024"
        ))
    };
    let (w, h) = text.split_once(['x', 'X']).ok_or_else(wrong)?;
    let (w, h): (u32, u32) = (
        w.parse().map_err(|_| wrong())?,
        h.parse().map_err(|_| wrong())?,
    );
    if !(1..=8192).contains(&w) || !(1..=8192).contains(&h) {
        return Err(bad(format!(
            "--size '{text}': each side must be between 1 and 8192"
        )));
    }
    Ok([w, h])
}

/// Runs `render`.
pub fn run(args: &RenderArgs) -> Result<(), Failure> {
    let size = parse_size(&args.size)?;
    let project = project::load(&args.project)?;
    let frame = match &args.along_decal {
        Some(name) => {
            // A mirrored twin goes by `<decal>-mirror`, as in report.json.
            let mut named = None;
            for d in &project.decals {
                if &d.name == name {
                    named = Some(d.clone());
                } else if let Some(twin) = project::twin(d)?.filter(|t| &t.name == name) {
                    named = Some(twin);
                }
                if named.is_some() {
                    break;
                }
            }
            let d = named.ok_or_else(|| {
                bad(format!(
                    "--along-decal '{name}': the project has no decal (or mirrored twin) of that name"
                ))
            })?;
            Some(Frame::new(&d.frame_spec())?)
        }
        None => None,
    };
    let mut bake = bake_project(
        &project,
        &args.project,
        &mut SceneCache::new(),
        &BakeOptions::default(),
        BakeControl::full(),
    )?;
    // A render shows every decal: one whose image cannot be read fails it, as an export.
    if !bake.left_out.is_empty() {
        return Err(bake.left_out.swap_remove(0).error.into());
    }
    let scene = &bake.prepared().scene;
    let textures = bake.material_textures();
    let gpu = Headless::new().map_err(|message| Failure { status: 1, message })?;
    let aspect = f64::from(size[0]) / f64::from(size[1]);
    let (lo, hi) = scene.bounds();
    let camera = project
        .camera
        .unwrap_or_else(|| OrbitCamera::framing(lo, hi));
    let diagonal = bake.prepared().diagonal;
    let (azimuth, elevation) = DEFAULT_LIGHT;
    let light = match &frame {
        Some(f) => key_light(f.view, f.up, azimuth, elevation),
        None => key_light(camera.forward(), glam::DVec3::Y, azimuth, elevation),
    };
    let shading = bake.material_shading();
    let tangents = shading
        .iter()
        .any(|s| s.has_relief)
        .then(|| bake.prepared().tangents().world.as_slice());
    let input = RenderScene {
        scene,
        textures: &textures,
        shading: &shading,
        tangents,
    };
    let image = gpu
        .render(&input, &[], |origin| View {
            size,
            clip_from_world: match &frame {
                Some(f) => along_decal(f, diagonal, origin),
                None => camera.clip_from_world(aspect, origin),
            },
            light_dir: light,
            unlit: args.unlit,
        })
        .map_err(|message| Failure { status: 1, message })?;
    let mut png = std::io::Cursor::new(Vec::new());
    image
        .write_to(&mut png, image::ImageFormat::Png)
        .map_err(|e| Failure {
            status: 1,
            message: format!("cannot encode {}: {e}", args.out.display()),
        })?;
    crate::storage::atomic_write(&args.out, png.get_ref())?;
    println!(
        "rendered {} ({}x{}, {}) on {}",
        args.out.display(),
        size[0],
        size[1],
        if args.unlit { "unlit" } else { "lit" },
        gpu.adapter
    );
    Ok(())
}
