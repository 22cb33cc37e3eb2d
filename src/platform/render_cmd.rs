//! `ssm render`: one headless frame of a procedural scene to a PNG, with its figures as JSON.

use std::path::PathBuf;
use std::time::Instant;

use clap::Args;
use serde::Serialize;

use super::args::{MethodArgs, light_from_angles};
use super::headless::{Gpu, Target, render_frame};
use super::label;
use crate::math::{Fit, MethodSettings, ShadowPlan, build_plan, build_plan_visible};
use crate::render::{GpuScene, Pcf, RenderSettings, Renderer, ViewMode};
use crate::scene::{Scene, SceneKind};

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

/// A scene's camera, light and plan for one frame, with the atlas clamped to the device.
pub struct Setup {
    /// The camera.
    pub camera: crate::math::Camera,
    /// The light.
    pub light: crate::math::Light,
    /// The plan.
    pub plan: ShadowPlan,
    /// Microseconds spent building the plan.
    pub plan_us: f64,
    /// Warnings for the user (clamped settings).
    pub warnings: Vec<String>,
}

/// Builds camera, light and plan for `scene` with the given settings, clamping the atlas to
/// `max_atlas` with a warning.
pub fn setup(
    scene: &Scene,
    size: (u32, u32),
    path_t: Option<f64>,
    light_angles: (Option<f64>, Option<f64>),
    mut settings: MethodSettings,
    max_atlas: u32,
) -> Result<Setup, String> {
    let mut warnings = Vec::new();
    if settings.atlas_size > max_atlas {
        warnings.push(format!(
            "atlas {} is larger than the device allows; clamped to {max_atlas}",
            settings.atlas_size
        ));
        settings.atlas_size = max_atlas;
    }
    let pose = match path_t {
        Some(t) if !t.is_finite() => return Err(format!("--path-t must be finite (got {t})")),
        Some(t) => scene.path.sample(t),
        None => scene.camera,
    };
    let camera = pose.camera(f64::from(size.0) / f64::from(size.1), f64::from(size.1));
    let light = light_from_angles(
        &camera,
        light_angles.0.unwrap_or(scene.light_view_angle_deg),
        light_angles.1.unwrap_or(scene.light_azimuth_deg),
    )?;
    let start = Instant::now();
    let plan =
        build_plan(&camera, &light, Some(&scene.bounds), &settings).map_err(|e| e.to_string())?;
    let plan_us = start.elapsed().as_secs_f64() * 1e6;
    Ok(Setup {
        camera,
        light,
        plan,
        plan_us,
        warnings,
    })
}

/// Runs `ssm render`.
pub fn run(args: &RenderArgs) -> Result<String, String> {
    let (settings, render_settings, fit_visible) = parse(args)?;
    let scene = match &args.gltf {
        Some(path) => crate::scene::gltf_import::load_file(path)?,
        None => Scene::build(args.scene, args.detail),
    };
    let gpu = Gpu::new()?;
    let mut renderer = Renderer::new(&gpu.device, &gpu.queue, super::headless::COLOR_FORMAT);
    let size = (args.width, args.height);
    let mut s = setup(
        &scene,
        size,
        args.path_t,
        (args.light_view_angle_deg, args.light_azimuth_deg),
        settings,
        renderer.max_atlas(),
    )?;
    for w in &s.warnings {
        eprintln!("warning: {w}");
    }
    let gpu_scene = GpuScene::new(&gpu.device, &scene);
    let target = Target::new(&gpu.device, size.0, size.1);
    let frames = Frames {
        gpu: &gpu,
        target: &target,
        scene: &gpu_scene,
    };
    let visible = if fit_visible {
        fit_to_visible(&frames, &mut renderer, &scene, &mut s, &render_settings)?
    } else {
        None
    };
    let view = render_settings.view;
    let mut frame = frames.render(&mut renderer, &s, &render_settings)?;
    if view == ViewMode::Atlas {
        label::label_atlas(&mut frame.image, &s.plan);
    }
    if view == ViewMode::Error {
        label::error_legend(&mut frame.image);
    }
    frame
        .image
        .save(&args.out)
        .map_err(|e| format!("could not write {}: {e}", args.out.display()))?;
    if !args.json {
        return Ok(format!(
            "wrote {} ({} subdivisions, predicted max m {:.3})",
            args.out.display(),
            s.plan.subdivisions.len(),
            s.plan.predicted_max_m
        ));
    }
    let report = Report::new(&gpu, &scene, view, size, &s, &frame, visible.is_some());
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

/// What every frame of `ssm render` is drawn with.
struct Frames<'a> {
    gpu: &'a Gpu,
    target: &'a Target,
    scene: &'a GpuScene,
}

impl Frames<'_> {
    fn render(
        &self,
        renderer: &mut Renderer,
        s: &Setup,
        settings: &RenderSettings,
    ) -> Result<super::headless::Frame, String> {
        render_frame(
            self.gpu,
            renderer,
            self.target,
            self.scene,
            &s.plan,
            &s.camera,
            settings,
        )
    }
}

/// Renders a frame for its depth range and rebuilds the plan fitted to it (as the demo does a
/// frame late). Returns the range.
fn fit_to_visible(
    frames: &Frames,
    renderer: &mut Renderer,
    scene: &Scene,
    s: &mut Setup,
    render_settings: &RenderSettings,
) -> Result<Option<(f64, f64)>, String> {
    let probe = RenderSettings {
        depth_range: true,
        measure: false,
        ..*render_settings
    };
    let visible = frames.render(renderer, s, &probe)?.visible_depth;
    let start = Instant::now();
    s.plan = build_plan_visible(
        &s.camera,
        &s.light,
        Some(&scene.bounds),
        visible,
        &s.plan.settings,
    )
    .map_err(|e| e.to_string())?;
    s.plan_us = start.elapsed().as_secs_f64() * 1e6;
    Ok(visible)
}

impl Report {
    fn new(
        gpu: &Gpu,
        scene: &Scene,
        view: ViewMode,
        size: (u32, u32),
        s: &Setup,
        frame: &super::headless::Frame,
        visible: bool,
    ) -> Self {
        Self {
            adapter: gpu.adapter_name.clone(),
            backend: gpu.backend.clone(),
            scene: scene.kind.name(),
            triangles: scene.triangle_count(),
            objects: scene.objects.len(),
            method: s.plan.settings.method.name(),
            view: view.name(),
            width: size.0,
            height: size.1,
            atlas: frame.stats.atlas_size,
            light_view_angle_deg: s.plan.light_view_angle_deg,
            fit: if visible { "visible" } else { "bounds" },
            near: s.plan.near,
            far: s.plan.far,
            subdivisions: s.plan.subdivisions.len(),
            subdivisions_drawn: frame.stats.subdivisions_drawn,
            rects: s
                .plan
                .subdivisions
                .iter()
                .zip(&frame.stats.objects_per_subdivision)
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
            objects_per_subdivision: frame.stats.objects_per_subdivision.clone(),
            overdraw: frame.stats.overdraw,
            predicted_max_m: s.plan.predicted_max_m,
            predicted_max_m_paper: s.plan.predicted_max_m_paper,
            choice: s.plan.choice.clone(),
            shadow_ms: frame.pass_times.map(|t| t.shadow_ms),
            main_ms: frame.pass_times.map(|t| t.main_ms),
            frame_ms: frame.frame_ms,
            error: frame.error,
            plan_us: s.plan_us,
            warnings: s.warnings.clone(),
        }
    }
}
