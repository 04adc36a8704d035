//! The example SVG logo (`assets/logo.svg`): a ring, a star, fine rules and the word ISODECAL —
//! curves, hairlines and text that a raster decal would blur when magnified, drawn sharp at any
//! texture size by an SVG decal.

use std::f64::consts::PI;
use std::fmt::Write;

/// The logo's SVG text (a 400 × 400 user-unit square, transparent outside the badge).
pub fn logo_svg() -> String {
    let mut star = String::new();
    for k in 0..10 {
        let r = if k % 2 == 0 { 92.0 } else { 38.0 };
        let a = -PI / 2.0 + PI * f64::from(k) / 5.0;
        let (x, y) = (200.0 + r * a.cos(), 170.0 + r * a.sin());
        let _ = write!(star, "{}{x:.2},{y:.2} ", if k == 0 { "M" } else { "L" });
    }
    star.push('Z');
    let mut rules = String::new();
    for k in 0..9 {
        let y = 258.5 + 3.0 * f64::from(k);
        let _ = write!(
            rules,
            r##"<line x1="90" y1="{y}" x2="310" y2="{y}" stroke="#1d2b53" stroke-width="0.6"/>"##
        );
    }
    format!(
        r##"<svg xmlns="http://www.w3.org/2000/svg" width="400" height="400" viewBox="0 0 400 400">
<circle cx="200" cy="200" r="190" fill="#f4efe2" stroke="#1d2b53" stroke-width="12"/>
<circle cx="200" cy="200" r="168" fill="none" stroke="#c8372d" stroke-width="2.5"/>
<path d="{star}" fill="#c8372d" stroke="#1d2b53" stroke-width="3" stroke-linejoin="round"/>
{rules}
<text x="200" y="326" font-family="DejaVu Sans" font-weight="700" font-size="38" text-anchor="middle" fill="#1d2b53">ISODECAL</text>
</svg>
"##
    )
}
