//! `statue`: one big smooth mesh, a tall ellipsoid sculpted by value noise along its radius
//! (one broad octave for the shape, four finer ones for detail), on a pedestal on a small ground plane. It is one surface but cut into spatial
//! clusters of about 2k to 8k triangles (contiguous index ranges, like a cluster-based
//! renderer), so per-subdivision culling has units to work with.
//!
//! The surface is a cube sphere: each of the six cube faces is an `n x n` grid of quads whose
//! directions are pushed out to `c + rho(d) d`. The normal comes from the analytic gradient of
//! `rho`, so it is smooth and identical on both sides of the cube seams.

use glam::{DVec3, Vec2, Vec3};

use super::mesh::MeshBuilder;
use super::rng::{fbm3, value_noise3};
use super::types::{CameraPath, CameraPose, Scene, SceneKind};

/// Ellipsoid semi-axes, metres.
const RADII: Vec3 = Vec3::new(3.2, 6.5, 2.6);
/// Height of the pedestal top.
const PEDESTAL: f32 = 1.5;
/// How far the statue's bottom sinks into the pedestal.
const SINK: f32 = 0.4;
/// Relative displacement of the broad shape (one noise octave at `SHAPE_FREQUENCY`)...
const SHAPE_AMPLITUDE: f32 = 0.22;
const SHAPE_FREQUENCY: f32 = 1.1;
/// ... and of the detail (four octaves from `DETAIL_FREQUENCY`, summing to below twice this).
const DETAIL_AMPLITUDE: f32 = 0.09;
const DETAIL_FREQUENCY: f32 = 3.5;
const SEED: u32 = 0x57a7;
/// Target cluster edge, in quads: 2 * 45^2 = 4050 triangles.
const CLUSTER_QUADS: u32 = 45;

/// Quads per cube-face side at a detail level: 48 (27.6k triangles) at 0, 298 (1.07M) at 10.
pub(super) fn face_resolution(detail: u32) -> u32 {
    48 + 25 * detail
}

fn centre() -> Vec3 {
    Vec3::new(0.0, PEDESTAL + RADII.y - SINK, 0.0)
}

/// `smoothstep(e0, e1, x)` and its derivative.
fn smoothstep(e0: f32, e1: f32, x: f32) -> (f32, f32) {
    let t = ((x - e0) / (e1 - e0)).clamp(0.0, 1.0);
    let d = if t > 0.0 && t < 1.0 {
        6.0 * t * (1.0 - t) / (e1 - e0)
    } else {
        0.0
    };
    (t * t * (3.0 - 2.0 * t), d)
}

/// The surface point and unit normal in unit direction `d`.
///
/// `rho(x) = e(x) (1 + a(x.y) N(x))` with `e(x) = (x^T D x)^(-1/2)` the ellipsoid radius
/// (`D = diag(1 / radii^2)`), `N` fractal value noise and `a` fading the noise out toward the
/// bottom so the statue stands flat on its pedestal. For the star-shaped surface
/// `p = rho(d) d`, the normal is `d - grad_t(rho) / rho`, with `grad_t` the gradient's part
/// tangent to the sphere.
fn surface(d: Vec3) -> (Vec3, Vec3) {
    let inv = Vec3::ONE / (RADII * RADII);
    let q = (d * d * inv).element_sum();
    let e = 1.0 / q.sqrt();
    let grad_e = -(d * inv) * (e * e * e);
    let (shape, grad_shape) = value_noise3(d * SHAPE_FREQUENCY + Vec3::splat(7.5), SEED);
    let (fine, grad_fine) = fbm3(d * DETAIL_FREQUENCY + Vec3::splat(2.5), 4, SEED + 1);
    let n = SHAPE_AMPLITUDE * shape + DETAIL_AMPLITUDE * fine;
    let grad_n = (SHAPE_AMPLITUDE * SHAPE_FREQUENCY) * grad_shape
        + (DETAIL_AMPLITUDE * DETAIL_FREQUENCY) * grad_fine;
    let (a, da) = smoothstep(-0.975, -0.8, d.y);
    let m = 1.0 + a * n;
    let grad_m = a * grad_n + Vec3::new(0.0, da * n, 0.0);
    let rho = e * m;
    let grad = grad_e * m + e * grad_m;
    let tangential = grad - d * grad.dot(d);
    let normal = (d - tangential / rho).normalize_or(d);
    (centre() + d * rho, normal)
}

/// Cube face `f`'s point for grid coordinates `(s, t)` in `[-1, 1]^2`: `(axis, u, v)` with
/// `u x v = axis`, so the grid is counter-clockwise seen from outside.
fn face_dir(f: usize, s: f32, t: f32) -> Vec3 {
    let (axis, u, v) = match f {
        0 => (Vec3::X, Vec3::NEG_Z, Vec3::Y),
        1 => (Vec3::NEG_X, Vec3::Z, Vec3::Y),
        2 => (Vec3::Y, Vec3::X, Vec3::NEG_Z),
        3 => (Vec3::NEG_Y, Vec3::X, Vec3::Z),
        4 => (Vec3::Z, Vec3::X, Vec3::Y),
        _ => (Vec3::NEG_Z, Vec3::NEG_X, Vec3::Y),
    };
    // The tangent warp spreads the vertices more evenly than the plain cube projection; the
    // cube edges stay exactly at +-1 so both faces of an edge compute the same vector.
    let warp = |x: f32| {
        if x.abs() >= 1.0 {
            x.signum()
        } else {
            (std::f32::consts::FRAC_PI_4 * x).tan()
        }
    };
    (axis + u * warp(s) + v * warp(t)).normalize()
}

/// Grid coordinate `i` of `n` in `[-1, 1]`, exactly antisymmetric: `param(n - i) = -param(i)`.
fn param(i: u32, n: u32) -> f32 {
    (2 * i as i64 - n as i64) as f32 / n as f32
}

/// Splits `0..n` into `parts` nearly equal ranges.
fn splits(n: u32, parts: u32) -> Vec<(u32, u32)> {
    (0..parts)
        .map(|k| (k * n / parts, (k + 1) * n / parts))
        .collect()
}

pub(super) fn build(detail: u32) -> Scene {
    let n = face_resolution(detail);
    let row = n + 1;
    let face_vertices = (row * row) as usize;
    let mut mesh = MeshBuilder::with_capacity(6 * face_vertices + 200, 12 * (n * n) as usize + 600);

    // Ground: 50 m square in 4 x 4 tiles, and the pedestal.
    let half = 25.0;
    let tiles = 4;
    let step = 2.0 * half / tiles as f32;
    for j in 0..tiles {
        for i in 0..tiles {
            let lo = Vec2::new(-half + step * i as f32, -half + step * j as f32);
            let hi = lo + step;
            let shade = if (i + j) % 2 == 0 { 0.42 } else { 0.38 };
            mesh.ground_quad(lo, hi, 0.0, Vec3::new(shade, shade * 1.02, shade * 0.9));
            mesh.finish_object();
        }
    }
    mesh.aabox(
        Vec3::new(-3.0, 0.0, -2.5),
        Vec3::new(3.0, PEDESTAL, 2.5),
        Vec3::new(0.62, 0.60, 0.57),
    );
    mesh.finish_object();

    // The statue: per face a shared vertex grid, then its clusters.
    let stone = Vec3::new(0.74, 0.70, 0.62);
    let parts = ((n + CLUSTER_QUADS / 2) / CLUSTER_QUADS).max(1);
    let blocks = splits(n, parts);
    for f in 0..6 {
        let base = mesh.vertices.len() as u32;
        for j in 0..=n {
            let t = param(j, n);
            for i in 0..=n {
                let s = param(i, n);
                let (p, normal) = surface(face_dir(f, s, t));
                // A faint darkening in the hollows, from the normal's lean off the radius.
                let lean = normal.dot((p - centre()).normalize_or(Vec3::Y));
                mesh.vertex(p, normal, stone * (0.8 + 0.2 * lean));
            }
        }
        for &(j0, j1) in &blocks {
            for &(i0, i1) in &blocks {
                for j in j0..j1 {
                    for i in i0..i1 {
                        let a = base + j * row + i;
                        let (b, c, e) = (a + 1, a + row + 1, a + row);
                        mesh.triangle(a, b, c);
                        mesh.triangle(a, c, e);
                    }
                }
                mesh.finish_object();
            }
        }
    }

    let pose = |position: DVec3, target: DVec3| CameraPose {
        position,
        target,
        fov_y_deg: 60.0,
        near: 0.1,
        far: 200.0,
    };
    // Default: 25 m out on +z, 11 m up, looking down 22 degrees at the statue's foot.
    let camera = CameraPose::from_angles(
        DVec3::new(0.0, 11.0, 25.0),
        0.0,
        -22.0,
        20.0,
        60.0,
        0.1,
        200.0,
    );
    let mut keys = vec![camera];
    for (k, (r, h)) in [
        (30.0, 16.0),
        (36.0, 11.0),
        (28.0, 18.0),
        (38.0, 12.0),
        (32.0, 15.0),
    ]
    .into_iter()
    .enumerate()
    {
        let a = ((k + 1) as f64 * 60.0).to_radians();
        let dir = DVec3::new(a.sin(), 0.0, a.cos());
        keys.push(pose(
            dir * r + DVec3::Y * h,
            dir * (r - 20.0) + DVec3::Y * 4.0,
        ));
    }
    Scene::assemble(
        SceneKind::Statue,
        mesh,
        camera,
        CameraPath { keys },
        35.0,
        // Azimuth 60: light from the side, so shadows fall where the camera sees them.
        60.0,
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn cube_faces_are_counter_clockwise_from_outside() {
        for f in 0..6 {
            let p = face_dir(f, 0.0, 0.0);
            let du = face_dir(f, 0.01, 0.0) - p;
            let dv = face_dir(f, 0.0, 0.01) - p;
            assert!(du.cross(dv).dot(p) > 0.0, "face {f}");
        }
    }

    #[test]
    fn normals_match_finite_differences_of_the_surface() {
        // The analytic normal against the cross product of neighbouring surface points.
        let mut worst = 1.0f32;
        for f in 0..6 {
            for (s, t) in [(0.1, 0.2), (-0.7, 0.5), (0.9, -0.9), (-0.3, -0.6)] {
                let (p, n) = surface(face_dir(f, s, t));
                let e = 1e-3;
                let pu = surface(face_dir(f, s + e, t)).0 - surface(face_dir(f, s - e, t)).0;
                let pv = surface(face_dir(f, s, t + e)).0 - surface(face_dir(f, s, t - e)).0;
                let g = pu.cross(pv).normalize();
                worst = worst.min(g.dot(n));
                assert!(p.is_finite());
            }
        }
        assert!(worst > 0.99, "worst cosine {worst}");
    }

    #[test]
    fn clusters_are_two_to_eight_thousand_triangles() {
        for detail in [0, 3, 10] {
            let n = face_resolution(detail);
            let parts = ((n + CLUSTER_QUADS / 2) / CLUSTER_QUADS).max(1);
            for (a, b) in splits(n, parts) {
                for (c, d) in splits(n, parts) {
                    let tris = 2 * (b - a) * (d - c);
                    assert!((2000..=8000).contains(&tris), "detail {detail}: {tris}");
                }
            }
        }
    }

    #[test]
    fn the_statue_stands_on_its_pedestal() {
        let (bottom, _) = surface(Vec3::NEG_Y);
        assert!(bottom.y < PEDESTAL && bottom.y > PEDESTAL - 1.0, "{bottom}");
        // Where it crosses the pedestal top it stays inside the pedestal's footprint.
        let mut rng = super::super::rng::Rng::new(1);
        for _ in 0..2000 {
            let d = Vec3::new(
                rng.range(-1.0, 1.0),
                rng.range(-1.0, -0.8),
                rng.range(-1.0, 1.0),
            )
            .normalize();
            let (p, _) = surface(d);
            if p.y <= PEDESTAL {
                assert!(p.x.abs() < 3.0 && p.z.abs() < 2.5, "{p}");
            }
        }
    }
}
