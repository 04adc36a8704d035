//! The quality as an artist picks it: Draft (a fixed 8×8 network), Good (the network chosen for
//! 0.1%: about one decal pixel at 1024), Exact (each texel projected: the reference, slower on
//! large textures). The technical fields behind each are under Advanced.

use crate::engine::network::NetworkSpec;
use crate::engine::pipeline::Method;
use crate::project::DecalSpec;

/// One of the three qualities the properties offer.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Quality {
    /// A fixed network of 8 × 8 guiding curves.
    Draft,
    /// `network: auto` at the default tolerance.
    Good,
    /// Every texel projected exactly.
    Exact,
}

impl Quality {
    /// The buttons, in order.
    pub const ALL: [Quality; 3] = [Quality::Draft, Quality::Good, Quality::Exact];

    /// The button's label.
    pub fn name(self) -> &'static str {
        match self {
            Quality::Draft => "Draft",
            Quality::Good => "Good",
            Quality::Exact => "Exact",
        }
    }

    /// The button's hover text.
    pub fn hint(self) -> &'static str {
        match self {
            Quality::Draft => "Quick: a fixed network of 8 × 8 guiding curves",
            Quality::Good => "As many curves as it takes to stay within about one decal pixel",
            Quality::Exact => "Every texel projected exactly: the reference, and the slowest",
        }
    }

    /// The quality `d` is set to, `None` for a custom network or tolerance.
    pub fn of(d: &DecalSpec) -> Option<Quality> {
        match (d.method, d.network) {
            (Method::Exact, _) => Some(Quality::Exact),
            (Method::Warp, NetworkSpec::Auto) if d.tolerance.is_none() => Some(Quality::Good),
            (Method::Warp, NetworkSpec::Uniform { n_r: 8, n_s: 8 }) => Some(Quality::Draft),
            _ => None,
        }
    }

    /// Sets `d` to this quality.
    pub fn apply(self, d: &mut DecalSpec) {
        match self {
            Quality::Draft => (d.method, d.network) = (Method::Warp, NetworkSpec::DEFAULT),
            Quality::Good => {
                (d.method, d.network, d.tolerance) = (Method::Warp, NetworkSpec::Auto, None);
            }
            Quality::Exact => d.method = Method::Exact,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::Quality;

    #[test]
    fn each_quality_applied_reads_back_as_itself() {
        for q in Quality::ALL {
            let mut d = crate::assets_gen::default_project().decals[0].clone();
            d.tolerance = Some(0.01);
            q.apply(&mut d);
            assert_eq!(Quality::of(&d), Some(q), "{}", q.name());
        }
    }
}
