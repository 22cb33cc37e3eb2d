//! The predicted maxima of the error `m` over each subdivision ([`super::texel`] measures it).
//!
//! # Predicted maxima
//! A light ray's texel is the same all along it, and the pixel beam is narrowest where the ray's
//! view depth is smallest, so the maximum of `m` over a subdivision is the maximum, over the
//! light-plane points `q` of its region, of the texel size at `q` over the pixel width at the
//! nearest point of the ray through `q` that lies in the receiver volume (frustum, scene bounds)
//! and in the subdivision (its selection half-spaces). `predict` finds it without sampling:
//! that set is a convex polytope, the maximum is on the edges of the faces the rays enter it
//! through, and each edge is searched in closed form (`maxima` has the derivation):
//! never below the maximum, at most 0.1% above it, for every method and both measures, except
//! SSM's per-axis maximum, which is the closed form of `super::ssm`. The predicted largest
//! extent is never below the predicted per-axis maximum. The sampled prediction it replaced
//! ([`sampled_maxima`]: the region's vertices, edges and a grid, and the points of the frustum
//! faces of narrowest pixel beams, log-spaced in depth) is kept as the tests' reference.

use glam::{DVec2, DVec3};

use crate::math::geometry::frustum::{self, EDGE_ON};
use crate::math::geometry::polygon;
use crate::math::geometry::polytope::Polytope;
use crate::math::geometry::view::{Aabb, Camera};
use crate::math::geometry::warp::LightBasis;
use crate::math::plan::output::{PredictedError, ShadowPlan, Subdivision, UNUSED_PLANE};

use super::texel::{extent_from_gradients, texel_gradients};

/// Points on the frustum faces that hold the narrowest pixel beam of every light ray (the faces
/// facing `d_view`, see [`crate::math::methods::ssm`]): the maximum of `m` over the frustum is attained there.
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
    let lit = frustum::lit_side_faces(camera, d_view);
    for j in (0..4).filter(|&j| lit[j]) {
        let (a, b) = (nc[j], nc[(j + 1) % 4]);
        let e = camera.position;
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

/// Points of a convex light-plane polygon to evaluate a maximum on: its vertices, `per_edge`
/// points along each edge and a `grid` x `grid` lattice of its bounding box inside it.
pub fn region_samples(poly: &[DVec2], per_edge: usize, grid: usize) -> Vec<DVec2> {
    let mut out = Vec::with_capacity(poly.len() * (per_edge + 1) + grid * grid);
    for (i, a) in poly.iter().enumerate() {
        let b = poly[(i + 1) % poly.len()];
        for j in 0..=per_edge {
            out.push(*a + (b - *a) * (j as f64 / (per_edge + 1) as f64));
        }
    }
    if poly.len() >= 3 && grid > 0 {
        let (lo, hi) = poly.iter().fold(
            (DVec2::splat(f64::INFINITY), DVec2::splat(f64::NEG_INFINITY)),
            |(lo, hi), p| (lo.min(*p), hi.max(*p)),
        );
        let orient = polygon::polygon_area(poly).signum();
        for i in 0..grid {
            for j in 0..grid {
                let f = DVec2::new(
                    (i as f64 + 0.5) / grid as f64,
                    (j as f64 + 0.5) / grid as f64,
                );
                let q = lo + (hi - lo) * f;
                let inside = (0..poly.len()).all(|k| {
                    let (a, b) = (poly[k], poly[(k + 1) % poly.len()]);
                    orient * polygon::cross2(b - a, q - a) >= 0.0
                });
                if inside {
                    out.push(q);
                }
            }
        }
    }
    out
}

/// The point of smallest view depth on the light ray through light-plane point `q` that lies
/// in every half-space `(n, o)` (`dot(n, p) + o >= -tol`), if the ray meets their intersection.
fn nearest_on_ray(
    basis: &LightBasis,
    cam: &Camera,
    q: DVec2,
    halfspaces: &[(DVec3, f64)],
    tol: f64,
) -> Option<DVec3> {
    let d = basis.d;
    let base = basis.unproject_dir(q);
    let (mut lo, mut hi) = (f64::NEG_INFINITY, f64::INFINITY);
    for (n, o) in halfspaces {
        let a = n.dot(base) + o + tol;
        let rate = n.dot(d);
        if rate.abs() <= 1e-15 {
            if a < 0.0 {
                return None;
            }
        } else if rate > 0.0 {
            lo = lo.max(-a / rate);
        } else {
            hi = hi.min(-a / rate);
        }
    }
    if !(lo <= hi && lo.is_finite() && hi.is_finite()) {
        return None;
    }
    let (p_lo, p_hi) = (base + d * lo, base + d * hi);
    Some(if cam.view_depth(p_lo) <= cam.view_depth(p_hi) {
        p_lo
    } else {
        p_hi
    })
}

/// Light-plane samples per region edge and grid side of the sampled reference.
const PREDICT_PER_EDGE: usize = 24;
const PREDICT_GRID: usize = 12;

/// What [`predict`] needs of a frame, whatever the method: the receiver volume (frustum,
/// scene bounds) as half-spaces and as a polytope, the rounding tolerance of the cuts, and, for
/// the sampled reference only, the world points of narrowest pixel beams (the frustum faces
/// facing the light, log-spaced in depth, dense where the eye is, within the bounds) and the
/// receiver volume's vertices. Built once per plan; the adaptive choice predicts many
/// candidates with it.
#[derive(Default)]
pub(crate) struct PredictionFrame {
    volume: Vec<(DVec3, f64)>,
    polytope: Polytope,
    tol: f64,
    points: Vec<DVec3>,
    /// Sample-fitted plans: a frame point counts only where it projects into the region of
    /// the subdivision it selects (the regions hold the pixels, not the whole volume).
    pub within_regions: bool,
    /// Predict by sampling (the reference) instead of on the polytopes' edges.
    by_sampling: bool,
    /// The receiver polytopes' edges cut so far, by selection half-spaces and region: the
    /// candidates of the adaptive choice share many (a grid and a packed layout of the same
    /// cascades, a warped and an unwarped slab, a face with and without its shear).
    cut: std::cell::RefCell<Vec<CutEdges>>,
    /// The volume cut by the first two selection half-spaces of a subdivision, by those.
    wedges: std::cell::RefCell<Vec<([glam::DVec4; 2], Polytope)>>,
}

/// One entry of [`PredictionFrame::cut`].
#[derive(Debug)]
struct CutEdges {
    planes: [glam::DVec4; 4],
    region: Vec<DVec2>,
    edges: std::rc::Rc<Vec<(DVec3, DVec3)>>,
}

impl PredictionFrame {
    pub(crate) fn new(cam: &Camera, bounds: Option<&Aabb>) -> Self {
        let scale = bounds.map_or(cam.far, |b| b.diagonal().max(cam.far)) + cam.position.length();
        let tol = 1e-9 * scale;
        let mut volume: Vec<(DVec3, f64)> =
            frustum::frustum_planes(cam, cam.near, cam.far).to_vec();
        let [bl, br, tr, tl] = cam.corners_at(cam.near);
        let [fbl, fbr, ftr, ftl] = cam.corners_at(cam.far);
        let mut polytope = Polytope::hexahedron([bl, br, tl, tr, fbl, fbr, ftl, ftr]);
        if let Some(b) = bounds {
            for axis in [DVec3::X, DVec3::Y, DVec3::Z] {
                volume.push((axis, -axis.dot(b.min)));
                volume.push((-axis, axis.dot(b.max)));
            }
            for (n, o) in &volume[6..] {
                polytope.cut(*n, *o, tol);
            }
        }
        Self {
            volume,
            polytope,
            tol,
            points: Vec::new(),
            within_regions: false,
            by_sampling: false,
            cut: Default::default(),
            wedges: Default::default(),
        }
    }

    /// This frame predicting by sampling (the tests' reference, see [`sampled_maxima`]).
    pub(crate) fn sampled(
        self,
        cam: &Camera,
        d_view: DVec3,
        bounds: Option<&Aabb>,
        receivers: &[DVec3],
    ) -> Self {
        let mut frame = self.with_points(cam, d_view, bounds, receivers, 1);
        frame.by_sampling = true;
        frame
    }

    /// This frame with the sampled reference's points (see [`sampled_maxima`]).
    fn with_points(
        mut self,
        cam: &Camera,
        d_view: DVec3,
        bounds: Option<&Aabb>,
        receivers: &[DVec3],
        density: usize,
    ) -> Self {
        let tol = self.tol;
        self.points = narrowest_beam_samples(cam, d_view, 48 * density, 17 * density)
            .into_iter()
            .chain(receivers.iter().copied())
            .filter(|p| bounds.is_none_or(|b| b.contains(*p, tol)))
            .collect();
        self
    }

    /// The edges of [`Self::receivers_of`] that the maximum can be on, cut once per selection
    /// half-spaces and region: those of the faces the light rays enter it through, going the
    /// way view depth grows. (A point of the maximum is on an edge, [`super::maxima`], and it
    /// is the nearest point of its ray, since `m` grows toward the eye along a ray: so on an
    /// edge of an entry face.)
    fn edges_of(
        &self,
        basis: &LightBasis,
        cam: &Camera,
        s: &Subdivision,
    ) -> std::rc::Rc<Vec<(DVec3, DVec3)>> {
        let same = |c: &&CutEdges| c.planes == s.planes && c.region == s.ls_region;
        if let Some(c) = self.cut.borrow().iter().find(same) {
            return c.edges.clone();
        }
        let d_view = if basis.d.dot(cam.forward) >= 0.0 {
            basis.d
        } else {
            -basis.d
        };
        let edges = std::rc::Rc::new(self.entry_edges(basis, d_view, s));
        self.cut.borrow_mut().push(CutEdges {
            planes: s.planes,
            region: s.ls_region.clone(),
            edges: edges.clone(),
        });
        edges
    }

    /// Cuts `poly` by the selection half-spaces `planes` (unused ones left out).
    fn cut_by(&self, poly: &mut Polytope, planes: &[glam::DVec4]) {
        for p in planes.iter().filter(|p| **p != UNUSED_PLANE) {
            let n = p.truncate();
            let len = n.length();
            if len > 0.0 {
                poly.cut(n / len, p.w / len, self.tol);
            }
        }
    }

    /// The edges of the receivers of subdivision `s` (the volume cut by its selection
    /// half-spaces and by the prism over its light-plane region) on the faces that rays along
    /// `d_view` enter it through. The prism's walls are along the rays, so those faces are the
    /// volume's entry faces cut to the region: each is projected to the light plane, clipped
    /// there (a convex polygon by the region's half-planes) and lifted back onto its plane.
    fn entry_edges(
        &self,
        basis: &LightBasis,
        d_view: DVec3,
        s: &Subdivision,
    ) -> Vec<(DVec3, DVec3)> {
        // The first two planes (an SSM face's wedge, a slab's ends) are shared by the face's
        // splits: the volume cut by them is kept.
        let first = [s.planes[0], s.planes[1]];
        let cached = self
            .wedges
            .borrow()
            .iter()
            .find(|(p, _)| *p == first)
            .map(|(_, v)| v.clone());
        let mut poly = cached.unwrap_or_else(|| {
            let mut v = self.polytope.clone();
            self.cut_by(&mut v, &first);
            self.wedges.borrow_mut().push((first, v.clone()));
            v
        });
        self.cut_by(&mut poly, &s.planes[2..]);
        let region = &s.ls_region;
        let orient = polygon::polygon_area(region).signum();
        // The region's half-planes `dot(n, q) + o >= -tol`, unit `n`; edges a rounding error
        // long have no direction and are left out (which only widens the region).
        let halfplanes: Vec<(DVec2, f64)> = (0..region.len())
            .filter_map(|i| {
                let (a, b) = (region[i], region[(i + 1) % region.len()]);
                let e = (b - a) * orient;
                let n = DVec2::new(-e.y, e.x);
                let len = n.length();
                (len > self.tol).then(|| (n / len, -n.dot(a) / len + self.tol))
            })
            .collect();
        let mut out = Vec::new();
        // Each face's projection and its clip, in two buffers for all faces.
        let (mut q, mut clipped) = (Vec::with_capacity(16), Vec::with_capacity(16));
        for (n, face) in poly.entry_faces(d_view, 1e-9) {
            q.clear();
            q.extend(face.iter().map(|p| basis.project(*p)));
            if region.len() >= 3 {
                for &(hn, ho) in &halfplanes {
                    if q.iter().all(|x| hn.dot(*x) + ho >= 0.0) {
                        continue;
                    }
                    clipped.clear();
                    polygon::clip_polygon_into(&q, hn, ho, &mut clipped);
                    std::mem::swap(&mut q, &mut clipped);
                    if q.len() < 3 {
                        break;
                    }
                }
            }
            if q.len() < 3 {
                continue;
            }
            // Back onto the face's plane along the light: `p = base(q) + d t`.
            let (o, rate) = (-n.dot(face[0]), n.dot(basis.d));
            let lift = |x: DVec2| {
                let base = basis.unproject_dir(x);
                base + basis.d * (-(n.dot(base) + o) / rate)
            };
            let first = lift(q[0]);
            let mut a = first;
            for x in &q[1..] {
                let b = lift(*x);
                out.push((a, b));
                a = b;
            }
            out.push((a, first));
        }
        out
    }
}

/// Fills the predicted maxima of every subdivision: the largest extent for all, and the
/// per-axis measure where there is no closed form; exactly, on the edges of each
/// subdivision's receiver polytope ([`super::maxima`]). A subdivision whose polytope reaches
/// outside its warp's domain (`W <= 0`, which a region with `W >= 1` should not) is sampled
/// instead.
pub(crate) fn predict(
    frame: &PredictionFrame,
    basis: &LightBasis,
    cam: &Camera,
    atlas: u32,
    subs: &mut [Subdivision],
) {
    if frame.by_sampling {
        return sampled(frame, basis, cam, atlas, subs);
    }
    for s in subs.iter_mut() {
        let edges = frame.edges_of(basis, cam, s);
        let ev = super::maxima::Evaluator::new(s, atlas, cam);
        let found = super::maxima::over_edges(&ev, &edges, !s.predicted.analytic);
        if !found.sound {
            sampled(frame, basis, cam, atlas, std::slice::from_mut(s));
            continue;
        }
        if !s.predicted.analytic {
            s.predicted.m_x = found.axes.x;
            s.predicted.m_y = found.axes.y;
            s.predicted.m_max_paper = found.axes.x.max(found.axes.y);
        }
        s.predicted.m_max = found.full.max(s.predicted.m_max_paper);
    }
}

/// The predicted maxima of `plan`'s subdivisions by sampling (the reference `predict` is
/// tested against): each region's vertices, edges and a grid, and the points of narrowest
/// pixel beams of the frame, `density` times as many along each direction as the prediction
/// once took (1: 48 depths and 17 lateral points on each lit face). `camera` as the plan was
/// built for it (near and far as the plan's), `bounds` as given to it.
pub fn sampled_maxima(
    plan: &ShadowPlan,
    camera: &Camera,
    bounds: Option<&Aabb>,
    density: usize,
) -> Vec<PredictedError> {
    let mut cam = *camera;
    (cam.near, cam.far) = (plan.near, plan.far);
    let d = plan.light_dir;
    let d_view = if d.dot(cam.forward) >= 0.0 { d } else { -d };
    let receivers = frustum::receiver_points(&cam, cam.near, cam.far, bounds);
    let mut frame =
        PredictionFrame::new(&cam, bounds).with_points(&cam, d_view, bounds, &receivers, density);
    frame.within_regions = true;
    let r = plan.light_from_world;
    let basis = LightBasis {
        u: r.row(0).truncate(),
        v: r.row(1).truncate(),
        d: r.row(2).truncate(),
    };
    let mut subs = plan.subdivisions.clone();
    subs.retain(|s| s.region != crate::math::plan::output::Region::Fallback);
    sampled_dense(&frame, &basis, &cam, plan.atlas_size, &mut subs, density);
    subs.into_iter().map(|s| s.predicted).collect()
}

fn sampled(
    frame: &PredictionFrame,
    basis: &LightBasis,
    cam: &Camera,
    atlas: u32,
    subs: &mut [Subdivision],
) {
    sampled_dense(frame, basis, cam, atlas, subs, 1);
}

/// The sampled maxima (see [`sampled_maxima`]).
fn sampled_dense(
    frame: &PredictionFrame,
    basis: &LightBasis,
    cam: &Camera,
    atlas: u32,
    subs: &mut [Subdivision],
    density: usize,
) {
    // Light-plane samples of each subdivision: its region's vertices, edges and a grid, and the
    // frame's points, each given to the subdivision that holds it.
    let mut samples: Vec<Vec<DVec2>> = subs
        .iter()
        .map(|s| {
            region_samples(
                &s.ls_region,
                PREDICT_PER_EDGE * density,
                PREDICT_GRID * density,
            )
        })
        .collect();
    for p in &frame.points {
        if let Some(i) = crate::math::plan::output::select(subs, *p) {
            let q = basis.project(*p);
            if frame.within_regions && !polygon::contains(&subs[i].ls_region, q, frame.tol) {
                continue;
            }
            samples[i].push(q);
        }
    }
    for (s, qs) in subs.iter_mut().zip(samples) {
        let mut halfspaces = frame.volume.clone();
        halfspaces.extend(
            s.planes
                .iter()
                .filter(|p| **p != UNUSED_PLANE)
                .map(|p| (p.truncate(), p.w)),
        );
        let (mut full, mut paper) = (0.0f64, DVec2::ZERO);
        for q in qs {
            let Some(p) = nearest_on_ray(basis, cam, q, &halfspaces, frame.tol) else {
                continue;
            };
            if cam.view_depth(p) <= 0.0 {
                continue;
            }
            // Both measures from one gradient evaluation.
            let (gx, gy) = texel_gradients(s, atlas, p);
            let pixel = cam.pixel_width_at(p);
            let m = extent_from_gradients(gx, gy) / pixel;
            if m.is_finite() {
                full = full.max(m);
            }
            if !s.predicted.analytic {
                let m = DVec2::new(1.0 / gx.length(), 1.0 / gy.length()) / pixel;
                if m.is_finite() {
                    paper = paper.max(m);
                }
            }
        }
        if !s.predicted.analytic {
            s.predicted.m_x = paper.x;
            s.predicted.m_y = paper.y;
            s.predicted.m_max_paper = paper.x.max(paper.y);
        }
        s.predicted.m_max = full.max(s.predicted.m_max_paper);
    }
}
