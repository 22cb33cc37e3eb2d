//! Pages (`ssm::math::pages`), end to end on the GPU: the marking pass, the allocation, the
//! shadow pass per page and the lookup through the page table, checked against the ray-cast
//! ground truth (every pixel covered), against closed forms the shaders do not share (a page
//! `k` times finer per axis divides a pixel's m by `k`; a virtual shadow map level of texel
//! `2^L` gives a pixel of view depth `z` exactly `m = 2^L / (w z)`), and against the plan it
//! was paged from.

use crate::common::gpu_or_skip;
use ssm::math::{
    Camera, Light, Method, MethodSettings, ShadowPlan, build_plan, build_plan_samples,
};
use ssm::platform::bench::misclassified;
use ssm::platform::headless::{Gpu, Target, read_measure_image, render_frame, with_pages};
use ssm::render::error::ErrorStats;
use ssm::render::{GpuScene, PageDraws, RenderSettings, Renderer, ViewMode};
use ssm::scene::raycast::Raycaster;
use ssm::scene::{Scene, SceneKind};

const W: u32 = 256;
const H: u32 = 192;

struct Setup {
    gpu: Gpu,
    renderer: Renderer,
    target: Target,
    scene: Scene,
    gs: GpuScene,
    cam: Camera,
}

fn setup(test: &str) -> Option<Setup> {
    let gpu = gpu_or_skip(test)?;
    let renderer = Renderer::new(
        &gpu.device,
        &gpu.queue,
        ssm::platform::headless::COLOR_FORMAT,
    );
    let target = Target::new(&gpu.device, W, H);
    let scene = Scene::build(SceneKind::City, 0);
    let gs = GpuScene::new(&gpu.device, &gpu.queue, &scene).expect("scene");
    let cam = scene
        .camera
        .camera(f64::from(W) / f64::from(H), f64::from(H));
    Some(Setup {
        gpu,
        renderer,
        target,
        scene,
        gs,
        cam,
    })
}

/// The plan of `settings` fitted to the pixels of a first frame, with the fallback map (what a
/// paged plan's tiles without a page take).
fn fitted(s: &mut Setup, light: &Light, settings: &MethodSettings) -> ShadowPlan {
    let bounds = Some(&s.scene.bounds);
    let first = build_plan(&s.cam, light, bounds, settings).expect("plan");
    let rs = RenderSettings {
        sample_bounds: true,
        ..Default::default()
    };
    let f = render_frame(
        &s.gpu,
        &mut s.renderer,
        &s.target,
        &s.gs,
        &first,
        &s.cam,
        &rs,
    )
    .expect("frame");
    let samples = f.samples.expect("the reduction ran").samples;
    build_plan_samples(&s.cam, light, bounds, &samples, settings, true).expect("fitted plan")
}

/// The measured frame of `plan`: its error statistics and per-pixel measurements.
fn measured(
    s: &mut Setup,
    plan: &ShadowPlan,
) -> (ErrorStats, Vec<ssm::platform::headless::MeasuredPixel>) {
    let rs = RenderSettings {
        measure: true,
        ..Default::default()
    };
    let f =
        render_frame(&s.gpu, &mut s.renderer, &s.target, &s.gs, plan, &s.cam, &rs).expect("frame");
    let (_, _, px) = read_measure_image(&s.gpu, &s.renderer).expect("measure image");
    (f.error.expect("measured"), px)
}

/// The ray-cast coverage of `plan`: no pixel's surface point left unshadowed.
fn assert_covered(s: &Setup, light: &Light, plan: &ShadowPlan, what: &str) {
    let rc = Raycaster::new(&s.scene);
    let size = s.scene.bounds.diagonal();
    let truth = misclassified(
        &s.gpu,
        &s.renderer,
        &rc,
        &s.cam,
        light,
        plan,
        1e-4 * size,
        size,
    )
    .expect("ground truth");
    assert_eq!(
        truth.uncovered, 0.0,
        "{what}: uncovered pixels ({:?})",
        truth.first_uncovered
    );
}

/// Virtual shadow maps at a 1K atlas at level scale `s`: the setting the VSM tests share.
fn vsm_1k(s: f64) -> MethodSettings {
    MethodSettings {
        method: Method::Vsm,
        atlas_size: 1024,
        vsm_scale: s,
        ..Default::default()
    }
}

/// SSM k 3 at a 1K atlas with pages: the setting the paged SSM tests share.
fn ssm_k3_paged() -> MethodSettings {
    MethodSettings {
        method: Method::Ssm,
        k: 3,
        atlas_size: 1024,
        pages: true,
        ..Default::default()
    }
}

/// The pages and the coarse pages of `plan`'s `pages` apart, every one inside the pool, and
/// the coarse pages there.
fn assert_apart_in_the_pool(plan: &ShadowPlan, pages: &ssm::math::pages::Pages) {
    let pool = ssm::math::pages::alloc::pool(plan);
    let rects: Vec<_> = pages
        .pages
        .iter()
        .map(|p| p.rect)
        .chain(pages.coarse.iter().flatten().copied())
        .collect();
    assert!(rects.len() > pages.pages.len(), "coarse pages packed");
    for (a, p) in rects.iter().enumerate() {
        assert!(
            p.x + p.w <= pool.x + pool.w && p.y + p.h <= pool.y + pool.h,
            "{p:?}"
        );
        for q in &rects[a + 1..] {
            assert!(!p.overlaps(q), "{p:?} overlaps {q:?}");
        }
    }
}

/// SSM k 3 on the city at 45 degrees, paged: every pixel covered, each pixel's m in its page
/// the unpaged plan's divided by the page's scale (between its two axes' `k`), no pixel above
/// the allocation's common error by more than the texels' shear allows, the pages in the
/// pool, and the largest m at most half the unpaged plan's at the same atlas.
#[test]
fn pages_inside_ssm_give_each_pixel_the_texels_it_needs() {
    let Some(mut s) = setup("pages_inside_ssm") else {
        return;
    };
    let light = Light::from_view_angle(&s.cam, 45f64.to_radians(), 0.5);
    let settings = ssm_k3_paged();
    let plan = fitted(&mut s, &light, &settings);
    assert!(
        plan.fallback.is_some(),
        "a paged plan needs its fallback map"
    );
    let paged = with_pages(
        &s.gpu,
        &mut s.renderer,
        &s.target,
        &s.gs,
        plan.clone(),
        &s.cam,
    )
    .expect("paged");
    let pages = paged.pages.clone().expect("pages");
    assert!(pages.pages.len() > 10, "{} pages", pages.pages.len());
    assert_eq!(pages.dropped, 0, "every tile asked got a page");
    assert!(pages.used_texels <= pages.pool_texels);
    assert_apart_in_the_pool(&plan, &pages);
    let (before, px0) = measured(&mut s, &plan);
    let (after, px1) = measured(&mut s, &paged);
    assert_covered(&s, &light, &paged, "paged ssm");
    let fallback = paged.fallback.expect("fallback") as u32;
    let (mut checked, mut on_fallback, mut worst, mut outside) = (0usize, 0usize, 0f64, 0usize);
    let (w, h) = (f64::from(W), f64::from(H));
    let rc = Raycaster::new(&s.scene);
    for (k, (a, b)) in px0.iter().zip(&px1).enumerate() {
        if !(a.drawn && b.drawn) || a.m <= 0.0 || b.m <= 0.0 {
            continue;
        }
        if b.subdivision == fallback {
            on_fallback += 1;
            continue;
        }
        worst = worst.max(f64::from(b.m));
        if a.subdivision != b.subdivision {
            continue;
        }
        // The page of the pixel's surface point (ray cast, the plan's f64 tile rule) and its
        // scale per axis: a page k_x by k_y times finer divides the texel's widths by k_x
        // and k_y, so the ratio of the two m lies between them.
        let (x, y) = (f64::from(k as u32 % W), f64::from(k as u32 / W));
        let ndc = (2.0 * (x + 0.5) / w - 1.0, 1.0 - 2.0 * (y + 0.5) / h);
        let dir = (s.cam.point_at(ndc.0, ndc.1, 1.0) - s.cam.position).normalize();
        let Some(hit) = rc.primary(s.cam.position, dir) else {
            continue;
        };
        let i = b.subdivision as usize;
        let Some(page) = paged.page_at(i, hit.position) else {
            continue;
        };
        // A page holds its span of the tile's cells (`share` of it per axis).
        let r = paged.subdivisions[i].rect;
        let g = f64::from(pages.grid);
        let c = f64::from(ssm::math::plan::pages::CELLS);
        let share = |lo: u32, hi: u32| f64::from(hi + 1 - lo) / c;
        let kx = g * f64::from(page.rect.w) / (f64::from(r.w) * share(page.span[0], page.span[2]));
        let ky = g * f64::from(page.rect.h) / (f64::from(r.h) * share(page.span[1], page.span[3]));
        let ratio = f64::from(a.m) / f64::from(b.m);
        if ratio < kx.min(ky) * 0.99 || ratio > kx.max(ky) * 1.01 {
            outside += 1;
        }
        checked += 1;
    }
    assert!(checked > 10_000, "{checked} pixels compared");
    // A pixel on a tile's edge may take the neighbour's page on the GPU (f32) and this one on
    // the CPU (f64).
    assert!(
        outside * 100 < checked,
        "{outside} of {checked} pixels' m not divided by their page's scale"
    );
    assert!(
        on_fallback * 200 < checked,
        "{on_fallback} pixels on the fallback map of {checked}"
    );
    eprintln!(
        "ssm k3 paged: max m {:.3} (fitted pages {:.3}), target {:.3}, unpaged {:.3}; {} pages, \
         pool use {:.2}, fallback pixels {on_fallback}",
        after.max_m,
        worst,
        pages.target_m,
        before.max_m,
        pages.pages.len(),
        pages.pool_use()
    );
    assert!(
        worst <= pages.target_m * 1.25,
        "max m {worst} in the pages against the common error {}",
        pages.target_m
    );
    assert!(
        worst <= 0.5 * before.max_m,
        "paged max m {worst} against {} unpaged",
        before.max_m
    );
}

/// Virtual shadow maps on the city at 45 degrees: every pixel covered, and every pixel off the
/// fallback map gets the closed form's m: a level of texel `2^L` gives view depth `z`
/// `m = 2^L / (w z)`, in `(s / 2, s]` for the level its depth selects.
#[test]
fn virtual_shadow_map_levels_give_each_pixel_m_between_half_s_and_s() {
    let Some(mut s) = setup("vsm_levels") else {
        return;
    };
    let light = Light::from_view_angle(&s.cam, 45f64.to_radians(), 0.5);
    let scale = 1.5;
    let settings = vsm_1k(scale);
    let plan = fitted(&mut s, &light, &settings);
    assert!(
        plan.subdivisions.len() >= 4,
        "{} levels",
        plan.subdivisions.len()
    );
    let paged = with_pages(&s.gpu, &mut s.renderer, &s.target, &s.gs, plan, &s.cam).expect("paged");
    let pages = paged.pages.clone().expect("pages");
    let (stats, px) = measured(&mut s, &paged);
    assert_covered(&s, &light, &paged, "vsm");
    let fallback = paged.fallback.expect("fallback") as u32;
    let (mut checked, mut lo, mut hi) = (0usize, f64::INFINITY, 0f64);
    for p in px
        .iter()
        .filter(|p| p.drawn && p.m > 0.0 && p.subdivision != fallback)
    {
        lo = lo.min(f64::from(p.m));
        hi = hi.max(f64::from(p.m));
        checked += 1;
    }
    eprintln!(
        "vsm s {scale}: m in [{lo:.3}, {hi:.3}], max m {:.3}; {} pages of {}, dropped {}, pool \
         use {:.2}",
        stats.max_m,
        pages.pages.len(),
        pages.asked,
        pages.dropped,
        pages.pool_use()
    );
    assert!(checked > 10_000, "{checked} pixels");
    assert!(hi <= scale * 1.01, "max m {hi} above s = {scale}");
    assert!(lo >= 0.5 * scale * 0.99, "min m {lo} below s / 2");
}

/// The marking pass (`cs_mark`) against a CPU marking of the same depth buffer
/// ([`crate::common::cpu_marks`] of each drawn pixel's point rebuilt in f64 by `depth_points`). Every tile the CPU marks
/// the GPU marks, with a need no lower (the GPU also marks each pixel's seam neighbours and
/// the tiles within half a texel, so it may take a neighbour's larger need) and within 2% in
/// nine tiles of ten; a tile the GPU marks and the CPU does not lies next to one both mark
/// but for a few (seams).
#[test]
fn the_marking_pass_marks_the_tiles_a_cpu_marking_of_its_depth_buffer_finds() {
    use ssm::platform::headless::{depth_points, read_depth_image};
    use std::collections::HashMap;
    let Some(mut s) = setup("marking_against_cpu") else {
        return;
    };
    let light = Light::from_view_angle(&s.cam, 45f64.to_radians(), 0.5);
    let settings = ssm_k3_paged();
    let plan = fitted(&mut s, &light, &settings);
    let grid = plan.page_grid();
    assert!(grid > 0);
    let gpu = marks_of(&mut s, &plan);
    let (w, h, depth) = read_depth_image(&s.gpu, &s.renderer).expect("depth");
    let marks = crate::common::cpu_marks(&plan, &s.cam, &depth_points(&s.cam, (w, h), &depth));
    let mut cpu: HashMap<(usize, u32, u32), glam::DVec2> = HashMap::new();
    for i in 0..plan.subdivisions.len() {
        for b in 0..grid {
            for a in 0..grid {
                if let Some(n) = marks.at(i, a, b) {
                    cpu.insert((i, a, b), n);
                }
            }
        }
    }
    assert!(cpu.len() > 50, "{} tiles marked on the CPU", cpu.len());
    let (mut close, mut extra, mut lonely) = (0usize, 0usize, 0usize);
    for (&(i, a, b), want) in &cpu {
        let got = gpu
            .at(i, a, b)
            .unwrap_or_else(|| panic!("tile ({a}, {b}) of {i}: CPU need {want}, not marked"));
        assert!(
            got.x >= want.x * 0.99 && got.y >= want.y * 0.99,
            "tile ({a}, {b}) of {i}: GPU need {got} below the CPU's {want}"
        );
        if got.x <= want.x * 1.02 && got.y <= want.y * 1.02 {
            close += 1;
        }
    }
    assert_cells_hold_the_cpus(&plan, &gpu, &marks, &cpu);
    let subs = gpu.need.len() / (grid * grid) as usize;
    for i in 0..subs {
        for b in 0..grid {
            for a in 0..grid {
                if gpu.at(i, a, b).is_none() || cpu.contains_key(&(i, a, b)) {
                    continue;
                }
                extra += 1;
                let near = (-1i64..=1).any(|db| {
                    (-1i64..=1).any(|da| {
                        let (x, y) = (i64::from(a) + da, i64::from(b) + db);
                        x >= 0 && y >= 0 && cpu.contains_key(&(i, x as u32, y as u32))
                    })
                });
                // Else a seam's other side (the pixel's point within the tolerance of
                // another subdivision's planes): a few only.
                lonely += usize::from(!near);
            }
        }
    }
    eprintln!(
        "marks: {} tiles on the CPU, {close} within 2% on the GPU, {extra} more on the GPU \
         ({lonely} with no CPU-marked neighbour)",
        cpu.len()
    );
    assert!(
        close * 10 >= cpu.len() * 9,
        "{close} of {} tiles within 2%",
        cpu.len()
    );
    assert!(
        lonely * 50 <= cpu.len(),
        "{lonely} tiles marked on the GPU far from any the CPU marks"
    );
}

/// The marking pass's cells against the CPU's (see the caller): each tile's span holds the
/// CPU's (its pixels' cells), and the spans' texels (the allocation's weights) are within 15%
/// of the CPU's and below the whole tiles' (the GPU's reach of `MARK_TEXELS` and both ends of
/// a pixel's depth make its spans a little wider: how many tiles are within their reach and
/// a cell of the CPU's on every side is printed).
fn assert_cells_hold_the_cpus(
    plan: &ShadowPlan,
    gpu: &ssm::math::plan::pages::PageNeeds,
    marks: &ssm::math::plan::pages::PageNeeds,
    cpu: &std::collections::HashMap<(usize, u32, u32), glam::DVec2>,
) {
    let grid = plan.page_grid();
    let (mut tight, mut partial, mut areas) = (0usize, 0usize, (0f64, 0f64, 0f64));
    for (&(i, a, b), want) in cpu {
        // The cells: the GPU's span holds the CPU's (its pixels' cells), and is at most a
        // cell wider on a side (its reach of MARK_TEXELS, both ends of a pixel's depth).
        let at = (i * grid as usize + b as usize) * grid as usize + a as usize;
        let (g_span, c_span) = (gpu.span(at), marks.span(at));
        assert!(
            g_span[0] <= c_span[0]
                && g_span[1] <= c_span[1]
                && g_span[2] >= c_span[2]
                && g_span[3] >= c_span[3],
            "tile ({a}, {b}) of {i}: GPU cells {g_span:?} miss the CPU's {c_span:?}"
        );
        // The reach in cells of this subdivision's rectangle, and a cell for rounding.
        let r = plan.subdivisions[i].rect;
        let cells = f64::from(grid * ssm::math::plan::pages::CELLS);
        let reach = |side: u32| 1 + (0.5 * cells / f64::from(side.max(1))).ceil() as u32;
        let wider = (0..2).all(|k| {
            let allowed = reach(if k == 0 { r.w } else { r.h });
            c_span[k] - g_span[k] <= allowed && g_span[k + 2] - c_span[k + 2] <= allowed
        });
        tight += usize::from(wider);
        partial += usize::from(c_span != ssm::math::plan::pages::WHOLE);
        // Weighted as the allocation weighs them: the texels the tile's page takes at error
        // 1, `n step` per axis (the CPU's need for both).
        let texels = want.x * want.y * f64::from(r.w) * f64::from(r.h) / f64::from(grid * grid);
        let c2 = f64::from(ssm::math::plan::pages::CELLS.pow(2));
        let area = |s: [u32; 4]| f64::from((s[2] + 1 - s[0]) * (s[3] + 1 - s[1])) / c2;
        areas.0 += texels * area(g_span);
        areas.1 += texels * area(c_span);
        areas.2 += texels;
    }
    eprintln!(
        "cells: {tight} of {} tiles within their reach of the CPU's, {partial} not whole; \
         page texels at error 1 over the spans {:.0} on the GPU, {:.0} on the CPU, {:.0} whole",
        cpu.len(),
        areas.0,
        areas.1,
        areas.2
    );
    assert!(
        areas.0 <= 1.15 * areas.1 && areas.0 <= 0.95 * areas.2,
        "the GPU's spans hold {:.0} texels, the CPU's {:.0}, the whole tiles {:.0}",
        areas.0,
        areas.1,
        areas.2
    );
    assert!(
        partial * 4 >= cpu.len(),
        "{partial} of {} tiles' pixels cover less than the tile",
        cpu.len()
    );
}

/// Virtual shadow maps degenerate to the uniform map: with the view's depths inside one
/// level's slab and that level's pages as large as the pool holds whole (256 texels, the
/// level 2 x 2 of them: the world-fixed grid has a page corner at the city's centre, so no
/// level there is one page), every pixel's visibility and m equal those of a plain
/// orthographic map over the level's square at its resolution (512 texels). The reference
/// matrix is built here from the light's basis and the square (not by `vsm` or the page
/// factor); the square is checked to be whole pages of the world-fixed grid, `2^L` per texel.
/// A page table one page off, or a page factor one texel off, breaks the equality.
#[test]
fn a_virtual_shadow_map_of_one_level_equals_the_uniform_map_of_its_square() {
    use glam::{DMat4, DVec4};
    let Some(mut s) = setup("vsm_one_level") else {
        return;
    };
    let light = Light::from_view_angle(&s.cam, 45f64.to_radians(), 0.5);
    let p = 256u32;
    // Depths in one octave, and a level scale that starts a level just before the near plane.
    s.cam.near = 12.0;
    s.cam.far = 21.0;
    let (level, plan) = one_level(&mut s, &light, p);
    let grid = plan.page_grid();
    assert_eq!(plan.fallback, Some(1), "the level, then the fallback map");
    let sub = &plan.subdivisions[0];
    assert!(
        matches!(sub.region, ssm::math::Region::Level { level: l, grid: g } if l == level && g == grid),
        "{:?}",
        sub.region
    );
    // The level's square in the light plane: the virtual rectangle's corners taken back.
    let r = f64::from(plan.atlas_size);
    let inverse = sub.clip_from_world.inverse();
    let uv_at = |tx: f64, ty: f64| {
        let world = inverse * DVec4::new(2.0 * tx / r - 1.0, 1.0 - 2.0 * ty / r, 0.5, 1.0);
        let l = plan.light_from_world * (world / world.w);
        glam::DVec2::new(l.x, l.y)
    };
    let pf = f64::from(grid * p);
    let corners = [
        uv_at(0.0, 0.0),
        uv_at(pf, 0.0),
        uv_at(0.0, pf),
        uv_at(pf, pf),
    ];
    let lo = corners.iter().fold(glam::DVec2::INFINITY, |a, c| a.min(*c));
    let hi = corners
        .iter()
        .fold(glam::DVec2::NEG_INFINITY, |a, c| a.max(*c));
    let texel = 2f64.powi(level);
    let extent = pf * texel;
    for d in [hi.x - lo.x, hi.y - lo.y] {
        assert!(
            (d / extent - 1.0).abs() < 1e-6,
            "square {d} against {extent}"
        );
    }
    let page = f64::from(p) * texel;
    for c in [lo.x / page, lo.y / page] {
        assert!(
            (c - c.round()).abs() < 1e-6,
            "corner {c} pages off the grid"
        );
    }
    // The uniform map over that square: u, v to the page's texels, depth as the level's.
    let row = |k: usize| plan.light_from_world.row(k);
    let scale = 2.0 * pf / (extent * r);
    let x = row(0) * scale + DVec4::new(0.0, 0.0, 0.0, -lo.x * scale - 1.0);
    let y = -(row(1) * scale) + DVec4::new(0.0, 0.0, 0.0, lo.y * scale + 1.0);
    let ortho =
        DMat4::from_cols(x, y, sub.clip_from_world.row(2), sub.clip_from_world.row(3)).transpose();
    let mut uniform = plan.clone();
    uniform.subdivisions[0].clip_from_world = ortho;
    let paged = with_pages(&s.gpu, &mut s.renderer, &s.target, &s.gs, plan, &s.cam).expect("paged");
    let pages = paged.pages.clone().expect("pages");
    assert!(
        !pages.pages.is_empty() && pages.pages.len() <= (grid * grid) as usize,
        "{:?}",
        pages.pages
    );
    assert_eq!(pages.dropped, 0);
    for page in &pages.pages {
        assert_eq!((page.rect.w, page.rect.h), (p, p), "{page:?}");
    }
    let (_, a) = measured(&mut s, &paged);
    let (_, b) = measured(&mut s, &uniform);
    let (mut compared, mut differ, mut flipped) = (0usize, 0usize, 0usize);
    for (a, b) in a.iter().zip(&b) {
        if !(a.drawn && b.drawn) || a.subdivision != 0 || b.subdivision != 0 {
            continue;
        }
        compared += 1;
        let m = (a.m - b.m).abs() > 1e-3 * a.m.max(b.m);
        let v = (a.visibility - b.visibility).abs() > 0.02;
        differ += usize::from(m || v);
        flipped += usize::from((a.visibility < 0.5) != (b.visibility < 0.5));
    }
    eprintln!(
        "vsm level {level}, {} pages of {p} texels: {compared} pixels, {differ} differ from the \
         uniform map, {flipped} change class",
        pages.pages.len()
    );
    assert!(compared > 10_000, "{compared} pixels compared");
    assert!(
        differ * 1000 <= compared,
        "{differ} of {compared} pixels differ"
    );
}

/// A virtual shadow map's plan of the setup's camera whose depths all lie in one level of at
/// most 2 x 2 pages of `p` texels, and that level: the level scale tried at each level
/// starting just before the near plane.
fn one_level(s: &mut Setup, light: &Light, p: u32) -> (i32, ShadowPlan) {
    let w = 2.0 * s.cam.tan_half_fov_y() / s.cam.height_px;
    let mut found = None;
    for level in -8..8 {
        let scale = 2f64.powi(level) / (w * s.cam.near) * 1.001;
        if !(0.25..=16.0).contains(&scale) {
            continue;
        }
        let settings = MethodSettings {
            page_texels: p,
            ..vsm_1k(scale)
        };
        let plan = fitted(s, light, &settings);
        let levels: Vec<_> = plan
            .subdivisions
            .iter()
            .enumerate()
            .filter(|(i, _)| plan.fallback != Some(*i))
            .collect();
        let grid = plan.page_grid();
        if levels.len() == 1 && grid <= 2 && levels[0].1.rect.w == grid * p {
            found = Some((level, plan));
            break;
        }
    }
    found.expect("a level scale giving one level of at most 2 x 2 pages")
}

/// Pages allocated from the marks of one camera, drawn from a camera turned 6 degrees (a
/// plan fitted to the turned camera's own pixels, so that only the pages are a frame late):
/// a pixel whose tile got no page takes its subdivision's coarse page on the GPU where the
/// CPU's rule (`ShadowPlan::select`, `map_at`) sends it, with the coarse page's closed form
/// (its m the unpaged plan's over the coarse page's scale `k = e.wh / r.wh`, between its two
/// axes'); and without coarse pages (the plan's taken away) the same pixels take the fallback
/// map on both. Every pixel is covered, and the pixels off their pages are shadowed as the
/// ray cast finds them but at their texels' edges.
#[test]
fn a_pixel_whose_tile_got_no_page_last_frame_takes_the_coarse_page_or_the_fallback() {
    let Some(mut s) = setup("pages_fallback") else {
        return;
    };
    let light = Light::from_view_angle(&s.cam, 45f64.to_radians(), 0.5);
    let settings = ssm_k3_paged();
    let before = s.cam;
    let turn = glam::DQuat::from_axis_angle(s.cam.up, 6f64.to_radians());
    s.cam.forward = turn * s.cam.forward;
    let plan = fitted(&mut s, &light, &settings);
    let after = s.cam;
    s.cam = before;
    let paged = with_pages(&s.gpu, &mut s.renderer, &s.target, &s.gs, plan, &before)
        .expect("paged from the camera before the turn");
    s.cam = after;
    let scale = paged.pages.as_ref().map_or(0, |p| p.coarse_scale);
    assert!(scale >= ssm::math::pages::COARSE, "coarse scale {scale}");
    let mut unpaged = paged.clone();
    unpaged.pages = None;
    let (_, px0) = measured(&mut s, &unpaged);
    let (_, px) = measured(&mut s, &paged);
    assert_covered(&s, &light, &paged, "pages a frame late");
    let late = off_their_pages(&s, &light, &paged, &px, Some(&px0));
    let mut without = paged.clone();
    if let Some(p) = without.pages.as_mut() {
        p.coarse.clear();
    }
    let (_, px) = measured(&mut s, &without);
    assert_covered(&s, &light, &without, "pages a frame late, no coarse pages");
    let fell_back = off_their_pages(&s, &light, &without, &px, None);
    assert_eq!(late, fell_back, "the same pixels are off their pages");
}

/// The pixels of a measured frame of `plan` whose tile has no page (their subdivision holds
/// them inside its rectangle): each shaded as the CPU selects it (the coarse page, or the
/// fallback map without one), with `unpaged` the unpaged plan's pixels the coarse page's m;
/// most pixels agree with the CPU, and the off-page pixels' shadows with the ray cast. Returns
/// how many there were. (A pixel within half a texel of a tile that has a page takes that page
/// on the GPU: finer than unpaged, it is counted apart, a few.)
fn off_their_pages(
    s: &Setup,
    light: &Light,
    plan: &ShadowPlan,
    px: &[ssm::platform::headless::MeasuredPixel],
    unpaged: Option<&[ssm::platform::headless::MeasuredPixel]>,
) -> usize {
    use ssm::math::plan::output::{FALLBACK_TEXELS, select};
    let rc = Raycaster::new(&s.scene);
    let fallback = plan.fallback.expect("fallback");
    let scale = 1e-4 * s.scene.bounds.diagonal();
    let (mut total, mut agree, mut off, mut lit_facing, mut wrong) = (0, 0, 0, 0, 0);
    let (mut outside, mut neighbour, mut off_cells) = (0, 0, 0);
    let (w, h) = (f64::from(W), f64::from(H));
    for (k, p) in px.iter().enumerate() {
        if !p.drawn {
            continue;
        }
        let (x, y) = (f64::from(k as u32 % W), f64::from(k as u32 / W));
        let ndc = (2.0 * (x + 0.5) / w - 1.0, 1.0 - 2.0 * (y + 0.5) / h);
        let dir = (s.cam.point_at(ndc.0, ndc.1, 1.0) - s.cam.position).normalize();
        let Some(hit) = rc.primary(s.cam.position, dir) else {
            continue;
        };
        total += 1;
        let cpu = plan.select(hit.position).expect("a subdivision");
        agree += usize::from(cpu as u32 == p.subdivision);
        let own = select(&plan.subdivisions, hit.position).expect("a subdivision");
        if own == fallback
            || cpu as u32 != p.subdivision
            || !plan.maps_inside(own, hit.position, FALLBACK_TEXELS)
            || plan.page_at(own, hit.position).is_some()
        {
            continue;
        }
        // Off its page's cells (the tile has a page, holding only the cells its pixels
        // covered a frame before) or in a tile without one.
        let pages = plan.pages.as_ref().expect("pages");
        let (t, _) = plan.atlas_coords(own, hit.position);
        let r = &plan.subdivisions[own].rect;
        off_cells += usize::from(
            ssm::math::plan::pages::tile_of(r, pages.grid, t, FALLBACK_TEXELS)
                .is_some_and(|(a, b)| pages.page(own, a, b).is_some()),
        );
        match (plan.coarse_page(own), unpaged) {
            (Some(c), Some(u)) => {
                assert_eq!(cpu, own, "a pixel with a coarse page keeps its subdivision");
                let r = plan.subdivisions[own].rect;
                let (kx, ky) = (
                    f64::from(c.w) / f64::from(r.w),
                    f64::from(c.h) / f64::from(r.h),
                );
                let ratio = f64::from(u[k].m) / f64::from(p.m);
                if u[k].subdivision as usize != own
                    || ratio < kx.min(ky) * 0.99
                    || ratio > kx.max(ky) * 1.01
                {
                    if ratio >= 0.99 {
                        // As fine as unpaged or finer (a virtual shadow map's pages are its
                        // level's resolution): the GPU took a neighbour's page within half a
                        // texel of its tile, a rule the CPU does not mirror.
                        neighbour += 1;
                        continue;
                    }
                    outside += 1;
                }
            }
            _ => assert_eq!(cpu, fallback, "a pixel without a coarse page falls back"),
        }
        off += 1;
        if hit.normal.dot(-light.direction) > 0.05 {
            lit_facing += 1;
            let truth = rc.shadowed(hit.position, hit.normal, light.direction, scale);
            wrong += usize::from((p.visibility < 0.5) != truth);
        }
    }
    eprintln!(
        "a frame late: {off} of {total} pixels off their pages ({off_cells} in a tile with a \
         page, off its cells; {outside} off the coarse page's m, {neighbour} on a neighbour's \
         page); {agree} agree with the CPU; {wrong} of {lit_facing} lit-facing misclassified"
    );
    // Matched pages hold their tiles' cells; a virtual shadow map's are whole tiles.
    let spans = !plan.settings.method.always_paged();
    assert!(
        !spans || off_cells > 50,
        "{off_cells} pixels off their tile's page's cells"
    );
    assert!(
        neighbour * 10 <= off,
        "{neighbour} of {off} on a neighbour's page"
    );
    assert!(off > 200, "{off} pixels without a page");
    assert!(agree * 1000 >= total * 995, "{agree} of {total} agree");
    assert!(
        outside * 50 <= off,
        "{outside} of {off} off the coarse page's m"
    );
    assert!(
        wrong * 20 <= lit_facing,
        "{wrong} of {lit_facing} misclassified"
    );
    off
}

/// The texel width the motion bench follows (`ssm::math::pages::cache::texel_width_at`)
/// against virtual shadow maps' closed form: a point that selects level `L` lies under a
/// texel `2^L` world units wide (the level's map is orthographic), on points along the view
/// through at least three levels.
#[test]
fn the_texel_width_at_a_point_is_its_levels_two_to_the_l() {
    use ssm::math::pages::cache::texel_width_at;
    let scene = Scene::build(SceneKind::City, 0);
    let cam = scene
        .camera
        .camera(f64::from(W) / f64::from(H), f64::from(H));
    let light = Light::from_view_angle(&cam, 45f64.to_radians(), 0.5);
    let settings = MethodSettings {
        method: Method::Vsm,
        atlas_size: 1024,
        ..Default::default()
    };
    let plan = build_plan(&cam, &light, Some(&scene.bounds), &settings).expect("plan");
    let mut levels = std::collections::BTreeSet::new();
    let mut z = cam.near * 1.01;
    while z < cam.far {
        for (x, y) in [(0.0, 0.0), (0.5, -0.5), (-0.7, 0.3)] {
            let p = cam.point_at(x, y, z);
            let Some(i) = plan.select(p) else { continue };
            let ssm::math::Region::Level { level, .. } = plan.subdivisions[i].region else {
                continue;
            };
            let want = 2f64.powi(level);
            let got = texel_width_at(&plan, p).expect("a texel");
            assert!(
                (got / want - 1.0).abs() < 1e-4,
                "z {z}: {got} against 2^{level}"
            );
            levels.insert(level);
        }
        z *= 1.13;
    }
    assert!(levels.len() >= 3, "levels {levels:?}");
}

/// A plan whose every tile asks for a page, more than a plan may allocate (SSM k 8, a grid of
/// 15 that cannot be coarsened): the neediest `MAX_PAGES` get one, and everything the plan
/// draws (those pages, a coarse page per subdivision, the fallback map) fits the shadow pass.
/// Seen failing with the pass holding the pages and one more (4119 draws against 4096).
#[test]
fn the_shadow_pass_holds_every_page_coarse_page_and_the_fallback() {
    use ssm::math::pages::{MAX_PAGES, PageNeeds};
    let scene = Scene::build(SceneKind::City, 0);
    let cam = scene
        .camera
        .camera(f64::from(W) / f64::from(H), f64::from(H));
    let light = Light::from_view_angle(&cam, 45f64.to_radians(), 0.5);
    let settings = MethodSettings {
        method: Method::Ssm,
        k: 8,
        adaptive: false,
        atlas_size: 4096,
        pages: true,
        page_grid: 15,
        ..Default::default()
    };
    let plan = build_plan(&cam, &light, Some(&scene.bounds), &settings).expect("plan");
    let g = 15usize;
    let needs = PageNeeds {
        grid: 15,
        need: (0..plan.subdivisions.len() * g * g)
            .map(|k| [1.0 + (k % 7) as f32, 1.0 + (k % 5) as f32])
            .collect(),
        cells: Vec::new(),
    };
    assert!(needs.marked() > MAX_PAGES, "{} tiles ask", needs.marked());
    let paged = plan.with_pages(&needs, false);
    let pages = paged.pages.as_ref().expect("pages");
    assert_eq!(pages.pages.len(), MAX_PAGES);
    let draws = paged.draws().len();
    assert!(
        draws > MAX_PAGES + 1,
        "{draws} draws: the coarse pages beside the pages"
    );
    assert!(
        draws <= ssm::render::MAX_DRAWS,
        "{draws} draws, the shadow pass holds {}",
        ssm::render::MAX_DRAWS
    );
}

/// The plan of fixed-size pages `settings` fitted to a first frame's pixels, paged from its own
/// marks with `memory` carried from the frame before (pages kept in their slots).
fn paged_by_its_marks(
    s: &mut Setup,
    light: &Light,
    settings: &MethodSettings,
    memory: &mut ssm::math::pages::PageMemory,
) -> ShadowPlan {
    let plan = fitted(s, light, settings);
    let needs = marks_of(s, &plan);
    plan.with_pages_from(&needs, true, memory)
}

/// The marking pass's marks of `plan`, read from one frame that draws it (the depth buffer of
/// that frame stays in `s.renderer`).
fn marks_of(s: &mut Setup, plan: &ShadowPlan) -> ssm::math::plan::pages::PageNeeds {
    let rs = RenderSettings {
        sample_bounds: true,
        mark_pages: plan.page_grid(),
        ..Default::default()
    };
    let f = render_frame(&s.gpu, &mut s.renderer, &s.target, &s.gs, plan, &s.cam, &rs)
        .expect("marking frame");
    f.samples.and_then(|m| m.needs).expect("marks read").1
}

/// Cached pages (`RenderSettings::cache_pages`, `src/render/page_cache.rs`): a virtual shadow
/// map along six frames of a turning camera, each frame paged from its own marks with its
/// pages kept in their slots (`PageMemory`), drawn by a renderer that draws only the pages its
/// atlas does not hold, shades every pixel as the same frames drawn in full; and most pages
/// are kept (the levels are fixed in the world: a turn of 1.5 degrees a frame keeps most of
/// the pages it needs). Seen failing with a page kept by its place alone (729 pixels differ)
/// and with a page drawn again over its place's old depths uncleared (48); 0 differ here.
#[test]
fn cached_pages_shade_every_pixel_as_pages_drawn_every_frame() {
    let Some(mut s) = setup("page_cache") else {
        return;
    };
    let light = Light::from_view_angle(&s.cam, 45f64.to_radians(), 0.5);
    let settings = vsm_1k(1.5);
    let mut cached = Renderer::new(
        &s.gpu.device,
        &s.gpu.queue,
        ssm::platform::headless::COLOR_FORMAT,
    );
    let mut memory = ssm::math::pages::PageMemory::default();
    let turn = glam::DQuat::from_axis_angle(s.cam.up, 1.5f64.to_radians());
    let (mut kept, mut drawn_pages, mut differ, mut pixels) = (0usize, 0usize, 0usize, 0usize);
    for f in 0..6 {
        if f > 0 {
            s.cam.forward = turn * s.cam.forward;
        }
        let paged = paged_by_its_marks(&mut s, &light, &settings, &mut memory);
        let rs = RenderSettings {
            measure: true,
            cache_pages: true,
            ..Default::default()
        };
        let frame = render_frame(&s.gpu, &mut cached, &s.target, &s.gs, &paged, &s.cam, &rs)
            .expect("cached frame");
        let (_, _, px_cached) = read_measure_image(&s.gpu, &cached).expect("measure image");
        let (_, px) = measured(&mut s, &paged);
        let n = paged.pages.as_ref().map_or(0, |p| p.pages.len());
        if f > 0 {
            kept += frame.stats.pages_kept;
            drawn_pages += n;
        } else {
            assert_eq!(frame.stats.pages_kept, 0, "a first frame keeps nothing");
        }
        for (a, b) in px.iter().zip(&px_cached).filter(|(a, _)| a.drawn) {
            pixels += 1;
            let same_m = (a.m - b.m).abs() <= 1e-3 * a.m.abs().max(1e-3);
            differ += usize::from(!same_m || (a.visibility - b.visibility).abs() > 0.02);
        }
    }
    eprintln!(
        "page cache: {kept} of {drawn_pages} pages kept over five frames; {differ} of {pixels} \
         pixels differ"
    );
    assert!(pixels > 100_000, "{pixels} pixels");
    assert!(
        differ * 20_000 <= pixels,
        "{differ} of {pixels} pixels differ from the frames drawn in full"
    );
    assert!(
        kept * 2 >= drawn_pages,
        "only {kept} of {drawn_pages} pages kept"
    );
}

/// A virtual shadow map's pixel whose tile got no page (pages from the marks of a camera 6
/// degrees back) takes its level's coarse page, as the practitioners' maps fall back to a
/// coarser level, not the fallback map: its m is the level's own (the same plan paged from its
/// own marks) times the coarse page's scale, as the CPU selects it, its shadow as the ray
/// cast's; next to none takes the fallback map. Seen failing with the coarse pages left out of
/// fixed-size pages (coarse scale 0, and every such pixel on the fallback map).
#[test]
fn a_virtual_shadow_map_pixel_whose_tile_got_no_page_takes_its_levels_coarse_page() {
    let Some(mut s) = setup("vsm_coarse") else {
        return;
    };
    let light = Light::from_view_angle(&s.cam, 45f64.to_radians(), 0.5);
    let settings = vsm_1k(1.5);
    let before = s.cam;
    let turn = glam::DQuat::from_axis_angle(s.cam.up, 6f64.to_radians());
    s.cam.forward = turn * s.cam.forward;
    let plan = fitted(&mut s, &light, &settings);
    let after = s.cam;
    s.cam = before;
    let late = with_pages(
        &s.gpu,
        &mut s.renderer,
        &s.target,
        &s.gs,
        plan.clone(),
        &before,
    )
    .expect("paged from the camera before the turn");
    s.cam = after;
    let full = with_pages(&s.gpu, &mut s.renderer, &s.target, &s.gs, plan, &after)
        .expect("paged from its own marks");
    let pages = late.pages.as_ref().expect("pages");
    assert!(
        pages.coarse_scale >= ssm::math::pages::COARSE,
        "coarse scale {}",
        pages.coarse_scale
    );
    assert_eq!(
        full.pages.as_ref().map_or(1, |p| p.dropped),
        0,
        "every tile paged"
    );
    let (_, px_full) = measured(&mut s, &full);
    let (_, px) = measured(&mut s, &late);
    assert_covered(&s, &light, &late, "vsm pages a frame late");
    let off = off_their_pages(&s, &light, &late, &px, Some(&px_full));
    let fallback = late.fallback.expect("fallback") as u32;
    let fell = px
        .iter()
        .filter(|p| p.drawn && p.subdivision == fallback)
        .count();
    eprintln!("vsm a frame late: {fell} pixels on the fallback map, {off} off their pages");
    assert!(fell * 100 <= off, "{fell} pixels took the fallback map");
}

/// The atlas `renderer` draws for `plan` (`cache`: over what it kept from its last frame, the
/// page cache on), and the shadow pass's draw calls.
fn atlas_of(s: &Setup, renderer: &mut Renderer, plan: &ShadowPlan, cache: bool) -> (Vec<f32>, u32) {
    let rs = RenderSettings {
        cache_pages: cache,
        ..Default::default()
    };
    let f = render_frame(&s.gpu, renderer, &s.target, &s.gs, plan, &s.cam, &rs).expect("frame");
    let (_, _, atlas) = ssm::platform::headless::read_atlas_image(&s.gpu, renderer).expect("atlas");
    (atlas, f.stats.draws.0)
}

/// Texels of `a` and `b` whose depths differ by more than `tol`.
fn texels_apart(a: &[f32], b: &[f32], tol: f32) -> usize {
    assert_eq!(a.len(), b.len());
    a.iter()
        .zip(b)
        .filter(|(x, y)| (*x - *y).abs() > tol)
        .count()
}

/// `a` and `b` are the same atlas up to the rasteriser's rounding at triangle edges (a
/// clipped triangle's edges are its own to a rounding error, so a texel centre on an edge
/// shared by two triangles may take the other one): at most one drawn texel in 500 apart by
/// more than 1e-6, and those apart by more than 1e-5 on a silhouette (a step in `b` within 4
/// texels at least half as deep) and at most one in 20,000 (measured: 10 instanced, 43 pulled,
/// of 3.8M).
fn assert_same_atlas(a: &[f32], b: &[f32], what: &str) {
    let drawn = a.iter().filter(|d| **d < 1.0).count();
    let (near, far) = (texels_apart(a, b, 1e-6), texels_apart(a, b, 1e-5));
    eprintln!("{what}: {near} texels apart by more than 1e-6, {far} by 1e-5, of {drawn} drawn");
    assert!(drawn > a.len() / 20, "{what}: {drawn} texels drawn");
    assert!(near * 500 <= drawn, "{what}: {near} texels apart by 1e-6");
    assert!(far * 20_000 <= drawn, "{what}: {far} texels apart by 1e-5");
    let side = (b.len() as f64).sqrt() as usize;
    assert_eq!(side * side, b.len());
    for (k, (x, y)) in a.iter().zip(b).enumerate() {
        let d = (x - y).abs();
        if d <= 1e-5 {
            continue;
        }
        let (r, c) = ((k / side) as i64, (k % side) as i64);
        let step = (-4..=4i64).any(|dr| {
            (-4..=4i64).any(|dc| {
                let (rr, cc) = (r + dr, c + dc);
                (0..side as i64).contains(&rr)
                    && (0..side as i64).contains(&cc)
                    && (b[rr as usize * side + cc as usize] - y).abs() >= 0.5 * d
            })
        });
        assert!(step, "{what}: texel {k} apart by {d} off any silhouette");
    }
}

/// The batched shadow pass of a paged plan (`src/render/shadow_pass.rs`: the scene's clusters
/// culled to the pages, an instanced draw per run of them, each instance a page clipped to its
/// rectangle by clip distances) draws the atlas the scissored pass draws (a draw per page and
/// run of whole objects), texel for texel, in a few times fewer draw calls: SSM's paged
/// default drawn in full, and a virtual shadow map cached along three frames of a turning
/// camera (the clears of redrawn and vacated pages batched too). Seen failing with a page's
/// left clip distance one texel in (61k texels apart), with the batched clears left out (45k in
/// the second frame), and with the pages' culling regions cut to their subdivision's region
/// (VSM: 225 texels apart, up to 0.85 in depth: clusters over a page's texels outside a fitted
/// region were culled, which whole objects' larger boxes had hidden).
#[test]
fn the_batched_shadow_pass_draws_the_atlas_the_scissored_pass_draws() {
    let Some(mut s) = setup("batched_shadow_pass") else {
        return;
    };
    if !s.renderer.batches_pages() {
        crate::common::skip("batched_shadow_pass", "the device has no clip distances");
        return;
    }
    let light = Light::from_view_angle(&s.cam, 45f64.to_radians(), 0.5);
    let renderer = |how| {
        let mut r = Renderer::new(
            &s.gpu.device,
            &s.gpu.queue,
            ssm::platform::headless::COLOR_FORMAT,
        );
        r.set_page_draws(how);
        r
    };
    let mut scissored = renderer(PageDraws::Scissored);
    let mut batched = renderer(PageDraws::Instanced);
    let ssm_paged = MethodSettings {
        pages: true,
        ..MethodSettings::default_for(Method::Ssm)
    };
    let plan = fitted(&mut s, &light, &ssm_paged);
    let plan = with_pages(&s.gpu, &mut s.renderer, &s.target, &s.gs, plan, &s.cam).expect("pages");
    let pages = plan.pages.as_ref().map_or(0, |p| p.pages.len());
    assert!(pages > 500, "{pages} pages");
    let (a, draws_batched) = atlas_of(&s, &mut batched, &plan, false);
    let (b, draws_scissored) = atlas_of(&s, &mut scissored, &plan, false);
    eprintln!(
        "batched shadow pass, SSM paged ({pages} pages): {draws_batched} draw calls against \
         {draws_scissored}"
    );
    assert_same_atlas(&a, &b, "SSM paged");
    assert!(
        draws_batched * 3 < draws_scissored,
        "{draws_batched} batched draw calls against {draws_scissored}"
    );
    // Cached: each frame draws only the pages the atlas does not hold, and clears first.
    let settings = vsm_1k(1.5);
    let turn = glam::DQuat::from_axis_angle(s.cam.up, 1.5f64.to_radians());
    let mut memory = ssm::math::pages::PageMemory::default();
    for f in 0..3 {
        if f > 0 {
            s.cam.forward = turn * s.cam.forward;
        }
        let paged = paged_by_its_marks(&mut s, &light, &settings, &mut memory);
        let (a, _) = atlas_of(&s, &mut batched, &paged, true);
        let (b, _) = atlas_of(&s, &mut scissored, &paged, true);
        assert_same_atlas(&a, &b, &format!("VSM cached, frame {f}"));
    }
}

/// The subdivisions view tints a paged plan's pages, every other tile darker so that the
/// pages read apart (`wgsl/main.wgsl`, `VIEW == 1`): the same plan drawn with its pages and
/// without them (the same subdivisions and tints) differs on the pixels of every other tile
/// in that view, and hardly at all in the final view (where only the shadows' texels differ).
/// Seen failing with the darkening left out (the two views then differ alike).
#[test]
fn the_subdivisions_view_tints_every_other_page_darker() {
    let Some(mut s) = setup("page_tints") else {
        return;
    };
    let light = Light::from_view_angle(&s.cam, 45f64.to_radians(), 0.5);
    let plan = fitted(&mut s, &light, &ssm_k3_paged());
    let needs = marks_of(&mut s, &plan);
    let paged =
        plan.clone()
            .with_pages_from(&needs, false, &mut ssm::math::pages::PageMemory::default());
    assert!(paged.pages.as_ref().is_some_and(|p| p.pages.len() > 20));
    assert!(plan.pages.is_none());
    let mut image = |plan: &ShadowPlan, view: ViewMode| {
        let rs = RenderSettings {
            view,
            ..Default::default()
        };
        render_frame(&s.gpu, &mut s.renderer, &s.target, &s.gs, plan, &s.cam, &rs)
            .expect("frame")
            .image
    };
    let apart = |a: &image::RgbaImage, b: &image::RgbaImage| {
        let n = a
            .pixels()
            .zip(b.pixels())
            .filter(|(p, q)| p.0.iter().zip(q.0).any(|(x, y)| x.abs_diff(y) > 8))
            .count();
        n as f64 / f64::from(W * H)
    };
    let tinted = apart(
        &image(&paged, ViewMode::Subdivisions),
        &image(&plan, ViewMode::Subdivisions),
    );
    let shaded = apart(
        &image(&paged, ViewMode::Final),
        &image(&plan, ViewMode::Final),
    );
    assert!(
        tinted > 0.1 && tinted > 4.0 * shaded,
        "pixels apart: {tinted} in the subdivisions view, {shaded} in the final view"
    );
}
