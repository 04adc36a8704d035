//! Text decals (SPEC "Text decals"): a line of text laid out (shaped, kerned) by usvg in a font
//! of the system or one next to the project, and drawn like an SVG; the decal is the text's box.

use std::collections::HashMap;
use std::path::{Path, PathBuf};
use std::sync::{Arc, Mutex, OnceLock};

use resvg::usvg::fontdb;
use serde::{Deserialize, Serialize};

use super::vector_image::{VectorImage, parse_tree};
use crate::engine::error::{Error, Result};

/// The longest text a decal takes, characters.
pub const MAX_TEXT_CHARS: usize = 1000;
/// The size the text is laid out at, user units (the drawing scales it to the texels).
const LAYOUT_SIZE: f32 = 100.0;

/// How a line of text sits in its box.
#[derive(
    Clone, Copy, Debug, Default, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize,
)]
#[serde(rename_all = "lowercase")]
pub enum TextAlign {
    /// From the left edge.
    Left,
    /// About the middle.
    #[default]
    Center,
    /// To the right edge.
    Right,
}

fn default_font() -> String {
    "DejaVu Sans".into()
}

fn default_weight() -> u16 {
    400
}

fn default_colour() -> [u8; 4] {
    [0, 0, 0, 255]
}

/// A text decal as the project gives it.
#[derive(Clone, Debug, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
pub struct TextDecal {
    /// The line of text.
    pub string: String,
    /// The font family (the system's, or a font file next to the project).
    #[serde(default = "default_font")]
    pub font: String,
    /// CSS weight, 100 (thin) to 900 (black); 400 regular, 700 bold.
    #[serde(default = "default_weight")]
    pub weight: u16,
    /// sRGB colour and alpha.
    #[serde(default = "default_colour")]
    pub colour: [u8; 4],
    /// Alignment in its box.
    #[serde(default)]
    pub align: TextAlign,
}

impl TextDecal {
    /// `string` in the defaults: DejaVu Sans, regular, black, centred.
    pub fn new(string: impl Into<String>) -> Self {
        Self {
            string: string.into(),
            font: default_font(),
            weight: default_weight(),
            colour: default_colour(),
            align: TextAlign::default(),
        }
    }
}

fn invalid(field: &str, reason: String) -> Error {
    Error::InvalidParameter {
        field: format!("text.{field}"),
        reason,
    }
}

/// The system's fonts and those in `dir` (`.ttf`, `.otf`, `.ttc` files next to the project),
/// loaded once per folder.
pub fn font_database(dir: Option<&Path>) -> Arc<fontdb::Database> {
    static SYSTEM: OnceLock<Arc<fontdb::Database>> = OnceLock::new();
    static WITH_DIR: OnceLock<Mutex<HashMap<PathBuf, Arc<fontdb::Database>>>> = OnceLock::new();
    let system = SYSTEM.get_or_init(|| {
        let mut db = fontdb::Database::new();
        db.load_system_fonts();
        db.set_sans_serif_family("DejaVu Sans");
        Arc::new(db)
    });
    let Some(dir) = dir else {
        return Arc::clone(system);
    };
    let fonts = |p: &Path| {
        p.extension()
            .and_then(|e| e.to_str())
            .is_some_and(|e| ["ttf", "otf", "ttc"].contains(&e.to_ascii_lowercase().as_str()))
    };
    let files: Vec<PathBuf> = std::fs::read_dir(dir)
        .into_iter()
        .flatten()
        .flatten()
        .map(|e| e.path())
        .filter(|p| fonts(p) && p.is_file())
        .collect();
    if files.is_empty() {
        return Arc::clone(system);
    }
    let cache = WITH_DIR.get_or_init(|| Mutex::new(HashMap::new()));
    let mut cache = cache
        .lock()
        .unwrap_or_else(std::sync::PoisonError::into_inner);
    Arc::clone(cache.entry(dir.to_owned()).or_insert_with(|| {
        let mut db = (**system).clone();
        for f in &files {
            // A file that is not a font is passed over: the family check below names what
            // is missing.
            let _ = db.load_font_file(f);
        }
        Arc::new(db)
    }))
}

/// The text laid out as a vector image whose decal is its layout box (from the first advance to
/// the last, ascender to descender: a line of text has one height whatever its letters).
///
/// # Errors
/// [`Error::InvalidParameter`] naming `text.string`, `text.font`, `text.weight` or
/// `text.colour`: empty or too long text, a font that is not there, a weight out of range, a
/// text that draws nothing.
pub fn layout(text: &TextDecal, fonts: Arc<fontdb::Database>) -> Result<VectorImage> {
    let chars = text.string.chars().count();
    if text.string.trim().is_empty() || chars > MAX_TEXT_CHARS {
        return Err(invalid(
            "string",
            format!("must hold 1 to {MAX_TEXT_CHARS} characters, not only spaces"),
        ));
    }
    if !(100..=900).contains(&text.weight) {
        return Err(invalid(
            "weight",
            format!("{} must be between 100 and 900", text.weight),
        ));
    }
    let query = fontdb::Query {
        families: &[fontdb::Family::Name(&text.font)],
        weight: fontdb::Weight(text.weight),
        ..fontdb::Query::default()
    };
    let found = fonts.query(&query).is_some_and(|id| {
        fonts.face(id).is_some_and(|f| {
            f.families
                .iter()
                .any(|(n, _)| n.eq_ignore_ascii_case(&text.font))
        })
    });
    if !found {
        return Err(invalid(
            "font",
            format!(
                "no font '{}' on this machine or next to the project",
                text.font
            ),
        ));
    }
    let svg = markup(text);
    let tree = parse_tree(svg.as_bytes(), None, fonts)
        .map_err(|e| invalid("string", format!("cannot be laid out: {e}")))?;
    let Some(b) = tree
        .root()
        .abs_bounding_box()
        .filter(|b| b.width() > 0.0 && b.height() > 0.0)
    else {
        return Err(invalid(
            "string",
            format!("'{}' draws nothing in '{}'", text.string, text.font),
        ));
    };
    Ok(VectorImage::with_view(
        tree,
        [b.x(), b.y(), b.width(), b.height()],
    ))
}

/// The SVG of one line of text, laid out with room around it on every side.
fn markup(text: &TextDecal) -> String {
    let chars = text.string.chars().count() as f32;
    let width = LAYOUT_SIZE * (chars + 4.0) * 1.5;
    let (x, anchor) = match text.align {
        TextAlign::Left => (LAYOUT_SIZE, "start"),
        TextAlign::Center => (width / 2.0, "middle"),
        TextAlign::Right => (width - LAYOUT_SIZE, "end"),
    };
    let [r, g, b, a] = text.colour;
    format!(
        r#"<svg xmlns="http://www.w3.org/2000/svg" width="{width}" height="{h}"><text x="{x}" y="{y}" font-family="{font}" font-weight="{weight}" font-size="{LAYOUT_SIZE}" text-anchor="{anchor}" fill="rgb({r},{g},{b})" fill-opacity="{alpha}" xml:space="preserve">{string}</text></svg>"#,
        h = LAYOUT_SIZE * 3.0,
        y = LAYOUT_SIZE * 2.0,
        font = escaped(&text.font),
        weight = text.weight,
        alpha = f32::from(a) / 255.0,
        string = escaped(&text.string),
    )
}

/// `s` as XML character data or an attribute value.
fn escaped(s: &str) -> String {
    s.chars()
        .filter(|c| !c.is_control())
        .map(|c| match c {
            '&' => "&amp;".into(),
            '<' => "&lt;".into(),
            '>' => "&gt;".into(),
            '"' => "&quot;".into(),
            '\'' => "&apos;".into(),
            c => c.to_string(),
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::engine::composite::decal_image::ImageKind;

    fn acme() -> TextDecal {
        TextDecal {
            string: "ACME".into(),
            font: "DejaVu Sans".into(),
            weight: 700,
            colour: [200, 30, 30, 255],
            align: TextAlign::Center,
        }
    }

    #[test]
    fn text_is_laid_out_in_its_box_and_drawn_in_its_colour() {
        let v = layout(&acme(), font_database(None)).expect("DejaVu Sans is installed");
        // Four capitals of DejaVu Sans Bold: about three times as wide as tall.
        assert!((2.5..4.5).contains(&v.aspect()), "{}", v.aspect());
        let img = v.draw(400, ImageKind::Colour);
        let px = &img.levels[0].pixels;
        let opaque = px.iter().filter(|p| p[3] > 0.99).count();
        // The box is the text's layout box (advances, ascender to descender): the ink spans
        // nearly all of its width and most of its height.
        let w = img.width() as usize;
        let h = img.height() as usize;
        let inked = |x: usize, y: usize| px[y * w + x][3] > 0.3;
        let columns: Vec<usize> = (0..w).filter(|&x| (0..h).any(|y| inked(x, y))).collect();
        let rows: Vec<usize> = (0..h).filter(|&y| (0..w).any(|x| inked(x, y))).collect();
        let span = |v: &[usize]| v.last().map_or(0, |l| l + 1 - v[0]);
        println!(
            "ink {} of {w} wide, {} of {h} high",
            span(&columns),
            span(&rows)
        );
        assert!(span(&columns) as f64 > 0.9 * w as f64);
        assert!(span(&rows) as f64 > 0.5 * h as f64);
        let share = opaque as f64 / px.len() as f64;
        assert!((0.15..0.8).contains(&share), "{share}");
        let red = px.iter().find(|p| p[3] > 0.99).expect("an opaque pixel");
        let expect = crate::engine::color::srgb_to_linear(200.0 / 255.0);
        assert!((red[0] - expect).abs() < 0.01, "{red:?}");
    }

    #[test]
    fn a_missing_font_or_empty_text_is_named() {
        let fonts = font_database(None);
        let e = layout(
            &TextDecal {
                font: "No Such Font 123".into(),
                ..acme()
            },
            Arc::clone(&fonts),
        )
        .expect_err("no such font")
        .to_string();
        assert!(
            e.contains("text.font") && e.contains("No Such Font 123"),
            "{e}"
        );
        let e = layout(
            &TextDecal {
                string: "  ".into(),
                ..acme()
            },
            fonts,
        )
        .expect_err("empty")
        .to_string();
        assert!(e.contains("text.string"), "{e}");
    }

    #[test]
    fn markup_escapes_what_xml_would_read() {
        let m = markup(&TextDecal {
            string: "<a&b>\"".into(),
            ..acme()
        });
        assert!(m.contains("&lt;a&amp;b&gt;&quot;"), "{m}");
    }
}
