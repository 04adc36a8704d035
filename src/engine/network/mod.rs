//! The guiding-curve network: lines of constant r (vertical) and of constant s (horizontal),
//! boundaries included (SPEC "Guiding-curve network"), and where `auto` refines locally, cells
//! of the frame with lines of their own that end on the lines around them (T-junctions).

pub mod guiding_curves;

use glam::DVec2;
use serde::{Deserialize, Serialize};

use super::error::{Error, Result};
use guiding_curves::Family;

/// The positions of the network's lines, in frame fractions, sorted, boundaries included.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Network {
    /// Values of r of the vertical lines.
    pub r_lines: Vec<f64>,
    /// Values of s of the horizontal lines.
    pub s_lines: Vec<f64>,
    /// Cells refined locally, each inside a cell of the whole lines or of a cell refined before
    /// it (a quadtree per cell of the whole-line grid), parents before children.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub cells: Vec<RefinedCell>,
}

/// A rectangle of the frame refined on its own: a line of constant r across it (`r_line`), one
/// of constant s (`s_line`), or both, ending on its sides, cut it into two or four cells; or,
/// where the surface is too faceted for any smooth warp, every texel inside it is held at its
/// exact frame coordinates (neither line).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct RefinedCell {
    /// Its range of r.
    pub r: [f64; 2],
    /// Its range of s.
    pub s: [f64; 2],
    /// The r of its line of constant r, if any.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub r_line: Option<f64>,
    /// The s of its line of constant s, if any.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub s_line: Option<f64>,
}

impl RefinedCell {
    /// The rectangle, unrefined.
    pub fn leaf(r: [f64; 2], s: [f64; 2]) -> Self {
        Self {
            r,
            s,
            r_line: None,
            s_line: None,
        }
    }

    /// Whether its texels are held (it has no lines).
    pub fn is_held(&self) -> bool {
        self.r_line.is_none() && self.s_line.is_none()
    }

    /// Whether a point of the frame lies in the cell (sides included).
    pub fn contains(&self, rs: DVec2) -> bool {
        (self.r[0]..=self.r[1]).contains(&rs.x) && (self.s[0]..=self.s[1]).contains(&rs.y)
    }

    /// The cells its lines make, by s then r (none when held).
    pub fn children(&self) -> Vec<Self> {
        let cut = |range: [f64; 2], line: Option<f64>| match line {
            Some(m) => vec![[range[0], m], [m, range[1]]],
            None => vec![range],
        };
        let (rs, ss) = (cut(self.r, self.r_line), cut(self.s, self.s_line));
        if self.is_held() {
            return Vec::new();
        }
        ss.iter()
            .flat_map(|&s| rs.iter().map(move |&r| Self::leaf(r, s)))
            .collect()
    }

    /// Length of its lines in frame fractions (0 when held).
    pub fn line_length(&self) -> f64 {
        let r = self.r_line.map_or(0.0, |_| self.s[1] - self.s[0]);
        let s = self.s_line.map_or(0.0, |_| self.r[1] - self.r[0]);
        r + s
    }
}

/// A line of the network with its extent: constant `value` of r (`axis` 0) or of s (`axis` 1),
/// running over `range` of the other coordinate.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct NetworkLine {
    /// 0: constant r, 1: constant s.
    pub axis: usize,
    /// The constant coordinate.
    pub value: f64,
    /// The extent along the other coordinate.
    pub range: [f64; 2],
}

impl Network {
    /// The whole lines of a family: values of r of the vertical lines, of s of the horizontal.
    pub fn family_lines(&self, family: Family) -> &[f64] {
        match family {
            Family::Vertical => &self.r_lines,
            Family::Horizontal => &self.s_lines,
        }
    }

    /// The whole lines of a family, to change.
    pub fn family_lines_mut(&mut self, family: Family) -> &mut Vec<f64> {
        match family {
            Family::Vertical => &mut self.r_lines,
            Family::Horizontal => &mut self.s_lines,
        }
    }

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
            cells: Vec::new(),
        })
    }

    /// The network laid over the part `r` × `s` of the frame: every line's place across the
    /// frame taken as its place across those ranges (the whole network when they are [0, 1]).
    pub fn fitted(&self, r: [f64; 2], s: [f64; 2]) -> Self {
        let at = |range: [f64; 2]| move |v: f64| range[0] + (range[1] - range[0]) * v;
        let (fr, fs) = (at(r), at(s));
        Self {
            r_lines: self.r_lines.iter().map(|&v| fr(v)).collect(),
            s_lines: self.s_lines.iter().map(|&v| fs(v)).collect(),
            cells: self
                .cells
                .iter()
                .map(|c| RefinedCell {
                    r: c.r.map(fr),
                    s: c.s.map(fs),
                    r_line: c.r_line.map(fr),
                    s_line: c.s_line.map(fs),
                })
                .collect(),
        }
    }

    /// The whole lines, then every refined cell's two lines, in that order.
    pub fn lines(&self) -> Vec<NetworkLine> {
        let whole = |axis: usize| {
            move |&value: &f64| NetworkLine {
                axis,
                value,
                range: [0.0, 1.0],
            }
        };
        let mut out: Vec<NetworkLine> = self
            .r_lines
            .iter()
            .map(whole(0))
            .chain(self.s_lines.iter().map(whole(1)))
            .collect();
        for c in &self.cells {
            if let Some(value) = c.r_line {
                out.push(NetworkLine {
                    axis: 0,
                    value,
                    range: c.s,
                });
            }
            if let Some(value) = c.s_line {
                out.push(NetworkLine {
                    axis: 1,
                    value,
                    range: c.r,
                });
            }
        }
        out
    }

    /// Total length of the lines in frame fractions (a whole line is 1).
    pub fn curve_length(&self) -> f64 {
        self.line_count() as f64 + self.cells.iter().map(RefinedCell::line_length).sum::<f64>()
    }

    /// The cells whose texels are held at their exact coordinates.
    pub fn held_cells(&self) -> impl Iterator<Item = &RefinedCell> {
        self.cells.iter().filter(|c| c.is_held())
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

    /// The `n_r x n_s` label of the network, with `+N cells` where cells are refined locally.
    pub fn label(&self) -> String {
        let whole = format!("{}x{}", self.r_lines.len(), self.s_lines.len());
        if self.cells.is_empty() {
            whole
        } else {
            format!("{whole}+{} cells", self.cells.len())
        }
    }

    /// Number of whole lines, both families.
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
    fn refined_cells_add_lines_that_end_on_their_sides() {
        let mut n = Network::uniform(3, 2).expect("network");
        assert_eq!(n.curve_length(), 5.0);
        let cell = RefinedCell {
            r_line: Some(0.25),
            s_line: Some(0.4),
            ..RefinedCell::leaf([0.0, 0.5], [0.0, 1.0])
        };
        let q = cell.children();
        assert_eq!(q.len(), 4);
        n.cells.push(cell);
        n.cells.push(q[3]);
        // A cell cut once, across its longer side.
        let tall = RefinedCell {
            s_line: Some(0.7),
            ..q[1]
        };
        n.cells.push(tall);
        assert_eq!(n.label(), "3x2+3 cells");
        let lines = n.lines();
        assert_eq!(lines.len(), 8);
        assert_eq!(
            lines[5],
            NetworkLine {
                axis: 0,
                value: 0.25,
                range: [0.0, 1.0]
            }
        );
        assert_eq!(
            lines[6],
            NetworkLine {
                axis: 1,
                value: 0.4,
                range: [0.0, 0.5]
            }
        );
        assert_eq!(
            lines[7],
            NetworkLine {
                axis: 1,
                value: 0.7,
                range: [0.25, 0.5]
            }
        );
        assert!((n.curve_length() - 6.75).abs() < 1e-12);
        assert_eq!(q[3].r, [0.25, 0.5]);
        assert_eq!(q[3].s, [0.4, 1.0]);
        assert_eq!(tall.children().len(), 2);
        assert_eq!(n.held_cells().count(), 1);
        assert!(q[0].contains(DVec2::new(0.1, 0.2)) && !q[0].contains(DVec2::new(0.3, 0.2)));
    }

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
