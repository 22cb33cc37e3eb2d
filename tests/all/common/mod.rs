//! Helpers shared by the integration tests: the math checks, and the GPU (or a skip).
#![allow(dead_code)]

pub mod gltf_files;

use glam::DVec3;
use ssm::math::{Aabb, Camera, ShadowPlan};

/// A tiny deterministic generator (splitmix64), so failures reproduce.
pub struct Rng(pub u64);

impl Rng {
    pub fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }
    pub fn unit(&mut self) -> f64 {
        (self.next_u64() >> 11) as f64 / (1u64 << 53) as f64
    }
    pub fn range(&mut self, lo: f64, hi: f64) -> f64 {
        lo + (hi - lo) * self.unit()
    }
    /// A uniformly distributed unit vector (rejection sampling in the unit ball).
    pub fn unit_vector(&mut self) -> DVec3 {
        loop {
            let v = DVec3::new(
                self.range(-1.0, 1.0),
                self.range(-1.0, 1.0),
                self.range(-1.0, 1.0),
            );
            if v.length() <= 1.0
                && let Some(u) = v.try_normalize()
            {
                return u;
            }
        }
    }
}

/// Points of the view frustum: the 8 corners, the near and far centres, edge midpoints, and
/// `random` points spread over depth both linearly and logarithmically.
pub fn frustum_points(camera: &Camera, random: usize, rng: &mut Rng) -> Vec<DVec3> {
    let (n, f) = (camera.near, camera.far);
    let mut pts = Vec::new();
    for z in [n, f, 0.5 * (n + f), (n * f).sqrt()] {
        pts.extend(camera.corners_at(z));
        pts.push(camera.point_at(0.0, 0.0, z));
        for (x, y) in [(0.0, 1.0), (0.0, -1.0), (1.0, 0.0), (-1.0, 0.0)] {
            pts.push(camera.point_at(x, y, z));
        }
    }
    for i in 0..random {
        let t = rng.unit();
        let z = if i % 2 == 0 {
            n * (f / n).powf(t)
        } else {
            n + (f - n) * t
        };
        let x = rng.range(-1.0, 1.0);
        let y = rng.range(-1.0, 1.0);
        pts.push(camera.point_at(x, y, z));
    }
    pts
}

/// [`ShadowPlan::check_point`], the library's check, as the tests call it.
pub fn check_point(plan: &ShadowPlan, p: DVec3, scale: f64) -> Result<(), String> {
    plan.check_point(p, scale)
}

/// Rectangles are disjoint and inside the atlas.
pub fn check_rects(plan: &ShadowPlan) -> Result<(), String> {
    let subs = &plan.subdivisions;
    if plan.settings.method.always_paged() {
        // Virtual rectangles (one square per level, its pages allocated later): all of one
        // size, the fallback map inside the atlas below them.
        let side = subs.first().map(|s| s.rect);
        for (i, s) in subs.iter().enumerate() {
            let r = s.rect;
            if plan.fallback == Some(i) {
                if r.x + r.w > plan.atlas_size || r.y + r.h > plan.atlas_size {
                    return Err(format!(
                        "fallback {r:?} not inside atlas {}",
                        plan.atlas_size
                    ));
                }
            } else if Some(r) != side || r.w == 0 {
                return Err(format!("level rect {r:?} against {side:?}"));
            }
        }
        return Ok(());
    }
    for (i, a) in subs.iter().enumerate() {
        let r = a.rect;
        if r.w == 0 || r.h == 0 || r.x + r.w > plan.atlas_size || r.y + r.h > plan.atlas_size {
            return Err(format!("rect {r:?} not inside atlas {}", plan.atlas_size));
        }
        for b in &subs[i + 1..] {
            if r.overlaps(&b.rect) {
                return Err(format!("rects {r:?} and {:?} overlap", b.rect));
            }
        }
    }
    Ok(())
}

/// Everything in the plan is finite and every error finite and non-negative.
pub fn check_finite(plan: &ShadowPlan) -> Result<(), String> {
    if !plan.is_finite() {
        return Err("non-finite value in plan".into());
    }
    for s in &plan.subdivisions {
        let m = s.predicted.m_max;
        if !(m.is_finite() && m >= 0.0) {
            return Err(format!("{}: predicted m {m}", s.region.label()));
        }
    }
    Ok(())
}

/// Whether `p` lies in `camera`'s view frustum, within a relative `1e-9` of its planes.
pub fn in_frustum(camera: &Camera, p: DVec3) -> bool {
    let z = camera.view_depth(p);
    let v = p - camera.position;
    let slack = 1.0 + 1e-9;
    z >= camera.near / slack
        && z <= camera.far * slack
        && v.dot(camera.right()).abs() <= z * camera.tan_half_fov_x() * slack
        && v.dot(camera.up).abs() <= z * camera.tan_half_fov_y() * slack
}

/// Points of the box `bounds` that lie in `camera`'s frustum: its centre and `random` points
/// spread over it, those of them in the frustum. For a box that a frustum's sample points can
/// all miss (a thin or small one), these are what is left to check.
pub fn bounds_points(camera: &Camera, bounds: &Aabb, random: usize, rng: &mut Rng) -> Vec<DVec3> {
    let (lo, hi) = (bounds.min, bounds.max);
    std::iter::once(0.5 * (lo + hi))
        .chain((0..random).map(|_| {
            DVec3::new(
                rng.range(lo.x, hi.x),
                rng.range(lo.y, hi.y),
                rng.range(lo.z, hi.z),
            )
        }))
        .filter(|p| in_frustum(camera, *p))
        .collect()
}

/// Coverage of the frustum (clipped to `bounds`) by `plan`: the frustum's sample points in
/// `bounds` and `bounds`' points in the frustum. Returns how many points it checked; a check
/// of no point is an error, not a pass (the caller's frustum and bounds must meet).
pub fn check_coverage(
    plan: &ShadowPlan,
    camera: &Camera,
    bounds: Option<&Aabb>,
    random: usize,
    rng: &mut Rng,
) -> Result<usize, String> {
    check_finite(plan)?;
    check_rects(plan)?;
    let scale =
        bounds.map_or(camera.far, |b| b.diagonal().max(camera.far)) + camera.position.length();
    let mut pts: Vec<DVec3> = frustum_points(camera, random, rng)
        .into_iter()
        .filter(|p| bounds.is_none_or(|b| b.contains(*p, 0.0)))
        .collect();
    if let Some(b) = bounds {
        pts.extend(bounds_points(camera, b, 64, rng));
    }
    if pts.is_empty() {
        return Err("checked no point: the frustum and the bounds do not meet".into());
    }
    if plan.subdivisions.is_empty() {
        return Err(format!("no subdivisions but {} receivers", pts.len()));
    }
    for p in &pts {
        let p = *p;
        check_point(plan, p, scale)?;
        // Exactly once, counted over the regions themselves rather than through `select`
        // (which gives a point in no region the nearest one): some region holds it, within
        // rounding of its selection planes (check_point: at most one strictly inside).
        let holding = plan
            .subdivisions
            .iter()
            .filter(|s| ssm::math::plan::output::selection_score(s, p) >= -1e-9 * scale)
            .count();
        if holding == 0 {
            return Err(format!("{p} is in no subdivision's region"));
        }
    }
    Ok(pts.len())
}

/// Whether a missing prerequisite must fail the test instead of skipping it: in CI
/// (`CI=true`) and under `SSM_REQUIRE_ALL=1` (what `.ci/run`, the README's test command, sets).
pub fn skipping_forbidden() -> bool {
    std::env::var("CI").is_ok_and(|v| v == "true")
        || std::env::var("SSM_REQUIRE_ALL").is_ok_and(|v| v == "1")
}

/// Skips `test` for `why` (a missing prerequisite): fails where skipping is forbidden, else says
/// so on standard error and appends a line to the file `SSM_SKIP_LOG` names, so that the gate's
/// last line counts the skipped tests (see `.ci/check`).
pub fn skip(test: &str, why: &str) {
    assert!(
        !skipping_forbidden(),
        "{test}: prerequisite missing ({why}), and skipping is not allowed here"
    );
    eprintln!("SKIPPED {test}: {why}");
    if let Some(log) = std::env::var_os("SSM_SKIP_LOG") {
        use std::io::Write;
        let line = format!("{test}: {}\n", why.lines().next().unwrap_or(why));
        let _ = std::fs::OpenOptions::new()
            .create(true)
            .append(true)
            .open(log)
            .and_then(|mut f| f.write_all(line.as_bytes()));
    }
}

/// The GPU, or `None` (after [`skip`]ping) where there is none and skipping is allowed.
/// The demo's app with `settings` on `gpu`, drawing into the headless colour format.
pub fn app(gpu: &ssm::platform::headless::Gpu, settings: ssm::ui::AppSettings) -> ssm::app::App {
    ssm::app::App::new(
        &gpu.device,
        &gpu.queue,
        ssm::platform::headless::COLOR_FORMAT,
        settings,
    )
    .expect("the app")
}

/// A device with `limits` (of the same adapter as [`gpu_or_skip`]), where it opens.
#[allow(dead_code)]
pub fn gpu_with_limits(limits: wgpu::Limits) -> Option<ssm::platform::headless::Gpu> {
    ssm::platform::headless::Gpu::with_limits(Some(limits)).ok()
}

pub fn gpu_or_skip(test: &str) -> Option<ssm::platform::headless::Gpu> {
    match ssm::platform::headless::Gpu::new() {
        Ok(g) => Some(g),
        Err(e) => {
            skip(
                test,
                &format!("no GPU adapter ({e}); install mesa-vulkan-drivers"),
            );
            None
        }
    }
}

/// The pages' marks of `points` on the CPU ([`ssm::math::pages::marks::cpu_marks`]).
pub fn cpu_marks(
    plan: &ShadowPlan,
    cam: &Camera,
    points: &[DVec3],
) -> ssm::math::plan::pages::PageNeeds {
    ssm::math::pages::marks::cpu_marks(plan, cam, points)
}
