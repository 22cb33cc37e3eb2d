//! Plots drawn by plotters' bitmap backend into memory and written as PNG by the crate's own
//! `image`. plotters' file output (its `bitmap_encoder` feature) would build a second, older
//! `image` (0.24, with its own png, jpeg and bmp codecs) into every native build only for this.

use std::path::Path;

use plotters::coord::Shift;
use plotters::prelude::{BitMapBackend, DrawingArea, IntoDrawingArea};

type DynError = Box<dyn std::error::Error>;

/// Draws a `w` x `h` plot with `draw` (which presents it) and writes it to `path` as PNG.
pub fn draw<T>(
    path: &Path,
    (w, h): (u32, u32),
    draw: impl FnOnce(DrawingArea<BitMapBackend<'_>, Shift>) -> Result<T, DynError>,
) -> Result<T, DynError> {
    let mut rgb = vec![0u8; w as usize * h as usize * 3];
    let out = draw(BitMapBackend::with_buffer(&mut rgb, (w, h)).into_drawing_area())?;
    let img = image::RgbImage::from_raw(w, h, rgb).ok_or("a plot's buffer has the wrong size")?;
    img.save(path)
        .map_err(|e| format!("could not write {}: {e}", path.display()))?;
    Ok(out)
}
