//! Single-map methods: uniform, LiSPSM and TSM. Each is one [`warp::fit_axis_warp`] over the
//! receivers' light-plane hull; they differ in the axis and the warp strength `b`.
//!
//! - **uniform**: `b = 0`, axis = the view direction projected on the light plane.
//! - **lispsm** (Wimmer et al. 2004, generalised with the paper's `xi`): same axis; the centre
//!   of projection sits `n_world = n(xi, alpha) near / sin(gamma)` before the near side of the
//!   receivers, `gamma` the light-view angle and `n(xi, alpha)` Eq. 4. At `gamma = 90` degrees
//!   this is exactly the paper's canonical warp (`n_world = n near`, depth range `far - near`);
//!   the `1 / sin(gamma)` is LiSPSM's own weakening of the warp as light and view become
//!   parallel, which reaches uniform (`b = 0`) at `gamma = 0` or 180.
//! - **tsm** (Martin and Tan 2004): axis = the centre line from the projected near-plane centre
//!   to the projected far-plane centre; `b` puts the focus point (view depth
//!   `near + tsm_focus (far - near)` on the view axis) on the 80% line: with the focus at
//!   `v_f` along the axis, `s(v_f) = 0.8` gives `b = (4 - 5 v_f) / v_f` (the TSM paper's
//!   `eta = lambda delta' (1 + xi) / (lambda - 2 delta' - lambda xi)` with `xi = -0.6`, as `b =
//!   lambda / eta`). When the centre line degenerates (light along the view) TSM has no axis and
//!   falls back to uniform.

use glam::DVec2;

use super::analysis;
use super::plan::{Context, Draft, Region, UNUSED_PLANE};
use super::types::Method;
use super::warp;

/// Largest warp strength used; keeps `W` finite when a method asks for a near-singular warp.
pub(crate) const B_MAX: f64 = 1e7;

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
            let sin_gamma = ctx.basis.d.cross(cam.forward).length();
            let n = analysis::n_of_xi(ctx.settings.xi, alpha);
            let n_world = n * cam.near / sin_gamma;
            let depth = extent_along(hull, origin, view_axis);
            let b = if n_world.is_finite() && sin_gamma > 1e-12 {
                (depth / n_world).min(B_MAX)
            } else {
                0.0
            };
            (view_axis, b, (b > 0.0).then_some(n / sin_gamma))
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
                    let focus_depth = cam.near + ctx.settings.tsm_focus * (cam.far - cam.near);
                    let focus = basis.project(cam.point_at(0.0, 0.0, focus_depth));
                    let v_f = ((focus - near_c).dot(axis) - v0) / (v1 - v0).max(1e-300);
                    let b = if v_f < 0.8 && v_f > 0.0 {
                        ((4.0 - 5.0 * v_f) / v_f).min(B_MAX)
                    } else if v_f <= 0.0 {
                        B_MAX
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

/// Extent of a point set along an axis.
pub(crate) fn extent_along(points: &[DVec2], origin: DVec2, axis: DVec2) -> f64 {
    let (lo, hi) = points
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), p| {
            let d = (*p - origin).dot(axis);
            (lo.min(d), hi.max(d))
        });
    (hi - lo).max(0.0)
}
