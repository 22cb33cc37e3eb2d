//! Single-map methods: uniform, LiSPSM and TSM. Each is one [`warp::fit_axis_warp`] over the
//! receivers' light-plane hull; they differ in the axis and the warp strength `b`.
//!
//! - **uniform**: `b = 0`, axis = the view direction projected on the light plane.
//! - **lispsm** (Wimmer et al. 2004), with `n` from Wimmer and Scherzer's general formula (the
//!   robust LiSPSM of their reference code, `calcNoptGeneral`), generalised with the paper's
//!   `xi`. The centre of projection lies on the centre line through the eye's lateral position,
//!   `n` before the near side `v0` of the receivers' hull along the warp axis; `d` is the hull's
//!   extent along the axis. On the light-plane line through the eye along the axis, view depth is
//!   `z(v) = (v - v_eye) sin(gamma)` (the axis is the view direction projected, of length
//!   `sin(gamma)`), so the warp's near and far sides are at view depths `z0 = (v0 - v_eye)
//!   sin(gamma)` and `z1 = z0 + d sin(gamma)`, and `n = d / (sqrt(z1 / z0) - 1)`: at `gamma =
//!   90` degrees the classic `n_opt = z_n + sqrt(z_n z_f)`, and as `gamma` falls the `sin(gamma)`
//!   weakens the warp toward uniform. With the paper's `xi`: `alpha_L = z1 / z0` and `n = n(xi,
//!   alpha_L) d / (alpha_L - 1)` (Eq. 4 in units of `d / (alpha_L - 1)`; `xi = 0` is the formula
//!   above), i.e. `b = d / n = (alpha_L - 1) / n(xi, alpha_L)`. When the eye lies inside the
//!   hull's range along the axis (`z0 <= 0`: light nearly along the view, the frustum's
//!   projection surrounds the eye) no warp along one axis helps, and LiSPSM is uniform (Ogre's
//!   rule: `z0` and `z1` on both sides of the eye). `z0` is never taken nearer than the nearest
//!   receiver's view depth: the finest texels go no nearer than anything that is drawn.
//!   Whatever the formula gives, [`crate::math::choice`] keeps the uniform map where it predicts a
//!   lower maximum (the practitioners' fallback).
//! - **tsm** (Martin and Tan 2004): axis = the centre line from the projected near-plane centre
//!   to the projected far-plane centre; `b` puts the focus point on the 80% line: with the focus
//!   at `v_f` along the axis, `s(v_f) = 0.8` gives `b = (4 - 5 v_f) / v_f` (the TSM paper's
//!   `eta = lambda delta' (1 + xi) / (lambda - 2 delta' - lambda xi)` with `xi = -0.6`, as `b =
//!   lambda / eta`). The focus point is on the view axis at depth `near (far / near)^tsm_focus`:
//!   geometric in depth, so one default holds across far/near ratios (a fixed fraction of the
//!   linear depth range, as in Martin and Tan's examples, gives the same `b` whatever far/near
//!   is, far too strong at far/near 10^4 and too weak at 10). The default 0.7: at 90 degrees
//!   the best focus is 0.8 at far/near 10, 0.7 at 100, 0.65 at 1000 and 10^4, which is where
//!   the 80% rule gives LiSPSM's optimal strength (`b = sqrt(alpha) - 1` at `v_f = 4 / (b + 5)`:
//!   focus fraction 0.78, 0.72, 0.68, 0.65); at 0.7 TSM's predicted max m is within 1.35x of its
//!   best focus for far/near 10..1000 and 1.75x at 10^4 (`ssm plan`, 45..135 degrees). A focus
//!   before the receivers' near
//!   side (`v_f <= 0`) or past the 80% line cannot be put on it: TSM is uniform there. When the
//!   centre line degenerates (light along the view) TSM has no axis and is uniform too; and
//!   [`crate::math::choice`] keeps the uniform map wherever it predicts less.
use glam::DVec2;

use crate::math::build::context::{Context, Draft};
use crate::math::error::analysis;
use crate::math::geometry::warp::{self, B_MAX};
use crate::math::plan::output::{Region, UNUSED_PLANE};
use crate::math::plan::settings::Method;

/// Builds the one subdivision of a single-map method.
pub(crate) fn build(ctx: &Context) -> Draft {
    let cam = &ctx.fitted;
    let basis = &ctx.basis;
    let hull = &ctx.receivers_hull;
    // The basis' v axis is the projected view direction, so in light-plane coordinates the view
    // axis is +y.
    let view_axis = DVec2::Y;
    let origin = basis.project(cam.position);
    let alpha = cam.far / cam.near;

    let (axis, b, n) = match ctx.settings.method {
        Method::Lispsm => {
            let z_nearest = nearest_depth(cam, &ctx.receivers);
            let (b, n) = lispsm_strength(ctx, hull, z_nearest, origin, view_axis);
            (view_axis, b, n.map(|(n, _)| n))
        }
        Method::Tsm => {
            let near_c = basis.project(cam.point_at(0.0, 0.0, cam.near));
            let far_c = basis.project(cam.point_at(0.0, 0.0, cam.far));
            let extent = hull
                .iter()
                .map(|p| (*p - near_c).length())
                .fold(0.0, f64::max);
            match (far_c - near_c).try_normalize() {
                Some(axis) if (far_c - near_c).length() > 1e-9 * extent => {
                    let along: Vec<f64> = hull.iter().map(|p| (*p - near_c).dot(axis)).collect();
                    let v0 = along.iter().copied().fold(f64::INFINITY, f64::min);
                    let v1 = along.iter().copied().fold(f64::NEG_INFINITY, f64::max);
                    let focus_depth = cam.near * (cam.far / cam.near).powf(ctx.settings.tsm_focus);
                    let focus = basis.project(cam.point_at(0.0, 0.0, focus_depth));
                    let v_f = ((focus - near_c).dot(axis) - v0) / (v1 - v0).max(1e-300);
                    let b = if v_f < 0.8 && v_f > 0.0 {
                        ((4.0 - 5.0 * v_f) / v_f).min(B_MAX)
                    } else {
                        0.0
                    };
                    (axis, b, None)
                }
                _ => (view_axis, 0.0, None),
            }
        }
        _ => (view_axis, 0.0, None),
    };
    Draft {
        region: Region::Whole,
        h: warp::fit_axis_warp(hull, origin, axis, b),
        planes: [UNUSED_PLANE; 4],
        ls_region: hull.clone(),
        alpha,
        n,
        unit_error: None,
        transposed: false,
    }
}

/// The smallest view depth of `points`, never nearer than the camera's near plane.
pub(crate) fn nearest_depth(
    cam: &crate::math::geometry::view::Camera,
    points: &[glam::DVec3],
) -> f64 {
    points
        .iter()
        .map(|p| cam.view_depth(*p))
        .fold(f64::INFINITY, f64::min)
        .max(cam.near)
}

/// LiSPSM's warp strength `b` over the light-plane polygon `hull` whose receivers lie no
/// nearer than view depth `z_nearest`, with its `n` (Eq. 4 units) and far/near ratio
/// `alpha_L` along the centre line (the module docs); `b = 0` and `None` where it is uniform.
/// `super::cascades` calls it for each slab of `zpw`.
pub(crate) fn lispsm_strength(
    ctx: &Context,
    hull: &[DVec2],
    z_nearest: f64,
    origin: DVec2,
    axis: DVec2,
) -> (f64, Option<(f64, f64)>) {
    let cam = &ctx.fitted;
    let sin_gamma = ctx.basis.d.cross(cam.forward).length();
    let (v0, v1) = hull
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), p| {
            let v = (*p - origin).dot(axis);
            (lo.min(v), hi.max(v))
        });
    let d = v1 - v0;
    let z0 = v0 * sin_gamma;
    if !(sin_gamma > 1e-12 && d > 0.0 && z0 > 0.0 && d.is_finite()) {
        return (0.0, None);
    }
    let z0 = z0.max(z_nearest);
    let alpha_l = 1.0 + d * sin_gamma / z0;
    let n = analysis::n_of_xi(ctx.settings.xi, alpha_l);
    if !(n.is_finite() && alpha_l > 1.0) {
        return (0.0, None);
    }
    let b = ((alpha_l - 1.0) / n).min(B_MAX);
    (b, Some((n, alpha_l)))
}
