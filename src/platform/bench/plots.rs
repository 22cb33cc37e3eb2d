//! The bench plots (PNG, plotters with egui's bundled Ubuntu font).

use std::path::Path;

use plotters::prelude::*;
use serde::Serialize;

use super::record::{Kind, MotionRecord, Record};
use crate::math::Method;

const COLORS: [RGBColor; 8] = [
    RGBColor(220, 60, 50),
    RGBColor(50, 120, 220),
    RGBColor(60, 170, 70),
    RGBColor(230, 160, 30),
    RGBColor(150, 80, 200),
    RGBColor(40, 180, 180),
    RGBColor(230, 90, 170),
    RGBColor(110, 110, 110),
];

/// Each method's colour (SSM keeps the one it had before `zpw` was added).
fn color(method: Method) -> RGBColor {
    COLORS[match method {
        Method::Uniform => 0,
        Method::Lispsm => 1,
        Method::Tsm => 2,
        Method::Cascades => 3,
        Method::Ssm => 4,
        Method::Zpw => 5,
        Method::Vsm => 6,
    }]
}

/// A series' colour: the method's, half as bright for its pages (drawn as triangles).
fn kind_color(kind: Kind) -> RGBColor {
    let RGBColor(r, g, b) = color(kind.method);
    if kind.paged {
        RGBColor(r / 2, g / 2, b / 2)
    } else {
        RGBColor(r, g, b)
    }
}

fn bounds(v: impl Iterator<Item = f64>) -> (f64, f64) {
    let (lo, hi) = v
        .filter(|x| x.is_finite() && *x > 0.0)
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), x| {
            (a.min(x), b.max(x))
        });
    if lo.is_finite() {
        (lo * 0.8, hi * 1.25)
    } else {
        (0.1, 10.0)
    }
}

type DynError = Box<dyn std::error::Error>;

/// What one plot drew, written beside the plots as `plots.json` so a test can check a plot's
/// content against `bench.json` without reading pixels.
#[derive(Clone, Debug, Default, Serialize)]
pub struct PlotSummary {
    /// The PNG's file name.
    pub file: String,
    /// Panels drawn.
    pub panels: usize,
    /// Each series (a method, in legend order) and the points drawn for it, all panels
    /// together.
    pub series: Vec<(String, usize)>,
}

impl PlotSummary {
    fn new(file: &str) -> Self {
        Self {
            file: file.to_string(),
            panels: 1,
            ..Default::default()
        }
    }

    /// Counts `points` more points of the series `name`.
    fn add(&mut self, name: &str, points: usize) {
        match self.series.iter_mut().find(|(n, _)| n == name) {
            Some((_, p)) => *p += points,
            None => self.series.push((name.to_string(), points)),
        }
    }
}

/// Writes the five plots into `dir`, and what each drew as `plots.json`.
pub fn write_all(dir: &Path, records: &[Record]) -> Result<(), DynError> {
    let _ = plotters::style::register_font(
        "sans-serif",
        FontStyle::Normal,
        epaint_default_fonts::UBUNTU_LIGHT,
    );
    let summaries = [
        error_vs_time(dir, records)?,
        storage_vs_time(dir, records)?,
        max_m_vs_angle(dir, records)?,
        measured_vs_predicted(dir, records)?,
        misclassified_vs_max_m(dir, records)?,
    ];
    std::fs::write(
        dir.join("plots.json"),
        serde_json::to_string_pretty(&summaries)?,
    )?;
    Ok(())
}

/// Linear bounds with a margin (for axes whose range is too narrow for a log scale's ticks).
fn linear_bounds(v: impl Iterator<Item = f64>) -> (f64, f64) {
    let (lo, hi) = v
        .filter(|x| x.is_finite())
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), x| {
            (a.min(x), b.max(x))
        });
    if lo.is_finite() {
        let pad = 0.08 * (hi - lo).max(0.05 * hi.abs()).max(1e-3);
        ((lo - pad).max(0.0), hi + pad)
    } else {
        (0.0, 1.0)
    }
}

/// The points of `pts` (frame time, max m) that no other point beats in both: sorted by time,
/// each lower in m than every faster one.
pub fn pareto_front(pts: &[(f64, f64)]) -> Vec<(f64, f64)> {
    let mut v: Vec<(f64, f64)> = pts.to_vec();
    v.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.total_cmp(&b.1)));
    let mut front: Vec<(f64, f64)> = Vec::new();
    for p in v {
        if front.last().is_none_or(|last| p.1 < last.1) {
            front.push(p);
        }
    }
    front
}

/// The atlas the per-cell plots show: 1024 where the sweep has it, else its largest.
fn plot_atlas(records: &[Record]) -> u32 {
    if records.iter().any(|r| r.atlas == 1024) {
        1024
    } else {
        records.iter().map(|r| r.atlas).max().unwrap_or(0)
    }
}

/// What one plot against frame time shows: its file, title, y axis and the measure, with the
/// limit drawn as a line where there is one and the front over all methods where asked.
struct TimePlot {
    file: &'static str,
    title: &'static str,
    y_desc: &'static str,
    measure: fn(&Record) -> f64,
    /// A horizontal line at this value (the physical limit), in the y range.
    limit: Option<f64>,
    /// Also the Pareto front over every method's points (black).
    overall_front: bool,
}

/// Max m against frame time, one panel per scene and light-view angle, one point per method
/// setting, with each method's Pareto front (the settings no other setting of the same method
/// beats in both).
fn error_vs_time(dir: &Path, records: &[Record]) -> Result<PlotSummary, DynError> {
    measure_vs_time(
        dir,
        records,
        &TimePlot {
            file: "error_vs_time.png",
            title: "Max m against CPU frame time: a point per setting (triangles: pages inside a method of rectangles), lines: each series' Pareto front",
            y_desc: "max m",
            measure: |r| r.max_m,
            limit: None,
            overall_front: false,
        },
    )
}

/// The storage factor (texels per pixel for max m <= 1, log axis) against frame time, with its
/// limit (1) and the Pareto front over all methods (black) besides each method's.
fn storage_vs_time(dir: &Path, records: &[Record]) -> Result<PlotSummary, DynError> {
    measure_vs_time(
        dir,
        records,
        &TimePlot {
            file: "storage_vs_time.png",
            title: "Storage factor S = max m^2 texels / pixels against frame time (limit 1, dashed; triangles: pages inside a method of rectangles; black: Pareto front of all)",
            y_desc: "S",
            measure: |r| r.storage,
            limit: Some(1.0),
            overall_front: true,
        },
    )
}

/// One panel per scene and light-view angle of `plot`'s measure against frame time.
fn measure_vs_time(
    dir: &Path,
    records: &[Record],
    plot: &TimePlot,
) -> Result<PlotSummary, DynError> {
    let mut summary = PlotSummary::new(plot.file);
    let path = &dir.join(&summary.file);
    let atlas = plot_atlas(records);
    let rs: Vec<&Record> = records.iter().filter(|r| r.atlas == atlas).collect();
    let mut scenes: Vec<&str> = rs.iter().map(|r| r.scene).collect();
    scenes.sort_unstable();
    scenes.dedup();
    let mut angles: Vec<f64> = rs.iter().map(|r| r.light_view_angle_deg).collect();
    angles.sort_by(f64::total_cmp);
    angles.dedup();
    let (rows, cols) = (scenes.len().max(1), angles.len().max(1));
    crate::platform::png_plot::draw(
        path,
        (360 * cols as u32 + 20, 300 * rows as u32 + 60),
        |root| {
            root.fill(&WHITE)?;
            let root = root.titled(
                &format!("{}, atlas {atlas}", plot.title),
                ("sans-serif", 18),
            )?;
            let panels = root.split_evenly((rows, cols));
            summary.panels = scenes.len() * angles.len();
            let measure = plot.measure;
            for (i, scene) in scenes.iter().enumerate() {
                for (j, &angle) in angles.iter().enumerate() {
                    let cell: Vec<&&Record> = rs
                        .iter()
                        .filter(|r| r.scene == *scene && r.light_view_angle_deg == angle)
                        .collect();
                    let (x0, x1) = linear_bounds(cell.iter().map(|r| r.frame_ms));
                    let (y0, y1) = bounds(cell.iter().map(|r| measure(r)).chain(plot.limit));
                    let mut chart = ChartBuilder::on(&panels[i * cols + j])
                        .caption(format!("{scene}, {angle} deg"), ("sans-serif", 16))
                        .margin(8)
                        .x_label_area_size(34)
                        .y_label_area_size(48)
                        .build_cartesian_2d(x0..x1, (y0..y1).log_scale())?;
                    chart
                        .configure_mesh()
                        .x_labels(5)
                        .y_labels(6)
                        .x_label_formatter(&|x| format!("{x:.0}"))
                        .y_label_formatter(&|y| format!("{y:.2}"))
                        .x_desc("frame ms")
                        .y_desc(plot.y_desc)
                        .draw()?;
                    if let Some(limit) = plot.limit {
                        chart.draw_series(DashedLineSeries::new(
                            [(x0, limit), (x1, limit)],
                            6,
                            4,
                            BLACK.stroke_width(1),
                        ))?;
                    }
                    let mut all = Vec::new();
                    for kind in Kind::all(rs.iter().copied()) {
                        let (c, paged) = (kind_color(kind), kind.paged);
                        let pts: Vec<(f64, f64)> = cell
                            .iter()
                            .filter(|r| kind.holds(r))
                            .map(|r| (r.frame_ms, measure(r)))
                            .filter(|p| p.1.is_finite() && p.1 > 0.0)
                            .collect();
                        if pts.is_empty() {
                            continue;
                        }
                        all.extend_from_slice(&pts);
                        let name = kind.name();
                        summary.add(&name, pts.len());
                        let series = if paged {
                            chart.draw_series(
                                pts.iter().map(|p| TriangleMarker::new(*p, 4, c.filled())),
                            )?
                        } else {
                            chart.draw_series(pts.iter().map(|p| Circle::new(*p, 3, c.filled())))?
                        };
                        if i == 0 && j == 0 && paged {
                            series
                                .label(name)
                                .legend(move |(x, y)| TriangleMarker::new((x, y), 4, c.filled()));
                        } else if i == 0 && j == 0 {
                            series
                                .label(name)
                                .legend(move |(x, y)| Circle::new((x, y), 4, c.filled()));
                        }
                        chart
                            .draw_series(LineSeries::new(pareto_front(&pts), c.stroke_width(1)))?;
                    }
                    if plot.overall_front {
                        chart.draw_series(LineSeries::new(
                            pareto_front(&all),
                            BLACK.stroke_width(2),
                        ))?;
                    }
                    if i == 0 && j == 0 {
                        chart
                            .configure_series_labels()
                            .background_style(WHITE.mix(0.8))
                            .border_style(BLACK)
                            .label_font(("sans-serif", 12))
                            .draw()?;
                    }
                }
            }
            root.present()?;
            Ok(summary)
        },
    )
}

fn max_m_vs_angle(dir: &Path, records: &[Record]) -> Result<PlotSummary, DynError> {
    let mut summary = PlotSummary::new("max_m_vs_angle.png");
    let path = &dir.join(&summary.file);
    crate::platform::png_plot::draw(path, (900, 600), |root| {
        root.fill(&WHITE)?;
        let atlas = records.iter().map(|r| r.atlas).max().unwrap_or(0);
        let (y0, y1) = bounds(records.iter().filter(|r| r.atlas == atlas).map(|r| r.max_m));
        let mut chart = ChartBuilder::on(&root)
        .caption(
            format!("Max m against light-view angle (atlas {atlas}, geometric mean over scenes, best setting per method)"),
            ("sans-serif", 18),
        )
        .margin(12)
        .x_label_area_size(40)
        .y_label_area_size(60)
        .build_cartesian_2d(0f64..180f64, (y0..y1).log_scale())?;
        chart
            .configure_mesh()
            .x_desc("light-view angle (deg)")
            .y_desc("max m")
            .draw()?;
        let mut angles: Vec<f64> = records.iter().map(|r| r.light_view_angle_deg).collect();
        angles.sort_by(f64::total_cmp);
        angles.dedup();
        let mut scenes: Vec<&str> = records.iter().map(|r| r.scene).collect();
        scenes.sort_unstable();
        scenes.dedup();
        for m in Method::ALL {
            let c = color(m);
            let line: Vec<(f64, f64)> = angles
                .iter()
                .filter_map(|&a| {
                    let per_scene: Vec<f64> = scenes
                        .iter()
                        .filter_map(|s| {
                            records
                                .iter()
                                .filter(|r| {
                                    r.method == m
                                        && r.atlas == atlas
                                        && r.scene == *s
                                        && r.light_view_angle_deg == a
                                })
                                .map(|r| r.max_m)
                                .filter(|x| *x > 0.0)
                                .reduce(f64::min)
                        })
                        .collect();
                    (!per_scene.is_empty()).then(|| {
                        let g =
                            per_scene.iter().map(|x| x.ln()).sum::<f64>() / per_scene.len() as f64;
                        (a, g.exp())
                    })
                })
                .collect();
            if line.is_empty() {
                continue; // no legend entry for a method the sweep left out
            }
            summary.add(m.name(), line.len());
            chart
                .draw_series(LineSeries::new(line.clone(), c.stroke_width(2)))?
                .label(m.name())
                .legend(move |(x, y)| {
                    PathElement::new(vec![(x, y), (x + 20, y)], c.stroke_width(2))
                });
            chart.draw_series(line.iter().map(|p| Circle::new(*p, 3, c.filled())))?;
        }
        chart
            .configure_series_labels()
            .background_style(WHITE.mix(0.8))
            .border_style(BLACK)
            .draw()?;
        root.present()?;
        Ok(summary)
    })
}

fn measured_vs_predicted(dir: &Path, records: &[Record]) -> Result<PlotSummary, DynError> {
    let mut summary = PlotSummary::new("measured_vs_predicted.png");
    let path = &dir.join(&summary.file);
    crate::platform::png_plot::draw(path, (800, 700), |root| {
        root.fill(&WHITE)?;
        let (lo, hi) = bounds(records.iter().flat_map(|r| [r.max_m, r.predicted_max_m]));
        let mut chart = ChartBuilder::on(&root)
            .caption(
                "Measured against predicted max m (line: equal)",
                ("sans-serif", 22),
            )
            .margin(12)
            .x_label_area_size(40)
            .y_label_area_size(60)
            .build_cartesian_2d((lo..hi).log_scale(), (lo..hi).log_scale())?;
        chart
            .configure_mesh()
            .x_desc("predicted max m")
            .y_desc("measured max m")
            .draw()?;
        chart.draw_series(LineSeries::new(vec![(lo, lo), (hi, hi)], BLACK.mix(0.5)))?;
        scatter_by_method(&mut chart, records, &mut summary, |r| {
            (r.predicted_max_m, r.max_m)
        })?;
        root.present()?;
        Ok(summary)
    })
}

fn misclassified_vs_max_m(dir: &Path, records: &[Record]) -> Result<PlotSummary, DynError> {
    let mut summary = PlotSummary::new("misclassified_vs_max_m.png");
    let path = &dir.join(&summary.file);
    crate::platform::png_plot::draw(path, (900, 600), |root| {
        root.fill(&WHITE)?;
        let (x0, x1) = bounds(records.iter().map(|r| r.max_m));
        let y1 = records
            .iter()
            .map(|r| 100.0 * r.misclassified)
            .fold(1.0, f64::max)
            * 1.1;
        let mut chart = ChartBuilder::on(&root)
            .caption("Misclassified pixels against max m", ("sans-serif", 22))
            .margin(12)
            .x_label_area_size(40)
            .y_label_area_size(60)
            .build_cartesian_2d((x0..x1).log_scale(), 0f64..y1)?;
        chart
            .configure_mesh()
            .x_desc("max m")
            .y_desc("misclassified (% of lit-facing pixels)")
            .draw()?;
        scatter_by_method(&mut chart, records, &mut summary, |r| {
            (r.max_m, 100.0 * r.misclassified)
        })?;
        root.present()?;
        Ok(summary)
    })
}

/// A point per measured record at `point`, a colour and legend entry per method (counted in
/// `summary`), and the legend.
fn scatter_by_method<'a, X, Y>(
    chart: &mut ChartContext<'a, BitMapBackend<'a>, Cartesian2d<X, Y>>,
    records: &[Record],
    summary: &mut PlotSummary,
    point: impl Fn(&Record) -> (f64, f64),
) -> Result<(), DynError>
where
    X: Ranged<ValueType = f64>,
    Y: Ranged<ValueType = f64>,
{
    for m in Method::ALL {
        let c = color(m);
        let rs: Vec<&Record> = records
            .iter()
            .filter(|r| r.method == m && r.max_m > 0.0)
            .collect();
        if rs.is_empty() {
            continue;
        }
        summary.add(m.name(), rs.len());
        chart
            .draw_series(rs.iter().map(|r| Circle::new(point(r), 4, c.filled())))?
            .label(m.name())
            .legend(move |(x, y)| Circle::new((x, y), 4, c.filled()));
    }
    chart
        .configure_series_labels()
        .background_style(WHITE.mix(0.8))
        .border_style(BLACK)
        .draw()?;
    Ok(())
}

/// Shimmer against sharpness, one panel per path: each run's mean flip rate (percent of the
/// probes) against its mean measured max m, a filled disc for a stable variant and a ring for
/// the method as it refits every frame, one colour per method.
pub fn motion(path: &Path, records: &[MotionRecord]) -> Result<(), DynError> {
    let _ = plotters::style::register_font(
        "sans-serif",
        FontStyle::Normal,
        epaint_default_fonts::UBUNTU_LIGHT,
    );
    crate::platform::png_plot::draw(path, (1200, 520), |root| {
        root.fill(&WHITE)?;
        let panels = root.split_evenly((1, 2));
        for (area, which) in panels.iter().zip(["camera", "light"]) {
            let rs: Vec<_> = records.iter().filter(|r| r.path == which).collect();
            let (x0, x1) = bounds(rs.iter().map(|r| r.max_m_mean));
            let (_, y1) = linear_bounds(rs.iter().map(|r| 100.0 * r.flip_mean));
            let mut chart = ChartBuilder::on(area)
                .caption(
                    format!("{which} path: flips against max m"),
                    ("sans-serif", 20),
                )
                .margin(12)
                .x_label_area_size(40)
                .y_label_area_size(60)
                .build_cartesian_2d((x0..x1).log_scale(), 0.0..y1.max(1e-3))?;
            chart
                .configure_mesh()
                .x_desc("max m, mean over frames (log)")
                .y_desc("probes flipped per frame, %")
                .draw()?;
            for method in Method::ALL {
                for stable in [false, true] {
                    let pts: Vec<(f64, f64)> = rs
                        .iter()
                        .filter(|r| r.method == method && r.stable == stable)
                        .map(|r| (r.max_m_mean, 100.0 * r.flip_mean))
                        .collect();
                    if pts.is_empty() {
                        continue;
                    }
                    let c = color(method);
                    let series = chart.draw_series(pts.into_iter().map(|p| {
                        Circle::new(
                            p,
                            5,
                            if stable {
                                c.filled()
                            } else {
                                c.stroke_width(2)
                            },
                        )
                    }))?;
                    series
                        .label(format!(
                            "{}{}",
                            method.name(),
                            if stable { " stable" } else { "" }
                        ))
                        .legend(move |(x, y)| {
                            Circle::new(
                                (x, y),
                                5,
                                if stable {
                                    c.filled()
                                } else {
                                    c.stroke_width(2)
                                },
                            )
                        });
                }
            }
            chart
                .configure_series_labels()
                .background_style(WHITE.mix(0.85))
                .border_style(BLACK)
                .draw()?;
        }
        root.present()?;
        Ok(())
    })
}

/// Frame time against triangles, log-log: a line per method and scene through its sizes, one
/// colour per method (SSM k 1 dashed apart from k 3 by a lighter shade).
pub fn scale(path: &Path, records: &[super::record::ScaleRecord]) -> Result<PlotSummary, DynError> {
    let _ = plotters::style::register_font(
        "sans-serif",
        FontStyle::Normal,
        epaint_default_fonts::UBUNTU_LIGHT,
    );
    let mut summary = PlotSummary::new(
        &path
            .file_name()
            .map_or("scale.png".into(), |f| f.to_string_lossy().into_owned()),
    );
    crate::platform::png_plot::draw(path, (900, 620), |root| {
        root.fill(&WHITE)?;
        let (x0, x1) = bounds(records.iter().map(|r| r.triangles as f64));
        let (y0, y1) = bounds(records.iter().map(|r| r.frame_ms));
        let mut chart = ChartBuilder::on(&root)
            .caption(
                "Frame time against triangles (log-log), a line per method and scene",
                ("sans-serif", 20),
            )
            .margin(12)
            .x_label_area_size(40)
            .y_label_area_size(60)
            .build_cartesian_2d((x0..x1).log_scale(), (y0..y1).log_scale())?;
        chart
            .configure_mesh()
            .x_desc("triangles")
            .y_desc("frame ms (CPU, to the GPU's end)")
            .x_label_formatter(&|x| format!("{:.0}k", x / 1e3))
            .draw()?;
        let mut series: Vec<(Method, u32)> = records.iter().map(|r| (r.method, r.k)).collect();
        series.dedup();
        series.sort_by_key(|(m, k)| (Method::ALL.iter().position(|x| x == m), *k));
        series.dedup();
        for (method, k) in series {
            let base = color(method);
            let c = if method == Method::Ssm && k == 1 {
                base.mix(0.45).to_rgba()
            } else {
                base.to_rgba()
            };
            let rs: Vec<&super::record::ScaleRecord> = records
                .iter()
                .filter(|r| r.method == method && r.k == k)
                .collect();
            let mut scenes: Vec<&str> = rs.iter().map(|r| r.scene.as_str()).collect();
            scenes.sort_unstable();
            scenes.dedup();
            let name = super::record::scale_label(method, k);
            summary.add(&name, rs.len());
            for (i, scene) in scenes.iter().enumerate() {
                let mut line: Vec<(f64, f64)> = rs
                    .iter()
                    .filter(|r| r.scene == *scene)
                    .map(|r| (r.triangles as f64, r.frame_ms))
                    .collect();
                line.sort_by(|a, b| a.0.total_cmp(&b.0));
                let drawn = chart.draw_series(LineSeries::new(line.clone(), c.stroke_width(2)))?;
                if i == 0 {
                    drawn.label(name.clone()).legend(move |(x, y)| {
                        PathElement::new(vec![(x, y), (x + 20, y)], c.stroke_width(2))
                    });
                }
                chart.draw_series(line.iter().map(|p| Circle::new(*p, 3, c.filled())))?;
            }
        }
        chart
            .configure_series_labels()
            .background_style(WHITE.mix(0.8))
            .border_style(BLACK)
            .draw()?;
        root.present()?;
        Ok(summary)
    })
}
