//! The stiff cases rendered end to end: far/near to 1e6, the light parallel and anti-parallel
//! to the view, within 1e-7 rad of it, and along a frustum edge, for every method.

use serde::Serialize;

use crate::math::{Camera, Light, Method, MethodSettings, build_plan};
use crate::platform::headless::{Gpu, Target, read_measure_image, render_frame};
use crate::render::{GpuScene, RenderSettings, Renderer};
use crate::scene::{Scene, SceneKind};

/// One stiff case rendered end to end.
#[derive(Clone, Debug, Serialize)]
pub struct StabilityCase {
    /// Name of the case.
    pub name: String,
    /// Method.
    pub method: &'static str,
    /// Every plan number finite, and every error statistic finite.
    pub finite: bool,
    /// Sampled frustum points all select a subdivision that maps them inside its rectangle.
    pub coverage: bool,
    /// The frame is neither one colour nor fully shadowed.
    pub not_blank: bool,
    /// Measured max m.
    pub max_m: f64,
    /// Predicted max m.
    pub predicted_max_m: f64,
}

pub(super) fn stability(gpu: &Gpu, renderer: &mut Renderer) -> Result<Vec<StabilityCase>, String> {
    let scene = Scene::build(SceneKind::Boxes, 0);
    let gs = GpuScene::new(&gpu.device, &gpu.queue, &scene)?;
    let (w, h) = (256u32, 192u32);
    let base = scene
        .camera
        .camera(f64::from(w) / f64::from(h), f64::from(h));
    let mut cases: Vec<(String, Camera, Light)> = Vec::new();
    for ratio in [1e3, 1e4, 1e6] {
        let mut c = base;
        c.near = 0.05;
        c.far = 0.05 * ratio;
        cases.push((
            format!("far/near = {ratio:e}"),
            c,
            Light::from_view_angle(&c, 0.5, 1.0),
        ));
    }
    cases.push((
        "light parallel to view".into(),
        base,
        Light {
            direction: base.forward,
        },
    ));
    cases.push((
        "light anti-parallel to view".into(),
        base,
        Light {
            direction: -base.forward,
        },
    ));
    cases.push((
        "light within 1e-7 rad of the view".into(),
        base,
        Light::from_view_angle(&base, 1e-7, 0.3),
    ));
    let edge = (base.corners_at(1.0)[2] - base.position).normalize();
    cases.push((
        "light along a frustum edge (faces edge-on)".into(),
        base,
        Light { direction: edge },
    ));
    let mut out = Vec::new();
    let target_small = Target::new(&gpu.device, w, h);
    for (name, cam, light) in cases {
        for method in Method::ALL {
            let settings = MethodSettings {
                method,
                k: 3,
                atlas_size: 1024,
                ..Default::default()
            };
            let plan = build_plan(&cam, &light, Some(&scene.bounds), &settings)
                .map_err(|e| e.to_string())?;
            let rs = RenderSettings {
                measure: true,
                ..Default::default()
            };
            let f = render_frame(gpu, renderer, &target_small, &gs, &plan, &cam, &rs)?;
            let e = f.error.unwrap_or_default();
            let finite = plan.is_finite() && e.max_m.is_finite() && e.mean_m.is_finite();
            let coverage = covered(&plan, &cam, &scene);
            let first = *f.image.get_pixel(0, 0);
            let distinct = f.image.pixels().filter(|p| **p != first).count();
            let (_, _, px) = read_measure_image(gpu, renderer)?;
            let lit = px.iter().filter(|p| p.drawn && p.visibility > 0.5).count();
            out.push(StabilityCase {
                name: name.clone(),
                method: method.name(),
                finite,
                coverage,
                not_blank: distinct > (w * h / 20) as usize && lit > 0,
                max_m: e.max_m,
                predicted_max_m: plan.predicted_max_m,
            });
        }
    }
    Ok(out)
}

/// Coverage on a grid of frustum points inside the scene bounds, by the check the coverage
/// tests use ([`crate::math::ShadowPlan::check_point`]).
fn covered(plan: &crate::math::ShadowPlan, cam: &Camera, scene: &Scene) -> bool {
    if plan.subdivisions.is_empty() {
        return true;
    }
    for iz in 0..24 {
        let z = cam.near * (cam.far / cam.near).powf(f64::from(iz) / 23.0);
        for ix in 0..9 {
            for iy in 0..9 {
                let p = cam.point_at(f64::from(ix) / 4.0 - 1.0, f64::from(iy) / 4.0 - 1.0, z);
                if !scene.bounds.contains(p, 0.0) {
                    continue;
                }
                if plan.check_point(p, scene.bounds.diagonal()).is_err() {
                    return false;
                }
            }
        }
    }
    true
}
