//! The guiding-curve network: lines of constant r (vertical) and of constant s (horizontal),
//! boundaries included (SPEC "Guiding-curve network").

use serde::{Deserialize, Serialize};

use super::error::{Error, Result};

/// The positions of the network's lines, in frame fractions, sorted, boundaries included.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Network {
    /// Values of r of the vertical lines.
    pub r_lines: Vec<f64>,
    /// Values of s of the horizontal lines.
    pub s_lines: Vec<f64>,
}

impl Network {
    /// `n_r × n_s` evenly spaced lines, each count at least 2.
    ///
    /// # Errors
    /// [`Error::InvalidParameter`] naming `network` when a count is below 2 or above 1024.
    pub fn uniform(n_r: usize, n_s: usize) -> Result<Self> {
        if !NetworkSpec::LINES.contains(&n_r) || !NetworkSpec::LINES.contains(&n_s) {
            return Err(Error::InvalidParameter {
                field: "network".into(),
                reason: format!(
                    "{n_r}x{n_s}: each count must be between 2 and 1024 (boundaries included)"
                ),
            });
        }
        let lines = |n: usize| (0..n).map(|i| i as f64 / (n - 1) as f64).collect();
        Ok(Self {
            r_lines: lines(n_r),
            s_lines: lines(n_s),
        })
    }

    /// Parses `"8x8"` or `"4x32"`.
    ///
    /// # Errors
    /// [`Error::InvalidParameter`] naming `network`.
    pub fn parse(text: &str) -> Result<Self> {
        let bad = || Error::InvalidParameter {
            field: "network".into(),
            reason: format!("'{text}' is not of the form NxM (for example 8x8 or 4x32) or auto"),
        };
        let (a, b) = text.split_once(['x', 'X']).ok_or_else(bad)?;
        let n_r = a.trim().parse().map_err(|_| bad())?;
        let n_s = b.trim().parse().map_err(|_| bad())?;
        Self::uniform(n_r, n_s)
    }

    /// The `n_r x n_s` label of the network.
    pub fn label(&self) -> String {
        format!("{}x{}", self.r_lines.len(), self.s_lines.len())
    }

    /// Number of lines, both families.
    pub fn line_count(&self) -> usize {
        self.r_lines.len() + self.s_lines.len()
    }
}

/// The network a decal asks for, as projects and the command line write it: `NxM` (n_r lines
/// of constant r by n_s of constant s, boundaries included) or `auto` (lines inserted until the
/// max isometry error is within the decal's tolerance). Parsed once, here, for every front end.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(try_from = "String", into = "String")]
pub enum NetworkSpec {
    /// `n_r × n_s` evenly spaced lines.
    Uniform {
        /// Lines of constant r (vertical).
        n_r: usize,
        /// Lines of constant s (horizontal).
        n_s: usize,
    },
    /// Chosen to meet the decal's error tolerance.
    Auto,
}

impl NetworkSpec {
    /// The network of a decal that names none.
    pub const DEFAULT: Self = Self::Uniform { n_r: 8, n_s: 8 };
    /// The lines a uniform network may have per family, boundaries included.
    pub const LINES: std::ops::RangeInclusive<usize> = 2..=1024;

    /// The uniform lines, or `None` for `auto`.
    ///
    /// # Errors
    /// As [`Network::uniform`].
    pub fn uniform_network(self) -> Option<Result<Network>> {
        match self {
            Self::Uniform { n_r, n_s } => Some(Network::uniform(n_r, n_s)),
            Self::Auto => None,
        }
    }
}

impl Default for NetworkSpec {
    fn default() -> Self {
        Self::DEFAULT
    }
}

impl std::str::FromStr for NetworkSpec {
    type Err = Error;

    /// Parses `"auto"` or `NxM` (counts in [`NetworkSpec::LINES`]).
    fn from_str(text: &str) -> Result<Self> {
        if text.trim().eq_ignore_ascii_case("auto") {
            return Ok(Self::Auto);
        }
        let n = Network::parse(text)?;
        Ok(Self::Uniform {
            n_r: n.r_lines.len(),
            n_s: n.s_lines.len(),
        })
    }
}

impl std::fmt::Display for NetworkSpec {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Self::Uniform { n_r, n_s } => write!(f, "{n_r}x{n_s}"),
            Self::Auto => f.write_str("auto"),
        }
    }
}

impl TryFrom<String> for NetworkSpec {
    type Error = String;

    fn try_from(text: String) -> std::result::Result<Self, String> {
        text.parse().map_err(|e: Error| e.to_string())
    }
}

impl From<NetworkSpec> for String {
    fn from(n: NetworkSpec) -> Self {
        n.to_string()
    }
}

#[cfg(test)]
mod spec_tests {
    use super::*;

    #[test]
    fn network_specs_parse_once_and_print_back() {
        for (text, spec) in [
            ("8x8", NetworkSpec::DEFAULT),
            ("4X32", NetworkSpec::Uniform { n_r: 4, n_s: 32 }),
            (" Auto ", NetworkSpec::Auto),
        ] {
            assert_eq!(text.parse::<NetworkSpec>().ok(), Some(spec), "{text}");
        }
        assert_eq!(NetworkSpec::Uniform { n_r: 4, n_s: 32 }.to_string(), "4x32");
        for bad in ["8", "1x8", "8x1025", "x", "auto8"] {
            assert!(bad.parse::<NetworkSpec>().is_err(), "{bad}");
        }
    }
}
