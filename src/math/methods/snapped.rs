//! The standard stable maps of uniform and cascades ([`crate::math::choice::stable`] has the reasoning):
//! squares around the bounding spheres of the view frustum's slabs, their corners snapped to
//! whole texels. A method of its own, built from the shared `Context` like the others.

use glam::{DMat3, DVec2, DVec3};

use super::cascades;
use super::single;
use crate::math::build::context::{Context, Draft};
use crate::math::build::layout;
use crate::math::geometry::view::Camera;
use crate::math::plan::atlas::AtlasRect;
use crate::math::plan::output::Region;
use crate::math::plan::settings::Method;

/// The bounding sphere of the view frustum's slab `[z0, z1]`: its centre's view depth and its
/// radius (see the module docs).
pub fn slab_sphere(camera: &Camera, z0: f64, z1: f64) -> (f64, f64) {
    let q = camera.tan_half_fov_x().hypot(camera.tan_half_fov_y());
    let (r0, r1) = (z0 * q, z1 * q);
    let zc = ((z1 * z1 + r1 * r1) - (z0 * z0 + r0 * r0)) / (2.0 * (z1 - z0).max(1e-300));
    let zc = zc.clamp(z0, z1);
    let radius = (z1 - zc).hypot(r1).max((zc - z0).hypot(r0));
    (zc, radius)
}

/// The light plane to unit square map of the snapped square around the sphere of `[z0, z1]`
/// over `rect` (see the module docs).
fn snapped_square(ctx: &Context, z0: f64, z1: f64, rect: &AtlasRect) -> DMat3 {
    let cam = &ctx.fitted;
    let (zc, radius) = slab_sphere(cam, z0, z1);
    let centre = ctx.basis.project(cam.position + cam.forward * zc);
    let (w, h) = (f64::from(rect.w.max(2)), f64::from(rect.h.max(2)));
    let side = DVec2::new(2.0 * radius * w / (w - 1.0), 2.0 * radius * h / (h - 1.0));
    let texel = side / DVec2::new(w, h);
    let low = centre - DVec2::splat(radius);
    let corner = (low / texel).floor() * texel;
    // a = (u - corner.x) / side.x, s = (v - corner.y) / side.y.
    DMat3::from_cols(
        DVec3::new(1.0 / side.x, 0.0, 0.0),
        DVec3::new(0.0, 1.0 / side.y, 0.0),
        DVec3::new(-corner.x / side.x, -corner.y / side.y, 1.0),
    )
}

/// Uniform and cascades, stable: every map a snapped square (cascades in a fixed grid of `k`
/// cells, one per cascade, whether or not it holds receivers this frame).
pub(crate) fn snapped_maps(ctx: &Context) -> (Vec<Draft>, Vec<AtlasRect>) {
    let cam = &ctx.fitted;
    let s = &ctx.settings;
    if s.method != Method::Cascades {
        let rect = AtlasRect {
            x: 0,
            y: 0,
            w: s.atlas_size,
            h: s.atlas_size,
        };
        let mut draft = single::build(ctx);
        draft.h = snapped_square(ctx, cam.near, cam.far, &rect);
        return (vec![draft], vec![rect]);
    }
    let z = cascades::split_depths(cam.near, cam.far, s.k, s.lambda);
    let cells = layout::grid(s.atlas_size, s.gutter, z.len() - 1);
    let (drafts, _) = cascades::build(ctx, false);
    drafts
        .into_iter()
        .filter_map(|mut d| {
            let Region::Cascade { index } = d.region else {
                return None;
            };
            let i = index as usize;
            let rect = *cells.get(i)?;
            d.h = snapped_square(ctx, z[i], z[i + 1], &rect);
            Some((d, rect))
        })
        .unzip()
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The largest distance from the point at view depth `z` on the axis to the slab's corners.
    fn reach(cam: &Camera, z0: f64, z1: f64, z: f64) -> f64 {
        let c = cam.position + cam.forward * z;
        cam.corners_at(z0)
            .into_iter()
            .chain(cam.corners_at(z1))
            .map(|p| (p - c).length())
            .fold(0.0, f64::max)
    }

    /// The smallest sphere around the slab's corners, found by a second method: the corners
    /// are symmetric about the view axis, so the smallest enclosing sphere (unique) is centred
    /// on it, and its radius is the minimum over the axis of `reach`, a convex function of
    /// the depth: golden-section search, independent of the closed form.
    fn smallest_sphere(cam: &Camera, z0: f64, z1: f64) -> (f64, f64) {
        let (mut a, mut b) = (z0 - (z1 - z0), z1 + (z1 - z0));
        let g = (5f64.sqrt() - 1.0) / 2.0;
        for _ in 0..200 {
            let (c, d) = (b - g * (b - a), a + g * (b - a));
            if reach(cam, z0, z1, c) < reach(cam, z0, z1, d) {
                b = d;
            } else {
                a = c;
            }
        }
        let z = 0.5 * (a + b);
        (z, reach(cam, z0, z1, z))
    }

    #[test]
    fn the_slab_sphere_is_the_smallest_around_the_slab() {
        let wide = Camera {
            fov_y: 2.5,
            ..Camera::look_at(DVec3::ZERO, DVec3::NEG_Z, DVec3::Y)
        };
        for cam in [Camera::look_at(DVec3::ZERO, DVec3::NEG_Z, DVec3::Y), wide] {
            // Deep slabs (centre clamped to the far plane), shallow ones (centre inside).
            for (z0, z1) in [(0.1, 100.0), (1.0, 2.0), (5.0, 5.5), (1.0, 1.0001)] {
                let (zc, r) = slab_sphere(&cam, z0, z1);
                let (z_min, r_min) = smallest_sphere(&cam, z0, z1);
                assert!(
                    reach(&cam, z0, z1, zc) <= r * (1.0 + 1e-12),
                    "({z0}, {z1}): a corner is outside"
                );
                assert!(
                    (r - r_min).abs() <= 1e-9 * r_min,
                    "({z0}, {z1}): radius {r} against the smallest {r_min}"
                );
                assert!(
                    (zc - z_min).abs() <= 1e-6 * z1,
                    "({z0}, {z1}): centre {zc} against {z_min}"
                );
            }
        }
    }
}
