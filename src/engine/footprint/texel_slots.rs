//! The samples of a band of texture rows, reduced per texel as the band's triangles are
//! rasterised: a slot per texel holds the front-most visible sample, the first sample and
//! whether the texel's samples lie apart. Profiled at 4096², gathering every sample of the band,
//! ordering them by texel and reducing the runs was most of the footprint's time (memory moved
//! three times); the slots touch each sample once, and their scan is in texel order already.

use glam::DVec3;

/// A sample the frame sees: a candidate for its texel's decal.
#[derive(Clone, Copy, Debug)]
pub(super) struct Candidate {
    /// Depth along V (the front-most candidate wins).
    pub depth: f64,
    pub tri: u32,
    /// Which repetition of the texture the unwrapped texel lies in.
    pub tile: [i32; 2],
    pub point: DVec3,
}

impl Candidate {
    /// Whether `self` wins over `other`: nearer, or as near and first in (triangle, tile)
    /// order, so the choice does not depend on the order samples come in.
    fn wins_over(&self, other: &Candidate) -> bool {
        self.depth < other.depth
            || (self.depth == other.depth && (self.tri, self.tile) < (other.tri, other.tile))
    }
}

/// What one texel's samples come to.
#[derive(Clone, Copy, Debug)]
pub(super) struct TexelGroup {
    pub texel: u32,
    /// The front-most visible sample near the frame.
    pub best: Option<Candidate>,
    /// The first sample's point (visible or not).
    pub first: DVec3,
    /// Whether some sample lies apart from the first (texture space shared by other surface).
    pub differs: bool,
}

impl TexelGroup {
    /// `other`'s samples (the same texel's) taken in too.
    pub fn absorb(&mut self, other: &TexelGroup, eps: f64) {
        self.differs |= other.differs || (other.first - self.first).length() > eps;
        if let Some(c) = other.best
            && self.best.is_none_or(|b| c.wins_over(&b))
        {
            self.best = Some(c);
        }
    }
}

/// A worker's slots, kept from band to band: a slot is in use when its stamp is the band's, so
/// a new band costs no clearing.
#[derive(Default)]
pub(super) struct BandSlots {
    stamps: Vec<u32>,
    groups: Vec<TexelGroup>,
    generation: u32,
    start: u32,
    len: usize,
    eps2: f64,
    /// Texels of the band with a visible sample so far.
    visible: usize,
}

impl BandSlots {
    /// Starts a band of `len` texels from texel `start`; samples closer than `eps` count as one
    /// point.
    pub fn begin(&mut self, start: u32, len: usize, eps: f64) {
        self.generation = self.generation.wrapping_add(1);
        if self.generation == 0 {
            self.stamps.iter_mut().for_each(|s| *s = 0);
            self.generation = 1;
        }
        if self.stamps.len() < len {
            self.stamps.resize(len, 0);
            let blank = TexelGroup {
                texel: 0,
                best: None,
                first: DVec3::ZERO,
                differs: false,
            };
            self.groups.resize(len, blank);
        }
        (self.start, self.len, self.eps2) = (start, len, eps * eps);
        self.visible = 0;
    }

    /// One sample of texel `texel` (inside the band) at `point`; `candidate` when visible.
    #[inline]
    pub fn add(&mut self, texel: u32, point: DVec3, candidate: Option<Candidate>) {
        // Outside the band (never, as the pieces are cut) wraps past the slots and is ignored.
        let k = texel.wrapping_sub(self.start) as usize;
        let (Some(stamp), Some(g)) = (self.stamps.get_mut(k), self.groups.get_mut(k)) else {
            return;
        };
        if *stamp != self.generation {
            *stamp = self.generation;
            self.visible += usize::from(candidate.is_some());
            *g = TexelGroup {
                texel,
                best: candidate,
                first: point,
                differs: false,
            };
            return;
        }
        if !g.differs {
            g.differs = (point - g.first).length_squared() > self.eps2;
        }
        if let Some(c) = candidate
            && g.best.is_none_or(|b| c.wins_over(&b))
        {
            self.visible += usize::from(g.best.is_none());
            g.best = Some(c);
        }
    }

    /// How many of the band's texels have a visible sample (what a list of them holds).
    pub fn visible(&self) -> usize {
        self.visible
    }

    /// The band's texels that got samples, in texel order.
    pub fn groups(&self) -> impl Iterator<Item = &TexelGroup> {
        let used = self.stamps[..self.len].iter().zip(&self.groups[..self.len]);
        used.filter(|(s, _)| **s == self.generation).map(|(_, g)| g)
    }
}

/// Two texel-sorted group lists merged into one (earlier batches win ties).
pub(super) fn merge(a: Vec<TexelGroup>, b: Vec<TexelGroup>, eps: f64) -> Vec<TexelGroup> {
    let mut out = Vec::with_capacity(a.len().max(b.len()));
    let (mut a, mut b) = (a.into_iter().peekable(), b.into_iter().peekable());
    loop {
        let next = match (a.peek(), b.peek()) {
            (Some(x), Some(y)) if x.texel == y.texel => {
                let (mut x, y) = (a.next(), b.next());
                if let (Some(x), Some(y)) = (x.as_mut(), y) {
                    x.absorb(&y, eps);
                }
                x
            }
            (Some(x), Some(y)) if x.texel < y.texel => a.next(),
            (Some(_), Some(_)) | (None, Some(_)) => b.next(),
            (Some(_), None) => a.next(),
            (None, None) => break,
        };
        out.extend(next);
    }
    out
}

/// One list of several, in order.
pub(super) fn flatten(lists: Vec<Vec<TexelGroup>>) -> Vec<TexelGroup> {
    let mut all = Vec::with_capacity(lists.iter().map(Vec::len).sum());
    lists.into_iter().for_each(|list| all.extend(list));
    all
}

#[cfg(test)]
mod tests {
    use super::*;

    fn at(tri: u32, depth: f64, x: f64) -> Candidate {
        Candidate {
            depth,
            tri,
            tile: [0, 0],
            point: DVec3::new(x, 0.0, depth),
        }
    }

    #[test]
    fn slots_keep_the_front_most_sample_whatever_the_order_and_reuse_without_clearing() {
        let mut slots = BandSlots::default();
        let samples = [
            (7, Some(at(3, 2.0, 0.0))),
            (5, None),
            (7, Some(at(1, 1.0, 0.0))),
            (7, Some(at(0, 1.0, 1.0))),
            (9, Some(at(2, 4.0, 0.5))),
        ];
        let mut orders = vec![samples.to_vec()];
        orders.push(samples.iter().rev().copied().collect());
        let mut seen = Vec::new();
        for order in orders {
            slots.begin(4, 8, 1e-3);
            for (texel, c) in order {
                slots.add(texel, c.map_or(DVec3::ZERO, |c| c.point), c);
            }
            let got: Vec<(u32, Option<u32>, bool)> = slots
                .groups()
                .map(|g| (g.texel, g.best.map(|b| b.tri), g.differs))
                .collect();
            assert_eq!(slots.visible(), 2, "texels 7 and 9");
            seen.push(got);
        }
        // Texel 7: depth 1.0 twice, triangle 0 first in order; its points lie apart.
        let expected = vec![(5, None, false), (7, Some(0), true), (9, Some(2), false)];
        assert_eq!(seen, vec![expected.clone(), expected]);
        // A new band: nothing of the last one is left.
        slots.begin(100, 4, 1e-3);
        assert_eq!((slots.groups().count(), slots.visible()), (0, 0));
    }
}
