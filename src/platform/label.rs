//! Labels burnt into headless atlas-view images (the browser draws them with egui instead):
//! a 3x5 pixel font (digits, capitals, a few signs; lower case is drawn as capitals).

use image::{Rgba, RgbaImage};

use crate::math::ShadowPlan;

/// 3x5 glyphs, one row per u8 (3 low bits, MSB left).
fn glyph(c: char) -> Option<[u8; 5]> {
    Some(match c.to_ascii_uppercase() {
        '0' => [7, 5, 5, 5, 7],
        '1' => [2, 6, 2, 2, 7],
        '2' => [7, 1, 7, 4, 7],
        '3' => [7, 1, 3, 1, 7],
        '4' => [5, 5, 7, 1, 1],
        '5' => [7, 4, 7, 1, 7],
        '6' => [7, 4, 7, 5, 7],
        '7' => [7, 1, 1, 2, 2],
        '8' => [7, 5, 7, 5, 7],
        '9' => [7, 5, 7, 1, 7],
        'A' => [2, 5, 7, 5, 5],
        'B' => [6, 5, 6, 5, 6],
        'C' => [7, 4, 4, 4, 7],
        'D' => [6, 5, 5, 5, 6],
        'E' => [7, 4, 6, 4, 7],
        'F' => [7, 4, 6, 4, 4],
        'G' => [7, 4, 5, 5, 7],
        'H' => [5, 5, 7, 5, 5],
        'I' => [7, 2, 2, 2, 7],
        'J' => [1, 1, 1, 5, 7],
        'K' => [5, 5, 6, 5, 5],
        'L' => [4, 4, 4, 4, 7],
        'M' => [5, 7, 7, 5, 5],
        'N' => [6, 5, 5, 5, 5],
        'O' => [2, 5, 5, 5, 2],
        'P' => [6, 5, 6, 4, 4],
        'Q' => [2, 5, 5, 6, 3],
        'R' => [6, 5, 6, 5, 5],
        'S' => [3, 4, 2, 1, 6],
        'T' => [7, 2, 2, 2, 2],
        'U' => [5, 5, 5, 5, 7],
        'V' => [5, 5, 5, 5, 2],
        'W' => [5, 5, 5, 7, 5],
        'X' => [5, 5, 2, 5, 5],
        'Y' => [5, 5, 2, 2, 2],
        'Z' => [7, 1, 2, 4, 7],
        '.' => [0, 0, 0, 0, 2],
        ':' => [0, 2, 0, 2, 0],
        '-' => [0, 0, 7, 0, 0],
        '=' => [0, 7, 0, 7, 0],
        '/' => [1, 1, 2, 4, 4],
        '%' => [5, 1, 2, 4, 5],
        _ => return None,
    })
}

/// Draws `text` with its top-left corner at `(x, y)`, each font pixel `scale` image pixels,
/// white on a black outline.
pub fn draw_text(img: &mut RgbaImage, x: i64, y: i64, scale: i64, text: &str) {
    let (w, h) = (i64::from(img.width()), i64::from(img.height()));
    let mut put = |px: i64, py: i64, c: Rgba<u8>| {
        if (0..w).contains(&px) && (0..h).contains(&py) {
            img.put_pixel(px as u32, py as u32, c);
        }
    };
    for pass in 0..2 {
        for (i, ch) in text.chars().enumerate() {
            let Some(g) = glyph(ch) else { continue };
            let gx = x + i as i64 * 4 * scale;
            for (row, bits) in g.iter().enumerate() {
                for col in 0..3 {
                    if bits & (4 >> col) == 0 {
                        continue;
                    }
                    let (ox, oy) = (gx + col * scale, y + row as i64 * scale);
                    for dy in 0..scale {
                        for dx in 0..scale {
                            if pass == 0 {
                                for (ex, ey) in [(-1, 0), (1, 0), (0, -1), (0, 1)] {
                                    put(ox + dx + ex, oy + dy + ey, Rgba([0, 0, 0, 255]));
                                }
                            } else {
                                put(ox + dx, oy + dy, Rgba([255, 255, 255, 255]));
                            }
                        }
                    }
                }
            }
        }
    }
}

/// Labels each rectangle of an atlas-view image (letterboxed square, as `wgsl/atlas.wgsl`
/// draws it) with its region.
pub fn label_atlas(img: &mut RgbaImage, plan: &ShadowPlan) {
    let (w, h) = (f64::from(img.width()), f64::from(img.height()));
    let side = w.min(h);
    let (ox, oy) = (0.5 * (w - side), 0.5 * (h - side));
    let k = side / f64::from(plan.atlas_size);
    let largest = if side >= 300.0 { 2 } else { 1 };
    for s in &plan.subdivisions {
        let text = s.region.short_label();
        let (rw, rh) = (f64::from(s.rect.w) * k, f64::from(s.rect.h) * k);
        // The largest scale at which the label fits inside its rectangle (rectangles are
        // disjoint, so labels never overlap); none: the label is left out, the outline in the
        // subdivision's colour still marks it (and the atlas window lists every rectangle).
        let Some(scale) = (1..=largest)
            .rev()
            .find(|&sc| text_size(&text, sc).0 + 6.0 <= rw && text_size(&text, sc).1 + 6.0 <= rh)
        else {
            continue;
        };
        let x = ox + f64::from(s.rect.x) * k + 3.0;
        let y = oy + f64::from(s.rect.y) * k + 3.0;
        draw_text(img, x as i64, y as i64, scale, &text);
    }
}

/// Width and height in image pixels of `text` drawn at `scale` (outline included).
pub fn text_size(text: &str, scale: i64) -> (f64, f64) {
    let chars = text.chars().count() as i64;
    ((4 * chars * scale + 1) as f64, (5 * scale + 2) as f64)
}

/// Burns the error view's legend into the bottom-right corner: the heat scale from m <= 1 to
/// m >= 10 (the same colours as `heat()` in `wgsl/main.wgsl`), labelled 1 and 10.
pub fn error_legend(img: &mut RgbaImage) {
    let (w, h) = (i64::from(img.width()), i64::from(img.height()));
    let bar_w = (w / 3).clamp(40, 200);
    let (x0, y0) = (w - bar_w - 8, h - 22);
    for x in 0..bar_w {
        let t = x as f32 / (bar_w - 1).max(1) as f32;
        let c = crate::ui::heat_color(t);
        for y in 0..8 {
            let (px, py) = (x0 + x, y0 + y);
            if (0..w).contains(&px) && (0..h).contains(&py) {
                img.put_pixel(px as u32, py as u32, Rgba([c.r(), c.g(), c.b(), 255]));
            }
        }
    }
    draw_text(img, x0, y0 + 10, 1, "1");
    draw_text(img, x0 + bar_w - 8, y0 + 10, 1, "10");
}

/// The compare view's picture: the left half of `a` (the settings' method) beside the right
/// half of `b` (the compared one), both of one frame's size, a white line between them, each
/// half labelled with its figures' lines ([`crate::ui::compare::SideFigures::lines`]; with
/// `times`, the frame time too).
pub fn compare_halves(
    a: &RgbaImage,
    b: &RgbaImage,
    figures: (
        &crate::ui::compare::SideFigures,
        &crate::ui::compare::SideFigures,
    ),
    times: bool,
) -> RgbaImage {
    let (w, h) = a.dimensions();
    let mid = w / 2;
    let mut out = RgbaImage::from_fn(w, h, |x, y| {
        let from = if x < mid { a } else { b };
        from.get_pixel_checked(x, y)
            .copied()
            .unwrap_or(Rgba([0, 0, 0, 255]))
    });
    for y in 0..h {
        for x in mid.saturating_sub(1)..(mid + 1).min(w) {
            out.put_pixel(x, y, Rgba([255, 255, 255, 255]));
        }
    }
    let scale = if w >= 480 { 2 } else { 1 };
    for (side, x0) in [(figures.0, 4), (figures.1, i64::from(mid) + 4)] {
        for (row, line) in side.lines(times).iter().enumerate() {
            let y = 4 + row as i64 * (6 * scale + 2);
            draw_text(&mut out, x0, y, scale, line);
        }
    }
    out
}
