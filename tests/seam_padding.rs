//! Chart borders are padded: on the duck (a UV atlas with gutters between its charts), with a
//! decal over its side, texels no triangle uses next to decorated ones take the decal's colour a
//! few texels deep, and texels the surface uses outside the decal keep the texture's colour.

mod common;

use isodecal::engine::texels::seam_padding::{PADDING_TEXELS, used_texels};
use isodecal::project::{DecalSpec, PROJECT_VERSION, Project};

#[test]
fn gutter_texels_beside_the_decal_are_padded_and_nothing_else_changes() {
    let Some(duck) = common::shared_model("duck.glb") else {
        return;
    };
    let scene = isodecal::engine::import::gltf_scene::scene(&duck).expect("duck");
    let (lo, hi) = scene.bounds();
    let (center, extent) = ((lo + hi) * 0.5, (hi - lo).length());
    let dir = tempfile::tempdir().expect("temp dir");
    let repo = common::repo();
    let project = Project {
        version: PROJECT_VERSION,
        model: duck.display().to_string(),
        resolution: 1024,
        decals: vec![DecalSpec {
            name: "emblem".into(),
            image: Some(repo.join("assets/decal-grid.png").display().to_string()),
            center: (center + glam::DVec3::Z * extent).to_array(),
            view: [0.0, 0.0, -1.0],
            up: [0.0, 1.0, 0.0],
            size: [0.5 * extent, 0.5 * extent],
            network: isodecal::engine::network::NetworkSpec::DEFAULT,
            tolerance: None,
            method: Default::default(),
            opacity: 1.0,
            depth_range: None,
            angle_limit: None,
            hidden: false,
            ..DecalSpec::default()
        }],
        camera: None,
        unique_layout: Vec::new(),
    };
    let path = dir.path().join("duck.ron");
    let export = common::bake(&project, &path);
    let m = &export.decals[0].bake.materials[0];
    let base = export.model.prepared.scene.materials[m.material as usize]
        .texture
        .clone()
        .expect("the duck has a texture");
    let out = &export.textures[&m.material];
    let (w, h) = (out.width as usize, out.height as usize);
    let used = used_texels(
        &export.model.prepared.scene,
        m.material,
        out.width,
        out.height,
    );
    let mut decorated = vec![false; w * h];
    for (k, s) in m.footprint.samples.iter().enumerate() {
        decorated[s.texel as usize] |= m.covered[k];
    }
    // Distance in 4-steps from the decorated texels through unused ones.
    let mut ring = vec![usize::MAX; w * h];
    let mut frontier: Vec<usize> = (0..w * h).filter(|&c| decorated[c]).collect();
    frontier.iter().for_each(|&c| ring[c] = 0);
    for step in 1..=PADDING_TEXELS {
        let mut next = Vec::new();
        for &c in &frontier {
            let (i, j) = (c % w, c / w);
            let around = [
                (i > 0).then(|| c - 1),
                (i + 1 < w).then(|| c + 1),
                (j > 0).then(|| c - w),
                (j + 1 < h).then(|| c + w),
            ];
            for q in around.into_iter().flatten() {
                if !used[q] && ring[q] == usize::MAX {
                    ring[q] = step;
                    next.push(q);
                }
            }
        }
        frontier = next;
    }
    let mut padded = 0;
    for c in 0..w * h {
        let changed = out.texels[c] != base.texels[c];
        if ring[c] >= 1 && ring[c] <= PADDING_TEXELS {
            padded += 1;
        } else if !decorated[c] {
            assert!(
                !changed,
                "texel {c} changed outside the decal and its padding"
            );
        }
    }
    println!(
        "{padded} gutter texels padded beside {} decorated",
        m.texels_covered
    );
    assert!(padded > 500, "{padded}");
    // A padded texel next to the decal holds a mean of decorated neighbours, not the gutter.
    let first_ring: Vec<usize> = (0..w * h).filter(|&c| ring[c] == 1).collect();
    let differ = first_ring
        .iter()
        .filter(|&&c| out.texels[c] != base.texels[c])
        .count();
    assert!(
        differ * 10 >= first_ring.len() * 9,
        "{differ} of {}",
        first_ring.len()
    );
}
