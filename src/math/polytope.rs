//! Convex polyhedra cut by half-spaces: the receiver volume of one subdivision (the view
//! frustum between near and far, the scene bounds, the subdivision's selection half-spaces and
//! the prism over its light-plane region) as a list of faces, for [`super::maxima`], which
//! evaluates the error on its edges.
//!
//! A face is a convex polygon of world points, counter-clockwise seen from outside. Each cut
//! clips every face (Sutherland-Hodgman) and closes the hole with a cap: the cut points sorted
//! by angle around their centroid. A crossing point is computed from the edge's endpoints in a
//! fixed order, so the two faces that share an edge get the same point bit for bit, and
//! [`Polytope::edges`] can list each edge once.

use glam::DVec3;

/// A convex polyhedron as its faces (see the module docs). Empty when nothing is left.
#[derive(Clone, Debug, Default)]
pub(crate) struct Polytope {
    faces: Vec<Vec<DVec3>>,
}

/// Lexicographic order of points: fixes which endpoint a crossing is computed from.
fn before(a: DVec3, b: DVec3) -> bool {
    (a.x, a.y, a.z) < (b.x, b.y, b.z)
}

/// Where the segment `ab` crosses the plane, from the values `da`, `db` of opposite sign.
fn crossing(a: DVec3, b: DVec3, da: f64, db: f64) -> DVec3 {
    let (a, b, da, db) = if before(a, b) {
        (a, b, da, db)
    } else {
        (b, a, db, da)
    };
    a + (b - a) * (da / (da - db))
}

impl Polytope {
    /// The box `[min, max]`.
    #[cfg(test)]
    pub fn cuboid(min: DVec3, max: DVec3) -> Self {
        let c = |i: usize| {
            DVec3::new(
                if i & 1 == 0 { min.x } else { max.x },
                if i & 2 == 0 { min.y } else { max.y },
                if i & 4 == 0 { min.z } else { max.z },
            )
        };
        Self::hexahedron(std::array::from_fn(c))
    }

    /// The hexahedron with corners `c[i]` at bit positions `(x, y, z) = (i & 1, i & 2, i & 4)`
    /// of a (possibly skewed) box, as a frustum's corners are.
    pub fn hexahedron(c: [DVec3; 8]) -> Self {
        // Counter-clockwise from outside for a right-handed, positively oriented box.
        let quads = [
            [0, 4, 6, 2], // x = 0
            [1, 3, 7, 5], // x = 1
            [0, 1, 5, 4], // y = 0
            [2, 6, 7, 3], // y = 1
            [0, 2, 3, 1], // z = 0
            [4, 5, 7, 6], // z = 1
        ];
        let mut faces: Vec<Vec<DVec3>> = quads.iter().map(|q| q.map(|i| c[i]).to_vec()).collect();
        // A mirrored corner order (negative volume) turns every face inside out.
        let (x, y, z) = (c[1] - c[0], c[2] - c[0], c[4] - c[0]);
        if x.cross(y).dot(z) < 0.0 {
            for f in &mut faces {
                f.reverse();
            }
        }
        Self { faces }
    }

    #[cfg(test)]
    pub fn is_empty(&self) -> bool {
        self.faces.is_empty()
    }

    /// Keeps the part where `dot(n, p) + o >= -eps` (`n` need not be unit; `eps` is in the
    /// units of `dot(n, p) + o`).
    pub fn cut(&mut self, n: DVec3, o: f64, eps: f64) {
        let value = |p: DVec3| n.dot(p) + o;
        if self.faces.iter().flatten().all(|p| value(*p) >= -eps) {
            return;
        }
        let mut cap: Vec<DVec3> = Vec::new();
        let mut faces = Vec::with_capacity(self.faces.len() + 1);
        for face in &self.faces {
            let mut out = Vec::with_capacity(face.len() + 1);
            for (i, &a) in face.iter().enumerate() {
                let b = face[(i + 1) % face.len()];
                let (da, db) = (value(a), value(b));
                if da >= -eps {
                    out.push(a);
                    if da <= eps {
                        cap.push(a);
                    }
                }
                // A crossing where the edge runs from strictly inside to strictly outside (a
                // vertex within `eps` of the plane is its own crossing).
                if (da > eps && db < -eps) || (da < -eps && db > eps) {
                    let p = crossing(a, b, da, db);
                    out.push(p);
                    cap.push(p);
                }
            }
            if out.len() >= 3 {
                faces.push(out);
            }
        }
        if let Some(cap) = cap_face(cap, -n) {
            faces.push(cap);
        }
        self.faces = faces;
    }

    /// The vertices, each once.
    #[cfg(test)]
    pub fn vertices(&self) -> Vec<DVec3> {
        let mut out: Vec<DVec3> = Vec::new();
        for p in self.faces.iter().flatten() {
            if !out.contains(p) {
                out.push(*p);
            }
        }
        out
    }

    /// The edges, each once where its two faces share its endpoints exactly (otherwise twice,
    /// which costs an evaluation, not a wrong answer).
    pub fn edges(&self) -> Vec<(DVec3, DVec3)> {
        let mut out = Vec::new();
        for face in &self.faces {
            for (i, &a) in face.iter().enumerate() {
                let b = face[(i + 1) % face.len()];
                if a != b && before(a, b) {
                    out.push((a, b));
                }
            }
        }
        // The edges the other face lists as (b, a) with b before a were skipped there; an edge
        // whose faces disagree on its endpoints is listed from both sides.
        out
    }
}

/// The cap of a cut: `points` (on the plane, with repeats) sorted counter-clockwise seen along
/// `outward`; `None` where fewer than three distinct points are left (the plane only touched).
fn cap_face(mut points: Vec<DVec3>, outward: DVec3) -> Option<Vec<DVec3>> {
    points.dedup();
    let mut unique: Vec<DVec3> = Vec::with_capacity(points.len());
    for p in points {
        if !unique.contains(&p) {
            unique.push(p);
        }
    }
    if unique.len() < 3 {
        return None;
    }
    let centre = unique.iter().copied().sum::<DVec3>() / unique.len() as f64;
    let axis = outward.try_normalize()?;
    let e1 = axis.any_orthonormal_vector();
    let e2 = axis.cross(e1);
    let angle = |p: &DVec3| {
        let r = *p - centre;
        r.dot(e2).atan2(r.dot(e1))
    };
    unique.sort_by(|a, b| angle(a).total_cmp(&angle(b)));
    Some(unique)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn volume(p: &Polytope) -> f64 {
        // Divergence theorem over the faces, each fanned from its first vertex.
        let mut v = 0.0;
        for f in &p.faces {
            for i in 1..f.len() - 1 {
                v += f[0].dot(f[i].cross(f[i + 1])) / 6.0;
            }
        }
        v
    }

    #[test]
    fn a_unit_cube_cut_through_a_diagonal_plane_keeps_the_closed_form_volume() {
        let mut p = Polytope::cuboid(DVec3::ZERO, DVec3::ONE);
        assert!((volume(&p) - 1.0).abs() < 1e-12);
        // x + y + z <= 1: the corner tetrahedron, volume 1/6.
        p.cut(-DVec3::ONE, 1.0, 1e-12);
        assert!((volume(&p) - 1.0 / 6.0).abs() < 1e-12, "{}", volume(&p));
        assert_eq!(p.vertices().len(), 4);
        assert_eq!(p.edges().len(), 6);
    }

    #[test]
    fn cuts_that_miss_or_remove_everything() {
        let mut p = Polytope::cuboid(DVec3::ZERO, DVec3::ONE);
        p.cut(DVec3::X, 1.0, 1e-12);
        assert_eq!(p.vertices().len(), 8);
        assert_eq!(p.edges().len(), 12);
        p.cut(DVec3::X, -0.5, 1e-12);
        assert!((volume(&p) - 0.5).abs() < 1e-12);
        assert_eq!(p.edges().len(), 12);
        p.cut(-DVec3::X, -2.0, 1e-12);
        assert!(p.is_empty());
    }

    #[test]
    fn an_octahedron_from_six_cuts_of_a_cube_has_its_vertices_and_edges() {
        // |x| + |y| + |z| <= 1 inside the cube [-1, 1]^3: 6 vertices, 12 edges, volume 4/3.
        let mut p = Polytope::cuboid(DVec3::splat(-1.0), DVec3::ONE);
        for sx in [-1.0, 1.0] {
            for sy in [-1.0, 1.0] {
                for sz in [-1.0, 1.0] {
                    p.cut(-DVec3::new(sx, sy, sz), 1.0, 1e-12);
                }
            }
        }
        assert!((volume(&p) - 4.0 / 3.0).abs() < 1e-12, "{}", volume(&p));
        assert_eq!(p.vertices().len(), 6);
        assert_eq!(p.edges().len(), 12);
    }
}
