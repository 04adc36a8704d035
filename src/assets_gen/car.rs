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

/// A livery on both sides of the car (`../shared/models/car.glb`, when that folder is checked
/// out beside the repository): the word RX-7 on the near door, mirrored across the car's middle
/// (z = 0) onto the far door, where it reads the same way. The materials under the two get
/// unique layouts (the car's UVs tile).
pub fn car_livery_project() -> Project {
    let door = DecalSpec {
        name: "door".into(),
        text: Some(crate::engine::composite::text_layout::TextDecal {
            weight: 700,
            colour: [190, 25, 35, 255],
            ..crate::engine::composite::text_layout::TextDecal::new("RX-7")
        }),
        center: [-10.0, 72.0, 300.0],
        view: [0.0, 0.0, -1.0],
        up: [0.0, 1.0, 0.0],
        size: [110.0, 36.0],
        network: NetworkSpec::DEFAULT,
        depth_range: Some(100.0),
        angle_limit: Some(80.0),
        mirror: Some(crate::project::MirrorPlane {
            normal: [0.0, 0.0, 1.0],
            offset: 0.0,
        }),
        ..DecalSpec::default()
    };
    Project {
        version: PROJECT_VERSION,
        model: "../../shared/models/car.glb".into(),
        resolution: 2048,
        decals: vec![door],
        camera: None,
        // What `--unique-layout auto` finds under the door and its twin.
        unique_layout: vec!["Material_9".into()],
    }
}
