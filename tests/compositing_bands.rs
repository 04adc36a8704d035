//! Compositing reads a decal's covered texels band by band (`CoveredTaps`): every covered texel
//! once, in texel order, inside its band, and a footprint made wrong never writes elsewhere.

use std::collections::BTreeSet;
use std::sync::Mutex;

use isodecal::assets_gen::{default_project, wineglass};
use isodecal::engine::composite::resample::CoveredTaps;
use isodecal::engine::composite::tap_bands::{TapSource, in_bands};
use isodecal::engine::frame::Frame;
use isodecal::engine::network::Network;
use isodecal::engine::pipeline::{Method, PreparedScene, bake_decal};

/// The texels `source`'s bands hand out, sorted; fails where one lies outside its band or a
/// band's taps are out of order.
fn texels_read(source: &dyn TapSource, w: u32, h: u32) -> Vec<u32> {
    let read = Mutex::new(Vec::new());
    let mut texture = vec![[0u16; 4]; (w * h) as usize];
    in_bands(
        source,
        w,
        h,
        [Some(&mut texture[..])],
        |band, first, texels| {
            let len = texels[0].as_ref().map_or(0, |t| t.len()) as u32;
            assert!(band.windows(2).all(|p| p[0].texel < p[1].texel));
            assert!(band.iter().all(|t| (first..first + len).contains(&t.texel)));
            read.lock()
                .expect("lock")
                .extend(band.iter().map(|t| t.texel));
        },
    );
    let mut read = read.into_inner().expect("lock");
    read.sort_unstable();
    read
}

#[test]
fn covered_taps_are_every_covered_texel_once_and_stay_in_their_bands() {
    // The label on the wine glass at 1024² (bands of 32 rows).
    let prepared = PreparedScene::new(wineglass::scene(48, 40, 1024));
    let frame = Frame::new(&default_project().decals[0].frame_spec()).expect("frame");
    let network = Network::parse("8x8").expect("network");
    let mut bake = bake_decal(&prepared, &frame, &network, Method::Warp, 1024).expect("bake");
    let m = bake.materials.first_mut().expect("a material");
    let (w, h) = (m.footprint.width, m.footprint.height);
    let want: Vec<u32> = (0..m.footprint.samples.len())
        .filter(|&k| m.covered[k] && m.map[k].is_some())
        .map(|k| m.footprint.samples[k].texel)
        .collect::<BTreeSet<u32>>()
        .into_iter()
        .collect();
    assert!(want.len() > 1000, "{} covered texels", want.len());
    let source = CoveredTaps::new(&m.footprint, &m.map, &m.covered, &m.weights);
    assert_eq!(texels_read(&source, w, h), want);
    // A footprint made wrong (samples out of order) loses texels, never writes elsewhere.
    m.footprint.samples.reverse();
    let source = CoveredTaps::new(&m.footprint, &m.map, &m.covered, &m.weights);
    assert!(texels_read(&source, w, h).len() < want.len());
}
