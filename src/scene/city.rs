//! `city`: a straight street about 1.5 km long running along -z, between two rows of buildings
//! on each side (5 to 60 m tall), with raised sidewalks and street lamps. The default camera
//! stands on the street; near 0.5 m and far 1500 m give the far/near ratio of 3000 that makes
//! uniform shadow maps fail.

use glam::{DVec3, Vec2, Vec3};

use super::mesh::{Caps, MeshBuilder};
use super::rng::Rng;
use super::types::{CameraPath, CameraPose, Scene, SceneKind};

/// The street runs from `Z_START` (behind the camera) to `Z_END` (far ahead).
const Z_START: f32 = 40.0;
const Z_END: f32 = -1500.0;
/// Half width of the roadway; sidewalks run from here to `KERB_OUT`.
const ROAD_HALF: f32 = 6.0;
const KERB_OUT: f32 = 10.0;
const KERB_HEIGHT: f32 = 0.15;
/// Ground beyond the sidewalks reaches this far from the street axis.
const BLOCK_OUT: f32 = 130.0;
/// Length of a ground tile along the street.
const TILE: f32 = 50.0;
/// Storey height for ledges.
const STOREY: f32 = 3.5;

const FACADES: [[f32; 3]; 7] = [
    [0.62, 0.58, 0.52],
    [0.55, 0.50, 0.46],
    [0.70, 0.66, 0.60],
    [0.45, 0.47, 0.52],
    [0.66, 0.52, 0.40],
    [0.52, 0.56, 0.60],
    [0.75, 0.72, 0.68],
];

pub(super) fn build(detail: u32) -> Scene {
    let mut rng = Rng::new(0xc1_7e5);
    let mut mesh = MeshBuilder::with_capacity(40_000 * (1 + detail as usize), 60_000);
    street(&mut mesh);
    lamps(&mut mesh, detail);
    buildings(&mut mesh, &mut rng, detail);
    let (camera, keys) = camera_path();
    Scene::assemble(
        SceneKind::City,
        mesh,
        camera,
        CameraPath { keys },
        25.0,
        // Azimuth 60: light from the side, so shadows fall where the camera sees them.
        60.0,
    )
}

/// Ground: roadway with centre-line dashes, sidewalks (thin raised slabs) and block ground,
/// tiled along the street.
fn street(mesh: &mut MeshBuilder) {
    let mut z0 = Z_START;
    while z0 > Z_END {
        let z1 = (z0 - TILE).max(Z_END);
        let road = Vec3::new(0.16, 0.16, 0.17);
        mesh.ground_quad(
            Vec2::new(-ROAD_HALF, z1),
            Vec2::new(ROAD_HALF, z0),
            0.0,
            road,
        );
        // Centre-line dashes, 3 m long, in the same object, a hair above the road.
        let mut dz = z0 - 2.0;
        while dz - 3.0 > z1 {
            mesh.ground_quad(
                Vec2::new(-0.08, dz - 3.0),
                Vec2::new(0.08, dz),
                0.01,
                Vec3::new(0.8, 0.78, 0.7),
            );
            dz -= 9.0;
        }
        mesh.finish_object();
        for side in [-1.0f32, 1.0] {
            let walk = Vec3::new(0.5, 0.49, 0.47);
            mesh.aabox(
                Vec3::new(side * ROAD_HALF, 0.0, z1),
                Vec3::new(side * KERB_OUT, KERB_HEIGHT, z0),
                walk,
            );
            mesh.finish_object();
            let block = Vec3::new(0.36, 0.38, 0.33);
            let (a, b) = (side * KERB_OUT, side * BLOCK_OUT);
            mesh.ground_quad(Vec2::new(a.min(b), z1), Vec2::new(a.max(b), z0), 0.0, block);
            mesh.finish_object();
        }
        z0 = z1;
    }
}

/// Street lamps on both sidewalks, staggered.
fn lamps(mesh: &mut MeshBuilder, detail: u32) {
    let pole_segments = 6 + detail;
    for side in [-1.0f32, 1.0] {
        let mut z = Z_START - if side > 0.0 { 5.0 } else { 17.5 };
        while z > Z_END + 5.0 {
            let x = side * (KERB_OUT - 0.6);
            let grey = Vec3::splat(0.25);
            mesh.cylinder(
                Vec3::new(x, KERB_HEIGHT, z),
                Vec3::new(x, 8.0, z),
                0.09,
                pole_segments,
                Caps::Top,
                grey,
            );
            let arm_end = Vec3::new(x - side * 2.2, 7.9, z);
            mesh.beam(Vec3::new(x, 7.9, z), arm_end, 0.08, 0.08, Vec3::Y, grey);
            mesh.aabox(
                arm_end + Vec3::new(-0.25, -0.18, -0.15),
                arm_end + Vec3::new(0.25, 0.0, 0.15),
                Vec3::splat(0.8),
            );
            mesh.finish_object();
            z -= 25.0;
        }
    }
}

/// Two rows of buildings per side; the front row is detailed.
fn buildings(mesh: &mut MeshBuilder, rng: &mut Rng, detail: u32) {
    for side in [-1.0f32, 1.0] {
        let mut z = Z_START - rng.range(0.0, 4.0);
        while z > Z_END + 8.0 {
            let width = rng.range(8.0, 40.0).min(z - Z_END);
            let depth = rng.range(10.0, 30.0);
            let height = building_height(rng);
            let color = Vec3::from(rng.pick(&FACADES).copied().unwrap_or([0.6; 3]));
            let x_in = KERB_OUT + rng.range(0.3, 2.0);
            // Per-building detail draws its own numbers, so the layout is the same at every
            // detail level.
            let mut own = Rng::new(rng.next_u64());
            building(
                mesh,
                &mut own,
                side,
                x_in,
                depth,
                [z - width, z],
                height,
                color,
                detail,
            );
            mesh.finish_object();
            z -= width + rng.range(0.0, 6.0);
        }
        let mut z = Z_START - rng.range(0.0, 10.0);
        while z > Z_END + 8.0 {
            let width = rng.range(15.0, 50.0).min(z - Z_END);
            let depth = rng.range(20.0, 50.0);
            let height = building_height(rng);
            let color = Vec3::from(rng.pick(&FACADES).copied().unwrap_or([0.6; 3]));
            let x_in = KERB_OUT + 42.0 + rng.range(0.0, 6.0);
            // Per-building detail draws its own numbers, so the layout is the same at every
            // detail level.
            let mut own = Rng::new(rng.next_u64());
            building(
                mesh,
                &mut own,
                side,
                x_in,
                depth,
                [z - width, z],
                height,
                color,
                detail / 2,
            );
            mesh.finish_object();
            z -= width + rng.range(4.0, 12.0);
        }
    }
}

/// The default camera and the path's key poses.
fn camera_path() -> (CameraPose, Vec<CameraPose>) {
    let pose = |x: f64, y: f64, z: f64, yaw: f64, pitch: f64| {
        CameraPose::from_angles(DVec3::new(x, y, z), yaw, pitch, 40.0, 60.0, 0.5, 1500.0)
    };
    // Default: 6 m above the middle of the street, looking along it and 25 degrees down.
    let camera = pose(0.0, 6.0, 20.0, 0.0, -25.0);
    // Down the street, a look at the facades, back up the street, and round again; yaw
    // changes by at most 100 degrees between keys so the view never flips.
    let keys = vec![
        camera,
        pose(-2.0, 4.0, -400.0, 10.0, -20.0),
        pose(2.0, 12.0, -900.0, -10.0, -25.0),
        pose(0.0, 35.0, -1300.0, 90.0, -35.0),
        pose(0.0, 10.0, -1000.0, 180.0, -22.0),
        pose(1.5, 5.0, -500.0, 190.0, -20.0),
        pose(0.0, 8.0, -100.0, 270.0, -30.0),
    ];
    (camera, keys)
}

/// Above this detail the street faces get window frames, finer with every level (the scale
/// scenes: about 1M triangles at detail 21 and 4M at 37; below it the city is as it was).
const WINDOW_DETAIL: u32 = 10;

/// Window frames on the street face of a block of `base_h` between `z[0]` and `z[1]`: a window
/// per 2.5 m bay and storey (every `5 - level`th storey for the first levels), each a grid of
/// `1 + level` panes a side drawn as thin bars standing 8 cm proud of the wall (they cast the
/// facade's small shadows). Appends to the open object.
fn windows(
    mesh: &mut MeshBuilder,
    bx: &dyn Fn(f32, f32) -> (f32, f32),
    x_in: f32,
    z: [f32; 2],
    base_h: f32,
    color: Vec3,
    level: u32,
) {
    const BAY: f32 = 2.5;
    const BAR: f32 = 0.06;
    let (w, h) = (1.4f32, 1.8f32);
    let panes = 1 + level;
    let (fx0, fx1) = bx(x_in - 0.08, x_in);
    let bays = ((z[1] - z[0] - 1.0) / BAY).floor().max(0.0) as u32;
    let storeys = ((base_h - 1.0) / STOREY) as u32;
    // The first levels frame every fourth, third, then second storey (a gentle start).
    let every = 5u32.saturating_sub(level).max(1);
    for s in (0..storeys).step_by(every as usize) {
        let y0 = s as f32 * STOREY + 0.9;
        for b in 0..bays {
            let z0 = z[0] + 0.5 + (b as f32 + 0.5) * BAY - 0.5 * w;
            for i in 0..=panes {
                let t = i as f32 / panes as f32;
                // A vertical bar at z0 + t w and a horizontal one at y0 + t h.
                let zc = z0 + t * w;
                mesh.aabox(
                    Vec3::new(fx0, y0, zc - 0.5 * BAR),
                    Vec3::new(fx1, y0 + h, zc + 0.5 * BAR),
                    color,
                );
                let yc = y0 + t * h;
                mesh.aabox(
                    Vec3::new(fx0, yc - 0.5 * BAR, z0),
                    Vec3::new(fx1, yc + 0.5 * BAR, z0 + w),
                    color,
                );
            }
        }
    }
}

/// Mostly mid-rise, some low, a few towers: 5 to 60 m.
fn building_height(rng: &mut Rng) -> f32 {
    let r = rng.unit();
    if r < 0.2 {
        rng.range(5.0, 12.0)
    } else if r < 0.85 {
        rng.range(12.0, 32.0)
    } else {
        rng.range(32.0, 60.0)
    }
}

/// One building on the given side of the street: a block (with a set-back upper part when
/// tall), a cornice, storey ledges on the street face and roof clutter. Detail adds ledges and
/// clutter. Appends to the open object.
#[allow(clippy::too_many_arguments)]
fn building(
    mesh: &mut MeshBuilder,
    rng: &mut Rng,
    side: f32,
    x_in: f32,
    depth: f32,
    z: [f32; 2],
    height: f32,
    color: Vec3,
    detail: u32,
) {
    // Local x grows away from the street; map to world x by the side.
    let wx = |lx: f32| side * lx;
    let bx = |lx0: f32, lx1: f32| (wx(lx0).min(wx(lx1)), wx(lx0).max(wx(lx1)));
    let (x0, x1) = bx(x_in, x_in + depth);
    let setback = height > 25.0 && rng.chance(0.5);
    let base_h = if setback { height * 0.6 } else { height };
    mesh.aabox(Vec3::new(x0, 0.0, z[0]), Vec3::new(x1, base_h, z[1]), color);
    let mut roof = (x_in, x_in + depth, z[0], z[1], base_h);
    if setback {
        let inset = rng
            .range(2.0, 4.0)
            .min(0.3 * depth)
            .min(0.3 * (z[1] - z[0]));
        let (ux0, ux1) = bx(x_in + inset, x_in + depth - inset);
        mesh.aabox(
            Vec3::new(ux0, base_h, z[0] + inset),
            Vec3::new(ux1, height, z[1] - inset),
            color * 0.95,
        );
        roof = (
            x_in + inset,
            x_in + depth - inset,
            z[0] + inset,
            z[1] - inset,
            height,
        );
    }
    // Cornice along the street face of the lower block.
    let trim = color * 0.8;
    let (cx0, cx1) = bx(x_in - 0.5, x_in + 0.4);
    mesh.aabox(
        Vec3::new(cx0, base_h - 0.5, z[0] - 0.3),
        Vec3::new(cx1, base_h + 0.3, z[1] + 0.3),
        trim,
    );
    // Storey ledges on the street face: every `every` storeys.
    let every = 4u32.saturating_sub(detail / 3).max(1);
    let storeys = (base_h / STOREY) as u32;
    let (lx0, lx1) = bx(x_in - 0.35, x_in + 0.05);
    let mut s = every;
    while s < storeys {
        let y = s as f32 * STOREY;
        if y < base_h - 1.5 {
            mesh.aabox(
                Vec3::new(lx0, y - 0.15, z[0] + 0.2),
                Vec3::new(lx1, y + 0.1, z[1] - 0.2),
                trim,
            );
        }
        s += every;
    }
    if detail > WINDOW_DETAIL {
        windows(mesh, &bx, x_in, z, base_h, trim, detail - WINDOW_DETAIL);
    }
    // Roof clutter: plant rooms, vents and a water tank now and then.
    let (rx0, rx1, rz0, rz1, ry) = roof;
    let items = 1 + rng.below(2 + detail);
    for _ in 0..items {
        let sx = rng.range(1.0, 4.0).min(0.4 * (rx1 - rx0));
        let sz = rng.range(1.0, 4.0).min(0.4 * (rz1 - rz0));
        let cx = rng.range(rx0 + sx, rx1 - sx);
        let cz = rng.range(rz0 + sz, rz1 - sz);
        let h = rng.range(0.8, 3.0);
        if rng.chance(0.2) {
            let c = Vec3::new(wx(cx), ry, cz);
            mesh.cylinder(
                c,
                c + Vec3::Y * (h + 1.5),
                0.5 * sx.min(sz),
                8 + detail,
                Caps::Top,
                Vec3::new(0.4, 0.33, 0.28),
            );
        } else {
            let (ax0, ax1) = bx(cx - 0.5 * sx, cx + 0.5 * sx);
            mesh.aabox(
                Vec3::new(ax0, ry, cz - 0.5 * sz),
                Vec3::new(ax1, ry + h, cz + 0.5 * sz),
                Vec3::splat(0.55),
            );
        }
    }
}
