//! What the observer camera shows over the scene (the teaching window's 3D view): the frozen
//! camera's view frustum, each subdivision's volume, each warp's frustum and centre of
//! projection, and the light direction, as world-space lines and translucent triangles. Pure
//! geometry of a [`ShadowPlan`]; the renderer colours and draws it.
//!
//! - **A subdivision's volume** is the view frustum (near and far of the plan) cut by the
//!   subdivision's selection half-spaces ([`Subdivision::planes`]): the points the main pass
//!   shades with that subdivision (regions are disjoint, see [`crate::math::plan::output::select`]). A convex
//!   polyhedron cut by planes stays convex; each cut keeps the part of every face on the inner
//!   side (Sutherland-Hodgman) and closes the hole with the cut's polygon.
//! - **A warp's frustum** is the box its subdivision's rectangle and the depth range `[0, 1]`
//!   span in atlas clip space, taken back to the world. With clip `c = M p` and the depth
//!   `c.z` itself (not `c.z / c.w`, see [`Subdivision::clip_from_world`]), the world point at
//!   clip `(x, y)` and depth `z` solves three linear equations: `(r0 - x r3) . p = 0`,
//!   `(r1 - y r3) . p = 0`, `r2 . p = z`, with `r_i` the rows of `M` over `(p, 1)`.
//! - **The centre of projection.** A warp is a perspective of the light plane (the depth
//!   stays linear), so its centre is a line along the light: where the lateral clip coordinate
//!   and `w` both vanish (every line through it maps to one lateral texel column, as lines
//!   through an eye map to one image point). It is drawn where that line meets the depth-0
//!   plane, the warp frustum's near face, with lines to the near face's corners. The lateral
//!   axis is atlas x, or y where the rectangle is turned; the other axis gives two parallel
//!   planes, so the better-conditioned system is the one. An orthographic warp (uniform, or a
//!   face whose warp is off) has its centre at infinity and none is drawn.

use glam::{DMat3, DVec3};

use crate::math::geometry::view::Camera;
use crate::math::plan::output::{ShadowPlan, Subdivision, UNUSED_PLANE};

/// What an overlay element belongs to, which picks its colour.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Part {
    /// The frozen camera's view frustum.
    ViewFrustum,
    /// The light direction arrow.
    Light,
    /// Subdivision `i`'s volume.
    Volume(usize),
    /// Subdivision `i`'s warp frustum and centre of projection.
    Warp(usize),
}

/// The overlay: world-space segments and triangles, each with its part.
#[derive(Clone, Debug, Default)]
pub struct Overlay {
    /// Line segments.
    pub lines: Vec<([DVec3; 2], Part)>,
    /// Triangles (the volumes' faces, drawn translucent).
    pub triangles: Vec<([DVec3; 3], Part)>,
}

/// A convex polyhedron as its faces, each a convex polygon (any winding).
pub type Polyhedron = Vec<Vec<DVec3>>;

impl Overlay {
    /// The overlay of `plan`, built for `camera` (the frozen one): every subdivision, or
    /// `only` that one.
    pub fn new(plan: &ShadowPlan, camera: &Camera, only: Option<usize>) -> Overlay {
        let mut o = Overlay::default();
        let frustum = frustum(camera, plan.near, plan.far);
        for (i, s) in plan.subdivisions.iter().enumerate() {
            if only.is_some_and(|j| j != i) {
                continue;
            }
            let volume = volume(&frustum, s);
            for face in &volume {
                for k in 1..face.len().saturating_sub(1) {
                    o.triangles
                        .push(([face[0], face[k], face[k + 1]], Part::Volume(i)));
                }
            }
            o.edges(&volume, Part::Volume(i));
            o.warp(s, i, plan.atlas_size);
        }
        o.light(plan, &frustum);
        // Last, so that the frustum's edges are drawn over the volumes' edges on its faces.
        o.edges(&frustum, Part::ViewFrustum);
        o
    }

    /// Each edge of `poly` once (shared edges of two faces are drawn twice; harmless).
    fn edges(&mut self, poly: &Polyhedron, part: Part) {
        for face in poly {
            for (k, &a) in face.iter().enumerate() {
                let b = face[(k + 1) % face.len()];
                self.lines.push(([a, b], part));
            }
        }
    }

    /// The warp frustum's 12 edges and, where it is finite, lines from the centre of
    /// projection to the frustum's near corners.
    fn warp(&mut self, s: &Subdivision, i: usize, atlas_size: u32) {
        let Some(corners) = warp_corners(s, atlas_size) else {
            return;
        };
        for k in 0..4 {
            let next = (k + 1) % 4;
            self.lines
                .push(([corners[k], corners[next]], Part::Warp(i)));
            self.lines
                .push(([corners[4 + k], corners[4 + next]], Part::Warp(i)));
            self.lines
                .push(([corners[k], corners[4 + k]], Part::Warp(i)));
        }
        if let Some(c) = centre_of_projection(s) {
            for near in &corners[..4] {
                self.lines.push(([c, *near], Part::Warp(i)));
            }
        }
    }

    /// An arrow along the light direction ending at the frustum's centre.
    fn light(&mut self, plan: &ShadowPlan, frustum: &Polyhedron) {
        let points: Vec<DVec3> = frustum.iter().flatten().copied().collect();
        let centre = points.iter().sum::<DVec3>() / points.len().max(1) as f64;
        let radius = points
            .iter()
            .map(|p| p.distance(centre))
            .fold(0.0, f64::max);
        let d = plan.light_dir.normalize_or(DVec3::NEG_Y);
        let tail = centre - d * radius;
        self.lines.push(([tail, centre], Part::Light));
        let side = d.any_orthonormal_vector() * (0.08 * radius);
        let back = centre - d * (0.2 * radius);
        for s in [side, -side, d.cross(side), -d.cross(side)] {
            self.lines.push(([centre, back + s], Part::Light));
        }
    }
}

/// The view frustum between `near` and `far` as six quadrilateral faces.
pub fn frustum(camera: &Camera, near: f64, far: f64) -> Polyhedron {
    let n = camera.corners_at(near);
    let f = camera.corners_at(far);
    let mut faces = vec![n.to_vec(), f.iter().rev().copied().collect()];
    for k in 0..4 {
        let next = (k + 1) % 4;
        faces.push(vec![n[k], f[k], f[next], n[next]]);
    }
    faces
}

/// `poly` cut by each of `s`'s selection half-spaces.
pub fn volume(poly: &Polyhedron, s: &Subdivision) -> Polyhedron {
    s.planes
        .iter()
        .filter(|p| **p != UNUSED_PLANE)
        .fold(poly.clone(), |v, p| clip(&v, p.truncate(), p.w))
}

/// The part of the convex `poly` where `dot(n, p) + d >= 0`.
pub fn clip(poly: &Polyhedron, n: DVec3, d: f64) -> Polyhedron {
    let side = |p: DVec3| n.dot(p) + d;
    let mut faces: Polyhedron = Vec::new();
    let mut cut: Vec<DVec3> = Vec::new();
    for face in poly {
        let mut kept = Vec::new();
        for (k, &a) in face.iter().enumerate() {
            let b = face[(k + 1) % face.len()];
            let (sa, sb) = (side(a), side(b));
            if sa >= 0.0 {
                kept.push(a);
            }
            if (sa >= 0.0) != (sb >= 0.0) {
                let x = a + (b - a) * (sa / (sa - sb));
                kept.push(x);
                cut.push(x);
            }
        }
        if kept.len() >= 3 {
            faces.push(kept);
        }
    }
    if let Some(cap) = convex_polygon(cut, n) {
        faces.push(cap);
    }
    faces
}

/// The distinct `points` (lying in one plane of normal `n`) in order around their centre, or
/// `None` when fewer than three remain.
fn convex_polygon(mut points: Vec<DVec3>, n: DVec3) -> Option<Vec<DVec3>> {
    let scale = points
        .iter()
        .map(|p| p.abs().max_element())
        .fold(1.0, f64::max);
    let mut distinct: Vec<DVec3> = Vec::new();
    for p in points.drain(..) {
        if distinct.iter().all(|q| q.distance(p) > 1e-9 * scale) {
            distinct.push(p);
        }
    }
    if distinct.len() < 3 {
        return None;
    }
    let c = distinct.iter().sum::<DVec3>() / distinct.len() as f64;
    let u = n.any_orthonormal_vector();
    let v = n.normalize_or_zero().cross(u);
    distinct.sort_by(|a, b| {
        let angle = |p: &DVec3| (*p - c).dot(v).atan2((*p - c).dot(u));
        angle(a).total_cmp(&angle(b))
    });
    Some(distinct)
}

/// The world corners of `s`'s warp frustum: its rectangle's corners at depth 0, then at depth
/// 1, in the same order (the atlas `atlas_size` texels a side); `None` where the matrix is
/// singular there.
pub fn warp_corners(s: &Subdivision, atlas_size: u32) -> Option<[DVec3; 8]> {
    let m = s.clip_from_world;
    let row = |i: usize| m.row(i);
    let size = f64::from(atlas_size.max(1));
    let to_ndc = |tx: f64, ty: f64| (2.0 * tx / size - 1.0, 1.0 - 2.0 * ty / size);
    let r = s.rect;
    let (x0, y0, x1, y1) = (
        f64::from(r.x),
        f64::from(r.y),
        f64::from(r.x + r.w),
        f64::from(r.y + r.h),
    );
    let rect = [(x0, y0), (x1, y0), (x1, y1), (x0, y1)];
    let mut out = [DVec3::ZERO; 8];
    for (k, (depth, &(tx, ty))) in [0.0, 1.0]
        .iter()
        .flat_map(|z| rect.iter().map(move |c| (*z, c)))
        .enumerate()
    {
        let (x, y) = to_ndc(tx, ty);
        let a = row(0) - x * row(3);
        let b = row(1) - y * row(3);
        let c = row(2);
        let lhs = DMat3::from_cols(a.truncate(), b.truncate(), c.truncate()).transpose();
        let rhs = DVec3::new(-a.w, -b.w, depth - c.w);
        if lhs.determinant().abs() < 1e-300 {
            return None;
        }
        out[k] = lhs.inverse() * rhs;
    }
    out.iter().all(|p| p.is_finite()).then_some(out)
}

/// The centre of projection of `s`'s warp on the light-depth-0 plane, where it is finite (not
/// orthographic).
pub fn centre_of_projection(s: &Subdivision) -> Option<DVec3> {
    let m = s.clip_from_world;
    // The warp's lateral atlas axis is x, or y where the rectangle is turned; the other one
    // runs along the warp's axis and gives parallel planes (a singular system).
    [0, 1]
        .into_iter()
        .filter_map(|a| {
            let rows = [m.row(a), m.row(3), m.row(2)];
            let lhs = DMat3::from_cols(rows[0].truncate(), rows[1].truncate(), rows[2].truncate())
                .transpose();
            let norms: f64 = rows.iter().map(|r| r.truncate().length()).product();
            let conditioning = lhs.determinant().abs() / norms.max(1e-300);
            let p = lhs.inverse() * DVec3::new(-rows[0].w, -rows[1].w, -rows[2].w);
            (conditioning > 1e-9 && p.is_finite()).then_some((conditioning, p))
        })
        .max_by(|x, y| x.0.total_cmp(&y.0))
        .map(|(_, p)| p)
}

/// Volume of a closed polyhedron (divergence theorem over its faces' fans).
pub fn polyhedron_volume(poly: &Polyhedron) -> f64 {
    let c = poly.iter().flatten().sum::<DVec3>() / poly.iter().flatten().count().max(1) as f64;
    poly.iter()
        .map(|f| {
            (1..f.len().saturating_sub(1))
                .map(|k| ((f[0] - c).dot((f[k] - c).cross(f[k + 1] - c)) / 6.0).abs())
                .sum::<f64>()
        })
        .sum()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::math::{Light, Method, MethodSettings, build_plan};

    fn cube() -> Polyhedron {
        let c = |x: f64, y: f64, z: f64| DVec3::new(x, y, z);
        vec![
            vec![c(0., 0., 0.), c(1., 0., 0.), c(1., 1., 0.), c(0., 1., 0.)],
            vec![c(0., 0., 1.), c(1., 0., 1.), c(1., 1., 1.), c(0., 1., 1.)],
            vec![c(0., 0., 0.), c(1., 0., 0.), c(1., 0., 1.), c(0., 0., 1.)],
            vec![c(0., 1., 0.), c(1., 1., 0.), c(1., 1., 1.), c(0., 1., 1.)],
            vec![c(0., 0., 0.), c(0., 1., 0.), c(0., 1., 1.), c(0., 0., 1.)],
            vec![c(1., 0., 0.), c(1., 1., 0.), c(1., 1., 1.), c(1., 0., 1.)],
        ]
    }

    #[test]
    fn clipping_a_cube_keeps_the_inner_side_closed() {
        assert!((polyhedron_volume(&cube()) - 1.0).abs() < 1e-12);
        let cut = clip(&cube(), DVec3::X, -0.25);
        assert_eq!(cut.len(), 6, "five cut faces and the cap");
        assert!((polyhedron_volume(&cut) - 0.75).abs() < 1e-12);
        // A diagonal cut: the corner tetrahedron x + y + z <= 1 has volume 1/6.
        let n = DVec3::ONE.normalize();
        let corner = clip(&cube(), -n, 1.0 / 3f64.sqrt());
        assert!((polyhedron_volume(&corner) - 1.0 / 6.0).abs() < 1e-12);
        assert!(clip(&cube(), DVec3::X, -2.0).is_empty(), "all outside");
    }

    fn ssm_plan(angle_deg: f64) -> (ShadowPlan, Camera) {
        let mut cam = Camera::look_at(DVec3::new(0.0, 5.0, 10.0), DVec3::ZERO, DVec3::Y);
        cam.near = 0.5;
        cam.far = 60.0;
        cam.aspect = 4.0 / 3.0;
        cam.height_px = 480.0;
        let light = Light::from_view_angle(&cam, angle_deg.to_radians(), 0.7);
        let settings = MethodSettings {
            method: Method::Ssm,
            k: 2,
            adaptive: false,
            ..Default::default()
        };
        (
            build_plan(&cam, &light, None, &settings).expect("plan"),
            cam,
        )
    }

    #[test]
    fn the_volumes_partition_the_frustum_and_select_their_subdivision() {
        for angle in [30.0, 60.0, 120.0] {
            let (plan, cam) = ssm_plan(angle);
            assert!(plan.subdivisions.len() >= 2, "{angle}");
            let whole = frustum(&cam, plan.near, plan.far);
            let total = polyhedron_volume(&whole);
            let mut sum = 0.0;
            for (i, s) in plan.subdivisions.iter().enumerate() {
                let v = volume(&whole, s);
                sum += polyhedron_volume(&v);
                // The centroid of each volume selects its subdivision.
                let pts: Vec<DVec3> = v.iter().flatten().copied().collect();
                let c = pts.iter().sum::<DVec3>() / pts.len() as f64;
                assert_eq!(plan.select(c), Some(i), "angle {angle}, subdivision {i}");
            }
            if plan.choice.empty == 0 {
                assert!((sum - total).abs() < 1e-6 * total, "{sum} of {total}");
            } else {
                assert!(sum < total * (1.0 + 1e-6));
            }
        }
    }

    #[test]
    fn warp_frusta_map_back_to_their_rectangles_through_their_centre() {
        let (plan, _) = ssm_plan(45.0);
        let size = f64::from(plan.atlas_size);
        let mut finite_centres = 0;
        for s in &plan.subdivisions {
            let corners = warp_corners(s, plan.atlas_size).expect("regular");
            let r = s.rect;
            for (k, p) in corners.iter().enumerate() {
                let c = s.clip_from_world * p.extend(1.0);
                let tx = (c.x / c.w + 1.0) * 0.5 * size;
                let ty = (1.0 - c.y / c.w) * 0.5 * size;
                let x = if matches!(k % 4, 1 | 2) {
                    r.x + r.w
                } else {
                    r.x
                };
                let y = if k % 4 >= 2 { r.y + r.h } else { r.y };
                assert!((tx - f64::from(x)).abs() < 1e-6 * size, "{tx} {x}");
                assert!((ty - f64::from(y)).abs() < 1e-6 * size, "{ty} {y}");
                let depth = if k < 4 { 0.0 } else { 1.0 };
                assert!((c.z - depth).abs() < 1e-6, "{}", c.z);
            }
            if let Some(centre) = centre_of_projection(s) {
                finite_centres += 1;
                // Every point on a line through the centre has the same lateral texel
                // coordinate (x, or y where turned), at any depth.
                let lateral = |p: DVec3| {
                    let c = s.clip_from_world * p.extend(1.0);
                    if s.transposed { c.y / c.w } else { c.x / c.w }
                };
                for corner in corners {
                    let mid = centre + 0.5 * (corner - centre);
                    let (a, b) = (lateral(corner), lateral(mid));
                    assert!((a - b).abs() < 1e-6, "{a} {b}");
                }
            }
        }
        assert!(finite_centres > 0, "SSM's warps are perspective");
    }
}
