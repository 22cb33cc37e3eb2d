//! Cascaded shadow maps: `k` z-partitions with the practical split scheme (Zhang et al. 2006),
//! `z_i = lambda near (far / near)^(i / k) + (1 - lambda) (near + (far - near) i / k)`, each an
//! orthographic map fitted to its slab of the view frustum (clipped to the scene bounds), laid
//! out as equal cells of a near-square grid, or packed at the smallest common error where that
//! predicts less (`super::plan`, as SSM's rectangles are packed). A point selects its cascade
//! by view depth: the selection planes are perpendicular to the view direction.

use glam::DVec2;

use super::context::{Context, Draft, plane_through};
use super::geom;
use super::layout::{self, AtlasRect};
use super::output::{Region, UNUSED_PLANE};
use super::warp;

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

/// Builds the cascades and their grid cells. Cascades with no receivers are left out.
pub(crate) fn build(ctx: &Context) -> (Vec<Draft>, Vec<AtlasRect>) {
    let cam = &ctx.fitted;
    let z = split_depths(cam.near, cam.far, ctx.settings.k, ctx.settings.lambda);
    let mut drafts = Vec::new();
    for i in 0..z.len() - 1 {
        let (z0, z1) = (z[i], z[i + 1]);
        let bounds = ctx.bounds.as_ref();
        let pts = geom::receiver_points(cam, z0, z1, bounds);
        if pts.len() < 3 {
            continue;
        }
        let hull = geom::convex_hull(
            &pts.iter()
                .map(|p| ctx.basis.project(*p))
                .collect::<Vec<_>>(),
        );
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
        drafts.push(Draft {
            region: Region::Cascade { index: i as u32 },
            h: warp::fit_axis_warp(&hull, origin, DVec2::Y, 0.0),
            planes,
            ls_region: hull,
            alpha: z1 / z0,
            n: None,
            unit_error: None,
            transposed: false,
        });
    }
    let rects = layout::grid(ctx.settings.atlas_size, ctx.settings.gutter, drafts.len());
    (drafts, rects)
}
