//! Subdivided shadow maps in 3D (Sec. 4 and 4.1 of the paper), derived where the paper is terse.
//!
//! # Which faces
//! Let `d` be the light direction and `f` the view direction. A light ray meets the frustum in
//! a segment along which view depth `z` changes linearly at the rate `dot(d, f)`; the narrowest
//! pixel beam on the segment (`w_p ~ z`) is therefore at the end of smaller `z`. Put
//! `d' = sign(dot(d, f)) d`, the light direction flipped if needed so that `z` grows along it.
//! The end of smaller `z` is where the ray *enters* the frustum along `d'`: on a face whose
//! outward normal `n` has `dot(n, d') < 0`. Projected along the light, these faces tile the
//! frustum's silhouette, so they are the frustum subdivisions, whatever the light direction:
//!
//! - the far plane has `n = f`, `dot(f, d') >= 0`: it is never used (the paper's "near (or
//!   far) plane" is the near plane after the flip);
//! - the near plane has `n = -f`: used whenever `dot(f, d') > 0`; extending the side faces to the
//!   eye point (Sec. 4.1) folds it into the tips of the side faces, so at most the 4 side faces;
//! - light from behind (`gamma < 90`) and light from the front (`gamma > 90`) are the same case
//!   after the flip: a directional shadow map looks the same from `d` and `-d`, only depth order
//!   differs, and depth always uses the true `d`;
//! - `gamma = 90`: the near and far planes are edge-on; in the paper's 2D setting (light in the
//!   camera's vertical plane) the left and right faces are edge-on too and one face remains;
//! - a face with `|dot(n, d)| <= EDGE_ON` is edge-on: its projection has no area and it is left
//!   out; so is a face (or face subdivision) whose region holds no receivers.
//!
//! ```text
//!    light plane, light along the view (gamma = 0)     gamma = 45 (light from above-behind)
//!          tl +---------+ tr                               tl +---------+ tr
//!             | \  top / |                                    |   top   |
//!             |  \    /  |                                    |         |
//!        left |    e     | right                              +----e----+
//!             |  /    \  |                                   bl  (near tip)  br
//!             | / bottom \|                           e is on the silhouette: only the faces
//!          bl +---------+ br                           that face d' (here: top) are used
//! ```
//!
//! # The canonical transform
//! A side face is the triangle `E F_a F_b` (eye, two far corners). On it view depth is affine
//! and zero at `E`; projected on the light plane (`e, a, b`), view depth is still affine on the
//! triangle and constant along lines parallel to `ab`. The affine map (shear + scale) with
//! `e -> (0, 0)`, `a -> (-alpha, alpha)`, `b -> (alpha, alpha)` therefore sends every point of the
//! face to `(x_c, z_c)` with `z_c = z / near` exactly: the paper's canonical frustum
//! `|x_c| <= z_c`, near plane `z_c = 1`, far plane `z_c = alpha`, where Sec. 3 applies.
//!
//! That map ([`CanonicalFrame::Median`]) sends the face's median (from `e` to the middle of
//! `ab`) to the `z_c` axis. Where the projected face is not symmetric, the median is not
//! perpendicular to `ab`, the map shears, and so does every texel: iso-`s` lines stay parallel
//! to `ab` but iso-`t` lines run along the median, at an angle `phi` to them, and the texel's
//! largest extent exceeds its per-axis widths by up to `1 / sin(phi)` (see [`crate::math::error::texel`]).
//! Any affine map with `e -> 0` and `ab -> z_c = alpha` keeps `z_c = z / near`; the freedom is
//! where `x_c = 0` lies on `ab`. [`CanonicalFrame::Altitude`] (the default) puts it at the foot
//! `f` of the altitude from `e`, with the same scale along `ab` (`x_b - x_a = 2 alpha`): `a ->
//! (x_a, alpha)`, `b -> (x_b, alpha)` with `x = alpha ((p - f) . u) / L`, `u` the unit vector
//! along `ab`, `L = |ab| / 2`. The face becomes the asymmetric wedge `k_a z_c <= x_c <= k_b
//! z_c` (`k = x / alpha`), the map is a rotation with two scales along perpendicular axes (no
//! shear), and the warp's centre line (`t = 0`) is perpendicular to the iso-`s` lines. Sec. 3's
//! z analysis is unchanged (it only involves `z_c`); the warp frustum through the far corners
//! spans `k_a t_max <= t <= k_b t_max`, and every formula below holds with that range.
//!
//! # The tip
//! With the side faces extended to the eye, points of the near plane project into the tips
//! `z_c < 1` of the faces (down to `z_c = 0` when the light is along the view). Their pixel beams
//! are those of depth `near`. The warp's near plane is moved down to `z_lo`, the smallest `z_c`
//! of any receiver in the face (found by clipping the receivers' hull to the face's wedge), and
//! its centre of projection stays at `1 - n`, so the texels of the tip are finer than those at
//! `z_c = 1` and the tip never has the maximum error. The price is the longer range in `s`, a
//! factor `n (f - n_lo) / (n_lo (alpha - 1))` on the z error with `n_lo = z_lo - 1 + n` and
//! `f = alpha - 1 + n` (1 when `z_lo = 1`, e.g. in the paper's 2D setting). It diverges when
//! the centre of projection reaches the tip (`n -> 1 - z_lo`, PSM with the light along the view),
//! so there `n` is raised to at least `2 (1 - z_lo)`, which bounds the factor by about 2.
//!
//! # Face subdivisions, warps, layout and error
//! The paper splits `z_c` at `alpha^(i/k)`, which covers the whole face. With scene bounds a
//! face's receivers often span less: `z_c` in `[z_min, z_max]` (the extremes of the receivers'
//! hull clipped to the wedge). So the face is split geometrically over `[z_start, z_max]` with
//! `z_start = max(z_min, 1)`, at `z_i = z_start (z_max / z_start)^(i / k)`, and the tip below 1
//! joins the first subdivision as above. (Without bounds, or with receivers filling the face,
//! `z_min <= 1` and `z_max = alpha`: the paper's splits.) Subdivision `i` rescaled by `1 / z_i`
//! is the canonical frustum with ratio `alpha_k = z_(i+1) / z_i`. Each gets the warp
//! `W = 1 + b v'`, `s = (1 + b) v' / W` with `v' = (zeta - zeta_lo) / (alpha_k - zeta_lo)` and
//! `b = (alpha_k - zeta_lo) / (zeta_lo - 1 + n)`, and `t = x_c / W`. The paper's warp frustum
//! runs through the far corners (`|t| <= t_max = alpha_k / (1 + b)`); here `t` spans only
//! `[t_lo, t_hi]`, the range of the subdivision's receivers (`t` is projective, so its extremes
//! over the convex region are at its vertices). With `L` the half-length of the projected far
//! edge and `h` the distance from `e` to it in the light plane, the errors at unit resolution are,
//! for subdivision `i` of a face:
//!
//! - `e_s = H h / (alpha near 2 tan(theta_y)) * max over zeta in {1, alpha_k} of
//!   (alpha_k - zeta_lo) W(zeta)^2 / ((1 + b) zeta)` (exact: the iso-`s` lines are parallel to
//!   `ab`); in the 2D setting `h = far`, `zeta_lo = 1` and this is `H (alpha_k - 1) g_max / (2
//!   tan(theta))`, Eq. 2-5;
//! - `e_t = H L / (alpha near tan(theta_y)) * alpha_k W(1) / (1 + b) * (t_hi - t_lo) / (2 t_max)`
//!   (an upper bound: the shear only narrows the beams across iso-`t` lines; exact for symmetric
//!   faces); in the 2D setting `L = far tan(theta_x)`, the fit is the whole range, and this is
//!   Eq. 8 at `z = 1`, i.e. Eq. 9 with `r_p` the image width.
//!
//! The paper's layout splits the atlas across (t) into one column per pair of opposite faces
//! (bottom/top, left/right), widths proportional to the pair's largest `e_t`, then each column
//! down (s) into its subdivisions, heights proportional to `e_s` (Eq. 6). That is optimal when all
//! faces have one shape; they do not (a 4:3 image's left and right faces are long in `s`, its top
//! and bottom faces wide in `t`), so by default the rectangles are also packed at the smallest
//! common error (each `ceil(e_t / m) x ceil(e_s / m)`, possibly turned a quarter,
//! [`layout::pack`]) and the packing is used where its worst error is lower. A subdivision's
//! predicted maximum error is `max(e_t / t side, e_s / s side)` of its rectangle.
//!
//! # Faces nearly along the light
//! The altitude frame removes the canonical map's shear, not the warp's: iso-`t` lines are
//! the lines through the centre of projection, at an angle `phi` to the altitude with `tan(phi)
//! = (x L / alpha) / ((zeta - zeta_lo + n') h / alpha)` in world units (lateral offset over the
//! distance to the centre, `L` the half far edge, `h` the face's height in the light plane). A
//! face that lies nearly along the light projects to a sliver, `h << L`, and its texels near the
//! wedge's edges are sheared by up to `~ L / h`: measured on the issue's street box at 30
//! degrees, the largest extent of `bottom.0`'s texels is 9.4x their per-axis width. Without a
//! warp along its depth (`xi = -1`, `b = 0`), `t = x` and the iso-`t` lines are parallel to
//! the altitude, perpendicular to the iso-`s` lines: rectangles, at the price of the z error of
//! a uniform warp (`sqrt(alpha_k)` times that of `xi = 0`, Eq. 5). The adaptive plan
//! ([`crate::math::PlanChoice::unsheared`]) tries that for every face whose predicted largest
//! extent exceeds [`crate::math::choice::adaptive::SHEAR_LIMIT`] times its per-axis width, and keeps it where the
//! plan's predicted maximum falls (street box, k = 3: 29.8 -> 4.6 at 30 degrees, 11.2 -> 4.1 at
//! 45).
//!
//! # Selection
//! Planes parallel to the light through the face's two lateral edges `E F_a`, `E F_b` (the
//! wedge) and through the split lines `z_c = z_i` (Sec. 5.1).

use glam::{DMat2, DMat3, DVec2, DVec3, DVec4};

use crate::math::build::context::{Context, Draft, plane_through};
use crate::math::build::layout;
use crate::math::build::samples;
use crate::math::error::analysis;
use crate::math::geometry::warp::{self, B_MAX};
use crate::math::geometry::{frustum, polygon};
use crate::math::plan::atlas::AtlasRect;
use crate::math::plan::output::{Face, Region, UNUSED_PLANE};
use crate::math::plan::settings::CanonicalFrame;

pub use crate::math::geometry::frustum::EDGE_ON;

/// Relative margin of the fits to the receivers (far end of a face, lateral range of a
/// subdivision): rounding in the canonical transform must not push a receiver off its rectangle.
const FIT_PAD: f64 = 1e-7;

/// Builds the SSM subdivisions and lays them out.
pub(crate) fn build(ctx: &Context) -> (Vec<Draft>, Vec<AtlasRect>) {
    let cam = &ctx.fitted;
    let k = ctx.settings.k.max(1);
    let corners = cam.corners_at(cam.far);

    // Drafts for the pair bottom/top (column 0) and left/right (column 1).
    let mut columns: [Vec<Draft>; 2] = [Vec::new(), Vec::new()];
    let lit = frustum::lit_side_faces(cam, ctx.d_view);
    for (j, face) in Face::ALL.into_iter().enumerate() {
        if !lit[j] {
            continue; // back-facing or edge-on
        }
        let Some(wedge) = FaceWedge::new(ctx, j, corners[j], corners[(j + 1) % 4]) else {
            continue;
        };
        let column = match face {
            Face::Bottom | Face::Top => 0,
            Face::Left | Face::Right => 1,
        };
        columns[column].extend((0..k as usize).filter_map(|i| wedge.subdivision(ctx, i)));
    }

    lay_out(ctx, columns)
}

/// One side face of the view frustum as seen from the light: its canonical frame, the
/// receivers inside its wedge and its splits along `z_c`.
struct FaceWedge {
    face: Face,
    xi: f64,
    alpha: f64,
    /// The eye in the light plane.
    e: DVec2,
    /// Light plane (relative to `e`) -> canonical `(x_c, z_c)`.
    lin: DMat2,
    /// The wedge is `k_a z_c <= x_c <= k_b z_c`.
    k_a: f64,
    k_b: f64,
    /// The receivers inside the wedge, in canonical coordinates.
    wedge: Vec<DVec2>,
    /// What the wedge holds of the sample pieces it meets, canonical (none without samples).
    pieces: Vec<Vec<DVec2>>,
    /// The tip's near end (below 1 where receivers lie nearer than the near plane's depth).
    z_lo: f64,
    splits: Vec<f64>,
    half_far_edge: f64,
    height: f64,
    /// The planes through the face's lateral edges, facing inward.
    wedge_planes: [DVec4; 2],
    /// The face's far corners (world), through which the split planes are laid.
    fa: DVec3,
    fb: DVec3,
}

impl FaceWedge {
    /// The face with far corners `fa`, `fb`; `None` where it is degenerate or holds no
    /// receivers.
    fn new(ctx: &Context, j: usize, fa: DVec3, fb: DVec3) -> Option<Self> {
        let cam = &ctx.fitted;
        let eye = cam.position;
        let alpha = cam.far / cam.near;
        let basis = &ctx.basis;
        let d = basis.d;
        // The face's warp parameter: the setting's, or its own where the plan chose one.
        let xi = ctx.face_xi[j].unwrap_or(ctx.settings.xi);
        let e = basis.project(eye);
        let a = basis.project(fa);
        let b = basis.project(fb);
        let tri = DMat2::from_cols(a - e, b - e);
        // Degenerate only relative to the face's size: a face 1e-9 from edge-on is thin but
        // still a face (the faces' projections tile the silhouette; dropping one leaves a gap).
        if tri.determinant().abs() <= 1e-15 * (a - e).length() * (b - e).length() {
            return None;
        }
        let (x_a, x_b) = canonical_ends(ctx.settings.frame, alpha, e, a, b);
        let (k_a, k_b) = (x_a / alpha, x_b / alpha);
        let lin = DMat2::from_cols(DVec2::new(x_a, alpha), DVec2::new(x_b, alpha)) * tri.inverse();
        let canon = |p: DVec2| lin * (p - e);

        // The receivers inside this face's wedge k_a z_c <= x_c <= k_b z_c.
        let hull: Vec<DVec2> = ctx.receivers_hull.iter().map(|p| canon(*p)).collect();
        let wedge = polygon::clip_polygon(
            &polygon::clip_polygon(&hull, DVec2::new(-1.0, k_b), 0.0),
            DVec2::new(1.0, -k_a),
            0.0,
        );
        // Fitted to the pixels: the hull of what the samples hold of the wedge, so the splits
        // are laid over the depths of the face's pixels.
        let (wedge, pieces) = fit_canonical(ctx, (lin, e), wedge);
        // No receivers, or a sliver that is none up to rounding. Relative to what the receivers
        // span, not to the face (alpha^2 would be a whole canonical unit at far/near 1e6).
        let z_far = wedge.iter().map(|q| q.y).fold(0.0, f64::max);
        let wedge_area = polygon::polygon_area(&wedge).abs();
        if wedge.len() < 3 || wedge_area <= 1e-12 * z_far * z_far {
            return None;
        }
        let k = ctx.settings.k.max(1);
        let (z_lo, splits) = split_depths(&wedge, alpha, k);
        Some(Self {
            face: Face::ALL[j],
            xi,
            alpha,
            e,
            lin,
            k_a,
            k_b,
            wedge,
            pieces,
            z_lo,
            splits,
            half_far_edge: 0.5 * (b - a).length(),
            height: polygon::cross2(b - a, e - a).abs() / (b - a).length(),
            wedge_planes: [
                orient_plane(d.cross(fa - eye), eye, fb),
                orient_plane(d.cross(fb - eye), eye, fa),
            ],
            fa,
            fb,
        })
    }

    /// The plane of the split at canonical depth `z`, facing the near side.
    fn split_plane(&self, ctx: &Context, z: f64) -> DVec4 {
        let eye = ctx.fitted.position;
        let d = ctx.basis.d;
        let (fa, fb) = (self.fa, self.fb);
        orient_plane(d.cross(fb - fa), eye + (fa - eye) * (z / self.alpha), fa)
    }

    /// Subdivision `i` of the face: its region, warp and analytic errors; `None` where the
    /// split holds no receivers.
    fn subdivision(&self, ctx: &Context, i: usize) -> Option<Draft> {
        let k = self.splits.len() - 1;
        let (z0, z1) = (self.splits[i], self.splits[i + 1]);
        let band = |mut poly: Vec<DVec2>| {
            if i > 0 {
                poly = samples::clip_if_cut(poly, DVec2::Y, -z0);
            }
            if i + 1 < k {
                poly = samples::clip_if_cut(poly, DVec2::NEG_Y, z1);
            }
            poly
        };
        // Fitted to the pixels: the hull of what the pieces hold of the split, which is what
        // the pieces' parts in the wedge hold of its band (the fitted wedge holds those parts
        // and lies in the wedge).
        let region = if ctx.samples.is_some() {
            // Each part's vertices in the band, into one buffer for the hull.
            let mut points = Vec::with_capacity(self.pieces.iter().map(|p| p.len() + 2).sum());
            let mut lower = Vec::new();
            for part in &self.pieces {
                let cut = |q: DVec2| (i > 0 && q.y < z0) || (i + 1 < k && q.y > z1);
                if !part.iter().any(|q| cut(*q)) {
                    points.extend_from_slice(part);
                    continue;
                }
                lower.clear();
                let part: &[DVec2] = if i > 0 {
                    polygon::clip_polygon_into(part, DVec2::Y, -z0, &mut lower);
                    &lower
                } else {
                    part
                };
                if i + 1 < k {
                    polygon::clip_polygon_into(part, DVec2::NEG_Y, z1, &mut points);
                } else {
                    points.extend_from_slice(part);
                }
            }
            if points.len() < 3 {
                Vec::new()
            } else {
                polygon::convex_hull_of(points)
            }
        } else {
            band(self.wedge.clone())
        };
        // A sliver that is none up to rounding, relative to the split's own depth (as the
        // wedge's is to its own): relative to the whole wedge, a split near the eye of a
        // frustum of far/near 1e5 could hold pixels and still count as none (a random frame
        // of the coverage test lost a pixel on the frustum's edge so).
        if region.len() < 3 || polygon::polygon_area(&region).abs() <= 1e-12 * z1 * z1 {
            return None;
        }
        let (zeta_lo, z0w, z1w) = self.band(ctx, &region, i, z0, z1);
        let warped = self.warp(ctx, &region, zeta_lo, z0w, z1w);
        let mut planes = [UNUSED_PLANE; 4];
        planes[0] = self.wedge_planes[0];
        planes[1] = self.wedge_planes[1];
        if i > 0 {
            planes[2] = self.split_plane(ctx, z0);
        }
        if i + 1 < k {
            planes[3] = -self.split_plane(ctx, z1);
        }
        let lin_inv = self.lin.inverse();
        let uncanon = |q: DVec2| self.e + lin_inv * q;
        Some(Draft {
            region: Region::Face {
                face: self.face,
                split: i as u32,
            },
            h: warped.h,
            planes,
            ls_region: region.iter().map(|q| uncanon(*q)).collect(),
            alpha: warped.alpha_k,
            n: warped.n.is_finite().then_some(warped.n),
            unit_error: Some(warped.unit_error),
            transposed: false,
        })
    }

    /// The canonical depth band split `i` (`[z0, z1]`) is warped over, as `(zeta_lo, z0, z1)`
    /// with the warp's near end at `zeta_lo z0` (below `z0` in the tip). Without samples, the
    /// split itself; fitted to samples, the depths its region spans: the split rescaled by
    /// `1 / z0` is the canonical frustum over any band of the wedge, so Sec. 3 applies to the
    /// band `[za, zb]` of the fitted region as to the whole split.
    fn band(&self, ctx: &Context, region: &[DVec2], i: usize, z0: f64, z1: f64) -> (f64, f64, f64) {
        let zeta_lo = if i == 0 { self.z_lo } else { 1.0 };
        if ctx.samples.is_none() {
            return (zeta_lo, z0, z1);
        }
        let (za, zb) = region
            .iter()
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), q| {
                (lo.min(q.y), hi.max(q.y))
            });
        let (zeta_lo, z0w) = if za >= z0 {
            (1.0, za)
        } else {
            ((za / z0).clamp(0.0, 1.0), z0)
        };
        let z1w = (zb * (1.0 + FIT_PAD)).min(z1).max(z0w * (1.0 + 1e-6));
        (zeta_lo, z0w, z1w)
    }

    /// The perspective warp of the split `[z0, z1]` fitted to `region` (canonical), its near
    /// end at `zeta_lo z0` (below `z0` in the tip), and its analytic errors at unit resolution.
    fn warp(&self, ctx: &Context, region: &[DVec2], zeta_lo: f64, z0: f64, z1: f64) -> Warped {
        let cam = &ctx.fitted;
        let (near, alpha, lin, e) = (cam.near, self.alpha, self.lin, self.e);
        let alpha_k = z1 / z0;
        let n = analysis::n_of_xi(self.xi, alpha_k);
        let n = if zeta_lo < 1.0 {
            n.max(2.0 * (1.0 - zeta_lo))
        } else {
            n
        };
        let range = alpha_k - zeta_lo;
        let bw = if n.is_finite() {
            (range / (zeta_lo - 1.0 + n)).min(B_MAX)
        } else {
            0.0
        };
        // Light plane -> (x = x_c / z0, v'), then the perspective and the lateral fit.
        let scale = DMat3::from_cols(
            DVec3::new(1.0 / z0, 0.0, 0.0),
            DVec3::new(0.0, 1.0 / (z0 * range), 0.0),
            DVec3::new(0.0, -zeta_lo / range, 1.0),
        );
        let to_canon = DMat3::from_cols(
            lin.x_axis.extend(0.0),
            lin.y_axis.extend(0.0),
            (-(lin * e)).extend(1.0),
        );
        // The receivers of the region span [t_lo, t_hi]: t = x / W is projective, so its
        // extremes over the convex region are at its vertices.
        let t_max = alpha_k / (1.0 + bw);
        let frame = scale * to_canon;
        let (t_lo, t_hi) = region
            .iter()
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), q| {
                // The region is in canonical coordinates already: only `scale` is left.
                let p = scale * q.extend(1.0);
                let t = p.x / (1.0 + bw * p.y.clamp(0.0, 1.0));
                (lo.min(t), hi.max(t))
            });
        let pad = FIT_PAD * t_max;
        // t is monotone in zeta along each edge of the wedge, so over the warp frustum it
        // spans the extremes of its two ends: x in [k_a, k_b] zeta_lo at W = 1, and
        // [k_a, k_b] t_max at the far end.
        let (k_a, k_b) = (self.k_a, self.k_b);
        let (frustum_lo, frustum_hi) = (
            (k_a * zeta_lo).min(k_a * t_max),
            (k_b * zeta_lo).max(k_b * t_max),
        );
        let (t_lo, t_hi) = match ((t_lo - pad).max(frustum_lo), (t_hi + pad).min(frustum_hi)) {
            // The region's range within the frustum's; where the region lies wholly beside it
            // (a random frame of the coverage test: atlas 64, the samples' region far beside
            // a face's wedge), the region's own: the samples must be covered, and an empty
            // range would make the lateral fit divide by zero.
            (lo, hi) if hi - lo > 1e-9 * t_max => (lo, hi),
            _ => (t_lo - pad, t_hi + pad),
        };
        let t_fit = ((t_hi - t_lo) / (2.0 * t_max)).max(1e-9);
        let h = warp::perspective_warp(frame, bw, t_lo, t_hi);

        let w_at = |zeta: f64| 1.0 + bw * (zeta - zeta_lo) / range;
        let tan_y = cam.tan_half_fov_y();
        let e_s = cam.height_px * self.height / (alpha * near * 2.0 * tan_y)
            * [1.0, alpha_k]
                .iter()
                .map(|&zeta| range * w_at(zeta).powi(2) / ((1.0 + bw) * zeta))
                .fold(0.0, f64::max);
        let e_t = cam.height_px * self.half_far_edge / (alpha * near * tan_y) * alpha_k * w_at(1.0)
            / (1.0 + bw)
            * t_fit;
        Warped {
            h,
            alpha_k,
            n,
            unit_error: (e_t, e_s),
        }
    }
}

/// A canonical polygon of the face with light-plane map `q -> lin (q - e)` fitted to the
/// context's samples (see [`Context::fit`]); unchanged without samples. Also returns what it
/// holds of each sample piece it meets, in canonical coordinates (none without samples).
fn fit_canonical(
    ctx: &Context,
    (lin, e): (DMat2, DVec2),
    poly: Vec<DVec2>,
) -> (Vec<DVec2>, Vec<Vec<DVec2>>) {
    if ctx.samples.is_none() {
        return (poly, Vec::new());
    }
    let inv = lin.inverse();
    let light: Vec<DVec2> = poly.iter().map(|q| e + inv * *q).collect();
    let (fitted, parts) = ctx.fit_parts(light, None);
    let canon = |p: &DVec2| lin * (*p - e);
    let parts = parts
        .iter()
        .map(|part| part.iter().map(canon).collect())
        .collect();
    (fitted.iter().map(canon).collect(), parts)
}

/// A split's warp and its analytic errors at unit resolution (along `t`, along `s`).
struct Warped {
    h: DMat3,
    alpha_k: f64,
    n: f64,
    unit_error: (f64, f64),
}

/// The canonical `x_c` of the far corners `a`, `b` seen from `e` (light plane): `a -> (x_a,
/// alpha)`, `b -> (x_b, alpha)` with `x_b - x_a = 2 alpha`; `x_c = 0` on the median or on the
/// altitude from `e`.
fn canonical_ends(frame: CanonicalFrame, alpha: f64, e: DVec2, a: DVec2, b: DVec2) -> (f64, f64) {
    match frame {
        CanonicalFrame::Median => (-alpha, alpha),
        CanonicalFrame::Altitude => {
            // x_c = 0 on the altitude from e: its foot f on ab.
            let along = (b - a).normalize();
            let foot = a + along * (e - a).dot(along);
            let l = 0.5 * (b - a).length();
            (
                alpha * (a - foot).dot(along) / l,
                alpha * (b - foot).dot(along) / l,
            )
        }
    }
}

/// The face's splits over the depths `z_c` its receivers span (below 1 it is the tip, see
/// above), so no atlas space goes to depths where the face holds nothing: the tip's near end
/// and the `k + 1` split depths, geometric in `z_c`.
fn split_depths(wedge: &[DVec2], alpha: f64, k: u32) -> (f64, Vec<f64>) {
    let (z_min, z_max) = wedge
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), q| {
            (lo.min(q.y), hi.max(q.y))
        });
    let z_lo = z_min.clamp(0.0, 1.0);
    let z_start = z_min.clamp(1.0, alpha);
    let z_end = (z_max * (1.0 + FIT_PAD))
        .min(alpha)
        .max(z_start * (1.0 + 1e-6));
    let splits = (0..=k)
        .map(|i| z_start * (z_end / z_start).powf(f64::from(i) / f64::from(k)))
        .collect();
    (z_lo, splits)
}

/// The plane with normal `n` through `p0`, turned so that `inside` lies on its positive side.
fn orient_plane(n: DVec3, p0: DVec3, inside: DVec3) -> DVec4 {
    let pl = plane_through(n, p0);
    if pl.truncate().dot(inside) + pl.w < 0.0 {
        -pl
    } else {
        pl
    }
}

/// The atlas rectangles of the face subdivisions: the paper's layout (a column per pair of
/// opposite faces, `columns[0]` bottom/top and `columns[1]` left/right), or the packing where
/// that is asked for and predicts a lower maximum (see [`layout::pack`]).
fn lay_out(ctx: &Context, columns: [Vec<Draft>; 2]) -> (Vec<Draft>, Vec<AtlasRect>) {
    let columns: Vec<Vec<Draft>> = columns.into_iter().filter(|c| !c.is_empty()).collect();
    let unit = |dr: &Draft| dr.unit_error.unwrap_or((1.0, 1.0));
    let widths: Vec<f64> = columns
        .iter()
        .map(|c| c.iter().map(|dr| unit(dr).0).fold(0.0, f64::max))
        .collect();
    let heights: Vec<Vec<f64>> = columns
        .iter()
        .map(|c| c.iter().map(|dr| unit(dr).1).collect())
        .collect();
    let paper = layout::columns(
        ctx.settings.atlas_size,
        ctx.settings.gutter,
        &widths,
        &heights,
    );
    let mut drafts: Vec<Draft> = columns.into_iter().flatten().collect();
    let paper: Vec<AtlasRect> = paper.into_iter().flatten().collect();
    let demands: Vec<(f64, f64)> = drafts.iter().map(unit).collect();
    let worst = |placed: &mut dyn Iterator<Item = (AtlasRect, bool)>| {
        placed
            .zip(&demands)
            .map(|((r, t), d)| layout::rect_error(*d, &r, t))
            .fold(0.0, f64::max)
    };
    let paper_worst = worst(&mut paper.iter().map(|r| (*r, false)));
    let packed = ctx
        .settings
        .packed_layout
        .then(|| ctx.pack(&demands))
        .flatten()
        .filter(|p| worst(&mut p.iter().copied()) < paper_worst);
    let rects = match packed {
        Some(p) => p
            .into_iter()
            .zip(drafts.iter_mut())
            .map(|((rect, transposed), dr)| {
                dr.transposed = transposed;
                rect
            })
            .collect(),
        None => paper,
    };
    (drafts, rects)
}
