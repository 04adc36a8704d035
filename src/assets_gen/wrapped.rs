//! Example projects of wrapped decals: a label round the wine glass's bowl, going round the
//! back, and the logo as a sticker on the teapot's body.

use crate::engine::geodesic::Mapping;
use crate::engine::network::NetworkSpec;
use crate::project::{DecalSpec, OrbitCamera, PROJECT_VERSION, Project};

/// A label 4.6 wide round the wine glass's bowl where it is widest (0.82 of its circumference),
/// wrapped from the front: its lengths along the glass are the image's.
pub fn wineglass_label_project() -> Project {
    let label = DecalSpec {
        name: "label".into(),
        image: Some("../assets/decal-grid.png".into()),
        center: [0.0, 1.9, 2.0],
        size: [4.6, 0.6],
        network: NetworkSpec::Auto,
        mapping: Mapping::Wrapped,
        ..DecalSpec::default()
    };
    Project {
        version: PROJECT_VERSION,
        model: "../assets/wineglass.glb".into(),
        resolution: 1024,
        decals: vec![label],
        // From the side: the label running round the bowl, away from its view.
        camera: Some(OrbitCamera {
            target: [0.0, 1.6, 0.0],
            distance: 4.4,
            yaw: 1.15,
            pitch: 0.18,
            fov_y: 0.7,
            orthographic: false,
        }),
        unique_layout: Vec::new(),
    }
}

/// The logo as a sticker on the teapot's body, wide enough to run round toward the spout and
/// the handle, on the body alone.
pub fn teapot_sticker_project() -> Project {
    let sticker = DecalSpec {
        name: "sticker".into(),
        image: Some("../assets/logo.svg".into()),
        center: [0.0, 1.5, 6.0],
        size: [2.6, 2.6],
        network: NetworkSpec::Auto,
        mapping: Mapping::Wrapped,
        receivers: vec!["body".into()],
        ..DecalSpec::default()
    };
    Project {
        version: PROJECT_VERSION,
        model: "../assets/teapot.glb".into(),
        resolution: 1024,
        decals: vec![sticker],
        camera: None,
        unique_layout: Vec::new(),
    }
}
