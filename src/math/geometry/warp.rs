//! The light basis and 2D perspective warps of the light plane.
//!
//! Every method here maps world to shadow map in the same three steps:
//!
//! 1. `light_from_world`: a rotation to light space `(u, v, w)`, where `w = dot(p, d)` grows along
//!    the direction `d` the light travels and `(u, v)` is the *light plane*. A directional light
//!    only ever compares points on the same line `(u, v) = const`.
//! 2. A 2D projective map `H` of the light plane onto the unit square: `(a, s) = (X / W, Y / W)`
//!    with `(X, Y, W) = H (u, v, 1)`. Uniform maps are affine; LiSPSM, TSM and the SSM warps are
//!    perspective. (LiSPSM's 3D perspective has its axis perpendicular to the light, so it keeps
//!    light rays parallel: what it does to the light plane is exactly such an `H`.)
//! 3. The atlas rectangle and a depth row `Z = kappa (w - w_min)`, giving a 4x4 `clip_from_world`.
//!    Since `W` does not depend on `w`, depth compares along a light ray exactly as `w` does.
//!
//! All perspective warps are written in one normalised form along an axis with coordinate
//! `v' in [0, 1]` over the region: `W = 1 + b v'`, `s = (1 + b) v' / W`. `b = 0` is uniform, and
//! `b = (far - near) / (distance of the centre of projection to the near side)` otherwise; so the
//! uniform limit `n -> infinity` is `b -> 0`, with no singularity.

use glam::{DMat3, DVec2, DVec3};

use super::view::Camera;

/// Largest warp strength used; keeps `W` finite when a method asks for a near-singular warp.
pub(crate) const B_MAX: f64 = 1e7;

/// An orthonormal light basis: `u, v` span the light plane, `d` is the light direction.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LightBasis {
    /// First light-plane axis.
    pub u: DVec3,
    /// Second light-plane axis: the view direction projected on the light plane where it exists.
    pub v: DVec3,
    /// Unit direction the light travels; light-space depth grows along it.
    pub d: DVec3,
}

impl LightBasis {
    /// The basis whose `v` axis is the camera's view direction projected on the light plane, or
    /// the camera's up direction projected when the light is (nearly) parallel to the view.
    pub fn new(d: DVec3, camera: &Camera) -> Self {
        let d = d.normalize();
        let project = |x: DVec3| (x - d * x.dot(d)).try_normalize();
        let v = project(camera.forward)
            .filter(|_| camera.forward.cross(d).length() > 1e-9)
            .or_else(|| project(camera.up))
            .or_else(|| project(camera.right()))
            .unwrap_or_else(|| d.any_orthonormal_vector());
        let u = v.cross(d);
        Self { u, v, d }
    }

    /// A basis that depends on the light alone, not on the camera: `v` is the world's `-z`
    /// projected on the light plane (its `x` where the light runs nearly along `z`). The
    /// stable maps of [`crate::math::choice::stable`] use it, so that a turning camera does not turn the
    /// texel grid.
    pub fn world_fixed(d: DVec3) -> Self {
        let d = d.normalize();
        let project = |x: DVec3| (x - d * x.dot(d)).try_normalize();
        let v = project(DVec3::NEG_Z)
            .filter(|_| d.cross(DVec3::Z).length() > 0.25)
            .or_else(|| project(DVec3::X))
            .unwrap_or_else(|| d.any_orthonormal_vector());
        let u = v.cross(d);
        Self { u, v, d }
    }

    /// Light-plane coordinates of a world point.
    pub fn project(&self, p: DVec3) -> DVec2 {
        DVec2::new(p.dot(self.u), p.dot(self.v))
    }

    /// Light-space depth of a world point.
    pub fn depth(&self, p: DVec3) -> f64 {
        p.dot(self.d)
    }

    /// The world-space direction of a light-plane vector.
    pub fn unproject_dir(&self, q: DVec2) -> DVec3 {
        self.u * q.x + self.v * q.y
    }

    /// The rotation from world to light space `(u, v, w)`.
    pub fn light_from_world(&self) -> glam::DMat4 {
        glam::DMat4::from_cols(
            self.u.extend(0.0),
            self.v.extend(0.0),
            self.d.extend(0.0),
            glam::DVec4::W,
        )
        .transpose()
    }
}

/// Applies a 2D projective map to a point: `(X / W, Y / W)` and `W`.
pub fn apply(h: &DMat3, p: DVec2) -> (DVec2, f64) {
    let q = *h * p.extend(1.0);
    (DVec2::new(q.x / q.z, q.y / q.z), q.z)
}

/// The affine map of the light plane to `(lateral, v')` for an axis through `origin` along unit
/// `axis`, with `v' = 0` at `along = v0` and `v' = 1` at `along = v0 + depth`.
pub fn axis_frame(origin: DVec2, axis: DVec2, v0: f64, depth: f64) -> DMat3 {
    let lat = DVec2::new(-axis.y, axis.x);
    // Rows: lateral, v', 1.
    DMat3::from_cols(
        DVec3::new(lat.x, axis.x / depth, 0.0),
        DVec3::new(lat.y, axis.y / depth, 0.0),
        DVec3::new(-lat.dot(origin), (-axis.dot(origin) - v0) / depth, 1.0),
    )
}

/// The normalised perspective `(x, v', 1) -> (x, (1 + b) v', 1 + b v')` followed by the lateral fit
/// `a = (x / W - t_lo) / (t_hi - t_lo)`, composed after `frame` (light plane -> `(x, v')`).
/// Returns `H` mapping the light plane to the unit square.
pub fn perspective_warp(frame: DMat3, b: f64, t_lo: f64, t_hi: f64) -> DMat3 {
    let persp = DMat3::from_cols(
        DVec3::new(1.0, 0.0, 0.0),
        DVec3::new(0.0, 1.0 + b, b),
        DVec3::new(0.0, 0.0, 1.0),
    );
    let span = (t_hi - t_lo).max(f64::MIN_POSITIVE);
    let fit = DMat3::from_cols(
        DVec3::new(1.0 / span, 0.0, 0.0),
        DVec3::new(0.0, 1.0, 0.0),
        DVec3::new(-t_lo / span, 0.0, 1.0),
    );
    fit * persp * frame
}

/// Fits an axis warp with strength `b` to a set of light-plane points (the region to cover):
/// `v'` spans the points along `axis`, and the lateral range is the bounding range of `x / W`.
/// This is how uniform, LiSPSM, TSM and cascade maps are fitted.
pub fn fit_axis_warp(points: &[DVec2], origin: DVec2, axis: DVec2, b: f64) -> DMat3 {
    let along: Vec<f64> = points.iter().map(|p| (*p - origin).dot(axis)).collect();
    let v0 = along.iter().copied().fold(f64::INFINITY, f64::min);
    let v1 = along.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    let scale = points
        .iter()
        .map(|p| (*p - origin).length())
        .fold(0.0, f64::max)
        .max(1e-12);
    let depth = (v1 - v0).max(1e-12 * scale);
    let frame = axis_frame(origin, axis, v0, depth);
    let (mut t_lo, mut t_hi) = (f64::INFINITY, f64::NEG_INFINITY);
    for p in points {
        let q = frame * p.extend(1.0);
        let t = q.x / (1.0 + b * q.y.clamp(0.0, 1.0));
        t_lo = t_lo.min(t);
        t_hi = t_hi.max(t);
    }
    let pad = 1e-9 * (t_hi - t_lo).abs().max(1e-12 * scale);
    perspective_warp(frame, b, t_lo - pad, t_hi + pad)
}
