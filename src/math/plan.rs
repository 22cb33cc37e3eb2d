//! The one entry point [`build_plan`]: it assembles a plan by calling the methods
//! ([`super::single`], [`super::cascades`], [`super::ssm`], [`super::snapped`]) on one
//! [`Context`], lays their subdivisions out, predicts their errors and keeps what pays.

use glam::{DMat3, DMat4, DVec2, DVec3, DVec4};

use super::context::{Context, Draft, Overrides, context, empty_plan};
use super::layout::AtlasRect;
use super::output::splits_asked;
use super::samples::Samples;
use super::types::{Method, MethodSettings};
use super::{cascades, error, single, snapped, ssm};
use crate::math::geometry::frustum;
use crate::math::geometry::view::{Aabb, Camera, Light};
use crate::math::geometry::warp;

pub use super::context::VISIBLE_MARGIN;
pub use super::output::{
    CasterFootprint, Face, PlanChoice, PlanError, PredictedError, Region, ShadowPlan, Subdivision,
    UNUSED_PLANE, select, selection_score,
};

/// Builds the plan for one frame. `bounds` (the scene's casters and receivers) tightens the
/// fit; without it the whole view frustum is covered.
pub fn build_plan(
    camera: &Camera,
    light: &Light,
    bounds: Option<&Aabb>,
    settings: &MethodSettings,
) -> Result<ShadowPlan, PlanError> {
    build_plan_visible(camera, light, bounds, None, settings)
}

/// [`build_plan`], with the near and far distances also fitted to `visible_depth`: the smallest
/// and largest view depth of any visible pixel, read from the depth buffer of the previous
/// frame (as sample distribution shadow maps do, Lauritzen et al. 2011). Scene bounds are
/// conservative: a camera inside them (a walk through a forest) counts the air between it and
/// the ground as receivers, down to the near plane. The range is widened by [`VISIBLE_MARGIN`]
/// and ignored when it is not a finite, positive, ordered pair. Every method gets the same fit.
pub fn build_plan_visible(
    camera: &Camera,
    light: &Light,
    bounds: Option<&Aabb>,
    visible_depth: Option<(f64, f64)>,
    settings: &MethodSettings,
) -> Result<ShadowPlan, PlanError> {
    build_plan_with(
        camera,
        light,
        bounds,
        visible_depth,
        settings,
        &Overrides::default(),
    )
}

/// The plan fitted to the visible pixels `samples` (see [`super::samples`]): near and far to
/// their view-depth range (to the scene bounds with `fallback`), every region a method makes
/// to the pixels it holds. `samples` for
/// another light direction are ignored (the plan is [`build_plan`]'s). Stable plans hold their
/// own ranges and are not fitted.
///
/// `fallback`: for samples of an earlier frame, which a moving camera's new pixels may lie
/// outside of: the plan keeps a strip of the atlas ([`super::context::FALLBACK_SHARE`]) for a
/// uniform map of the whole receiver volume ([`Region::Fallback`]), which a point takes where
/// the subdivision selecting it does not map it into its rectangle (not where the plan has
/// [`MAX_FALLBACK_AT`] subdivisions already).
pub fn build_plan_samples(
    camera: &Camera,
    light: &Light,
    bounds: Option<&Aabb>,
    samples: &Samples,
    settings: &MethodSettings,
    fallback: bool,
) -> Result<ShadowPlan, PlanError> {
    let overrides = Overrides {
        samples: Some(samples),
        fallback,
        ..Default::default()
    };
    build_plan_with(camera, light, bounds, None, settings, &overrides)
}

/// The adaptive choice carried from one frame to the next, for a renderer that plans every
/// frame ([`build_plan_visible_next`], [`build_plan_samples_next`]).
///
/// Without it every plan builds and predicts every alternative (SSM: `k = 1, 2, 3`, each with
/// and without its sheared faces' warp, and the uniform map) and keeps the best. With it, a
/// plan builds the alternative the last frame kept, as it kept it (the same `k`, the same
/// faces unwarped), and **one** other, in turn: the kept `k` with its unwarping tried again,
/// then each other alternative. It switches only where the one tried is predicted lower by
/// more than [`HYSTERESIS`], so a camera that moves a little does not make the choice flip
/// between two nearly equal plans (no popping), and a frame costs about two builds, not all of
/// them. A better alternative is found within `k + 1` frames of becoming better (`k` the most
/// splits asked); where the kept alternative's predicted
/// maximum jumps by more than [`JUMP`] from the last frame's, every alternative is built
/// again. Other settings than the last frame's start afresh.
///
/// What a frame costs beyond that: the one other is, for SSM, only built (not predicted) where
/// its closed-form per-axis maximum already rules out a switch, and for the other methods
/// nothing in the kept alternative's turn (it would be the same plan); each packing starts from
/// the error the same candidate packed at in the last frame ([`super::layout::pack_from`]),
/// which the memory also keeps.
#[derive(Clone, Debug, Default)]
pub struct ChoiceMemory {
    last: Option<(MethodSettings, PlanChoice, f64)>,
    turn: u32,
    /// Where the last frames' packings settled, per candidate ([`super::layout::pack_from`]).
    packs: Vec<super::context::PackScale>,
}

/// The relative drop of the predicted maximum that makes [`ChoiceMemory`] switch from the
/// held alternative to the one it tried.
pub const HYSTERESIS: f64 = 0.02;

/// The relative rise of the held alternative's predicted maximum, from one frame to the
/// next, that makes [`ChoiceMemory`] build every alternative again.
pub const JUMP: f64 = 0.1;

/// What [`ChoiceMemory`] gives the next frame's choice.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Previous<'a> {
    pub choice: &'a PlanChoice,
    pub max_m: f64,
    pub turn: u32,
    pub packs: &'a [super::context::PackScale],
}

impl ChoiceMemory {
    /// Forgets the last choice (a new scene, a new path).
    pub fn forget(&mut self) {
        self.last = None;
        self.packs.clear();
    }

    fn previous(&self, settings: &MethodSettings) -> Option<Previous<'_>> {
        self.last
            .as_ref()
            .filter(|(s, _, _)| s == settings)
            .map(|(_, choice, max_m)| Previous {
                choice,
                max_m: *max_m,
                turn: self.turn,
                packs: &self.packs,
            })
    }

    /// The plan `build` makes from this memory's last choice for `settings`, remembered.
    fn plan(
        &mut self,
        settings: &MethodSettings,
        build: impl FnOnce(Option<Previous>) -> Result<ShadowPlan, PlanError>,
    ) -> Result<ShadowPlan, PlanError> {
        let plan = build(self.previous(settings));
        self.turn = self.turn.wrapping_add(1);
        self.last = match &plan {
            Ok(p) if !p.subdivisions.is_empty() => {
                Some((p.settings, p.choice.clone(), p.predicted_max_m))
            }
            _ => None,
        };
        self.packs = match (&plan, &self.last) {
            (Ok(p), Some(_)) => super::context::merged_pack_scales(&p.pack_scales, &self.packs),
            _ => Vec::new(),
        };
        plan
    }
}

/// [`build_plan_visible`], starting from the last frame's choice (see [`ChoiceMemory`]).
pub fn build_plan_visible_next(
    camera: &Camera,
    light: &Light,
    bounds: Option<&Aabb>,
    visible_depth: Option<(f64, f64)>,
    settings: &MethodSettings,
    memory: &mut ChoiceMemory,
) -> Result<ShadowPlan, PlanError> {
    memory.plan(settings, |previous| {
        let overrides = Overrides {
            previous,
            ..Default::default()
        };
        build_plan_with(camera, light, bounds, visible_depth, settings, &overrides)
    })
}

/// [`build_plan_samples`], starting from the last frame's choice (see [`ChoiceMemory`]).
pub fn build_plan_samples_next(
    camera: &Camera,
    light: &Light,
    bounds: Option<&Aabb>,
    samples: &Samples,
    settings: &MethodSettings,
    fallback: bool,
    memory: &mut ChoiceMemory,
) -> Result<ShadowPlan, PlanError> {
    memory.plan(settings, |previous| {
        let overrides = Overrides {
            samples: Some(samples),
            fallback,
            previous,
            ..Default::default()
        };
        build_plan_with(camera, light, bounds, None, settings, &overrides)
    })
}

/// [`build_plan`] with the prediction it replaced: the maxima sampled on each region and on
/// the frustum faces of narrowest pixel beams (see [`super::error::sampled_maxima`]), not
/// found on the receiver polytopes' edges. The tests' reference for the adaptive choice; about
/// ten times slower.
/// `samples`: fitted to them as [`build_plan_samples`] fits (with its `fallback`).
pub fn build_plan_sampled(
    camera: &Camera,
    light: &Light,
    bounds: Option<&Aabb>,
    samples: Option<(&Samples, bool)>,
    settings: &MethodSettings,
) -> Result<ShadowPlan, PlanError> {
    let overrides = Overrides {
        sampled: true,
        samples: samples.map(|s| s.0),
        fallback: samples.is_some_and(|s| s.1),
        ..Default::default()
    };
    build_plan_with(camera, light, bounds, None, settings, &overrides)
}

/// [`build_plan_visible`] with the stable planner's overrides.
pub(crate) fn build_plan_with(
    camera: &Camera,
    light: &Light,
    bounds: Option<&Aabb>,
    visible_depth: Option<(f64, f64)>,
    settings: &MethodSettings,
    overrides: &Overrides,
) -> Result<ShadowPlan, PlanError> {
    let mut ctx = match context(camera, light, bounds, visible_depth, settings, overrides)? {
        Ok(ctx) => ctx,
        Err(empty) => return Ok(empty),
    };
    let (subdivisions, mut choice) = choose(&mut ctx, overrides.previous);
    choice.empty = empty_slots(&ctx, &choice, subdivisions.len());
    let empty = empty_plan(&ctx);
    if subdivisions.is_empty() {
        return Ok(empty);
    }
    let predicted_max_m = max_m(&subdivisions);
    let predicted_max_m_paper = max_of(&subdivisions, |p| p.m_max_paper);
    let mut subdivisions = subdivisions;
    culling_regions(&ctx, &mut subdivisions);
    let fallback = with_fallback(&ctx, &mut subdivisions);
    let r2 = f64::from(settings.atlas_size).powi(2);
    let atlas_used = subdivisions
        .iter()
        .map(|s| s.rect.area() as f64)
        .sum::<f64>()
        / r2;
    let plan = ShadowPlan {
        subdivisions,
        predicted_max_m,
        predicted_max_m_paper,
        choice,
        atlas_used,
        ls_depth_range: (ctx.w_min, ctx.w_max),
        fallback,
        pack_scales: ctx.packs.take(),
        ..empty
    };
    debug_assert!(plan.is_finite(), "non-finite value in shadow plan");
    if !plan.is_finite() {
        return Err(PlanError(
            "internal error: the shadow plan has a non-finite value".into(),
        ));
    }
    Ok(plan)
}

/// The most subdivisions a plan may have for a fallback to be added (the renderer draws 32).
pub const MAX_FALLBACK_AT: usize = 31;

/// Appends the fallback map where the context reserved its strip: a uniform map of the
/// receivers before they were fitted, in the strip, never selected by its planes. Returns its
/// index.
fn with_fallback(ctx: &Context, subs: &mut Vec<Subdivision>) -> Option<usize> {
    let r = ctx.settings.atlas_size;
    let c = ctx.reserved;
    if c == 0 || subs.is_empty() || subs.len() > MAX_FALLBACK_AT || ctx.unfitted_hull.len() < 3 {
        return None;
    }
    // The strip is free unless a squeeze was refused (see `squeezed`).
    if subs.iter().any(|s| s.rect.y + s.rect.h > r - c) {
        return None;
    }
    let gutter = ctx.settings.gutter.min(c / 2);
    let rect = AtlasRect {
        x: 0,
        y: r - c + gutter,
        w: r,
        h: c - gutter,
    };
    let origin = ctx.basis.project(ctx.fitted.position);
    let draft = Draft {
        region: Region::Fallback,
        h: warp::fit_axis_warp(&ctx.unfitted_hull, origin, DVec2::Y, 0.0),
        planes: [super::output::NEVER_PLANE; 4],
        ls_region: ctx.unfitted_hull.clone(),
        alpha: ctx.fitted.far / ctx.fitted.near,
        n: None,
        unit_error: None,
        transposed: false,
    };
    subs.push(assemble(ctx, draft, rect));
    Some(subs.len() - 1)
}

/// A sample-fitted plan's casters are culled against what each rectangle covers (widened by
/// [`super::output::FALLBACK_TEXELS`], within the receivers' hull before fitting), not the
/// fitted region alone: a point that maps into a rectangle (every pixel, and with a fallback a
/// new pixel within half a texel of it) may lie a little outside the region its warp was
/// fitted to, and a caster over it must still be drawn. Without samples, unchanged.
fn culling_regions(ctx: &Context, subs: &mut [Subdivision]) {
    if ctx.samples.is_none() || ctx.unfitted_hull.len() < 3 {
        return;
    }
    let pad = DVec2::splat(super::output::FALLBACK_TEXELS);
    let uv = (ctx.basis.u, ctx.basis.v);
    for s in subs.iter_mut() {
        let r = s.rect;
        let lo = DVec2::new(f64::from(r.x), f64::from(r.y)) - pad;
        let hi = DVec2::new(f64::from(r.x + r.w), f64::from(r.y + r.h)) + pad;
        let atlas = ctx.settings.atlas_size;
        let covered = super::samples::cut_to_texels(s, atlas, uv, (lo, hi), &ctx.unfitted_hull);
        if covered.len() >= 3 {
            s.ls_region = covered;
        }
    }
}

/// The rectangles laid out over the whole atlas moved into the rows above the fallback's
/// strip (rows scaled by `(R - c) / R`, rounded down: rectangles disjoint before are disjoint
/// after, as the map of rows is monotone). Where a rectangle would lose its last row the
/// rectangles are left as they are, and the plan gets no fallback ([`with_fallback`] finds
/// the strip taken).
fn squeezed(ctx: &Context, rects: Vec<AtlasRect>) -> Vec<AtlasRect> {
    let (r, c) = (u64::from(ctx.settings.atlas_size), u64::from(ctx.reserved));
    if c == 0 {
        return rects;
    }
    let row = |y: u32| (u64::from(y) * (r - c) / r) as u32;
    let out: Vec<AtlasRect> = rects
        .iter()
        .map(|a| {
            let (y0, y1) = (row(a.y), row(a.y + a.h));
            AtlasRect {
                y: y0,
                h: y1 - y0,
                ..*a
            }
        })
        .collect();
    if out.iter().any(|a| a.h == 0) {
        rects
    } else {
        out
    }
}

/// The subdivisions the kept method would have made that it left out for holding no receivers
/// ([`PlanChoice::empty`]): SSM's lit side faces times the `k` kept, cascades' `k`, one map
/// otherwise, less those built. (A face that is back-facing or edge-on is no subdivision.)
fn empty_slots(ctx: &Context, choice: &PlanChoice, built: usize) -> u32 {
    let slots = match ctx.settings.method {
        _ if choice.uniform_fallback => 1,
        Method::Ssm => {
            let lit = frustum::lit_side_faces(&ctx.fitted, ctx.d_view);
            lit.iter().filter(|&&l| l).count() as u32 * choice.kept_k.max(1)
        }
        Method::Cascades | Method::Zpw => choice.kept_k.max(1),
        _ => 1,
    };
    slots.saturating_sub(built as u32)
}

/// The smallest relative drop of the predicted maximum that justifies one more split.
pub const MIN_SPLIT_GAIN: f64 = 0.01;

/// The largest of one predicted figure over the subdivisions (0 when there are none).
fn max_of(subs: &[Subdivision], f: impl Fn(&PredictedError) -> f64) -> f64 {
    subs.iter().map(|s| f(&s.predicted)).fold(0.0, f64::max)
}

fn max_m(subs: &[Subdivision]) -> f64 {
    max_of(subs, |p| p.m_max)
}

/// The subdivisions of `ctx.settings` as they are: drafts, layout, predicted errors.
fn build_method(ctx: &Context) -> Vec<Subdivision> {
    let settings = &ctx.settings;
    if settings.stable && matches!(settings.method, Method::Uniform | Method::Cascades) {
        let (drafts, rects) = snapped::snapped_maps(ctx);
        return assemble_all(ctx, drafts, rects);
    }
    let (drafts, rects) = match settings.method {
        Method::Uniform | Method::Lispsm | Method::Tsm => {
            let r = settings.atlas_size;
            (
                vec![single::build(ctx)],
                vec![AtlasRect {
                    x: 0,
                    y: 0,
                    w: r,
                    h: r,
                }],
            )
        }
        Method::Cascades | Method::Zpw => {
            let (drafts, rects) = cascades::build(ctx, true);
            let rects = squeezed(ctx, rects);
            let s = &ctx.settings;
            let (drafts, on_grid) = if s.method == Method::Zpw && s.adaptive && s.predict {
                unwarped_where_better(ctx, drafts, &rects)
            } else {
                (drafts, None)
            };
            return packed_cascades(ctx, drafts, rects, on_grid);
        }
        Method::Ssm => ssm::build(ctx),
    };
    assemble_all(ctx, drafts, squeezed(ctx, rects))
}

fn assemble_all(ctx: &Context, drafts: Vec<Draft>, rects: Vec<AtlasRect>) -> Vec<Subdivision> {
    let mut subdivisions = assembled(ctx, drafts, rects);
    predict_all(ctx, &mut subdivisions);
    subdivisions
}

/// The drafts in their rectangles, not predicted (see [`assemble`]).
fn assembled(ctx: &Context, drafts: Vec<Draft>, rects: Vec<AtlasRect>) -> Vec<Subdivision> {
    drafts
        .into_iter()
        .zip(rects)
        .map(|(draft, rect)| assemble(ctx, draft, rect))
        .collect()
}

/// The predicted maxima of assembled subdivisions (see [`error::predict`]).
fn predict_all(ctx: &Context, subdivisions: &mut [Subdivision]) {
    if ctx.settings.predict {
        error::predict(
            &ctx.prediction,
            &ctx.basis,
            &ctx.fitted,
            ctx.settings.atlas_size,
            subdivisions,
        );
    } else {
        for s in subdivisions.iter_mut() {
            // The closed form where there is one (SSM), else nothing predicted.
            s.predicted.m_max = s.predicted.m_max_paper;
        }
    }
}

/// `zpw`'s uniform fallback per slab: each slab keeps its LiSPSM warp unless its orthographic
/// map is predicted lower on the same grid cell (the slabs of both builds are the same, in the
/// same order: emptiness does not depend on the warp). Also returns the kept slabs assembled
/// on the grid, predicted (`None` where nothing was compared).
fn unwarped_where_better(
    ctx: &Context,
    warped: Vec<Draft>,
    grid: &[AtlasRect],
) -> (Vec<Draft>, Option<Vec<Subdivision>>) {
    if warped.iter().all(|d| d.n.is_none()) {
        return (warped, None);
    }
    let plain = cascades::unwarped(ctx, &warped);
    let with = assemble_all(ctx, warped.clone(), grid.to_vec());
    let without = assemble_all(ctx, plain.clone(), grid.to_vec());
    let (drafts, on_grid) = warped
        .into_iter()
        .zip(plain)
        .zip(with.into_iter().zip(without))
        .map(|((w, p), (sw, sp))| {
            if sp.predicted.m_max < sw.predicted.m_max {
                (p, sp)
            } else {
                (w, sw)
            }
        })
        .unzip();
    (drafts, Some(on_grid))
}

/// Cascades in equal grid cells, or packed at the smallest common error as SSM's rectangles
/// are ([`super::layout::pack`]), whichever predicts the lower maximum. A cascade is an
/// orthographic map (texels unsheared), so its demand at unit resolution along each atlas
/// axis is its predicted error there times the cell's side.
fn packed_cascades(
    ctx: &Context,
    drafts: Vec<Draft>,
    grid: Vec<AtlasRect>,
    on_grid: Option<Vec<Subdivision>>,
) -> Vec<Subdivision> {
    if !ctx.settings.predict {
        // The packing reads the predicted errors.
        return assemble_all(ctx, drafts, grid);
    }
    let on_grid = on_grid.unwrap_or_else(|| assemble_all(ctx, drafts.clone(), grid));
    let demands: Vec<(f64, f64)> = on_grid
        .iter()
        .map(|s| {
            (
                s.predicted.m_x * f64::from(s.rect.w),
                s.predicted.m_y * f64::from(s.rect.h),
            )
        })
        .collect();
    let Some(placed) = ctx.pack(&demands) else {
        return on_grid;
    };
    let (rects, turned): (Vec<AtlasRect>, Vec<bool>) = placed.into_iter().unzip();
    let placed: Vec<(AtlasRect, bool)> = squeezed(ctx, rects).into_iter().zip(turned).collect();
    // The per-axis maxima on the packed rectangle are the grid cell's rescaled, exactly: a
    // texel's width along an atlas axis is inversely proportional to the rectangle's side
    // along it, at every point (`unit_error` is that figure at unit resolution, as SSM's).
    let (rects, drafts): (Vec<AtlasRect>, Vec<Draft>) = placed
        .into_iter()
        .zip(drafts)
        .zip(&demands)
        .map(|(((rect, transposed), d), unit)| {
            let unit_error = Some(*unit);
            (
                rect,
                Draft {
                    transposed,
                    unit_error,
                    ..d
                },
            )
        })
        .unzip();
    let packed = assemble_all(ctx, drafts, rects);
    if max_m(&packed) < max_m(&on_grid) {
        packed
    } else {
        on_grid
    }
}

/// The method with the splits that pay, or the uniform map where it predicts less (see
/// [`PlanChoice`]). Leaves `ctx` with the settings it was given.
fn choose(ctx: &mut Context, previous: Option<Previous>) -> (Vec<Subdivision>, PlanChoice) {
    let asked = ctx.settings;
    let mut choice = PlanChoice::as_asked(&asked);
    let standard_stable =
        asked.stable && matches!(asked.method, Method::Uniform | Method::Cascades);
    // The adaptive choice compares predicted maxima.
    if asked.method == Method::Uniform || !asked.adaptive || !asked.predict || standard_stable {
        return (build_method(ctx), choice);
    }
    if let Some(held) = previous.and_then(|p| choose_from(ctx, &p)) {
        return held;
    }
    let mut best = candidate(ctx, MethodSettings { k: 1, ..asked });
    choice.kept_k = 1;
    let mut why = Vec::new();
    for k in 2..=splits_asked(&asked) {
        let next = candidate(ctx, MethodSettings { k, ..asked });
        let (was, now) = (max_m(&best), max_m(&next));
        if next.is_empty() || now.is_nan() || now >= was * (1.0 - MIN_SPLIT_GAIN) {
            why.push(format!(
                "k = {k} would change the predicted max m {was:.4} to {now:.4}"
            ));
            break;
        }
        best = next;
        choice.kept_k = k;
    }
    // The fallback is the uniform map as it is refitted every frame: a method's held plan
    // (`super::stable`) holds it like any other, and the snapped map is uniform's own stable
    // mode only.
    let uniform = candidate(
        ctx,
        MethodSettings {
            method: Method::Uniform,
            stable: false,
            ..asked
        },
    );
    ctx.settings = asked;
    let (m, mu) = (max_m(&best), max_m(&uniform));
    if !uniform.is_empty() && (best.is_empty() || mu < m) {
        why.push(format!(
            "uniform map: its predicted max m {mu:.4} is below the method's {m:.4}"
        ));
        best = uniform;
        choice.kept_k = 0;
        choice.uniform_fallback = true;
    }
    choice.unsheared = if asked.xi > -1.0 {
        unwarped_faces(&best)
    } else {
        Vec::new()
    };
    if !choice.unsheared.is_empty() {
        let names: Vec<&str> = choice.unsheared.iter().map(|f| f.name()).collect();
        why.push(format!(
            "faces {} without a warp along their depth (sheared texels cost more than the warp gained)",
            names.join(", ")
        ));
    }
    choice.why = why.join("; ");
    (best, choice)
}

/// The choice that starts from an earlier frame's (see [`ChoiceMemory`]): the held
/// alternative and one other; `None` where the held one holds nothing now or its maximum
/// jumped (then every alternative is built).
fn choose_from(ctx: &mut Context, previous: &Previous) -> Option<(Vec<Subdivision>, PlanChoice)> {
    let asked = ctx.settings;
    let top = splits_asked(&asked);
    let last = previous.choice;
    // Alternative 0 is the uniform map, `k` the method with `k` splits.
    let held_at = if last.uniform_fallback {
        0
    } else {
        last.kept_k.clamp(1, top)
    };
    // In turn: the held `k` with its unwarping tried again (SSM; a frame without a probe for
    // the others), then each other alternative.
    let order: Vec<u32> = std::iter::once(held_at)
        .chain((0..=top).filter(|a| *a != held_at))
        .collect();
    let probe = order[previous.turn as usize % order.len()];
    let held = alternative(ctx, held_at, Some(&last.unsheared));
    let m_held = max_m(&held);
    let jumped = m_held.is_nan() || m_held > previous.max_m * (1.0 + JUMP);
    if held.is_empty() || jumped {
        return None;
    }
    let needed = m_held * (1.0 - HYSTERESIS);
    let (tried, pruned) = if probe == held_at && asked.method == Method::Ssm {
        (retried(ctx, held_at, &last.unsheared, &held), false)
    } else if probe == held_at {
        // The other methods have nothing to retry: the held alternative built again is itself.
        (held.clone(), false)
    } else if probe > 0 && asked.method == Method::Ssm {
        probed_ssm(ctx, probe, needed)
    } else {
        (alternative(ctx, probe, None), false)
    };
    let m_tried = max_m(&tried);
    let switch = !pruned && !tried.is_empty() && m_tried < needed;
    let (best, at) = if switch {
        (tried, probe)
    } else {
        (held, held_at)
    };
    let mut choice = PlanChoice::as_asked(&asked);
    choice.kept_k = at;
    choice.uniform_fallback = at == 0;
    choice.probed = Some(probe);
    choice.unsheared = if asked.xi > -1.0 {
        unwarped_faces(&best)
    } else {
        Vec::new()
    };
    let name = |a: u32| match a {
        0 => "the uniform map".to_string(),
        k => format!("k = {k}"),
    };
    choice.why = if switch {
        format!(
            "{} replaced {}: its predicted max m {m_tried:.4} is below {m_held:.4}",
            name(probe),
            name(held_at)
        )
    } else {
        format!(
            "{} held from the last frame ({} tried: predicted max m {}{m_tried:.4} against {m_held:.4})",
            name(held_at),
            name(probe),
            if pruned { "at least " } else { "" }
        )
    };
    Some((best, choice))
}

/// SSM with `k` splits as the probe of [`choose_from`], and whether it was left unpredicted:
/// its subdivisions and layout are built, and where their closed-form maximum (the paper's
/// per-axis measure, Eq. 7-9, which the prediction of the largest extent never goes below)
/// is already at least `needed`, it cannot replace the held alternative and is not predicted
/// (nor tried with its sheared faces unwarped, which needs the prediction: such a probe's
/// unwarped faces raise its per-axis error; a fresh choice, after a jump or a settings change,
/// still tries them). Otherwise it is predicted and unsheared as [`candidate`] does.
fn probed_ssm(ctx: &mut Context, k: u32, needed: f64) -> (Vec<Subdivision>, bool) {
    let asked = ctx.settings;
    ctx.settings = MethodSettings { k, ..asked };
    ctx.face_xi = [None; 4];
    let (drafts, rects) = ssm::build(ctx);
    let mut subs = assembled(ctx, drafts, squeezed(ctx, rects));
    let bound = max_of(&subs, |p| p.m_max_paper);
    let pruned = !subs.is_empty() && bound >= needed;
    if !pruned {
        predict_all(ctx, &mut subs);
        subs = unshear(ctx, subs);
    }
    ctx.settings = asked;
    (subs, pruned)
}

/// SSM's held `k` with its unwarping tried again, in one build at most: with the faces the
/// held plan's own predictions find sheared beyond [`SHEAR_LIMIT`] unwarped too, or, where
/// there are none, with every face warped; the held plan itself where it warps every face and
/// none is sheared (or the frame is not the altitude frame, where no face is unwarped).
fn retried(
    ctx: &mut Context,
    k: u32,
    unsheared: &[Face],
    held: &[Subdivision],
) -> Vec<Subdivision> {
    let asked = ctx.settings;
    if asked.frame != super::types::CanonicalFrame::Altitude || asked.xi <= -1.0 {
        return held.to_vec();
    }
    let mut faces: Vec<Face> = unsheared.to_vec();
    for s in held {
        if let Region::Face { face, .. } = s.region
            && s.predicted.m_max > SHEAR_LIMIT * s.predicted.m_max_paper
            && !faces.contains(&face)
        {
            faces.push(face);
        }
    }
    if faces.len() > unsheared.len() {
        alternative(ctx, k, Some(&faces))
    } else if !unsheared.is_empty() {
        alternative(ctx, k, Some(&[]))
    } else {
        held.to_vec()
    }
}

/// Alternative `at` of the adaptive choice (0: the uniform map, else the method with `at`
/// splits): with the faces `unsheared` unwarped as given, or, with `None`, where that pays.
fn alternative(ctx: &mut Context, at: u32, unsheared: Option<&[Face]>) -> Vec<Subdivision> {
    let asked = ctx.settings;
    let settings = match at {
        0 => MethodSettings {
            method: Method::Uniform,
            stable: false,
            ..asked
        },
        k => MethodSettings { k, ..asked },
    };
    let subs = match unsheared {
        Some(faces) if settings.method == Method::Ssm => {
            ctx.settings = settings;
            ctx.face_xi = std::array::from_fn(|j| faces.contains(&Face::ALL[j]).then_some(-1.0));
            let subs = build_method(ctx);
            ctx.face_xi = [None; 4];
            subs
        }
        _ => candidate(ctx, settings),
    };
    ctx.settings = asked;
    subs
}

/// One candidate of the adaptive choice: `settings` built in `ctx`, its sheared faces unwarped
/// where that pays.
fn candidate(ctx: &mut Context, settings: MethodSettings) -> Vec<Subdivision> {
    ctx.settings = settings;
    ctx.face_xi = [None; 4];
    let subs = build_method(ctx);
    unshear(ctx, subs)
}

/// The SSM faces, in plan order, whose subdivisions have no warp (`n` is `None`).
fn unwarped_faces(subs: &[Subdivision]) -> Vec<Face> {
    let mut faces = Vec::new();
    for s in subs.iter().filter(|s| s.n.is_none()) {
        if let Region::Face { face, .. } = s.region
            && !faces.contains(&face)
        {
            faces.push(face);
        }
    }
    faces
}

/// The ratio of the largest extent to the per-axis width above which an SSM face is tried
/// without its warp (see [`PlanChoice::unsheared`]).
pub const SHEAR_LIMIT: f64 = 1.5;

/// SSM in the altitude frame: the faces whose texels are sheared beyond [`SHEAR_LIMIT`] are
/// rebuilt with `xi = -1` (no warp along their depth, so no fan of iso-`t` lines), and the plan
/// with the lower predicted maximum is kept. Leaves `ctx.face_xi` as it found it.
fn unshear(ctx: &mut Context, subs: Vec<Subdivision>) -> Vec<Subdivision> {
    if ctx.settings.method != Method::Ssm
        || ctx.settings.frame != super::types::CanonicalFrame::Altitude
        || ctx.settings.xi <= -1.0
    {
        return subs;
    }
    let before = ctx.face_xi;
    for s in &subs {
        if let Region::Face { face, .. } = s.region
            && s.predicted.m_max > SHEAR_LIMIT * s.predicted.m_max_paper
            && let Some(j) = Face::ALL.iter().position(|f| *f == face)
        {
            ctx.face_xi[j] = Some(-1.0);
        }
    }
    if ctx.face_xi == before {
        return subs;
    }
    let other = build_method(ctx);
    ctx.face_xi = before;
    if !other.is_empty() && max_m(&other) < max_m(&subs) {
        other
    } else {
        subs
    }
}

/// Turns a draft into a subdivision: atlas-rect transform and the depth row.
fn assemble(ctx: &Context, draft: Draft, rect: AtlasRect) -> Subdivision {
    let r = f64::from(ctx.settings.atlas_size);
    // Unit square (a, s) -> atlas NDC: x = 2 (x0 + a w) / R - 1, y = 1 - 2 (y0 + s h) / R.
    // Turned: x = 2 (x0 + s w) / R - 1, y = 1 - 2 (y0 + a h) / R.
    let (a_col, s_col) = if draft.transposed {
        (
            DVec3::new(0.0, -2.0 * f64::from(rect.h) / r, 0.0),
            DVec3::new(2.0 * f64::from(rect.w) / r, 0.0, 0.0),
        )
    } else {
        (
            DVec3::new(2.0 * f64::from(rect.w) / r, 0.0, 0.0),
            DVec3::new(0.0, -2.0 * f64::from(rect.h) / r, 0.0),
        )
    };
    let to_ndc = DMat3::from_cols(
        a_col,
        s_col,
        DVec3::new(
            2.0 * f64::from(rect.x) / r - 1.0,
            1.0 - 2.0 * f64::from(rect.y) / r,
            1.0,
        ),
    );
    let h = to_ndc * draft.h;
    // Linear light depth, *not* divided by W (see `Subdivision::clip_from_world`).
    let depth_span = (ctx.w_max - ctx.w_min).max(1e-9 * ctx.fitted.far);
    let kappa = 1.0 / depth_span;
    // Rows of the light-space matrix (u, v, w, 1) -> clip.
    let rows = [
        DVec4::new(h.x_axis.x, h.y_axis.x, 0.0, h.z_axis.x),
        DVec4::new(h.x_axis.y, h.y_axis.y, 0.0, h.z_axis.y),
        DVec4::new(0.0, 0.0, kappa, -kappa * ctx.w_min),
        DVec4::new(h.x_axis.z, h.y_axis.z, 0.0, h.z_axis.z),
    ];
    let clip_from_light = DMat4::from_cols(rows[0], rows[1], rows[2], rows[3]).transpose();
    let unit = draft.unit_error;
    Subdivision {
        region: draft.region,
        clip_from_world: clip_from_light * ctx.basis.light_from_world(),
        rect,
        transposed: draft.transposed,
        planes: draft.planes,
        ls_region: draft.ls_region,
        alpha: draft.alpha,
        n: draft.n,
        predicted: match unit {
            Some((et, es)) => {
                let (ex, ey) = if draft.transposed { (es, et) } else { (et, es) };
                let m_x = ex / f64::from(rect.w);
                let m_y = ey / f64::from(rect.h);
                PredictedError {
                    m_x,
                    m_y,
                    m_max_paper: m_x.max(m_y),
                    m_max: m_x.max(m_y),
                    analytic: true,
                }
            }
            None => PredictedError {
                m_x: 0.0,
                m_y: 0.0,
                m_max_paper: 0.0,
                m_max: 0.0,
                analytic: false,
            },
        },
    }
}
