//! `ssm bench --motion`: shimmer along camera paths and a moving light, for every method and
//! its stable variant ([`crate::math::choice::stable`]), measured on the GPU with a probe set
//! ([`crate::render::shimmer`]).
//!
//! Paths:
//! - `camera`: the scene's camera path from its start, at the demo's speed (the loop takes 60 s;
//!   a frame is 1/60 s), the light fixed in the world at the given angle to the first frame's
//!   view direction.
//! - `light`: the camera still at the path's start, the light turning about the vertical at
//!   [`LIGHT_DEG_PER_FRAME`] (a fast time of day); the exact visibility of every probe is ray
//!   cast every frame, and only the flips where it did not change count.
//!
//! Figures per run (each frame against the one before): `flip_mean` and `flip_p99`, the mean and
//! 99th percentile over frames of the fraction of probes seen in both frames whose hard
//! classification flipped (beyond the exact visibility's changes); `pcf_delta_mean`, the mean
//! absolute change of the PCF value; `max_m_mean` and `max_m_worst`, the mean and largest over
//! frames of the measured max m; `frame_ms`, the median of plan + frame CPU time; `plan_us` and
//! `plan_us_p90`, the median and 90th percentile of the plan's (with a paged run's pages);
//! `rebuilds`, the frames whose plan was new; `texel_change_mean`, the mean share of the probes
//! in the view whose texel changed by more than [`TEXEL_CHANGE`] times (a level change); and for
//! the paged runs `pages_mean` and `pages_kept_mean`, the share of a frame's pages that a page
//! cache would keep from the frame before ([`crate::math::pages::cache`]).
//!
//! A paged run draws each frame the plan marked the frame before (the demo's rule): on the
//! light path that plan is of the light one step back. Its path starts after
//! [`PAGING_WARMUP`] frames at the first camera, unmeasured.

use crate::platform::progress::{Progress, Style};
use std::path::Path;
use std::time::Instant;

use glam::DVec3;

use super::super::headless::{
    Gpu, Target, depth_points_at, read_depth_image, read_measure_image, render_frame,
};
use super::record::MotionRecord;
use super::sweep::MethodConfig;
use crate::math::build::samples;
use crate::math::{
    Camera, Fit, Light, Method, MethodSettings, ShadowPlan, Stabilizer, StableParams,
    build_plan_samples_next,
};
use crate::render::sample_bounds::SampleRead;
use crate::render::shimmer::Probe;
use crate::render::{GpuScene, RenderSettings, Renderer};
use crate::scene::raycast::Raycaster;
use crate::scene::{PATH_T_PER_FRAME, Scene, SceneKind};

/// Texels a pixel's point may lie outside its subdivision's rectangle before it counts as
/// uncovered along the paths (its points are rebuilt from the f32 depth buffer).
pub const UNCOVERED_TOLERANCE: f64 = 0.5;

/// The factor by which a probe's texel width must change between frames to count in
/// `texel_change_mean`: a jump a viewer sees as a pop (a virtual shadow map's level change is
/// 2); a warp following the camera, a refit's few percent and the level scale's steps (at
/// most 10% a frame, [`crate::math::pages::next_scale`]) stay below it.
pub const TEXEL_CHANGE: f64 = 1.5;

/// Frames a paged run draws at its path's first camera before the path (see `run_path`).
pub const PAGING_WARMUP: usize = 8;

/// How fast the light turns on the `light` path, degrees per frame.
pub const LIGHT_DEG_PER_FRAME: f64 = 0.1;

/// The margins a stable SSM run is measured with besides the default (full bench, camera paths
/// only): what each idea of `crate::math::choice::stable` is worth.
pub fn variants() -> Vec<(&'static str, StableParams)> {
    let d = StableParams::default();
    vec![
        ("default", d),
        (
            "no widening",
            StableParams {
                push_back: 0.0,
                fov_margin_deg: 0.0,
                depth_margin: 0.0,
                ..d
            },
        ),
        (
            "tight",
            StableParams {
                push_back: 0.25,
                fov_margin_deg: 2.0,
                depth_margin: 0.1,
                growth: 1.3,
            },
        ),
        (
            "wide",
            StableParams {
                push_back: 1.0,
                fov_margin_deg: 8.0,
                depth_margin: 0.5,
                growth: 2.5,
            },
        ),
    ]
}

/// What the motion bench runs.
struct MotionSweep {
    scenes: Vec<SceneKind>,
    frames: usize,
    angles: Vec<f64>,
    size: (u32, u32),
    atlas: u32,
}

fn motion_sweep(quick: bool) -> MotionSweep {
    if quick {
        MotionSweep {
            scenes: vec![SceneKind::Boxes, SceneKind::City],
            frames: 24,
            angles: vec![5.0],
            size: (256, 192),
            atlas: 1024,
        }
    } else {
        MotionSweep {
            scenes: SceneKind::ALL
                .into_iter()
                .filter(|k| *k != SceneKind::Gltf)
                .collect(),
            frames: 120,
            angles: vec![5.0, 45.0],
            size: (320, 240),
            atlas: 1024,
        }
    }
}

/// The probe set of a first frame: the surface seen at every pixel, where it faces the light.
pub fn probes_of(
    rc: &Raycaster,
    cam: &Camera,
    size: (u32, u32),
    light: &Light,
    scale: f64,
) -> Vec<Probe> {
    crate::scene::visible::pixel_rays(cam, size)
        .filter_map(|dir| rc.primary(cam.position, dir))
        .filter(|hit| hit.normal.dot(-light.direction) > 0.0)
        .map(|hit| Probe {
            position: hit.position,
            normal: hit.normal,
            lit: !rc.shadowed(hit.position, hit.normal, light.direction, scale),
        })
        .collect()
}

/// The probes' exact visibility under another light.
fn relit(rc: &Raycaster, probes: &[Probe], light: &Light, scale: f64) -> Vec<Probe> {
    probes
        .iter()
        .map(|p| Probe {
            lit: p.normal.dot(-light.direction) > 0.0
                && !rc.shadowed(p.position, p.normal, light.direction, scale),
            ..*p
        })
        .collect()
}

/// The light turned about the world vertical by `deg`.
fn turned(light: &Light, deg: f64) -> Light {
    Light {
        direction: glam::DQuat::from_axis_angle(DVec3::Y, deg.to_radians()) * light.direction,
    }
}

/// One path's inputs.
struct PathRun<'a> {
    scene: &'a Scene,
    gpu_scene: &'a GpuScene,
    name: &'static str,
    angle: f64,
    /// Camera and light of each frame, and the probes' exact visibility where it changes.
    frames: Vec<(Camera, Light, Option<Vec<Probe>>)>,
    probes: &'a [Probe],
}

/// Runs the motion bench and writes `motion.json`, the motion section of `bench.md` and
/// `motion.png` into `out`. Returns a one-line summary.
pub fn run(
    quick: bool,
    only: Option<Vec<SceneKind>>,
    out: &Path,
    style: Style,
) -> Result<String, String> {
    let start = Instant::now();
    let mut sw = motion_sweep(quick);
    if let Some(v) = only {
        sw.scenes = v;
    }
    std::fs::create_dir_all(out).map_err(|e| format!("{}: {e}", out.display()))?;
    let gpu = Gpu::new()?;
    let mut renderer = Renderer::new(
        &gpu.device,
        &gpu.queue,
        super::super::headless::COLOR_FORMAT,
    );
    let target = Target::new(&gpu.device, sw.size.0, sw.size.1);
    super::require_measurement(&gpu, &mut renderer, &target)?;
    // Each path runs every method, plain and stable; the camera paths of a full run try the
    // stable SSM's variants too.
    // Per path: every method plain and stable but VSM (plain and cached), and SSM with pages
    // (drawn in full and cached).
    let per_scene = (sw.angles.len() + 1) * (Method::ALL.len() * 2 + 2)
        + if quick {
            0
        } else {
            sw.angles.len() * (variants().len() - 1)
        };
    let mut progress = Progress::new(
        "bench --motion",
        (sw.scenes.len() * per_scene) as u64,
        style,
    );
    let aspect = f64::from(sw.size.0) / f64::from(sw.size.1);
    let height = f64::from(sw.size.1);
    let mut records = Vec::new();
    for &kind in &sw.scenes {
        let scene = Scene::build(kind, 0);
        let gpu_scene = GpuScene::new(&gpu.device, &gpu.queue, &scene)?;
        let rc = Raycaster::new(&scene);
        let scale = scene.bounds.diagonal() * 1e-3;
        let cam_at = |f: usize| {
            scene
                .path
                .sample(f as f64 * PATH_T_PER_FRAME)
                .camera(aspect, height)
        };
        let first = cam_at(0);
        let atlas = sw.atlas.min(renderer.max_atlas());
        warm_up(
            &gpu,
            &mut renderer,
            &target,
            &gpu_scene,
            &scene,
            &first,
            atlas,
        )?;
        let (paths, light_probes) = paths_of(&sw, &scene, &rc, first, &cam_at, scale);
        for (name, angle, light, frames) in paths {
            let probes = match name {
                "light" => light_probes.clone(),
                _ => probes_of(&rc, &first, sw.size, &light, scale),
            };
            let run = PathRun {
                scene: &scene,
                gpu_scene: &gpu_scene,
                name,
                angle,
                frames,
                probes: &probes,
            };
            run_methods(
                &gpu,
                &mut renderer,
                &target,
                &run,
                &sw,
                quick,
                kind,
                &mut progress,
                &mut records,
            )?;
        }
    }
    progress.finish();
    renderer.set_probes(&gpu.device, None, crate::render::Pcf::X3);
    super::finish_device(&gpu, &mut renderer)?;
    super::report::write_json(&out.join("motion.json"), &records)?;
    let section = report(
        &records,
        &sw,
        &gpu.adapter_name,
        start.elapsed().as_secs_f64(),
    );
    super::report::write_section(&out.join("bench.md"), SECTION, &section)?;
    super::plots::motion(&out.join("motion.png"), &records).map_err(|e| format!("plots: {e}"))?;
    Ok(format!(
        "{} motion runs in {:.1} s; wrote {}",
        records.len(),
        start.elapsed().as_secs_f64(),
        out.display()
    ))
}

/// A path of the motion bench: its name, light angle and light, and per frame the camera, the
/// light and the probes' exact visibility where it changes.
type PathFrames = (
    &'static str,
    f64,
    Light,
    Vec<(Camera, Light, Option<Vec<Probe>>)>,
);

/// The paths of one scene: a camera path per light angle of the sweep, and the light path at
/// 45 degrees (the camera held at the path's first frame); with the light path's probes.
fn paths_of(
    sw: &MotionSweep,
    scene: &Scene,
    rc: &Raycaster,
    first: Camera,
    cam_at: &dyn Fn(usize) -> Camera,
    scale: f64,
) -> (Vec<PathFrames>, Vec<Probe>) {
    let azimuth = scene.light_azimuth_deg.to_radians();
    let mut paths = Vec::new();
    for &angle in &sw.angles {
        let light = Light::from_view_angle(&first, angle.to_radians(), azimuth);
        let frames = (0..sw.frames).map(|f| (cam_at(f), light, None)).collect();
        paths.push(("camera", angle, light, frames));
    }
    let angle: f64 = 45.0;
    let light = Light::from_view_angle(&first, angle.to_radians(), azimuth);
    let light_probes = probes_of(rc, &first, sw.size, &light, scale);
    let frames = (0..sw.frames)
        .map(|f| {
            let l = turned(&light, f as f64 * LIGHT_DEG_PER_FRAME);
            (first, l, Some(relit(rc, &light_probes, &l, scale)))
        })
        .collect();
    paths.push(("light", angle, light, frames));
    (paths, light_probes)
}

/// Every method, plain and stable (the stable SSM's variants too, on a full run's camera
/// paths), run along one path; a record each.
#[allow(clippy::too_many_arguments)]
fn run_methods(
    gpu: &Gpu,
    renderer: &mut Renderer,
    target: &Target,
    run: &PathRun,
    sw: &MotionSweep,
    quick: bool,
    kind: SceneKind,
    progress: &mut Progress,
    records: &mut Vec<MotionRecord>,
) -> Result<(), String> {
    let (name, angle) = (run.name, run.angle);
    // Every method plain and stable; virtual shadow maps plain only (their pages are snapped to
    // the world already); SSM with pages beside them.
    // The paged runs twice: every page drawn every frame, and with the page cache
    // (`RenderSettings::cache_pages`: only the pages the atlas does not hold).
    let mut configs: Vec<(Method, bool, bool, bool)> = Vec::new();
    for method in Method::ALL {
        configs.push((method, false, false, false));
        if method.always_paged() {
            configs.push((method, false, false, true));
        } else {
            configs.push((method, true, false, false));
        }
    }
    configs.push((Method::Ssm, false, true, false));
    configs.push((Method::Ssm, false, true, true));
    for (method, stable, pages, cached) in configs {
        let mc = MethodConfig::default_of(method);
        let settings = MethodSettings {
            method,
            k: mc.k,
            xi: mc.xi,
            lambda: mc.lambda,
            tsm_focus: mc.tsm_focus,
            atlas_size: sw.atlas.min(renderer.max_atlas()),
            stable,
            pages,
            // The paged runs measure pages: drawn whether or not the choice would find they
            // pay (the sweep's `pays` says where it would).
            page_cost: 0.0,
            paging_cost: 0.0,
            ..Default::default()
        };
        let tried = if stable && method == Method::Ssm && name == "camera" && !quick {
            variants()
        } else {
            let variant = match (pages, cached) {
                (true, true) => "pages cached",
                (true, false) => "pages",
                (false, true) => "cached",
                (false, false) => "default",
            };
            vec![(variant, StableParams::default())]
        };
        for (variant, params) in tried {
            progress.start(&format!(
                "{} {name} path, {angle} deg, {}{}{}",
                kind.name(),
                method.name(),
                if stable {
                    " stable "
                } else if pages || cached {
                    " "
                } else {
                    ""
                },
                if stable || pages || cached {
                    variant
                } else {
                    ""
                }
            ));
            let stab = Stabilizer::new(params);
            let mut r = run_path(gpu, renderer, target, run, (settings, cached), stab)?;
            r.variant = variant;
            records.push(r);
            progress.finish_one();
        }
    }
    Ok(())
}

/// A few untimed frames of a new scene (pipelines, buffers and the driver's caches warm up), at
/// the atlas size the runs use: the first run after a change of the atlas size was measured at
/// 10x its frame time on lavapipe with the probes on (not seen without them).
fn warm_up(
    gpu: &Gpu,
    renderer: &mut Renderer,
    target: &Target,
    gpu_scene: &GpuScene,
    scene: &Scene,
    cam: &Camera,
    atlas: u32,
) -> Result<(), String> {
    renderer.set_probes(&gpu.device, None, crate::render::Pcf::X3);
    let light = scene.default_light(cam);
    let settings = MethodSettings {
        method: Method::Uniform,
        atlas_size: atlas,
        ..Default::default()
    };
    let plan = crate::math::build_plan(cam, &light, Some(&scene.bounds), &settings)
        .map_err(|e| e.to_string())?;
    let rs = RenderSettings {
        measure: true,
        depth_range: true,
        ..Default::default()
    };
    for _ in 0..3 {
        render_frame(gpu, renderer, target, gpu_scene, &plan, cam, &rs)?;
    }
    Ok(())
}

/// A path's figures frame by frame, as `run_path` gathers them.
#[derive(Default)]
struct Track {
    uncovered: Vec<f64>,
    fell_back: Vec<f64>,
    off_pages: Vec<f64>,
    sample_fitted: usize,
    paged_frames: usize,
    flips: Vec<f64>,
    flips_all: Vec<f64>,
    pcf: Vec<f64>,
    seen: Vec<f64>,
    max_m: Vec<f64>,
    max_m_fitted: Vec<f64>,
    times: Vec<f64>,
    /// The plan's time of each measured frame, us.
    plans: Vec<f64>,
    /// Paged frames: the pages the renderer drew (the rest kept by the page cache).
    drawn: Vec<f64>,
    reuse: Reuse,
    /// The stabiliser's rebuilds before the path (its warm-up frames'), left out of the record.
    warm_rebuilds: u64,
}

impl Track {
    /// The run's record.
    fn record(
        mut self,
        run: &PathRun,
        settings: &MethodSettings,
        stab: &Stabilizer,
        warmup: usize,
    ) -> MotionRecord {
        let (k, xi) = super::record::method_params(settings);
        let worst = |v: &[f64]| v.iter().copied().fold(0.0, f64::max);
        let frames_with = |v: &[f64]| v.iter().filter(|u| **u > 0.0).count();
        MotionRecord {
            scene: run.scene.kind.name(),
            method: settings.method,
            k,
            xi,
            atlas: settings.atlas_size,
            stable: settings.stable,
            variant: "default",
            path: run.name,
            light_view_angle_deg: run.angle,
            frames: run.frames.len(),
            probes: run.probes.len(),
            seen_mean: mean(&self.seen),
            flip_mean: mean(&self.flips),
            flip_p99: quantile(&self.flips, 0.99),
            flip_all_mean: mean(&self.flips_all),
            pcf_delta_mean: mean(&self.pcf),
            max_m_mean: mean(&self.max_m),
            max_m_worst: worst(&self.max_m),
            max_m_fitted_mean: mean(&self.max_m_fitted),
            frame_ms: super::sweep::median(&mut self.times),
            plan_us: super::sweep::median(&mut self.plans),
            plan_us_p90: quantile(&self.plans, 0.9),
            rebuilds: stab.rebuilds - self.warm_rebuilds,
            // Samples where any frame's plan was fitted to them (the light path's turning
            // light leaves every frame's samples for another light: its plans fit the visible
            // depth).
            fit: if self.sample_fitted > 0 {
                Fit::Samples
            } else {
                Fit::Visible
            },
            sample_fitted: self.sample_fitted,
            uncovered_worst: worst(&self.uncovered),
            uncovered_frames: frames_with(&self.uncovered),
            fallback_worst: worst(&self.fell_back),
            fallback_frames: frames_with(&self.fell_back),
            paged_frames: self.paged_frames,
            warmup_frames: warmup,
            off_pages_worst: worst(&self.off_pages),
            texel_change_mean: mean(&self.reuse.changes),
            pages_mean: (!self.reuse.pages.is_empty()).then(|| mean(&self.reuse.pages)),
            pages_kept_mean: (!self.reuse.kept.is_empty()).then(|| mean(&self.reuse.kept)),
            pages_drawn_mean: (!self.drawn.is_empty()).then(|| mean(&self.drawn)),
        }
    }

    /// One measured frame `f` of `plan` from `cam`, drawn in `frame_ms` after `plan_ms` of
    /// planning: its pixels' coverage and fallback (this frame's pixels against the plan fitted
    /// to the frame before's), its max m with and without the fallback, and its probes' flips.
    #[allow(clippy::too_many_arguments)]
    fn frame(
        &mut self,
        (gpu, renderer): (&Gpu, &mut Renderer),
        run: &PathRun,
        plan: &ShadowPlan,
        cam: &Camera,
        f: usize,
        frame: &super::super::headless::Frame,
        plan_ms: f64,
    ) -> Result<(), String> {
        let (w, h, depth) = read_depth_image(gpu, renderer)?;
        let at = depth_points_at(cam, (w, h), &depth);
        let points: Vec<DVec3> = at.iter().map(|(_, p)| *p).collect();
        let (missed, back) = samples::coverage_fractions(plan, &points, UNCOVERED_TOLERANCE);
        self.uncovered.push(missed);
        self.fell_back.push(back);
        self.times.push(plan_ms + frame.frame_ms);
        self.plans.push(plan_ms * 1e3);
        if let Some(p) = &plan.pages {
            self.drawn
                .push(p.pages.len().saturating_sub(frame.stats.pages_kept) as f64);
        }
        self.max_m.push(frame.error.map_or(0.0, |e| e.max_m));
        let (_, _, px) = read_measure_image(gpu, renderer)?;
        let (fitted, off_pages) = fitted_max_m(plan, &at, &px);
        self.max_m_fitted.push(fitted);
        self.off_pages.push(off_pages);
        let counts = renderer
            .read_shimmer(&gpu.device)
            .ok_or("the probe counts could not be read")?;
        self.seen
            .push(f64::from(counts.seen) / run.probes.len().max(1) as f64);
        if f > 0 {
            self.flips.push(counts.flip_rate_beyond_exact());
            self.flips_all.push(counts.flip_rate());
            self.pcf.push(counts.pcf_delta_mean());
        }
        Ok(())
    }
}

/// Renders one path with one method and returns its figures.
fn run_path(
    gpu: &Gpu,
    renderer: &mut Renderer,
    target: &Target,
    run: &PathRun,
    (settings, cache_pages): (MethodSettings, bool),
    mut stab: Stabilizer,
) -> Result<MotionRecord, String> {
    // Every method at its default fit: the frame before's pixels (widened by the motion), the
    // visible depth range until they are read; stable plans hold their own ranges.
    let rs = RenderSettings {
        measure: true,
        depth_range: true,
        sample_bounds: !settings.stable,
        cache_pages,
        ..Default::default()
    };
    renderer.set_probes(&gpu.device, Some(run.probes), rs.pcf);
    let mut visible = None;
    let mut read: Option<SampleRead> = None;
    let mut paging = Paging::new(&settings);
    let mut settings = settings;
    let mut track = Track::default();
    // A paged run starts as the demo does when it is left still a moment: its first frames
    // have no marks (drawn unpaged, VSM as the uniform map) and VSM's level scale steps
    // toward the pool's (10% a frame), every step moving each level's depth slab. Those
    // frames run at the path's start, before it and unmeasured, so that the path measures
    // paging in its steady state.
    let warmup = if paging.on { PAGING_WARMUP } else { 0 };
    if warmup > 0 {
        renderer.set_probes(&gpu.device, None, rs.pcf);
    }
    let start = run.frames.first().into_iter().cycle().take(warmup);
    for (at, (cam, light, exact)) in start.chain(&run.frames).enumerate() {
        let f = at.checked_sub(warmup);
        if f == Some(0) && warmup > 0 {
            renderer.set_probes(&gpu.device, Some(run.probes), rs.pcf);
            track.reuse.clear();
            track.warm_rebuilds = stab.rebuilds;
        }
        if let (Some(p), Some(sh)) = (exact, renderer.probes_mut()) {
            sh.set_exact(&gpu.queue, p);
        }
        let t = Instant::now();
        let (plan, fitted) = frame_plan(
            run,
            &mut settings,
            &mut paging,
            read.as_ref(),
            &mut stab,
            renderer,
            (cam, light, visible),
        )?;
        let plan_ms = t.elapsed().as_secs_f64() * 1e3;
        track.reuse.frame(&plan, cam, run.probes);
        let frame = render_frame(gpu, renderer, target, run.gpu_scene, &plan, cam, &rs)?;
        visible = frame.visible_depth;
        let Some(f) = f else {
            read = frame.samples;
            continue;
        };
        track.sample_fitted += usize::from(fitted);
        track.paged_frames += usize::from(plan.paged());
        track.frame((gpu, renderer), run, &plan, cam, f, &frame, plan_ms)?;
        read = frame.samples;
    }
    Ok(track.record(run, &settings, &stab, warmup))
}

/// Along a path: what a page cache would keep, and where a probe's texel changes size
/// ([`crate::math::pages::cache`]).
#[derive(Default)]
struct Reuse {
    keys: Option<std::collections::HashSet<crate::math::pages::cache::PageKey>>,
    widths: Vec<Option<f64>>,
    kept: Vec<f64>,
    pages: Vec<f64>,
    changes: Vec<f64>,
}

impl Reuse {
    /// Forgets the figures (the frames before the path), keeping the last frame's pages and
    /// texels to compare the path's first frame with.
    fn clear(&mut self) {
        self.kept.clear();
        self.pages.clear();
        self.changes.clear();
    }

    /// One frame drawn with `plan` from `cam`, the path's `probes`.
    fn frame(&mut self, plan: &ShadowPlan, cam: &Camera, probes: &[Probe]) {
        use crate::math::pages::cache;
        if plan.paged() {
            let keys = cache::page_keys(plan);
            if let Some(before) = &self.keys {
                self.kept
                    .push(cache::kept(before, &keys) as f64 / keys.len().max(1) as f64);
            }
            self.pages.push(keys.len() as f64);
            self.keys = Some(keys);
        } else {
            self.keys = None;
        }
        let clip_from_world = cam.clip_from_view() * cam.view_from_world();
        let widths: Vec<Option<f64>> = probes
            .iter()
            .map(|p| {
                let c = clip_from_world * p.position.extend(1.0);
                let inside = c.w > 0.0 && c.x.abs() <= c.w && c.y.abs() <= c.w;
                inside
                    .then(|| cache::texel_width_at(plan, p.position))
                    .flatten()
            })
            .collect();
        if !self.widths.is_empty() {
            let (mut n, mut changed) = (0usize, 0usize);
            for (a, b) in self.widths.iter().zip(&widths) {
                if let (Some(a), Some(b)) = (a, b) {
                    n += 1;
                    changed += usize::from((a / b).ln().abs() > TEXEL_CHANGE.ln());
                }
            }
            self.changes.push(changed as f64 / n.max(1) as f64);
        }
        self.widths = widths;
    }
}

/// One frame's plan along a path: fitted to the frame before's samples where they serve (not
/// for stable runs, which hold their own), else the stabiliser's; then paged from the frame
/// before's marks. Whether it was fitted to samples.
fn frame_plan(
    run: &PathRun,
    settings: &mut MethodSettings,
    paging: &mut Paging,
    read: Option<&SampleRead>,
    stab: &mut Stabilizer,
    renderer: &mut Renderer,
    (cam, light, visible): (&Camera, &Light, Option<(f64, f64)>),
) -> Result<(ShadowPlan, bool), String> {
    let bounds = Some(&run.scene.bounds);
    settings.vsm_scale = paging.memory.vsm_scale;
    let fitted = read
        .filter(|_| !settings.stable)
        .and_then(|r| fitted_plan(r, paging.on, (cam, light, bounds), settings, stab));
    let was_fitted = fitted.is_some();
    let plan = match fitted {
        Some(p) => p,
        None => stab.plan(cam, light, bounds, visible, settings),
    }
    .map_err(|e| e.to_string())?;
    let plan = paging.plan(
        renderer,
        plan,
        read,
        settings,
        (cam, light, visible, bounds),
    );
    Ok((plan, was_fitted))
}

/// The mean of `v` (0 where empty).
fn mean(v: &[f64]) -> f64 {
    if v.is_empty() {
        0.0
    } else {
        v.iter().sum::<f64>() / v.len() as f64
    }
}

/// The plan of a frame fitted to the samples `read` of the frame before, widened for the
/// camera's motion (for two frames where the plan is paged: it is drawn a frame after it is
/// marked), as the demo plans: from the last frame's choice (`Stabilizer::choices`). `None`
/// where the samples cannot serve (another lens) or the plan could not be drawn from them.
fn fitted_plan(
    read: &SampleRead,
    paged: bool,
    (cam, light, bounds): (&Camera, &Light, Option<&crate::math::Aabb>),
    settings: &MethodSettings,
    stab: &mut Stabilizer,
) -> Option<Result<ShadowPlan, crate::math::PlanError>> {
    let (s, moved) = if paged {
        samples::for_camera_ahead(&read.samples, &read.camera, cam)
    } else {
        samples::for_camera(&read.samples, &read.camera, cam)
    }?;
    // A paged plan keeps the fallback map, the camera moved or not: its tiles without a page
    // take it (the demo's rule, `src/app/mod.rs`, `fit_to_samples`).
    let fallback = moved || paged;
    let plan = build_plan_samples_next(
        cam,
        light,
        bounds,
        &s,
        settings,
        fallback,
        &mut stab.choices,
    );
    match plan {
        Ok(p) if !samples::drawable(&p, moved) => None,
        p => Some(p),
    }
}

/// A paged run's pages along the path, as the demo pages them (`src/app/paging.rs`): each
/// frame draws the plan marked the frame before with its pages and marks its own; virtual
/// shadow maps' scale follows the pool; until the first marks, the plan (VSM: the uniform map).
struct Paging {
    on: bool,
    memory: crate::math::pages::PageMemory,
}

impl Paging {
    fn new(settings: &MethodSettings) -> Self {
        Self {
            on: settings.pages || settings.method.always_paged(),
            memory: Default::default(),
        }
    }

    fn plan(
        &mut self,
        renderer: &mut Renderer,
        plan: ShadowPlan,
        read: Option<&SampleRead>,
        settings: &MethodSettings,
        (cam, light, visible, bounds): (
            &Camera,
            &Light,
            Option<(f64, f64)>,
            Option<&crate::math::Aabb>,
        ),
    ) -> ShadowPlan {
        renderer.mark_next(None);
        if !self.on || plan.fallback.is_none() {
            return self.stand_in(plan, settings, (cam, light, visible, bounds));
        }
        renderer.mark_next(Some(plan.clone()));
        let marked = read
            .and_then(|r| r.needs.as_ref())
            .filter(|(m, _)| crate::math::pages::marks_serve(&m.settings, settings));
        match marked {
            Some((m, needs)) => {
                let moved = read.is_some_and(|r| r.camera != *cam);
                crate::math::pages::paged_from_marks(m, needs, moved, &mut self.memory)
            }
            None => self.stand_in(plan, settings, (cam, light, visible, bounds)),
        }
    }

    fn stand_in(
        &self,
        plan: ShadowPlan,
        settings: &MethodSettings,
        (cam, light, visible, bounds): (
            &Camera,
            &Light,
            Option<(f64, f64)>,
            Option<&crate::math::Aabb>,
        ),
    ) -> ShadowPlan {
        if !(self.on && settings.method.always_paged()) {
            return plan;
        }
        let uniform = MethodSettings {
            method: Method::Uniform,
            ..*settings
        };
        crate::math::build_plan_visible(cam, light, bounds, visible, &uniform).unwrap_or(plan)
    }
}

/// The measured max m of the pixels that `plan`'s fitted subdivisions shade, the fallback
/// map's left out and in a paged plan those whose tile has no page (the coarse page's; the
/// CPU's rule at each pixel's point, `points` with their pixel indices into `px`), and the
/// share of the drawn pixels left out for want of a page.
fn fitted_max_m(
    plan: &ShadowPlan,
    points: &[(usize, DVec3)],
    px: &[super::super::headless::MeasuredPixel],
) -> (f64, f64) {
    let (mut max, mut coarse, mut drawn) = (0.0f64, 0usize, 0usize);
    for (k, p) in points {
        let Some(s) = px.get(*k).filter(|s| s.drawn && s.m > 0.0) else {
            continue;
        };
        drawn += 1;
        let i = s.subdivision as usize;
        if Some(i) == plan.fallback {
            continue;
        }
        if plan.paged() && plan.page_at(i, *p).is_none() {
            coarse += 1;
            continue;
        }
        max = max.max(f64::from(s.m));
    }
    (max, coarse as f64 / drawn.max(1) as f64)
}

/// The `q` quantile (nearest rank) of `v`; 0 for an empty slice.
pub fn quantile(v: &[f64], q: f64) -> f64 {
    if v.is_empty() {
        return 0.0;
    }
    let mut s = v.to_vec();
    s.sort_by(f64::total_cmp);
    let rank = (q * s.len() as f64).ceil().max(1.0) as usize;
    s[rank.min(s.len()) - 1]
}

/// Heading of the motion section in `bench.md`.
pub const SECTION: &str = "## Motion: shimmer against sharpness";

fn report(records: &[MotionRecord], sw: &MotionSweep, adapter: &str, secs: f64) -> String {
    let mut md = format!(
        "{SECTION}\n\n{} runs on {adapter} in {secs:.0} s: {} frames per path at {}x{}, atlas \
         {}, every method at its default and its stable variant. Probes: the surfaces seen at \
         the first frame's pixels that face the light; a flip is a probe seen in two consecutive \
         frames whose hard shadow test changed (beyond its exact visibility's change, on the \
         light path). Camera paths at the demo's speed (a 60 s loop, 60 frames a second); the \
         light path turns the light {LIGHT_DEG_PER_FRAME} degrees a frame. `frame ms` is plan + \
         frame on the CPU.\n\n",
        records.len(),
        sw.frames,
        sw.size.0,
        sw.size.1,
        sw.atlas
    );
    md.push_str("![Flips per frame against max m, per path and method](motion.png)\n\n");
    md.push_str(
        "| scene | path | angle | method | stable | flips mean % | flips p99 % | PCF change | max m mean | max m worst | max m mean without the fallback and coarse pages | frame ms | rebuilds | probes seen | texel changes % | pages (kept by a cache) |\n\
         |---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|\n",
    );
    for r in records {
        md.push_str(&format!(
            "| {} | {} | {:.0} | {}{} | {} | {:.3} | {:.3} | {:.4} | {:.3} | {:.3} | {:.3} | {:.1} | {}/{} | {:.0}% | {:.2} | {} |\n",
            r.scene,
            r.path,
            r.light_view_angle_deg,
            r.method.name(),
            r.k.map(|k| format!(" k{k}")).unwrap_or_default(),
            match (r.stable, r.variant) {
                (false, "pages") => format!("no (pages, {} frames)", r.paged_frames),
                (false, "pages cached") => {
                    format!("no (pages cached, {} frames)", r.paged_frames)
                }
                (false, "cached") => format!("no ({} frames paged, cached)", r.paged_frames),
                (false, _) if r.method.always_paged() => {
                    format!("no ({} frames paged)", r.paged_frames)
                }
                (false, _) => "no".to_string(),
                (true, "default") => "yes".to_string(),
                (true, v) => format!("yes ({v})"),
            },
            100.0 * r.flip_mean,
            100.0 * r.flip_p99,
            r.pcf_delta_mean,
            r.max_m_mean,
            r.max_m_worst,
            r.max_m_fitted_mean,
            r.frame_ms,
            r.rebuilds,
            r.frames,
            100.0 * r.seen_mean,
            100.0 * r.texel_change_mean,
            match (r.pages_mean, r.pages_kept_mean, r.pages_drawn_mean) {
                (Some(p), Some(k), Some(d)) => {
                    format!("{p:.0} ({:.0}%), {d:.0} drawn", 100.0 * k)
                }
                (Some(p), Some(k), None) => format!("{p:.0} ({:.0}%)", 100.0 * k),
                _ => "-".to_string(),
            },
        ));
    }
    md.push_str(&coverage(records));
    md.push_str(&pages_in_motion(records));
    md.push_str(&goal(records));
    md.push_str(&variants_table(records));
    md
}

/// The coverage along the paths of the plans fitted to the frame before's pixels.
fn coverage(records: &[MotionRecord]) -> String {
    let fitted: Vec<&MotionRecord> = records.iter().filter(|r| r.fit == Fit::Samples).collect();
    let with_samples: usize = fitted.iter().map(|r| r.sample_fitted).sum();
    let clean = fitted.iter().filter(|r| r.uncovered_frames == 0).count();
    let frames: usize = fitted.iter().map(|r| r.frames).sum();
    let bad: usize = fitted.iter().map(|r| r.uncovered_frames).sum();
    let mut md = format!(
        "\nCoverage in motion: every run but the stable ones fits each frame's plan to the pixels of the frame before, widened by the camera's motion (`src/math/samples.rs`, `widening`), seen from the turned light on the light path ({with_samples} frames). In {clean} of {} runs fitted to samples every pixel of every frame was covered (selects a subdivision and maps within {UNCOVERED_TOLERANCE} texel of its rectangle, points rebuilt from the depth buffer); {bad} of {frames} frames had a pixel that was not.",
        fitted.len()
    );
    if let Some(w) = fitted
        .iter()
        .max_by(|a, b| a.uncovered_worst.total_cmp(&b.uncovered_worst))
        .filter(|w| w.uncovered_worst > 0.0)
    {
        md += &format!(
            " Worst: {} {} path, {}, {:.3}% of a frame's pixels.",
            w.scene,
            w.path,
            w.method.name(),
            100.0 * w.uncovered_worst
        );
    }
    let back: usize = fitted.iter().map(|r| r.fallback_frames).sum();
    md += &format!(
        " A plan fitted to a moving camera's samples keeps a fallback map of the whole receiver volume in a strip of the atlas (1/{} of its side): a pixel its subdivision does not map into its rectangle takes it (pixels the frame before did not see: disocclusions, the image's edges). {back} of {frames} frames had pixels that took it",
        crate::math::FALLBACK_SHARE
    );
    if let Some(w) = fitted
        .iter()
        .max_by(|a, b| a.fallback_worst.total_cmp(&b.fallback_worst))
        .filter(|w| w.fallback_worst > 0.0)
    {
        md += &format!(
            "; at most {:.3}% of a frame's pixels ({} {} path, {})",
            100.0 * w.fallback_worst,
            w.scene,
            w.path,
            w.method.name()
        );
    }
    md + ".\n"
}

/// The paged runs along the camera paths: the pages a cache would keep from frame to frame,
/// and how often a probe's texel changes size, against the same method unpaged.
fn pages_in_motion(records: &[MotionRecord]) -> String {
    let mut md = format!(
        "\nPages in motion (camera paths): `texel changes %` is the mean share of the probes in \
         the view whose texel (the world width of the texel that shadows it) changed by more \
         than {TEXEL_CHANGE}x from the frame before (a level change is 2x); `kept by a cache` is \
         the mean share of a frame's pages that the frame before drew with the same content \
         (the same map into its own texels and the same sides, wherever the pool put them: a \
         cache that kept them would not draw them again; `src/math/pages/cache.rs`); the \
         same runs with the page cache on (`RenderSettings::cache_pages`, \
         `src/render/page_cache.rs`: a page is drawn only where the atlas does not hold its \
         content; fixed-size pages keep their slots, `PageMemory`) draw the pages said, in the \
         frame time said (median plan + frame on the CPU, against every page drawn); the plan's \
         time is the demo's in motion (the frame before's samples widened, the plan from the \
         last frame's choice, the pages from the frame before's marks; issue 31's budget is \
         100 us), the median over the path's frames."
    );
    let cached = |r: &MotionRecord| r.variant.ends_with("cached");
    for r in records
        .iter()
        .filter(|r| r.path == "camera" && r.pages_kept_mean.is_some() && !cached(r))
    {
        let twin = records.iter().find(|o| {
            cached(o)
                && o.path == r.path
                && o.scene == r.scene
                && o.method == r.method
                && o.light_view_angle_deg == r.light_view_angle_deg
        });
        let unpaged = records.iter().find(|o| {
            o.path == r.path
                && o.scene == r.scene
                && o.method == r.method
                && !o.stable
                && o.pages_mean.is_none()
                && o.light_view_angle_deg == r.light_view_angle_deg
        });
        md += &format!(
            " {} {}{}: {:.0} pages a frame, {:.0}% kept by a cache{}, texel changes {:.2}%{}, at most {:.3}% of a frame's pixels on no page of their tile; the plan with its pages {:.0} us a frame (90th percentile {:.0}){}.",
            r.scene,
            r.method.name(),
            if r.variant == "pages" { " paged" } else { "" },
            r.pages_mean.unwrap_or(0.0),
            100.0 * r.pages_kept_mean.unwrap_or(0.0),
            twin.map_or(String::new(), |t| format!(
                "; cached: {:.0} pages drawn a frame, frame {:.1} ms against {:.1} ms ({:.2}x)",
                t.pages_drawn_mean.unwrap_or(0.0),
                t.frame_ms,
                r.frame_ms,
                t.frame_ms / r.frame_ms
            )),
            100.0 * r.texel_change_mean,
            unpaged.map_or(String::new(), |u| format!(
                " (unpaged {:.2}%)",
                100.0 * u.texel_change_mean
            )),
            100.0 * r.off_pages_worst,
            r.plan_us,
            r.plan_us_p90,
            unpaged.map_or(String::new(), |u| format!(
                " against {:.0} us unpaged",
                u.plan_us
            )),
        );
    }
    md + "\n"
}

/// Stable SSM's margins compared (camera paths): geometric means over scenes and angles of
/// the flip rate (each floored at 1e-6, so a zero counts) and of the mean max m.
fn variants_table(records: &[MotionRecord]) -> String {
    let runs = |v: &str| -> Vec<&MotionRecord> {
        records
            .iter()
            .filter(|r| r.method == Method::Ssm && r.stable && r.path == "camera" && r.variant == v)
            .collect()
    };
    if runs("no widening").is_empty() {
        return String::new();
    }
    let geo =
        |v: &[f64]| (v.iter().map(|x| x.max(1e-6).ln()).sum::<f64>() / v.len().max(1) as f64).exp();
    let mut md = String::from(
        "\n### Stable SSM: what each idea is worth (camera paths)\n\n\
         Geometric means over the scenes and angles (flip rates floored at 1e-6 %).\n\n\
         | variant | push back | fov margin | growth | flips % | max m mean | rebuilt frames |\n\
         |---|---|---|---|---|---|---|\n",
    );
    let unstable: Vec<&MotionRecord> = records
        .iter()
        .filter(|r| r.method == Method::Ssm && !r.stable && r.path == "camera")
        .collect();
    let mut row = |name: &str, p: Option<StableParams>, rs: &[&MotionRecord]| {
        let flips: Vec<f64> = rs.iter().map(|r| 100.0 * r.flip_mean).collect();
        let m: Vec<f64> = rs.iter().map(|r| r.max_m_mean).collect();
        let rebuilt: u64 = rs.iter().map(|r| r.rebuilds).sum();
        let frames: usize = rs.iter().map(|r| r.frames).sum();
        let (pb, fov, g) = p.map_or(("-".into(), "-".into(), "-".into()), |p| {
            (
                format!("{}", p.push_back),
                format!("{}", p.fov_margin_deg),
                format!("{}", p.growth),
            )
        });
        md.push_str(&format!(
            "| {name} | {pb} | {fov} | {g} | {:.4} | {:.3} | {rebuilt}/{frames} |\n",
            geo(&flips),
            geo(&m)
        ));
    };
    row("not stable", None, &unstable);
    for (name, p) in variants() {
        row(name, Some(p), &runs(name));
    }
    md
}

/// The goal of the stable modes, per camera path at 5 degrees: stable SSM flickers no more than
/// stable cascades while its max m stays at least 3x below theirs.
pub fn goal(records: &[MotionRecord]) -> String {
    let mut md = String::from(
        "\n### Stable SSM against stable cascades (camera paths, 5 degrees)\n\n\
         Goal: SSM's stable mode flips no more than stabilised cascades, with a max m (mean over \
         frames) at least 3x below theirs.\n\n\
         | scene | ssm flips % | cascades flips % | cascades / ssm max m | flips met | 3x met |\n\
         |---|---|---|---|---|---|\n",
    );
    let find = |scene: &str, method: Method| {
        records.iter().find(|r| {
            r.scene == scene
                && r.method == method
                && r.stable
                && r.variant == "default"
                && r.path == "camera"
                && (r.light_view_angle_deg - 5.0).abs() < 1e-9
        })
    };
    let mut scenes: Vec<&str> = records.iter().map(|r| r.scene).collect();
    scenes.dedup();
    for scene in scenes {
        let (Some(s), Some(c)) = (find(scene, Method::Ssm), find(scene, Method::Cascades)) else {
            continue;
        };
        let ratio = c.max_m_mean / s.max_m_mean.max(1e-30);
        md.push_str(&format!(
            "| {scene} | {:.3} | {:.3} | {ratio:.2} | {} | {} |\n",
            100.0 * s.flip_mean,
            100.0 * c.flip_mean,
            if s.flip_mean <= c.flip_mean {
                "yes"
            } else {
                "no"
            },
            if ratio >= 3.0 { "yes" } else { "no" },
        ));
    }
    md
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn quantiles_by_nearest_rank() {
        let v: Vec<f64> = (1..=100).map(f64::from).collect();
        assert_eq!(quantile(&v, 0.99), 99.0);
        assert_eq!(quantile(&v, 1.0), 100.0);
        assert_eq!(quantile(&[], 0.5), 0.0);
        assert_eq!(quantile(&[3.0], 0.01), 3.0);
    }
}
