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

/// A convex polyhedron as its faces (see the module docs), stored flat: the faces' vertices
/// one after another, and each face's run of them. Empty when nothing is left.
#[derive(Clone, Debug, Default)]
pub(crate) struct Polytope {
    verts: Vec<DVec3>,
    faces: Vec<(u32, u32)>,
    /// Each face's outward normal (not unit).
    normals: Vec<DVec3>,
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
        let mut quads = [
            [0, 4, 6, 2], // x = 0
            [1, 3, 7, 5], // x = 1
            [0, 1, 5, 4], // y = 0
            [2, 6, 7, 3], // y = 1
            [0, 2, 3, 1], // z = 0
            [4, 5, 7, 6], // z = 1
        ];
        // A mirrored corner order (negative volume) turns every face inside out.
        let (x, y, z) = (c[1] - c[0], c[2] - c[0], c[4] - c[0]);
        if x.cross(y).dot(z) < 0.0 {
            for q in &mut quads {
                q.reverse();
            }
        }
        // Counter-clockwise from outside: the outward normal is the turn of the first corner
        // (the sum over the face's corners, where a frustum's near face is nearly a point).
        let normal = |q: &[usize; 4]| {
            (0..4)
                .map(|i| c[q[i]].cross(c[q[(i + 1) % 4]]))
                .sum::<DVec3>()
        };
        Self {
            verts: quads.iter().flatten().map(|&i| c[i]).collect(),
            faces: (0..6).map(|f| (4 * f, 4)).collect(),
            normals: quads.iter().map(normal).collect(),
        }
    }

    #[cfg(test)]
    pub fn is_empty(&self) -> bool {
        self.faces.is_empty()
    }

    fn face(&self, (start, len): (u32, u32)) -> &[DVec3] {
        &self.verts[start as usize..(start + len) as usize]
    }

    /// Keeps the part where `dot(n, p) + o >= -eps` (`n` need not be unit; `eps` is in the
    /// units of `dot(n, p) + o`).
    pub fn cut(&mut self, n: DVec3, o: f64, eps: f64) {
        let value = |p: DVec3| n.dot(p) + o;
        if self.verts.iter().all(|p| value(*p) >= -eps) {
            return;
        }
        // The new faces are built in buffers kept from cut to cut (a plan makes hundreds of
        // cuts; allocating each one's lists was a tenth of their time), then swapped in.
        SCRATCH.with_borrow_mut(|scratch| {
            let Scratch {
                verts,
                faces,
                normals,
                cap,
                keyed,
            } = scratch;
            verts.clear();
            faces.clear();
            normals.clear();
            cap.clear();
            for (&run, &normal) in self.faces.iter().zip(&self.normals) {
                let face = self.face(run);
                let start = verts.len();
                for (i, &a) in face.iter().enumerate() {
                    let b = face[(i + 1) % face.len()];
                    let (da, db) = (value(a), value(b));
                    if da >= -eps {
                        verts.push(a);
                        if da <= eps {
                            cap.push(a);
                        }
                    }
                    // A crossing where the edge runs from strictly inside to strictly outside
                    // (a vertex within `eps` of the plane is its own crossing).
                    if (da > eps && db < -eps) || (da < -eps && db > eps) {
                        let p = crossing(a, b, da, db);
                        verts.push(p);
                        cap.push(p);
                    }
                }
                let len = verts.len() - start;
                if len >= 3 {
                    faces.push((start as u32, len as u32));
                    normals.push(normal);
                } else {
                    verts.truncate(start);
                }
            }
            let first = verts.len();
            if cap_face(cap, keyed, -n, verts) {
                faces.push((first as u32, (verts.len() - first) as u32));
                normals.push(-n);
            }
            std::mem::swap(&mut self.verts, verts);
            std::mem::swap(&mut self.faces, faces);
            std::mem::swap(&mut self.normals, normals);
        });
    }

    /// The vertices, each once.
    #[cfg(test)]
    pub fn vertices(&self) -> Vec<DVec3> {
        let mut out: Vec<DVec3> = Vec::new();
        for p in &self.verts {
            if !out.contains(p) {
                out.push(*p);
            }
        }
        out
    }

    /// The edges, each once where its two faces share its endpoints exactly (otherwise twice,
    /// which costs an evaluation, not a wrong answer): the faces run counter-clockwise seen
    /// from outside, so the two list a shared edge in opposite directions, and only the
    /// direction that goes up in [`before`]'s order is kept.
    #[cfg(test)]
    pub fn edges(&self) -> Vec<(DVec3, DVec3)> {
        let mut out = Vec::with_capacity(self.verts.len() / 2);
        for &run in &self.faces {
            let face = self.face(run);
            for (i, &a) in face.iter().enumerate() {
                let b = face[(i + 1) % face.len()];
                if before(a, b) {
                    out.push((a, b));
                }
            }
        }
        out
    }
}

impl Polytope {
    /// The faces a ray along `d` enters through: outward normal `n` with `dot(n, d) <
    /// -tol |n|` (faces along the rays are left out: a ray in one enters the polytope on its
    /// edge with an entered face), as `(n, vertices)`.
    pub fn entry_faces(&self, d: DVec3, tol: f64) -> impl Iterator<Item = (DVec3, &[DVec3])> {
        self.faces
            .iter()
            .zip(&self.normals)
            .filter(move |(_, n)| n.dot(d) < -tol * n.length())
            .map(|(&run, &n)| (n, self.face(run)))
    }

    /// The edges of [`Self::entry_faces`], each once.
    #[cfg(test)]
    pub fn entry_edges(&self, d: DVec3, tol: f64) -> Vec<(DVec3, DVec3)> {
        let mut out = Vec::new();
        for (_, face) in self.entry_faces(d, tol) {
            for (i, &a) in face.iter().enumerate() {
                let b = face[(i + 1) % face.len()];
                if a != b {
                    out.push(if before(a, b) { (a, b) } else { (b, a) });
                }
            }
        }
        let key = |p: DVec3| (p.x, p.y, p.z);
        out.sort_by(|x, y| {
            (key(x.0), key(x.1))
                .partial_cmp(&(key(y.0), key(y.1)))
                .unwrap_or(std::cmp::Ordering::Equal)
        });
        out.dedup();
        out
    }
}

/// A monotone stand-in for the angle of `(x, y)` in `[0, 4)` (no trigonometry).
fn pseudo_angle(x: f64, y: f64) -> f64 {
    let r = x.abs() + y.abs();
    if r == 0.0 {
        return 0.0;
    }
    let t = y / r;
    if x >= 0.0 {
        if t >= 0.0 { t } else { 4.0 + t }
    } else {
        2.0 - t
    }
}

/// The buffers [`Polytope::cut`] builds a cut's faces in (its own lists, swapped out, become
/// the next cut's buffers).
#[derive(Default)]
struct Scratch {
    verts: Vec<DVec3>,
    faces: Vec<(u32, u32)>,
    normals: Vec<DVec3>,
    cap: Vec<DVec3>,
    keyed: Vec<(f64, DVec3)>,
}

thread_local! {
    static SCRATCH: std::cell::RefCell<Scratch> = std::cell::RefCell::default();
}

/// The cap of a cut: `points` (on the plane, with repeats) sorted counter-clockwise seen along
/// `outward`, appended to `out`; `false` (nothing appended) where fewer than three distinct
/// points are left (the plane only touched). `points` is left deduplicated, `keyed` a buffer.
fn cap_face(
    points: &mut Vec<DVec3>,
    keyed: &mut Vec<(f64, DVec3)>,
    outward: DVec3,
    out: &mut Vec<DVec3>,
) -> bool {
    // Each point's first occurrence, in order.
    let mut kept = 0;
    for i in 0..points.len() {
        let p = points[i];
        if !points[..kept].contains(&p) {
            points[kept] = p;
            kept += 1;
        }
    }
    points.truncate(kept);
    if points.len() < 3 {
        return false;
    }
    let centre = points.iter().copied().sum::<DVec3>() / points.len() as f64;
    let Some(axis) = outward.try_normalize() else {
        return false;
    };
    let e1 = axis.any_orthonormal_vector();
    let e2 = axis.cross(e1);
    keyed.clear();
    keyed.extend(points.iter().map(|&p| {
        let r = p - centre;
        (pseudo_angle(r.dot(e1), r.dot(e2)), p)
    }));
    keyed.sort_by(|a, b| a.0.total_cmp(&b.0));
    out.extend(keyed.iter().map(|(_, p)| *p));
    true
}

#[cfg(test)]
mod tests {
    use super::*;

    fn volume(p: &Polytope) -> f64 {
        // Divergence theorem over the faces, each fanned from its first vertex.
        let mut v = 0.0;
        for &run in &p.faces {
            let f = p.face(run);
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
    fn rays_enter_a_cube_through_the_faces_facing_them() {
        let p = Polytope::cuboid(DVec3::ZERO, DVec3::ONE);
        // Tilted: the faces x = 0, y = 0 and z = 0, nine edges, none of the far corner's.
        let e = p.entry_edges(DVec3::new(0.1, 0.2, 1.0), 1e-9);
        assert_eq!(e.len(), 9);
        assert!(
            e.iter().all(|(a, b)| *a != DVec3::ONE && *b != DVec3::ONE),
            "{e:?}"
        );
        // Along z: the bottom only (the four faces along the rays are left out).
        assert_eq!(p.entry_edges(DVec3::Z, 1e-9).len(), 4);
        // After a cut the cap is a face like the others: x + z <= 1.5 seen along
        // -(1, 0.1, 1) is entered through the cap and the faces x = 1, z = 1 and y = 1 (4 +
        // 4 + 4 + 5 edges, 5 of them shared), not through x = 0, y = 0 or z = 0.
        let mut q = Polytope::cuboid(DVec3::ZERO, DVec3::ONE);
        q.cut(-DVec3::new(1.0, 0.0, 1.0), 1.5, 1e-12);
        let e = q.entry_edges(-DVec3::new(1.0, 0.1, 1.0), 1e-9);
        assert_eq!(e.len(), 12, "{e:?}");
        // Edges between two faces that are not entered are left out.
        for hidden in [
            (DVec3::ZERO, DVec3::Z),
            (DVec3::ZERO, DVec3::X),
            (DVec3::ZERO, DVec3::Y),
        ] {
            assert!(!e.contains(&hidden), "{hidden:?} in {e:?}");
        }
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
