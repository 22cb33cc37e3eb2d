//! `plant`: an irregular industrial site in the spirit of the paper's power plant, 200 m
//! square. Huge objects (turbine hall, boiler house, cooling towers, chimneys) stand next to
//! long thin pipes spanning the site at several heights on pipe racks, tanks with railings,
//! lattice towers, catwalks and hundreds of pieces of small equipment. Large objects overlap
//! much of the site in light space: the high-overdraw case. `detail` scales both the
//! tessellation and the equipment count (over a million triangles at 10).

use glam::{DVec3, Vec2, Vec3};

use super::mesh::{Caps, MeshBuilder};
use super::rng::Rng;
use super::types::{CameraPath, CameraPose, Scene, SceneKind};

/// Half the side of the site, metres.
const HALF: f32 = 100.0;

/// An axis-aligned footprint `(min, max)` in (x, z).
type Rect = (Vec2, Vec2);

fn overlaps(a: &Rect, b: &Rect) -> bool {
    a.0.x < b.1.x && b.0.x < a.1.x && a.0.y < b.1.y && b.0.y < a.1.y
}

struct Site {
    mesh: MeshBuilder,
    rng: Rng,
    /// Footprints taken by the big structures, kept free of equipment.
    taken: Vec<Rect>,
    /// Segments of big round things.
    seg_big: u32,
    /// Segments of pipes and small round things.
    seg_small: u32,
    detail: u32,
}

const CONCRETE: Vec3 = Vec3::new(0.58, 0.57, 0.54);
const STEEL: Vec3 = Vec3::new(0.42, 0.44, 0.47);
const RAIL: Vec3 = Vec3::new(0.80, 0.62, 0.12);
const PIPE_COLORS: [[f32; 3]; 5] = [
    [0.70, 0.70, 0.68],
    [0.55, 0.20, 0.15],
    [0.20, 0.35, 0.55],
    [0.62, 0.58, 0.30],
    [0.30, 0.50, 0.32],
];

pub(super) fn build(detail: u32) -> Scene {
    let mut site = Site {
        mesh: MeshBuilder::with_capacity(
            30_000 + 90_000 * detail as usize,
            60_000 + 130_000 * detail as usize,
        ),
        rng: Rng::new(0x9_1a47),
        taken: Vec::new(),
        seg_big: 24 + 8 * detail,
        seg_small: 8 + 5 * detail,
        detail,
    };
    site.ground();
    site.halls();
    site.cooling_tower(Vec2::new(62.0, -62.0));
    site.cooling_tower(Vec2::new(62.0, 8.0));
    site.chimney(Vec2::new(-25.0, -32.0), 110.0);
    site.chimney(Vec2::new(-10.0, -32.0), 95.0);
    site.pipe_racks();
    site.pipe_bridge();
    site.tank_farm();
    for (c, h) in [
        (Vec2::new(25.0, 62.0), 55.0),
        (Vec2::new(88.0, 88.0), 42.0),
        (Vec2::new(-8.0, 88.0), 36.0),
        (Vec2::new(20.0, -88.0), 48.0),
    ] {
        site.lattice_tower(c, h);
    }
    site.equipment(150 + 260 * detail as usize);

    let pose = |x: f64, y: f64, z: f64, tx: f64, ty: f64, tz: f64| CameraPose {
        position: DVec3::new(x, y, z),
        target: DVec3::new(tx, ty, tz),
        fov_y_deg: 60.0,
        near: 0.3,
        far: 700.0,
    };
    // Default: outside the +z edge, 45 m up, looking down 30 degrees into the site.
    let camera = pose(-15.0, 45.0, 135.0, -5.0, 0.0, 57.0);
    // Round the site at varying height and distance, always looking at its middle.
    let mut keys = vec![camera];
    for (k, (r, h)) in [
        (150.0, 60.0),
        (130.0, 40.0),
        (160.0, 75.0),
        (135.0, 50.0),
        (145.0, 65.0),
    ]
    .into_iter()
    .enumerate()
    {
        let a = ((k + 1) as f64 * 60.0).to_radians();
        let dir = DVec3::new(-a.sin(), 0.0, a.cos());
        let eye = dir * r + DVec3::Y * h;
        let look = dir * 30.0;
        keys.push(pose(eye.x, eye.y, eye.z, look.x, 0.0, look.z));
    }
    Scene::assemble(
        SceneKind::Plant,
        site.mesh,
        camera,
        CameraPath { keys },
        45.0,
        // Azimuth 60: light from the side, so shadows fall where the camera sees them.
        60.0,
    )
}

impl Site {
    fn take(&mut self, min: Vec2, max: Vec2) {
        self.taken.push((min, max));
    }

    fn ground(&mut self) {
        let n = 8;
        let step = 2.0 * HALF / n as f32;
        for j in 0..n {
            for i in 0..n {
                let lo = Vec2::new(-HALF + step * i as f32, -HALF + step * j as f32);
                let hi = Vec2::new(
                    if i + 1 == n { HALF } else { lo.x + step },
                    if j + 1 == n { HALF } else { lo.y + step },
                );
                let v = self.rng.range(-0.04, 0.04);
                let c = Vec3::new(0.40 + v, 0.40 + v, 0.38 + v);
                self.mesh.ground_quad(lo, hi, 0.0, c);
                self.mesh.finish_object();
            }
        }
    }

    /// Turbine hall and boiler house, with catwalks around the boiler house.
    fn halls(&mut self) {
        let m = &mut self.mesh;
        // Turbine hall: 80 x 30 m, 26 m tall, a roof monitor on top.
        m.aabox(
            Vec3::new(-85.0, 0.0, -88.0),
            Vec3::new(-5.0, 26.0, -58.0),
            Vec3::new(0.62, 0.60, 0.58),
        );
        m.aabox(
            Vec3::new(-80.0, 26.0, -76.0),
            Vec3::new(-10.0, 29.5, -70.0),
            Vec3::new(0.50, 0.52, 0.55),
        );
        m.finish_object();
        self.take(Vec2::new(-87.0, -90.0), Vec2::new(-3.0, -56.0));
        // Boiler house: 30 x 30 m, 55 m tall.
        let (lo, hi) = (Vec2::new(-80.0, -50.0), Vec2::new(-50.0, -20.0));
        self.mesh.aabox(
            Vec3::new(lo.x, 0.0, lo.y),
            Vec3::new(hi.x, 55.0, hi.y),
            Vec3::new(0.55, 0.50, 0.45),
        );
        self.mesh.finish_object();
        self.take(lo - 2.5, hi + 2.5);
        // Catwalks on all four sides every 10 m; each one an object.
        for level in 1..=5 {
            let y = 10.0 * level as f32;
            let o = 1.6;
            let corners = [
                Vec3::new(lo.x - o, y, lo.y - o),
                Vec3::new(hi.x + o, y, lo.y - o),
                Vec3::new(hi.x + o, y, hi.y + o),
                Vec3::new(lo.x - o, y, hi.y + o),
            ];
            for k in 0..4 {
                let a = corners[k];
                let b = corners[(k + 1) % 4];
                let outward = (a + b - 2.0 * Vec3::new(-65.0, y, -35.0)) * Vec3::new(1.0, 0.0, 1.0);
                self.catwalk(a, b, outward.normalize_or(Vec3::X));
                self.mesh.finish_object();
            }
        }
    }

    /// A 1.4 m wide grating from `a` to `b` on the wall side of `outward`, with posts every
    /// 2 m (fewer at low detail) and a hand rail on the outer edge. Appends to the open object.
    fn catwalk(&mut self, a: Vec3, b: Vec3, outward: Vec3) {
        let m = &mut self.mesh;
        let width = 1.4;
        let inner = -outward * width;
        let mid_a = a + 0.5 * inner;
        let mid_b = b + 0.5 * inner;
        m.beam(
            mid_a,
            mid_b,
            width,
            0.08,
            Vec3::Y,
            Vec3::new(0.35, 0.36, 0.38),
        );
        let len = a.distance(b);
        let spacing = if self.detail == 0 { 4.0 } else { 2.0 };
        let posts = ((len / spacing) as u32).max(1);
        for i in 0..=posts {
            let p = a.lerp(b, i as f32 / posts as f32) - outward * 0.05;
            m.beam(p, p + Vec3::Y * 1.1, 0.06, 0.06, Vec3::Z, RAIL);
        }
        let rail = Vec3::Y * 1.1 - outward * 0.05;
        m.beam(a + rail, b + rail, 0.06, 0.06, Vec3::Y, RAIL);
        if self.detail > 0 {
            let knee = Vec3::Y * 0.55 - outward * 0.05;
            m.beam(a + knee, b + knee, 0.04, 0.04, Vec3::Y, RAIL);
        }
    }

    /// A hyperbolic cooling-tower shell, 75 m tall, open at the top, with a thick rim.
    fn cooling_tower(&mut self, c: Vec2) {
        let rows = 12 + 4 * self.detail;
        let height = 75.0;
        let radius = |t: f32| {
            // Waist at 70% of the height.
            let s = (t - 0.7) / 0.7;
            let top = (t - 0.7) / 0.3;
            if t < 0.7 {
                15.0 + 9.0 * s * s
            } else {
                15.0 + 2.0 * top * top
            }
        };
        let mut profile = Vec::with_capacity(2 * rows as usize + 4);
        for k in 0..=rows {
            let t = k as f32 / rows as f32;
            profile.push([radius(t), t * height]);
        }
        for k in (0..=rows).rev() {
            let t = k as f32 / rows as f32;
            profile.push([radius(t) - 0.6, t * height]);
        }
        let base = Vec3::new(c.x, 0.0, c.y);
        let seg = 2 * self.seg_big;
        self.mesh
            .lathe(base, Vec3::Y, &profile, seg, Vec3::new(0.68, 0.67, 0.64));
        self.mesh.finish_object();
        self.take(c - 25.0, c + 25.0);
    }

    /// A tapered chimney with a dark band at the top.
    fn chimney(&mut self, c: Vec2, height: f32) {
        let base = Vec3::new(c.x, 0.0, c.y);
        let top = base + Vec3::Y * (height - 4.0);
        self.mesh
            .frustum(base, top, 3.8, 2.6, self.seg_big, Caps::None, CONCRETE);
        self.mesh.frustum(
            top,
            top + Vec3::Y * 4.0,
            2.6,
            2.5,
            self.seg_big,
            Caps::Top,
            Vec3::new(0.15, 0.14, 0.14),
        );
        self.mesh.finish_object();
        self.take(c - 5.0, c + 5.0);
    }

    /// Pipe racks: one along x across the whole site, one along z; portal frames every 8 m,
    /// each an object, and pipes on two levels, each pipe one long object.
    fn pipe_racks(&mut self) {
        // (start, end) of the rack centre line, at y = 0.
        let racks = [
            (Vec3::new(-96.0, 0.0, -4.0), Vec3::new(96.0, 0.0, -4.0)),
            (Vec3::new(12.0, 0.0, -96.0), Vec3::new(12.0, 0.0, 96.0)),
        ];
        for (r, &(a, b)) in racks.iter().enumerate() {
            let dir = (b - a).normalize();
            let side = dir.cross(Vec3::Y);
            let half_w = 3.0;
            let len = a.distance(b);
            let frames = (len / 8.0) as u32;
            // Levels at 6 m and 9 m (the z rack sits higher so the two cross).
            let lift = if r == 0 { 0.0 } else { 5.0 };
            for f in 0..=frames {
                let p = a.lerp(b, f as f32 / frames as f32);
                let m = &mut self.mesh;
                for s in [-1.0f32, 1.0] {
                    let foot = p + side * (s * half_w);
                    m.beam(foot, foot + Vec3::Y * (9.2 + lift), 0.3, 0.3, dir, STEEL);
                }
                for y in [6.0 + lift, 9.0 + lift] {
                    m.beam(
                        p - side * half_w + Vec3::Y * y,
                        p + side * half_w + Vec3::Y * y,
                        0.3,
                        0.25,
                        Vec3::Y,
                        STEEL,
                    );
                }
                m.finish_object();
            }
            let strip = |lo: Vec3, hi: Vec3| {
                (
                    Vec2::new(lo.x.min(hi.x), lo.z.min(hi.z)),
                    Vec2::new(lo.x.max(hi.x), lo.z.max(hi.z)),
                )
            };
            let (lo, hi) = strip(a - side * 4.0, b + side * 4.0);
            self.take(lo, hi);
            // Pipes.
            for y in [6.125 + lift, 9.125 + lift] {
                let count = 4 + self.rng.below(3);
                let mut offset = -half_w + 0.3;
                for _ in 0..count {
                    let radius = self.rng.range(0.15, 0.6);
                    if offset + 2.0 * radius > half_w - 0.2 {
                        break;
                    }
                    let c = offset + radius;
                    offset += 2.0 * radius + self.rng.range(0.1, 0.4);
                    let color = self.pipe_color();
                    let o = side * c + Vec3::Y * (y + radius);
                    self.mesh
                        .cylinder(a + o, b + o, radius, self.seg_small, Caps::Both, color);
                    self.mesh.finish_object();
                }
            }
        }
    }

    fn pipe_color(&mut self) -> Vec3 {
        Vec3::from(self.rng.pick(&PIPE_COLORS).copied().unwrap_or([0.6; 3]))
    }

    /// A big pipe bridge at 22 m from the boiler house to the cooling towers, on tall columns,
    /// and a high pipe running from the turbine hall across the site.
    fn pipe_bridge(&mut self) {
        let y = 22.0;
        let a = Vec3::new(-50.0, y, -28.0);
        let b = Vec3::new(45.0, y, -28.0);
        for (r, dz) in [(1.3f32, -1.6f32), (0.9, 1.4)] {
            let o = Vec3::new(0.0, r, dz);
            let color = self.pipe_color();
            self.mesh
                .cylinder(a + o, b + o, r, self.seg_big, Caps::Both, color);
            self.mesh.finish_object();
        }
        let mut x = -40.0;
        while x < 45.0 {
            let m = &mut self.mesh;
            for dz in [-3.2f32, 3.2] {
                let foot = Vec3::new(x, 0.0, -28.0 + dz);
                m.beam(foot, foot + Vec3::Y * y, 0.5, 0.5, Vec3::Z, STEEL);
            }
            m.beam(
                Vec3::new(x, y - 0.2, -31.5),
                Vec3::new(x, y - 0.2, -24.5),
                0.5,
                0.4,
                Vec3::Y,
                STEEL,
            );
            m.finish_object();
            self.take(Vec2::new(x - 1.0, -32.0), Vec2::new(x + 1.0, -24.0));
            x += 17.0;
        }
        // A high pipe from the turbine hall roof to the far corner, hung at 30 m.
        let color = self.pipe_color();
        self.mesh.cylinder(
            Vec3::new(-20.0, 30.0, -58.0),
            Vec3::new(92.0, 30.0, 60.0),
            0.7,
            self.seg_small,
            Caps::Both,
            color,
        );
        self.mesh.finish_object();
    }

    /// Storage tanks with domed roofs and a railing round the roof edge, in the -x +z quarter.
    fn tank_farm(&mut self) {
        let mut placed: Vec<(Vec2, f32)> = Vec::new();
        let mut tries = 0;
        while placed.len() < 10 && tries < 400 {
            tries += 1;
            let r = self.rng.range(4.0, 9.0);
            let c = Vec2::new(
                self.rng.range(-92.0 + r, -22.0 - r),
                self.rng.range(14.0 + r, 92.0 - r),
            );
            if placed.iter().any(|&(p, q)| p.distance(c) < r + q + 3.0) {
                continue;
            }
            placed.push((c, r));
            let h = self.rng.range(6.0, 16.0);
            self.tank(c, r, h);
            self.mesh.finish_object();
            self.take(c - (r + 1.0), c + (r + 1.0));
        }
    }

    fn tank(&mut self, c: Vec2, r: f32, h: f32) {
        let base = Vec3::new(c.x, 0.0, c.y);
        let dome = 0.15 * r;
        let rings = 3 + self.detail;
        let mut profile = vec![[r, 0.0], [r, h]];
        for k in 1..=rings {
            let a = std::f32::consts::FRAC_PI_2 * k as f32 / rings as f32;
            profile.push([r * a.cos(), h + dome * a.sin()]);
        }
        let color = if self.rng.chance(0.5) {
            Vec3::new(0.78, 0.78, 0.75)
        } else {
            Vec3::new(0.60, 0.64, 0.58)
        };
        self.mesh
            .lathe(base, Vec3::Y, &profile, self.seg_big, color);
        // Railing: posts round the roof edge and a polygonal hand rail.
        let posts = (self.seg_big / 2).max(8);
        let mut prev: Option<Vec3> = None;
        for k in 0..=posts {
            let a = std::f32::consts::TAU * k as f32 / posts as f32;
            let p = base + Vec3::new(a.cos() * (r - 0.1), h, a.sin() * (r - 0.1));
            let top = p + Vec3::Y * 1.1;
            if k < posts {
                self.mesh.beam(p, top, 0.05, 0.05, Vec3::X, RAIL);
            }
            if let Some(q) = prev {
                self.mesh.beam(q, top, 0.05, 0.05, Vec3::Y, RAIL);
            }
            prev = Some(top);
        }
        // A ladder up the side.
        let a = self.rng.range(0.0, std::f32::consts::TAU);
        let out = Vec3::new(a.cos(), 0.0, a.sin());
        let along = out.cross(Vec3::Y);
        for s in [-0.25f32, 0.25] {
            let foot = base + out * (r + 0.25) + along * s;
            self.mesh
                .beam(foot, foot + Vec3::Y * (h + 1.0), 0.05, 0.05, out, RAIL);
        }
    }

    /// A tapered four-legged lattice tower with cross braces, one object.
    fn lattice_tower(&mut self, c: Vec2, height: f32) {
        let bays = ((height / 5.0) as u32).max(2);
        let w0 = 4.0;
        let w1 = 1.2;
        let corner = |k: usize, t: f32| {
            let w = w0 + (w1 - w0) * t;
            let (sx, sz) = [(-1.0, -1.0), (1.0, -1.0), (1.0, 1.0), (-1.0, 1.0)][k % 4];
            Vec3::new(c.x + sx * w, t * height, c.y + sz * w)
        };
        let m = &mut self.mesh;
        for k in 0..4 {
            m.beam(corner(k, 0.0), corner(k, 1.0), 0.25, 0.25, Vec3::X, STEEL);
        }
        for b in 0..bays {
            let t0 = b as f32 / bays as f32;
            let t1 = (b + 1) as f32 / bays as f32;
            for k in 0..4 {
                m.beam(corner(k, t1), corner(k + 1, t1), 0.12, 0.12, Vec3::Y, STEEL);
                m.beam(corner(k, t0), corner(k + 1, t1), 0.08, 0.08, Vec3::Y, STEEL);
            }
        }
        m.aabox(
            Vec3::new(c.x - w1 - 0.5, height, c.y - w1 - 0.5),
            Vec3::new(c.x + w1 + 0.5, height + 0.3, c.y + w1 + 0.5),
            STEEL,
        );
        m.finish_object();
        self.take(c - (w0 + 1.0), c + (w0 + 1.0));
    }

    /// Small equipment scattered over the free ground: skids with horizontal vessels,
    /// vertical vessels, transformer-like boxes and pump sets.
    fn equipment(&mut self, count: usize) {
        let mut placed: Vec<Rect> = Vec::with_capacity(count);
        let mut tries = 0;
        while placed.len() < count && tries < count * 30 {
            tries += 1;
            // Smaller pieces at higher detail, so more of them fit.
            let big = (7.0 - 0.4 * self.detail as f32).max(2.5);
            let size = Vec2::new(self.rng.range(1.5, big), self.rng.range(1.5, big));
            let c = Vec2::new(
                self.rng.range(-HALF + 1.0 + size.x, HALF - 1.0 - size.x),
                self.rng.range(-HALF + 1.0 + size.y, HALF - 1.0 - size.y),
            );
            let rect = (c - 0.5 * size - 0.5, c + 0.5 * size + 0.5);
            if self.taken.iter().any(|t| overlaps(t, &rect))
                || placed.iter().any(|t| overlaps(t, &rect))
            {
                continue;
            }
            placed.push(rect);
            match self.rng.below(4) {
                0 => self.skid_vessel(c, size),
                1 => self.vertical_vessel(c, size),
                2 => self.transformer(c, size),
                _ => self.pump_set(c, size),
            }
            self.mesh.finish_object();
        }
    }

    fn skid_vessel(&mut self, c: Vec2, size: Vec2) {
        let along_x = size.x >= size.y;
        let (len, wid) = if along_x {
            (size.x, size.y)
        } else {
            (size.y, size.x)
        };
        let dir = if along_x { Vec3::X } else { Vec3::Z };
        let centre = Vec3::new(c.x, 0.0, c.y);
        self.mesh.aabox(
            centre - Vec3::new(0.5 * size.x, 0.0, 0.5 * size.y),
            centre + Vec3::new(0.5 * size.x, 0.3, 0.5 * size.y),
            STEEL,
        );
        let r = 0.4 * wid;
        let axis_y = 0.3 + 0.3 + r;
        let a = centre + Vec3::Y * axis_y - dir * (0.45 * len);
        let b = centre + Vec3::Y * axis_y + dir * (0.45 * len);
        let color = self.pipe_color();
        self.mesh
            .cylinder(a, b, r, self.seg_small, Caps::Both, color);
        for t in [0.25f32, 0.75] {
            let p = a.lerp(b, t);
            let side = if along_x { Vec3::Z } else { Vec3::X };
            self.mesh.aabox(
                Vec3::new(p.x, 0.3, p.z) - side * (0.6 * r) - dir * 0.15,
                Vec3::new(p.x, axis_y - 0.3 * r, p.z) + side * (0.6 * r) + dir * 0.15,
                STEEL,
            );
        }
        // A small riser at one end.
        let top = b + Vec3::Y * (r + 1.2);
        self.mesh.cylinder(
            b + Vec3::Y * (0.5 * r),
            top,
            0.08,
            self.seg_small,
            Caps::Top,
            color,
        );
    }

    fn vertical_vessel(&mut self, c: Vec2, size: Vec2) {
        let r = 0.45 * size.x.min(size.y);
        let h = self.rng.range(2.0, 9.0);
        let base = Vec3::new(c.x, 0.0, c.y);
        let rings = 2 + self.detail / 2;
        let mut profile = vec![[r, 0.0], [r, h]];
        for k in 1..=rings {
            let a = std::f32::consts::FRAC_PI_2 * k as f32 / rings as f32;
            profile.push([r * a.cos(), h + 0.5 * r * a.sin()]);
        }
        let color = self.pipe_color();
        self.mesh
            .lathe(base, Vec3::Y, &profile, self.seg_small, color);
        // Nozzle pipe out of the side, bending down to the ground.
        let out = Vec3::new(1.0, 0.0, 0.0);
        let p0 = base + Vec3::Y * (0.6 * h) + out * (0.8 * r);
        let p1 = p0 + out * (0.3 * r + 0.5);
        self.mesh
            .cylinder(p0, p1, 0.1, self.seg_small, Caps::None, STEEL);
        self.mesh.cylinder(
            Vec3::new(p1.x, 0.0, p1.z),
            p1 + Vec3::Y * 0.1,
            0.1,
            self.seg_small,
            Caps::Top,
            STEEL,
        );
    }

    fn transformer(&mut self, c: Vec2, size: Vec2) {
        let h = self.rng.range(1.5, 4.0);
        let lo = Vec3::new(c.x - 0.5 * size.x, 0.0, c.y - 0.5 * size.y);
        let hi = Vec3::new(c.x + 0.5 * size.x, h, c.y + 0.5 * size.y);
        let color = Vec3::new(0.45, 0.50, 0.45);
        self.mesh.aabox(lo, hi, color);
        // Cooling fins along the long sides.
        let fins = 3 + self.detail;
        let along_x = size.x >= size.y;
        for k in 0..fins {
            let t = (k as f32 + 0.5) / fins as f32;
            if along_x {
                let x = lo.x + t * size.x;
                for z in [lo.z - 0.3, hi.z] {
                    self.mesh.aabox(
                        Vec3::new(x - 0.04, 0.3, z),
                        Vec3::new(x + 0.04, h - 0.3, z + 0.3),
                        color * 0.8,
                    );
                }
            } else {
                let z = lo.z + t * size.y;
                for x in [lo.x - 0.3, hi.x] {
                    self.mesh.aabox(
                        Vec3::new(x, 0.3, z - 0.04),
                        Vec3::new(x + 0.3, h - 0.3, z + 0.04),
                        color * 0.8,
                    );
                }
            }
        }
        // Bushings on the roof.
        for k in 0..3 {
            let p = Vec3::new(
                lo.x + (k as f32 + 1.0) * 0.25 * size.x,
                h,
                0.5 * (lo.z + hi.z),
            );
            self.mesh.frustum(
                p,
                p + Vec3::Y * 1.2,
                0.15,
                0.06,
                self.seg_small,
                Caps::Top,
                Vec3::new(0.55, 0.35, 0.25),
            );
        }
    }

    fn pump_set(&mut self, c: Vec2, size: Vec2) {
        let centre = Vec3::new(c.x, 0.0, c.y);
        self.mesh.aabox(
            centre - Vec3::new(0.5 * size.x, 0.0, 0.5 * size.y),
            centre + Vec3::new(0.5 * size.x, 0.25, 0.5 * size.y),
            CONCRETE,
        );
        let pumps = 1 + self.rng.below(3);
        let color = self.pipe_color();
        for k in 0..pumps {
            let t = (k as f32 + 0.5) / pumps as f32 - 0.5;
            let p = centre + Vec3::new(t * size.x, 0.25, 0.0);
            let r = (0.3 * size.y).min(0.4 * size.x / pumps as f32).max(0.15);
            let axis = Vec3::Z * (0.35 * size.y);
            let hub = p + Vec3::Y * (r + 0.05);
            self.mesh
                .cylinder(hub - axis, hub + axis, r, self.seg_small, Caps::Both, color);
            // Discharge pipe straight up.
            let top = hub + Vec3::Y * (r + 1.5);
            self.mesh.cylinder(
                hub,
                top,
                0.12 * r.max(0.5),
                self.seg_small,
                Caps::Top,
                STEEL,
            );
        }
    }
}
