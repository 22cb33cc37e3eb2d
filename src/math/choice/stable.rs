//! Temporally stable plans: shadow maps that hold still while the camera moves.
//!
//! **Why maps shimmer.** A world point's shadow test reads the texel its light ray falls in.
//! A map refitted every frame moves its texel grid by a fraction of a texel under every point,
//! so every point near a shadow edge changes its classification at random from frame to
//! frame: the edges crawl. The flip rate of a probe set (`crate::render::shimmer`) measures it.
//! Two things stop it: a grid fixed in the world (whatever the camera does, a point reads the
//! same texel), or a grid that changes rarely (flips only at the frames it changes).
//!
//! **Uniform and cascades: the standard** (as engines ship it, e.g. Valient's stable cascades,
//! MJP's Shadows sample): every map is the square around the bounding sphere of its slab of the
//! view frustum. The sphere of a slab `[z0, z1]` has its centre on the view axis at
//! `zc = ((z1^2 + r1^2) - (z0^2 + r0^2)) / (2 (z1 - z0))` (equal distance to the near and far
//! corners, `r = z sqrt(tan_x^2 + tan_y^2)` their distance from the axis), clamped to the slab;
//! its radius depends on `z0`, `z1` and the field of view only, so a turning camera does not
//! resize the map (the maps themselves: [`crate::math::methods::snapped`]). The light basis is fixed in the world ([`LightBasis::world_fixed`]), so it
//! does not turn the grid either; and the square's corner is snapped to a multiple of the texel
//! size, so a moving camera moves the map by whole texels: the grid stays where it was in the
//! world. (A square of side `S = 2 R w / (w - 1)` over `w` texels holds the disc whatever the
//! snap: the corner moves down by less than one texel `t = S / w`, and `S - t = 2 R`.) Near and
//! far do not follow every frame: they are quantised on a geometric grid of ratio
//! [`RANGE_STEP`] (near down, far up) and held until the fitted range leaves the held one or
//! shrinks by two steps (hysteresis). The light depth range is the scene bounds', constant for a
//! static scene and light. The cascades keep one fixed grid cell each and nothing is packed, so
//! the layout never changes from frame to frame (a cascade without receivers is not drawn).
//!
//! **SSM (and LiSPSM, TSM): held plans.** A perspective warp's texel grid is not invariant under
//! translation (its spacing grows with the distance from its centre of projection), so no snap
//! keeps it in place while the eye moves; and a warp that does not follow the eye loses what it
//! is for, the fine texels near the eye. Our design holds the whole plan (every warp, split,
//! rectangle, near and far) for as long as it serves, and rebuilds it in one step when it does
//! not:
//! - The plan is built for a *widened* camera: the eye moved back along the view direction by
//!   [`StableParams::push_back`] times the fitted near distance `n`, and both fields of view
//!   widened by [`StableParams::fov_margin_deg`], far pushed out by
//!   [`StableParams::depth_margin`]. A pyramid whose apex lies inside another of the same
//!   orientation and angles lies inside it, so the held frustum contains the camera's while
//!   the eye stays within `b tan(theta)` of the axis (`b` the push back, `theta` the half field
//!   of view) and turns by less than the margin. The price: near texels sized for depth `n + b`
//!   instead of `n`, so about `1 + push_back` times the error near the eye.
//! - Each frame, the held plan is kept while (a) the camera's receiver volume (frustum fitted
//!   to the bounds and the visible depth, clipped to the bounds) lies inside the held frustum
//!   (its vertices inside: both are convex), so every receiver is covered by a subdivision that
//!   holds it; and (b) its maximum error predicted *for the current camera* (the same sampling
//!   as every plan's, [`crate::math::error::texel`]) is at most [`StableParams::growth`] times that of the
//!   plan the frame would have built afresh. Otherwise it is rebuilt.
//! - A widened plan that already fails (b) is not held: the frame gets the fresh plan.
//! - Between rebuilds every matrix is the same, so a static point's shadow does not change at
//!   all; at a rebuild it changes as much as a refit would. The flip rate falls with the
//!   number of frames a plan is held.
//!
//! A light that moves changes every plan (the light basis), stable or not: while it moves, the
//! held plans give way to the fresh plan of each frame (holding would only cost their margins).

use glam::DVec3;

use super::adaptive::ChoiceMemory;
use super::entry;
use crate::math::build::context::{self, Overrides};
use crate::math::error::predict;
use crate::math::geometry::frustum;
use crate::math::geometry::view::{Aabb, Camera, Light};
use crate::math::geometry::warp::LightBasis;
use crate::math::plan::output::{PlanError, ShadowPlan};
use crate::math::plan::settings::{Method, MethodSettings};

/// Ratio of the geometric grid that stable near and far distances are quantised on.
pub const RANGE_STEP: f64 = 1.189_207_115_002_721; // 2^(1/4)

/// The held plans' margins (see the module docs).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct StableParams {
    /// How far the held plan's eye is moved back along the view direction, as a fraction of
    /// the fitted near distance.
    pub push_back: f64,
    /// How much both fields of view of the held plan are widened, degrees (on each side).
    pub fov_margin_deg: f64,
    /// How much the held plan's far distance and visible depth range are widened (relative).
    pub depth_margin: f64,
    /// The held plan is kept while its predicted max m for the current camera is at most this
    /// times the fresh plan's.
    pub growth: f64,
}

impl Default for StableParams {
    fn default() -> Self {
        Self {
            push_back: 0.5,
            fov_margin_deg: 4.0,
            depth_margin: 0.25,
            growth: 1.6,
        }
    }
}

/// A plan held from an earlier frame.
#[derive(Clone, Debug)]
struct Held {
    plan: ShadowPlan,
    /// The widened camera it was built for, with the plan's near and far.
    camera: Camera,
    basis: LightBasis,
    /// What it was built from, besides the camera.
    key: (MethodSettings, DVec3, Option<Aabb>),
}

/// Builds plans frame after frame, holding state between them where `settings.stable` is set
/// (see the module docs); without it, every plan is [`crate::math::build_plan_visible`]'s.
#[derive(Clone, Debug, Default)]
pub struct Stabilizer {
    /// The margins of held plans.
    pub params: StableParams,
    range: Option<(f64, f64)>,
    held: Option<Held>,
    /// The light of the previous frame.
    last_light: Option<DVec3>,
    /// Frames planned since the last reset.
    pub frames: u64,
    /// Of those, the frames whose plan was new: not held from the frame before (held plans), a
    /// new held range (the snapped maps, whose grid moves by whole texels in between), every
    /// frame without `stable`.
    pub rebuilds: u64,
    /// The adaptive choice of the plans that are not held, from frame to frame (the demo's
    /// sample-fitted plans use it too).
    pub choices: ChoiceMemory,
}

impl Stabilizer {
    /// A stabilizer with the given margins.
    pub fn new(params: StableParams) -> Self {
        Self {
            params,
            ..Default::default()
        }
    }

    /// Forgets the held state (a new path, a new scene).
    pub fn reset(&mut self) {
        *self = Self::new(self.params);
    }

    /// The plan of this frame.
    pub fn plan(
        &mut self,
        camera: &Camera,
        light: &Light,
        bounds: Option<&Aabb>,
        visible_depth: Option<(f64, f64)>,
        settings: &MethodSettings,
    ) -> Result<ShadowPlan, PlanError> {
        self.frames += 1;
        if !settings.stable {
            self.held = None;
            self.range = None;
            self.rebuilds += 1;
            let memory = &mut self.choices;
            return entry::build_plan_visible_next(
                camera,
                light,
                bounds,
                visible_depth,
                settings,
                memory,
            );
        }
        let fresh = entry::build_plan_visible(camera, light, bounds, visible_depth, settings)?;
        match settings.method {
            Method::Uniform | Method::Cascades => self.snapped(camera, light, bounds, &fresh),
            _ => self.held_plan(camera, light, bounds, visible_depth, fresh),
        }
    }

    /// The standard stable map: held range, world-fixed basis, snapped squares.
    fn snapped(
        &mut self,
        camera: &Camera,
        light: &Light,
        bounds: Option<&Aabb>,
        fresh: &ShadowPlan,
    ) -> Result<ShadowPlan, PlanError> {
        let before = self.range;
        let range = hold_range(&mut self.range, fresh.near, fresh.far);
        if before != Some(range) {
            self.rebuilds += 1;
        }
        let overrides = Overrides {
            basis: Some(LightBasis::world_fixed(fresh.light_dir)),
            range: Some(range),
            ..Default::default()
        };
        entry::build_plan_with(camera, light, bounds, None, &fresh.settings, &overrides)
    }

    /// SSM, LiSPSM, TSM: the held plan while it covers the receivers and its error holds, else
    /// a new one built for the widened camera.
    fn held_plan(
        &mut self,
        camera: &Camera,
        light: &Light,
        bounds: Option<&Aabb>,
        visible_depth: Option<(f64, f64)>,
        fresh: ShadowPlan,
    ) -> Result<ShadowPlan, PlanError> {
        if fresh.subdivisions.is_empty() {
            self.held = None;
            self.rebuilds += 1;
            return Ok(fresh);
        }
        // A moving light changes every plan: holding one would only cost its margins.
        let light_moved = self.last_light.is_some_and(|l| l != fresh.light_dir);
        self.last_light = Some(fresh.light_dir);
        if light_moved {
            self.held = None;
            self.rebuilds += 1;
            return Ok(fresh);
        }
        let key = (fresh.settings, fresh.light_dir, bounds.copied());
        let receivers = frustum::receiver_points(camera, fresh.near, fresh.far, bounds);
        let limit = self.params.growth * fresh.predicted_max_m;
        if let Some(h) = self.held.as_ref().filter(|h| h.key == key)
            && covers(h, &receivers)
            && let Some(m) = predict_for(h, camera, light, bounds, visible_depth)?
            && m.0 <= limit
        {
            return Ok(with_prediction(h.plan.clone(), m));
        }
        self.rebuilds += 1;
        let wide = widen(camera, fresh.near, &self.params);
        let visible = visible_depth.map(|(lo, hi)| {
            let b = wide.near - camera.near;
            (lo + b, (hi + b) * (1.0 + self.params.depth_margin))
        });
        let plan = entry::build_plan_visible(&wide, light, bounds, visible, &fresh.settings)?;
        let held = Held {
            camera: Camera {
                near: plan.near,
                far: plan.far,
                ..wide
            },
            basis: LightBasis::new(fresh.light_dir, &wide),
            plan,
            key,
        };
        if plan_is_usable(&held, &receivers)
            && let Some(m) = predict_for(&held, camera, light, bounds, visible_depth)?
            && m.0 <= limit
        {
            let out = with_prediction(held.plan.clone(), m);
            self.held = Some(held);
            return Ok(out);
        }
        self.held = None;
        Ok(fresh)
    }
}

fn plan_is_usable(h: &Held, receivers: &[DVec3]) -> bool {
    !h.plan.subdivisions.is_empty() && covers(h, receivers)
}

/// The plan with its predicted maxima replaced by those for the current camera.
fn with_prediction(mut plan: ShadowPlan, (m, m_paper): (f64, f64)) -> ShadowPlan {
    plan.predicted_max_m = m;
    plan.predicted_max_m_paper = m_paper;
    plan
}

/// Near down and far up to the geometric grid of [`RANGE_STEP`], keeping the held pair while
/// it still holds `[near, far]` and is no more than two steps wider on either side.
fn hold_range(held: &mut Option<(f64, f64)>, near: f64, far: f64) -> (f64, f64) {
    if !(near > 0.0 && far >= near && far.is_finite()) {
        // Not a range the grid can hold (a fit always gives one): as it is.
        *held = None;
        return (near, far);
    }
    let step_ln = RANGE_STEP.ln();
    if let Some((hn, hf)) = *held
        && near >= hn
        && near <= hn * RANGE_STEP * RANGE_STEP
        && far <= hf
        && far >= hf / (RANGE_STEP * RANGE_STEP)
    {
        return (hn, hf);
    }
    let qn = (near.ln() / step_ln).floor() * step_ln;
    let qf = (far.ln() / step_ln).ceil() * step_ln;
    let range = (qn.exp().min(near), qf.exp().max(far));
    *held = Some(range);
    range
}

/// The camera a held plan is built for (see the module docs).
fn widen(camera: &Camera, fitted_near: f64, p: &StableParams) -> Camera {
    let b = p.push_back * fitted_near;
    let grow = |t: f64| (t.atan() + p.fov_margin_deg.to_radians()).min(1.5).tan();
    let (ty, tx) = (grow(camera.tan_half_fov_y()), grow(camera.tan_half_fov_x()));
    Camera {
        position: camera.position - camera.forward * b,
        fov_y: 2.0 * ty.atan(),
        aspect: tx / ty,
        near: camera.near + b,
        far: (camera.far + b) * (1.0 + p.depth_margin),
        ..*camera
    }
}

/// Whether every receiver-volume vertex lies in the held plan's frustum.
fn covers(h: &Held, receivers: &[DVec3]) -> bool {
    let planes = frustum::frustum_planes(&h.camera, h.camera.near, h.camera.far);
    let eps = 1e-9 * (h.camera.far + h.camera.position.length());
    !receivers.is_empty()
        && receivers
            .iter()
            .all(|p| planes.iter().all(|(n, d)| n.dot(*p) + d >= -eps))
}

/// The held plan's predicted maxima (both measures) over the current camera's receivers and
/// pixels: its subdivisions sampled in the current frame (`None` when it has no receivers).
fn predict_for(
    h: &Held,
    camera: &Camera,
    light: &Light,
    bounds: Option<&Aabb>,
    visible_depth: Option<(f64, f64)>,
) -> Result<Option<(f64, f64)>, PlanError> {
    let overrides = Overrides {
        basis: Some(h.basis),
        ..Default::default()
    };
    let settings = h.plan.settings;
    let Ok(ctx) = context::context(camera, light, bounds, visible_depth, &settings, &overrides)?
    else {
        return Ok(None);
    };
    let mut subs = h.plan.subdivisions.clone();
    for s in &mut subs {
        s.predicted.analytic = false;
        s.predicted.m_max_paper = 0.0;
    }
    predict::predict(
        &ctx.prediction,
        &ctx.basis,
        &ctx.fitted,
        ctx.settings.atlas_size,
        &mut subs,
    );
    let m = subs.iter().map(|s| s.predicted.m_max).fold(0.0, f64::max);
    let paper = subs
        .iter()
        .map(|s| s.predicted.m_max_paper)
        .fold(0.0, f64::max);
    Ok(Some((m, paper)))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_held_range_has_hysteresis() {
        let mut held = None;
        let a = hold_range(&mut held, 1.0, 100.0);
        assert!(a.0 <= 1.0 && a.1 >= 100.0);
        // A little nearer far, a little farther near: the same range.
        assert_eq!(hold_range(&mut held, 1.05, 95.0), a);
        // Far past the held far: a new range.
        let b = hold_range(&mut held, 1.05, 130.0);
        assert!(b.1 >= 130.0 && b != a);
    }
}
