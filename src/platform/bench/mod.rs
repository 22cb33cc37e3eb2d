//! `ssm bench`: error against run time for every method, with a ray-cast ground truth, and the
//! stiff cases rendered end to end. Writes `bench.json`, `bench.md` and plots into `--out`.
//!
//! Per configuration: the plan (CPU time), `frames` timed frames after `warmup` (GPU pass times
//! from timestamps, CPU frame time: median, min, max), one measured frame (the GPU error
//! statistics), and the misclassification rate against exact ray-cast shadows at every pixel.

mod cost;
mod measure;
pub mod motion;
pub mod plots;
pub mod record;
mod report;
pub mod scale;
mod stability;
mod sweep;

use std::path::PathBuf;
use std::time::Instant;

use clap::Args;

use super::headless::{Gpu, Target, render_frame};
use super::progress::{Progress, Style};
use crate::math::{Fit, Light, MethodSettings, build_plan};
use crate::render::{GpuScene, RenderSettings, Renderer};
use crate::scene::raycast::Raycaster;
use crate::scene::{Scene, SceneKind};
pub(in crate::platform) use measure::measure_one;
pub use measure::{GroundTruth, misclassified};
pub use record::Record;
use report::report;
pub use stability::StabilityCase;
use stability::stability;
pub(in crate::platform) use sweep::Sweep;
use sweep::{parse_list, sweep};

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
    /// What every method's plan is fitted to, comma-separated, each swept in turn (the first
    /// is the defaults'): samples (near/far and every region to the visible pixels that
    /// select it), visible (near/far to the depth range of the pixels drawn, within the scene
    /// bounds) or bounds (the scene bounds only).
    #[arg(long, default_value = "samples,visible")]
    pub fit: String,
    /// Sweep this glTF file (with a ground plane, camera and light added) instead of the
    /// procedural scenes.
    #[arg(long)]
    pub gltf: Option<PathBuf>,
    /// Shimmer in motion instead of the still-frame sweep: every scene's camera path and a
    /// turning light, every method and its stable variant; writes motion.json, motion.png and
    /// the motion section of bench.md (see `motion`).
    #[arg(long)]
    pub motion: bool,
    /// Cost against scene size instead of the still-frame sweep: uniform, cascades (k 3) and
    /// SSM (k 1, 3) on each scale scene at about 100k, 1M and 4M triangles (and on `--gltf`);
    /// writes scale.json, scale.png and the scale section of bench.md (see `scale`).
    /// `--quick`: statue only, fewer frames.
    #[arg(long)]
    pub scale: bool,
    /// No progress on stderr (a bar on a terminal, else a line every few seconds).
    #[arg(long)]
    pub quiet: bool,
}

/// Runs the bench and writes its outputs. Returns a one-line summary.
pub fn run(args: &BenchArgs) -> Result<String, String> {
    if args.motion && args.scale {
        return Err("--motion and --scale are separate benches: run one at a time".into());
    }
    if args.motion {
        let only = parse_list::<SceneKind>("scenes", &args.scenes)?;
        return motion::run(args.quick, only, &args.out, progress_style(args));
    }
    if args.scale {
        let only = parse_list::<SceneKind>("scenes", &args.scenes)?;
        return scale::run(
            args.quick,
            only,
            args.gltf.as_ref(),
            &args.out,
            progress_style(args),
        );
    }
    let start = Instant::now();
    let sw = sweep_of(args)?;
    // The scenes first: a broken glTF is reported before anything is created.
    let scenes: Vec<Scene> = match &args.gltf {
        Some(path) => vec![crate::scene::gltf_import::load_file(path)?],
        None => sw.scenes.iter().map(|&k| Scene::build(k, 0)).collect(),
    };
    std::fs::create_dir_all(&args.out).map_err(|e| format!("{}: {e}", args.out.display()))?;
    let gpu = Gpu::new()?;
    let mut renderer = Renderer::new(&gpu.device, &gpu.queue, super::headless::COLOR_FORMAT);
    let target = Target::new(&gpu.device, sw.size.0, sw.size.1);
    require_measurement(&gpu, &mut renderer, &target)?;
    let mut records = Vec::new();
    let per_cell: usize = sw
        .methods
        .iter()
        .map(|m| if m.paged() { 1 } else { sw.fits.len() })
        .sum();
    let total = scenes.len() * sw.angles.len() * sw.atlases.len() * per_cell;
    let mut progress = Progress::new("bench", total as u64, progress_style(args));
    for scene in &scenes {
        records.extend(sweep_scene(
            (&gpu, &mut renderer, &target),
            scene,
            &sw,
            &mut progress,
        )?);
    }
    progress.finish();
    let stability = stability(&gpu, &mut renderer)?;
    finish_device(&gpu, &mut renderer)?;
    report::write_json(&args.out.join("bench.json"), &records)?;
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

/// The still-frame sweep of the arguments: the quick or full one, narrowed by `--scenes`,
/// `--angles` and `--atlases`, fitted as `--fit` says.
fn sweep_of(args: &BenchArgs) -> Result<Sweep, String> {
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
    if let Some(v) = parse_list::<Fit>("fit", &Some(args.fit.clone()))? {
        let mut fits = Vec::new();
        for f in v {
            if !fits.contains(&f) {
                fits.push(f);
            }
        }
        sw.fits = fits;
    }
    Ok(sw)
}

/// Every configuration of the sweep on one scene.
fn sweep_scene(
    (gpu, renderer, target): (&Gpu, &mut Renderer, &Target),
    scene: &Scene,
    sw: &Sweep,
    progress: &mut Progress,
) -> Result<Vec<Record>, String> {
    let mut records = Vec::new();
    let gpu_scene = GpuScene::new(&gpu.device, &gpu.queue, scene)?;
    let rc = Raycaster::new(scene);
    let scale = scene.bounds.diagonal() * 1e-3;
    let cam = scene.camera.camera(
        f64::from(sw.size.0) / f64::from(sw.size.1),
        f64::from(sw.size.1),
    );
    // The depth buffer does not depend on the shadow method: one range per camera.
    let visible = if sw.fits.iter().any(|f| *f != Fit::Bounds) {
        let rs = RenderSettings {
            depth_range: true,
            ..Default::default()
        };
        default_frame((gpu, renderer, target), (scene, &gpu_scene), &cam, &rs)?.visible_depth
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
                let settings = mc.settings(atlas.min(renderer.max_atlas()));
                for (i, &fit) in sw.fits.iter().enumerate() {
                    // Pages need the pixels: paged plans are fitted to the samples only.
                    if mc.paged() && fit != Fit::Samples {
                        continue;
                    }
                    progress.start(&format!(
                        "{} {angle} deg, atlas {atlas}, {} k {} xi {}{}, fit {}",
                        scene.kind.name(),
                        mc.method.name(),
                        mc.k,
                        mc.xi,
                        if mc.paged() { ", paged" } else { "" },
                        fit.name()
                    ));
                    let fitted = match fit {
                        Fit::Bounds => None,
                        _ => visible,
                    };
                    let mut record = measure_one(
                        (gpu, renderer, target),
                        (scene, &gpu_scene, &rc, scale),
                        (&cam, &light, fitted, angle),
                        settings,
                        fit,
                        sw,
                    )?;
                    // A default is its configuration at the first fit it is measured with
                    // (a paged one's only fit, the samples, wherever `--fit` puts them).
                    let first = if mc.paged() {
                        fit == Fit::Samples
                    } else {
                        i == 0
                    };
                    record.default = mc.default && first;
                    record.default_paged = mc.default_paged() && first;
                    records.push(record);
                    progress.finish_one();
                }
            }
        }
    }
    Ok(records)
}

/// One frame of `scene`'s default plan (the default method settings and the scene's light)
/// seen from `cam`, drawn with `rs`.
fn default_frame(
    (gpu, renderer, target): (&Gpu, &mut Renderer, &Target),
    (scene, gs): (&Scene, &GpuScene),
    cam: &crate::math::Camera,
    rs: &RenderSettings,
) -> Result<super::headless::Frame, String> {
    let plan = build_plan(
        cam,
        &scene.default_light(cam),
        Some(&scene.bounds),
        &MethodSettings::default(),
    )
    .map_err(|e| e.to_string())?;
    render_frame(gpu, renderer, target, gs, &plan, cam, rs)
}

/// The bench measures m on the GPU: one frame with the measurement on finds out whether this
/// adapter can (llvmpipe's GL has compute shaders but refuses the float target). `Err`: one
/// line naming what it refused.
pub(super) fn require_measurement(
    gpu: &Gpu,
    renderer: &mut Renderer,
    target: &Target,
) -> Result<(), String> {
    let scene = Scene::build(SceneKind::Boxes, 0);
    let gs = GpuScene::new(&gpu.device, &gpu.queue, &scene)?;
    let (w, h) = target.size;
    let cam = scene
        .camera
        .camera(f64::from(w) / f64::from(h), f64::from(h));
    let rs = RenderSettings {
        measure: true,
        ..Default::default()
    };
    default_frame((gpu, renderer, target), (&scene, &gs), &cam, &rs)?;
    if renderer.can_measure() {
        return Ok(());
    }
    let why = renderer.take_notes();
    Err(format!(
        "the bench measures m on the GPU, which {} ({}) cannot{}",
        gpu.adapter_name,
        gpu.backend,
        if why.is_empty() {
            ": it has no compute shaders".to_string()
        } else {
            format!(": {}", why.join("; "))
        }
    ))
}

/// How the bench shows its progress (`--quiet`: not at all).
fn progress_style(args: &BenchArgs) -> Style {
    Style::for_stderr(args.quiet)
}

/// After a bench's frames: what the adapter turned off, one line on stderr, and the GPU
/// errors recorded (an `Err`, so the command ends with one line and exit code 1).
pub(super) fn finish_device(gpu: &Gpu, renderer: &mut Renderer) -> Result<(), String> {
    if let Some(note) = gpu.note_line(&renderer.take_notes()) {
        eprintln!("{note}");
    }
    gpu.check_errors()
}
