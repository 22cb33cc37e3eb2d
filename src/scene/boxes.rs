//! `boxes`: the teaching scene. A 60 m square ground split into tiles, with boxes of varied
//! heights (0.5 to 6 m) and footprints standing on it, some turned about the vertical.

use glam::{DVec3, Vec2, Vec3};

use super::mesh::MeshBuilder;
use super::rng::Rng;
use super::types::{CameraPath, CameraPose, Scene, SceneKind};

/// Half the side of the ground square, metres.
const HALF: f32 = 30.0;

const PALETTE: [[f32; 3]; 6] = [
    [0.70, 0.25, 0.20],
    [0.25, 0.45, 0.70],
    [0.80, 0.65, 0.25],
    [0.35, 0.60, 0.35],
    [0.60, 0.40, 0.65],
    [0.75, 0.75, 0.72],
];

pub(super) fn build(detail: u32) -> Scene {
    let mut rng = Rng::new(0xb0_c5e5);
    let tiles = 4 + detail;
    let box_count = 25 * (1 + detail as usize);
    let mut mesh = MeshBuilder::with_capacity(
        (tiles * tiles * 4) as usize + box_count * 24,
        (tiles * tiles * 6) as usize + box_count * 36,
    );

    // Ground tiles, a faint checkerboard so shadow edges can be judged against it.
    let step = 2.0 * HALF / tiles as f32;
    for j in 0..tiles {
        for i in 0..tiles {
            let lo = Vec2::new(-HALF + step * i as f32, -HALF + step * j as f32);
            let hi = Vec2::new(
                if i + 1 == tiles { HALF } else { lo.x + step },
                if j + 1 == tiles { HALF } else { lo.y + step },
            );
            let shade = if (i + j) % 2 == 0 { 0.55 } else { 0.47 };
            mesh.ground_quad(lo, hi, 0.0, Vec3::new(shade, shade, shade * 0.95));
            mesh.finish_object();
        }
    }

    // Boxes by rejection sampling: footprint circles kept 1 m apart and inside the square.
    let mut placed: Vec<(Vec2, f32)> = Vec::with_capacity(box_count);
    let mut attempts = 0;
    while placed.len() < box_count && attempts < box_count * 200 {
        attempts += 1;
        let size = Vec2::new(rng.range(1.0, 6.0), rng.range(1.0, 6.0));
        let height = if rng.chance(0.25) {
            rng.range(3.5, 6.0)
        } else {
            rng.range(0.5, 3.5)
        };
        let yaw = if rng.chance(0.4) {
            rng.range(0.0, std::f32::consts::FRAC_PI_2)
        } else {
            0.0
        };
        let radius = 0.5 * size.length();
        let limit = HALF - 1.0 - radius;
        let centre = Vec2::new(rng.range(-limit, limit), rng.range(-limit, limit));
        let color = rng.pick(&PALETTE).copied().unwrap_or([0.7; 3]);
        if placed
            .iter()
            .any(|&(c, r)| c.distance(centre) < r + radius + 1.0)
        {
            continue;
        }
        placed.push((centre, radius));
        let (s, c) = yaw.sin_cos();
        let ax = Vec3::new(c, 0.0, -s) * (0.5 * size.x);
        let az = Vec3::new(s, 0.0, c) * (0.5 * size.y);
        let ay = Vec3::Y * (0.5 * height);
        mesh.oriented_box(
            Vec3::new(centre.x, 0.5 * height, centre.y),
            [ax, ay, az],
            Vec3::from(color),
        );
        mesh.finish_object();
    }

    let pose = |position: DVec3, target: DVec3| CameraPose {
        position,
        target,
        fov_y_deg: 60.0,
        near: 0.1,
        far: 120.0,
    };
    // Default: from the +z side, 22 m up, looking down about 30 degrees at the square.
    let camera = pose(DVec3::new(0.0, 22.0, 42.0), DVec3::new(0.0, 0.0, 4.0));
    // An orbit whose first key is the default camera.
    let heights = [22.0, 18.0, 26.0, 20.0, 28.0, 19.0];
    let keys = heights
        .iter()
        .enumerate()
        .map(|(k, &h)| {
            let a = (k as f64 * 60.0).to_radians();
            let dir = DVec3::new(a.sin(), 0.0, a.cos());
            pose(dir * 42.0 + DVec3::Y * h, dir * 4.0)
        })
        .collect();
    Scene::assemble(
        SceneKind::Boxes,
        mesh,
        camera,
        CameraPath { keys },
        45.0,
        // Azimuth 60: light from the side, so shadows fall where the camera sees them.
        60.0,
    )
}
