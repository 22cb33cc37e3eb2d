//! `forest`: uneven terrain 300 m square (a height field in 6 x 6 tiles, each an object)
//! covered with thin trees, conifers (a trunk and two stacked cones) and broadleaves (a trunk
//! and a rounded crown), each tree an object: fine shadow detail at every distance.

use glam::{DVec3, Vec2, Vec3};

use super::mesh::{Caps, MeshBuilder};
use super::rng::{Rng, fbm3};
use super::{CameraPath, CameraPose, Scene, SceneKind};

/// Half the side of the terrain, metres.
const HALF: f32 = 150.0;
const TILES: u32 = 6;
/// Tallest tree, metres; the terrain stays below `MAX_GROUND`.
const MAX_TREE: f32 = 22.0;
const MAX_GROUND: f32 = 10.0;
/// Height of the default camera and of the camera path: above every tree.
const FLY_HEIGHT: f64 = 42.0;

/// Terrain height: broad hills, smaller bumps, within about -7..+9 m.
pub(super) fn ground_height(x: f32, z: f32) -> f32 {
    let p = Vec3::new(x, 0.0, z);
    let (broad, _) = fbm3(p / 90.0 + Vec3::new(0.0, 3.7, 0.0), 3, 0xf0_e5);
    let (bumps, _) = fbm3(p / 14.0 + Vec3::new(0.0, 9.1, 0.0), 2, 0xb0_b5);
    (4.5 * broad + 0.6 * bumps + 1.0).clamp(-MAX_GROUND, MAX_GROUND)
}

fn ground_color(p: Vec3, n: Vec3) -> Vec3 {
    // Grass on the flat, earth on slopes, a little lighter up high.
    let flat = n.y.clamp(0.0, 1.0).powi(4);
    let grass = Vec3::new(0.22, 0.36, 0.14);
    let earth = Vec3::new(0.40, 0.32, 0.22);
    earth.lerp(grass, flat) * (0.9 + 0.02 * p.y)
}

pub(super) fn build(detail: u32) -> Scene {
    let mut rng = Rng::new(0xf0_7e57);
    let cells = 16 + 4 * detail;
    let trees = 600 * (1 + detail as usize);
    let mut mesh = MeshBuilder::with_capacity(
        (TILES * TILES * (cells + 1) * (cells + 1)) as usize + trees * 60,
        (TILES * TILES * cells * cells * 6) as usize + trees * 150,
    );
    let step = 2.0 * HALF / TILES as f32;
    for j in 0..TILES {
        for i in 0..TILES {
            let lo = Vec2::new(-HALF + step * i as f32, -HALF + step * j as f32);
            let hi = Vec2::new(
                if i + 1 == TILES { HALF } else { lo.x + step },
                if j + 1 == TILES { HALF } else { lo.y + step },
            );
            mesh.height_grid(lo, hi, [cells, cells], &ground_height, &ground_color);
            mesh.finish_object();
        }
    }

    let trunk_seg = 5 + detail / 2;
    let crown_seg = 7 + detail;
    let mut placed = 0;
    let mut tries = 0;
    // A jittered spread: a new tree is kept at least 2.5 m from any tree in its grid cell
    // neighbourhood (cells of 5 m).
    let cell = 5.0f32;
    let side = (2.0 * HALF / cell) as usize;
    let mut grid: Vec<Vec<Vec2>> = vec![Vec::new(); side * side];
    while placed < trees && tries < trees * 20 {
        tries += 1;
        let p = Vec2::new(
            rng.range(-HALF + 1.0, HALF - 1.0),
            rng.range(-HALF + 1.0, HALF - 1.0),
        );
        let gi = (((p.x + HALF) / cell) as usize).min(side - 1);
        let gj = (((p.y + HALF) / cell) as usize).min(side - 1);
        let crowded = (gj.saturating_sub(1)..=(gj + 1).min(side - 1)).any(|j| {
            (gi.saturating_sub(1)..=(gi + 1).min(side - 1))
                .any(|i| grid[j * side + i].iter().any(|q| q.distance(p) < 2.5))
        });
        // Glades: fewer trees where a slow noise is low.
        let (glade, _) = fbm3(Vec3::new(p.x / 60.0, 1.3, p.y / 60.0), 2, 0x61ade);
        if crowded || glade < -0.45 && rng.chance(0.85) {
            continue;
        }
        grid[gj * side + gi].push(p);
        placed += 1;
        let y = ground_height(p.x, p.y) - 0.3;
        let base = Vec3::new(p.x, y, p.y);
        let height = rng.range(7.0, MAX_TREE);
        if rng.chance(0.6) {
            conifer(&mut mesh, &mut rng, base, height, trunk_seg, crown_seg);
        } else {
            broadleaf(&mut mesh, &mut rng, base, height, trunk_seg, crown_seg);
        }
        mesh.finish_object();
    }

    // Default: above the trees near the +z edge, looking down 30 degrees into the forest.
    let from_angles = |x: f64, z: f64, yaw: f64, pitch: f64| {
        CameraPose::from_angles(
            DVec3::new(x, FLY_HEIGHT, z),
            yaw,
            pitch,
            60.0,
            60.0,
            0.3,
            600.0,
        )
    };
    let camera = from_angles(0.0, 120.0, 0.0, -30.0);
    // A loop over the canopy, turning by at most 90 degrees between keys.
    let keys = vec![
        camera,
        from_angles(-60.0, 40.0, 45.0, -28.0),
        from_angles(-110.0, -60.0, 90.0, -32.0),
        from_angles(-20.0, -120.0, 180.0, -26.0),
        from_angles(80.0, -80.0, 225.0, -35.0),
        from_angles(120.0, 30.0, 270.0, -30.0),
        from_angles(60.0, 110.0, 315.0, -25.0),
    ];
    Scene::assemble(
        SceneKind::Forest,
        mesh,
        camera,
        CameraPath { keys },
        50.0,
        // Azimuth 60: light from the side, so shadows fall where the camera sees them.
        60.0,
    )
}

fn conifer(mesh: &mut MeshBuilder, rng: &mut Rng, base: Vec3, height: f32, ts: u32, cs: u32) {
    let trunk_r = rng.range(0.12, 0.25);
    let bark = Vec3::new(0.30, 0.22, 0.15);
    let top = base + Vec3::Y * (0.45 * height);
    mesh.cylinder(base, top, trunk_r, ts, Caps::None, bark);
    let green = Vec3::new(0.10, 0.24 + rng.range(-0.04, 0.04), 0.12);
    let r = rng.range(0.14, 0.22) * height;
    let lower = base + Vec3::Y * (0.25 * height);
    mesh.cone(lower, base + Vec3::Y * (0.8 * height), r, cs, true, green);
    let upper = base + Vec3::Y * (0.55 * height);
    mesh.cone(
        upper,
        base + Vec3::Y * height,
        0.7 * r,
        cs,
        true,
        green * 1.1,
    );
}

fn broadleaf(mesh: &mut MeshBuilder, rng: &mut Rng, base: Vec3, height: f32, ts: u32, cs: u32) {
    let trunk_r = rng.range(0.15, 0.32);
    let bark = Vec3::new(0.34, 0.27, 0.20);
    let crown_bottom = 0.4 * height;
    mesh.cylinder(
        base,
        base + Vec3::Y * (crown_bottom + 0.3 * (height - crown_bottom)),
        trunk_r,
        ts,
        Caps::None,
        bark,
    );
    let green = Vec3::new(
        0.16 + rng.range(-0.03, 0.03),
        0.32 + rng.range(-0.05, 0.05),
        0.10,
    );
    let r = rng.range(0.22, 0.32) * height;
    let h = height - crown_bottom;
    // A rounded crown: an ellipse profile from the bottom point to the top point.
    let rings = 5;
    let profile: Vec<[f32; 2]> = (0..=rings)
        .map(|k| {
            let a = std::f32::consts::PI * k as f32 / rings as f32;
            [r * a.sin(), crown_bottom + 0.5 * h * (1.0 - a.cos())]
        })
        .collect();
    mesh.lathe(base, Vec3::Y, &profile, cs, green);
}
