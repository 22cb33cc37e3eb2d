//! Perspective aliasing error `m` measured from the matrices of a plan (Sec. 3.1).
//!
//! At a world point, the shadow texel beam is the set of light rays through one texel. Its
//! *width across atlas axis x* is the distance, perpendicular to the light, between two adjacent
//! lines of constant texel x: `1 / |grad texel_x|`, and likewise for y. (In the paper's canonical
//! setting these are exactly `dz/ds / r_s` and `w_t` of Eq. 8; for a sheared map they are the true
//! widths, not the lengths of the texel's slanted edges.) The pixel beam width is
//! `z 2 tan(theta_y) / r_p`. `m` takes the worse axis; it is independent of surface orientation.
//!
//! The gradient comes straight from `clip_from_world`: with `(X, Y, Z, W) = M p`,
//! `grad (X / W) = (grad X - (X / W) grad W) / W`, where the gradients are the first three entries
//! of M's rows. The GPU error view uses the same formula (see `wgsl/`).

use glam::{DVec2, DVec3};

use super::plan::{Context, Subdivision, select};
use super::ssm::EDGE_ON;
use super::types::Camera;

/// Widths of the texel beam at `p` across atlas x and y, in world units.
pub fn texel_widths(sub: &Subdivision, atlas_size: u32, p: DVec3) -> DVec2 {
    let m = sub.clip_from_world;
    let r = m.transpose(); // columns of r are the rows of m
    let (rx, ry, rw) = (r.x_axis, r.y_axis, r.w_axis);
    let w = rw.dot(p.extend(1.0));
    let ndc_x = rx.dot(p.extend(1.0)) / w;
    let ndc_y = ry.dot(p.extend(1.0)) / w;
    let half = 0.5 * f64::from(atlas_size);
    let gx = (rx.truncate() - ndc_x * rw.truncate()) * (half / w);
    let gy = (ry.truncate() - ndc_y * rw.truncate()) * (half / w);
    DVec2::new(1.0 / gx.length(), 1.0 / gy.length())
}

/// `(m_x, m_y)` at a world point for subdivision `sub`.
pub fn m_at(sub: &Subdivision, atlas_size: u32, camera: &Camera, p: DVec3) -> DVec2 {
    texel_widths(sub, atlas_size, p) / camera.pixel_width_at(p)
}

/// Points on the frustum faces that hold the narrowest pixel beam of every light ray (the faces
/// facing `d_view`, see [`super::ssm`]): the maximum of `m` over the frustum is attained there.
/// Depths are log-spaced so that the near plane, where errors peak, is sampled densely.
pub fn narrowest_beam_samples(
    camera: &Camera,
    d_view: DVec3,
    depth_steps: usize,
    lateral_steps: usize,
) -> Vec<DVec3> {
    let (near, far) = (camera.near, camera.far);
    let mut out = Vec::new();
    let lerp_steps = |n: usize| (0..n).map(move |i| i as f64 / (n.max(2) - 1) as f64);
    let nc = camera.corners_at(1.0);
    for j in 0..4 {
        let (a, b) = (nc[j], nc[(j + 1) % 4]);
        let e = camera.position;
        let mut normal = (a - e).cross(b - e).normalize();
        if normal.dot(camera.forward) > 0.0 {
            normal = -normal;
        }
        if normal.dot(d_view) >= -EDGE_ON {
            continue;
        }
        for fz in lerp_steps(depth_steps) {
            let z = near * (far / near).powf(fz);
            for fl in lerp_steps(lateral_steps) {
                out.push(e + (a - e + (b - a) * fl) * z);
            }
        }
    }
    if camera.forward.dot(d_view) > EDGE_ON {
        for fx in lerp_steps(lateral_steps) {
            for fy in lerp_steps(lateral_steps) {
                out.push(camera.point_at(2.0 * fx - 1.0, 2.0 * fy - 1.0, near));
            }
        }
    }
    out
}

/// Fills the predicted error of every subdivision that has no closed form, by sampling the
/// faces of narrowest pixel beams (clipped to the bounds) and each subdivision's receivers.
pub(crate) fn predict(ctx: &Context, subs: &mut [Subdivision]) {
    if subs.iter().all(|s| s.predicted.analytic) {
        return;
    }
    let cam = &ctx.fitted;
    let scale = ctx.bounds.map_or(cam.far, |b| b.diagonal().max(cam.far));
    let mut samples: Vec<DVec3> = narrowest_beam_samples(cam, ctx.d_view, 48, 17)
        .into_iter()
        .filter(|p| ctx.bounds.is_none_or(|b| b.contains(*p, 1e-9 * scale)))
        .collect();
    samples.extend(ctx.receivers.iter().copied());
    let atlas = ctx.settings.atlas_size;
    let mut max = vec![DVec2::ZERO; subs.len()];
    for p in samples {
        if let Some(i) = select(subs, p)
            && !subs[i].predicted.analytic
        {
            let m = m_at(&subs[i], atlas, cam, p);
            if m.is_finite() {
                max[i] = max[i].max(m);
            }
        }
    }
    for (s, m) in subs.iter_mut().zip(max) {
        if !s.predicted.analytic {
            s.predicted.m_x = m.x;
            s.predicted.m_y = m.y;
            s.predicted.m_max = m.x.max(m.y);
        }
    }
}
