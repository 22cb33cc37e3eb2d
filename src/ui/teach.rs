//! The teaching window: what the plan does, drawn as the paper draws it.
//!
//! - **Light's view**: the view frustum projected on the light plane (its near and far
//!   rectangles and side edges), the eye, and every subdivision's receiver region in its colour:
//!   the faces that face the light tile the frustum's silhouette (see `src/math/ssm.rs`).
//! - **Canonical space**: one subdivision as the paper's 2D frustum `|x| <= z`, `z` in
//!   `[1, alpha_k]`, with its warp: the centre of projection at `z = 1 - n`, the warp frustum
//!   through the far corners, and the iso-`s` lines (texel rows) the warp spaces out.
//! - **Error curves**: the z error along the view depth (Eq. 2-7 at unit resolution) for a
//!   uniform map, one warp at the optimum (LiSPSM), and `k` face subdivisions, with the
//!   logarithmic limit, for the plan's far/near ratio.
//!
//! The data is computed by plain functions (tested natively); the drawing is egui's painter.

use glam::DVec2;

use crate::math::{Camera, ShadowPlan, analysis};
use crate::render::gpu::palette;

/// One region of the light's view.
#[derive(Clone, Debug, Default)]
pub struct RegionSketch {
    /// Its polygon in the light plane.
    pub polygon: Vec<DVec2>,
    /// Its colour (the subdivisions view's).
    pub color: [f32; 4],
    /// Short label, e.g. `T.1`.
    pub label: String,
    /// Far/near ratio and warp parameter of the subdivision, for the canonical view.
    pub alpha: f64,
    /// The warp's `n`; `None` for a uniform map.
    pub n: Option<f64>,
}

/// A named curve of (z, m) points.
#[derive(Clone, Debug, Default)]
pub struct Curve {
    /// Legend text.
    pub label: String,
    /// Points along the view depth `z / near` in `[1, alpha]`.
    pub points: Vec<(f64, f64)>,
}

/// Everything the teaching window draws for one frame.
#[derive(Clone, Debug, Default)]
pub struct TeachingData {
    /// The frustum's 12 edges in the light plane.
    pub frustum_edges: Vec<[DVec2; 2]>,
    /// The eye in the light plane.
    pub eye: DVec2,
    /// One sketch per subdivision.
    pub regions: Vec<RegionSketch>,
    /// The plan's far/near ratio.
    pub alpha: f64,
    /// Error curves: uniform, LiSPSM at `n_opt`, SSM with the plan's `k`, and the log limit.
    pub curves: Vec<Curve>,
}

/// The z error at depth `z` (in `[1, alpha]`, units of near) of a warp with parameter `n` over
/// a frustum of ratio `alpha` at unit resolution: `(alpha - 1) g(z)` (Eq. 2-3).
fn z_error(n: f64, alpha: f64, z: f64) -> f64 {
    (alpha - 1.0) * analysis::g(n, alpha, z)
}

/// The teaching data of `plan`, built for `camera`.
pub fn teaching_data(plan: &ShadowPlan, camera: &Camera) -> TeachingData {
    let to_light = |p: glam::DVec3| {
        let q = plan.light_from_world.transform_point3(p);
        DVec2::new(q.x, q.y)
    };
    let near = camera.corners_at(plan.near).map(to_light);
    let far = camera.corners_at(plan.far).map(to_light);
    let mut frustum_edges = Vec::with_capacity(12);
    for i in 0..4 {
        let j = (i + 1) % 4;
        frustum_edges.push([near[i], near[j]]);
        frustum_edges.push([far[i], far[j]]);
        frustum_edges.push([near[i], far[i]]);
    }
    let regions = plan
        .subdivisions
        .iter()
        .enumerate()
        .map(|(i, s)| RegionSketch {
            polygon: s.ls_region.clone(),
            color: palette(i),
            label: s.region.short_label(),
            alpha: s.alpha,
            n: s.n,
        })
        .collect();

    let alpha = (plan.far / plan.near).max(1.0 + 1e-9);
    let k = plan.settings.k.max(1);
    let samples = 200;
    let zs: Vec<f64> = (0..=samples)
        .map(|i| alpha.powf(f64::from(i) / f64::from(samples)))
        .collect();
    let curve = |label: String, f: &dyn Fn(f64) -> f64| Curve {
        label,
        points: zs.iter().map(|&z| (z, f(z))).collect(),
    };
    let alpha_k = alpha.powf(1.0 / f64::from(k));
    let n_k = analysis::n_opt(alpha_k);
    let curves = vec![
        curve("uniform".into(), &|z| (alpha - 1.0) / z),
        curve("one warp, n_opt (LiSPSM)".into(), &|z| {
            z_error(analysis::n_opt(alpha), alpha, z)
        }),
        curve(format!("{k} face subdivisions, n_opt each"), &|z| {
            // Subdivision i covers [alpha_k^i, alpha_k^(i+1)] with 1/k of the map (Eq. 6).
            let i = (z.ln() / alpha_k.ln()).floor().clamp(0.0, f64::from(k - 1));
            let z0 = alpha_k.powf(i);
            f64::from(k) * z_error(n_k, alpha_k, z / z0)
        }),
        curve("k -> infinity: ln(alpha)".into(), &|_| alpha.ln()),
    ];
    TeachingData {
        frustum_edges,
        eye: to_light(camera.position),
        regions,
        alpha,
        curves,
    }
}

/// Which page of the teaching window is shown.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum Page {
    /// The light's view of the frustum and the regions.
    #[default]
    LightView,
    /// One subdivision in canonical space.
    Canonical,
    /// The paper's error curves.
    Curves,
}

impl Page {
    /// Every page, in tab order.
    pub const ALL: [Page; 3] = [Page::LightView, Page::Canonical, Page::Curves];

    /// The page of a name (`light`, `canonical`, `curves`), or a one-line error listing them.
    pub fn parse(s: &str) -> Result<Self, String> {
        crate::math::parse_name(s, &Self::ALL, Self::name, "teaching page")
    }

    /// The name in the URL (`teachpage=`).
    pub fn name(self) -> &'static str {
        match self {
            Page::LightView => "light",
            Page::Canonical => "canonical",
            Page::Curves => "curves",
        }
    }
}

fn color32(c: [f32; 4], alpha: f32) -> egui::Color32 {
    egui::Color32::from_rgba_unmultiplied(
        (c[0] * 255.0) as u8,
        (c[1] * 255.0) as u8,
        (c[2] * 255.0) as u8,
        (alpha * 255.0) as u8,
    )
}

/// A map from data coordinates (y up) to a screen rectangle, keeping the aspect ratio.
fn fit(lo: DVec2, hi: DVec2, rect: egui::Rect) -> impl Fn(DVec2) -> egui::Pos2 {
    let span = (hi - lo).max(DVec2::splat(1e-12));
    let scale = (f64::from(rect.width()) / span.x).min(f64::from(rect.height()) / span.y);
    let mid = 0.5 * (lo + hi);
    let centre = rect.center();
    move |p: DVec2| {
        let q = (p - mid) * scale;
        egui::pos2(centre.x + q.x as f32, centre.y - q.y as f32)
    }
}

/// The teaching window. `page` and `selected` (the subdivision of the canonical view) persist
/// in the caller.
pub fn teaching_window(
    ctx: &egui::Context,
    open: &mut bool,
    page: &mut Page,
    selected: &mut usize,
    data: &TeachingData,
) {
    egui::Window::new("How the plan works")
        .open(open)
        .default_pos([ctx.content_rect().center().x - 200.0, 40.0])
        .default_size([420.0, 380.0])
        .resizable(true)
        .show(ctx, |ui| {
            ui.horizontal(|ui| {
                ui.selectable_value(page, Page::LightView, "light's view");
                ui.selectable_value(page, Page::Canonical, "canonical space");
                ui.selectable_value(page, Page::Curves, "error curves");
            });
            let size = egui::vec2(
                ui.available_width().max(200.0),
                (ui.available_height() - 24.0).max(200.0),
            );
            page_view(ui, *page, selected, data, size);
        });
}

/// One page of the teaching window drawn into `ui` at `size` (the window's body, and the
/// headless `ssm render --view light|canonical|curves`); `selected`: the subdivision of the
/// canonical page.
pub fn page_view(
    ui: &mut egui::Ui,
    page: Page,
    selected: &mut usize,
    data: &TeachingData,
    size: egui::Vec2,
) {
    match page {
        Page::LightView => light_view(ui, size, data),
        Page::Canonical => canonical(ui, size, selected, data),
        Page::Curves => curves(ui, size, data),
    }
}

fn light_view(ui: &mut egui::Ui, size: egui::Vec2, data: &TeachingData) {
    // The scale is kept in egui's memory: on by default (headless too).
    let id = egui::Id::unique("teach_light_log_scale");
    let mut log = ui.data(|d| d.get_temp::<bool>(id)).unwrap_or(true);
    if ui
        .checkbox(&mut log, "log scale of distance from the eye")
        .changed()
    {
        ui.data_mut(|d| d.insert_temp(id, log));
    }
    let size = size - egui::vec2(0.0, 22.0);
    let (rect, _) = ui.allocate_exact_size(size, egui::Sense::hover());
    let painter = ui.painter_at(rect);
    painter.rect_filled(rect, 0.0, egui::Color32::from_gray(24));
    let warp = EyeWarp::new(data, log);
    let points = data.frustum_edges.iter().flatten().map(|p| warp.apply(*p));
    let (lo, hi) = points.fold(
        (DVec2::splat(f64::INFINITY), DVec2::splat(f64::NEG_INFINITY)),
        |(lo, hi), p| (lo.min(p), hi.max(p)),
    );
    if !(lo.is_finite() && hi.is_finite()) {
        return;
    }
    let pad = 0.05 * (hi - lo);
    let fit = fit(lo - pad, hi + pad, rect.shrink(4.0));
    let map = |p: DVec2| fit(warp.apply(p));
    for r in &data.regions {
        if r.polygon.len() < 3 {
            continue;
        }
        painter.add(warped_fill(&r.polygon, &map, color32(r.color, 0.35)));
        let outline = densified(&r.polygon, true);
        let pts: Vec<egui::Pos2> = outline.iter().map(|p| map(*p)).collect();
        painter.add(egui::Shape::closed_line(
            pts.clone(),
            egui::Stroke::new(1.0, color32(r.color, 1.0)),
        ));
        let c = pts.iter().fold(egui::Vec2::ZERO, |a, p| a + p.to_vec2()) / pts.len() as f32;
        painter.text(
            c.to_pos2(),
            egui::Align2::CENTER_CENTER,
            &r.label,
            egui::FontId::monospace(11.0),
            egui::Color32::WHITE,
        );
    }
    for edge in &data.frustum_edges {
        let pts: Vec<egui::Pos2> = densified(edge, false).iter().map(|p| map(*p)).collect();
        painter.add(egui::Shape::line(
            pts,
            egui::Stroke::new(1.0, egui::Color32::from_gray(200)),
        ));
    }
    painter.circle_filled(map(data.eye), 3.0, egui::Color32::YELLOW);
    ui.label(if log {
        "The frustum seen along the light (grey), the eye (yellow) and each subdivision's receivers, distances from the eye on a log scale: the near subdivisions get room."
    } else {
        "The frustum seen along the light (grey), the eye (yellow) and each subdivision's receivers, to scale."
    });
}

/// The light view's map of the light plane: to scale, or with the distance `r` from the eye
/// shown as `r0 ln(1 + r / r0)`, `r0` the distance to the nearest receiver vertex, so that the
/// near subdivisions (a few pixels at true scale when far/near is large) get as much room as
/// the far ones. Straight edges bend under it, so edges and fills are drawn densified.
struct EyeWarp {
    eye: DVec2,
    r0: Option<f64>,
}

impl EyeWarp {
    fn new(data: &TeachingData, log: bool) -> Self {
        let nearest = data
            .regions
            .iter()
            .flat_map(|r| r.polygon.iter())
            .map(|p| (*p - data.eye).length())
            .filter(|d| *d > 0.0)
            .fold(f64::INFINITY, f64::min);
        Self {
            eye: data.eye,
            r0: (log && nearest.is_finite()).then_some(nearest.max(1e-9)),
        }
    }

    fn apply(&self, p: DVec2) -> DVec2 {
        let Some(r0) = self.r0 else {
            return p;
        };
        let v = p - self.eye;
        let r = v.length();
        if r <= 0.0 {
            return p;
        }
        self.eye + v * (r0 * (r / r0).ln_1p() / r)
    }
}

/// Points along a polyline (closed: back to its start), 16 a segment.
fn densified(points: &[DVec2], closed: bool) -> Vec<DVec2> {
    let n = points.len();
    let segments = if closed { n } else { n.saturating_sub(1) };
    let mut out = Vec::with_capacity(segments * 16 + 1);
    for i in 0..segments {
        let (a, b) = (points[i], points[(i + 1) % n]);
        out.extend((0..16).map(|j| a + (b - a) * (f64::from(j) / 16.0)));
    }
    if !closed {
        out.extend(points.last().copied());
    }
    out
}

/// A convex polygon filled through `map`: its fan triangles, each cut into 64, so the fill
/// follows edges that bend under the map.
fn warped_fill(
    poly: &[DVec2],
    map: &dyn Fn(DVec2) -> egui::Pos2,
    color: egui::Color32,
) -> egui::Shape {
    const N: u32 = 8;
    let mut mesh = egui::Mesh::default();
    for i in 1..poly.len() - 1 {
        let (a, b, c) = (poly[0], poly[i], poly[i + 1]);
        let at = |u: u32, v: u32| {
            let (u, v) = (f64::from(u) / f64::from(N), f64::from(v) / f64::from(N));
            map(a + (b - a) * u + (c - a) * v)
        };
        for u in 0..N {
            for v in 0..N - u {
                let base = mesh.vertices.len() as u32;
                for p in [at(u, v), at(u + 1, v), at(u, v + 1)] {
                    mesh.colored_vertex(p, color);
                }
                mesh.add_triangle(base, base + 1, base + 2);
                if u + v + 1 < N {
                    let base = mesh.vertices.len() as u32;
                    for p in [at(u + 1, v), at(u + 1, v + 1), at(u, v + 1)] {
                        mesh.colored_vertex(p, color);
                    }
                    mesh.add_triangle(base, base + 1, base + 2);
                }
            }
        }
    }
    egui::Shape::mesh(mesh)
}

fn canonical(ui: &mut egui::Ui, size: egui::Vec2, selected: &mut usize, data: &TeachingData) {
    if data.regions.is_empty() {
        ui.label("No subdivisions this frame.");
        return;
    }
    *selected = (*selected).min(data.regions.len() - 1);
    egui::ComboBox::from_label("subdivision")
        .selected_text(data.regions[*selected].label.clone())
        .show_ui(ui, |ui| {
            for (i, r) in data.regions.iter().enumerate() {
                ui.selectable_value(selected, i, r.label.clone());
            }
        });
    let r = &data.regions[*selected];
    let alpha = r.alpha.max(1.0 + 1e-6);
    let n = r.n;
    let (rect, _) = ui.allocate_exact_size(size - egui::vec2(0.0, 24.0), egui::Sense::hover());
    let painter = ui.painter_at(rect);
    painter.rect_filled(rect, 0.0, egui::Color32::from_gray(24));
    // Show z from the centre of projection (or 0) to alpha; x over the far edge.
    let cop = n.map(|n| 1.0 - n);
    let z_lo = cop.unwrap_or(0.0).min(0.0).max(-alpha);
    let map = fit(
        DVec2::new(-alpha * 1.05, z_lo - 0.05 * alpha),
        DVec2::new(alpha * 1.05, alpha * 1.05),
        rect.shrink(6.0),
    );
    let grey = egui::Stroke::new(1.0, egui::Color32::from_gray(200));
    let tint = egui::Stroke::new(1.5, color32(r.color, 1.0));
    // The canonical frustum: |x| <= z between the near plane z = 1 and the far plane z = alpha.
    let frustum = [
        DVec2::new(-1.0, 1.0),
        DVec2::new(1.0, 1.0),
        DVec2::new(alpha, alpha),
        DVec2::new(-alpha, alpha),
    ];
    painter.add(egui::Shape::closed_line(
        frustum.iter().map(|p| map(DVec2::new(p.x, p.y))).collect(),
        grey,
    ));
    // Iso-s lines: s = (1 + b) v / (1 + b v) with v = (z - 1) / (alpha - 1), b = (alpha - 1) / n.
    let b = n.map_or(0.0, |n| (alpha - 1.0) / n);
    for i in 1..10 {
        let s = f64::from(i) / 10.0;
        let v = s / (1.0 + b - b * s);
        let z = 1.0 + v * (alpha - 1.0);
        painter.line_segment(
            [map(DVec2::new(-z, z)), map(DVec2::new(z, z))],
            egui::Stroke::new(1.0, color32(r.color, 0.7)),
        );
    }
    // The warp frustum: from the centre of projection through the far corners.
    match cop {
        Some(c) => {
            let apex = DVec2::new(0.0, c);
            for x in [-alpha, alpha] {
                painter.line_segment([map(apex), map(DVec2::new(x, alpha))], tint);
            }
            painter.circle_filled(map(apex), 3.0, egui::Color32::YELLOW);
        }
        None => {
            for x in [-alpha, alpha] {
                painter.line_segment([map(DVec2::new(x, 1.0)), map(DVec2::new(x, alpha))], tint);
            }
        }
    }
    ui.label(match n {
        Some(n) => format!(
            "alpha_k {alpha:.2}, n {n:.2}: centre of projection at z = {:.2}; lines are texel rows (every 10%).",
            1.0 - n
        ),
        None => format!("alpha_k {alpha:.2}, uniform (n infinite): evenly spaced texel rows."),
    });
}

fn curves(ui: &mut egui::Ui, size: egui::Vec2, data: &TeachingData) {
    let (rect, _) = ui.allocate_exact_size(size - egui::vec2(0.0, 18.0), egui::Sense::hover());
    let painter = ui.painter_at(rect);
    painter.rect_filled(rect, 0.0, egui::Color32::from_gray(24));
    let ys = data
        .curves
        .iter()
        .flat_map(|c| c.points.iter().map(|p| p.1))
        .filter(|y| y.is_finite() && *y > 0.0);
    let (ymin, ymax) = ys.fold((f64::INFINITY, 0.0f64), |(a, b), y| (a.min(y), b.max(y)));
    if !(ymin.is_finite() && ymax > 0.0) {
        return;
    }
    // log z across, log m up.
    let (x0, x1) = (0.0, data.alpha.ln().max(1e-9));
    let (y0, y1) = (ymin.ln() - 0.1, ymax.ln() + 0.1);
    let inner = rect.shrink(8.0);
    let map = |z: f64, m: f64| {
        let tx = ((z.ln() - x0) / (x1 - x0)) as f32;
        let ty = ((m.ln() - y0) / (y1 - y0)) as f32;
        egui::pos2(
            inner.left() + tx * inner.width(),
            inner.bottom() - ty * inner.height(),
        )
    };
    let colors = [
        egui::Color32::from_rgb(230, 80, 60),
        egui::Color32::from_rgb(240, 190, 50),
        egui::Color32::from_rgb(90, 200, 110),
        egui::Color32::from_gray(160),
    ];
    for (c, color) in data.curves.iter().zip(colors.iter().cycle()) {
        let pts: Vec<egui::Pos2> = c
            .points
            .iter()
            .filter(|p| p.1.is_finite() && p.1 > 0.0)
            .map(|p| map(p.0, p.1))
            .collect();
        painter.add(egui::Shape::line(pts, egui::Stroke::new(1.5, *color)));
    }
    for (i, (c, color)) in data.curves.iter().zip(colors.iter().cycle()).enumerate() {
        let peak = c.points.iter().map(|p| p.1).fold(0.0, f64::max);
        painter.text(
            inner.left_top() + egui::vec2(4.0, 2.0 + 14.0 * i as f32),
            egui::Align2::LEFT_TOP,
            format!("{} (max {peak:.1})", c.label),
            egui::FontId::proportional(12.0),
            *color,
        );
    }
    ui.label(format!(
        "z error at unit resolution along the view depth z / near in [1, {:.0}] (log-log).",
        data.alpha
    ));
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::math::{Light, Method, MethodSettings, build_plan};
    use glam::DVec3;

    #[test]
    fn the_data_follows_the_plan_and_the_paper() {
        let mut cam = Camera::look_at(DVec3::ZERO, DVec3::NEG_Z, DVec3::Y);
        cam.near = 1.0;
        cam.far = 100.0;
        let light = Light::from_view_angle(&cam, 0.3, 0.2);
        let s = MethodSettings {
            method: Method::Ssm,
            k: 3,
            ..Default::default()
        };
        let plan = build_plan(&cam, &light, None, &s).expect("plan");
        let d = teaching_data(&plan, &cam);
        assert_eq!(d.regions.len(), plan.subdivisions.len());
        assert_eq!(d.frustum_edges.len(), 12);
        assert!((d.alpha - 100.0).abs() < 1e-9);
        assert!(
            d.regions
                .iter()
                .all(|r| r.polygon.len() >= 3 && r.alpha > 1.0)
        );
        let peak = |i: usize| d.curves[i].points.iter().map(|p| p.1).fold(0.0, f64::max);
        // Uniform: alpha - 1 at the near plane; one warp at n_opt: (alpha - 1) / sqrt(alpha)
        // (Eq. 5); three subdivisions: Eq. 7; the log limit below them all.
        assert!((peak(0) - 99.0).abs() < 1e-9, "{}", peak(0));
        assert!((peak(1) - 99.0 / 10.0).abs() < 1e-6, "{}", peak(1));
        let eq7 = analysis::m_max_z_k(0.0, 100.0, 3, 1.0, 1.0);
        assert!((peak(2) - eq7).abs() < 1e-6 * eq7, "{} vs {eq7}", peak(2));
        assert!(peak(3) < peak(2) && peak(2) < peak(1) && peak(1) < peak(0));
        // The eye is where the side faces meet: inside the far rectangle's projection here.
        let far: Vec<DVec2> = d
            .frustum_edges
            .iter()
            .skip(1)
            .step_by(3)
            .map(|e| e[0])
            .collect();
        let (lo, hi) = far
            .iter()
            .fold((far[0], far[0]), |(a, b), p| (a.min(*p), b.max(*p)));
        assert!(d.eye.cmpge(lo).all() && d.eye.cmple(hi).all());
    }
}
