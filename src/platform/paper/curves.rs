//! Fig. 4 (g for several n and xi), Fig. 7 (max error against k) and Fig. 9 (without and with
//! face subdivision at alpha = 100): the closed forms of `math::error::analysis` plotted, and max m
//! measured on the GPU in the paper's 2D setting at the same alpha and k ([`Ctx::wall`]).

use std::path::Path;

use plotters::prelude::*;

use super::claim::{Claim, Rule};
use super::measure::{Ctx, exact};
use super::section::{Section, Table, num};
use crate::math::Method;
use crate::math::error::analysis::{g, m_max_z_k, n_of_xi};
use crate::scene::SceneKind;

type DynError = Box<dyn std::error::Error>;

const FIG4_ALPHA: f64 = 100.0;
const FIG4_XI: [f64; 5] = [-1.0, -0.5, 0.0, 0.5, 1.0];
const COLORS: [RGBColor; 5] = [
    RGBColor(220, 60, 50),
    RGBColor(50, 120, 220),
    RGBColor(60, 170, 70),
    RGBColor(230, 160, 30),
    RGBColor(150, 80, 200),
];

fn register_font() {
    let _ = plotters::style::register_font(
        "sans-serif",
        FontStyle::Normal,
        epaint_default_fonts::UBUNTU_LIGHT,
    );
}

/// g(z) over [1, alpha] for each xi (log z).
fn plot_g(path: &Path, alpha: f64) -> Result<(), DynError> {
    register_font();
    crate::platform::png_plot::draw(path, (720, 480), |root| {
        root.fill(&WHITE)?;
        let mut chart = ChartBuilder::on(&root)
            .caption(format!("g(z), alpha = {alpha} (Eq. 3)"), ("sans-serif", 20))
            .margin(12)
            .x_label_area_size(40)
            .y_label_area_size(50)
            .build_cartesian_2d((1.0..alpha).log_scale(), 0.0..1.05)?;
        chart
            .configure_mesh()
            .x_desc("z (near = 1)")
            .y_desc("g")
            .draw()?;
        for (i, &xi) in FIG4_XI.iter().enumerate() {
            let n = n_of_xi(xi, alpha);
            let c = COLORS[i];
            let pts: Vec<(f64, f64)> = (0..=200)
                .map(|j| alpha.powf(f64::from(j) / 200.0))
                .map(|z| (z, g(n, alpha, z)))
                .collect();
            chart
                .draw_series(LineSeries::new(pts, c.stroke_width(2)))?
                .label(format!("xi {xi}, n {}", num(n)))
                .legend(move |(x, y)| {
                    PathElement::new(vec![(x, y), (x + 20, y)], c.stroke_width(2))
                });
        }
        chart
            .configure_series_labels()
            .background_style(WHITE.mix(0.8))
            .border_style(BLACK)
            .draw()?;
        root.present()?;
        Ok(())
    })
}

/// Fig. 4: g's maximum is least at n_opt (xi = 0), 1 / sqrt(alpha); at n = 1 (xi = 1) g is 1
/// on the far plane. Measured: the per-axis max m on a wall just before the far plane.
pub(super) fn fig4(ctx: &mut Ctx) -> Result<Section, String> {
    let alpha = FIG4_ALPHA;
    plot_g(&ctx.out.join("fig4.png"), alpha).map_err(|e| format!("plot: {e}"))?;
    let depth = 0.99 * alpha;
    let (_, h) = ctx.size;
    let factor = f64::from(h) / 1024.0 * (alpha - 1.0) / (2.0 * 30f64.to_radians().tan());
    let mut table = Table::new(&[
        "xi",
        "n",
        "g at the wall",
        "Eq. 2 m_z at the wall",
        "measured per-axis max m",
        "measured / Eq. 2",
    ]);
    let mut measured = Vec::new();
    for xi in [0.0, 0.5, 1.0] {
        let s = crate::math::MethodSettings {
            xi,
            ..exact(Method::Lispsm, 1, 1024)
        };
        let f = ctx.wall(alpha, &s, depth)?;
        let n = n_of_xi(xi, alpha);
        let closed = factor * g(n, alpha, depth);
        let m = f.error.max_m_paper;
        table.row(vec![
            num(xi),
            num(n),
            num(g(n, alpha, depth)),
            num(closed),
            num(m),
            num(m / closed),
        ]);
        measured.push((closed, m));
    }
    let paper = measured[2].0 / measured[0].0;
    let claims = vec![Claim::new("fig4", "On the far plane g is 1 at n = 1 (PSM) and 1/sqrt(alpha) at n_opt: max m there, xi = 1 over xi = 0", Rule::AtLeast, paper, measured[2].1 / measured[0].1)
        .why("The GPU's max m on the far wall follows g between PSM and LiSPSM's optimum.", "The measured max m there includes the x error (Eq. 8), which g leaves out.")];
    Ok(Section {
        id: "fig4".into(),
        title: "Fig. 4: the error distribution function g".into(),
        paper: format!(
            "g(z) = (z - 1 + n)^2 / (z n (n + alpha - 1)) for several n and xi; its least maximum is 1/sqrt(alpha) at n_opt = 1 + sqrt(alpha) (xi = 0), and it is 1 on the far plane at n = 1 (xi = 1). At alpha = {alpha}: a ratio of {} between the two on the far plane.",
            num(paper)
        ),
        ours: format!(
            "The closed form plotted (our `math::error::analysis::g`), and LiSPSM's max m measured on the GPU (per-axis, the paper's measure) on a wall at z = {} in the paper's 2D setting (the light perpendicular to the view, near 1, far {alpha}, {}x{} pixels, 1K atlas), against Eq. 2's z error there.",
            num(depth),
            ctx.size.0,
            ctx.size.1
        ),
        table,
        images: vec!["fig4.png".into()],
        claims,
    })
}

/// The alphas and ks of Fig. 7.
fn fig7_grid(quick: bool) -> (Vec<f64>, Vec<u32>) {
    let ks = if quick {
        vec![1, 2, 3, 4, 8]
    } else {
        (1..=8).collect()
    };
    (vec![10.0, 100.0, 1000.0], ks)
}

/// One alpha's line of Fig. 7: (k, Eq. 7 over k = 1, measured over k = 1).
type KLine = (f64, Vec<(u32, f64, f64)>);

/// Eq. 7 normalised by k = 1, a line per alpha, and the measured points.
fn plot_k(path: &Path, lines: &[KLine]) -> Result<(), DynError> {
    register_font();
    crate::platform::png_plot::draw(path, (720, 480), |root| {
        root.fill(&WHITE)?;
        let mut chart = ChartBuilder::on(&root)
            .caption(
                "max error against k, over k = 1 (Eq. 7 lines, GPU points)",
                ("sans-serif", 20),
            )
            .margin(12)
            .x_label_area_size(40)
            .y_label_area_size(50)
            .build_cartesian_2d(1.0..8.0, 0.0..1.05)?;
        chart
            .configure_mesh()
            .x_desc("k")
            .y_desc("max m / max m at k = 1")
            .draw()?;
        for (i, (alpha, pts)) in lines.iter().enumerate() {
            let c = COLORS[i % COLORS.len()];
            let eq: Vec<(f64, f64)> = pts.iter().map(|p| (f64::from(p.0), p.1)).collect();
            chart
                .draw_series(LineSeries::new(eq, c.stroke_width(2)))?
                .label(format!("alpha {alpha}"))
                .legend(move |(x, y)| {
                    PathElement::new(vec![(x, y), (x + 20, y)], c.stroke_width(2))
                });
            chart.draw_series(
                pts.iter()
                    .map(|p| Circle::new((f64::from(p.0), p.2), 4, c.filled())),
            )?;
        }
        chart
            .configure_series_labels()
            .background_style(WHITE.mix(0.8))
            .border_style(BLACK)
            .draw()?;
        root.present()?;
        Ok(())
    })
}

/// SSM's measured per-axis max m at `alpha` and `k` (xi 0) on a wall at the near plane, where
/// xi = 0's error peaks in z and x, and the plan's per-axis prediction.
fn ssm_wall(ctx: &mut Ctx, alpha: f64, k: u32) -> Result<(f64, f64, f64), String> {
    let f = ctx.wall(alpha, &exact(Method::Ssm, k, 1024), 1.0005)?;
    Ok((f.error.max_m_paper, f.predicted.1, f.error.max_m))
}

/// Fig. 7: max error against k for several alpha.
pub(super) fn fig7(ctx: &mut Ctx) -> Result<Section, String> {
    let (alphas, ks) = fig7_grid(ctx.quick);
    let two_tan = 2.0 * 30f64.to_radians().tan();
    let mut table = Table::new(&[
        "alpha",
        "k",
        "Eq. 7 / k=1",
        "measured / k=1",
        "Eq. 7 and 9 (plan, per-axis)",
        "measured per-axis max m",
        "measured max m",
    ]);
    let (mut lines, mut claims) = (Vec::new(), Vec::new());
    for &alpha in &alphas {
        let eq = |k: u32| m_max_z_k(0.0, alpha, k, 1.0, two_tan);
        let mut pts = Vec::new();
        let first = ssm_wall(ctx, alpha, 1)?.0;
        for &k in &ks {
            let (m, plan, m_ours) = ssm_wall(ctx, alpha, k)?;
            table.row(vec![
                num(alpha),
                k.to_string(),
                num(eq(k) / eq(1)),
                num(m / first),
                num(plan),
                num(m),
                num(m_ours),
            ]);
            pts.push((k, eq(k) / eq(1), m / first));
        }
        let at = |k: u32| pts.iter().find(|p| p.0 == k).map_or(f64::NAN, |p| p.2);
        claims.push(Claim::new("fig7", &format!("alpha {alpha}: k = 3 lowers max error by Eq. 7's factor (k = 1 over k = 3)"), Rule::AtLeast, eq(1) / eq(3), 1.0 / at(3))
            .why("The GPU measures the reduction Eq. 7 predicts, or more.", "At k = 1 the x error (Eq. 9) is the larger in our 4:3 image, and Eq. 7 is the z error alone."));
        if alpha == 1000.0 {
            claims.push(Claim::new("fig7", "alpha 1000: 2 or 3 subdivisions bring the largest reduction (k 1 to 3 over k 3 to 8)", Rule::Side, 1.0, (1.0 / at(3)) / (at(3) / at(8)))
                .why("Most of the reduction comes by k = 3.", "Past k = 3 the measured error still falls as much as before."));
        }
        lines.push((alpha, pts));
    }
    plot_k(&ctx.out.join("fig7.png"), &lines).map_err(|e| format!("plot: {e}"))?;
    Ok(Section {
        id: "fig7".into(),
        title: "Fig. 7: maximum error against the number of face subdivisions".into(),
        paper: "Eq. 7, normalised to k = 1, for several alpha: 2 or 3 subdivisions bring the largest reduction in error.".into(),
        ours: format!("Eq. 7 (xi = 0) plotted, and SSM's per-axis max m measured on the GPU in the 2D setting (a wall just beyond the near plane, where the error of xi = 0 peaks in z and x; {}x{} pixels, 1K atlas, gutter 0, exactly k splits) at alpha {:?}.", ctx.size.0, ctx.size.1, alphas),
        table,
        images: vec!["fig7.png".into()],
        claims,
    })
}

/// Fig. 9: SSM without and with face subdivision at alpha = 100 (the 2D setting), and on the
/// city at 90 degrees (images).
pub(super) fn fig9(ctx: &mut Ctx) -> Result<Section, String> {
    let mut table = Table::new(&["setting", "k", "per-axis max m", "max m", "k = 1 over this"]);
    let (m1, _, o1) = ssm_wall(ctx, 100.0, 1)?;
    let mut wall = Vec::new();
    for k in [1, 3, 8] {
        let (m, _, o) = ssm_wall(ctx, 100.0, k)?;
        table.row(vec![
            "2D, alpha 100".into(),
            k.to_string(),
            num(m),
            num(o),
            num(m1 / m),
        ]);
        wall.push(m);
    }
    let _ = o1;
    let mut shots = Vec::new();
    for k in [1, 3] {
        let m = ctx.measure(SceneKind::City, Some(90.0), exact(Method::Ssm, k, 1024))?;
        let r = &m.record;
        table.row(vec![
            "city, 90 deg".into(),
            k.to_string(),
            num(r.max_m_paper),
            num(r.max_m),
            String::new(),
        ]);
        shots.push((format!("SSM k {k}: max m {}", num(r.max_m)), m));
    }
    let city = shots[0].1.record.max_m / shots[1].1.record.max_m;
    let images: Vec<_> = shots.iter().map(|(l, m)| (l.clone(), &m.image)).collect();
    super::write::side_by_side(&ctx.out.join("fig9.png"), &images)?;
    let claims = vec![
        Claim::new("fig9", "At alpha = 100 face subdivision lowers max error nearly 5 times (2D setting, k = 1 over k = 3)", Rule::AtLeast, 5.0, wall[0] / wall[1])
            .why("Face subdivision at k = 3 lowers the max error to within the rule's factor 2 of the paper's 5 (Eq. 7 alone gives about 2 in z; the x error, larger at k = 1 in our 4:3 image, falls faster).", "Eq. 7 itself gives about 2 at k = 3 and alpha = 100 (and under 3 at any k): the paper's 5 must come from another k, xi or scene."),
        Claim::new("fig9", "On a scene at 90 degrees face subdivision lowers max m (city, k = 1 over k = 3)", Rule::Side, 1.0, city)
            .why("On the city, too, face subdivision lowers the largest texel.", "On the city the largest texel is set where face subdivision does not help."),
    ];
    Ok(Section {
        id: "fig9".into(),
        title: "Fig. 9: without and with face subdivision".into(),
        paper: "For a scene with alpha = 100, face subdivision improves the maximum error nearly 5 times.".into(),
        ours: format!("SSM with k = 1 (frustum subdivision only), 3 and 8 in the paper's 2D setting at alpha = 100 (a wall just beyond the near plane, {}x{} pixels, 1K atlas), and k = 1 and 3 on the city with the light perpendicular to the view (images, fitted to the visible depth).", ctx.size.0, ctx.size.1),
        table,
        images: vec!["fig9.png".into()],
        claims,
    })
}
