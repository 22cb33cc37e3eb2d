//! [`MeshBuilder`]: appends primitives (boxes, quads, cylinders, cones, surfaces of revolution,
//! height-field grids) to one vertex and index buffer, and closes [`Object`]s with exact bounds.
//!
//! Every primitive is wound counter-clockwise when seen from outside, and its vertex normals
//! point outward: per face for flat faces, smooth across curved surfaces.

use glam::{DVec3, Vec2, Vec3};

use super::material::Surface;
use super::types::{
    CameraPath, CameraPose, Object, Scene, SceneKind, Vertex, vertex_bounds, vertex_bounds_of,
};
use crate::math::Aabb;

/// Which end caps a cylinder or frustum gets.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Caps {
    /// Open at both ends.
    None,
    /// Closed at the base only.
    Bottom,
    /// Closed at the top only.
    Top,
    /// Closed at both ends.
    Both,
}

impl Caps {
    fn bottom(self) -> bool {
        matches!(self, Caps::Bottom | Caps::Both)
    }
    fn top(self) -> bool {
        matches!(self, Caps::Top | Caps::Both)
    }
}

/// Bands of a surface of revolution whose normals differ by less than this angle (cosine) are
/// shaded smoothly across their shared ring; others get a crease.
const SMOOTH_COS: f32 = 0.64; // about 50 degrees

/// Appends geometry to one vertex and index buffer; [`MeshBuilder::finish_object`] turns the
/// indices added since the previous call into an [`Object`].
#[derive(Clone, Debug, Default)]
pub struct MeshBuilder {
    /// Vertices so far.
    pub vertices: Vec<Vertex>,
    /// Triangle-list indices so far.
    pub indices: Vec<u32>,
    /// Objects closed so far.
    pub objects: Vec<Object>,
    /// Texture coordinates and materials, one per vertex, or none at all (a scene without
    /// textures or masks): filled with defaults for earlier vertices at the first
    /// [`MeshBuilder::vertex_with`].
    pub surfaces: Vec<Surface>,
    /// Whether the objects closed next are alpha-masked ([`Object::masked`]).
    pub masked: bool,
    /// First index of the object being built.
    open_start: usize,
}

/// `v` normalised, or `fallback` when `v` is zero or not finite.
fn unit_or(v: Vec3, fallback: Vec3) -> Vec3 {
    v.try_normalize().unwrap_or(fallback)
}

fn rgb(c: Vec3) -> [f32; 3] {
    c.clamp(Vec3::ZERO, Vec3::ONE).to_array()
}

/// An orthonormal pair `(u, v)` with `u x v = w` for unit `w`.
fn basis(w: Vec3) -> (Vec3, Vec3) {
    let u = w.any_orthonormal_vector();
    (u, w.cross(u))
}

/// The most triangles one object of a generated scene holds (see
/// [`MeshBuilder::finish_object`]); above every object of the detail-0 scenes.
pub const MAX_CLUSTER_TRIANGLES: usize = 8192;

impl MeshBuilder {
    /// An empty builder.
    pub fn new() -> Self {
        Self::default()
    }

    /// An empty builder with room for the given numbers of vertices and indices.
    pub fn with_capacity(vertices: usize, indices: usize) -> Self {
        Self {
            vertices: Vec::with_capacity(vertices),
            indices: Vec::with_capacity(indices),
            ..Self::default()
        }
    }

    /// Number of triangles so far.
    pub fn triangle_count(&self) -> usize {
        self.indices.len() / 3
    }

    /// Indices added since the last [`MeshBuilder::finish_object`].
    pub fn open_index_count(&self) -> usize {
        self.indices.len() - self.open_start
    }

    /// Appends one vertex (the normal is normalised, the colour clamped to `[0, 1]`) and
    /// returns its index.
    pub fn vertex(&mut self, position: Vec3, normal: Vec3, color: Vec3) -> u32 {
        let index = self.vertices.len() as u32;
        self.vertices.push(Vertex {
            position: position.to_array(),
            normal: unit_or(normal, Vec3::Y).to_array(),
            color: rgb(color),
        });
        if !self.surfaces.is_empty() {
            self.surfaces.push(Surface::default());
        }
        index
    }

    /// [`MeshBuilder::vertex`] with a texture coordinate and material.
    pub fn vertex_with(&mut self, position: Vec3, normal: Vec3, color: Vec3, s: Surface) -> u32 {
        if self.surfaces.is_empty() {
            self.surfaces
                .resize(self.vertices.len(), Surface::default());
        }
        let index = self.vertex(position, normal, color);
        // `vertex` added a default surface unless this is the first vertex of all.
        self.surfaces.truncate(index as usize);
        self.surfaces.push(s);
        index
    }

    /// Appends one triangle of existing vertices, front face counter-clockwise.
    pub fn triangle(&mut self, a: u32, b: u32, c: u32) {
        self.indices.extend_from_slice(&[a, b, c]);
    }

    /// Closes the object made of the indices added since the previous call, with the exact
    /// bounds of the vertices they reference; one larger than [`MAX_CLUSTER_TRIANGLES`] is
    /// closed as consecutive clusters of at most that many (the generators emit geometry in
    /// spatial order, rings of a lathe, rows of a grid, so a run of it is compact: the paper's
    /// clusters, culled per subdivision). Returns the position in `objects` of the first, or
    /// `None` (and adds nothing) when no index was added.
    pub fn finish_object(&mut self) -> Option<usize> {
        let (start, end) = (self.open_start, self.indices.len());
        let first = self.objects.len();
        for run in (start..end).step_by(3 * MAX_CLUSTER_TRIANGLES) {
            let run_end = (run + 3 * MAX_CLUSTER_TRIANGLES).min(end);
            if let Some(bounds) = vertex_bounds_of(&self.vertices, &self.indices[run..run_end]) {
                self.objects.push(Object {
                    first_index: run as u32,
                    index_count: (run_end - run) as u32,
                    bounds,
                    masked: self.masked,
                });
            }
        }
        self.open_start = end;
        (self.objects.len() > first).then_some(first)
    }

    /// Closes any open object and returns the buffers and objects.
    pub fn finish(mut self) -> (Vec<Vertex>, Vec<u32>, Vec<Object>) {
        self.finish_object();
        (self.vertices, self.indices, self.objects)
    }

    /// A flat quad with corners `p` and normal `normal`; the winding is chosen so the front
    /// face is the side `normal` points to.
    pub fn quad_facing(&mut self, p: [Vec3; 4], normal: Vec3, color: Vec3) {
        let n = unit_or(normal, Vec3::Y);
        let g = (p[1] - p[0]).cross(p[2] - p[0]) + (p[2] - p[0]).cross(p[3] - p[0]);
        let order = if g.dot(n) >= 0.0 {
            [p[0], p[1], p[2], p[3]]
        } else {
            [p[0], p[3], p[2], p[1]]
        };
        let base = self.vertex(order[0], n, color);
        for q in &order[1..] {
            self.vertex(*q, n, color);
        }
        self.triangle(base, base + 1, base + 2);
        self.triangle(base, base + 2, base + 3);
    }

    /// A flat quad with corners `p` in counter-clockwise order seen from its front.
    pub fn quad(&mut self, p: [Vec3; 4], color: Vec3) {
        let n = (p[2] - p[0]).cross(p[3] - p[1]);
        self.quad_facing(p, n, color);
    }

    /// A horizontal rectangle at height `y` facing up, spanning `min..max` in (x, z).
    pub fn ground_quad(&mut self, min: Vec2, max: Vec2, y: f32, color: Vec3) {
        self.quad_facing(
            [
                Vec3::new(min.x, y, min.y),
                Vec3::new(min.x, y, max.y),
                Vec3::new(max.x, y, max.y),
                Vec3::new(max.x, y, min.y),
            ],
            Vec3::Y,
            color,
        );
    }

    /// An axis-aligned box between two corners (6 faces, 12 triangles, flat normals).
    pub fn aabox(&mut self, a: Vec3, b: Vec3, color: Vec3) {
        let (lo, hi) = (a.min(b), a.max(b));
        let h = 0.5 * (hi - lo);
        self.oriented_box(
            0.5 * (lo + hi),
            [Vec3::X * h.x, Vec3::Y * h.y, Vec3::Z * h.z],
            color,
        );
    }

    /// A box with centre `center` and three mutually orthogonal half-axes (each the vector
    /// from the centre to the middle of a face); either handedness.
    pub fn oriented_box(&mut self, center: Vec3, half_axes: [Vec3; 3], color: Vec3) {
        for k in 0..3 {
            let u = half_axes[(k + 1) % 3];
            let v = half_axes[(k + 2) % 3];
            for s in [1.0f32, -1.0] {
                let n = half_axes[k] * s;
                let c = center + n;
                self.quad_facing(
                    [c - u - v, c + u - v, c + u + v, c - u + v],
                    unit_or(n, Vec3::Y),
                    color,
                );
            }
        }
    }

    /// A box of cross-section `width` x `height` running from `a` to `b` (a beam, rail or
    /// post); `up` picks the direction of `height` (made orthogonal to the beam).
    pub fn beam(&mut self, a: Vec3, b: Vec3, width: f32, height: f32, up: Vec3, color: Vec3) {
        let along = b - a;
        let dir = unit_or(along, Vec3::X);
        let side = unit_or(dir.cross(up), dir.any_orthonormal_vector());
        let up = side.cross(dir);
        self.oriented_box(
            0.5 * (a + b),
            [0.5 * along, 0.5 * width * side, 0.5 * height * up],
            color,
        );
    }

    /// A surface of revolution around the axis from `base` along unit `axis`. `profile` lists
    /// `(radius, height along the axis)` points; the surface's outside is to the right of the
    /// profile's direction in the (radius right, height up) plane: walk up the outside, along
    /// the top toward the axis, down an inside. Points on the axis (radius 0) close the surface
    /// with a fan. Consecutive bands are shaded smoothly when their normals differ by less than
    /// about 50 degrees, otherwise they meet at a crease.
    pub fn lathe(
        &mut self,
        base: Vec3,
        axis: Vec3,
        profile: &[[f32; 2]],
        segments: u32,
        color: Vec3,
    ) {
        let segments = segments.max(3);
        let w = unit_or(axis, Vec3::Y);
        let (u, v) = basis(w);
        let dirs: Vec<Vec3> = (0..segments)
            .map(|i| {
                let a = std::f32::consts::TAU * i as f32 / segments as f32;
                let (s, c) = a.sin_cos();
                u * c + v * s
            })
            .collect();
        let mids: Vec<Vec3> = (0..segments)
            .map(|i| {
                let a = std::f32::consts::TAU * (i as f32 + 0.5) / segments as f32;
                let (s, c) = a.sin_cos();
                u * c + v * s
            })
            .collect();
        // Band normals in (radial, axial) coordinates: the tangent turned clockwise.
        let bands: Vec<Option<Vec2>> = profile
            .windows(2)
            .map(|p| {
                let t = Vec2::from(p[1]) - Vec2::from(p[0]);
                Vec2::new(t.y, -t.x).try_normalize()
            })
            .collect();
        let joint = |own: Vec2, other: Option<&Option<Vec2>>| match other {
            Some(Some(o)) if own.dot(*o) > SMOOTH_COS => (own + *o).normalize_or(own),
            _ => own,
        };
        for (k, band) in bands.iter().enumerate() {
            let Some(nb) = *band else { continue };
            let n0 = if k == 0 {
                nb
            } else {
                joint(nb, bands.get(k - 1))
            };
            let n1 = joint(nb, bands.get(k + 1));
            let [r0, h0] = profile[k];
            let [r1, h1] = profile[k + 1];
            let ring = |d: Vec3, r: f32, h: f32| base + w * h + d * r;
            let normal = |d: Vec3, n: Vec2| d * n.x + w * n.y;
            let seg = segments as usize;
            let next = |i: usize| (i + 1) % seg;
            match (r0 > 0.0, r1 > 0.0) {
                (true, true) => {
                    let b0 = self.vertices.len() as u32;
                    for &d in &dirs {
                        self.vertex(ring(d, r0, h0), normal(d, n0), color);
                    }
                    let t0 = self.vertices.len() as u32;
                    for &d in &dirs {
                        self.vertex(ring(d, r1, h1), normal(d, n1), color);
                    }
                    for i in 0..seg {
                        let (i0, i1) = (i as u32, next(i) as u32);
                        self.triangle(b0 + i0, b0 + i1, t0 + i1);
                        self.triangle(b0 + i0, t0 + i1, t0 + i0);
                    }
                }
                (true, false) => {
                    let b0 = self.vertices.len() as u32;
                    for &d in &dirs {
                        self.vertex(ring(d, r0, h0), normal(d, n0), color);
                    }
                    let apex = base + w * h1;
                    for (i, &m) in mids.iter().enumerate() {
                        let a = self.vertex(apex, normal(m, n1), color);
                        self.triangle(b0 + i as u32, b0 + next(i) as u32, a);
                    }
                }
                (false, true) => {
                    let t0 = self.vertices.len() as u32;
                    for &d in &dirs {
                        self.vertex(ring(d, r1, h1), normal(d, n1), color);
                    }
                    let apex = base + w * h0;
                    for (i, &m) in mids.iter().enumerate() {
                        let a = self.vertex(apex, normal(m, n0), color);
                        self.triangle(a, t0 + next(i) as u32, t0 + i as u32);
                    }
                }
                (false, false) => {}
            }
        }
    }

    /// A truncated cone from `base` (radius `r0`) to `top` (radius `r1`), smooth sides, with
    /// the chosen flat caps.
    #[allow(clippy::too_many_arguments)]
    pub fn frustum(
        &mut self,
        base: Vec3,
        top: Vec3,
        r0: f32,
        r1: f32,
        segments: u32,
        caps: Caps,
        color: Vec3,
    ) {
        let axis = top - base;
        let h = axis.length();
        let mut profile = Vec::with_capacity(4);
        if caps.bottom() && r0 > 0.0 {
            profile.push([0.0, 0.0]);
        }
        profile.push([r0, 0.0]);
        profile.push([r1, h]);
        if caps.top() && r1 > 0.0 {
            profile.push([0.0, h]);
        }
        self.lathe(base, axis, &profile, segments, color);
    }

    /// A cylinder from `base` to `top`, smooth sides, with the chosen flat caps.
    pub fn cylinder(
        &mut self,
        base: Vec3,
        top: Vec3,
        radius: f32,
        segments: u32,
        caps: Caps,
        color: Vec3,
    ) {
        self.frustum(base, top, radius, radius, segments, caps, color);
    }

    /// A cone from a disc at `base` to `apex`, smooth sides, optionally closed at the base.
    pub fn cone(
        &mut self,
        base: Vec3,
        apex: Vec3,
        radius: f32,
        segments: u32,
        cap: bool,
        color: Vec3,
    ) {
        let caps = if cap { Caps::Bottom } else { Caps::None };
        self.frustum(base, apex, radius, 0.0, segments, caps, color);
    }

    /// A height field `y = height(x, z)` over `min..max` in (x, z), `cells` quads per side,
    /// facing up, with smooth normals from central differences of `height` (one cell apart,
    /// also across the border, so neighbouring grids with equal spacing match). `color` gets
    /// each vertex's position and normal.
    pub fn height_grid(
        &mut self,
        min: Vec2,
        max: Vec2,
        cells: [u32; 2],
        height: &impl Fn(f32, f32) -> f32,
        color: &impl Fn(Vec3, Vec3) -> Vec3,
    ) {
        let nx = cells[0].max(1);
        let nz = cells[1].max(1);
        let d = (max - min) / Vec2::new(nx as f32, nz as f32);
        let coord = |i: u32, n: u32, lo: f32, hi: f32, step: f32| {
            if i == n { hi } else { lo + step * i as f32 }
        };
        let base = self.vertices.len() as u32;
        self.vertices.reserve(((nx + 1) * (nz + 1)) as usize);
        for j in 0..=nz {
            let z = coord(j, nz, min.y, max.y, d.y);
            for i in 0..=nx {
                let x = coord(i, nx, min.x, max.x, d.x);
                let p = Vec3::new(x, height(x, z), z);
                let n = Vec3::new(
                    (height(x - d.x, z) - height(x + d.x, z)) * d.y,
                    2.0 * d.x * d.y,
                    (height(x, z - d.y) - height(x, z + d.y)) * d.x,
                );
                let n = unit_or(n, Vec3::Y);
                self.vertex(p, n, color(p, n));
            }
        }
        let row = nx + 1;
        self.indices.reserve((6 * nx * nz) as usize);
        for j in 0..nz {
            for i in 0..nx {
                let a = base + j * row + i;
                let (b, c, e) = (a + row, a + 1, a + row + 1);
                self.triangle(a, b, c);
                self.triangle(c, b, e);
            }
        }
    }
}

impl Scene {
    /// Assembles a scene from a finished builder and computes the bounds of all vertices.
    pub(crate) fn assemble(
        kind: SceneKind,
        mesh: MeshBuilder,
        camera: CameraPose,
        path: CameraPath,
        light_view_angle_deg: f64,
        light_azimuth_deg: f64,
    ) -> Scene {
        let surfaces = mesh.surfaces.clone();
        let (vertices, indices, objects) = mesh.finish();
        let bounds = vertex_bounds(&vertices).unwrap_or(Aabb {
            min: DVec3::ZERO,
            max: DVec3::ZERO,
        });
        Scene {
            kind,
            vertices,
            indices,
            objects,
            bounds,
            camera,
            path,
            light_view_angle_deg,
            light_azimuth_deg,
            surfaces,
            materials: None,
            notes: Vec::new(),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Each triangle's geometric normal (counter-clockwise edge cross product) must point the
    /// way of its three vertex normals; returns the worst cosine found.
    fn worst_orientation(m: &MeshBuilder) -> f32 {
        let mut worst = 1.0f32;
        for t in m.indices.chunks_exact(3) {
            let p = |k: usize| Vec3::from(m.vertices[t[k] as usize].position);
            let g = (p(1) - p(0)).cross(p(2) - p(0));
            let Some(g) = g.try_normalize() else {
                continue;
            };
            for &i in t {
                let n = Vec3::from(m.vertices[i as usize].normal);
                worst = worst.min(g.dot(n));
            }
        }
        worst
    }

    #[test]
    fn box_faces_are_counter_clockwise_from_outside() {
        let mut m = MeshBuilder::new();
        m.aabox(
            Vec3::new(1.0, 0.0, -2.0),
            Vec3::new(3.0, 5.0, 0.5),
            Vec3::ONE,
        );
        assert_eq!(m.triangle_count(), 12);
        for t in m.indices.chunks_exact(3) {
            let p = |k: usize| Vec3::from(m.vertices[t[k] as usize].position);
            let g = (p(1) - p(0)).cross(p(2) - p(0)).normalize();
            for &i in t {
                let n = Vec3::from(m.vertices[i as usize].normal);
                assert!(g.dot(n) > 0.999, "triangle normal {g} vs vertex normal {n}");
            }
            // And outward: away from the box centre.
            let centre = Vec3::new(2.0, 2.5, -0.75);
            assert!(g.dot((p(0) + p(1) + p(2)) / 3.0 - centre) > 0.0);
        }
    }

    #[test]
    fn oriented_boxes_of_either_handedness_face_outward() {
        for axes in [
            [Vec3::X, Vec3::Y, Vec3::Z],
            [Vec3::X, Vec3::Z, Vec3::Y],
            [
                Vec3::new(1.0, 1.0, 0.0),
                Vec3::new(-0.5, 0.5, 0.0),
                Vec3::Z * 0.2,
            ],
        ] {
            let mut m = MeshBuilder::new();
            m.oriented_box(Vec3::new(4.0, 1.0, 2.0), axes, Vec3::ONE);
            assert!(worst_orientation(&m) > 0.999, "{axes:?}");
        }
        let mut m = MeshBuilder::new();
        m.beam(
            Vec3::ZERO,
            Vec3::new(3.0, 1.0, -2.0),
            0.1,
            0.2,
            Vec3::Y,
            Vec3::ONE,
        );
        assert!(worst_orientation(&m) > 0.999);
    }

    #[test]
    fn a_flipped_triangle_is_detected() {
        let mut m = MeshBuilder::new();
        m.aabox(Vec3::ZERO, Vec3::ONE, Vec3::ONE);
        m.indices.swap(0, 1);
        assert!(worst_orientation(&m) < -0.99);
    }

    #[test]
    fn curved_primitives_face_outward() {
        let mut m = MeshBuilder::new();
        m.cylinder(
            Vec3::ZERO,
            Vec3::new(0.0, 3.0, 0.0),
            1.0,
            12,
            Caps::Both,
            Vec3::ONE,
        );
        m.cylinder(
            Vec3::ZERO,
            Vec3::new(5.0, 1.0, 0.0),
            0.3,
            8,
            Caps::None,
            Vec3::ONE,
        );
        m.cone(
            Vec3::ZERO,
            Vec3::new(0.0, 4.0, 0.0),
            1.5,
            9,
            true,
            Vec3::ONE,
        );
        // Cooling-tower shell: up the outside, across the rim, down the inside.
        m.lathe(
            Vec3::ZERO,
            Vec3::Y,
            &[
                [5.0, 0.0],
                [4.0, 3.0],
                [4.2, 5.0],
                [4.0, 5.0],
                [3.8, 3.0],
                [4.8, 0.0],
            ],
            16,
            Vec3::ONE,
        );
        // Smooth normals may lean from the face normal, but never past 60 degrees here.
        assert!(worst_orientation(&m) > 0.5, "{}", worst_orientation(&m));
        // Side normals of a cylinder are radial.
        let mut c = MeshBuilder::new();
        c.cylinder(Vec3::ZERO, Vec3::Y, 2.0, 6, Caps::None, Vec3::ONE);
        for v in &c.vertices {
            let p = Vec3::from(v.position);
            let radial = Vec3::new(p.x, 0.0, p.z).normalize();
            assert!(Vec3::from(v.normal).dot(radial) > 0.9999);
        }
    }

    #[test]
    fn height_grid_faces_up_and_matches_its_neighbour() {
        let h = |x: f32, z: f32| (0.3 * x).sin() * 2.0 + (0.2 * z).cos();
        let col = |_: Vec3, _: Vec3| Vec3::splat(0.5);
        let mut m = MeshBuilder::new();
        m.height_grid(Vec2::new(0.0, 0.0), Vec2::new(10.0, 10.0), [8, 8], &h, &col);
        let first = m.vertices.len();
        m.height_grid(
            Vec2::new(10.0, 0.0),
            Vec2::new(20.0, 10.0),
            [8, 8],
            &h,
            &col,
        );
        assert_eq!(m.triangle_count(), 256);
        assert!(worst_orientation(&m) > 0.8);
        for t in m.indices.chunks_exact(3) {
            let p = |k: usize| Vec3::from(m.vertices[t[k] as usize].position);
            assert!((p(1) - p(0)).cross(p(2) - p(0)).y > 0.0);
        }
        // Shared edge x = 10: same positions, and normals equal to within rounding.
        for j in 0..=8 {
            let a = m.vertices[j * 9 + 8];
            let b = m.vertices[first + j * 9];
            assert_eq!(a.position, b.position);
            let d = Vec3::from(a.normal) - Vec3::from(b.normal);
            assert!(d.length() < 1e-4);
        }
    }

    #[test]
    fn objects_get_exact_bounds_and_empty_objects_are_skipped() {
        let mut m = MeshBuilder::new();
        assert_eq!(m.finish_object(), None);
        m.aabox(
            Vec3::new(-1.0, 0.0, 2.0),
            Vec3::new(1.0, 4.0, 3.0),
            Vec3::ONE,
        );
        assert_eq!(m.finish_object(), Some(0));
        assert_eq!(m.finish_object(), None);
        m.cylinder(
            Vec3::ZERO,
            Vec3::new(0.0, 2.0, 0.0),
            1.0,
            4,
            Caps::Both,
            Vec3::ONE,
        );
        let (_, indices, objects) = m.finish();
        assert_eq!(objects.len(), 2);
        let b = objects[0].bounds;
        assert_eq!(b.min, glam::DVec3::new(-1.0, 0.0, 2.0));
        assert_eq!(b.max, glam::DVec3::new(1.0, 4.0, 3.0));
        assert_eq!(objects[0].index_count, 36);
        assert_eq!(objects[1].first_index, 36);
        assert_eq!(
            (objects[1].first_index + objects[1].index_count) as usize,
            indices.len()
        );
    }
}
