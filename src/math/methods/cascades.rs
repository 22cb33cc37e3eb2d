//! Cascaded shadow maps: `k` z-partitions with the practical split scheme (Zhang et al. 2006),
//! `z_i = lambda near (far / near)^(i / k) + (1 - lambda) (near + (far - near) i / k)`, each an
//! orthographic map fitted to its slab of the view frustum (clipped to the scene bounds), laid
//! out as equal cells of a near-square grid, or packed at the smallest common error where that
//! predicts less (`super::plan`, as SSM's rectangles are packed). A point selects its cascade
//! by view depth: the selection planes are perpendicular to the view direction.
//!
//! **z-partitioning with warping** (`zpw`, the ZP+W of Lloyd et al., EGSR 2006; Filament's
//! cascades with LiSPSM) is the same slabs, each with LiSPSM's warp for its own slab: the
//! general `n` of [`crate::math::methods::single`] computed over the slab's hull, with the slab's nearest
//! receiver as `z0` (the slab is a frustum of far/near `z_(i+1) / z_i` seen at the light's
//! angle, where Wimmer's formula applies as to the whole frustum). Where the warp is predicted
//! worse than the slab's orthographic map, the slab keeps the orthographic one (`super::plan`'s
//! `unwarped_where_better`: the practitioners' uniform fallback, per slab). At `k = 1` the one slab is
//! the whole receiver volume and `zpw` is LiSPSM (tested).

use glam::DVec2;

use super::single;
use crate::math::build::context::{Context, Draft, plane_through};
use crate::math::build::layout;
use crate::math::geometry::warp;
use crate::math::geometry::{frustum, polygon};
use crate::math::plan::atlas::AtlasRect;
use crate::math::plan::output::{Region, UNUSED_PLANE};
use crate::math::plan::settings::Method;

/// The practical split depths `z_0 = near, ..., z_k = far`.
pub fn split_depths(near: f64, far: f64, k: u32, lambda: f64) -> Vec<f64> {
    let kf = f64::from(k.max(1));
    (0..=k.max(1))
        .map(|i| {
            let f = f64::from(i) / kf;
            let log = near * (far / near).powf(f);
            let lin = near + (far - near) * f;
            if i == 0 {
                near
            } else if i == k.max(1) {
                far
            } else {
                lambda * log + (1.0 - lambda) * lin
            }
        })
        .collect()
}

/// Builds the cascades and their grid cells. Cascades with no receivers are left out. `zpw`
/// warps each slab with LiSPSM's `n` for that slab (`warped`), else the slab is orthographic.
pub(crate) fn build(ctx: &Context, warped: bool) -> (Vec<Draft>, Vec<AtlasRect>) {
    let cam = &ctx.fitted;
    let z = split_depths(cam.near, cam.far, ctx.settings.k, ctx.settings.lambda);
    let mut drafts = Vec::new();
    for i in 0..z.len() - 1 {
        let (z0, z1) = (z[i], z[i + 1]);
        let bounds = ctx.bounds.as_ref();
        let pts = frustum::receiver_points(cam, z0, z1, bounds);
        if pts.len() < 3 {
            continue;
        }
        let hull = polygon::convex_hull(
            &pts.iter()
                .map(|p| ctx.basis.project(*p))
                .collect::<Vec<_>>(),
        );
        // Fitted to the slab's pixels (SDSM's per-partition bounds), where there are samples.
        let hull = ctx.fit(hull, Some((z0, z1)));
        if hull.len() < 3 {
            continue;
        }
        let origin = ctx.basis.project(cam.position);
        let f = cam.forward;
        let mut planes = [UNUSED_PLANE; 4];
        if i > 0 {
            planes[0] = plane_through(f, cam.position + f * z0);
        }
        if i + 2 < z.len() {
            planes[1] = plane_through(-f, cam.position + f * z1);
        }
        let (b, n) = if warped && ctx.settings.method == Method::Zpw {
            let z_nearest = single::nearest_depth(cam, &pts).max(ctx.sample_nearest((z0, z1)));
            let (b, n) = single::lispsm_strength(ctx, &hull, z_nearest, origin, DVec2::Y);
            (b, n.map(|(n, _)| n))
        } else {
            (0.0, None)
        };
        drafts.push(Draft {
            region: Region::Cascade { index: i as u32 },
            h: warp::fit_axis_warp(&hull, origin, DVec2::Y, b),
            planes,
            ls_region: hull,
            alpha: z1 / z0,
            n,
            unit_error: None,
            transposed: false,
        });
    }
    let rects = layout::grid(ctx.settings.atlas_size, ctx.settings.gutter, drafts.len());
    (drafts, rects)
}

/// The orthographic maps of `warped`'s slabs (what [`build`] without the warp gives, slab
/// for slab: emptiness and regions do not depend on the warp), without cutting the slabs again.
pub(crate) fn unwarped(ctx: &Context, warped: &[Draft]) -> Vec<Draft> {
    let origin = ctx.basis.project(ctx.fitted.position);
    warped
        .iter()
        .map(|d| Draft {
            h: warp::fit_axis_warp(&d.ls_region, origin, DVec2::Y, 0.0),
            n: None,
            ..d.clone()
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use glam::DVec3;

    use crate::math::{Aabb, Camera, Light, Method, MethodSettings, ShadowPlan, build_plan};

    fn street() -> (Camera, Aabb) {
        let mut cam = Camera::look_at(
            DVec3::new(0.0, 2.0, 0.0),
            DVec3::new(0.0, 1.5, -10.0),
            DVec3::Y,
        );
        cam.near = 0.5;
        cam.far = 400.0;
        let bounds = Aabb::new(DVec3::new(-60.0, -1.0, -420.0), DVec3::new(60.0, 25.0, 5.0));
        (cam, bounds)
    }

    fn plan(method: Method, k: u32, angle_deg: f64, adaptive: bool) -> ShadowPlan {
        let (cam, bounds) = street();
        let light = Light::from_view_angle(&cam, angle_deg.to_radians(), 0.3);
        let settings = MethodSettings {
            method,
            k,
            adaptive,
            ..Default::default()
        };
        build_plan(&cam, &light, Some(&bounds), &settings).expect("a plan")
    }

    /// One slab is the whole receiver volume: zpw at k = 1 is LiSPSM, matrix for matrix, with
    /// the same predicted error, with and without the adaptive choice.
    #[test]
    fn zpw_with_one_slab_is_lispsm() {
        for angle in [3.0, 20.0, 45.0, 90.0, 135.0, 178.0] {
            for adaptive in [false, true] {
                let (z, l) = (
                    plan(Method::Zpw, 1, angle, adaptive),
                    plan(Method::Lispsm, 1, angle, adaptive),
                );
                assert_eq!(z.subdivisions.len(), l.subdivisions.len(), "{angle}");
                for (a, b) in z.subdivisions.iter().zip(&l.subdivisions) {
                    let (ma, mb) = (
                        a.clip_from_world.to_cols_array(),
                        b.clip_from_world.to_cols_array(),
                    );
                    let scale = mb.iter().fold(0.0f64, |s, x| s.max(x.abs()));
                    for (x, y) in ma.iter().zip(&mb) {
                        assert!(
                            (x - y).abs() <= 1e-9 * scale,
                            "{angle} {adaptive}: {ma:?} {mb:?}"
                        );
                    }
                    assert_eq!(a.rect, b.rect);
                }
                let (pz, pl) = (z.predicted_max_m, l.predicted_max_m);
                assert!(
                    (pz - pl).abs() <= 1e-9 * pl,
                    "{angle} {adaptive}: {pz} {pl}"
                );
            }
        }
    }

    /// A packed cascade's per-axis maxima are its grid cell's rescaled to its rectangle
    /// (`unit_error`, not searched): the same as the edge search finds on the packed plan
    /// itself, to rounding, for warped and orthographic slabs, turned or not.
    #[test]
    fn packed_cascades_per_axis_maxima_are_the_edge_searchs() {
        let (cam, bounds) = street();
        let mut packed = 0;
        for method in [Method::Zpw, Method::Cascades] {
            for angle in [10.0, 30.0, 60.0, 90.0, 150.0] {
                let light = Light::from_view_angle(&cam, f64::to_radians(angle), 0.3);
                let settings = MethodSettings {
                    method,
                    k: 4,
                    adaptive: false,
                    ..Default::default()
                };
                let plan = build_plan(&cam, &light, Some(&bounds), &settings).expect("plan");
                let overrides = crate::math::build::context::Overrides::default();
                let Ok(Ok(ctx)) = crate::math::build::context::context(
                    &cam,
                    &light,
                    Some(&bounds),
                    None,
                    &settings,
                    &overrides,
                ) else {
                    panic!("a context");
                };
                let mut searched = plan.subdivisions.clone();
                for s in &mut searched {
                    s.predicted.analytic = false;
                }
                crate::math::error::predict::predict(
                    &ctx.prediction,
                    &ctx.basis,
                    &ctx.fitted,
                    settings.atlas_size,
                    &mut searched,
                );
                let cells =
                    crate::math::build::layout::grid(settings.atlas_size, settings.gutter, 4);
                for (a, b) in plan.subdivisions.iter().zip(&searched) {
                    packed += usize::from(a.predicted.analytic && !cells.contains(&a.rect));
                    for (x, y) in [
                        (a.predicted.m_x, b.predicted.m_x),
                        (a.predicted.m_y, b.predicted.m_y),
                        (a.predicted.m_max, b.predicted.m_max),
                    ] {
                        assert!(
                            (x - y).abs() <= 1e-9 * y,
                            "{method:?} {angle}: {x} {y} {:?}",
                            a.rect
                        );
                    }
                }
            }
        }
        assert!(packed >= 8, "{packed} packed subdivisions checked");
    }

    /// With the light across the view each slab has a warp (LiSPSM's n is finite there), and
    /// the warped slabs predict a lower maximum than the cascades' orthographic ones.
    #[test]
    fn zpw_warps_its_slabs_where_lispsm_would() {
        let z = plan(Method::Zpw, 4, 90.0, false);
        let c = plan(Method::Cascades, 4, 90.0, false);
        assert_eq!(z.subdivisions.len(), 4);
        assert!(
            z.subdivisions
                .iter()
                .all(|s| s.n.is_some_and(f64::is_finite))
        );
        assert!(c.subdivisions.iter().all(|s| s.n.is_none()));
        assert!(
            z.predicted_max_m < 0.9 * c.predicted_max_m,
            "zpw {} cascades {}",
            z.predicted_max_m,
            c.predicted_max_m
        );
        // Light along the view: no warp along one axis helps; the slabs are orthographic.
        let z = plan(Method::Zpw, 4, 0.0, true);
        assert!(
            z.subdivisions.iter().all(|s| s.n.is_none()),
            "{:?}",
            z.choice
        );
    }
}
