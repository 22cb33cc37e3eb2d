//! The view frustum as geometry: its side faces seen from the light, its planes, and the
//! receiver volume (view frustum clipped to scene bounds) as a point set.

use glam::DVec3;

use super::view::{Aabb, Camera};

/// The edges of the frustum as index pairs into `[near corners, far corners]` (0..4 near,
/// 4..8 far, each in [`Camera::corners_at`] order).
const FRUSTUM_EDGES: [(usize, usize); 12] = [
    (0, 1),
    (1, 2),
    (2, 3),
    (3, 0),
    (4, 5),
    (5, 6),
    (6, 7),
    (7, 4),
    (0, 4),
    (1, 5),
    (2, 6),
    (3, 7),
];

/// The twelve edges of a box as index pairs into [`Aabb::corners`].
const BOX_EDGES: [(usize, usize); 12] = [
    (0, 1),
    (2, 3),
    (4, 5),
    (6, 7),
    (0, 2),
    (1, 3),
    (4, 6),
    (5, 7),
    (0, 4),
    (1, 5),
    (2, 6),
    (3, 7),
];

/// Side faces with `|dot(n, d)|` at most this are edge-on: their projection along the light
/// has no area, and they are left out.
pub const EDGE_ON: f64 = 1e-9;

/// Which side faces of the view frustum face the light (in [`crate::math::Face::ALL`] order,
/// the edges of [`Camera::corners_at`]): those whose outward normal `n` has `dot(n, d_view) <
/// -EDGE_ON`, where `d_view` is the light direction flipped so that view depth grows along it.
/// These hold the narrowest pixel beam of every light ray (see [`crate::math::methods::ssm`]).
pub fn lit_side_faces(camera: &Camera, d_view: DVec3) -> [bool; 4] {
    let e = camera.position;
    let c = camera.corners_at(1.0);
    std::array::from_fn(|j| {
        let mut normal = (c[j] - e).cross(c[(j + 1) % 4] - e).normalize();
        if normal.dot(camera.forward) > 0.0 {
            normal = -normal;
        }
        normal.dot(d_view) < -EDGE_ON
    })
}

/// The frustum's six planes between depths `near` and `far`, as `(normal, offset)` with the
/// inside where `dot(normal, p) + offset >= 0`.
pub fn frustum_planes(camera: &Camera, near: f64, far: f64) -> [(DVec3, f64); 6] {
    let e = camera.position;
    let [bl, br, tr, tl] = camera.corners_at(1.0);
    // Each side plane contains the eye and two corner directions; orient it toward the axis.
    let side = |a: DVec3, b: DVec3| {
        let n = (a - e).cross(b - e).normalize();
        let d = -n.dot(e);
        if n.dot(e + camera.forward) + d < 0.0 {
            (-n, -d)
        } else {
            (n, d)
        }
    };
    let f = camera.forward;
    [
        side(bl, br),
        side(br, tr),
        side(tr, tl),
        side(tl, bl),
        (f, -f.dot(e) - near),
        (-f, f.dot(e) + far),
    ]
}

/// The vertices of the receiver volume: the view frustum between `near` and `far`, clipped to
/// `bounds` when given. Without bounds these are the eight frustum corners. With bounds, the
/// candidates are the corners of either solid inside the other and the crossings of each solid's
/// edges with the other's planes; their convex hull is the intersection. Returns an empty list
/// when the frustum misses the bounds.
pub fn receiver_points(camera: &Camera, near: f64, far: f64, bounds: Option<&Aabb>) -> Vec<DVec3> {
    let mut fr = Vec::with_capacity(8);
    fr.extend(camera.corners_at(near));
    fr.extend(camera.corners_at(far));
    let Some(bounds) = bounds else {
        return fr;
    };
    let scale = bounds.diagonal().max((far - near).abs()).max(1e-30);
    let eps = 1e-9 * scale;
    let planes = frustum_planes(camera, near, far);
    let in_frustum = |p: DVec3| planes.iter().all(|(n, d)| n.dot(p) + d >= -eps);
    let box_planes: [(DVec3, f64); 6] = [
        (DVec3::X, -bounds.min.x),
        (DVec3::NEG_X, bounds.max.x),
        (DVec3::Y, -bounds.min.y),
        (DVec3::NEG_Y, bounds.max.y),
        (DVec3::Z, -bounds.min.z),
        (DVec3::NEG_Z, bounds.max.z),
    ];
    let bc = bounds.corners();
    let mut out = Vec::new();
    out.extend(fr.iter().copied().filter(|&p| bounds.contains(p, eps)));
    out.extend(bc.iter().copied().filter(|&p| in_frustum(p)));
    let mut crossings =
        |a: DVec3, b: DVec3, planes: &[(DVec3, f64)], keep: &dyn Fn(DVec3) -> bool| {
            for (n, d) in planes {
                let da = n.dot(a) + d;
                let db = n.dot(b) + d;
                if (da < 0.0) != (db < 0.0) {
                    let p = a + (b - a) * (da / (da - db));
                    if keep(p) {
                        out.push(p);
                    }
                }
            }
        };
    for (i, j) in FRUSTUM_EDGES {
        crossings(fr[i], fr[j], &box_planes, &|p| bounds.contains(p, eps));
    }
    for (i, j) in BOX_EDGES {
        crossings(bc[i], bc[j], &planes, &|p| in_frustum(p));
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn receiver_points_of_a_box_inside_the_frustum_are_its_corners() {
        let cam = Camera::look_at(DVec3::ZERO, DVec3::NEG_Z, DVec3::Y);
        let b = Aabb::new(DVec3::new(-0.1, -0.1, -10.0), DVec3::new(0.1, 0.1, -9.0));
        let pts = receiver_points(&cam, cam.near, cam.far, Some(&b));
        assert_eq!(pts.len(), 8);
        let miss = Aabb::new(DVec3::new(-1.0, -1.0, 5.0), DVec3::new(1.0, 1.0, 6.0));
        assert!(receiver_points(&cam, cam.near, cam.far, Some(&miss)).is_empty());
    }
}
