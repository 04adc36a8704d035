//! The pictures the project draws itself: the default decal (straight lines and right angles,
//! so any distortion shows at a glance) and the base textures of the generated models.

use image::{Rgba, RgbaImage};

/// The default decal: an 8 × 8 grid of squares with dark lines, a red border, a filled blue
/// disc in the middle and an orange square in the top-left cell to show orientation.
pub fn decal_grid(size: u32) -> RgbaImage {
    let cell = size / 8;
    let line = (size / 128).max(2);
    let border = (size / 64).max(3);
    RgbaImage::from_fn(size, size, |x, y| {
        let (cx, cy) = (x / cell, y / cell);
        let (fx, fy) = (x % cell, y % cell);
        let on_line = fx < line / 2
            || fx >= cell - line.div_ceil(2)
            || fy < line / 2
            || fy >= cell - line.div_ceil(2);
        let d = |a: u32| (f64::from(a) + 0.5 - f64::from(size) / 2.0) / f64::from(size);
        let disc = d(x).hypot(d(y)) < 0.16;
        if x < border || y < border || x >= size - border || y >= size - border {
            Rgba([200, 30, 30, 255])
        } else if on_line {
            Rgba([25, 25, 35, 255])
        } else if cx == 0 && cy == 0 {
            Rgba([245, 150, 20, 255])
        } else if disc {
            Rgba([40, 90, 200, 255])
        } else if (cx + cy) % 2 == 0 {
            Rgba([250, 250, 245, 255])
        } else {
            Rgba([215, 225, 235, 255])
        }
    })
}

/// A pale base texture with a faint parameter grid (16 × 16), so the UV layout is readable.
pub fn parameter_grid(size: u32, tint: [u8; 3]) -> RgbaImage {
    let step = (size / 16).max(1);
    RgbaImage::from_fn(size, size, |x, y| {
        let line = x % step == 0 || y % step == 0;
        let k = if line { 0.82 } else { 1.0 };
        let c = tint.map(|v| (f64::from(v) * k) as u8);
        Rgba([c[0], c[1], c[2], 255])
    })
}

/// PNG bytes of an image.
///
/// # Errors
/// The encoder's message.
pub fn png_bytes(img: &RgbaImage) -> Result<Vec<u8>, String> {
    let mut out = std::io::Cursor::new(Vec::new());
    img.write_to(&mut out, image::ImageFormat::Png)
        .map_err(|e| e.to_string())?;
    Ok(out.into_inner())
}
