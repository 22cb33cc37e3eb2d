//! What the teaching window draws, computed from a plan by plain functions (tested natively),
//! and its pages: shared by the drawing (`teach`), the plots (`curves`) and the tour (`steps`).

use glam::{DMat3, DVec2, DVec3};

use crate::math::error::analysis;
use crate::math::{Camera, ShadowPlan};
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
    /// Light plane `(x, y, 1)` to homogeneous atlas texel coordinates (x right, y down): the
    /// subdivision's warp seen in the light plane, where it is a projective map.
    pub light_to_texel: DMat3,
    /// Its atlas rectangle: x, y, width, height in texels.
    pub rect: [u32; 4],
    /// The predicted maximum m (the texel's largest extent over the pixel width).
    pub predicted_m: f64,
    /// The maximum m measured on the GPU over the pixels shaded with it, where the frame was
    /// measured and it shaded any (filled by the app after the frame; in the browser a few
    /// frames late).
    pub measured_m: Option<f64>,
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
    /// The plan's `k`.
    pub k: u32,
    /// The measured storage factor of the frame (texels per pixel for max m <= 1), where m
    /// is measured.
    pub storage: Option<f64>,
    /// The other method predicted lowest on this frame ([`super::LiveFigures::best_other`]),
    /// for the tour's last step.
    pub best_other: Option<crate::math::Method>,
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
    let world_from_light = plan.light_from_world.inverse();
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
            light_to_texel: light_to_texel(s, &world_from_light, plan.atlas_size),
            rect: [s.rect.x, s.rect.y, s.rect.w, s.rect.h],
            predicted_m: s.predicted.m_max,
            measured_m: None,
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
        best_other: None,
        frustum_edges,
        eye: to_light(camera.position),
        regions,
        alpha,
        curves,
        k,
        storage: None,
    }
}

/// Subdivision `s`'s map from the light plane `(x, y, 1)` (at light depth 0: a directional
/// light's texel does not depend on the depth along it) to homogeneous atlas texels: the clip
/// matrix's x, y and w rows on the light plane, then `tx = (x/w + 1) R/2`, `ty = (1 - y/w) R/2`.
pub fn light_to_texel(
    s: &crate::math::Subdivision,
    world_from_light: &glam::DMat4,
    atlas: u32,
) -> DMat3 {
    let m = s.clip_from_world * *world_from_light;
    // Columns of the light plane's (x, y, 1): the clip of (1,0,0,0), (0,1,0,0), (0,0,0,1).
    let cols = [m.x_axis, m.y_axis, m.w_axis];
    let clip_xyw = DMat3::from_cols(
        DVec3::new(cols[0].x, cols[0].y, cols[0].w),
        DVec3::new(cols[1].x, cols[1].y, cols[1].w),
        DVec3::new(cols[2].x, cols[2].y, cols[2].w),
    );
    let half = 0.5 * f64::from(atlas);
    let to_texel = DMat3::from_cols(
        DVec3::new(half, 0.0, 0.0),
        DVec3::new(0.0, -half, 0.0),
        DVec3::new(half, half, 1.0),
    );
    to_texel * clip_xyw
}

/// The height a page's caption takes, wrapped at the page's width, with the spacing above it.
pub(super) fn caption_height(ui: &egui::Ui, text: &str) -> f32 {
    let font = egui::TextStyle::Body.resolve(ui.style());
    let galley = ui.painter().layout(
        text.to_string(),
        font,
        egui::Color32::WHITE,
        ui.available_width(),
    );
    galley.size().y + ui.spacing().item_spacing.y + 2.0
}

/// A homogeneous map applied to a point.
pub(super) fn project(h: &DMat3, p: DVec2) -> DVec2 {
    let q = *h * p.extend(1.0);
    DVec2::new(q.x / q.z, q.y / q.z)
}

/// Which page of the teaching window is shown.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum Page {
    /// The light's view of the frustum and the regions.
    #[default]
    LightView,
    /// One subdivision in canonical space.
    Canonical,
    /// The same subdivision after its warp, with its texel grid.
    Warped,
    /// The paper's error curves.
    Curves,
}

impl Page {
    /// Every page, in tab order.
    pub const ALL: [Page; 4] = [Page::LightView, Page::Canonical, Page::Warped, Page::Curves];

    /// The page of a name (`light`, `canonical`, `curves`), or a one-line error listing them.
    pub fn parse(s: &str) -> Result<Self, String> {
        crate::math::parse_name(s, &Self::ALL, Self::name, "teaching page")
    }

    /// The name in the URL (`page=`).
    pub fn name(self) -> &'static str {
        match self {
            Page::LightView => "light",
            Page::Canonical => "canonical",
            Page::Warped => "warped",
            Page::Curves => "curves",
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::math::{Light, Method, MethodSettings, build_plan};

    #[test]
    fn each_region_maps_into_its_rectangle_through_its_warp() {
        let mut cam = Camera::look_at(DVec3::ZERO, DVec3::NEG_Z, DVec3::Y);
        cam.near = 1.0;
        cam.far = 300.0;
        let bounds =
            crate::math::Aabb::new(DVec3::new(-80.0, -5.0, -300.0), DVec3::new(80.0, 0.0, 0.0));
        for (method, angle) in [
            (Method::Ssm, 0.3),
            (Method::Ssm, 1.2),
            (Method::Lispsm, 0.5),
            (Method::Cascades, 0.4),
        ] {
            let light = Light::from_view_angle(&cam, angle, 0.2);
            let s = MethodSettings {
                method,
                k: 3,
                adaptive: false,
                ..Default::default()
            };
            let plan = build_plan(&cam, &light, Some(&bounds), &s).expect("plan");
            let data = teaching_data(&plan, &cam);
            assert_eq!(data.regions.len(), plan.subdivisions.len());
            for (r, sub) in data.regions.iter().zip(&plan.subdivisions) {
                let [x, y, w, h] = r.rect.map(f64::from);
                let tol = 1e-3 * w.max(h);
                for q in &r.polygon {
                    let t = project(&r.light_to_texel, *q);
                    assert!(
                        t.x >= x - tol
                            && t.x <= x + w + tol
                            && t.y >= y - tol
                            && t.y <= y + h + tol,
                        "{method:?} {}: {q} maps to {t}, outside {:?}",
                        r.label,
                        r.rect
                    );
                }
                // The same as the plan's own atlas coordinates of a world point over it.
                let q = r.polygon[0];
                let p = plan
                    .light_from_world
                    .inverse()
                    .transform_point3(q.extend(7.0));
                let i = plan
                    .subdivisions
                    .iter()
                    .position(|s2| std::ptr::eq(s2, sub))
                    .unwrap_or(0);
                let (texel, _) = plan.atlas_coords(i, p);
                assert!(
                    (texel - project(&r.light_to_texel, q)).length() < tol,
                    "{texel}"
                );
            }
        }
    }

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
