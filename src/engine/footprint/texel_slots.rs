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

/// The groups of texels met batch after batch, each texel's absorbed into its first group:
/// one pass per batch. (Merging each batch's sorted list into the list so far moved that whole
/// list once a batch: on the car's tiled UVs, 2048², half of an 11 s export.)
pub(super) struct GroupsSoFar {
    /// Per texel, its group's index in `groups` (`u32::MAX`: none yet).
    index: Vec<u32>,
    groups: Vec<TexelGroup>,
    eps: f64,
}

impl GroupsSoFar {
    /// None yet, over a texture of `texels` texels; samples closer than `eps` are one point.
    pub fn new(texels: usize, eps: f64) -> Self {
        Self {
            index: vec![u32::MAX; texels],
            groups: Vec::new(),
            eps,
        }
    }

    /// A later batch's groups taken in (earlier batches win ties).
    pub fn absorb(&mut self, later: Vec<TexelGroup>) {
        for g in later {
            let Some(slot) = self.index.get_mut(g.texel as usize) else {
                continue;
            };
            match self.groups.get_mut(*slot as usize) {
                Some(first) => first.absorb(&g, self.eps),
                None => {
                    *slot = self.groups.len() as u32;
                    self.groups.push(g);
                }
            }
        }
    }

    /// Every texel's group, in texel order.
    pub fn into_sorted(mut self) -> Vec<TexelGroup> {
        self.groups.sort_unstable_by_key(|g| g.texel);
        self.groups
    }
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

    #[test]
    fn later_batches_are_absorbed_into_the_first_group_of_each_texel() {
        let group = |texel: u32, c: Candidate| TexelGroup {
            texel,
            best: Some(c),
            first: c.point,
            differs: false,
        };
        let mut so_far = GroupsSoFar::new(16, 1e-3);
        so_far.absorb(vec![group(3, at(5, 2.0, 0.0)), group(9, at(1, 1.0, 0.0))]);
        so_far.absorb(vec![group(2, at(4, 1.0, 0.0)), group(3, at(6, 1.0, 1.0))]);
        let got: Vec<(u32, Option<u32>, bool)> = so_far
            .into_sorted()
            .iter()
            .map(|g| (g.texel, g.best.map(|b| b.tri), g.differs))
            .collect();
        // Texel 3: the later, nearer sample wins; its point lies apart from the first's.
        assert_eq!(
            got,
            vec![(2, Some(4), false), (3, Some(6), true), (9, Some(1), false)]
        );
    }
}
