//! One configuration of the sweep measured: its plan timed, its frames timed, one measured
//! frame's error statistics, and the ray-cast ground truth (misclassified and uncovered
//! pixels).

use std::time::Instant;

use super::record::{PageRecord, Record};
use super::sweep::{Sweep, median, range};
use crate::math::build::samples::Samples;
use crate::math::error::texel::storage_factor;
use crate::math::{
    Camera, ChoiceMemory, Fit, Light, Method, MethodSettings, ShadowPlan, build_plan_samples,
    build_plan_samples_next, build_plan_visible, build_plan_visible_next,
};
use crate::platform::headless::{Gpu, Target, read_measure_image, render_frame, with_pages};
use crate::render::sample_bounds::SampleRead;
use crate::render::{GpuScene, RenderSettings, Renderer};
use crate::scene::Scene;
use crate::scene::raycast::Raycaster;

/// What the ray-cast ground truth says of the last measured frame (see [`misclassified`]).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct GroundTruth {
    /// Fraction of the lit-facing pixels whose shadow-map visibility (< 0.5 = shadowed)
    /// differs from exact ray casting.
    pub misclassified: f64,
    /// Fraction of the same lit-facing pixels that exact ray casting finds in shadow: what a
    /// renderer without shadows would misclassify (the scale `misclassified` is read on).
    pub shadowed: f64,
    /// Fraction of the drawn pixels whose ray-cast surface point the plan does not shadow
    /// correctly ([`crate::math::ShadowPlan::check_point`]: no subdivision, two, or outside
    /// its rectangle or depth range); 0 for a sound plan.
    pub uncovered: f64,
    /// The first such failure, for the report.
    pub first_uncovered: Option<String>,
    /// Sum over the drawn pixels of `1 / m^2`: the atlas texels under the pixels' beams (a
    /// pixel of error m covers about `1 / m^2` texels; texels under two pixels count twice).
    pub texels_seen: f64,
    /// The mean over the same pixels of `(max m / m)^2`: how unevenly the plan spends its
    /// texels (1 if every pixel had the largest m).
    pub spread: f64,
    /// Where the largest m is: the subdivision, the pixel's view depth over near and its
    /// distance in texels to the nearest edge of the subdivision's rectangle.
    pub max_at: Option<MaxAt>,
    /// Fraction of the drawn pixels the fallback map shadowed (0 without one).
    pub fallback_share: f64,
}

/// The pixel of the largest m in a measured frame (see [`GroundTruth::max_at`]).
#[derive(Clone, Debug, PartialEq)]
pub struct MaxAt {
    /// Its subdivision's label.
    pub region: String,
    /// Its view depth over the plan's near.
    pub depth_over_near: f64,
    /// Texels from its rectangle's nearest edge (0 on the edge).
    pub texels_from_edge: f64,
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
    let (mut wrong, mut total, mut dark) = (0usize, 0usize, 0usize);
    let (mut uncovered, mut hits) = (0usize, 0usize);
    let mut first_uncovered = None;
    let (mut texels_seen, mut seen_pixels, mut m_max) = (0.0, 0usize, 0.0f64);
    let mut on_fallback = 0usize;
    let fallback = plan.fallback.map(|f| f as u32);
    let mut max: Option<(f32, u32, glam::DVec3)> = None;
    for y in 0..h {
        for x in 0..w {
            let s = px[(y * w + x) as usize];
            if !s.drawn {
                continue;
            }
            if s.m > 0.0 {
                texels_seen += 1.0 / f64::from(s.m).powi(2);
                seen_pixels += 1;
                on_fallback += usize::from(Some(s.subdivision) == fallback);
                m_max = m_max.max(f64::from(s.m));
            }
            let nx = 2.0 * (f64::from(x) + 0.5) / f64::from(w) - 1.0;
            let ny = 1.0 - 2.0 * (f64::from(y) + 0.5) / f64::from(h);
            let dir = (cam.point_at(nx, ny, 1.0) - cam.position).normalize();
            let Some(hit) = rc.primary(cam.position, dir) else {
                continue;
            };
            hits += 1;
            if s.m > 0.0 && max.is_none_or(|(m, _, _)| s.m > m) {
                max = Some((s.m, s.subdivision, hit.position));
            }
            if let Err(e) = plan.check_point(hit.position, scene_size) {
                uncovered += 1;
                first_uncovered.get_or_insert(e);
            }
            if hit.normal.dot(-light.direction) <= 0.05 {
                continue;
            }
            total += 1;
            let truth = rc.shadowed(hit.position, hit.normal, light.direction, scale);
            dark += usize::from(truth);
            wrong += usize::from((s.visibility < 0.5) != truth);
        }
    }
    let fraction = |n: usize, of: usize| if of == 0 { 0.0 } else { n as f64 / of as f64 };
    let max_at = max.and_then(|(_, i, p)| {
        let s = plan.subdivisions.get(i as usize)?;
        let (t, _) = plan.atlas_coords(i as usize, p);
        let r = s.rect;
        let edge = (t.x - f64::from(r.x))
            .min(f64::from(r.x + r.w) - t.x)
            .min(t.y - f64::from(r.y))
            .min(f64::from(r.y + r.h) - t.y);
        Some(MaxAt {
            region: s.region.label(),
            depth_over_near: cam.view_depth(p) / plan.near,
            texels_from_edge: edge.max(0.0),
        })
    });
    Ok(GroundTruth {
        misclassified: fraction(wrong, total),
        shadowed: fraction(dark, total),
        uncovered: fraction(uncovered, hits),
        first_uncovered,
        texels_seen,
        spread: m_max * m_max * texels_seen / seen_pixels.max(1) as f64,
        max_at,
        fallback_share: fraction(on_fallback, seen_pixels),
    })
}

/// Builds a plan is timed over, at least: plans cost no GPU time, and a median of a sweep's
/// few frames would be a median of the first, cold-cache builds after the fresh one (the
/// demo plans every frame, so the steady state is the figure), and at least two turns of the
/// adaptive choice's probes ([`crate::math::ChoiceMemory`], a turn `k + 2` frames: 10 for
/// SSM's `k <= 8`).
pub(in crate::platform) const PLAN_FRAMES: usize = 24;

/// The plan of one configuration, timed over `frames` builds (at least [`PLAN_FRAMES`]): fitted to `visible` (the
/// visible depth range, or `None` for the bounds) or, for `Fit::Samples`, to the pixels of a
/// frame drawn with that plan first (what a frame's plan is fitted to in steady state: the
/// frame before's pixels; the build timed is the fitted one, pieces included).
fn timed_plan(
    (gpu, renderer, target, gs): (&Gpu, &mut Renderer, &Target, &GpuScene),
    (scene, cam, light, visible): (&Scene, &Camera, &Light, Option<(f64, f64)>),
    settings: &MethodSettings,
    fit: Fit,
    frames: usize,
) -> Result<(ShadowPlan, Vec<f64>, Vec<f64>), String> {
    let bounds = Some(&scene.bounds);
    let err = |e: crate::math::PlanError| e.to_string();
    let read = first_read(
        (gpu, renderer, target, gs),
        (scene, cam, light, visible),
        settings,
        fit,
    )?;
    // A paged plan keeps the fallback map: its tiles without a page take it.
    let fallback = settings.pages || settings.method.always_paged();
    let settings = &match &read {
        Some(r) if settings.method.always_paged() => MethodSettings {
            vsm_scale: vsm_scale(
                (gpu, renderer, target, gs),
                (scene, cam, light),
                settings,
                r,
            )?,
            ..*settings
        },
        _ => *settings,
    };
    let mut times = Vec::new();
    let mut fresh = Vec::new();
    let mut plan = None;
    // As the demo plans: each frame starts from the last one's choice (`ChoiceMemory`); the
    // first build starts afresh (a first frame, or changed settings).
    let mut memory = ChoiceMemory::default();
    // The plan fitted to the pixels read: the same camera's, so no fallback map is needed (but
    // for the pages).
    let fit_to = |r: &SampleRead, memory: &mut ChoiceMemory| {
        let samples = Samples::from_boxes(&r.plan, &r.boxes);
        build_plan_samples_next(cam, light, bounds, &samples, settings, fallback, memory)
            .map_err(err)
    };
    for f in 0..=frames.max(PLAN_FRAMES) {
        let t = Instant::now();
        plan = Some(match &read {
            Some(r) if !r.samples.pieces.is_empty() => fit_to(r, &mut memory)?,
            _ => build_plan_visible_next(cam, light, bounds, visible, settings, &mut memory)
                .map_err(err)?,
        });
        let us = t.elapsed().as_secs_f64() * 1e6;
        if f == 0 {
            fresh.push(us);
        } else {
            times.push(us);
        }
    }
    let mut plan = plan.ok_or("no plan built")?;
    // A paged plan's pixels outside its rectangles take the fallback map (a plan of rectangles
    // clamps them to its edge texels): as the demo's from its second frame on, the paged plan
    // is fitted once more, to the pixels its own subdivisions select (in the first fit, the
    // visible-depth plan's; one pixel in 38k fell outside in the quick sweep without this).
    if fallback && read.is_some() {
        let rs = RenderSettings {
            sample_bounds: true,
            ..Default::default()
        };
        if let Some(r) = render_frame(gpu, renderer, target, gs, &plan, cam, &rs)?.samples
            && !r.samples.pieces.is_empty()
        {
            plan = fit_to(&r, &mut memory)?;
        }
    }
    Ok((plan, times, fresh))
}

/// For `Fit::Samples`: the pixels of a frame drawn with the plan fitted to the visible depth
/// (what a frame's plan is fitted to in steady state: the frame before's pixels).
fn first_read(
    (gpu, renderer, target, gs): (&Gpu, &mut Renderer, &Target, &GpuScene),
    (scene, cam, light, visible): (&Scene, &Camera, &Light, Option<(f64, f64)>),
    settings: &MethodSettings,
    fit: Fit,
) -> Result<Option<SampleRead>, String> {
    if fit != Fit::Samples {
        return Ok(None);
    }
    let first = build_plan_visible(cam, light, Some(&scene.bounds), visible, settings)
        .map_err(|e| e.to_string())?;
    let rs = RenderSettings {
        sample_bounds: true,
        ..Default::default()
    };
    Ok(render_frame(gpu, renderer, target, gs, &first, cam, &rs)?.samples)
}

/// Virtual shadow maps' level scale as the pool decides it: the smallest (finest) scale whose
/// pages all fit, bisected on its logarithm over [1/16, 16] (each try a plan fitted to the
/// samples and once more to its own, as the measured plan is, drawn once with the marking pass
/// and paged), to 1% of the scale.
fn vsm_scale(
    (gpu, renderer, target, gs): (&Gpu, &mut Renderer, &Target, &GpuScene),
    (scene, cam, light): (&Scene, &Camera, &Light),
    settings: &MethodSettings,
    read: &SampleRead,
) -> Result<f64, String> {
    let samples = Samples::from_boxes(&read.plan, &read.boxes);
    let fits = |renderer: &mut Renderer, s: f64| -> Result<bool, String> {
        let settings = MethodSettings {
            vsm_scale: s,
            ..*settings
        };
        let build = |samples: &Samples| {
            build_plan_samples(cam, light, Some(&scene.bounds), samples, &settings, true)
                .map_err(|e| e.to_string())
        };
        let mut plan = build(&samples)?;
        // Fitted once more to its own pixels, as the measured plan is (`timed_plan`): its
        // levels' extents, and so its grid and its coarse pages, are that plan's.
        let rs = RenderSettings {
            sample_bounds: true,
            ..Default::default()
        };
        if let Some(r) = render_frame(gpu, renderer, target, gs, &plan, cam, &rs)?.samples
            && !r.samples.pieces.is_empty()
        {
            plan = build(&Samples::from_boxes(&r.plan, &r.boxes))?;
        }
        let paged = with_pages(gpu, renderer, target, gs, plan, cam)?;
        Ok(paged.pages.is_some_and(|p| p.dropped == 0))
    };
    let (mut lo, mut hi) = (-4.0f64, 4.0f64);
    if !fits(renderer, hi.exp2())? {
        return Ok(hi.exp2());
    }
    while hi - lo > 0.0144 {
        let mid = 0.5 * (lo + hi);
        if fits(renderer, mid.exp2())? {
            hi = mid;
        } else {
            lo = mid;
        }
    }
    Ok(hi.exp2())
}

/// A paged plan's frame with the page cache on and the camera still: the median of `frames`
/// frames after one that drew every page, each keeping them all (what a still camera costs a
/// paged plan that caches its pages, as virtual shadow maps do), ms; `None` without pages.
fn cached_frame_ms(
    (gpu, renderer, target, gs): (&Gpu, &mut Renderer, &Target, &GpuScene),
    plan: &ShadowPlan,
    cam: &Camera,
    rs: &RenderSettings,
    frames: usize,
) -> Result<Option<f64>, String> {
    if !plan.paged() {
        return Ok(None);
    }
    // As the demo's still view: its marks still serve its plan, so it marks none again
    // (`crate::math::pages::marks_still_serve`).
    let rs = RenderSettings {
        cache_pages: true,
        mark_pages: 0,
        ..*rs
    };
    render_frame(gpu, renderer, target, gs, plan, cam, &rs)?;
    let mut times = Vec::new();
    for _ in 0..frames.max(1) {
        times.push(render_frame(gpu, renderer, target, gs, plan, cam, &rs)?.frame_ms);
    }
    Ok(Some(median(&mut times)))
}

/// A paged configuration's plan with its pages (drawn once with the marking pass), the
/// allocation's CPU time in µs, from scratch and held (searched from the common error the
/// same marks gave a frame before, as the demo's every frame with a still camera); others as
/// they are.
fn paged(
    (gpu, renderer, target, gs): (&Gpu, &mut Renderer, &Target, &GpuScene),
    plan: ShadowPlan,
    cam: &Camera,
) -> Result<(ShadowPlan, Option<(f64, f64)>), String> {
    if plan.page_grid() == 0 {
        return Ok((plan, None));
    }
    // Marked once; the allocation timed on its own (median of a few).
    let marked = with_pages(gpu, renderer, target, gs, plan.clone(), cam)?;
    let rs = RenderSettings {
        sample_bounds: true,
        mark_pages: plan.page_grid(),
        ..Default::default()
    };
    let needs = render_frame(gpu, renderer, target, gs, &plan, cam, &rs)?
        .samples
        .and_then(|s| s.needs)
        .map(|(_, n)| n)
        .ok_or("no marks read")?;
    let fixed = plan.settings.method.always_paged();
    // Held: as the demo's every frame with a still camera, from what the same marks left a
    // frame before, two frames in (the first held search may still step below the error a
    // search from scratch stopped at, by the shelves' rounding: 5 packings instead of 2 on
    // the city at 5 degrees).
    let mut held = crate::math::pages::PageMemory::default();
    for _ in 0..2 {
        std::hint::black_box(plan.clone().with_pages_from(&needs, fixed, &mut held));
    }
    let time = |memory: &crate::math::pages::PageMemory| {
        let mut times: Vec<f64> = (0..5)
            .map(|_| {
                let mut memory = memory.clone();
                let t = Instant::now();
                let p = plan.clone().with_pages_from(&needs, fixed, &mut memory);
                std::hint::black_box(p);
                t.elapsed().as_secs_f64() * 1e6
            })
            .collect();
        median(&mut times)
    };
    let times = (time(&Default::default()), time(&held));
    Ok((marked, Some(times)))
}

/// The median of a pass's time over `passes`, where every frame timed it.
fn median_of(
    passes: &[crate::render::PassTimes],
    ms: impl Fn(&crate::render::PassTimes) -> Option<f64>,
) -> Option<f64> {
    let mut t: Option<Vec<f64>> = passes.iter().map(ms).collect();
    t.as_mut().filter(|t| !t.is_empty()).map(|t| median(t))
}

/// One configuration measured (see the module docs): its plan, timed frames, error statistics
/// and ray-cast ground truth, as a bench record.
pub(in crate::platform) fn measure_one(
    (gpu, renderer, target): (&Gpu, &mut Renderer, &Target),
    (scene, gpu_scene, rc, scale): (&Scene, &GpuScene, &Raycaster, f64),
    (cam, light, visible, angle): (&Camera, &Light, Option<(f64, f64)>, f64),
    settings: MethodSettings,
    fit: Fit,
    sw: &Sweep,
) -> Result<Record, String> {
    let (plan, mut plan_us, mut plan_fresh_us) = timed_plan(
        (gpu, renderer, target, gpu_scene),
        (scene, cam, light, visible),
        &settings,
        fit,
        sw.frames,
    )?;
    let (plan, alloc_us) = paged((gpu, renderer, target, gpu_scene), plan, cam)?;
    // Each fit's frames run the reduction it reads (its cost is part of the frame).
    let (depth_range, sample_bounds) = match fit {
        Fit::Samples => (false, true),
        f => f.reductions(),
    };
    let rs = RenderSettings {
        depth_range,
        sample_bounds,
        // A paged plan's frames mark the pages for the next (their cost is part of the frame).
        mark_pages: plan.page_grid(),
        ..Default::default()
    };
    let (mut frame_ms, mut shadow_ms, mut main_ms) = (Vec::new(), Vec::new(), Vec::new());
    let mut passes = Vec::new();
    let mut stats = None;
    for i in 0..sw.warmup + sw.frames {
        let f = render_frame(gpu, renderer, target, gpu_scene, &plan, cam, &rs)?;
        if i >= sw.warmup {
            frame_ms.push(f.frame_ms);
            if let Some(t) = f.pass_times {
                shadow_ms.push(t.shadow_ms);
                main_ms.push(t.main_ms);
                passes.push(t);
            }
        }
        stats = Some(f.stats);
    }
    let cached_ms = cached_frame_ms(
        (gpu, renderer, target, gpu_scene),
        &plan,
        cam,
        &rs,
        sw.frames,
    )?;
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
    let (k, xi) = super::record::method_params(&settings);
    Ok(Record {
        scene: scene.kind.name(),
        method: settings.method,
        k,
        xi,
        lambda: matches!(settings.method, Method::Cascades | Method::Zpw)
            .then_some(settings.lambda),
        tsm_focus: (settings.method == Method::Tsm).then_some(settings.tsm_focus),
        default: false,
        default_paged: false,
        one_xi: settings.one_xi && settings.method == Method::Ssm,
        atlas: settings.atlas_size,
        light_view_angle_deg: angle,
        fit,
        near: plan.near,
        far: plan.far,
        max_m: e.max_m,
        mean_m: e.mean_m,
        p95_m: e.p95_m,
        p99_m: e.p99_m,
        frac_m_gt_1: e.frac_m_gt_1,
        pixels: e.pixels,
        storage: storage_factor(e.max_m, settings.atlas_size, e.pixels),
        // The p99 is a histogram bin's upper edge, which can lie above the exact maximum.
        storage_p99: storage_factor(e.p99_m.min(e.max_m), settings.atlas_size, e.pixels),
        storage_paper: storage_factor(e.max_m_paper, settings.atlas_size, e.pixels),
        storage_unseen: f64::from(settings.atlas_size).powi(2) / truth.texels_seen.max(1e-300),
        storage_spread: truth.spread,
        max_m_at: truth.max_at.as_ref().map_or(String::new(), |a| {
            format!(
                "{}, z {:.2} near, {:.1} texels from its edge",
                a.region, a.depth_over_near, a.texels_from_edge
            )
        }),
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
        shadowed: truth.shadowed,
        uncovered: truth.uncovered,
        shadow_ms: (!shadow_ms.is_empty()).then(|| median(&mut shadow_ms.clone())),
        samples_ms: median_of(&passes, |t| t.samples_ms),
        marks_ms: median_of(&passes, |t| t.marks_ms),
        main_ms: (!main_ms.is_empty()).then(|| median(&mut main_ms)),
        error_ms,
        frame_ms: median(&mut frame_ms.clone()),
        frame_ms_range: range(&frame_ms),
        shadow_ms_range: (!shadow_ms.is_empty()).then(|| range(&shadow_ms)),
        plan_us: median(&mut plan_us),
        plan_fresh_us: median(&mut plan_fresh_us),
        subdivisions: plan.subdivisions.len(),
        overdraw: stats.overdraw,
        shadow_draws: stats.draws.0,
        pages: plan.pages.as_ref().map(|p| PageRecord {
            grid: p.grid,
            fixed: settings.method.always_paged(),
            page_texels: settings
                .method
                .always_paged()
                .then_some(settings.page_texels),
            vsm_scale: settings
                .method
                .always_paged()
                .then_some(plan.settings.vsm_scale),
            pages: p.pages.len(),
            coarse_pages: p.coarse.iter().flatten().count(),
            asked: p.asked,
            dropped: p.dropped,
            pool_use: p.pool_use(),
            target_m: p.target_m,
            table_bytes: p.table_bytes(),
            alloc_us: alloc_us.map_or(0.0, |t| t.0),
            alloc_held_us: alloc_us.map_or(0.0, |t| t.1),
            frame_cached_ms: cached_ms.unwrap_or(f64::NAN),
            fallback_share: truth.fallback_share,
            pays: crate::math::pages::pages_pay(&plan),
        }),
    })
}
