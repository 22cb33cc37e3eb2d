//! The entry points ([`build_plan`] and its variants): each makes the frame's context, lets the
//! adaptive choice ([`super::adaptive`]) call the methods on it, and finishes the plan it keeps
//! (the fallback map, the culling regions, the totals).

use glam::DVec2;

use super::adaptive::{ChoiceMemory, choose};
use super::assemble::{assemble, max_m, max_of};
use crate::math::build::context::{Context, Draft, Overrides, context, empty_plan};
use crate::math::build::samples::Samples;
use crate::math::geometry::frustum;
use crate::math::geometry::view::{Aabb, Camera, Light};
use crate::math::geometry::warp;
use crate::math::plan::atlas::AtlasRect;
use crate::math::plan::output::{PlanChoice, PlanError, Region, ShadowPlan, Subdivision};
use crate::math::plan::settings::{Method, MethodSettings};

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
/// the ground as receivers, down to the near plane. The range is widened by [`VISIBLE_MARGIN`](crate::math::VISIBLE_MARGIN)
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

/// The plan fitted to the visible pixels `samples` (see [`crate::math::build::samples`]): near and far to
/// their view-depth range (with `fallback` too: only the fallback map and the light depth
/// range hold the scene bounds' receiver volume), every region a method makes to the pixels it
/// holds. `samples` for
/// another light direction are ignored (the plan is [`build_plan`]'s). Stable plans hold their
/// own ranges and are not fitted.
///
/// `fallback`: for samples of an earlier frame, which a moving camera's new pixels may lie
/// outside of: the plan keeps a strip of the atlas ([`crate::math::build::context::FALLBACK_SHARE`]) for a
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
/// the frustum faces of narrowest pixel beams (see [`crate::math::error::predict::sampled_maxima`]), not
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

pub use super::adaptive::MAX_FALLBACK_AT;

/// Appends the fallback map where the context reserved its strip: a uniform map of the
/// receivers before they were fitted, in the strip, never selected by its planes. Returns its
/// index.
fn with_fallback(ctx: &Context, subs: &mut Vec<Subdivision>) -> Option<usize> {
    let r = ctx.settings.atlas_size;
    let c = ctx.reserved;
    if c == 0 || subs.is_empty() || subs.len() > MAX_FALLBACK_AT || ctx.unfitted_hull.len() < 3 {
        return None;
    }
    // The strip is free unless a squeeze was refused (see `squeezed`); a paged method's
    // rectangles are virtual (its pages are allocated above the strip).
    let virtual_rects = ctx.settings.method.always_paged();
    if !virtual_rects && subs.iter().any(|s| s.rect.y + s.rect.h > r - c) {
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
        planes: [crate::math::plan::output::NEVER_PLANE; 4],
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
/// [`crate::math::plan::output::FALLBACK_TEXELS`], within the receivers' hull before fitting), not the
/// fitted region alone: a point that maps into a rectangle (every pixel, and with a fallback a
/// new pixel within half a texel of it) may lie a little outside the region its warp was
/// fitted to, and a caster over it must still be drawn. Without samples, unchanged.
fn culling_regions(ctx: &Context, subs: &mut [Subdivision]) {
    if ctx.samples.is_none() || ctx.unfitted_hull.len() < 3 {
        return;
    }
    let pad = DVec2::splat(crate::math::plan::output::FALLBACK_TEXELS);
    let uv = (ctx.basis.u, ctx.basis.v);
    for s in subs.iter_mut() {
        let r = s.rect;
        let lo = DVec2::new(f64::from(r.x), f64::from(r.y)) - pad;
        let hi = DVec2::new(f64::from(r.x + r.w), f64::from(r.y + r.h)) + pad;
        let atlas = ctx.settings.atlas_size;
        let covered =
            crate::math::build::samples::cut_to_texels(s, atlas, uv, (lo, hi), &ctx.unfitted_hull);
        if covered.len() >= 3 {
            s.ls_region = covered;
        }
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
