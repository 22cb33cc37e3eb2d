//! A square wall facing the eye: the receiver of the paper's 2D setting (`ssm paper`'s Fig. 4,
//! 7 and 9, and the GPU error tests), with a camera of near 1 and far 100 looking at it.

use glam::DVec3;

use super::{CameraPath, CameraPose, Object, Scene, SceneKind, Vertex};
use crate::math::Aabb;

/// A square wall in the plane z = -depth, large enough to fill the view of the camera at the
/// origin looking down -z (60 degrees, near 1, far 100).
pub fn wall(depth: f64) -> Scene {
    let half = depth * 2.0;
    let corners = [
        DVec3::new(-half, -half, -depth),
        DVec3::new(half, -half, -depth),
        DVec3::new(half, half, -depth),
        DVec3::new(-half, half, -depth),
    ];
    let vertices = corners
        .iter()
        .map(|p| Vertex {
            position: p.as_vec3().to_array(),
            normal: [0.0, 0.0, 1.0],
            color: [0.8, 0.8, 0.8],
        })
        .collect();
    let pose = CameraPose {
        position: DVec3::ZERO,
        target: DVec3::NEG_Z,
        fov_y_deg: 60.0,
        near: 1.0,
        far: 100.0,
    };
    let bounds = Aabb::new(corners[0], corners[2]);
    Scene {
        kind: SceneKind::Boxes,
        vertices,
        indices: vec![0, 1, 2, 0, 2, 3],
        objects: vec![Object {
            first_index: 0,
            index_count: 6,
            bounds,
            masked: false,
        }],
        bounds,
        camera: pose,
        path: CameraPath { keys: vec![pose] },
        light_view_angle_deg: 90.0,
        light_azimuth_deg: 0.0,
        surfaces: Vec::new(),
        materials: None,
        notes: Vec::new(),
    }
}
