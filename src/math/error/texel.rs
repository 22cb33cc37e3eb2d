//! Perspective aliasing error `m` measured from the matrices of a plan (Sec. 3.1), by two
//! measures of the shadow texel's size.
//!
//! At a world point, the shadow texel beam is the set of light rays through one texel; its cross
//! section, perpendicular to the light, is a parallelogram. Let `J` be the 2x2 derivative of the
//! texel coordinates `(x, y)` with respect to the light plane at the point (its rows are the
//! gradients `grad x`, `grad y`, which lie in the light plane since the map does not depend on
//! light depth). The parallelogram is spanned by the columns of `J^-1`.
//!
//! - **The texel's largest extent** (our measure, the headline figures): the longest one-texel
//!   step in any direction, `sigma_max(J^-1) = 1 / sigma_min(J)`, computed without cancellation as
//!   `sqrt(lambda_max(J J^T)) / |grad x cross grad y|`.
//! - **The paper's per-axis measure** (`*_paper` figures): the widths of the parallelogram across
//!   the atlas axes, i.e. the distances between adjacent lines of constant texel x (and y),
//!   `1 / |grad x|` and `1 / |grad y|`, the worse of the two. In the paper's canonical setting
//!   these are exactly `dz/ds / r_s` and `w_t` of Eq. 8. They are the parallelogram's heights,
//!   its *smallest* measure: a sheared texel (SSM's canonical transform shears every face that
//!   is not symmetric about the light) is longer along its slanted edges than either height.
//!
//! The two agree where texels are not sheared (`grad x` perpendicular to `grad y`); otherwise
//! the largest extent is larger, by at most `1 / sin(phi)` with `phi` the angle between the
//! iso-texel lines. Either is divided by the pixel beam width `z 2 tan(theta_y) / r_p` to give
//! `m`; both are independent of surface orientation.
//!
//! The gradient comes straight from `clip_from_world`: with `(X, Y, Z, W) = M p`,
//! `grad (X / W) = (grad X - (X / W) grad W) / W`, where the gradients are the first three entries
//!
//! # The storage factor
//! `S = m_max^2 R^2 / P` for an atlas of `R x R` texels and `P` pixels that look the map up (the
//! measure of Lloyd et al., "Warping and Partitioning for Low Error Shadow Maps", EGSR 2006):
//! the texels per pixel the same plan would need to keep `m <= 1` everywhere. A texel's size
//! scales with `1 / R` (every warp maps the light plane to the unit square and the atlas scales
//! it), so at `R' = m_max R` the maximum is 1 and the atlas holds `m_max^2 R^2` texels. To first
//! order it is independent of `R` and of the image size (`m ~ r_p / R`, so `m^2 R^2 / P` keeps
//! its value when either changes). The physical limit is about 1: one texel where each pixel
//! needs it, reached by a map resampled at the pixels themselves (an irregular z-buffer).
//! [`storage_factor`] gives it for any `m` (the bench reports it from `max m`, from `p99 m`, and
//! from the paper's per-axis `max m`).

use glam::{DVec2, DVec3};

use crate::math::geometry::view::Camera;
use crate::math::plan::output::Subdivision;

/// The storage factor `m^2 R^2 / P` (see the module docs): `m` a maximum of the error, `atlas`
/// the side `R`, `pixels` the pixels that looked the map up. Infinite when no pixel did.
pub fn storage_factor(m: f64, atlas: u32, pixels: u64) -> f64 {
    if pixels == 0 {
        return f64::INFINITY;
    }
    m * m * f64::from(atlas).powi(2) / pixels as f64
}

/// Gradients (world units, in the light plane) of the atlas texel coordinates x and y at `p`.
pub fn texel_gradients(sub: &Subdivision, atlas_size: u32, p: DVec3) -> (DVec3, DVec3) {
    let m = sub.clip_from_world;
    let r = m.transpose(); // columns of r are the rows of m
    let (rx, ry, rw) = (r.x_axis, r.y_axis, r.w_axis);
    let w = rw.dot(p.extend(1.0));
    let ndc_x = rx.dot(p.extend(1.0)) / w;
    let ndc_y = ry.dot(p.extend(1.0)) / w;
    let half = 0.5 * f64::from(atlas_size);
    let gx = (rx.truncate() - ndc_x * rw.truncate()) * (half / w);
    let gy = (ry.truncate() - ndc_y * rw.truncate()) * (half / w);
    (gx, gy)
}

/// Widths of the texel beam at `p` across atlas x and y, in world units (the paper's measure).
pub fn texel_widths(sub: &Subdivision, atlas_size: u32, p: DVec3) -> DVec2 {
    let (gx, gy) = texel_gradients(sub, atlas_size, p);
    DVec2::new(1.0 / gx.length(), 1.0 / gy.length())
}

/// The largest extent of the texel at `p` (world units): `1 / sigma_min(J)` for `J` with rows
/// `gx`, `gy`. Infinite where the map is singular.
pub fn extent_from_gradients(gx: DVec3, gy: DVec3) -> f64 {
    let (a, b, c) = (gx.length_squared(), gy.length_squared(), gx.dot(gy));
    let big = 0.5 * (a + b + ((a - b) * (a - b) + 4.0 * c * c).sqrt());
    let det = gx.cross(gy).length();
    if det > 0.0 {
        big.sqrt() / det
    } else {
        f64::INFINITY
    }
}

/// The largest extent of the texel beam at `p`, in world units (our measure).
pub fn texel_extent(sub: &Subdivision, atlas_size: u32, p: DVec3) -> f64 {
    let (gx, gy) = texel_gradients(sub, atlas_size, p);
    extent_from_gradients(gx, gy)
}

/// `(m_x, m_y)` at a world point for subdivision `sub`: the paper's per-axis measure.
pub fn m_at(sub: &Subdivision, atlas_size: u32, camera: &Camera, p: DVec3) -> DVec2 {
    texel_widths(sub, atlas_size, p) / camera.pixel_width_at(p)
}

/// `m` at a world point by the texel's largest extent (the headline measure).
pub fn m_full_at(sub: &Subdivision, atlas_size: u32, camera: &Camera, p: DVec3) -> f64 {
    texel_extent(sub, atlas_size, p) / camera.pixel_width_at(p)
}
