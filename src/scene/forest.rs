//! `forest`: uneven terrain 300 m square (a height field in 6 x 6 tiles, each an object)
//! covered with thin trees, conifers (a trunk and two stacked cones) and broadleaves (a trunk
//! and a rounded crown), each tree an object: fine shadow detail at every distance.
//!
//! A trail loops through the forest, kept clear of trees; the default camera and the camera path
//! walk it 1.5 m to a few metres above the ground, looking down the trail. From there the receivers
//! reach from about 2 m (the ground at the bottom of the image) to the far edge of the terrain,
//! the far/near range where perspective aliasing is strongest. (A camera above the canopy sees
//! every receiver between about 40 m and 250 m, a far/near ratio of about 6: there even a uniform
//! shadow map is within a few times of the best any method can do, and the methods differ little.)

use glam::{DVec3, Vec2, Vec3};

use super::mesh::{Caps, MeshBuilder};
use super::rng::{Rng, fbm3};
use super::types::{CameraPath, CameraPose, Scene, SceneKind};

/// Half the side of the terrain, metres.
const HALF: f32 = 150.0;
const TILES: u32 = 6;
/// The terrain tiles are the first objects of the scene.
#[cfg(test)]
pub(super) const TERRAIN_OBJECTS: usize = (TILES * TILES) as usize;
/// Tallest tree, metres; the terrain stays below `MAX_GROUND`.
const MAX_TREE: f32 = 22.0;
const MAX_GROUND: f32 = 10.0;
/// Height of the camera above the ground at the trail's keys, metres.
const EYE: f64 = 2.0;
/// The least height of the camera above the ground anywhere on the trail, metres.
const EYE_MIN: f64 = 1.5;
/// Trees keep at least their crown radius plus this from the trail, metres.
const TRAIL_CLEARANCE: f32 = 1.0;
/// Pitch of the trail camera, degrees.
const TRAIL_PITCH: f64 = -10.0;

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

/// The trail: a wobbly loop around the centre, as camera path keys walking it anticlockwise
/// (seen from above), each looking along the trail.
fn trail() -> CameraPath {
    const KEYS: usize = 8;
    let keys = (0..KEYS)
        .map(|i| {
            // Offset so that the first key (the default camera) sees tree shadows up close.
            let theta = std::f64::consts::TAU * (i as f64 + 2.4) / KEYS as f64;
            let radius = 80.0 + 18.0 * (3.0 * theta + 0.7).sin();
            let (x, z) = (radius * theta.cos(), radius * theta.sin());
            let y = f64::from(ground_height(x as f32, z as f32)) + EYE;
            // Anticlockwise in (x, z) the tangent is (-sin, cos); yaw 180 - theta looks along it,
            // turned a little inwards so the trail stays in view on the bends.
            let yaw = 180.0 - theta.to_degrees() + 12.0;
            CameraPose::from_angles(
                DVec3::new(x, y, z),
                yaw,
                TRAIL_PITCH,
                40.0,
                60.0,
                0.3,
                600.0,
            )
        })
        .collect();
    let mut path = CameraPath { keys };
    // The spline between keys does not follow the hills: lift each key (and its target) by what
    // the spline around it lacks of EYE_MIN above the ground. A few rounds settle it, since
    // lifting one key lifts the spline near its neighbours too.
    const STEPS: usize = 64;
    for _ in 0..4 {
        let lifts: Vec<f64> = (0..KEYS)
            .map(|k| {
                (0..STEPS)
                    .map(|j| {
                        let t = (k as f64 + j as f64 / STEPS as f64 - 0.5) / KEYS as f64;
                        let p = path.sample(t).position;
                        EYE_MIN - (p.y - f64::from(ground_height(p.x as f32, p.z as f32)))
                    })
                    .fold(0.0, f64::max)
            })
            .collect();
        for (key, lift) in path.keys.iter_mut().zip(lifts) {
            key.position.y += lift;
            key.target.y += lift;
        }
    }
    path
}

/// The trail as points about 1 m apart in the ground plane, bucketed in square cells of side
/// `cell` over `[-HALF, HALF]^2`.
fn trail_points(path: &CameraPath, cell: f32, side: usize) -> Vec<Vec<Vec2>> {
    let mut buckets = vec![Vec::new(); side * side];
    let samples = 800;
    for i in 0..samples {
        let p = path.sample(i as f64 / samples as f64).position;
        let q = Vec2::new(p.x as f32, p.z as f32);
        let gi = (((q.x + HALF) / cell).max(0.0) as usize).min(side - 1);
        let gj = (((q.y + HALF) / cell).max(0.0) as usize).min(side - 1);
        buckets[gj * side + gi].push(q);
    }
    buckets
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
    let path = trail();
    let trail = trail_points(&path, cell, side);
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
        let height = rng.range(7.0, MAX_TREE);
        let conifer_tree = rng.chance(0.6);
        // The crown's largest radius (see `conifer` and `broadleaf`) plus the clearance.
        let reach = if conifer_tree { 0.22 } else { 0.32 } * height + TRAIL_CLEARANCE;
        let cells = (reach / cell).ceil() as usize;
        let on_trail = (gj.saturating_sub(cells)..=(gj + cells).min(side - 1)).any(|j| {
            (gi.saturating_sub(cells)..=(gi + cells).min(side - 1))
                .any(|i| trail[j * side + i].iter().any(|q| q.distance(p) < reach))
        });
        if on_trail {
            continue;
        }
        grid[gj * side + gi].push(p);
        placed += 1;
        let y = ground_height(p.x, p.y) - 0.3;
        let base = Vec3::new(p.x, y, p.y);
        if conifer_tree {
            conifer(&mut mesh, &mut rng, base, height, trunk_seg, crown_seg);
        } else {
            broadleaf(&mut mesh, &mut rng, base, height, trunk_seg, crown_seg);
        }
        mesh.finish_object();
    }

    let camera = path.keys[0];
    Scene::assemble(
        SceneKind::Forest,
        mesh,
        camera,
        path,
        50.0,
        // Azimuth 45: light from above and to the side, so the trees' shadows cross the trail.
        45.0,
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
