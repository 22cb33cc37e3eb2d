//! The frame cost of a subdivision, measured: per cell of the sweep, the shadow pass's time
//! against the plans' subdivisions, fitted by least squares over the cell's plans of
//! rectangles, `shadow ms = F + d subdivisions`; `F` is the cost that does not grow with the
//! subdivisions (the atlas's texels cleared and filled), `d` a subdivision's (its casters
//! culled and drawn), and `c = d / F` is what [`crate::math::MethodSettings::draw_cost`] is.
//! The paged plans' `shadow ms` against their pages (and coarse pages) gives a page's cost the
//! same way, over the same `F`: [`crate::math::MethodSettings::page_cost`]; and their marking
//! pass's median time over `F`, what paging costs whatever the pages:
//! [`crate::math::MethodSettings::paging_cost`].

use super::record::Record;
use crate::math::plan::settings::{DRAW_COST, PAGE_COST, PAGING_COST};

/// The least-squares line `y = a + b x` through `points`: `(a, b)`; `None` with fewer than
/// three points or no spread in `x`.
pub fn line_fit(points: &[(f64, f64)]) -> Option<(f64, f64)> {
    if points.len() < 3 {
        return None;
    }
    let n = points.len() as f64;
    let mx = points.iter().map(|p| p.0).sum::<f64>() / n;
    let my = points.iter().map(|p| p.1).sum::<f64>() / n;
    let sxx: f64 = points.iter().map(|p| (p.0 - mx).powi(2)).sum();
    let sxy: f64 = points.iter().map(|p| (p.0 - mx) * (p.1 - my)).sum();
    (sxx > 0.0).then(|| {
        let b = sxy / sxx;
        (my - b * mx, b)
    })
}

/// The middle value of `v` (the upper of the two middle ones; NaN for none).
fn median(v: &mut [f64]) -> f64 {
    v.sort_by(f64::total_cmp);
    v.get(v.len() / 2).copied().unwrap_or(f64::NAN)
}

/// The section: a row per cell, the median of `c`, and the setting's default beside it.
pub(super) fn frame_cost(records: &[Record]) -> String {
    let mut md = String::from(
        "Per cell, the shadow pass's GPU time of every plan of rectangles against its \
         subdivisions, fitted by least squares: `shadow ms = F + d subdivisions` (`F` the part \
         that does not grow with them, the atlas's texels; `d` a subdivision's draw). `c = d / \
         F` is the draw cost the adaptive choice weighs a split against \
         (`MethodSettings::draw_cost`: a split adding `n` subdivisions is kept where it lowers \
         the predicted maximum from `was` to at most `was / sqrt(1 + n c)`, what the same drop \
         by resolution would cost in texels). Paged plans: their shadow time against their \
         pages (and coarse pages), a page's cost over the same `F` (`MethodSettings::page_cost`), \
         and their marking pass's median time over `F` (`MethodSettings::paging_cost`: paging's \
         cost whatever the pages, added to the pages' in deciding whether they pay). Lavapipe's \
         timings vary by tens of percent between runs, and so do these fits.\n\n\
         | cell | plans | F ms | d ms | c | paged plans | ms per page | over F | marks ms | over F |\n\
         |---|---|---|---|---|---|---|---|---|---|\n",
    );
    let mut keys: Vec<(&str, u64, u32)> = Vec::new();
    for r in records {
        let key = (r.scene, r.light_view_angle_deg.to_bits(), r.atlas);
        if !keys.contains(&key) {
            keys.push(key);
        }
    }
    let (mut cs, mut ps, mut ms) = (Vec::new(), Vec::new(), Vec::new());
    for (scene, angle, atlas) in keys {
        let cell: Vec<&Record> = records
            .iter()
            .filter(|r| {
                (r.scene, r.light_view_angle_deg.to_bits(), r.atlas) == (scene, angle, atlas)
            })
            .collect();
        let rects: Vec<(f64, f64)> = cell
            .iter()
            .filter(|r| r.pages.is_none())
            .filter_map(|r| Some((r.subdivisions as f64, r.shadow_ms?)))
            .collect();
        // A paged plan's rectangles drawn: its pages and coarse pages (each page one or more
        // draw calls, a run of casters each), as `pages_pay` counts them.
        let paged: Vec<(f64, f64)> = cell
            .iter()
            .filter_map(|r| {
                let p = r.pages.as_ref()?;
                Some(((p.pages + p.coarse_pages) as f64, r.shadow_ms?))
            })
            .collect();
        let Some((f, d)) = line_fit(&rects) else {
            continue;
        };
        let c = d / f;
        cs.push(c);
        let page = line_fit(&paged).map(|(_, b)| b);
        ps.extend(page.map(|b| b / f));
        let mut marks: Vec<f64> = cell.iter().filter_map(|r| r.marks_ms).collect();
        let marks = (!marks.is_empty()).then(|| median(&mut marks));
        ms.extend(marks.map(|m| m / f));
        md += &format!(
            "| {scene} {} deg, atlas {atlas} | {} | {f:.2} | {d:.4} | {c:.4} | {} | {} | {} | {} | {} |\n",
            f64::from_bits(angle),
            rects.len(),
            paged.len(),
            page.map_or("n/a".into(), |b| format!("{b:.4}")),
            page.map_or("n/a".into(), |b| format!("{:.5}", b / f)),
            marks.map_or("n/a".into(), |m| format!("{m:.2}")),
            marks.map_or("n/a".into(), |m| format!("{:.2}", m / f)),
        );
    }
    md += &format!(
        "\nMedian c over the cells: {:.4}; the setting's default (`DRAW_COST`, lavapipe's, \
         measured this way): {DRAW_COST}. Median page over F: {:.5}; the setting's default \
         (`PAGE_COST`): {PAGE_COST}. Median marking pass over F: {:.2}; the setting's default \
         (`PAGING_COST`): {PAGING_COST}.\n",
        median(&mut cs),
        median(&mut ps),
        median(&mut ms)
    );
    md
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The fit recovers a line it is given exactly, and refuses too few or degenerate points.
    #[test]
    fn the_least_squares_line_recovers_a_line() {
        let pts: Vec<(f64, f64)> = (0..9)
            .map(|i| (f64::from(i), 3.5 + 0.25 * f64::from(i)))
            .collect();
        let (a, b) = line_fit(&pts).expect("a line");
        assert!(
            (a - 3.5).abs() < 1e-12 && (b - 0.25).abs() < 1e-12,
            "{a} {b}"
        );
        assert!(line_fit(&pts[..2]).is_none());
        assert!(line_fit(&[(1.0, 2.0), (1.0, 3.0), (1.0, 4.0)]).is_none());
    }
}
