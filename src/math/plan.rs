//! The shadow plan: what every method produces, and the one entry point [`build_plan`].

use glam::{DMat3, DMat4, DVec2, DVec3, DVec4};
use serde::Serialize;

use super::geom;
use super::layout::{self, AtlasRect};
use super::types::{Aabb, Camera, Light, Method, MethodSettings};
use super::warp::LightBasis;
use super::{cascades, error, single, ssm};

/// A face of the view frustum's side, as seen from the camera.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Face {
    /// The face through the bottom edge of the image.
    Bottom,
    /// The face through the right edge of the image.
    Right,
    /// The face through the top edge of the image.
    Top,
    /// The face through the left edge of the image.
    Left,
}

impl Face {
    /// All four, in the order of [`Camera::corners_at`] edges.
    pub const ALL: [Face; 4] = [Face::Bottom, Face::Right, Face::Top, Face::Left];

    /// A short label for the atlas view.
    pub fn name(self) -> &'static str {
        match self {
            Face::Bottom => "bottom",
            Face::Right => "right",
            Face::Top => "top",
            Face::Left => "left",
        }
    }
}

/// What part of the view frustum a subdivision covers.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(tag = "kind", rename_all = "lowercase")]
pub enum Region {
    /// The whole frustum (uniform, lispsm, tsm).
    Whole,
    /// A z-partition of the frustum (cascades), 0 nearest.
    Cascade {
        /// Index, 0 nearest.
        index: u32,
    },
    /// Face subdivision `split` (0 nearest the eye) of the frustum subdivision of `face`.
    Face {
        /// Which side face.
        face: Face,
        /// Face subdivision index, 0 nearest the eye.
        split: u32,
    },
}

impl Region {
    /// A short label, e.g. `top.1`.
    pub fn label(&self) -> String {
        match self {
            Region::Whole => "whole".into(),
            Region::Cascade { index } => format!("cascade.{index}"),
            Region::Face { face, split } => format!("{}.{split}", face.name()),
        }
    }

    /// A short label for drawing inside atlas rectangles: `T.1`, `C.0`, `W`.
    pub fn short_label(&self) -> String {
        match self {
            Region::Whole => "W".into(),
            Region::Cascade { index } => format!("C.{index}"),
            Region::Face { face, split } => {
                let initial = face
                    .name()
                    .chars()
                    .next()
                    .unwrap_or('?')
                    .to_ascii_uppercase();
                format!("{initial}.{split}")
            }
        }
    }
}

/// Errors predicted for a subdivision, `m = texel size / pixel width` (see [`super::error`] for
/// the two measures of the texel's size).
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct PredictedError {
    /// The paper's measure along the atlas x axis (for SSM faces the paper's `t`, Eq. 8-9, or
    /// `s` when the rectangle is turned, see [`Subdivision::transposed`]).
    pub m_x: f64,
    /// The paper's measure along the atlas y axis (for SSM faces the paper's `s`, Eq. 2-7, or
    /// `t` when turned).
    pub m_y: f64,
    /// The paper's per-axis maximum, `max(m_x, m_y)`.
    pub m_max_paper: f64,
    /// The maximum of the texel's largest extent over the pixel width (the headline measure):
    /// sampled over the subdivision's region (see [`super::error::predict`]), never below
    /// `m_max_paper`.
    pub m_max: f64,
    /// True when the per-axis values are a closed form (SSM), false when they were sampled too.
    pub analytic: bool,
}

/// One subdivision: a region of the view frustum with its own warp and atlas rectangle.
#[derive(Clone, Debug, Serialize)]
pub struct Subdivision {
    /// Which part of the frustum.
    pub region: Region,
    /// World to atlas clip space: light view, warp, then the atlas-rect transform. Clip x, y
    /// (divided by w) cover the whole atlas (`[-1, 1]`, y up, row 0 at the top); this
    /// subdivision's receivers land inside `rect`.
    ///
    /// Depth is `clip.z` itself, *not* `clip.z / clip.w`: the light depth `w` mapped linearly to
    /// `[0, 1]` from the nearest caster to the farthest receiver. A perspective warp's `W` varies
    /// quickly across the light plane (most of all in thin, sheared subdivisions), and `z / W`
    /// would make a flat receiver's stored depth vary with `W` across one texel by more than any
    /// bias in world units can cover. The shadow pass writes this linear depth itself (frag_depth),
    /// which also keeps casters in front of the near plane (they clamp to 0).
    pub clip_from_world: DMat4,
    /// The atlas rectangle, in texels.
    pub rect: AtlasRect,
    /// Whether the warp lies turned in its rectangle: the warp's `s` axis (across the
    /// iso-depth lines of an SSM face) along the atlas x axis instead of y. The SSM layout turns
    /// rectangles where that packs the atlas tighter (see [`crate::math::layout::pack`]).
    pub transposed: bool,
    /// Selection half-spaces `(n, d)`: a world point `p` is inside when `dot(n, p) + d >= 0` for
    /// all four. Unused entries are `(0, 0, 0, 1e30)`. Normals are unit length, so the smallest
    /// value is a distance; see [`ShadowPlan::select`].
    pub planes: [DVec4; 4],
    /// The receiver region in light-plane coordinates (a convex polygon): what casters
    /// must overlap to be drawn into this subdivision.
    pub ls_region: Vec<DVec2>,
    /// Far/near ratio of the subdivision (SSM faces: `alpha^(1/k)`), for the teaching views.
    pub alpha: f64,
    /// The warp's `n` (Eq. 4) in the subdivision's canonical units; `None` when uniform.
    pub n: Option<f64>,
    /// The predicted maximum error.
    pub predicted: PredictedError,
}

/// The plan for one frame: every subdivision, plus totals.
#[derive(Clone, Debug, Serialize)]
pub struct ShadowPlan {
    /// The settings the plan was built with.
    pub settings: MethodSettings,
    /// The world-to-light rotation shared by all subdivisions.
    pub light_from_world: DMat4,
    /// Unit light direction (where light travels).
    pub light_dir: DVec3,
    /// Angle between light and view direction, degrees.
    pub light_view_angle_deg: f64,
    /// Near distance used after fitting to the scene bounds.
    pub near: f64,
    /// Far distance used after fitting to the scene bounds.
    pub far: f64,
    /// Side of the square atlas, texels.
    pub atlas_size: u32,
    /// The subdivisions; empty when the view frustum holds no receivers.
    pub subdivisions: Vec<Subdivision>,
    /// Largest predicted error over the subdivisions, by the texel's largest extent (0 when
    /// there are none).
    pub predicted_max_m: f64,
    /// Largest predicted error by the paper's per-axis measure.
    pub predicted_max_m_paper: f64,
    /// What was built of what was asked: the splits kept and whether the uniform map replaced
    /// the method (see [`PlanChoice`]).
    pub choice: PlanChoice,
    /// Fraction of the atlas texels used by rectangles.
    pub atlas_used: f64,
    /// Light-space depth range mapped to `[0, 1]`: casters (scene bounds) to farthest receiver.
    pub ls_depth_range: (f64, f64),
}

/// Why a plan could not be built.
#[derive(Clone, Debug, PartialEq)]
pub struct PlanError(pub String);

impl std::fmt::Display for PlanError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.0)
    }
}

impl std::error::Error for PlanError {}

/// An unused selection plane: always inside, never the smallest value.
pub const UNUSED_PLANE: DVec4 = DVec4::new(0.0, 0.0, 0.0, 1e30);

/// What the method builders share: the validated inputs and derived frame. The adaptive choice
/// ([`choose`]) builds its candidates by changing `settings` and `face_xi` in place; everything
/// else is the frame's, computed once.
pub(crate) struct Context {
    pub settings: MethodSettings,
    pub basis: LightBasis,
    /// The light direction flipped, if needed, so that view depth grows along it (`d'` in
    /// [`super::ssm`]).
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
    /// What [`error::predict`] samples, the same for every candidate of a frame.
    pub prediction: error::PredictionFrame,
}

/// A caster's footprint in the light plane, see [`ShadowPlan::caster_footprint`].
#[derive(Clone, Debug)]
pub struct CasterFootprint {
    /// Convex hull of the projected box corners.
    pub hull: Vec<DVec2>,
    /// Smallest light depth of the box.
    pub w_lo: f64,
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
    /// For SSM: the analytic errors at unit resolution (`m * rect side`) along `t` (the unit
    /// square's `a`) and `s`.
    pub unit_error: Option<(f64, f64)>,
    /// Whether the layout turned the rectangle: `s` along the atlas x axis, `a` along y.
    pub transposed: bool,
}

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

/// Relative margin put around a visible depth range (see [`build_plan_visible`]): the range is
/// a frame old, so a moving camera may see a little nearer or farther than it says.
pub const VISIBLE_MARGIN: f64 = 0.1;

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

/// What the stable planner ([`super::stable`]) changes of a frame's inputs.
#[derive(Clone, Copy, Debug, Default)]
pub(crate) struct Overrides {
    /// The light basis to use instead of the camera's ([`LightBasis::new`]).
    pub basis: Option<LightBasis>,
    /// Near and far as given: not fitted to the bounds or the visible depth; the light depth
    /// range is then the scene bounds' (constant for a static scene and light).
    pub range: Option<(f64, f64)>,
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
    let (subdivisions, choice) = choose(&mut ctx);
    let empty = empty_plan(&ctx);
    if subdivisions.is_empty() {
        return Ok(empty);
    }
    let predicted_max_m = max_m(&subdivisions);
    let predicted_max_m_paper = max_of(&subdivisions, |p| p.m_max_paper);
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

/// A plan without subdivisions for the context's frame.
fn empty_plan(ctx: &Context) -> ShadowPlan {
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
    let basis = overrides
        .basis
        .unwrap_or_else(|| LightBasis::new(d, camera));
    let d_view = if d.dot(camera.forward) >= 0.0 { d } else { -d };
    let angle_deg = d.dot(camera.forward).clamp(-1.0, 1.0).acos().to_degrees();
    let (fitted, all) = fit_depth(camera, bounds, visible_depth, overrides.range);
    let receivers = geom::receiver_points(&fitted, fitted.near, fitted.far, bounds);
    let receivers = if receivers.len() >= 3 { receivers } else { all };
    let receivers_hull = geom::convex_hull(
        &receivers
            .iter()
            .map(|p| basis.project(*p))
            .collect::<Vec<_>>(),
    );
    let depths = |pts: &mut dyn Iterator<Item = DVec3>| {
        pts.fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), p| {
            let w = basis.depth(p);
            (lo.min(w), hi.max(w))
        })
    };
    let (mut w_min, mut w_max) = depths(&mut receivers.iter().copied());
    if let Some(b) = bounds {
        let (lo, hi) = depths(&mut b.corners().into_iter());
        w_min = w_min.min(lo);
        if overrides.range.is_some() {
            // Stable: the bounds' range, whatever the receivers of this frame are.
            (w_min, w_max) = (lo, hi);
        }
    }
    let prediction = error::PredictionFrame::new(&fitted, d_view, bounds, &receivers);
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
    };
    if ctx.receivers.is_empty() {
        return Ok(Err(empty_plan(&ctx)));
    }
    Ok(Ok(ctx))
}

/// The camera with near and far fitted to the receivers (a smaller far/near ratio helps every
/// method), and the receiver volume's vertices before the fit. `range` replaces the fit.
fn fit_depth(
    camera: &Camera,
    bounds: Option<&Aabb>,
    visible_depth: Option<(f64, f64)>,
    range: Option<(f64, f64)>,
) -> (Camera, Vec<DVec3>) {
    let all = geom::receiver_points(camera, camera.near, camera.far, bounds);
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
        Some((lo, hi)) if lo.is_finite() && hi.is_finite() && 0.0 < lo && lo <= hi => (
            zmin.max(lo * (1.0 - VISIBLE_MARGIN)),
            zmax.min(hi * (1.0 + VISIBLE_MARGIN)),
        ),
        _ => (zmin, zmax),
    };
    fitted.near = zmin.max(camera.near).min(camera.far);
    fitted.far = zmax.min(camera.far).max(fitted.near * (1.0 + 1e-6));
    (fitted, all)
}

/// What a plan kept of the settings it was asked for.
///
/// Every method leaves out what does not pay, by its predicted maximum `m` (the texel's
/// largest extent): SSM and cascades make a split (`k` up to the `k` asked) only where it lowers
/// the predicted maximum by at least [`MIN_SPLIT_GAIN`], and every method other than uniform is
/// replaced by the uniform map where that predicts a lower maximum (the practitioners' fallback:
/// robust LiSPSM and TSM turn uniform where their warp cannot help). So in its default setting
/// no method is predicted worse than the uniform map.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct PlanChoice {
    /// The `k` asked for (1 for the single-map methods).
    pub asked_k: u32,
    /// The `k` built (0 when the uniform map replaced the method).
    pub kept_k: u32,
    /// Whether the uniform map replaced the method.
    pub uniform_fallback: bool,
    /// SSM faces given a warp uniform along their depth (`xi = -1`): where a face lies nearly
    /// along the light, its perspective's iso-`t` lines fan out almost parallel to its iso-`s`
    /// lines and shear its texels more than the warp gains; without the warp (and in the
    /// altitude frame) the texels are rectangles.
    pub unsheared: Vec<Face>,
    /// Why, in one line (empty when everything asked was kept).
    pub why: String,
}

impl PlanChoice {
    fn as_asked(settings: &MethodSettings) -> Self {
        let k = splits_asked(settings);
        Self {
            asked_k: k,
            kept_k: k,
            uniform_fallback: false,
            unsheared: Vec::new(),
            why: String::new(),
        }
    }
}

/// The smallest relative drop of the predicted maximum that justifies one more split.
pub const MIN_SPLIT_GAIN: f64 = 0.01;

fn splits_asked(settings: &MethodSettings) -> u32 {
    match settings.method {
        Method::Ssm | Method::Cascades => settings.k,
        _ => 1,
    }
}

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
        let (drafts, rects) = super::stable::snapped_maps(ctx);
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
        Method::Cascades => {
            let (drafts, rects) = cascades::build(ctx);
            return packed_cascades(ctx, drafts, rects);
        }
        Method::Ssm => ssm::build(ctx),
    };
    assemble_all(ctx, drafts, rects)
}

fn assemble_all(ctx: &Context, drafts: Vec<Draft>, rects: Vec<AtlasRect>) -> Vec<Subdivision> {
    let mut subdivisions: Vec<Subdivision> = drafts
        .into_iter()
        .zip(rects)
        .map(|(draft, rect)| assemble(ctx, draft, rect))
        .collect();
    error::predict(ctx, &mut subdivisions);
    subdivisions
}

/// Cascades in equal grid cells, or packed at the smallest common error as SSM's rectangles
/// are ([`super::layout::pack`]), whichever predicts the lower maximum. A cascade is an
/// orthographic map (texels unsheared), so its demand at unit resolution along each atlas
/// axis is its sampled error there times the cell's side.
fn packed_cascades(ctx: &Context, drafts: Vec<Draft>, grid: Vec<AtlasRect>) -> Vec<Subdivision> {
    let on_grid = assemble_all(ctx, drafts.clone(), grid);
    let demands: Vec<(f64, f64)> = on_grid
        .iter()
        .map(|s| {
            (
                s.predicted.m_x * f64::from(s.rect.w),
                s.predicted.m_y * f64::from(s.rect.h),
            )
        })
        .collect();
    let Some(placed) = layout::pack(ctx.settings.atlas_size, ctx.settings.gutter, &demands) else {
        return on_grid;
    };
    let (rects, drafts): (Vec<AtlasRect>, Vec<Draft>) = placed
        .into_iter()
        .zip(drafts)
        .map(|((rect, transposed), d)| (rect, Draft { transposed, ..d }))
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
fn choose(ctx: &mut Context) -> (Vec<Subdivision>, PlanChoice) {
    let asked = ctx.settings;
    let mut choice = PlanChoice::as_asked(&asked);
    let standard_stable =
        asked.stable && matches!(asked.method, Method::Uniform | Method::Cascades);
    if asked.method == Method::Uniform || !asked.adaptive || standard_stable {
        return (build_method(ctx), choice);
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
    let uniform = candidate(
        ctx,
        MethodSettings {
            method: Method::Uniform,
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

/// A world-space plane parallel to nothing in particular: `(n, -dot(n, p0))` with `n` unit, or
/// [`UNUSED_PLANE`] when `n` is degenerate.
pub(crate) fn plane_through(normal: DVec3, p0: DVec3) -> DVec4 {
    match normal.try_normalize() {
        Some(n) => n.extend(-n.dot(p0)),
        None => UNUSED_PLANE,
    }
}

/// The selection score of a point for a subdivision: its smallest plane value.
pub fn selection_score(s: &Subdivision, p: DVec3) -> f64 {
    s.planes
        .iter()
        .map(|pl| pl.truncate().dot(p) + pl.w)
        .fold(f64::INFINITY, f64::min)
}

/// [`ShadowPlan::select`] over a slice of subdivisions.
pub fn select(subdivisions: &[Subdivision], p: DVec3) -> Option<usize> {
    let mut best = None;
    let mut best_score = f64::NEG_INFINITY;
    for (i, s) in subdivisions.iter().enumerate() {
        let score = selection_score(s, p);
        if score >= 0.0 {
            // Inside: regions are disjoint, so no later one scores more (ties at 0 go to the
            // lowest index either way). The shader stops here too.
            return Some(i);
        }
        if score > best_score {
            best_score = score;
            best = Some(i);
        }
    }
    best
}

impl ShadowPlan {
    /// The subdivision a world point belongs to, by the rule the fragment shader uses: the first
    /// whose smallest selection-plane value is `>= 0`, else the one where it is largest (ties:
    /// the lowest index); both are the argmax, since regions are disjoint. A point inside
    /// one region scores `>= 0` there and `<= 0` in every other, so this is that region; a point
    /// a rounding error outside every region goes to the nearest. `None` when there are no
    /// subdivisions.
    pub fn select(&self, p: DVec3) -> Option<usize> {
        select(&self.subdivisions, p)
    }

    /// Whether every number in the plan is finite.
    pub fn is_finite(&self) -> bool {
        self.predicted_max_m.is_finite()
            && self.light_from_world.is_finite()
            && self.subdivisions.iter().all(|s| {
                s.clip_from_world.is_finite()
                    && s.planes.iter().all(|p| p.is_finite())
                    && s.ls_region.iter().all(|p| p.is_finite())
                    && s.predicted.m_max.is_finite()
                    && s.alpha.is_finite()
                    && s.n.is_none_or(f64::is_finite)
            })
    }

    /// Atlas texel coordinates (x right, y down) and linear depth (`clip.z`, not divided by
    /// `clip.w`) of a world point in subdivision `i`.
    pub fn atlas_coords(&self, i: usize, p: DVec3) -> (DVec2, f64) {
        let c = self.subdivisions[i].clip_from_world * p.extend(1.0);
        let (x, y) = (c.x / c.w, c.y / c.w);
        let r = f64::from(self.atlas_size);
        (DVec2::new((x + 1.0) * 0.5 * r, (1.0 - y) * 0.5 * r), c.z)
    }

    /// Whether a caster's world-space box can throw a shadow into subdivision `i`: its light-plane
    /// footprint overlaps the subdivision's receiver region and it is not entirely beyond the
    /// receivers along the light.
    pub fn may_cast_into(&self, i: usize, caster: &Aabb) -> bool {
        self.may_cast_footprint_into(i, &self.caster_footprint(caster))
    }

    /// A caster's light-plane footprint (convex hull of its projected box) and its smallest
    /// light depth: computed once per caster and frame, then tested against every subdivision.
    pub fn caster_footprint(&self, caster: &Aabb) -> CasterFootprint {
        let mut ls = Vec::with_capacity(8);
        let mut w_lo = f64::INFINITY;
        for c in caster.corners() {
            let q = self.light_from_world.transform_point3(c);
            ls.push(DVec2::new(q.x, q.y));
            w_lo = w_lo.min(q.z);
        }
        CasterFootprint {
            hull: geom::convex_hull(&ls),
            w_lo,
        }
    }

    /// [`ShadowPlan::may_cast_into`] for a precomputed footprint.
    pub fn may_cast_footprint_into(&self, i: usize, f: &CasterFootprint) -> bool {
        f.w_lo <= self.ls_depth_range.1
            && geom::convex_polygons_overlap(&f.hull, &self.subdivisions[i].ls_region)
    }
}
