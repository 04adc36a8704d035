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
        if !(2..=1024).contains(&n_r) || !(2..=1024).contains(&n_s) {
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

/// The network a decal asks for: fixed, or chosen to meet an error tolerance.
#[derive(Clone, Debug, PartialEq)]
pub enum NetworkChoice {
    /// The lines given.
    Fixed(Network),
    /// Lines inserted where needed until the max isometry error is within the tolerance.
    Auto,
}

impl NetworkChoice {
    /// Parses `"auto"` or `NxM`.
    ///
    /// # Errors
    /// As [`Network::parse`].
    pub fn parse(text: &str) -> Result<Self> {
        if text.trim().eq_ignore_ascii_case("auto") {
            Ok(Self::Auto)
        } else {
            Network::parse(text).map(Self::Fixed)
        }
    }
}
