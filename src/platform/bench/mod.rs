//! `ssm bench`: error against run time for every method, with a ray-cast ground truth, and the
//! stiff cases rendered end to end. Writes `bench.json`, `bench.md` and plots into `--out`.
//!
//! Per configuration: the plan (CPU time), `frames` timed frames after `warmup` (GPU pass times
//! from timestamps, CPU frame time: median, min, max), one measured frame (the GPU error
//! statistics), and the misclassification rate against exact ray-cast shadows at every pixel.

pub mod motion;
pub mod plots;
pub mod record;
mod sweep;

use std::path::PathBuf;
use std::time::Instant;

use clap::Args;
use serde::Serialize;

use super::headless::{Gpu, Target, read_measure_image, render_frame};
use crate::math::{
    Camera, Fit, Light, Method, MethodSettings, ShadowPlan, build_plan, build_plan_visible,
};
use crate::render::{GpuScene, RenderSettings, Renderer};
use crate::scene::raycast::Raycaster;
use crate::scene::{Scene, SceneKind};
pub use record::Record;
use sweep::{Sweep, median, parse_list, range, sweep};

/// Options of `ssm bench`.
#[derive(Args, Debug, Clone)]
pub struct BenchArgs {
    /// A small sweep that finishes in well under 3 minutes on 2 cores (used by the tests).
    #[arg(long)]
    pub quick: bool,
    /// Output directory.
    #[arg(long, default_value = "bench-out")]
    pub out: PathBuf,
    /// Only these scenes (comma-separated), e.g. city,forest.
    #[arg(long)]
    pub scenes: Option<String>,
    /// Only these light-view angles in degrees (comma-separated).
    #[arg(long)]
    pub angles: Option<String>,
    /// Only these atlas sizes (comma-separated).
    #[arg(long)]
    pub atlases: Option<String>,
    /// Near/far fit of every method's plan: visible (to the depth range of the pixels drawn,
    /// within the scene bounds) or bounds (to the scene bounds only).
    #[arg(long, default_value = "visible")]
    pub fit: Fit,
    /// Sweep this glTF file (with a ground plane, camera and light added) instead of the
    /// procedural scenes.
    #[arg(long)]
    pub gltf: Option<PathBuf>,
    /// Shimmer in motion instead of the still-frame sweep: every scene's camera path and a
    /// turning light, every method and its stable variant; writes motion.json, motion.png and
    /// the motion section of bench.md (see `motion`).
    #[arg(long)]
    pub motion: bool,
}

/// What the ray-cast ground truth says of the last measured frame (see [`misclassified`]).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct GroundTruth {
    /// Fraction of the lit-facing pixels whose shadow-map visibility (< 0.5 = shadowed)
    /// differs from exact ray casting.
    pub misclassified: f64,
    /// Fraction of the drawn pixels whose ray-cast surface point the plan does not shadow
    /// correctly ([`crate::math::ShadowPlan::check_point`]: no subdivision, two, or outside
    /// its rectangle or depth range); 0 for a sound plan.
    pub uncovered: f64,
    /// The first such failure, for the report.
    pub first_uncovered: Option<String>,
}

/// The ground truth of the last measured frame, drawn with `plan`: every pixel's surface ray
/// cast from the eye, checked against the plan's coverage and, where it faces the light, its
/// shadow ray against the map's class. `scale` is the ray offset's length scale (world
/// units); the coverage check's is `scene_size`.
#[allow(clippy::too_many_arguments)]
pub fn misclassified(
    gpu: &Gpu,
    renderer: &Renderer,
    rc: &Raycaster,
    cam: &Camera,
    light: &Light,
    plan: &ShadowPlan,
    scale: f64,
    scene_size: f64,
) -> Result<GroundTruth, String> {
    let (w, h, px) = read_measure_image(gpu, renderer)?;
    let (mut wrong, mut total) = (0usize, 0usize);
    let (mut uncovered, mut hits) = (0usize, 0usize);
    let mut first_uncovered = None;
    for y in 0..h {
        for x in 0..w {
            let s = px[(y * w + x) as usize];
            if !s.drawn {
                continue;
            }
            let nx = 2.0 * (f64::from(x) + 0.5) / f64::from(w) - 1.0;
            let ny = 1.0 - 2.0 * (f64::from(y) + 0.5) / f64::from(h);
            let dir = (cam.point_at(nx, ny, 1.0) - cam.position).normalize();
            let Some(hit) = rc.primary(cam.position, dir) else {
                continue;
            };
            hits += 1;
            if let Err(e) = plan.check_point(hit.position, scene_size) {
                uncovered += 1;
                first_uncovered.get_or_insert(e);
            }
            if hit.normal.dot(-light.direction) <= 0.05 {
                continue;
            }
            total += 1;
            wrong += usize::from(
                (s.visibility < 0.5)
                    != rc.shadowed(hit.position, hit.normal, light.direction, scale),
            );
        }
    }
    let fraction = |n: usize, of: usize| if of == 0 { 0.0 } else { n as f64 / of as f64 };
    Ok(GroundTruth {
        misclassified: fraction(wrong, total),
        uncovered: fraction(uncovered, hits),
        first_uncovered,
    })
}

/// Runs the bench and writes its outputs. Returns a one-line summary.
pub fn run(args: &BenchArgs) -> Result<String, String> {
    if args.motion {
        let only = parse_list::<SceneKind>("scenes", &args.scenes)?;
        return motion::run(args.quick, only, &args.out);
    }
    let start = Instant::now();
    let mut sw = sweep(args.quick);
    if let Some(v) = parse_list::<SceneKind>("scenes", &args.scenes)? {
        sw.scenes = v;
    }
    if let Some(v) = parse_list::<f64>("angles", &args.angles)? {
        if v.iter().any(|a| !(0.0..=180.0).contains(a)) {
            return Err("--angles must be in [0, 180]".into());
        }
        sw.angles = v;
    }
    if let Some(v) = parse_list::<u32>("atlases", &args.atlases)? {
        if v.iter()
            .any(|a| !(MethodSettings::MIN_ATLAS..=MethodSettings::MAX_ATLAS).contains(a))
        {
            return Err("--atlases must be in 64..=16384".into());
        }
        sw.atlases = v;
    }
    sw.fit_visible = args.fit == Fit::Visible;
    // The scenes first: a broken glTF is reported before anything is created.
    let scenes: Vec<Scene> = match &args.gltf {
        Some(path) => vec![crate::scene::gltf_import::load_file(path)?],
        None => sw.scenes.iter().map(|&k| Scene::build(k, 0)).collect(),
    };
    std::fs::create_dir_all(&args.out).map_err(|e| format!("{}: {e}", args.out.display()))?;
    let gpu = Gpu::new()?;
    let mut renderer = Renderer::new(&gpu.device, &gpu.queue, super::headless::COLOR_FORMAT);
    let target = Target::new(&gpu.device, sw.size.0, sw.size.1);
    let mut records = Vec::new();
    for scene in &scenes {
        let gpu_scene = GpuScene::new(&gpu.device, scene);
        let rc = Raycaster::new(scene);
        let scale = scene.bounds.diagonal() * 1e-3;
        let cam = scene.camera.camera(
            f64::from(sw.size.0) / f64::from(sw.size.1),
            f64::from(sw.size.1),
        );
        // The depth buffer does not depend on the shadow method: one range per camera.
        let visible = if sw.fit_visible {
            let plan = build_plan(
                &cam,
                &scene.default_light(&cam),
                Some(&scene.bounds),
                &MethodSettings::default(),
            )
            .map_err(|e| e.to_string())?;
            let rs = RenderSettings {
                depth_range: true,
                ..Default::default()
            };
            render_frame(&gpu, &mut renderer, &target, &gpu_scene, &plan, &cam, &rs)?.visible_depth
        } else {
            None
        };
        for &angle in &sw.angles {
            let light = Light::from_view_angle(
                &cam,
                angle.to_radians(),
                scene.light_azimuth_deg.to_radians(),
            );
            for &atlas in &sw.atlases {
                for mc in &sw.methods {
                    let settings = MethodSettings {
                        method: mc.method,
                        k: mc.k,
                        xi: mc.xi,
                        lambda: mc.lambda,
                        tsm_focus: mc.tsm_focus,
                        atlas_size: atlas.min(renderer.max_atlas()),
                        ..Default::default()
                    };
                    let mut record = measure_one(
                        &gpu,
                        &mut renderer,
                        &target,
                        scene,
                        &gpu_scene,
                        &rc,
                        scale,
                        &cam,
                        &light,
                        visible,
                        angle,
                        settings,
                        &sw,
                    )?;
                    record.default = mc.default;
                    records.push(record);
                }
            }
        }
    }
    let stability = stability(&gpu, &mut renderer)?;
    let json = serde_json::to_string_pretty(&records).map_err(|e| e.to_string())?;
    std::fs::write(args.out.join("bench.json"), json).map_err(|e| e.to_string())?;
    let md = report(
        &records,
        &stability,
        &sw,
        &gpu.adapter_name,
        start.elapsed().as_secs_f64(),
    );
    std::fs::write(args.out.join("bench.md"), md).map_err(|e| e.to_string())?;
    plots::write_all(&args.out, &records).map_err(|e| format!("plots: {e}"))?;
    Ok(format!(
        "{} configurations in {:.1} s; wrote {}",
        records.len(),
        start.elapsed().as_secs_f64(),
        args.out.display()
    ))
}

#[allow(clippy::too_many_arguments)]
fn measure_one(
    gpu: &Gpu,
    renderer: &mut Renderer,
    target: &Target,
    scene: &Scene,
    gpu_scene: &GpuScene,
    rc: &Raycaster,
    scale: f64,
    cam: &Camera,
    light: &Light,
    visible: Option<(f64, f64)>,
    angle: f64,
    settings: MethodSettings,
    sw: &Sweep,
) -> Result<Record, String> {
    let mut plan_us = Vec::new();
    let mut plan = None;
    for _ in 0..sw.frames.max(1) {
        let t = Instant::now();
        plan = Some(
            build_plan_visible(cam, light, Some(&scene.bounds), visible, &settings)
                .map_err(|e| e.to_string())?,
        );
        plan_us.push(t.elapsed().as_secs_f64() * 1e6);
    }
    let Some(plan) = plan else {
        return Err("no plan".into());
    };
    let rs = RenderSettings::default();
    let (mut frame_ms, mut shadow_ms, mut main_ms) = (Vec::new(), Vec::new(), Vec::new());
    let mut stats = None;
    for i in 0..sw.warmup + sw.frames {
        let f = render_frame(gpu, renderer, target, gpu_scene, &plan, cam, &rs)?;
        if i >= sw.warmup {
            frame_ms.push(f.frame_ms);
            if let Some(t) = f.pass_times {
                shadow_ms.push(t.shadow_ms);
                main_ms.push(t.main_ms);
            }
        }
        stats = Some(f.stats);
    }
    let measured = RenderSettings {
        measure: true,
        ..rs
    };
    let f = render_frame(gpu, renderer, target, gpu_scene, &plan, cam, &measured)?;
    let e = f.error.unwrap_or_default();
    let error_ms = f.pass_times.and_then(|t| t.error_ms);
    let truth = misclassified(
        gpu,
        renderer,
        rc,
        cam,
        light,
        &plan,
        scale,
        scene.bounds.diagonal(),
    )?;
    let stats = stats.unwrap_or_default();
    let (k, xi) = match settings.method {
        Method::Ssm => (Some(settings.k), Some(settings.xi)),
        Method::Cascades => (Some(settings.k), None),
        Method::Lispsm => (None, Some(settings.xi)),
        _ => (None, None),
    };
    Ok(Record {
        scene: scene.kind.name(),
        method: settings.method,
        k,
        xi,
        lambda: (settings.method == Method::Cascades).then_some(settings.lambda),
        tsm_focus: (settings.method == Method::Tsm).then_some(settings.tsm_focus),
        default: false,
        atlas: settings.atlas_size,
        light_view_angle_deg: angle,
        fit: if visible.is_some() {
            Fit::Visible
        } else {
            Fit::Bounds
        },
        near: plan.near,
        far: plan.far,
        max_m: e.max_m,
        mean_m: e.mean_m,
        p95_m: e.p95_m,
        p99_m: e.p99_m,
        frac_m_gt_1: e.frac_m_gt_1,
        predicted_max_m: plan.predicted_max_m,
        max_m_paper: e.max_m_paper,
        mean_m_paper: e.mean_m_paper,
        p95_m_paper: e.p95_m_paper,
        p99_m_paper: e.p99_m_paper,
        frac_m_gt_1_paper: e.frac_m_gt_1_paper,
        predicted_max_m_paper: plan.predicted_max_m_paper,
        kept_k: plan.choice.kept_k,
        uniform_fallback: plan.choice.uniform_fallback,
        misclassified: truth.misclassified,
        uncovered: truth.uncovered,
        shadow_ms: (!shadow_ms.is_empty()).then(|| median(&mut shadow_ms.clone())),
        main_ms: (!main_ms.is_empty()).then(|| median(&mut main_ms)),
        error_ms,
        frame_ms: median(&mut frame_ms.clone()),
        frame_ms_range: range(&frame_ms),
        shadow_ms_range: (!shadow_ms.is_empty()).then(|| range(&shadow_ms)),
        plan_us: median(&mut plan_us),
        subdivisions: plan.subdivisions.len(),
        overdraw: stats.overdraw,
    })
}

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

fn stability(gpu: &Gpu, renderer: &mut Renderer) -> Result<Vec<StabilityCase>, String> {
    let scene = Scene::build(SceneKind::Boxes, 0);
    let gs = GpuScene::new(&gpu.device, &scene);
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

/// Coverage on a grid of frustum points inside the scene bounds.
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
                let Some(i) = plan.select(p) else {
                    return false;
                };
                let r = plan.subdivisions[i].rect;
                let (t, d) = plan.atlas_coords(i, p);
                let tol = 1e-3;
                if !(t.x >= f64::from(r.x) - tol
                    && t.x <= f64::from(r.x + r.w) + tol
                    && t.y >= f64::from(r.y) - tol
                    && t.y <= f64::from(r.y + r.h) + tol
                    && (-1e-6..=1.0 + 1e-6).contains(&d))
                {
                    return false;
                }
            }
        }
    }
    true
}

fn label(r: &Record) -> String {
    let mut s = r.method.name().to_string();
    if let Some(k) = r.k {
        s += &format!(" k<={k}");
    }
    if let Some(xi) = r.xi {
        s += &format!(" xi={xi}");
    }
    if let Some(l) = r.lambda {
        s += &format!(" lambda={l}");
    }
    if let Some(f) = r.tsm_focus {
        s += &format!(" focus={f}");
    }
    if r.default {
        s += " (default)";
    }
    s
}

/// The report's coverage line: in how many configurations every drawn pixel's surface point
/// was one the plan shadows ([`crate::math::ShadowPlan::check_point`]), and the worst where not.
fn coverage(records: &[Record]) -> String {
    let bad: Vec<&Record> = records.iter().filter(|r| r.uncovered > 0.0).collect();
    let mut md = format!(
        "Coverage (ground truth): in {} of {} configurations every drawn pixel's ray-cast surface point selects one subdivision and maps inside its rectangle and depth range.\n",
        records.len() - bad.len(),
        records.len()
    );
    if let Some(w) = bad
        .iter()
        .max_by(|a, b| a.uncovered.total_cmp(&b.uncovered))
    {
        md += &format!(
            "Worst: {} {} at {} degrees, {:.4}% of the pixels uncovered.\n",
            w.scene,
            label(w),
            w.light_view_angle_deg,
            100.0 * w.uncovered
        );
    }
    md + "\n"
}

fn opt(v: Option<f64>) -> String {
    v.map_or("n/a".into(), |x| format!("{x:.2}"))
}

/// The markdown report.
fn report(
    records: &[Record],
    stability: &[StabilityCase],
    sw: &Sweep,
    adapter: &str,
    seconds: f64,
) -> String {
    let mut md = String::new();
    md += "# ssm bench\n\n";
    md += &format!(
        "Adapter: {adapter}. Image {}x{}, {} warm-up + {} timed frames per configuration, {} configurations in {seconds:.0} s.\n",
        sw.size.0,
        sw.size.1,
        sw.warmup,
        sw.frames,
        records.len()
    );
    md += if sw.fit_visible {
        "Every method's near and far are fitted to the scene bounds and to the depth range of the drawn pixels (widened by 10%, as sample distribution shadow maps do); `--fit bounds` fits to the bounds only.\n"
    } else {
        "Every method's near and far are fitted to the scene bounds only (`--fit bounds`).\n"
    };
    md += "m = shadow texel size / pixel beam width, measured per visible pixel on the GPU. The texel's size is its largest extent: the longest one-texel step in any direction in the plane perpendicular to the light (the largest singular value of the texel parallelogram; `src/math/error.rs`). The paper's measure, the texel beam's width across each atlas axis (the parallelogram's heights, the worse of the two), equals it where texels are not sheared and is reported beside it (`*_paper` in bench.json). Percentiles are histogram bin upper edges (<= 3.7% high). Misclassified: fraction of lit-facing pixels whose lit/shadowed class differs from exact ray casting. Times: GPU timestamps (median), CPU frame time (median). Every method runs with `adaptive` on: splits that do not lower the predicted maximum are left out, and the uniform map replaces a method where it is predicted better; `k` is the most splits allowed and `kept` what was built.\n\n";

    md += &coverage(records);
    md += "## Headline: SSM against the best of all other methods\n\n";
    md += &headline(records);
    md += "\n## Each method at its default and at its best\n\n";
    md += &defaults_and_best(records);

    md += "\n## Methods ranked by max m\n";
    let mut keys: Vec<(&str, u64, u32)> = records
        .iter()
        .map(|r| (r.scene, r.light_view_angle_deg.to_bits(), r.atlas))
        .collect();
    keys.dedup();
    keys.sort();
    keys.dedup();
    for (scene, angle_bits, atlas) in keys {
        let angle = f64::from_bits(angle_bits);
        let mut rs: Vec<&Record> = records
            .iter()
            .filter(|r| {
                r.scene == scene
                    && r.light_view_angle_deg.to_bits() == angle_bits
                    && r.atlas == atlas
            })
            .collect();
        rs.sort_by(|a, b| a.max_m.total_cmp(&b.max_m));
        md += &format!("\n### {scene}, light-view angle {angle} deg, atlas {atlas}\n\n");
        md += "| method | max m | max m paper | p95 m | mean m | m>1 | predicted | kept | misclassified | shadow ms | main ms | error ms | frame ms | plan us | subdivisions | overdraw |\n";
        md += "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|\n";
        for r in rs {
            md += &format!(
                "| {} | {:.3} | {:.3} | {:.3} | {:.3} | {:.1}% | {:.3} | {} | {:.2}% | {} | {} | {} | {:.2} | {:.0} | {} | {:.2} |\n",
                label(r),
                r.max_m,
                r.max_m_paper,
                r.p95_m,
                r.mean_m,
                100.0 * r.frac_m_gt_1,
                r.predicted_max_m,
                if r.uniform_fallback {
                    "uniform".to_string()
                } else {
                    r.kept_k.to_string()
                },
                100.0 * r.misclassified,
                opt(r.shadow_ms),
                opt(r.main_ms),
                opt(r.error_ms),
                r.frame_ms,
                r.plan_us,
                r.subdivisions,
                r.overdraw
            );
        }
    }

    md += "\n## Stability\n\nEvery stiff case rendered end to end on `boxes` (k = 3, atlas 1024).\n\n";
    md += "| case | method | finite | coverage | not blank | max m | predicted |\n|---|---|---|---|---|---|---|\n";
    for c in stability {
        md += &format!(
            "| {} | {} | {} | {} | {} | {:.3} | {:.3} |\n",
            c.name, c.method, c.finite, c.coverage, c.not_blank, c.max_m, c.predicted_max_m
        );
    }
    let held = stability
        .iter()
        .all(|c| c.finite && c.coverage && c.not_blank);
    md += &format!(
        "\n{}\n",
        if held {
            "Held in every case: finite output, coverage, no blank or fully shadowed frame."
                .to_string()
        } else {
            let bad: Vec<String> = stability
                .iter()
                .filter(|c| !(c.finite && c.coverage && c.not_blank))
                .map(|c| format!("{} / {}", c.name, c.method))
                .collect();
            format!("Did not hold in: {}.", bad.join("; "))
        }
    );
    md
}

/// One (scene, light-view angle, atlas) cell of the sweep and its records.
type Cell<'a> = ((&'static str, f64, u32), Vec<&'a Record>);

/// The sweep's cells, in order of first appearance.
fn cells(records: &[Record]) -> Vec<Cell<'_>> {
    let mut out: Vec<Cell<'_>> = Vec::new();
    for r in records {
        let key = (r.scene, r.light_view_angle_deg, r.atlas);
        match out.iter_mut().find(|(k, _)| *k == key) {
            Some((_, rs)) => rs.push(r),
            None => out.push((key, vec![r])),
        }
    }
    out
}

/// The record of `method` with the lowest `measure` among those `keep` accepts.
fn best_by<'a>(
    rs: &[&'a Record],
    keep: &dyn Fn(&Record) -> bool,
    measure: &dyn Fn(&Record) -> f64,
) -> Option<&'a Record> {
    rs.iter()
        .copied()
        .filter(|r| keep(r))
        .min_by(|a, b| measure(a).total_cmp(&measure(b)))
}

/// The headline: SSM at its default and at its best against the best of *all* other methods at
/// their best (uniform and cascades included), at equal atlas texels, by the texel's largest
/// extent and, beside it, by the paper's per-axis measure; then every method at its default and
/// its best.
fn headline(records: &[Record]) -> String {
    let mut md = String::from(
        "Per scene, light-view angle and atlas: the ratio is the best max m of all other methods (each at its best setting of the sweep) over SSM's, at SSM's default (k <= 3, xi 0) and at its best setting. Above 1 SSM wins; below 1 it loses. In parentheses the same by the paper's per-axis measure.\n\n",
    );
    md += "| scene | angle | atlas | ssm default (subdivisions) | ssm best (setting, subdivisions) | best other (setting, subdivisions) | ratio default | ratio best |\n|---|---|---|---|---|---|---|---|\n";
    let full = |r: &Record| r.max_m;
    let paper = |r: &Record| r.max_m_paper;
    let mut ratios = Vec::new();
    for ((scene, angle, atlas), rs) in cells(records) {
        let is_ssm = |r: &Record| r.method == Method::Ssm;
        let ssm_default = |r: &Record| r.method == Method::Ssm && r.default;
        let other = |r: &Record| r.method != Method::Ssm;
        let (Some(sd), Some(sb), Some(ob)) = (
            best_by(&rs, &ssm_default, &full),
            best_by(&rs, &is_ssm, &full),
            best_by(&rs, &other, &full),
        ) else {
            continue;
        };
        let (sdp, sbp, obp) = (
            best_by(&rs, &ssm_default, &paper).map_or(f64::NAN, paper),
            best_by(&rs, &is_ssm, &paper).map_or(f64::NAN, paper),
            best_by(&rs, &other, &paper).map_or(f64::NAN, paper),
        );
        ratios.push((scene, angle, ob.max_m / sd.max_m, ob.max_m / sb.max_m));
        md += &format!(
            "| {scene} | {angle} | {atlas} | {:.3} ({}) | {:.3} ({}, {}) | {:.3} ({}, {}) | {:.2}x ({:.2}x) | {:.2}x ({:.2}x) |\n",
            sd.max_m,
            sd.subdivisions,
            sb.max_m,
            label(sb),
            sb.subdivisions,
            ob.max_m,
            label(ob),
            ob.subdivisions,
            ob.max_m / sd.max_m,
            obp / sdp,
            ob.max_m / sb.max_m,
            obp / sbp,
        );
    }
    let losses: Vec<String> = ratios
        .iter()
        .filter(|r| r.2 < 1.0)
        .map(|(s, a, d, _)| format!("{s} at {a} deg ({d:.2}x)"))
        .collect();
    md += &format!(
        "\nSSM at its default loses to the best other method in {} of {} cells{}.\n",
        losses.len(),
        ratios.len(),
        if losses.is_empty() {
            String::new()
        } else {
            format!(": {}", losses.join(", "))
        }
    );
    md += &frame_ratios(records);
    md
}

/// Mean frame time of each method's default against the uniform map's, per scene.
fn frame_ratios(records: &[Record]) -> String {
    let mut md = String::new();
    let mut scenes: Vec<&str> = records.iter().map(|r| r.scene).collect();
    scenes.dedup();
    scenes.sort_unstable();
    scenes.dedup();
    for scene in scenes {
        let frame = |m: Method| {
            let v: Vec<f64> = records
                .iter()
                .filter(|r| r.scene == scene && r.method == m && r.default)
                .map(|r| r.frame_ms)
                .collect();
            v.iter().sum::<f64>() / v.len().max(1) as f64
        };
        let u = frame(Method::Uniform);
        let parts: Vec<String> = Method::ALL[1..]
            .iter()
            .map(|&m| format!("{} {:.2}x", m.name(), frame(m) / u))
            .collect();
        md += &format!(
            "- {scene}: mean frame time at the default settings, against uniform's {u:.2} ms: {}\n",
            parts.join(", ")
        );
    }
    md
}

/// Each method at its default and at its best setting, per cell.
fn defaults_and_best(records: &[Record]) -> String {
    let mut md = String::from(
        "| scene | angle | atlas | method | default max m | default frame ms | best max m | best setting | best frame ms |\n|---|---|---|---|---|---|---|---|---|\n",
    );
    for ((scene, angle, atlas), rs) in cells(records) {
        for m in Method::ALL {
            let name = m.name();
            let d = best_by(&rs, &|r| r.method == m && r.default, &|r| r.max_m);
            let b = best_by(&rs, &|r| r.method == m, &|r| r.max_m);
            if let (Some(d), Some(b)) = (d, b) {
                md += &format!(
                    "| {scene} | {angle} | {atlas} | {name} | {:.3} | {:.2} | {:.3} | {} | {:.2} |\n",
                    d.max_m,
                    d.frame_ms,
                    b.max_m,
                    label(b),
                    b.frame_ms
                );
            }
        }
    }
    md
}
