//! What the method builders share: the validated inputs of one frame and what is derived from
//! them once (the light basis, the fitted camera, the receiver volume, the light depth range,
//! what the error prediction samples), and the draft a method makes of each subdivision.

use glam::{DMat3, DVec2, DVec3, DVec4};

use super::layout;
use super::samples::{Piece, Samples};
use crate::math::error::predict::PredictionFrame;
use crate::math::geometry::view::{Aabb, Camera, Light};
use crate::math::geometry::warp::LightBasis;
use crate::math::geometry::{frustum, polygon};
use crate::math::plan::atlas::{AtlasRect, PackScale};
use crate::math::plan::output::{PlanChoice, PlanError, Region, ShadowPlan, UNUSED_PLANE};
use crate::math::plan::settings::MethodSettings;

/// What the method builders share: the validated inputs and derived frame. The adaptive choice
/// ([`choose`]) builds its candidates by changing `settings` and `face_xi` in place; everything
/// else is the frame's, computed once.
pub(crate) struct Context {
    pub settings: MethodSettings,
    pub basis: LightBasis,
    /// The light direction flipped, if needed, so that view depth grows along it (`d'` in
    /// [`crate::math::methods::ssm`]).
    pub d_view: DVec3,
    /// Angle between the light and the view direction, degrees.
    pub angle_deg: f64,
    /// The camera with near/far fitted to the bounds.
    pub fitted: Camera,
    /// World-space vertices of the receiver volume.
    pub receivers: Vec<DVec3>,
    /// Their convex hull in the light plane.
    pub receivers_hull: Vec<DVec2>,
    /// Smallest light depth of any caster (scene bounds) or receiver.
    pub w_min: f64,
    /// Largest light depth of any receiver.
    pub w_max: f64,
    /// The scene bounds, if given.
    pub bounds: Option<Aabb>,
    /// SSM: a warp parameter per face ([`Face::ALL`] order) that replaces `settings.xi`, where
    /// the plan chose one (see [`PlanChoice::unsheared`]).
    pub face_xi: [Option<f64>; 4],
    /// What [`predict`](crate::math::error::predict::predict) samples, the same for every candidate of a frame.
    pub prediction: PredictionFrame,
    /// The visible pixels as light-plane pieces in this basis, for a plan fitted to them
    /// ([`crate::math::build::samples`]); `None` otherwise.
    pub samples: Option<Vec<Piece>>,
    /// The receivers' light-plane hull before it was fitted to the samples (the fallback's).
    pub unfitted_hull: Vec<DVec2>,
    /// Atlas rows kept free at the bottom for the fallback map (0: no fallback).
    pub reserved: u32,
    /// The regions fitted so far and what they gave ([`Context::fit`]): the candidates of
    /// the adaptive choice fit many of the same (an SSM face's wedge at every `k`).
    pub fitted_regions: std::cell::RefCell<Vec<FittedRegion>>,
    /// The errors the last frame's packings settled at, per candidate (see [`Context::pack`]).
    pub pack_hints: Vec<PackScale>,
    /// This frame's, for the next.
    pub packs: std::cell::RefCell<Vec<PackScale>>,
}

/// One entry of [`Context::fitted_regions`].
pub(crate) struct FittedRegion {
    region: Vec<DVec2>,
    depths: Option<(f64, f64)>,
    fitted: Vec<DVec2>,
    parts: Vec<Vec<DVec2>>,
}

impl Context {
    /// `region` (light plane) fitted to the samples: the hull of what the pieces hold of it
    /// (those meeting the view depths `depths`, where given); `region` itself without samples.
    pub fn fit(&self, region: Vec<DVec2>, depths: Option<(f64, f64)>) -> Vec<DVec2> {
        self.fit_parts(region, depths).0
    }

    /// [`Context::fit`], and what `region` holds of each piece it meets (none without
    /// samples). Each region is fitted once a frame: the candidates of the adaptive choice
    /// share them.
    pub fn fit_parts(
        &self,
        region: Vec<DVec2>,
        depths: Option<(f64, f64)>,
    ) -> (Vec<DVec2>, Vec<Vec<DVec2>>) {
        let Some(pieces) = &self.samples else {
            return (region, Vec::new());
        };
        let same = |f: &&FittedRegion| f.depths == depths && f.region == region;
        if let Some(f) = self.fitted_regions.borrow().iter().find(same) {
            return (f.fitted.clone(), f.parts.clone());
        }
        let (fitted, parts) = super::samples::fit_region_parts(pieces, &region, depths);
        self.fitted_regions.borrow_mut().push(FittedRegion {
            region,
            depths,
            fitted: fitted.clone(),
            parts: parts.clone(),
        });
        (fitted, parts)
    }

    /// [`layout::pack`] for the candidate being built, started from the error the same
    /// candidate packed at in this frame or the last ([`layout::pack_from`]: two tries
    /// instead of about eight where its demands did not change).
    pub fn pack(&self, demands: &[(f64, f64)]) -> Option<Vec<(AtlasRect, bool)>> {
        let s = &self.settings;
        let key = (s.method, s.k, self.face_xi, demands.len());
        let hint = self
            .packs
            .borrow()
            .iter()
            .chain(&self.pack_hints)
            .find(|p| p.key == key)
            .map(|p| p.m);
        let (placed, m) = layout::pack_from(s.atlas_size, s.gutter, demands, hint)?;
        let mut packs = self.packs.borrow_mut();
        match packs.iter_mut().find(|p| p.key == key) {
            Some(p) => p.m = m,
            None => packs.push(PackScale { key, m }),
        }
        Some(placed)
    }

    /// The nearest view depth of the pieces meeting `depths`, within `depths` (its near end
    /// without samples, or where no piece meets it).
    pub fn sample_nearest(&self, depths: (f64, f64)) -> f64 {
        let nearest = self
            .samples
            .iter()
            .flatten()
            .filter(|p| {
                let tol = super::samples::DEPTH_TOLERANCE;
                p.view_depth.1 >= depths.0 * (1.0 - tol) && p.view_depth.0 <= depths.1 * (1.0 + tol)
            })
            .map(|p| p.view_depth.0)
            .fold(f64::INFINITY, f64::min);
        if nearest.is_finite() {
            nearest.clamp(depths.0, depths.1)
        } else {
            depths.0
        }
    }
}

/// A subdivision before layout: its region and warp to the unit square.
#[derive(Clone)]
pub(crate) struct Draft {
    pub region: Region,
    /// Light plane -> unit square `(a, s)`, with `W >= 1` over the region.
    pub h: DMat3,
    pub planes: [DVec4; 4],
    pub ls_region: Vec<DVec2>,
    pub alpha: f64,
    pub n: Option<f64>,
    /// The per-axis errors at unit resolution (`m * rect side`) along `t` (the unit square's
    /// `a`) and `s`, where they are known without the edge search: SSM's closed form, or a
    /// packed cascade's, from its grid cell's ([`crate::math::plan::output::PredictedError::analytic`]).
    pub unit_error: Option<(f64, f64)>,
    /// Whether the layout turned the rectangle: `s` along the atlas x axis, `a` along y.
    pub transposed: bool,
}

/// Relative margin put around a visible depth range (see [`build_plan_visible`](crate::math::build_plan_visible)): the range is
/// a frame old, so a moving camera may see a little nearer or farther than it says.
pub const VISIBLE_MARGIN: f64 = 0.1;

/// What [`ChoiceMemory`](crate::math::ChoiceMemory) gives the next frame's choice.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Previous<'a> {
    pub choice: &'a PlanChoice,
    pub max_m: f64,
    pub turn: u32,
    pub packs: &'a [PackScale],
}

/// What the stable planner ([`crate::math::choice::stable`]) and the sample fit change of a frame's inputs.
#[derive(Clone, Copy, Debug, Default)]
pub(crate) struct Overrides<'a> {
    /// The light basis to use instead of the camera's ([`LightBasis::new`]).
    pub basis: Option<LightBasis>,
    /// Near and far as given: not fitted to the bounds or the visible depth; the light depth
    /// range is then the scene bounds' (constant for a static scene and light).
    pub range: Option<(f64, f64)>,
    /// The visible pixels to fit every region to ([`crate::math::build::samples`]); near and far are then
    /// fitted to their view-depth range, widened by [`SAMPLES_MARGIN`] only (to the scene
    /// bounds with `fallback`).
    pub samples: Option<&'a Samples>,
    /// With samples: keep a fallback map of the whole receiver volume ([`Region::Fallback`]),
    /// for samples of an earlier frame.
    pub fallback: bool,
    /// The adaptive choice of an earlier frame of the same settings, to start from
    /// ([`crate::math::ChoiceMemory`]).
    pub previous: Option<Previous<'a>>,
    /// Predict by sampling, as the prediction once did (the tests' reference,
    /// [`crate::math::choice::entry::build_plan_sampled`]).
    pub sampled: bool,
}

/// The fallback map's share of the atlas side: a strip of `R / FALLBACK_SHARE` rows (at
/// least 16) across the bottom.
pub const FALLBACK_SHARE: u32 = 16;

/// Relative margin put around the samples' view-depth range: they are this frame's, rebuilt
/// from the depth buffer with its rounding bracketed.
pub const SAMPLES_MARGIN: f64 = 1e-4;

/// A plan without subdivisions for the context's frame.
pub(crate) fn empty_plan(ctx: &Context) -> ShadowPlan {
    let settings = &ctx.settings;
    ShadowPlan {
        settings: *settings,
        light_from_world: ctx.basis.light_from_world(),
        light_dir: ctx.basis.d,
        light_view_angle_deg: ctx.angle_deg,
        near: ctx.fitted.near,
        far: ctx.fitted.far,
        atlas_size: settings.atlas_size,
        subdivisions: Vec::new(),
        predicted_max_m: 0.0,
        predicted_max_m_paper: 0.0,
        choice: PlanChoice::as_asked(settings),
        atlas_used: 0.0,
        ls_depth_range: (0.0, 0.0),
        fallback: None,
        pages: None,
        pack_scales: Vec::new(),
    }
}

/// The validated inputs and derived frame of one plan: `Err` holds the empty plan of a view
/// frustum without receivers.
pub(crate) fn context(
    camera: &Camera,
    light: &Light,
    bounds: Option<&Aabb>,
    visible_depth: Option<(f64, f64)>,
    settings: &MethodSettings,
    overrides: &Overrides,
) -> Result<Result<Context, ShadowPlan>, PlanError> {
    camera.validate().map_err(PlanError)?;
    settings.validate().map_err(PlanError)?;
    let d = light
        .direction
        .try_normalize()
        .filter(|d| d.is_finite())
        .ok_or_else(|| PlanError("light direction must be a finite, non-zero vector".into()))?;
    if let Some(b) = bounds
        && !(b.min.is_finite() && b.max.is_finite() && b.min.cmple(b.max).all())
    {
        return Err(PlanError(
            "scene bounds must be finite with min <= max".into(),
        ));
    }
    // Virtual shadow maps snap their pages to the world: a light-plane basis that does not turn
    // with the camera (UE5's are aligned to the light alone).
    let basis = overrides.basis.unwrap_or_else(|| {
        if settings.method.always_paged() {
            LightBasis::world_fixed(d)
        } else {
            LightBasis::new(d, camera)
        }
    });
    let d_view = if d.dot(camera.forward) >= 0.0 { d } else { -d };
    let angle_deg = d.dot(camera.forward).clamp(-1.0, 1.0).acos().to_degrees();
    let pieces = overrides
        .samples
        .map(|s| s.in_basis(basis.u, basis.v, basis.d));
    // Near and far to the samples' depths (widened by the motion where the camera moved,
    // [`super::samples::for_camera`]): every method splits that range. With the fallback, the
    // fallback map and the light depth range hold the whole receiver volume (a moving camera's
    // new pixels may lie beyond the samples' depths). The fallback once set near and far to
    // the scene bounds for the whole plan, and the methods split the bounds' range: on the
    // motion bench's city path the sample-fitted cascades' first split went from 5.4 m to the
    // camera's 0.5 m and their mean max m from 12 (stable) to 46.
    let (visible_depth, margin) = match overrides.samples.and_then(Samples::view_depth) {
        Some(range) if pieces.is_some() => (Some(range), SAMPLES_MARGIN),
        _ => (visible_depth, VISIBLE_MARGIN),
    };
    let (fitted, all) = fit_depth(camera, bounds, visible_depth, overrides.range, margin);
    let with_fallback = overrides.fallback && pieces.is_some();
    let (receivers, whole) = receiver_volumes(&fitted, bounds, all, with_fallback);
    let hull_of = |pts: &[DVec3]| {
        polygon::convex_hull(&pts.iter().map(|p| basis.project(*p)).collect::<Vec<_>>())
    };
    let whole = whole.as_deref().unwrap_or(&receivers);
    let receivers_hull = hull_of(&receivers);
    let unfitted_hull = hull_of(whole);
    let receivers_hull = match &pieces {
        Some(p) => super::samples::fit_region(p, &receivers_hull, None),
        None => receivers_hull,
    };
    let reserved = if with_fallback {
        (settings.atlas_size / FALLBACK_SHARE).max(16)
    } else {
        0
    };
    let depths = |pts: &mut dyn Iterator<Item = DVec3>| {
        pts.fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), p| {
            let w = basis.depth(p);
            (lo.min(w), hi.max(w))
        })
    };
    let (mut w_min, mut w_max) = depths(&mut whole.iter().copied());
    if let Some(b) = bounds {
        let (lo, hi) = depths(&mut b.corners().into_iter());
        w_min = w_min.min(lo);
        if overrides.range.is_some() {
            // Stable: the bounds' range, whatever the receivers of this frame are.
            (w_min, w_max) = (lo, hi);
        }
    }
    let prediction = if settings.predict {
        let mut frame = PredictionFrame::new(&fitted, bounds);
        if overrides.sampled {
            frame = frame.sampled(&fitted, d_view, bounds, &receivers);
        }
        frame.within_regions = pieces.is_some();
        frame
    } else {
        PredictionFrame::default()
    };
    let ctx = Context {
        settings: *settings,
        basis,
        d_view,
        angle_deg,
        fitted,
        receivers,
        receivers_hull,
        w_min,
        w_max,
        bounds: bounds.copied(),
        face_xi: [None; 4],
        prediction,
        samples: pieces,
        unfitted_hull,
        reserved,
        fitted_regions: Default::default(),
        pack_hints: overrides
            .previous
            .map_or_else(Vec::new, |p| p.packs.to_vec()),
        packs: Default::default(),
    };
    // Samples that none of the receiver volume holds: nothing to shadow.
    if ctx.receivers.is_empty() || (ctx.samples.is_some() && ctx.receivers_hull.len() < 3) {
        return Ok(Err(empty_plan(&ctx)));
    }
    Ok(Ok(ctx))
}

/// The receiver volume's vertices within `fitted`'s depth range (`all`, the whole volume's,
/// where that range holds fewer than three), and, `with_fallback`, the whole volume's, which
/// the fallback map and the light depth range hold (`None`: the same as the first).
fn receiver_volumes(
    fitted: &Camera,
    bounds: Option<&Aabb>,
    all: Vec<DVec3>,
    with_fallback: bool,
) -> (Vec<DVec3>, Option<Vec<DVec3>>) {
    let receivers = frustum::receiver_points(fitted, fitted.near, fitted.far, bounds);
    if receivers.len() >= 3 {
        let whole = (with_fallback && all.len() >= 3).then_some(all);
        (receivers, whole)
    } else {
        (all, None)
    }
}

/// The camera with near and far fitted to the receivers (a smaller far/near ratio helps every
/// method), and the receiver volume's vertices before the fit. `range` replaces the fit.
fn fit_depth(
    camera: &Camera,
    bounds: Option<&Aabb>,
    visible_depth: Option<(f64, f64)>,
    range: Option<(f64, f64)>,
    margin: f64,
) -> (Camera, Vec<DVec3>) {
    let all = frustum::receiver_points(camera, camera.near, camera.far, bounds);
    let mut fitted = *camera;
    if let Some((near, far)) = range {
        fitted.near = near.max(camera.near).min(camera.far);
        fitted.far = far.min(camera.far).max(fitted.near * (1.0 + 1e-6));
        return (fitted, all);
    }
    if all.is_empty() {
        return (fitted, all);
    }
    let (zmin, zmax) = all
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), p| {
            let z = camera.view_depth(*p);
            (lo.min(z), hi.max(z))
        });
    let (zmin, zmax) = match visible_depth {
        Some((lo, hi)) if lo.is_finite() && hi.is_finite() && 0.0 < lo && lo <= hi => {
            (zmin.max(lo * (1.0 - margin)), zmax.min(hi * (1.0 + margin)))
        }
        _ => (zmin, zmax),
    };
    fitted.near = zmin.max(camera.near).min(camera.far);
    fitted.far = zmax.min(camera.far).max(fitted.near * (1.0 + 1e-6));
    (fitted, all)
}

/// A world-space plane parallel to nothing in particular: `(n, -dot(n, p0))` with `n` unit, or
/// [`UNUSED_PLANE`] when `n` is degenerate.
pub(crate) fn plane_through(normal: DVec3, p0: DVec3) -> DVec4 {
    match normal.try_normalize() {
        Some(n) => n.extend(-n.dot(p0)),
        None => UNUSED_PLANE,
    }
}
