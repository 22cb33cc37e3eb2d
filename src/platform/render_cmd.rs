//! `ssm render`: one headless frame of a procedural scene to a PNG, with its figures as JSON.

use super::args::{RenderArgs, ViewArg};
use super::frame_report::FrameReport;
use super::headless::{COLOR_FORMAT, Gpu, Target};
use super::label;
use crate::app::App;
use crate::math::{Fit, MethodSettings, ShadowPlan};
use crate::render::{RenderSettings, ViewMode};
use crate::scene::Scene;

/// Runs `ssm render`: the demo's frame ([`App::frame`]) on the command line's settings.
pub fn run(args: &RenderArgs) -> Result<String, String> {
    let (method, render, fit) = parse(args)?;
    let (depth_range, sample_bounds) = fit.reductions();
    let scene = match &args.gltf {
        Some(path) => crate::scene::gltf_import::load_file(path)?,
        None => Scene::build(args.scene, args.detail),
    };
    let settings = args.app_settings(&scene, method, render)?;
    let gpu = Gpu::new()?;
    let mut app = App::with_scene(&gpu.device, &gpu.queue, COLOR_FORMAT, settings, scene)?;
    let size = (args.width, args.height);
    let target = Target::new(&gpu.device, size.0, size.1);
    // The compare view's other half, drawn into a target of its own.
    let target_b = args
        .compare
        .map(|_| Target::new(&gpu.device, size.0, size.1));
    let targets = (&target, target_b.as_ref());
    // Where near/far are fitted to the visible depth, a first frame measures the depth range
    // of the drawn pixels and the second is planned for it, as the demo's frames are a frame
    // later.
    // The atlas view draws no scene, so no depth buffer to fit to or mark pages from: its probe
    // frames draw the final view.
    let probe = RenderSettings {
        depth_range,
        sample_bounds,
        measure: false,
        view: match render.view {
            ViewMode::Atlas => ViewMode::Final,
            v => v,
        },
        ..render
    };
    // The observer freezes the camera with the depth range measured for it, so it starts after
    // the probe, and shows only the chosen subdivision where one is.
    let observing = std::mem::take(&mut app.settings.observer);
    // A paged plan is drawn a frame after its pages are marked, from samples a frame older
    // (and virtual shadow maps' level scale follows the pool for a few frames more): eight
    // probe frames for it.
    let probes = if method.pages || method.method.always_paged() {
        8
    } else {
        1
    };
    if fit != Fit::Bounds {
        for _ in 0..probes {
            frame_with(&mut app, &gpu, targets, probe)?;
        }
    }
    app.settings.observer = observing;
    app.observer_only = args.subdivision.filter(|_| observing);
    let last = RenderSettings {
        depth_range,
        sample_bounds,
        ..render
    };
    let plan = frame_with(&mut app, &gpu, targets, last)?;
    for w in &app.frame_messages {
        eprintln!("warning: {w}");
    }
    if let Some(note) = gpu.note_line(&app.degraded(false)) {
        eprintln!("{note}");
    }
    gpu.check_errors()?;
    let image = picture(args, &gpu, targets, &app, &plan)?;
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
    let report = FrameReport::new(
        &app,
        &plan,
        (&gpu.adapter_name, &gpu.backend),
        args.view.name(),
    );
    serde_json::to_string_pretty(&report).map_err(|e| e.to_string())
}
/// The method settings, the render settings and the fit, validated from the arguments.
fn parse(args: &RenderArgs) -> Result<(MethodSettings, RenderSettings, Fit), String> {
    let settings = args.method.settings()?;
    let render_settings = RenderSettings {
        view: args.view.scene_view(),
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
    let most = Scene::MAX_DETAIL;
    if args.detail > most {
        return Err(format!(
            "--detail must be in 0..={most} (got {})",
            args.detail
        ));
    }
    Ok((settings, render_settings, args.fit))
}

/// The picture of the frame: the target with its labels, or the teaching page drawn over it.
fn picture(
    args: &RenderArgs,
    gpu: &Gpu,
    (target, target_b): (&Target, Option<&Target>),
    app: &App,
    plan: &ShadowPlan,
) -> Result<image::RgbaImage, String> {
    let mut image = target.read(gpu)?;
    if let Some(tb) = target_b {
        let b = app
            .figures
            .compare
            .as_ref()
            .ok_or("the compared half was not drawn")?;
        let a = app.figures.side(plan.settings.method);
        image = label::compare_halves(&image, &tb.read(gpu)?, (&a, b), true);
        if args.view == ViewArg::Scene(ViewMode::Error) {
            label::error_legend(&mut image);
        }
        return Ok(image);
    }
    match args.view {
        ViewArg::Scene(ViewMode::Atlas) => label::label_atlas(&mut image, plan),
        ViewArg::Scene(ViewMode::Error) => label::error_legend(&mut image),
        ViewArg::Scene(_) => {}
        ViewArg::Observer => {
            if let Some(i) = args.subdivision.filter(|&i| i >= plan.subdivisions.len()) {
                return Err(format!(
                    "--subdivision must be below {} (the plan's subdivisions; got {i})",
                    plan.subdivisions.len()
                ));
            }
        }
        ViewArg::Teach(page) => {
            let data = app.figures.teach.as_ref().ok_or("no teaching data")?;
            let i = args.subdivision.unwrap_or(0);
            if args.subdivision.is_some() && i >= data.regions.len() {
                return Err(format!(
                    "--subdivision must be below {} (the plan's subdivisions)",
                    data.regions.len()
                ));
            }
            image = super::teach_view::render_page(gpu, target, page, i, data)?;
        }
    }
    Ok(image)
}

/// One frame of `app` with `render`: its plan, or the frame's messages as the error.
/// With a second target, the compare view's other half is drawn into it after the frame.
fn frame_with(
    app: &mut App,
    gpu: &Gpu,
    (target, target_b): (&Target, Option<&Target>),
    render: RenderSettings,
) -> Result<ShadowPlan, String> {
    app.settings.render = render;
    let plan = app
        .frame(&gpu.device, &gpu.queue, target.view(), target.size)
        .ok_or_else(|| app.frame_messages.join("; "))?;
    if let Some(tb) = target_b {
        app.frame_compare(&gpu.device, &gpu.queue, tb.view(), tb.size)
            .ok_or_else(|| app.frame_messages.join("; "))?;
    }
    Ok(plan)
}
