//! Taps written into their textures by bands of rows on every core: the taps come in texel
//! order (one a texel), listed beforehand or made as each band is read, so each band's taps
//! write only into the band's rows. Profiled at 4096², collecting every tap's new value and
//! writing them back one by one on one core was a third of compositing a decal.

use std::borrow::Cow;
use std::ops::Range;

use rayon::prelude::*;

use glam::DVec2;

/// One texel the decal reaches, with what every channel's resampling reads: its frame
/// coordinates, their change per texel step (the filter footprint), the decal's weight there
/// and the triangle whose surface the texel shows (the tangent frame of a normal decal).
#[derive(Clone, Copy, Debug)]
pub struct Tap {
    /// Texel index, `j * width + i`.
    pub texel: u32,
    /// Scene triangle (for a gutter texel, the one of the chart texel it continues).
    pub tri: u32,
    /// Which repetition of the texture the texel's unwrapped UV lies in.
    pub tile: [i32; 2],
    /// Frame coordinates.
    pub rs: DVec2,
    /// Their change one texel to the right.
    pub dx: DVec2,
    /// Their change one texel down.
    pub dy: DVec2,
    /// The decal's weight (1; less where a limit fades it).
    pub weight: f32,
}

/// Texels per band (about a quarter of a megabyte of 16-bit RGBA a texture).
const BAND_TEXELS: usize = 1 << 15;

/// One texture's texels, row-major.
pub type Texels<'a> = &'a mut [[u16; 4]];

/// Taps in texel order (one a texel), read a band at a time: a list made beforehand
/// ([`TapList`]) or taps made as each band is read, so that millions of them never stand in
/// memory at once.
pub trait TapSource: Sync {
    /// Calls `f` with the taps whose texels lie in `texels`, in texel order (not at all where
    /// there are none).
    fn read(&self, texels: Range<usize>, f: &mut dyn FnMut(&[Tap]));
}

/// Taps listed beforehand, in texel order: a list that is not (or holds a texel twice) is
/// sorted and the repeats dropped, so that a band's taps are always one slice of it.
pub struct TapList<'a>(Cow<'a, [Tap]>);

impl<'a> TapList<'a> {
    /// The taps of `taps`, in texel order.
    pub fn new(taps: impl Into<Cow<'a, [Tap]>>) -> Self {
        let taps = taps.into();
        if taps.par_windows(2).all(|p| p[0].texel < p[1].texel) {
            return Self(taps);
        }
        let mut sorted = taps.into_owned();
        sorted.sort_by_key(|t| t.texel);
        sorted.dedup_by_key(|t| t.texel);
        Self(Cow::Owned(sorted))
    }
}

impl TapSource for TapList<'_> {
    fn read(&self, texels: Range<usize>, f: &mut dyn FnMut(&[Tap])) {
        let at = |texel: usize| self.0.partition_point(|t| (t.texel as usize) < texel);
        let taps = &self.0[at(texels.start)..at(texels.end)];
        if !taps.is_empty() {
            f(taps);
        }
    }
}

/// Calls `f(band_taps, first_texel, band_texels)` for bands of rows of `width × height`
/// textures, on every core: `band_taps` are the taps inside the band, in texel order, and
/// `band_texels[k]` the band's rows of texture `k` (none where `textures[k]` is none or not
/// `width × height`), whose texel `t` is at `t - first_texel`.
pub fn in_bands<const N: usize>(
    taps: &dyn TapSource,
    width: u32,
    height: u32,
    textures: [Option<Texels<'_>>; N],
    f: impl Fn(&[Tap], u32, &mut [Option<Texels<'_>>; N]) + Sync,
) {
    let w = width.max(1) as usize;
    let band_len = (BAND_TEXELS / w).max(1) * w;
    let total = w * height as usize;
    let bands = total.div_ceil(band_len);
    let mut slices: Vec<[Option<Texels<'_>>; N]> =
        (0..bands).map(|_| std::array::from_fn(|_| None)).collect();
    for (k, texels) in textures.into_iter().enumerate() {
        let Some(texels) = texels.filter(|t| t.len() == total) else {
            continue;
        };
        for (band, chunk) in texels.chunks_mut(band_len).enumerate() {
            slices[band][k] = Some(chunk);
        }
    }
    slices
        .into_par_iter()
        .enumerate()
        .for_each(|(band, mut texels)| {
            let first = band * band_len;
            taps.read(first..(first + band_len).min(total), &mut |band_taps| {
                f(band_taps, first as u32, &mut texels);
            });
        });
}

#[cfg(test)]
mod tests {
    use super::*;
    use glam::DVec2;

    #[test]
    fn every_tap_reaches_its_own_texel_in_each_texture_given() {
        let (w, h) = (7u32, 9000u32);
        let taps: Vec<Tap> = (0..w * h)
            .filter(|t| t % 3 == 0)
            .map(|texel| Tap {
                texel,
                tri: 0,
                tile: [0, 0],
                rs: DVec2::ZERO,
                dx: DVec2::ZERO,
                dy: DVec2::ZERO,
                weight: 1.0,
            })
            .collect();
        // Given out of order and with texels past the texture, as a careless caller might.
        let mut taps: Vec<Tap> = taps.into_iter().rev().collect();
        let mut past = taps[0];
        past.texel = w * h + 2;
        taps.push(past);
        let mut a = vec![[0u16; 4]; (w * h) as usize];
        let mut b = vec![[0u16; 4]; (w * h) as usize];
        let mut wrong = vec![[0u16; 4]; 5];
        in_bands(
            &TapList::new(taps),
            w,
            h,
            [
                Some(&mut a[..]),
                None,
                Some(&mut b[..]),
                Some(&mut wrong[..]),
            ],
            |band, first, texels| {
                assert!(texels[1].is_none() && texels[3].is_none());
                for tap in band {
                    let i = (tap.texel - first) as usize;
                    for (k, t) in texels.iter_mut().enumerate() {
                        if let Some(t) = t {
                            t[i] = [tap.texel as u16, k as u16, 1, 1];
                        }
                    }
                }
            },
        );
        for (t, (x, y)) in a.iter().zip(&b).enumerate() {
            let want = |k: u16| {
                if t % 3 == 0 {
                    [t as u16, k, 1, 1]
                } else {
                    [0; 4]
                }
            };
            assert_eq!((*x, *y), (want(0), want(2)), "texel {t}");
        }
        assert_eq!(wrong, vec![[0u16; 4]; 5]);
    }
}
