//! Plans fitted to the pixels they serve (`--fit samples`, sample distribution shadow maps,
//! Lauritzen, Salvi and Lefohn 2010, for every method).
//!
//! A first plan is drawn; a reduction over the frame's visible pixels (on the GPU,
//! `wgsl/sample_bounds.wgsl`; on the CPU, [`boxes_from_points`], the reference it is tested
//! against) gives, for each of its subdivisions, the [`SampleBox`] of the pixels that select it:
//! the range of their atlas texel coordinates in that subdivision's own warp, of their light
//! depth and of their view depth. Each box becomes a [`Piece`]: the subdivision's light-plane
//! region cut to the part that its texel box covers. A texel coordinate of a subdivision is a
//! projective function of the light-plane point (`X / W` with `X`, `W` affine in it: the clip
//! matrix does not depend on light depth), so `x >= x_lo` is the half-plane `X - x_lo W >= 0`,
//! and the piece is the region clipped by four half-planes: convex, and holding every pixel of
//! the box. The pieces together hold every visible pixel.
//!
//! The second plan is built on the pieces ([`crate::math::build_plan_samples`]): near and far
//! fitted to their view-depth range, and every region a method makes (a single map's receiver
//! hull, a cascade's slab, an SSM face's wedge and each of its splits) replaced by the convex
//! hull of its intersection with the pieces (those whose view-depth range meets a slab's, for
//! the z-partitioned methods). A pixel lies in a piece and in the region that selects it, so in
//! their intersection, so in the hull: every pixel is still covered, whatever structure the
//! second plan chooses (its `k`, its SSM splits, which the pieces move to where the pixels
//! are). The warps, rectangles and atlas shares then follow the pixels: an SSM split's warp
//! spans the view depths of its pixels, not of its face, and its share the error they need.
//! The predicted maxima are taken over the fitted regions only.

use glam::{DVec2, DVec3};

use crate::math::geometry::polygon;
use crate::math::geometry::view::Camera;
use crate::math::plan::output::ShadowPlan;

/// The pixels of one subdivision of a drawn plan: what the reduction gives.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SampleBox {
    /// Smallest atlas texel coordinates (x right, y down) of the pixels, in the subdivision's
    /// own warp.
    pub texel_lo: DVec2,
    /// Largest texel coordinates.
    pub texel_hi: DVec2,
    /// Smallest and largest light depth (`dot(d, p)`, world units).
    pub light_depth: (f64, f64),
    /// Smallest and largest view depth.
    pub view_depth: (f64, f64),
    /// Pixels counted.
    pub pixels: u64,
}

impl SampleBox {
    /// The box of one point.
    pub fn of_point(texel: DVec2, light_depth: f64, view_depth: f64) -> Self {
        Self {
            texel_lo: texel,
            texel_hi: texel,
            light_depth: (light_depth, light_depth),
            view_depth: (view_depth, view_depth),
            pixels: 1,
        }
    }

    /// The smallest box holding both.
    pub fn union(self, o: Self) -> Self {
        Self {
            texel_lo: self.texel_lo.min(o.texel_lo),
            texel_hi: self.texel_hi.max(o.texel_hi),
            light_depth: (
                self.light_depth.0.min(o.light_depth.0),
                self.light_depth.1.max(o.light_depth.1),
            ),
            view_depth: (
                self.view_depth.0.min(o.view_depth.0),
                self.view_depth.1.max(o.view_depth.1),
            ),
            pixels: self.pixels + o.pixels,
        }
    }

    /// Whether every figure is finite and ordered.
    pub fn is_sound(&self) -> bool {
        let ordered = |a: f64, b: f64| a.is_finite() && b.is_finite() && a <= b;
        ordered(self.texel_lo.x, self.texel_hi.x)
            && ordered(self.texel_lo.y, self.texel_hi.y)
            && ordered(self.light_depth.0, self.light_depth.1)
            && ordered(self.view_depth.0, self.view_depth.1)
            && self.view_depth.0 > 0.0
    }
}

/// How far a point may lie outside a subdivision's selection planes and still be counted in
/// it, relative to its distance from the eye: the reduction runs in f32 on positions rebuilt
/// from the depth buffer, the main pass selects on interpolated ones, so a pixel on a seam is
/// counted on both sides.
pub const SELECT_TOLERANCE: f64 = 1e-5;

/// Texels added around each box before it cuts its region: the f32 texel coordinates of the
/// reduction, and the lookup's offsets (normal offset, slope bias) of about a texel.
pub const BOX_PAD_TEXELS: f64 = 1.0;

/// The CPU reduction of world points (the visible pixels' surface points) over `plan`'s
/// subdivisions, by the rule of the GPU's: a point counts in every subdivision whose smallest
/// selection-plane value is at least `-SELECT_TOLERANCE` times its distance from the eye, and
/// in the plan's fallback where it takes the fallback ([`ShadowPlan::select`]: the fallback's
/// piece is the whole receivers' hull cut to its box, so the pixels no fitted region held come
/// back into the samples). `None` for a subdivision no point selects.
pub fn boxes_from_points(
    plan: &ShadowPlan,
    eye: DVec3,
    forward: DVec3,
    points: &[DVec3],
) -> Vec<Option<SampleBox>> {
    let mut boxes: Vec<Option<SampleBox>> = vec![None; plan.subdivisions.len()];
    let d = plan.light_dir;
    for &p in points {
        let tol = SELECT_TOLERANCE * (p - eye).length();
        for (i, s) in plan.subdivisions.iter().enumerate() {
            let c = s.clip_from_world * p.extend(1.0);
            if c.w.is_nan() || c.w <= 0.0 {
                continue;
            }
            let held = crate::math::plan::output::selection_score(s, p) >= -tol;
            if !(held || plan.fallback == Some(i) && plan.select(p) == Some(i)) {
                continue;
            }
            let (texel, _) = plan.atlas_coords(i, p);
            let b = SampleBox::of_point(texel, d.dot(p), forward.dot(p - eye));
            boxes[i] = Some(boxes[i].map_or(b, |a| a.union(b)));
        }
    }
    boxes
}

/// One convex light-plane polygon holding visible pixels, with the ranges of their depths.
#[derive(Clone, Debug, PartialEq)]
pub struct Piece {
    /// Light-plane coordinates in the basis of [`Samples`].
    pub polygon: Vec<DVec2>,
    /// View depth range of its pixels.
    pub view_depth: (f64, f64),
    /// Light depth range of its pixels (along [`Samples::d`]): with the polygon, a prism that
    /// holds them, which another light's plane sees as the hull of its corners.
    pub light_depth: (f64, f64),
}

/// The visible pixels of a frame as convex pieces of the light plane (see the module docs).
#[derive(Clone, Debug, PartialEq)]
pub struct Samples {
    /// First light-plane axis of the pieces' coordinates (a world direction).
    pub u: DVec3,
    /// Second light-plane axis.
    pub v: DVec3,
    /// The light direction.
    pub d: DVec3,
    /// The pieces.
    pub pieces: Vec<Piece>,
}

impl Samples {
    /// The pieces of `plan`'s subdivisions cut to their `boxes` (one per subdivision, `None`
    /// where no pixel selected it; unsound boxes are dropped), each widened by
    /// [`BOX_PAD_TEXELS`].
    pub fn from_boxes(plan: &ShadowPlan, boxes: &[Option<SampleBox>]) -> Self {
        let rows = plan.light_from_world;
        let (u, v, d) = (
            rows.row(0).truncate(),
            rows.row(1).truncate(),
            rows.row(2).truncate(),
        );
        let r = plan.atlas_size;
        let mut pieces = Vec::new();
        for (s, b) in plan.subdivisions.iter().zip(boxes) {
            let Some(b) = b.filter(SampleBox::is_sound) else {
                continue;
            };
            let pad = DVec2::splat(BOX_PAD_TEXELS);
            let (lo, hi) = (b.texel_lo - pad, b.texel_hi + pad);
            let poly = cut_to_texels(s, r, (u, v), (lo, hi), &s.ls_region);
            if poly.len() >= 3 {
                pieces.push(Piece {
                    polygon: poly,
                    view_depth: b.view_depth,
                    light_depth: b.light_depth,
                });
            }
        }
        Self { u, v, d, pieces }
    }

    /// The pieces in another light-plane basis.
    ///
    /// For another light direction each piece is the prism of its polygon over its light
    /// depth range, which holds its pixels; the new light plane sees the prism as the convex
    /// hull of its corners, so that hull holds the pixels' new projections (no widening needed:
    /// the pixels are the same).
    pub fn in_basis(&self, u: DVec3, v: DVec3, d: DVec3) -> Vec<Piece> {
        let same = self.d.dot(d) >= 1.0 - 1e-12;
        let world = |q: DVec2, w: f64| self.u * q.x + self.v * q.y + self.d * w;
        self.pieces
            .iter()
            .map(|p| {
                let depths: &[f64] = if same {
                    &[0.0]
                } else {
                    &[p.light_depth.0, p.light_depth.1]
                };
                let corners: Vec<DVec3> = p
                    .polygon
                    .iter()
                    .flat_map(|q| depths.iter().map(move |&w| world(*q, w)))
                    .collect();
                let projected: Vec<DVec2> = corners
                    .iter()
                    .map(|c| DVec2::new(c.dot(u), c.dot(v)))
                    .collect();
                let (lo, hi) = corners
                    .iter()
                    .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), c| {
                        (a.min(c.dot(d)), b.max(c.dot(d)))
                    });
                Piece {
                    polygon: if same {
                        projected
                    } else {
                        polygon::convex_hull(&projected)
                    },
                    view_depth: p.view_depth,
                    light_depth: if same { p.light_depth } else { (lo, hi) },
                }
            })
            .filter(|p| p.polygon.len() >= 3 && p.light_depth.0.is_finite())
            .collect()
    }

    /// The smallest and largest view depth of any piece (`None` without pieces).
    pub fn view_depth(&self) -> Option<(f64, f64)> {
        let (lo, hi) = self
            .pieces
            .iter()
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), p| {
                (lo.min(p.view_depth.0), hi.max(p.view_depth.1))
            });
        (lo.is_finite() && hi.is_finite() && lo > 0.0 && lo <= hi).then_some((lo, hi))
    }

    /// Every piece grown by `margin` (world units) in the light plane and by `depth_margin`
    /// (relative) in view depth: samples of an earlier frame for a camera that has moved since
    /// (see [`widening`]).
    pub fn widened(&self, margin: f64, depth_margin: f64) -> Self {
        let pieces = self
            .pieces
            .iter()
            .map(|p| {
                let grown: Vec<DVec2> = p
                    .polygon
                    .iter()
                    .flat_map(|q| {
                        [(-1.0, -1.0), (-1.0, 1.0), (1.0, -1.0), (1.0, 1.0)]
                            .map(|(a, b)| *q + DVec2::new(a, b) * margin)
                    })
                    .collect();
                Piece {
                    polygon: polygon::convex_hull(&grown),
                    view_depth: (
                        p.view_depth.0 * (1.0 - depth_margin),
                        p.view_depth.1 * (1.0 + depth_margin),
                    ),
                    light_depth: (p.light_depth.0 - margin, p.light_depth.1 + margin),
                }
            })
            .collect();
        Self {
            pieces,
            ..self.clone()
        }
    }
}

/// The part of the light-plane polygon `poly` that subdivision `s` maps into the texel box
/// `lo..hi` of an atlas of side `atlas`, for the light-plane axes `(u, v)`. A texel coordinate
/// is `X / W` with the clip rows `X`, `W` affine in the light-plane point (light depth does not
/// enter them), so each side of the box is a half-plane: texel x >= lo is `X - (2 lo / R - 1) W
/// >= 0`, texel y >= lo (y down) is `(1 - 2 lo / R) W - Y >= 0`.
pub(crate) fn cut_to_texels(
    s: &crate::math::plan::output::Subdivision,
    atlas: u32,
    (u, v): (DVec3, DVec3),
    (lo, hi): (DVec2, DVec2),
    poly: &[DVec2],
) -> Vec<DVec2> {
    let r = f64::from(atlas);
    let m = s.clip_from_world;
    let affine = |k: usize| {
        let row = m.row(k);
        (
            DVec2::new(row.truncate().dot(u), row.truncate().dot(v)),
            row.w,
        )
    };
    let ((ax, ox), (ay, oy), (aw, ow)) = (affine(0), affine(1), affine(3));
    let ndc_x = |t: f64| 2.0 * t / r - 1.0;
    let ndc_y = |t: f64| 1.0 - 2.0 * t / r;
    let (x_lo, x_hi) = (ndc_x(lo.x), ndc_x(hi.x));
    let (y_hi, y_lo) = (ndc_y(lo.y), ndc_y(hi.y));
    let halfplanes = [
        (ax - aw * x_lo, ox - ow * x_lo),
        (aw * x_hi - ax, ow * x_hi - ox),
        (aw * y_hi - ay, ow * y_hi - oy),
        (ay - aw * y_lo, oy - ow * y_lo),
    ];
    let mut out = poly.to_vec();
    for (n, o) in halfplanes {
        out = polygon::clip_polygon(&out, n, o);
    }
    out
}

/// Relative tolerance of the view-depth overlaps of pieces and slabs.
pub const DEPTH_TOLERANCE: f64 = 1e-9;

/// The convex hull of what `pieces` hold of the convex polygon `region` (only the pieces
/// whose view-depth range meets `depths`, where given): the fitted region. Empty when no piece
/// meets it.
pub fn fit_region(pieces: &[Piece], region: &[DVec2], depths: Option<(f64, f64)>) -> Vec<DVec2> {
    fit_region_parts(pieces, region, depths).0
}

/// [`fit_region`], and what the region holds of each piece it meets: a region inside this one
/// holds of the pieces only what it holds of those parts.
pub(crate) fn fit_region_parts(
    pieces: &[Piece],
    region: &[DVec2],
    depths: Option<(f64, f64)>,
) -> (Vec<DVec2>, Vec<Vec<DVec2>>) {
    let parts = clip_pieces(pieces, region, depths);
    (hull_of(parts.iter().map(Vec::as_slice)), parts)
}

/// The convex hull of polygons' vertices (empty for fewer than three).
pub(crate) fn hull_of<'a>(polygons: impl Iterator<Item = &'a [DVec2]> + Clone) -> Vec<DVec2> {
    let mut points = Vec::with_capacity(polygons.clone().map(<[DVec2]>::len).sum());
    for p in polygons {
        points.extend_from_slice(p);
    }
    if points.len() < 3 {
        return Vec::new();
    }
    polygon::convex_hull_of(points)
}

/// What the convex polygon `region` holds of each piece whose view depths meet `depths` (where
/// given), for the pieces it meets.
fn clip_pieces(pieces: &[Piece], region: &[DVec2], depths: Option<(f64, f64)>) -> Vec<Vec<DVec2>> {
    let mut met = Vec::new();
    if region.len() < 3 {
        return met;
    }
    let orient = polygon::polygon_area(region).signum();
    // Edges a rounding error long (clipping leaves near-duplicate vertices) have a direction
    // of noise: cutting along them could cut away half a piece. Leaving an edge out of a
    // convex polygon's half-planes only enlarges it, so they are skipped.
    let extent = region
        .iter()
        .map(|q| (*q - region[0]).length())
        .fold(0.0, f64::max);
    let (lo, hi) = bounding_box(region);
    for p in pieces {
        // Most pieces lie apart from the region: their boxes tell.
        let (plo, phi) = bounding_box(&p.polygon);
        if plo.x > hi.x || plo.y > hi.y || phi.x < lo.x || phi.y < lo.y {
            continue;
        }
        // Within rounding: a pixel on the far plane is a rounding error beyond it.
        if let Some((z0, z1)) = depths
            && (p.view_depth.1 < z0 * (1.0 - DEPTH_TOLERANCE)
                || p.view_depth.0 > z1 * (1.0 + DEPTH_TOLERANCE))
        {
            continue;
        }
        let mut poly = p.polygon.clone();
        for i in 0..region.len() {
            let (a, b) = (region[i], region[(i + 1) % region.len()]);
            // Inside is to the left of a -> b for a counter-clockwise region.
            let e = (b - a) * orient;
            if e.length() <= 1e-7 * extent {
                continue;
            }
            let n = DVec2::new(-e.y, e.x);
            poly = clip_if_cut(poly, n, -n.dot(a));
            if poly.is_empty() {
                break;
            }
        }
        if !poly.is_empty() {
            met.push(poly);
        }
    }
    met
}

/// `poly` clipped to `dot(n, q) + o >= 0`, without a copy where the half-plane holds all of it
/// or none (most pieces lie wholly inside or outside each half-plane).
pub(crate) fn clip_if_cut(poly: Vec<DVec2>, n: DVec2, o: f64) -> Vec<DVec2> {
    let (lo, hi) = poly
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), q| {
            let v = n.dot(*q) + o;
            (lo.min(v), hi.max(v))
        });
    if lo >= 0.0 {
        poly
    } else if hi < 0.0 {
        Vec::new()
    } else {
        polygon::clip_polygon(&poly, n, o)
    }
}

/// The smallest and largest coordinates of a polygon's vertices.
fn bounding_box(poly: &[DVec2]) -> (DVec2, DVec2) {
    poly.iter().fold(
        (DVec2::splat(f64::INFINITY), DVec2::splat(f64::NEG_INFINITY)),
        |(lo, hi), q| (lo.min(*q), hi.max(*q)),
    )
}

/// The samples of a frame seen from `before` for a frame seen from `now`: widened by the
/// motion ([`widening`]), and whether the camera moved (a plan fitted to them then wants the
/// fallback map: new pixels may lie outside them); `None` where they hold no pixel or the lens
/// (field of view, aspect) changed, for which the motion says nothing. A light that turned
/// needs nothing more: the plan sees each piece's prism from the new light
/// ([`Samples::in_basis`]).
pub fn for_camera(samples: &Samples, before: &Camera, now: &Camera) -> Option<(Samples, bool)> {
    if samples.pieces.is_empty() || before.fov_y != now.fov_y || before.aspect != now.aspect {
        return None;
    }
    let depths = samples.view_depth()?;
    let (margin, depth_margin) = widening(
        (before.position, before.forward),
        (now.position, now.forward),
        depths,
    );
    let moved = margin > 0.0 || depth_margin > 0.0;
    Some((samples.widened(margin, depth_margin), moved))
}

/// [`for_camera`] for the frame after `now` as well: a paged plan is drawn a frame after it is
/// marked (`crate::math::pages`), so its samples are widened for the camera's motion over two
/// frames, `now`'s continued at the same velocity (position and view direction).
pub fn for_camera_ahead(
    samples: &Samples,
    before: &Camera,
    now: &Camera,
) -> Option<(Samples, bool)> {
    let ahead = Camera {
        position: now.position * 2.0 - before.position,
        forward: (now.forward * 2.0 - before.forward)
            .try_normalize()
            .unwrap_or(now.forward),
        ..*now
    };
    for_camera(samples, before, &ahead)
}

/// Of `points` (a frame's pixels' surface points), the fractions that `plan` leaves uncovered
/// (no subdivision selects it, or the one that does maps it more than `tol_texels` outside its
/// rectangle, where the lookup would read another subdivision's texels) and that take its
/// fallback map (0 without one), in one pass.
pub fn coverage_fractions(plan: &ShadowPlan, points: &[DVec3], tol_texels: f64) -> (f64, f64) {
    if points.is_empty() {
        return (0.0, 0.0);
    }
    let (mut bad, mut fell_back) = (0usize, 0usize);
    for p in points {
        let i = plan.select(*p);
        bad += usize::from(i.is_none_or(|i| !plan.maps_inside(i, *p, tol_texels)));
        fell_back += usize::from(i.is_some() && i == plan.fallback);
    }
    let n = points.len() as f64;
    (bad as f64 / n, fell_back as f64 / n)
}

/// Whether a plan fitted to an earlier frame's samples may be drawn: a moving camera's plan
/// must have kept its fallback map (it cannot where the plan has 32 subdivisions or its
/// rectangles would lose a row, [`crate::math::build_plan_samples`]); else the caller draws the
/// plan fitted to the visible depth instead.
pub fn drawable(plan: &ShadowPlan, moved: bool) -> bool {
    !moved || plan.fallback.is_some()
}

/// How much to widen the samples of the frame before for a camera that moved from `before`
/// to `now` (position and forward): nothing for a camera that did not move (a static scene
/// shows the same pixels); else the eye's displacement plus the turn's sweep at the samples'
/// far depth plus 0.1% of it, and a relative depth margin of 10% plus the displacement over
/// the nearest depth. What this leaves uncovered along the motion bench's paths is measured
/// there.
pub fn widening(before: (DVec3, DVec3), now: (DVec3, DVec3), depths: (f64, f64)) -> (f64, f64) {
    let moved = (now.0 - before.0).length();
    let turn = before.1.angle_between(now.1);
    if moved == 0.0 && turn == 0.0 {
        return (0.0, 0.0);
    }
    let margin = moved + turn * depths.1 + 1e-3 * depths.1;
    let depth_margin = 0.1 + moved / depths.0.max(1e-12);
    (margin, depth_margin)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::math::{
        Aabb, Camera, Light, Method, MethodSettings, build_plan, build_plan_samples,
    };

    fn street() -> (Camera, Aabb, Light) {
        let cam = Camera::look_at(
            DVec3::new(0.0, 2.0, 0.0),
            DVec3::new(0.0, 1.5, -10.0),
            DVec3::Y,
        );
        let bounds = Aabb::new(DVec3::new(-60.0, -1.0, -420.0), DVec3::new(60.0, 25.0, 5.0));
        let light = Light::from_view_angle(&cam, 45f64.to_radians(), 0.3);
        (cam, bounds, light)
    }

    /// Points on the ground (y = 0) in a box of the view: a frame whose pixels are one patch.
    fn patch(cam: &Camera, x: (f64, f64), z: (f64, f64)) -> Vec<DVec3> {
        let mut pts = Vec::new();
        for i in 0..=20 {
            for j in 0..=20 {
                let p = DVec3::new(
                    x.0 + (x.1 - x.0) * f64::from(i) / 20.0,
                    0.0,
                    z.0 + (z.1 - z.0) * f64::from(j) / 20.0,
                );
                if cam.view_depth(p) > cam.near {
                    pts.push(p);
                }
            }
        }
        pts
    }

    #[test]
    fn a_frame_without_pixels_fits_no_subdivision() {
        let (cam, bounds, light) = street();
        let first =
            build_plan(&cam, &light, Some(&bounds), &MethodSettings::default()).expect("plan");
        let samples = Samples::from_boxes(&first, &vec![None; first.subdivisions.len()]);
        assert!(samples.pieces.is_empty() && samples.view_depth().is_none());
        let plan = build_plan_samples(
            &cam,
            &light,
            Some(&bounds),
            &samples,
            &MethodSettings::default(),
            false,
        )
        .expect("plan");
        assert!(plan.subdivisions.is_empty());
    }

    /// Pixels on one patch of ground far down the street: every method's fitted plan covers
    /// them and predicts a far lower maximum than the plan fitted to the frustum, since its
    /// texels go only where the patch is. (Not virtual shadow maps: their levels' m is set by
    /// the pixels' depths alone, and the fit moves only their pages.)
    #[test]
    fn pixels_in_one_patch_get_the_whole_atlas() {
        let (cam, bounds, light) = street();
        let pixels = patch(&cam, (-3.0, 3.0), (-60.0, -40.0));
        for method in Method::RECTANGLES {
            let settings = MethodSettings {
                method,
                ..Default::default()
            };
            let first = build_plan(&cam, &light, Some(&bounds), &settings).expect("plan");
            let boxes = boxes_from_points(&first, cam.position, cam.forward, &pixels);
            // Every pixel counted once at least (twice on a seam).
            let counted: u64 = boxes.iter().flatten().map(|b| b.pixels).sum();
            assert!(counted as usize >= pixels.len(), "{method:?}: {counted}");
            let samples = Samples::from_boxes(&first, &boxes);
            let (lo, hi) = samples.view_depth().expect("a range");
            assert!(lo > 35.0 && hi < 65.0, "{lo} {hi}");
            let plan = build_plan_samples(&cam, &light, Some(&bounds), &samples, &settings, false)
                .expect("plan");
            for p in &pixels {
                plan.check_point(*p, 500.0)
                    .unwrap_or_else(|e| panic!("{method:?}: {e}"));
            }
            assert!(
                plan.predicted_max_m < 0.25 * first.predicted_max_m,
                "{method:?}: fitted {} against {}",
                plan.predicted_max_m,
                first.predicted_max_m
            );
        }
    }

    #[test]
    fn widening_grows_with_the_motion() {
        let still = widening(
            (DVec3::ZERO, DVec3::NEG_Z),
            (DVec3::ZERO, DVec3::NEG_Z),
            (1.0, 100.0),
        );
        let moved = widening(
            (DVec3::ZERO, DVec3::NEG_Z),
            (DVec3::X, DVec3::NEG_Z),
            (1.0, 100.0),
        );
        let turned = widening(
            (DVec3::ZERO, DVec3::NEG_Z),
            (DVec3::ZERO, DVec3::new(0.01, 0.0, -1.0).normalize()),
            (1.0, 100.0),
        );
        assert_eq!(still, (0.0, 0.0));
        assert!((moved.0 - 1.1).abs() < 1e-12 && (moved.1 - 1.1).abs() < 1e-12);
        // A turn of 0.01 rad sweeps 1 unit at depth 100.
        assert!((turned.0 - 1.1).abs() < 1e-4, "{turned:?}");
    }
}
