//! Labels burnt into headless atlas-view images (the browser draws them with egui instead):
//! a 3x5 pixel font, just the glyphs that region labels need.

use image::{Rgba, RgbaImage};

use crate::math::ShadowPlan;

/// 3x5 glyphs, one row per u8 (3 low bits, MSB left).
fn glyph(c: char) -> Option<[u8; 5]> {
    Some(match c {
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
        'B' => [6, 5, 6, 5, 6],
        'R' => [6, 5, 6, 5, 5],
        'T' => [7, 2, 2, 2, 2],
        'L' => [4, 4, 4, 4, 7],
        'C' => [7, 4, 4, 4, 7],
        'W' => [5, 5, 5, 7, 5],
        '.' => [0, 0, 0, 0, 2],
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
