//! A project of three decals on `../shared/models/car.glb` (a stylised sports car: 14 materials
//! without textures, tiled UVs, coordinates in the hundreds): an emblem on the door seen from
//! the side, one on the bonnet seen from above, one on the tail seen from behind. Each reaches
//! only the near side of the car (depth range), and the materials under them get unique layouts.

use crate::engine::network::NetworkSpec;
use crate::engine::pipeline::Method;
use crate::project::{DecalSpec, PROJECT_VERSION, Project};

/// The car project, with `model` and `image` as the project should name them.
pub fn car_project(model: &str, image: &str) -> Project {
    let decal = |name: &str, center: [f64; 3], view: [f64; 3], up: [f64; 3], side: f64| DecalSpec {
        name: name.into(),
        image: Some(image.into()),
        center,
        view,
        up,
        size: [side, side],
        network: NetworkSpec::Auto,
        tolerance: None,
        method: Method::Warp,
        opacity: 1.0,
        hidden: false,
        depth_range: Some(100.0),
        angle_limit: Some(80.0),
        ..DecalSpec::default()
    };
    Project {
        version: PROJECT_VERSION,
        model: model.into(),
        resolution: 2048,
        decals: vec![
            decal(
                "door",
                [20.0, 70.0, 300.0],
                [0.0, 0.0, -1.0],
                [0.0, 1.0, 0.0],
                70.0,
            ),
            decal(
                "bonnet",
                [200.0, 400.0, 0.0],
                [0.0, -1.0, 0.0],
                [1.0, 0.0, 0.0],
                60.0,
            ),
            decal(
                "tail",
                [-500.0, 70.0, 0.0],
                [1.0, 0.0, 0.0],
                [0.0, 1.0, 0.0],
                60.0,
            ),
        ],
        camera: None,
        unique_layout: Vec::new(),
    }
}
