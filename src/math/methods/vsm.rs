//! Virtual shadow maps' clipmap levels for a directional light, as the practitioners run them
//! (UE5's virtual shadow maps; the open implementation in GPU Zen 3; Sakmary's resolution
//! matched VSM): level `L` has texels `2^L` world units wide, so each level is twice the texel
//! size (and extent) of the one before; its virtual map is a grid of `G x G` pages of
//! `P x P` texels, snapped to whole pages of the light plane (world-stable: the grid moves
//! by whole pages, never by a fraction of a texel); only the pages some pixel selects get
//! texels ([`crate::math::pages`], fixed-size pages).
//!
//! # Which level a pixel takes
//! The resolution-matched rule: the finest level whose texel is no wider than `s` pixel
//! footprints at the pixel. A pixel of view depth `z` has the footprint `w z` (`w` the pixel
//! beam width per unit depth), so level `L` serves `z` in `[2^L / (s w), 2^(L+1) / (s w))`
//! and its pixels get `m = 2^L / (w z)` in `(s / 2, s]` (the orthographic map's texel extent
//! over the pixel width). These depth slabs are the selection (planes perpendicular to the
//! view direction, as cascades select); the scale `s` is the level bias as a continuous
//! factor, which the pool decides: the finest `s` whose pages fit
//! ([`crate::math::plan::MethodSettings::vsm_scale`]). (UE5 selects by distance to the camera
//! rather than view depth; both are the footprint of a pixel near the view axis.)

use glam::{DMat3, DVec2, DVec3};

use crate::math::build::context::{Context, Draft, plane_through};
use crate::math::geometry::{frustum, polygon};
use crate::math::plan::atlas::AtlasRect;
use crate::math::plan::output::{Region, UNUSED_PLANE};
use crate::math::plan::pages::MAX_GRID;

/// Most levels a plan has (the renderer's subdivisions, less the fallback map).
pub const MAX_LEVELS: usize = 30;

/// The levels `L` whose slabs meet `[near, far]` at scale `s`, `w` the pixel beam width per
/// unit depth: from the level holding `near` to the one holding `far`.
pub fn levels(near: f64, far: f64, s: f64, w: f64) -> std::ops::RangeInclusive<i32> {
    let level = |z: f64| (s * w * z).log2().floor() as i32;
    let lo = level(near);
    let hi = level(far).max(lo).min(lo + MAX_LEVELS as i32 - 1);
    lo..=hi
}

/// The view depth where level `level` starts.
pub fn level_start(level: i32, s: f64, w: f64) -> f64 {
    2f64.powi(level) / (s * w)
}

/// The levels as drafts and their virtual rectangles (`G P` square, `G` the largest grid any
/// level needs, at most [`MAX_GRID`]), and `G`.
pub(crate) fn build(ctx: &Context) -> (Vec<Draft>, Vec<AtlasRect>, u32) {
    let cam = &ctx.fitted;
    let s = ctx.settings.vsm_scale;
    let w = 2.0 * cam.tan_half_fov_y() / cam.height_px;
    let range = levels(cam.near, cam.far, s, w);
    let (first, last) = (*range.start(), *range.end());
    let mut slabs = Vec::new();
    for level in range {
        let z0 = level_start(level, s, w).max(cam.near);
        let z1 = level_start(level + 1, s, w).min(cam.far);
        if z1 <= z0 {
            continue;
        }
        let pts = frustum::receiver_points(cam, z0, z1, ctx.bounds.as_ref());
        if pts.len() < 3 {
            continue;
        }
        let hull = polygon::convex_hull(
            &pts.iter()
                .map(|q| ctx.basis.project(*q))
                .collect::<Vec<_>>(),
        );
        let hull = ctx.fit(hull, Some((z0, z1)));
        if hull.len() >= 3 {
            slabs.push((level, z0, z1, hull));
        }
    }
    // Each level's grid snapped to whole pages of the light plane: its corner and span in
    // pages. The page side is the setting's, doubled where a level would need more than
    // MAX_GRID pages across (a wide view at a fine scale).
    let grid_of = |p: u32, level: i32, hull: &[DVec2]| {
        let page = f64::from(p) * 2f64.powi(level);
        let lo = hull
            .iter()
            .fold(DVec2::splat(f64::INFINITY), |a, q| a.min(*q));
        let hi = hull
            .iter()
            .fold(DVec2::splat(f64::NEG_INFINITY), |a, q| a.max(*q));
        let origin = (lo / page).floor();
        let span = ((hi / page).ceil() - origin).max_element().max(1.0);
        (origin * page, span)
    };
    let mut p = ctx.settings.page_texels.max(1);
    let span_at = |p: u32| {
        slabs
            .iter()
            .map(|(l, _, _, h)| grid_of(p, *l, h).1)
            .fold(1.0, f64::max)
    };
    while span_at(p) > f64::from(MAX_GRID) && p < 1 << 14 {
        p *= 2;
    }
    let grid = (span_at(p) as u32).clamp(1, MAX_GRID);
    let side = grid * p;
    let f = cam.forward;
    let mut drafts = Vec::new();
    let mut rects = Vec::new();
    for (level, z0, z1, hull) in slabs {
        let (corner, _) = grid_of(p, level, &hull);
        let extent = f64::from(side) * 2f64.powi(level);
        let mut planes = [UNUSED_PLANE; 4];
        if level > first {
            planes[0] = plane_through(f, cam.position + f * z0);
        }
        if level < last {
            planes[1] = plane_through(-f, cam.position + f * z1);
        }
        // Light plane to the unit square: a = (u - corner.x) / extent, s = (v - corner.y) / extent.
        let h = DMat3::from_cols(
            DVec3::new(1.0 / extent, 0.0, 0.0),
            DVec3::new(0.0, 1.0 / extent, 0.0),
            DVec3::new(-corner.x / extent, -corner.y / extent, 1.0),
        );
        drafts.push(Draft {
            region: Region::Level { level, grid },
            h,
            planes,
            ls_region: hull,
            alpha: z1 / z0,
            n: None,
            unit_error: None,
            transposed: false,
        });
        rects.push(AtlasRect {
            x: 0,
            y: 0,
            w: side,
            h: side,
        });
    }
    (drafts, rects, grid)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Every depth of `[near, far]` lies in exactly one level's slab, and a pixel there gets
    /// `m = 2^L / (w z)` in `(s / 2, s]`: checked by walking depths, not by the formulas'
    /// inverse.
    #[test]
    fn each_depth_takes_the_level_that_gives_it_m_in_half_s_to_s() {
        let (near, far, w) = (0.5, 4000.0, 2.0 * (0.5f64).tan() / 384.0);
        for s in [0.3, 0.7, 1.0, 2.5] {
            let range = levels(near, far, s, w);
            let mut z = near;
            while z < far {
                let holding: Vec<i32> = range
                    .clone()
                    .filter(|&l| level_start(l, s, w) <= z && z < level_start(l + 1, s, w))
                    .collect();
                assert_eq!(holding.len(), 1, "s {s}, z {z}: levels {holding:?}");
                let m = 2f64.powi(holding[0]) / (w * z);
                assert!(
                    m > 0.5 * s * (1.0 - 1e-12) && m <= s * (1.0 + 1e-12),
                    "s {s} z {z}: m {m}"
                );
                z *= 1.07;
            }
        }
    }
}
