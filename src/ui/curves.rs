//! The teaching window's error curves, plotted with axes (egui_plot): the z error along the
//! view depth for the plan's far/near ratio (Eq. 2-3), the error distribution g(z) for a range
//! of the warp parameter xi (the paper's Fig. 4), and the maximum error against the number of
//! face subdivisions k with its logarithmic limit (Eq. 7, Fig. 7). All at unit resolution
//! (`r_p / r_s = 2 tan theta = 1`).

use egui_plot::{HLine, Legend, Line, Plot, PlotPoints, Points, VLine};

use super::teach_data::{TeachingData, caption_height};
use crate::math::error::analysis;

/// Which plot the page shows.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum CurvePlot {
    /// The z error along the depth, per method.
    #[default]
    Depth,
    /// g(z) for a range of xi (Fig. 4).
    ByXi,
    /// The maximum error against k (Fig. 7).
    ByK,
    /// Each subdivision's measured maximum m against its predicted one.
    Measured,
}

/// The values of xi of the g(z) plot.
pub const XIS: [f64; 5] = [-1.0, -0.5, 0.0, 0.5, 1.0];

/// g(z) over `z in [1, alpha]`, log-spaced, for each of [`XIS`]: `(xi, points (z, g))`.
pub fn g_by_xi(alpha: f64) -> Vec<(f64, Vec<[f64; 2]>)> {
    let alpha = alpha.max(1.0 + 1e-9);
    XIS.iter()
        .map(|&xi| {
            let n = analysis::n_of_xi(xi, alpha);
            let pts = (0..=120)
                .map(|i| {
                    let z = alpha.powf(f64::from(i) / 120.0);
                    let g = if n.is_finite() {
                        analysis::g(n, alpha, z)
                    } else {
                        // n infinite: the uniform map, g = 1 / z.
                        1.0 / z
                    };
                    [z, g]
                })
                .collect();
            (xi, pts)
        })
        .collect()
}

/// Eq. 7's maximum z error for `k = 1..=k_max` at `xi`, and its limit `ln(alpha)` (Eq. 7 as
/// `k -> infinity`).
pub fn max_error_by_k(alpha: f64, xi: f64, k_max: u32) -> (Vec<[f64; 2]>, f64) {
    let alpha = alpha.max(1.0 + 1e-9);
    let pts = (1..=k_max)
        .map(|k| [f64::from(k), analysis::m_max_z_k(xi, alpha, k, 1.0, 1.0)])
        .collect();
    (pts, analysis::m_max_z_log_limit(alpha, 1.0, 1.0))
}

const COLORS: [egui::Color32; 5] = [
    egui::Color32::from_rgb(230, 80, 60),
    egui::Color32::from_rgb(240, 190, 50),
    egui::Color32::from_rgb(90, 200, 110),
    egui::Color32::from_rgb(80, 160, 240),
    egui::Color32::from_rgb(190, 120, 230),
];

/// The page: a choice of plot, the plot at `size` less the caption, and the caption.
pub fn curves_page(ui: &mut egui::Ui, size: egui::Vec2, data: &TeachingData) {
    let id = egui::Id::unique("teach_curve_plot");
    let mut which = ui.data(|d| d.get_temp::<CurvePlot>(id)).unwrap_or_default();
    ui.horizontal_wrapped(|ui| {
        ui.selectable_value(&mut which, CurvePlot::Depth, "error by depth");
        ui.selectable_value(&mut which, CurvePlot::ByXi, "g by xi (Fig. 4)");
        ui.selectable_value(&mut which, CurvePlot::ByK, "max by k (Fig. 7)");
        ui.selectable_value(&mut which, CurvePlot::Measured, "measured m");
    });
    ui.data_mut(|d| d.insert_temp(id, which));
    let caption = match which {
        CurvePlot::Depth => format!(
            "The z error at unit resolution along the view depth z / near in [1, {:.0}] (Eq. 2-3; both axes log10). A uniform map's grows toward the eye; one warp at n_opt (LiSPSM) evens it out; k face subdivisions, each given texels by its maximum (Eq. 6), lower the maximum (Eq. 7) toward the limit ln(alpha).",
            data.alpha
        ),
        CurvePlot::ByXi => "The error distribution g(z) of Eq. 3 over the frustum for five values of xi (Eq. 4 gives n): xi = 0 spreads the error evenly (n_opt), xi = -1 is the strongest warp (the error peaks at the far end), xi = 1 the weakest (at the near end).".to_string(),
        CurvePlot::ByK => format!(
            "The maximum z error of Eq. 7 against the number of face subdivisions k, at xi = 0 and far/near {:.0}: each split lowers it, less and less, toward ln(alpha) (grey). The dashed line is the plan's k.",
            data.alpha
        ),
        CurvePlot::Measured => measured_caption(data),
    };
    let room = caption_height(ui, &caption) + 4.0;
    let plot = Plot::new(("teach_curves", which as u8))
        .width(size.x)
        .height((size.y - room - 26.0).max(80.0))
        .legend(Legend::default())
        .allow_drag(false)
        .allow_zoom(false)
        .allow_scroll(false);
    let log_axis = |m: egui_plot::GridMark, _: &std::ops::RangeInclusive<f64>| {
        let v = 10f64.powf(m.value);
        match v {
            v if v >= 9.95 => format!("{v:.0}"),
            v if v >= 0.995 => format!("{v:.1}"),
            v => format!("{v:.3}"),
        }
    };
    match which {
        CurvePlot::Depth => {
            plot.x_axis_label("z / near")
                .y_axis_label("z error")
                .x_axis_formatter(log_axis)
                .y_axis_formatter(log_axis)
                .show(ui, |p| {
                    for (c, color) in data.curves.iter().zip(COLORS) {
                        let pts: Vec<[f64; 2]> = c
                            .points
                            .iter()
                            .filter(|q| q.1 > 0.0 && q.1.is_finite())
                            .map(|q| [q.0.log10(), q.1.log10()])
                            .collect();
                        let peak = c.points.iter().map(|q| q.1).fold(0.0, f64::max);
                        let name = format!("{} (max {peak:.2})", c.label);
                        p.line(Line::new(name, PlotPoints::from(pts)).color(color));
                    }
                });
        }
        CurvePlot::ByXi => {
            plot.x_axis_label("z / near")
                .y_axis_label("g(z)")
                .x_axis_formatter(log_axis)
                .show(ui, |p| {
                    for ((xi, pts), color) in g_by_xi(data.alpha).into_iter().zip(COLORS) {
                        let pts: Vec<[f64; 2]> =
                            pts.into_iter().map(|[z, g]| [z.log10(), g]).collect();
                        p.line(Line::new(format!("xi = {xi}"), PlotPoints::from(pts)).color(color));
                    }
                });
        }
        CurvePlot::ByK => {
            let (pts, limit) = max_error_by_k(data.alpha, 0.0, 16);
            plot.x_axis_label("face subdivisions k")
                .y_axis_label("max z error")
                .include_y(0.0)
                .show(ui, |p| {
                    p.line(Line::new("Eq. 7, xi = 0", PlotPoints::from(pts)).color(COLORS[2]));
                    p.hline(HLine::new("ln(alpha)", limit).color(egui::Color32::from_gray(150)));
                    p.vline(
                        VLine::new(format!("k = {}", data.k), f64::from(data.k))
                            .color(egui::Color32::from_gray(110))
                            .style(egui_plot::LineStyle::dashed_loose()),
                    );
                });
        }
        CurvePlot::Measured => {
            let (predicted, measured) = measured_points(data);
            plot.x_axis_label("subdivision")
                .y_axis_label("max m")
                .include_y(0.0)
                .show(ui, |p| {
                    p.points(
                        Points::new("predicted", PlotPoints::from(predicted))
                            .radius(5.0)
                            .shape(egui_plot::MarkerShape::Diamond)
                            .color(COLORS[3]),
                    );
                    p.points(
                        Points::new("measured", PlotPoints::from(measured))
                            .radius(4.0)
                            .filled(true)
                            .color(COLORS[0]),
                    );
                    p.hline(HLine::new("m = 1", 1.0).color(egui::Color32::from_gray(150)));
                });
        }
    }
    ui.label(caption);
}

/// Per subdivision (x its index): the predicted maximum m, and the measured one where there
/// is one.
pub fn measured_points(data: &TeachingData) -> (Vec<[f64; 2]>, Vec<[f64; 2]>) {
    let at = |i: usize, m: f64| [i as f64, m];
    let predicted = data
        .regions
        .iter()
        .enumerate()
        .map(|(i, r)| at(i, r.predicted_m))
        .collect();
    let measured = data
        .regions
        .iter()
        .enumerate()
        .filter_map(|(i, r)| r.measured_m.map(|m| at(i, m)))
        .collect();
    (predicted, measured)
}

fn measured_caption(data: &TeachingData) -> String {
    let measured = data
        .regions
        .iter()
        .filter(|r| r.measured_m.is_some())
        .count();
    let how = if measured == 0 {
        "Nothing is measured yet: turn on \"measure m on the GPU\" in the panel (not on WebGL2)."
            .to_string()
    } else {
        format!(
            "{measured} of {} subdivisions shade visible pixels.",
            data.regions.len()
        )
    };
    let storage = data.storage.map_or(String::new(), |s| {
        format!(
            " Storage factor S = {s:.2}: the frame's max m squared times the atlas texels over the pixels that looked the map up, the texels per pixel this plan would need for m <= 1 everywhere (the limit is about 1)."
        )
    });
    format!(
        "Each subdivision's maximum error m (texel size over pixel size, its largest extent) as the plan predicts it from its warp (sampled over its region; Eq. 5-9 give the paper's per-axis parts), and as the GPU measures it over the pixels it shades. The measured one is at most the predicted where the visible surfaces reach the worst depth of the region, and lower where they do not. {how}{storage}"
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_plots_follow_the_paper() {
        let alpha = 500.0;
        // Eq. 7 falls with k, less and less, and stays above its limit ln(alpha).
        let (pts, limit) = max_error_by_k(alpha, 0.0, 16);
        assert_eq!(pts.len(), 16);
        assert!((limit - alpha.ln()).abs() < 1e-12);
        for w in pts.windows(3) {
            let (a, b, c) = (w[0][1], w[1][1], w[2][1]);
            assert!(a > b && b > c && a - b > b - c, "{w:?}");
        }
        assert!(pts.iter().all(|q| q[1] > limit));
        assert!(pts[15][1] < 1.2 * limit, "{:?}", pts[15]);
        // k = 1 is Eq. 5.
        assert!((pts[0][1] - analysis::m_max_z(0.0, alpha, 1.0, 1.0)).abs() < 1e-9);
        // g's maximum over the frustum is Eq. 5's g_max for each xi.
        for (xi, pts) in g_by_xi(alpha) {
            let peak = pts.iter().map(|q| q[1]).fold(0.0, f64::max);
            let want = analysis::g_max_of_xi(xi, alpha);
            assert!(
                (peak - want).abs() < 1e-3 * want,
                "xi {xi}: {peak} against {want}"
            );
        }
    }
}
