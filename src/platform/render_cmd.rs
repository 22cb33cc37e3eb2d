//! `ssm render`: one headless frame of a procedural scene to a PNG, with its figures as JSON.

use std::path::PathBuf;

use clap::Args;
use serde::Serialize;

use super::args::{MethodArgs, light_from_angles};
use super::headless::{COLOR_FORMAT, Gpu, Target};
use super::label;
use crate::app::App;
use crate::math::{Fit, MethodSettings, ShadowPlan};
use crate::render::{Pcf, RenderSettings, ViewMode};
use crate::scene::{Scene, SceneKind};
use crate::ui::{AppSettings, CameraMode};

/// Options of `ssm render`.
#[derive(Args, Debug, Clone)]
pub struct RenderArgs {
    /// Method options.
    #[command(flatten)]
    pub method: MethodArgs,
    /// boxes, city, plant, statue or forest.
    #[arg(long, default_value = "boxes")]
    pub scene: SceneKind,
    /// A glTF file (.glb, or .gltf with embedded or neighbouring buffers) instead of --scene;
    /// a ground plane, camera and light are added.
    #[arg(long)]
    pub gltf: Option<PathBuf>,
    /// Scene detail, 0..=10 (plant and statue reach 1M triangles at 10).
    #[arg(long, default_value_t = 0)]
    pub detail: u32,
    /// final, subdivisions, texels, error, atlas or shimmer.
    #[arg(long, default_value = "final")]
    pub view: ViewMode,
    /// Image width in pixels.
    #[arg(long, default_value_t = 512)]
    pub width: u32,
    /// Image height in pixels.
    #[arg(long, default_value_t = 384)]
    pub height: u32,
    /// Angle between light and view direction, degrees (default: the scene's).
    #[arg(long)]
    pub light_view_angle_deg: Option<f64>,
    /// Turn of the light around the view direction, degrees (default: the scene's).
    #[arg(long)]
    pub light_azimuth_deg: Option<f64>,
    /// Position on the scene's camera path in [0, 1) instead of the default camera.
    #[arg(long)]
    pub path_t: Option<f64>,
    /// off, 3x3 or 5x5.
    #[arg(long, default_value = "3x3")]
    pub pcf: Pcf,
    /// Constant bias, texels.
    #[arg(long, default_value_t = 1.0)]
    pub bias_constant: f32,
    /// Slope-scaled bias, texels.
    #[arg(long, default_value_t = 1.0)]
    pub bias_slope: f32,
    /// Normal-offset bias, texels.
    #[arg(long, default_value_t = 1.0)]
    pub bias_normal: f32,
    /// Output PNG.
    #[arg(long)]
    pub out: PathBuf,
    /// Print the frame's figures as JSON.
    #[arg(long)]
    pub json: bool,
    /// Near/far fit: visible (a first frame measures the depth range of the drawn pixels, the
    /// picture is the second) or bounds (the scene bounds only).
    #[arg(long, default_value = "visible")]
    pub fit: Fit,
}

/// One rectangle of the JSON report.
#[derive(Serialize)]
struct RectReport {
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
struct Report {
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
    warnings: Vec<String>,
}

/// Runs `ssm render`: the demo's frame ([`App::frame`]) on the command line's settings.
pub fn run(args: &RenderArgs) -> Result<String, String> {
    let (method, render, fit_visible) = parse(args)?;
    let scene = match &args.gltf {
        Some(path) => crate::scene::gltf_import::load_file(path)?,
        None => Scene::build(args.scene, args.detail),
    };
    let settings = app_settings(args, &scene, method, render)?;
    let gpu = Gpu::new()?;
    let mut app = App::with_scene(&gpu.device, &gpu.queue, COLOR_FORMAT, settings, scene);
    let size = (args.width, args.height);
    let target = Target::new(&gpu.device, size.0, size.1);
    if fit_visible {
        // A first frame measures the depth range of the drawn pixels; the second is planned
        // for it, as the demo's frames are a frame later.
        frame_with(
            &mut app,
            &gpu,
            &target,
            size,
            RenderSettings {
                depth_range: true,
                measure: false,
                ..render
            },
        )?;
    }
    let plan = frame_with(
        &mut app,
        &gpu,
        &target,
        size,
        RenderSettings {
            depth_range: fit_visible,
            ..render
        },
    )?;
    let mut image = target.read(&gpu)?;
    for w in &app.frame_messages {
        eprintln!("warning: {w}");
    }
    match args.view {
        ViewMode::Atlas => label::label_atlas(&mut image, &plan),
        ViewMode::Error => label::error_legend(&mut image),
        _ => {}
    }
    image
        .save(&args.out)
        .map_err(|e| format!("could not write {}: {e}", args.out.display()))?;
    if !args.json {
        return Ok(format!(
            "wrote {} ({} subdivisions, predicted max m {:.3})",
            args.out.display(),
            plan.subdivisions.len(),
            plan.predicted_max_m
        ));
    }
    let report = Report::new(&gpu, &app, args.view, size, &plan);
    serde_json::to_string_pretty(&report).map_err(|e| e.to_string())
}
/// The method settings, the render settings and whether near/far are fitted to the visible
/// depth, validated from the arguments.
fn parse(args: &RenderArgs) -> Result<(MethodSettings, RenderSettings, bool), String> {
    let settings = args.method.settings()?;
    let view = args.view;
    let fit_visible = args.fit == Fit::Visible;
    let render_settings = RenderSettings {
        view,
        // Measure too: the figures go into the JSON report.
        measure: true,
        pcf: args.pcf,
        bias_constant: args.bias_constant,
        bias_slope: args.bias_slope,
        bias_normal: args.bias_normal,
        ..Default::default()
    };
    render_settings.validate()?;
    if !(16..=8192).contains(&args.width) || !(16..=8192).contains(&args.height) {
        return Err(format!(
            "--width and --height must be in 16..=8192 (got {}x{})",
            args.width, args.height
        ));
    }
    if args.detail > 10 {
        return Err(format!("--detail must be in 0..=10 (got {})", args.detail));
    }
    Ok((settings, render_settings, fit_visible))
}

/// The demo's settings for the command line's: the scene's light and camera unless given.
fn app_settings(
    args: &RenderArgs,
    scene: &Scene,
    method: MethodSettings,
    render: RenderSettings,
) -> Result<AppSettings, String> {
    let light_view_angle_deg = args
        .light_view_angle_deg
        .unwrap_or(scene.light_view_angle_deg);
    let light_azimuth_deg = args.light_azimuth_deg.unwrap_or(scene.light_azimuth_deg);
    // Checked on the scene's camera: the angles' ranges do not depend on it.
    light_from_angles(
        &scene.camera.camera(1.0, 1.0),
        light_view_angle_deg,
        light_azimuth_deg,
    )?;
    let (camera, path_t) = match args.path_t {
        Some(t) if !t.is_finite() => return Err(format!("--path-t must be finite (got {t})")),
        Some(t) => (CameraMode::Path, t),
        None => (CameraMode::Orbit, 0.0),
    };
    Ok(AppSettings {
        scene: args.scene,
        detail: args.detail,
        method,
        render,
        light_view_angle_deg,
        light_azimuth_deg,
        camera,
        path_t,
        atlas_window: false,
        ..AppSettings::default()
    })
}

/// One frame of `app` with `render`: its plan, or the frame's messages as the error.
fn frame_with(
    app: &mut App,
    gpu: &Gpu,
    target: &Target,
    size: (u32, u32),
    render: RenderSettings,
) -> Result<ShadowPlan, String> {
    app.settings.render = render;
    app.frame(&gpu.device, &gpu.queue, target.view(), size)
        .ok_or_else(|| app.frame_messages.join("; "))
}

impl Report {
    fn new(gpu: &Gpu, app: &App, view: ViewMode, size: (u32, u32), plan: &ShadowPlan) -> Self {
        let stats = app.stats.clone().unwrap_or_default();
        let f = &app.figures;
        Self {
            adapter: gpu.adapter_name.clone(),
            backend: gpu.backend.clone(),
            scene: app.scene.kind.name(),
            triangles: app.scene.triangle_count(),
            objects: app.scene.objects.len(),
            method: plan.settings.method.name(),
            view: view.name(),
            width: size.0,
            height: size.1,
            atlas: stats.atlas_size,
            light_view_angle_deg: plan.light_view_angle_deg,
            fit: if f.fit.is_some_and(|(_, _, visible)| visible) {
                "visible"
            } else {
                "bounds"
            },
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
            warnings: app.frame_messages.clone(),
        }
    }
}
