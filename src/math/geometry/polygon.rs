//! Small exact-enough geometry: convex polygons in the light plane.

use glam::DVec2;

/// 2D cross product (z of the 3D cross product).
pub fn cross2(a: DVec2, b: DVec2) -> f64 {
    a.x * b.y - a.y * b.x
}

/// Convex hull, counter-clockwise, without collinear points (Andrew's monotone chain). Many
/// points (the pixel pieces a region holds) are first thinned by Akl and Toussaint's
/// heuristic: a point strictly inside the quadrilateral of the leftmost, lowest, rightmost and
/// highest points is no hull vertex (kept where it is within rounding of an edge).
pub fn convex_hull(points: &[DVec2]) -> Vec<DVec2> {
    convex_hull_of(points.to_vec())
}

/// [`convex_hull`] of points the caller no longer needs (sorted and thinned in place).
pub fn convex_hull_of(mut pts: Vec<DVec2>) -> Vec<DVec2> {
    pts.retain(|p| p.is_finite());
    if pts.len() > 16 {
        thin_interior(&mut pts);
    }
    pts.sort_unstable_by(|a, b| a.x.total_cmp(&b.x).then(a.y.total_cmp(&b.y)));
    // Points a rounding error apart are one: the direction between them is noise, and the
    // chain's turn test through it could keep a point inside the hull (a dent).
    let span = pts.iter().fold(0.0f64, |m, p| m.max(p.abs().max_element()));
    let eps = 1e-12 * span;
    pts.dedup_by(|p, kept| (*p - *kept).abs().max_element() <= eps);
    if pts.len() < 3 {
        return pts;
    }
    let mut hull: Vec<DVec2> = Vec::with_capacity(pts.len() + 1);
    // The lower chain left to right, then the upper one back.
    chain(&mut hull, pts.iter());
    chain(&mut hull, pts.iter().rev());
    drop_reflex(&mut hull);
    hull
}

/// One of the monotone chain's two passes: appends the chain of `points` to `hull`, without
/// its last point (the next pass's first).
fn chain<'a>(hull: &mut Vec<DVec2>, points: impl Iterator<Item = &'a DVec2>) {
    let start = hull.len();
    for &p in points {
        while hull.len() >= start + 2 {
            let a = hull[hull.len() - 2];
            let b = hull[hull.len() - 1];
            if cross2(b - a, p - a) <= 0.0 {
                hull.pop();
            } else {
                break;
            }
        }
        hull.push(p);
    }
    hull.pop();
}

/// Removes the vertices where a polygon meant to be convex (counter-clockwise) turns right or
/// runs straight on: rounding in the chain's turn tests, where near-duplicate points remain.
fn drop_reflex(hull: &mut Vec<DVec2>) {
    let mut i = 0;
    while hull.len() > 3 && i < hull.len() {
        let n = hull.len();
        let (a, b, c) = (hull[(i + n - 1) % n], hull[i], hull[(i + 1) % n]);
        if cross2(b - a, c - b) <= 0.0 {
            hull.remove(i);
            i = i.saturating_sub(1);
        } else {
            i += 1;
        }
    }
}

/// Drops the points strictly inside the quadrilateral of the extreme points along x and y
/// (counter-clockwise: leftmost, lowest, rightmost, highest), by a margin of rounding.
fn thin_interior(pts: &mut Vec<DVec2>) {
    // The four extremes in one pass, the first of equals kept.
    let Some(&first) = pts.first() else { return };
    let mut quad = [first; 4];
    for &p in &pts[1..] {
        if p.x < quad[0].x {
            quad[0] = p;
        }
        if p.y < quad[1].y {
            quad[1] = p;
        }
        if p.x > quad[2].x {
            quad[2] = p;
        }
        if p.y > quad[3].y {
            quad[3] = p;
        }
    }
    let scale = (quad[2].x - quad[0].x).max(quad[3].y - quad[1].y);
    if !(scale > 0.0 && scale.is_finite()) {
        return;
    }
    let margin = 1e-9 * scale * scale;
    let inside =
        |p: DVec2| (0..4).all(|i| cross2(quad[(i + 1) % 4] - quad[i], p - quad[i]) > margin);
    pts.retain(|&p| !inside(p));
}

/// Signed area of a polygon (positive when counter-clockwise).
pub fn polygon_area(poly: &[DVec2]) -> f64 {
    let n = poly.len();
    (0..n)
        .map(|i| cross2(poly[i], poly[(i + 1) % n]))
        .sum::<f64>()
        * 0.5
}

/// Keeps the part of a convex polygon where `dot(normal, p) + offset >= 0` (Sutherland-Hodgman).
pub fn clip_polygon(poly: &[DVec2], normal: DVec2, offset: f64) -> Vec<DVec2> {
    let mut out = Vec::with_capacity(poly.len() + 1);
    clip_polygon_into(poly, normal, offset, &mut out);
    out
}

/// [`clip_polygon`], appending the clipped polygon's vertices to `out`.
pub fn clip_polygon_into(poly: &[DVec2], normal: DVec2, offset: f64, out: &mut Vec<DVec2>) {
    let n = poly.len();
    for i in 0..n {
        let a = poly[i];
        let b = poly[(i + 1) % n];
        let da = normal.dot(a) + offset;
        let db = normal.dot(b) + offset;
        if da >= 0.0 {
            out.push(a);
        }
        if (da >= 0.0) != (db >= 0.0) {
            let t = da / (da - db);
            out.push(a + (b - a) * t);
        }
    }
}

/// Whether the convex polygon `poly` (any orientation) holds `q`, within `tol` of its edges.
pub fn contains(poly: &[DVec2], q: DVec2, tol: f64) -> bool {
    if poly.len() < 3 {
        return false;
    }
    let orient = polygon_area(poly).signum();
    let extent = poly
        .iter()
        .map(|p| (*p - poly[0]).length())
        .fold(0.0, f64::max);
    (0..poly.len()).all(|k| {
        let (a, b) = (poly[k], poly[(k + 1) % poly.len()]);
        let e = b - a;
        // An edge a rounding error long has no direction to test against.
        e.length() <= 1e-7 * extent || orient * cross2(e, q - a) >= -tol * e.length()
    })
}

/// Whether two convex polygons (any orientation) overlap, by the separating axis theorem.
/// Touching counts as overlapping.
pub fn convex_polygons_overlap(a: &[DVec2], b: &[DVec2]) -> bool {
    if a.is_empty() || b.is_empty() {
        return false;
    }
    for poly in [a, b] {
        let n = poly.len();
        for i in 0..n {
            let edge = poly[(i + 1) % n] - poly[i];
            let axis = DVec2::new(-edge.y, edge.x);
            if axis.length_squared() == 0.0 {
                continue;
            }
            let range = |p: &[DVec2]| {
                p.iter()
                    .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), q| {
                        let d = axis.dot(*q);
                        (lo.min(d), hi.max(d))
                    })
            };
            let (alo, ahi) = range(a);
            let (blo, bhi) = range(b);
            if ahi < blo || bhi < alo {
                return false;
            }
        }
    }
    true
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn thinned_hull_holds_every_point() {
        // Random clouds, and points on a turned square's edges (collinear runs): the hull with
        // the interior thinned holds every point, its vertices are points given, and the
        // thinning keeps every hull vertex.
        let mut seed = 7u64;
        let mut rnd = || {
            seed = seed
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            (seed >> 11) as f64 / (1u64 << 53) as f64
        };
        let (c, s) = (0.3f64.cos(), 0.3f64.sin());
        let mut removed = (0, 0);
        for case in 0..200 {
            let pts: Vec<DVec2> = (0..17 + case % 60)
                .map(|_| {
                    if case % 3 == 0 {
                        let (t, f) = (rnd() * 4.0, rnd());
                        let q = match t as u32 {
                            0 => DVec2::new(f, 0.0),
                            1 => DVec2::new(1.0, f),
                            2 => DVec2::new(1.0 - f, 1.0),
                            _ => DVec2::new(0.0, 1.0 - f),
                        };
                        DVec2::new(q.x * c - q.y * s, q.x * s + q.y * c)
                    } else {
                        DVec2::new(rnd() * 100.0 - 50.0, rnd() * 3.0)
                    }
                })
                .collect();
            let hull = convex_hull(&pts);
            assert!(hull.len() >= 3, "case {case}");
            for p in &pts {
                for i in 0..hull.len() {
                    let (a, b) = (hull[i], hull[(i + 1) % hull.len()]);
                    assert!(cross2(b - a, *p - a) >= -1e-12, "case {case}: {p} outside");
                }
            }
            let mut thinned = pts.clone();
            thin_interior(&mut thinned);
            for v in &hull {
                assert!(pts.contains(v) && thinned.contains(v), "case {case}: {v}");
            }
            if case % 3 != 0 {
                removed.0 += pts.len() - thinned.len();
                removed.1 += pts.len();
            }
        }
        // The heuristic pays: a good share of the random clouds is thinned away.
        assert!(removed.0 * 5 > removed.1, "{removed:?}");
    }

    #[test]
    fn near_duplicate_points_make_no_dent() {
        // The receivers of a random frame of the coverage test, in the light plane: two of them
        // 1.4e-12 apart, inside the hull, were kept as a reflex pair, and a receiver 116 units
        // inside the true hull fell outside it.
        let pts: Vec<DVec2> = [
            (-17032.450313168592, 11622.635920487219),
            (-303.5944696648936, 547.4945925457032),
            (-303.59446966489224, 547.4945925457032),
            (-15327.680380675924, -1810.8971437446453),
            (-1148.323132504249, -140.32466299737467),
            (11709.318607016798, 15075.926347817012),
            (1743.0880269343825, 2193.837974330793),
            (-631.7767996203393, 881.3756686676932),
            (-12071.29990687396, 15747.435522105434),
            (-303.59446966489344, 547.4945925457022),
            (-461.7361038786197, 419.0998141889787),
            (-303.5944696648954, 547.4945925457006),
            (-3692.162921789557, -2313.8210466402174),
            (11291.733107398404, 9851.564869302167),
            (840.4124869619463, 26133.56638628424),
            (-17032.450313168585, 11622.635920487224),
            (-22045.086285751484, 7620.890746360377),
            (-17032.450313168596, 11622.635920487215),
            (-5692.05390610984, -2464.3334144685687),
            (-17032.45031316859, 11622.635920487213),
        ]
        .map(|(x, y)| DVec2::new(x, y))
        .to_vec();
        let hull = convex_hull(&pts);
        let n = hull.len();
        for i in 0..n {
            let (a, b, c) = (hull[i], hull[(i + 1) % n], hull[(i + 2) % n]);
            assert!(cross2(b - a, c - b) > 0.0, "reflex at {b}: {hull:?}");
        }
        let q = DVec2::new(7627.629241752368, 7092.285624256012);
        assert!(contains(&hull, q, 0.0), "{q} outside {hull:?}");
        assert_eq!(n, 8, "{hull:?}");
    }

    #[test]
    fn hull_of_square_with_inner_points() {
        let pts = [
            DVec2::new(0.0, 0.0),
            DVec2::new(1.0, 0.0),
            DVec2::new(1.0, 1.0),
            DVec2::new(0.0, 1.0),
            DVec2::new(0.5, 0.5),
            DVec2::new(0.5, 0.0),
        ];
        let h = convex_hull(&pts);
        assert_eq!(h.len(), 4);
        assert!((polygon_area(&h) - 1.0).abs() < 1e-12);
    }

    #[test]
    fn clip_halves_a_square() {
        let sq = [
            DVec2::new(0.0, 0.0),
            DVec2::new(1.0, 0.0),
            DVec2::new(1.0, 1.0),
            DVec2::new(0.0, 1.0),
        ];
        let c = clip_polygon(&sq, DVec2::new(1.0, 0.0), -0.5);
        assert!((polygon_area(&c) - 0.5).abs() < 1e-12);
    }

    #[test]
    fn sat_separates_and_touches() {
        let a = [DVec2::ZERO, DVec2::X, DVec2::Y];
        let b: Vec<DVec2> = a.iter().map(|p| *p + DVec2::new(2.0, 0.0)).collect();
        assert!(!convex_polygons_overlap(&a, &b));
        let c: Vec<DVec2> = a.iter().map(|p| *p + DVec2::new(0.5, 0.0)).collect();
        assert!(convex_polygons_overlap(&a, &c));
    }
}
