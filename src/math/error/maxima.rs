//! The largest error of a subdivision over its receivers, without sampling: on the edges of its
//! receiver polytope, by branch and bound with a closed-form bound on each piece of an edge.
//!
//! # Why the edges
//! A subdivision's receivers are a convex polytope `V` (the view frustum between near and far,
//! the scene bounds, its selection half-spaces, the prism over its light-plane region;
//! [`super::polytope`]). Its map is `clip_from_world`: a homography `H` of the light plane
//! (`X, Y, W` affine in the point, `W > 0` over the region) and an affine depth row. With the
//! texel gradients `grad x = (W grad X - X grad W) / W^2` (the same for `y`), the 2x2 Jacobian
//! of the texel coordinates is `J = B / W^2` where `B = W dX - X dW` (rows for `x` and `y`) is
//! *affine* in the point: its quadratic terms cancel. `det J = det(H) c / W^3` for a constant
//! `c`, so the texel's largest extent (our measure, [`super::texel`]) is
//!
//! ```text
//! E = 1 / sigma_min(J) = sigma_max(J) / det J = W sigma_max(B) / (det(H) c) = W b
//! ```
//!
//! with `b = E / W` a norm of an affine function, hence **convex** along any segment. The pixel
//! beam's width `P` is affine (view depth times a constant), so `m = E / P = (W / P) b`. On a
//! level set of `W / P` (a plane, both being affine), `m` is a constant times the convex `b`,
//! whose maximum over the convex section `plane n V` is at one of its vertices, which lie on
//! edges of `V`. So **the maximum of `m` over `V` is on an edge of `V`.**
//!
//! On an edge `p(s)`, `s in [0, 1]`, `W` and `P` are affine and `b(s) <= (1 - s) b0 + s b1`
//! (convexity), so `m(s) <= U(s) = W(s) ((1 - s) b0 + s b1) / P(s)`, equal at the ends; `U` is
//! a quadratic over an affine function whose maximum on `[0, 1]` solves a quadratic
//! (`alpha dP s^2 + 2 alpha P0 s + beta P0 - gamma dP = 0` for `W b = alpha s^2 + beta s +
//! gamma`). [`edge_max`] keeps the best value found; a piece whose bound exceeds it by more
//! than [`TOLERANCE`] is split where its bound peaks and both halves are tried again (to
//! [`MAX_DEPTH`]); the bounds of the pieces left are kept too, and the result is the largest
//! of all: **never below the maximum, and at most [`TOLERANCE`] above it** (an orthographic
//! map's `b` is constant, the bound is the function, and its maximum is at the vertex nearest
//! the eye).
//!
//! # The paper's per-axis measure
//! Its widths `1 / |grad x| = W^2 / |rho_x|` with `rho_x = W^2 grad x` affine too. Its
//! maximum is not on the edges in general (on a level set of `W / P` it is `W / |rho_x|`, an
//! affine function over a convex one), but the per-axis figure only enters the headline
//! maximum through `m >= m_x, m_y` (a parallelogram's heights are at most its largest
//! extent), so its value at the edges' maxima is what is reported: on each edge `W^2 /
//! (|rho| P)` peaks at an end or at a root of a cubic ([`axis_max`]), found exactly. SSM's
//! per-axis maxima are its closed forms (Eq. 7-9, [`crate::math::methods::ssm`]) and are not searched.

use glam::{DVec2, DVec3};

use crate::math::geometry::view::Camera;
use crate::math::plan::output::Subdivision;

/// Relative tolerance of the branch and bound.
pub(crate) const TOLERANCE: f64 = 1e-3;
/// Splits of one edge, at most, before its piece's bound is taken as the value.
pub(crate) const MAX_DEPTH: u32 = 24;

/// What the error needs of one point of an edge.
#[derive(Clone, Copy, Debug)]
struct Point {
    p: DVec3,
    /// The homogeneous `W` of the subdivision's map.
    w: f64,
    /// Pixel beam width.
    pixel: f64,
    /// `E / W` (convex along the edge).
    b: f64,
    /// `W^2 grad x`, `W^2 grad y` (affine along the edge).
    rho: [DVec3; 2],
}

impl Point {
    fn m(&self) -> f64 {
        self.w * self.b / self.pixel
    }

    fn m_axes(&self) -> DVec2 {
        let w2 = self.w * self.w;
        DVec2::new(w2 / self.rho[0].length(), w2 / self.rho[1].length()) / self.pixel
    }
}

/// The errors of one subdivision at points: its map's rows and the camera.
pub(crate) struct Evaluator<'a> {
    rows: [glam::DVec4; 3],
    half: f64,
    camera: &'a Camera,
    /// The camera's `tan` of half its vertical field of view, taken once (libm's `tan` was 2%
    /// of a plan's time when each point took it).
    tan_half_fov_y: f64,
    /// `W` constant: an affine map, whose texel is the same everywhere.
    orthographic: bool,
}

impl<'a> Evaluator<'a> {
    pub fn new(sub: &Subdivision, atlas: u32, camera: &'a Camera) -> Self {
        let r = sub.clip_from_world.transpose();
        Self {
            rows: [r.x_axis, r.y_axis, r.w_axis],
            half: 0.5 * f64::from(atlas),
            camera,
            tan_half_fov_y: camera.tan_half_fov_y(),
            orthographic: r.w_axis.truncate() == DVec3::ZERO,
        }
    }

    /// `None` where the map is singular or `W` is not positive (outside the warp's domain).
    fn at(&self, p: DVec3) -> Option<Point> {
        let h = p.extend(1.0);
        let [rx, ry, rw] = self.rows;
        let (x, y, w) = (rx.dot(h), ry.dot(h), rw.dot(h));
        // `Camera::pixel_width_at`, the same operations in the same order.
        let pixel = self.camera.view_depth(p) * 2.0 * self.tan_half_fov_y / self.camera.height_px;
        if !(w > 0.0 && pixel > 0.0) {
            return None;
        }
        // W^2 grad(X / W) = W grad X - X grad W, times the atlas' half size (texels).
        let rho_x = (rx.truncate() * w - rw.truncate() * x) * self.half;
        let rho_y = (ry.truncate() * w - rw.truncate() * y) * self.half;
        let w2 = w * w;
        let e = super::texel::extent_from_gradients(rho_x / w2, rho_y / w2);
        e.is_finite().then_some(Point {
            p,
            w,
            pixel,
            b: e / w,
            rho: [rho_x, rho_y],
        })
    }
}

/// The largest `m` (largest extent) and per-axis `m` over a set of edges, and whether every
/// point evaluated was inside the warp's domain.
#[derive(Clone, Copy, Debug, Default)]
pub(crate) struct Maxima {
    pub full: f64,
    pub axes: DVec2,
    pub sound: bool,
}

/// The maxima over the edges `edges` (see the module docs); `axes`: also the per-axis measure.
pub(crate) fn over_edges(ev: &Evaluator, edges: &[(DVec3, DVec3)], axes: bool) -> Maxima {
    let mut out = Maxima {
        sound: true,
        ..Default::default()
    };
    if ev.orthographic {
        // The texel is the same everywhere: the maximum is at the point nearest the eye.
        let nearest = edges.iter().flat_map(|(a, b)| [*a, *b]).min_by(|a, b| {
            ev.camera
                .view_depth(*a)
                .total_cmp(&ev.camera.view_depth(*b))
        });
        if let Some(p) = nearest.and_then(|p| ev.at(p)) {
            out.full = p.m();
            out.axes = p.m_axes();
        } else if nearest.is_some() {
            out.sound = false;
        }
        return out;
    }
    let mut points: Vec<(Point, Point)> = Vec::with_capacity(edges.len());
    // The edges of a face come as a loop (each edge's end the next one's start): a point is
    // evaluated once, not once per edge.
    let mut last: Option<(DVec3, Option<Point>)> = None;
    for &(a, b) in edges {
        let pa = match last {
            Some((p, at)) if p == a => at,
            _ => ev.at(a),
        };
        let pb = ev.at(b);
        last = Some((b, pb));
        match (pa, pb) {
            (Some(pa), Some(pb)) => {
                out.full = out.full.max(pa.m()).max(pb.m());
                if axes {
                    out.axes = out.axes.max(pa.m_axes()).max(pb.m_axes());
                }
                points.push((pa, pb));
            }
            _ => out.sound = false,
        }
    }
    let mut full = Search {
        best: out.full,
        ceiling: 0.0,
    };
    let mut stack = Vec::new();
    for (a, b) in &points {
        edge_max(ev, (*a, *b), (&mut full, &mut stack), &mut out.sound);
        if axes {
            out.axes = out
                .axes
                .max(DVec2::new(axis_max(a, b, 0), axis_max(a, b, 1)));
        }
    }
    out.full = full.bound();
    out
}

/// A branch and bound's state: the largest value found, and the largest bound of a piece left
/// unsplit because it was within [`TOLERANCE`] of it.
#[derive(Clone, Copy, Debug, Default)]
struct Search {
    best: f64,
    ceiling: f64,
}

impl Search {
    /// Never below the maximum, at most [`TOLERANCE`] above it.
    fn bound(&self) -> f64 {
        self.best.max(self.ceiling)
    }
}

/// Searches the edge `a b` for values of `m` above `search.best` (see the module docs).
/// `stack`: the pieces left to search (empty between calls; kept for its allocation).
fn edge_max(
    ev: &Evaluator,
    (a, b): (Point, Point),
    (search, stack): (&mut Search, &mut Vec<(Point, Point, u32)>),
    sound: &mut bool,
) {
    stack.push((a, b, 0u32));
    while let Some((a, b, depth)) = stack.pop() {
        let (u, s) = bound_full(&a, &b);
        if u.is_nan() || u <= search.best {
            continue;
        }
        if u <= search.best * (1.0 + TOLERANCE) || depth >= MAX_DEPTH {
            search.ceiling = search.ceiling.max(u);
            continue;
        }
        let s = s.clamp(0.1, 0.9);
        let Some(mid) = ev.at(a.p + (b.p - a.p) * s) else {
            *sound = false;
            continue;
        };
        search.best = search.best.max(mid.m());
        stack.push((a, mid, depth + 1));
        stack.push((mid, b, depth + 1));
    }
}

/// `U(s)` of the module docs: its largest value on `[0, 1]` and where.
fn bound_full(a: &Point, b: &Point) -> (f64, f64) {
    let (w0, dw) = (a.w, b.w - a.w);
    let (b0, db) = (a.b, b.b - a.b);
    let (p0, dp) = (a.pixel, b.pixel - a.pixel);
    let u = |s: f64| (w0 + s * dw) * (b0 + s * db) / (p0 + s * dp);
    let (alpha, beta, gamma) = (dw * db, w0 * db + dw * b0, w0 * b0);
    let mut best = if u(0.0) >= u(1.0) {
        (u(0.0), 0.0)
    } else {
        (u(1.0), 1.0)
    };
    for s in quadratic_roots(alpha * dp, 2.0 * alpha * p0, beta * p0 - gamma * dp)
        .into_iter()
        .flatten()
    {
        if s > 0.0 && s < 1.0 && u(s) > best.0 {
            best = (u(s), s);
        }
    }
    best
}

/// The per-axis `m` along axis `k` on the edge `a b`, exactly: `W^2 / (|rho| P)` with `W`,
/// `P` and `rho` affine in `s` peaks at an end or where the derivative of its log vanishes,
/// `2 W' |rho|^2 P - W (rho . rho') P - W |rho|^2 P' = 0`, a cubic in `s`.
fn axis_max(a: &Point, b: &Point, k: usize) -> f64 {
    let (w, p) = ([a.w, b.w - a.w], [a.pixel, b.pixel - a.pixel]);
    let (r0, r1) = (a.rho[k], b.rho[k] - a.rho[k]);
    let rho2 = [r0.dot(r0), 2.0 * r0.dot(r1), r1.dot(r1)];
    let rho_drho = [r0.dot(r1), r1.dot(r1)];
    // Each term as a cubic, coefficients from the constant term up.
    let first = mul2(mul12(2.0 * w[1], rho2), p);
    let second = mul2(mul11(w, rho_drho), p);
    let third = mul2(rho2, w).map(|c| c * p[1]);
    let g: [f64; 4] = std::array::from_fn(|i| first[i] - second[i] - third[i]);
    let f = |s: f64| {
        let w = w[0] + s * w[1];
        let pixel = p[0] + s * p[1];
        let rho = (r0 + r1 * s).length();
        w * w / (rho * pixel)
    };
    let mut best = f(0.0).max(f(1.0));
    for s in roots_in_unit(g).into_iter().flatten() {
        let v = f(s);
        if v.is_finite() {
            best = best.max(v);
        }
    }
    best
}

/// A constant times a quadratic.
fn mul12(c: f64, q: [f64; 3]) -> [f64; 3] {
    q.map(|x| c * x)
}

/// The product of two linear polynomials.
fn mul11(a: [f64; 2], b: [f64; 2]) -> [f64; 3] {
    [a[0] * b[0], a[0] * b[1] + a[1] * b[0], a[1] * b[1]]
}

/// A quadratic times a linear polynomial.
fn mul2(q: [f64; 3], l: [f64; 2]) -> [f64; 4] {
    [
        q[0] * l[0],
        q[0] * l[1] + q[1] * l[0],
        q[1] * l[1] + q[2] * l[0],
        q[2] * l[1],
    ]
}

fn eval(c: &[f64; 4], s: f64) -> f64 {
    ((c[3] * s + c[2]) * s + c[1]) * s + c[0]
}

/// The roots in `(0, 1)` of a cubic (or lower): the interval is split where the derivative
/// vanishes, and each monotone piece with a sign change is bisected.
fn roots_in_unit(c: [f64; 4]) -> [Option<f64>; 3] {
    let mut out = [None; 3];
    let scale = c.iter().fold(0.0f64, |m, x| m.max(x.abs()));
    if !(scale > 0.0 && scale.is_finite()) {
        return out;
    }
    let c = c.map(|x| x / scale);
    let mut cuts = [0.0, 1.0, 1.0, 1.0];
    let mut n = 1;
    let inside = |t: Option<f64>| t.filter(|s| *s > 0.0 && *s < 1.0);
    let [t0, t1] = quadratic_roots(3.0 * c[3], 2.0 * c[2], c[1]).map(inside);
    let turning = match (t0, t1) {
        (Some(a), Some(b)) => [Some(a.min(b)), Some(a.max(b))],
        (a, b) => [a.or(b), None],
    };
    for t in turning.into_iter().flatten() {
        cuts[n] = t;
        n += 1;
    }
    cuts[n] = 1.0;
    for (slot, pair) in out.iter_mut().zip(cuts[..=n].windows(2)) {
        let (mut lo, mut hi) = (pair[0], pair[1]);
        let (flo, fhi) = (eval(&c, lo), eval(&c, hi));
        if flo == 0.0 {
            *slot = Some(lo);
            continue;
        }
        if flo.signum() == fhi.signum() {
            continue;
        }
        // Newton's steps inside the bracket, bisection where a step would leave it, to 2^-30
        // in s (the value at a critical point is flat, so its error is far smaller).
        let dc = [c[1], 2.0 * c[2], 3.0 * c[3], 0.0];
        let mut s = 0.5 * (lo + hi);
        for _ in 0..40 {
            let f = eval(&c, s);
            if f == 0.0 {
                break;
            }
            if f.signum() == flo.signum() {
                lo = s;
            } else {
                hi = s;
            }
            let newton = s - f / eval(&dc, s);
            let next = if newton > lo && newton < hi {
                newton
            } else {
                0.5 * (lo + hi)
            };
            let done = (next - s).abs() <= 1e-9 || hi - lo <= 1e-9;
            s = next;
            if done {
                break;
            }
        }
        *slot = Some(s);
    }
    out
}

/// The real roots of `a s^2 + b s + c` (one for a linear equation, none for a constant).
fn quadratic_roots(a: f64, b: f64, c: f64) -> [Option<f64>; 2] {
    let scale = a.abs().max(b.abs()).max(c.abs());
    if scale == 0.0 || !scale.is_finite() {
        return [None; 2];
    }
    let (a, b, c) = (a / scale, b / scale, c / scale);
    if a.abs() < 1e-12 {
        return [(b.abs() > 1e-300).then(|| -c / b), None];
    }
    let disc = b * b - 4.0 * a * c;
    if disc < 0.0 {
        return [None; 2];
    }
    // The numerically stable pair.
    let q = -0.5 * (b + b.signum() * disc.sqrt());
    [Some(q / a), (q != 0.0).then(|| c / q)]
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::math::plan::atlas::AtlasRect;
    use crate::math::plan::output::{PredictedError, Region, UNUSED_PLANE};
    use glam::{DMat4, DVec4};

    /// Cubics built from their roots (some in the unit interval, some outside, some double):
    /// every root inside is found to 1e-8, none is made up.
    #[test]
    fn the_cubics_roots_in_the_unit_interval_are_found() {
        let mut x = 0x2545_F491_4F6C_DD1Du64;
        let mut next = move || {
            x ^= x << 13;
            x ^= x >> 7;
            x ^= x << 17;
            (x >> 11) as f64 / (1u64 << 53) as f64 * 1.6 - 0.3
        };
        for case in 0..2000 {
            let mut r = [next(), next(), next()];
            if case % 5 == 0 {
                r[1] = r[0];
            }
            let lead = if case % 2 == 0 { 3.0 } else { -0.02 };
            // lead (s - r0)(s - r1)(s - r2), coefficients from the constant term up.
            let c = [
                -lead * r[0] * r[1] * r[2],
                lead * (r[0] * r[1] + r[0] * r[2] + r[1] * r[2]),
                -lead * (r[0] + r[1] + r[2]),
                lead,
            ];
            let found: Vec<f64> = roots_in_unit(c).into_iter().flatten().collect();
            for s in &found {
                let near = r
                    .iter()
                    .map(|t| (t - s).abs())
                    .fold(f64::INFINITY, f64::min);
                // A double root is found only to the square root of the rounding.
                assert!(near <= 1e-6, "{case}: {s} is no root of {r:?}");
            }
            for t in r.iter().filter(|t| **t > 1e-6 && **t < 1.0 - 1e-6) {
                if case % 5 == 0 && (*t == r[0]) {
                    continue; // a double root has no sign change
                }
                assert!(
                    found.iter().any(|s| (s - t).abs() <= 1e-8),
                    "{case}: {t} of {r:?} not in {found:?}"
                );
            }
        }
    }

    /// The light plane is world `(x, y)`; the map is `(x / W, y / W)` with `W = 1 + y`, so
    /// `E = W sigma_max([[W, -x], [0, 1]])`. Along the edge from `(-100, 0)` to `(0, 10)` at
    /// one view depth (so the pixel width is constant), `W` grows from 1 to 11 while `b` falls
    /// from about 100 to 11: `E` is about 100 and 121 at the ends and about 304 near
    /// `s = 0.45`, a peak the ends alone miss.
    #[test]
    fn an_interior_peak_on_an_edge_is_found_to_the_tolerance() {
        let rows = [
            DVec4::new(1.0, 0.0, 0.0, 0.0),
            DVec4::new(0.0, 1.0, 0.0, 0.0),
            DVec4::new(0.0, 0.0, 1.0, 0.0),
            DVec4::new(0.0, 1.0, 0.0, 1.0),
        ];
        let sub = Subdivision {
            region: Region::Whole,
            clip_from_world: DMat4::from_cols(rows[0], rows[1], rows[2], rows[3]).transpose(),
            rect: AtlasRect {
                x: 0,
                y: 0,
                w: 64,
                h: 64,
            },
            transposed: false,
            planes: [UNUSED_PLANE; 4],
            ls_region: Vec::new(),
            alpha: 1.0,
            n: None,
            predicted: PredictedError::default(),
        };
        let cam = Camera::look_at(DVec3::new(0.0, 0.0, 20.0), DVec3::ZERO, DVec3::Y);
        let (a, b) = (DVec3::new(-100.0, 0.0, 0.0), DVec3::new(0.0, 10.0, 0.0));
        let ev = Evaluator::new(&sub, 64, &cam);
        let found = over_edges(&ev, &[(a, b)], true);
        let m = |s: f64| crate::math::error::texel::m_full_at(&sub, 64, &cam, a + (b - a) * s);
        let dense = (0..=100_000)
            .map(|i| m(f64::from(i) / 1e5))
            .fold(0.0, f64::max);
        let ends = m(0.0).max(m(1.0));
        assert!(dense > 2.0 * ends, "no interior peak: {dense} {ends}");
        assert!(found.sound);
        assert!(
            found.full >= dense * (1.0 - 1e-9) && found.full <= dense * (1.0 + TOLERANCE),
            "{} against {dense}",
            found.full
        );
        // The per-axis measure, exact on the edge, against the same dense sampling.
        let axes = |s: f64| crate::math::error::texel::m_at(&sub, 64, &cam, a + (b - a) * s);
        let dense = (0..=100_000)
            .map(|i| axes(f64::from(i) / 1e5))
            .fold(DVec2::ZERO, DVec2::max);
        for k in 0..2 {
            assert!(
                found.axes[k] >= dense[k] * (1.0 - 1e-9)
                    && found.axes[k] <= dense[k] * (1.0 + TOLERANCE),
                "axis {k}: {} against {}",
                found.axes[k],
                dense[k]
            );
        }
    }

    #[test]
    fn the_bound_of_a_piece_is_its_largest_value_where_b_is_linear() {
        // Without curvature in `b` the bound is the function: W = 1 + s, b = 2 - s, P = 1.
        let p = |w: f64, b: f64| Point {
            p: DVec3::ZERO,
            w,
            pixel: 1.0,
            b,
            rho: [DVec3::X; 2],
        };
        let (u, s) = bound_full(&p(1.0, 2.0), &p(2.0, 1.0));
        // (1 + s)(2 - s) peaks at s = 1/2 with 9/4.
        assert!(
            (u - 2.25).abs() < 1e-12 && (s - 0.5).abs() < 1e-12,
            "{u} at {s}"
        );
    }
}
