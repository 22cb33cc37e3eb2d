//! The teaching window: what the plan does, drawn as the paper draws it.
//!
//! - **Light's view**: the view frustum projected on the light plane (its near and far
//!   rectangles and side edges), the eye, and every subdivision's receiver region in its colour:
//!   the faces that face the light tile the frustum's silhouette (see `src/math/ssm.rs`).
//! - **Canonical space**: one subdivision as the paper's 2D frustum `|x| <= z`, `z` in
//!   `[1, alpha_k]`, with its warp: the centre of projection at `z = 1 - n`, the warp frustum
//!   through the far corners, and the iso-`s` lines (texel rows) the warp spaces out.
//! - **Shadow-map space**: the same subdivision after its warp: its rectangle of the atlas
//!   with the texel grid (even there), beside the same grid lines drawn back in the light plane,
//!   where the warp spaces them unevenly (a projective map: lines stay lines).
//! - **Error curves**: the z error along the view depth (Eq. 2-7 at unit resolution) for a
//!   uniform map, one warp at the optimum (LiSPSM), and `k` face subdivisions, with the
//!   logarithmic limit, for the plan's far/near ratio.
//!
//! The data is computed by plain functions (tested natively); the drawing is egui's painter.

use glam::DVec2;

use super::settings::AppSettings;
pub use super::teach_data::{
    Curve, Page, RegionSketch, TeachingData, light_to_texel, teaching_data,
};
use super::teach_data::{caption_height, project};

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

/// The teaching window: the guided tour ([`super::steps`]), the page tabs and the page.
/// `settings` (its page, and what the tour sets) and `selected` (the subdivision of the
/// canonical and shadow-map pages) persist in the caller.
pub fn teaching_window(
    ctx: &egui::Context,
    open: &mut bool,
    settings: &mut AppSettings,
    selected: &mut usize,
    data: &TeachingData,
) {
    egui::Window::new("How the plan works")
        .open(open)
        .default_pos([ctx.content_rect().center().x - 200.0, 40.0])
        .default_size([440.0, 440.0])
        .resizable(true)
        .show(ctx, |ui| {
            super::steps::tour(ui, settings, data.best_other);
            let page = &mut settings.teach_page;
            ui.horizontal(|ui| {
                ui.selectable_value(page, Page::LightView, "light's view");
                ui.selectable_value(page, Page::Canonical, "canonical space");
                ui.selectable_value(page, Page::Warped, "shadow-map space");
                ui.selectable_value(page, Page::Curves, "error curves");
            });
            let size = egui::vec2(
                ui.available_width().max(200.0),
                (ui.available_height() - 24.0).max(200.0),
            );
            page_view(ui, settings.teach_page, selected, data, size);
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
        Page::Warped => warped(ui, size, selected, data),
        Page::Curves => super::curves::curves_page(ui, size, data),
    }
}

/// The subdivision picker of the canonical and shadow-map pages, and the region picked;
/// `None` (said on the page) where the plan has none.
fn pick_subdivision<'a>(
    ui: &mut egui::Ui,
    selected: &mut usize,
    data: &'a TeachingData,
) -> Option<&'a RegionSketch> {
    if data.regions.is_empty() {
        ui.label("No subdivisions this frame.");
        return None;
    }
    *selected = (*selected).min(data.regions.len() - 1);
    egui::ComboBox::from_label("subdivision")
        .selected_text(data.regions[*selected].label.clone())
        .show_ui(ui, |ui| {
            for (i, r) in data.regions.iter().enumerate() {
                ui.selectable_value(selected, i, r.label.clone());
            }
        });
    data.regions.get(*selected)
}

/// The shadow-map space page: the selected subdivision's rectangle with its texel grid (right)
/// and the same grid lines in the light plane over its receivers (left).
fn warped(ui: &mut egui::Ui, size: egui::Vec2, selected: &mut usize, data: &TeachingData) {
    let Some(r) = pick_subdivision(ui, selected, data) else {
        return;
    };
    let Some(back) = r.light_to_texel.try_inverse() else {
        ui.label("This subdivision's warp is singular.");
        return;
    };
    let [x0, y0, w, h] = r.rect.map(f64::from);
    // About 16 grid lines across the rectangle's longer side, whole texels apart.
    let step = (w.max(h) / 16.0).ceil().max(1.0);
    let caption = format!(
        "Shadow-map space: {} after its warp. Right, its {}x{} rectangle of the atlas with a line every {step} texels, evenly spaced; left, the same lines over its receivers in the light plane, spaced by the warp's ds/dz (Eq. 1): dense near the eye, where pixels are small, so the error of Eq. 2 stays even.",
        r.label, r.rect[2], r.rect[3]
    );
    let size = size - egui::vec2(0.0, 24.0 + caption_height(ui, &caption));
    let (rect, _) = ui.allocate_exact_size(size, egui::Sense::hover());
    let painter = ui.painter_at(rect);
    painter.rect_filled(rect, 0.0, egui::Color32::from_gray(24));
    let (left, right) = rect.shrink(6.0).split_left_right_at_fraction(0.5);
    let lines: Vec<[DVec2; 2]> = (0..)
        .map(|i| x0 + f64::from(i) * step)
        .take_while(|x| *x <= x0 + w)
        .map(|x| [DVec2::new(x, y0), DVec2::new(x, y0 + h)])
        .chain(
            (0..)
                .map(|i| y0 + f64::from(i) * step)
                .take_while(|y| *y <= y0 + h)
                .map(|y| [DVec2::new(x0, y), DVec2::new(x0 + w, y)]),
        )
        .collect();
    let grid = egui::Stroke::new(1.0, egui::Color32::from_gray(120));
    let outline = egui::Stroke::new(1.5, color32(r.color, 1.0));
    // Right: texel space (y down on screen as in the atlas), the grid even.
    let flip = |p: DVec2| DVec2::new(p.x, -p.y);
    let texel_map = fit(
        flip(DVec2::new(x0, y0 + h)),
        flip(DVec2::new(x0 + w, y0)),
        right,
    );
    let tmap = |p: DVec2| texel_map(flip(p));
    for [a, b] in &lines {
        painter.line_segment([tmap(*a), tmap(*b)], grid);
    }
    // The rectangle's border (its last grid cells may be narrower than a step).
    let border =
        egui::Rect::from_two_pos(tmap(DVec2::new(x0, y0)), tmap(DVec2::new(x0 + w, y0 + h)));
    painter.rect_stroke(
        border,
        0.0,
        egui::Stroke::new(1.0, egui::Color32::from_gray(200)),
        egui::StrokeKind::Middle,
    );
    let poly: Vec<egui::Pos2> = r
        .polygon
        .iter()
        .map(|q| tmap(project(&r.light_to_texel, *q)))
        .collect();
    painter.add(egui::Shape::closed_line(poly, outline));
    // Left: the light plane around the region, the same lines drawn back (a projective map
    // keeps lines straight, so their ends suffice).
    let (lo, hi) = r.polygon.iter().fold(
        (DVec2::splat(f64::INFINITY), DVec2::splat(f64::NEG_INFINITY)),
        |(lo, hi), p| (lo.min(*p), hi.max(*p)),
    );
    let pad = 0.08 * (hi - lo);
    let light_map = fit(lo - pad, hi + pad, left);
    let lpainter = painter.with_clip_rect(left);
    for [a, b] in &lines {
        lpainter.line_segment(
            [light_map(project(&back, *a)), light_map(project(&back, *b))],
            grid,
        );
    }
    let poly: Vec<egui::Pos2> = r.polygon.iter().map(|q| light_map(*q)).collect();
    lpainter.add(egui::Shape::closed_line(poly, outline));
    if rect.contains(light_map(data.eye)) {
        lpainter.circle_filled(light_map(data.eye), 3.0, egui::Color32::YELLOW);
    }
    ui.label(caption);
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
    let caption = format!(
        "Frustum subdivision (Sec. 4): seen along the light, the side faces of the view frustum (grey) that face the light tile its silhouette, and over each face the texel spacing grows steadily away from the eye (yellow). Face subdivision splits each face along its depth; every coloured region is one subdivision's receivers, with its own warp and atlas rectangle. {}",
        if log {
            "Distances from the eye on a log scale, so the near subdivisions get room."
        } else {
            "To scale."
        }
    );
    let size = size - egui::vec2(0.0, 22.0 + caption_height(ui, &caption));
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
    let mut labels = Vec::new();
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
        let galley = painter.layout_no_wrap(
            r.label.clone(),
            egui::FontId::monospace(11.0),
            egui::Color32::WHITE,
        );
        labels.push((c.to_pos2(), galley));
    }
    // Labels of regions thin in angle would sit on each other: each moves to the nearest free
    // place around its centre, or is left out.
    let wanted: Vec<(egui::Pos2, egui::Vec2)> =
        labels.iter().map(|(c, g)| (*c, g.size())).collect();
    for ((_, galley), at) in labels.into_iter().zip(place_labels(&wanted)) {
        if let Some(at) = at {
            painter.galley(at, galley, egui::Color32::WHITE);
        }
    }
    for edge in &data.frustum_edges {
        let pts: Vec<egui::Pos2> = densified(edge, false).iter().map(|p| map(*p)).collect();
        painter.add(egui::Shape::line(
            pts,
            egui::Stroke::new(1.0, egui::Color32::from_gray(200)),
        ));
    }
    painter.circle_filled(map(data.eye), 3.0, egui::Color32::YELLOW);
    ui.label(caption);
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
    let Some(r) = pick_subdivision(ui, selected, data) else {
        return;
    };
    let alpha = r.alpha.max(1.0 + 1e-6);
    let n = r.n;
    let caption = match n {
        Some(n) => format!(
            "One subdivision in the paper's canonical frustum |x| <= z, z in [1, alpha_k = {alpha:.2}] (Sec. 3). Its perspective warp puts the centre of projection at z = 1 - n = {:.2} (n = {n:.2}, from xi by Eq. 4); the lines are texel rows, every 10%, spaced by ds/dz (Eq. 1) so the error m of Eq. 2-3 is spread along the depth.",
            1.0 - n
        ),
        None => format!(
            "One subdivision in the paper's canonical frustum |x| <= z, z in [1, alpha_k = {alpha:.2}] (Sec. 3), mapped without a warp (n infinite, a uniform map): the texel rows are evenly spaced, and the error of Eq. 2-3 falls as 1/z away from the eye."
        ),
    };
    let room = 24.0 + caption_height(ui, &caption);
    let (rect, _) = ui.allocate_exact_size(size - egui::vec2(0.0, room), egui::Sense::hover());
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
    ui.label(caption);
}

/// Top-left corners for labels of the given sizes centred at the given points, none
/// overlapping another: each label keeps its place if free, else takes the nearest free one of
/// a few steps above and below (by its height), else is left out (`None`).
pub fn place_labels(wanted: &[(egui::Pos2, egui::Vec2)]) -> Vec<Option<egui::Pos2>> {
    let mut placed: Vec<egui::Rect> = Vec::new();
    wanted
        .iter()
        .map(|&(centre, size)| {
            let steps = [0.0, 1.0, -1.0, 2.0, -2.0, 3.0, -3.0];
            let free = steps.iter().find_map(|&k| {
                let c = centre + egui::vec2(0.0, k * (size.y + 1.0));
                let r = egui::Rect::from_center_size(c, size);
                placed.iter().all(|p| !p.intersects(r)).then_some(r)
            })?;
            placed.push(free);
            Some(free.min)
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn labels_at_one_place_are_stacked_without_overlap_or_left_out() {
        let size = egui::vec2(30.0, 12.0);
        let at = egui::pos2(100.0, 100.0);
        let wanted = vec![(at, size); 9];
        let placed = place_labels(&wanted);
        // The first keeps its place; seven fit around it; the rest are left out.
        assert_eq!(placed[0], Some(egui::Rect::from_center_size(at, size).min));
        assert_eq!(placed.iter().flatten().count(), 7);
        let rects: Vec<egui::Rect> = placed
            .iter()
            .flatten()
            .map(|p| egui::Rect::from_min_size(*p, size))
            .collect();
        for (i, a) in rects.iter().enumerate() {
            for b in &rects[i + 1..] {
                assert!(!a.intersects(*b), "{a:?} overlaps {b:?}");
            }
        }
        // Far-apart labels stay where they are.
        let apart = place_labels(&[(at, size), (egui::pos2(300.0, 300.0), size)]);
        assert_eq!(
            apart[1],
            Some(egui::Rect::from_center_size(egui::pos2(300.0, 300.0), size).min)
        );
    }
}
