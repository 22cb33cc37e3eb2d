//! The figures of one frame of [`App`] as `ssm render --json` writes them.

use serde::Serialize;

use crate::app::App;
use crate::math::ShadowPlan;

/// One rectangle of the JSON report.
#[derive(Serialize)]
pub struct RectReport {
    label: String,
    x: u32,
    y: u32,
    w: u32,
    h: u32,
    predicted_max_m: f64,
    predicted_max_m_paper: f64,
    objects: u32,
}

/// The JSON report of `ssm render --json`.
#[derive(Serialize)]
pub struct FrameReport {
    adapter: String,
    backend: String,
    scene: &'static str,
    triangles: usize,
    objects: usize,
    method: &'static str,
    view: &'static str,
    width: u32,
    height: u32,
    atlas: u32,
    light_view_angle_deg: f64,
    fit: &'static str,
    near: f64,
    far: f64,
    subdivisions: usize,
    subdivisions_drawn: usize,
    rects: Vec<RectReport>,
    objects_per_subdivision: Vec<u32>,
    overdraw: f64,
    predicted_max_m: f64,
    predicted_max_m_paper: f64,
    choice: crate::math::PlanChoice,
    shadow_ms: Option<f64>,
    main_ms: Option<f64>,
    frame_ms: f64,
    error: Option<crate::render::error::ErrorStats>,
    plan_us: f64,
    /// Draw calls of the shadow and the main pass.
    draws: (u32, u32),
    /// Bytes of GPU memory held: the scene's buffers and the renderer's.
    gpu_bytes: (u64, u64),
    /// What the frame left out (`render::LeftOut`).
    left_out: crate::render::LeftOut,
    warnings: Vec<String>,
    /// The compare view's other half (`--compare`), where drawn.
    compare: Option<CompareReport>,
    /// A paged plan's pages (absent where the plan is not paged).
    #[serde(skip_serializing_if = "Option::is_none")]
    pages: Option<PagesReport>,
}

/// A paged plan's pages in the JSON report.
#[derive(Serialize)]
pub struct PagesReport {
    grid: u32,
    pages: usize,
    asked: usize,
    dropped: usize,
    pool_use: f64,
    target_m: f64,
    table_bytes: usize,
    /// Virtual shadow maps: the level scale the pool allowed.
    vsm_scale: Option<f64>,
}

/// The compare view's other half in the JSON report.
#[derive(Serialize)]
pub struct CompareReport {
    method: &'static str,
    atlas: u32,
    subdivisions: usize,
    predicted_max_m: f64,
    plan_us: f64,
    /// CPU time of its frame with the wait for the GPU, ms.
    frame_ms: f64,
    /// Its shadow + main pass GPU time, ms, where the device has timestamps.
    gpu_ms: Option<f64>,
    error: Option<crate::render::error::ErrorStats>,
}

impl FrameReport {
    /// The report of `app`'s last frame, planned as `plan`, on the adapter and backend named,
    /// drawn as `view` (a scene view or a teaching page).
    pub fn new(app: &App, plan: &ShadowPlan, adapter: (&str, &str), view: &'static str) -> Self {
        let stats = app.stats.clone().unwrap_or_default();
        let stats_size = app.last_size();
        let f = &app.figures;
        Self {
            adapter: adapter.0.to_string(),
            backend: adapter.1.to_string(),
            scene: app.scene.kind.name(),
            triangles: app.scene.triangle_count(),
            objects: app.scene.objects.len(),
            method: plan.settings.method.name(),
            view,
            width: stats_size.0,
            height: stats_size.1,
            atlas: stats.atlas_size,
            light_view_angle_deg: plan.light_view_angle_deg,
            fit: f.fit.map_or("bounds", |(_, _, fit)| fit.name()),
            near: plan.near,
            far: plan.far,
            subdivisions: plan.subdivisions.len(),
            subdivisions_drawn: stats.subdivisions_drawn,
            rects: plan
                .subdivisions
                .iter()
                .zip(&stats.objects_per_subdivision)
                .map(|(sub, &objects)| RectReport {
                    label: sub.region.label(),
                    x: sub.rect.x,
                    y: sub.rect.y,
                    w: sub.rect.w,
                    h: sub.rect.h,
                    predicted_max_m: sub.predicted.m_max,
                    predicted_max_m_paper: sub.predicted.m_max_paper,
                    objects,
                })
                .collect(),
            overdraw: stats.overdraw,
            objects_per_subdivision: stats.objects_per_subdivision,
            predicted_max_m: plan.predicted_max_m,
            predicted_max_m_paper: plan.predicted_max_m_paper,
            choice: plan.choice.clone(),
            shadow_ms: f.pass_ms.map(|t| t.0),
            main_ms: f.pass_ms.map(|t| t.1),
            frame_ms: f.frame_ms,
            error: app.error_stats(),
            plan_us: f.plan_us,
            draws: stats.draws,
            gpu_bytes: app.gpu_bytes(),
            left_out: stats.left_out,
            warnings: app.frame_messages.clone(),
            compare: f.compare.as_ref().map(|c| CompareReport {
                method: c.method,
                atlas: c.atlas,
                subdivisions: c.subdivisions,
                predicted_max_m: c.predicted_max_m,
                plan_us: c.plan_us,
                frame_ms: c.cpu_ms,
                gpu_ms: c.gpu_ms,
                error: app.compare_error_stats(),
            }),
            pages: plan.pages.as_ref().map(|p| PagesReport {
                grid: p.grid,
                pages: p.pages.len(),
                asked: p.asked,
                dropped: p.dropped,
                pool_use: p.pool_use(),
                target_m: p.target_m,
                table_bytes: p.table_bytes(),
                vsm_scale: plan
                    .settings
                    .method
                    .always_paged()
                    .then_some(plan.settings.vsm_scale),
            }),
        }
    }
}
