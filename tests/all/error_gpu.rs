//! The error m measured on the GPU, per pixel, against the analysis: in the paper's 2D
//! configuration (light perpendicular to the view, from above) the measured maximum must agree
//! with the plan's prediction (Eq. 5/7/9) within 10%. Receivers: a wall facing the camera just
//! beyond the near plane (where, for xi <= 0, both the z and the x error peak) or just before
//! the far plane. The same walls against closed forms that share no code with the prediction:
//! the orthographic map's, and LiSPSM's and TSM's from their papers' centres of projection.
//! Also: the ground truth by ray casting agrees with the shadow map where m is small.

use crate::common::gpu_or_skip;
use glam::DVec3;
use ssm::math::{Camera, Light, Method, MethodSettings, ShadowPlan, build_plan};
use ssm::platform::bench::misclassified;
use ssm::platform::headless::{Gpu, Target, read_measure_image, render_frame};
use ssm::render::error::ErrorStats;
use ssm::render::{GpuScene, RenderSettings, Renderer};
use ssm::scene::raycast::Raycaster;
use ssm::scene::{Scene, SceneKind};

const W: u32 = 320;
const H: u32 = 240;

/// A renderer, a W x H target and the scene's default camera for it.
fn renderer_target_camera(gpu: &Gpu, scene: &Scene) -> (Renderer, Target, Camera) {
    let renderer = Renderer::new(
        &gpu.device,
        &gpu.queue,
        ssm::platform::headless::COLOR_FORMAT,
    );
    let target = Target::new(&gpu.device, W, H);
    let cam = scene
        .camera
        .camera(f64::from(W) / f64::from(H), f64::from(H));
    (renderer, target, cam)
}

use ssm::scene::wall::wall;

fn camera() -> Camera {
    let mut c = Camera::look_at(DVec3::ZERO, DVec3::NEG_Z, DVec3::Y);
    c.near = 1.0;
    c.far = 100.0;
    c.fov_y = 60f64.to_radians();
    c.aspect = f64::from(W) / f64::from(H);
    c.height_px = f64::from(H);
    c
}

/// What every frame of the 2D setting is drawn with: a measuring renderer, its W x H target,
/// the camera and the render settings.
struct Rig<'a> {
    gpu: &'a Gpu,
    renderer: Renderer,
    target: Target,
    cam: Camera,
    rs: RenderSettings,
}

impl Rig<'_> {
    /// The error statistics of `plan` drawn over `scene`.
    fn stats(&mut self, scene: &Scene, plan: &ShadowPlan, what: &str) -> ErrorStats {
        let gs = GpuScene::new(&self.gpu.device, &self.gpu.queue, scene).expect("scene fits");
        let f = render_frame(
            self.gpu,
            &mut self.renderer,
            &self.target,
            &gs,
            plan,
            &self.cam,
            &self.rs,
        )
        .expect("frame");
        f.error.expect(what)
    }
}

#[test]
fn measured_max_m_matches_the_prediction_in_the_2d_setting() {
    let Some(gpu) = gpu_or_skip("measured_max_m_matches_the_prediction_in_the_2d_setting") else {
        return;
    };
    let renderer = Renderer::new(
        &gpu.device,
        &gpu.queue,
        ssm::platform::headless::COLOR_FORMAT,
    );
    assert!(renderer.can_measure(), "lavapipe has compute shaders");
    let mut rig = Rig {
        gpu: &gpu,
        renderer,
        target: Target::new(&gpu.device, W, H),
        cam: camera(),
        rs: RenderSettings {
            measure: true,
            ..Default::default()
        },
    };
    // Straight down, in the camera's vertical plane: the paper's Fig. 3.
    let light = Light {
        direction: DVec3::NEG_Y,
    };
    for (method, k, xi) in [
        (Method::Ssm, 1, 0.0),
        (Method::Ssm, 3, 0.0),
        (Method::Ssm, 2, -0.5),
        (Method::Lispsm, 1, 0.0),
        (Method::Uniform, 1, 0.0),
    ] {
        let settings = MethodSettings {
            method,
            k,
            xi,
            atlas_size: 1024,
            gutter: 0,
            // The plan asked for, as the analysis has it.
            adaptive: false,
            ..Default::default()
        };
        // The whole frustum (no bounds): the analysis is for alpha = far / near = 100.
        let plan = build_plan(&rig.cam, &light, None, &settings).expect("plan");
        check_near_wall(&mut rig, &plan, &settings);
        if method != Method::Uniform {
            check_far_wall(&mut rig, &plan, &settings);
        }
    }
}

/// The wall just beyond the near plane: it fills the view, and the frame's and each
/// subdivision's measured maximum m agree with their predictions.
fn check_near_wall(rig: &mut Rig, plan: &ShadowPlan, settings: &MethodSettings) {
    let (method, k, xi) = (settings.method, settings.k, settings.xi);
    let e = rig.stats(&wall(1.0005), plan, "error statistics");
    if e.pixels == 0 {
        let (_, _, px) = read_measure_image(rig.gpu, &rig.renderer).expect("img");
        let cov = px.iter().filter(|p| p.drawn).count();
        let c = px[(H / 2 * W + W / 2) as usize];
        panic!("coverage {cov}, centre {c:?}, stats {e:?}");
    }
    assert!(
        e.pixels as f64 > 0.95 * f64::from(W * H),
        "the wall fills the view: {}",
        e.pixels
    );
    let predicted = plan.predicted_max_m;
    let rel = (e.max_m - predicted).abs() / predicted;
    assert!(
        rel <= 0.10,
        "{method:?} k {k} xi {xi}: measured max m {:.4}, predicted {predicted:.4} ({:.1}% off)",
        e.max_m,
        100.0 * rel
    );
    // Per subdivision: the largest of their maxima is the frame's; each is its
    // prediction's where the error is even along the depth (xi = 0: at the near wall as
    // anywhere), and never above it by more than the tolerance.
    let by_sub = &e.max_m_by_subdivision[..plan.subdivisions.len()];
    assert_eq!(by_sub.iter().copied().fold(0.0, f64::max), e.max_m);
    assert!(
        e.max_m_by_subdivision[plan.subdivisions.len()..]
            .iter()
            .all(|&m| m == 0.0)
    );
    for (i, (&m, s)) in by_sub.iter().zip(&plan.subdivisions).enumerate() {
        let p = s.predicted.m_max;
        if m == 0.0 {
            continue; // not on the wall
        }
        let close = if xi == 0.0 {
            (m - p).abs() <= 0.10 * p
        } else {
            m <= 1.10 * p
        };
        assert!(
            close,
            "{method:?} k {k} xi {xi}, subdivision {i}: measured {m:.4}, predicted {p:.4}"
        );
    }
    // Statistics are consistent.
    assert!(e.mean_m <= e.max_m && e.p95_m <= e.p99_m && e.p99_m <= e.max_m * 1.04);
    assert!((0.0..=1.0).contains(&e.frac_m_gt_1));
}

/// The wall just before the far plane: for xi = 0, the paper's per-axis measure there against
/// the largest predicted m_y.
fn check_far_wall(rig: &mut Rig, plan: &ShadowPlan, settings: &MethodSettings) {
    let (method, k, xi) = (settings.method, settings.k, settings.xi);
    // Near the far plane the z error (Eq. 2 at z = alpha) peaks too for xi = 0.
    let e = rig.stats(&wall(99.0), plan, "stats");
    let m_y = plan
        .subdivisions
        .iter()
        // The z error lies along the warp's s axis: atlas y, or x in a turned rect.
        .map(|s| {
            if s.transposed {
                s.predicted.m_x
            } else {
                s.predicted.m_y
            }
        })
        .fold(0.0, f64::max);
    if xi == 0.0 {
        // m_y is the paper's per-axis measure: compare with its measured twin.
        let rel = (e.max_m_paper - m_y).abs() / m_y;
        assert!(
            rel <= 0.10,
            "{method:?} k {k}: far wall max m (paper's measure) {:.4} vs m_y {m_y:.4}",
            e.max_m_paper
        );
        assert!(e.max_m >= e.max_m_paper * (1.0 - 1e-5));
    }
}

#[test]
fn ray_cast_ground_truth_agrees_where_the_error_is_small() {
    let Some(gpu) = gpu_or_skip("ray_cast_ground_truth_agrees_where_the_error_is_small") else {
        return;
    };
    let scene = Scene::build(SceneKind::Boxes, 0);
    let rc = Raycaster::new(&scene);
    let (mut renderer, target, cam) = renderer_target_camera(&gpu, &scene);
    let light = Light::from_view_angle(&cam, 45f64.to_radians(), 60f64.to_radians());
    let rs = RenderSettings {
        measure: true,
        ..Default::default()
    };
    let mut rates = Vec::new();
    for atlas in [256, 4096] {
        let settings = MethodSettings {
            method: Method::Ssm,
            k: 2,
            atlas_size: atlas,
            ..Default::default()
        };
        let plan = build_plan(&cam, &light, Some(&scene.bounds), &settings).expect("plan");
        let gs = GpuScene::new(&gpu.device, &gpu.queue, &scene).expect("scene fits");
        render_frame(&gpu, &mut renderer, &target, &gs, &plan, &cam, &rs).expect("frame");
        let truth = misclassified(
            &gpu,
            &renderer,
            &rc,
            &cam,
            &light,
            &plan,
            1.0,
            scene.bounds.diagonal(),
        )
        .expect("ground truth");
        // Every drawn surface point is one the plan shadows.
        assert_eq!(truth.uncovered, 0.0, "{:?}", truth.first_uncovered);
        rates.push(truth.misclassified);
    }
    // A 4096 atlas: nearly every pixel right; a 256 atlas (higher m): more wrong.
    assert!(rates[1] < 0.02, "misclassified at 4096: {:.4}", rates[1]);
    assert!(
        rates[0] > rates[1],
        "lower m must mean fewer misclassified pixels: {rates:?}"
    );
}

#[test]
fn visible_depth_range_matches_ray_casting_and_tightens_the_plan() {
    let Some(gpu) = gpu_or_skip("visible_depth_range_matches_ray_casting_and_tightens_the_plan")
    else {
        return;
    };
    // The forest's trail camera stands inside the scene bounds: bounds alone fit near to the
    // near plane, the drawn pixels start metres away.
    let scene = Scene::build(SceneKind::Forest, 0);
    let rc = Raycaster::new(&scene);
    let (mut renderer, target, cam) = renderer_target_camera(&gpu, &scene);
    let light = scene.default_light(&cam);
    let settings = MethodSettings {
        method: Method::Ssm,
        k: 3,
        atlas_size: 1024,
        ..Default::default()
    };
    let bounds_plan = build_plan(&cam, &light, Some(&scene.bounds), &settings).expect("plan");
    let gs = GpuScene::new(&gpu.device, &gpu.queue, &scene).expect("scene fits");
    let rs = RenderSettings {
        depth_range: true,
        ..Default::default()
    };
    let f =
        render_frame(&gpu, &mut renderer, &target, &gs, &bounds_plan, &cam, &rs).expect("frame");
    let (lo, hi) = f.visible_depth.expect("a visible depth range");
    // Ray-cast view depths of the pixel centres.
    let (mut rlo, mut rhi) = (f64::INFINITY, 0.0f64);
    for y in 0..H {
        for x in 0..W {
            let nx = 2.0 * (f64::from(x) + 0.5) / f64::from(W) - 1.0;
            let ny = 1.0 - 2.0 * (f64::from(y) + 0.5) / f64::from(H);
            let dir = (cam.point_at(nx, ny, 1.0) - cam.position).normalize();
            if let Some(hit) = rc.primary(cam.position, dir) {
                let z = cam.view_depth(hit.position);
                if z <= cam.far {
                    rlo = rlo.min(z);
                    rhi = rhi.max(z);
                }
            }
        }
    }
    assert!(
        (lo - rlo).abs() <= 0.01 * rlo && (hi - rhi).abs() <= 0.01 * rhi,
        "GPU range ({lo}, {hi}) vs ray cast ({rlo}, {rhi})"
    );
    assert!(
        bounds_plan.near < 0.5 * lo,
        "bounds plan near {}",
        bounds_plan.near
    );
    let plan =
        ssm::math::build_plan_visible(&cam, &light, Some(&scene.bounds), Some((lo, hi)), &settings)
            .expect("plan");
    let margin = ssm::math::VISIBLE_MARGIN;
    assert!(
        (plan.near - lo * (1.0 - margin)).abs() < 1e-9 * lo,
        "near {}",
        plan.near
    );
    assert!(plan.far <= hi * (1.0 + margin) + 1e-9, "far {}", plan.far);
    // A tighter fit must lower the error bound and the measured error.
    assert!(
        plan.predicted_max_m < 0.8 * bounds_plan.predicted_max_m,
        "{} vs {}",
        plan.predicted_max_m,
        bounds_plan.predicted_max_m
    );
    let measured = |p: &ssm::math::ShadowPlan, r: &mut Renderer| {
        let rs = RenderSettings {
            measure: true,
            ..Default::default()
        };
        render_frame(&gpu, r, &target, &gs, p, &cam, &rs)
            .expect("frame")
            .error
            .expect("stats")
            .max_m
    };
    let (m_bounds, m_visible) = (
        measured(&bounds_plan, &mut renderer),
        measured(&plan, &mut renderer),
    );
    assert!(m_visible < 0.8 * m_bounds, "{m_visible} vs {m_bounds}");
    // Nothing drawn: no range.
    let empty = Scene {
        objects: Vec::new(),
        ..wall(50.0)
    };
    let gs = GpuScene::new(&gpu.device, &gpu.queue, &empty).expect("scene fits");
    let f =
        render_frame(&gpu, &mut renderer, &target, &gs, &bounds_plan, &cam, &rs).expect("frame");
    assert_eq!(f.visible_depth, None);
}

#[test]
fn no_default_is_measured_worse_than_the_uniform_map() {
    // The property test in tests/all/fairness.rs holds for the predictions; here the measured max m
    // on the GPU, for the default settings of each method, on the city street and the forest
    // trail at a few light-view angles (the visible pixels only; near and far fitted to the
    // visible depth range, as the bench and the app do).
    let Some(gpu) = gpu_or_skip("no_default_is_measured_worse_than_the_uniform_map") else {
        return;
    };
    let mut report = Vec::new();
    for kind in [SceneKind::City, SceneKind::Forest] {
        let scene = Scene::build(kind, 0);
        let gs = GpuScene::new(&gpu.device, &gpu.queue, &scene).expect("scene fits");
        let (mut renderer, target, cam) = renderer_target_camera(&gpu, &scene);
        let probe = build_plan(
            &cam,
            &scene.default_light(&cam),
            Some(&scene.bounds),
            &MethodSettings::default(),
        )
        .expect("plan");
        let depth = RenderSettings {
            depth_range: true,
            ..Default::default()
        };
        let visible = render_frame(&gpu, &mut renderer, &target, &gs, &probe, &cam, &depth)
            .expect("frame")
            .visible_depth;
        assert!(
            visible.is_some(),
            "lavapipe has compute: a visible depth range"
        );
        for angle in [5.0f64, 45.0, 90.0] {
            let light = Light::from_view_angle(
                &cam,
                angle.to_radians(),
                scene.light_azimuth_deg.to_radians(),
            );
            let mut measure = |method, k| {
                let settings = MethodSettings {
                    method,
                    k,
                    atlas_size: 1024,
                    ..Default::default()
                };
                let plan = ssm::math::build_plan_visible(
                    &cam,
                    &light,
                    Some(&scene.bounds),
                    visible,
                    &settings,
                )
                .expect("plan");
                let rs = RenderSettings {
                    measure: true,
                    ..Default::default()
                };
                render_frame(&gpu, &mut renderer, &target, &gs, &plan, &cam, &rs)
                    .expect("frame")
                    .error
                    .expect("stats")
                    .max_m
            };
            let uniform = measure(Method::Uniform, 1);
            for (method, k) in [
                (Method::Lispsm, 1),
                (Method::Tsm, 1),
                (Method::Cascades, 4),
                (Method::Ssm, 3),
            ] {
                let m = measure(method, k);
                report.push(format!(
                    "{} {angle} {method:?}: {m:.3} vs uniform {uniform:.3}",
                    kind.name()
                ));
                assert!(
                    m <= 1.05 * uniform,
                    "{} at {angle} deg: {method:?} measured max m {m:.3} vs uniform {uniform:.3}",
                    kind.name()
                );
            }
        }
    }
    eprintln!("{}", report.join("\n"));
}

#[test]
fn the_renderer_refuses_an_atlas_larger_than_the_device_allows() {
    let Some(gpu) = crate::common::gpu_or_skip("refuses_large_atlas") else {
        return;
    };
    let mut renderer = Renderer::new(
        &gpu.device,
        &gpu.queue,
        ssm::platform::headless::COLOR_FORMAT,
    );
    let target = Target::new(&gpu.device, 64, 48);
    let scene = Scene::build(SceneKind::Boxes, 0);
    let gs = GpuScene::new(&gpu.device, &gpu.queue, &scene).expect("scene fits");
    let cam = scene.camera.camera(4.0 / 3.0, 48.0);
    let light = scene.default_light(&cam);
    let settings = MethodSettings {
        method: Method::Uniform,
        atlas_size: 512,
        ..Default::default()
    };
    let mut plan = build_plan(&cam, &light, Some(&scene.bounds), &settings).expect("plan");
    let rs = RenderSettings::default();
    assert!(render_frame(&gpu, &mut renderer, &target, &gs, &plan, &cam, &rs).is_ok());
    plan.atlas_size = renderer.max_atlas() + 1;
    let err = render_frame(&gpu, &mut renderer, &target, &gs, &plan, &cam, &rs)
        .err()
        .expect("refused");
    assert!(err.contains("larger than this device allows"), "{err}");
    assert_eq!(err.lines().count(), 1);
}

/// The GPU's m against a closed form that shares nothing with the plan's prediction: a
/// uniform (orthographic) map with the light along the view direction, fitted to the whole
/// frustum, covers the far plane's rectangle, `2 far tan(fov_x / 2)` wide, with `N` texels:
/// a texel is `2 far tan(fov_x / 2) / N` across in the light plane, which a wall facing the
/// light at depth `d` receives unchanged. A pixel's beam there is `2 d tan(fov_x / 2) / W`
/// across (a plane parallel to the image is seen undistorted, so every pixel's beam is that
/// wide, up to the beam's tilt, under 0.4% at this field of view). So
/// `m = (far / d) W / N` everywhere on the wall, and the measured max and mean must agree
/// with it to 1%.
#[test]
fn measured_m_of_an_orthographic_map_over_a_wall_is_the_closed_form() {
    let Some(gpu) = gpu_or_skip("measured_m_of_an_orthographic_map_is_the_closed_form") else {
        return;
    };
    let mut renderer = Renderer::new(
        &gpu.device,
        &gpu.queue,
        ssm::platform::headless::COLOR_FORMAT,
    );
    let target = Target::new(&gpu.device, W, H);
    let mut cam = camera();
    cam.fov_y = 10f64.to_radians();
    let light = Light {
        direction: cam.forward,
    };
    let rs = RenderSettings {
        measure: true,
        ..Default::default()
    };
    for (atlas, d) in [(1024u32, 50.0), (512, 50.0), (1024, 10.0)] {
        let settings = MethodSettings {
            method: Method::Uniform,
            atlas_size: atlas,
            gutter: 0,
            adaptive: false,
            ..Default::default()
        };
        let plan = build_plan(&cam, &light, None, &settings).expect("plan");
        let gs = GpuScene::new(&gpu.device, &gpu.queue, &wall(d)).expect("scene fits");
        let f = render_frame(&gpu, &mut renderer, &target, &gs, &plan, &cam, &rs).expect("frame");
        let e = f.error.expect("error statistics");
        assert!(e.pixels as f64 > 0.95 * f64::from(W * H), "{}", e.pixels);
        let expected = (cam.far / d) * f64::from(W) / f64::from(atlas);
        for (what, m) in [("max", e.max_m), ("mean", e.mean_m)] {
            let rel = (m - expected).abs() / expected;
            eprintln!("atlas {atlas}, wall at {d}: {what} m {m:.5}, closed form {expected:.5}");
            assert!(
                rel <= 0.01,
                "atlas {atlas}, wall at {d}: {what} m {m:.5} against the closed form \
                 {expected:.5} ({:.2}% off)",
                100.0 * rel
            );
        }
    }
}

/// A perspective shadow map of the paper's 2D setting (camera at the origin looking down -z,
/// light straight down), written from the methods' own papers and sharing no code with the
/// plan: the light plane is (x, z); the centre of projection lies on the view axis `apex`
/// before the near plane; the map's depth axis runs from the near plane (0) to the far plane
/// (1) by the perspective's normalised depth `s = (1/n' - 1/D) / (1/n' - 1/f')`, with `D` the
/// distance from the centre along the axis, `n' = apex`, `f' = apex + far - near`; its lateral
/// axis is the angle `x / D`, fitted to the frustum's projection (the trapezoid of half-widths
/// `near tan(fov_x/2)` and `far tan(fov_x/2)`), whichever end is wider from the centre.
struct PaperWarp {
    cam: Camera,
    apex: f64,
    atlas: f64,
}

impl PaperWarp {
    /// Atlas texel coordinates of a world point.
    fn texel(&self, p: DVec3) -> glam::DVec2 {
        let (near, far) = (self.cam.near, self.cam.far);
        let tan_x = self.cam.aspect * (0.5 * self.cam.fov_y).tan();
        let (n1, f1) = (self.apex, self.apex + far - near);
        let dist = self.apex + (-p.z - near);
        let half = (tan_x * near / n1).max(tan_x * far / f1);
        let a = 0.5 * (p.x / dist / half + 1.0);
        let s = (1.0 / n1 - 1.0 / dist) / (1.0 / n1 - 1.0 / f1);
        glam::DVec2::new(a, s) * self.atlas
    }

    /// m at a world point: the texel's largest extent perpendicular to the light (the longest
    /// world step of one texel, `1 / sigma_min` of the texel coordinates' Jacobian over the
    /// light plane, by central differences) over the pixel's beam width `z 2 tan(fov_y/2) / H`.
    fn m(&self, p: DVec3) -> f64 {
        let h = 1e-4 * p.length();
        let d = |e: DVec3| (self.texel(p + h * e) - self.texel(p - h * e)) / (2.0 * h);
        let (jx, jz) = (d(DVec3::X), d(DVec3::Z));
        // J^T J, symmetric 2x2 over (x, z); its smallest eigenvalue is sigma_min^2.
        let (a, b, c) = (jx.dot(jx), jz.dot(jz), jx.dot(jz));
        let lambda_min = 0.5 * (a + b) - (0.25 * (a - b) * (a - b) + c * c).sqrt();
        let pixel = -p.z * 2.0 * (0.5 * self.cam.fov_y).tan() / self.cam.height_px;
        1.0 / lambda_min.sqrt() / pixel
    }

    /// The largest and the mean m over the pixel centres of a wall at view depth `depth` that
    /// fills the view (m does not change along y: the light runs along it).
    fn over_wall(&self, depth: f64) -> (f64, f64) {
        let w = self.cam.height_px * self.cam.aspect;
        let ms: Vec<f64> = (0..w.round() as u32)
            .map(|x| {
                let nx = 2.0 * (f64::from(x) + 0.5) / w - 1.0;
                self.m(self.cam.point_at(nx, 0.0, depth))
            })
            .collect();
        let max = ms.iter().copied().fold(0.0, f64::max);
        (max, ms.iter().sum::<f64>() / ms.len() as f64)
    }
}

/// The GPU's m of the warped single maps against closed forms that share nothing with the
/// plan's prediction (which the 2D test above compares with, and which takes its warp from
/// the same code as the GPU): in the 2D setting (gamma = 90 degrees, near 1, far 100) the
/// centre of projection of each method from its own paper, the map from [`PaperWarp`].
/// - LiSPSM (Wimmer et al. 2004, Eq. for gamma = 90): `n_opt = z_n + sqrt(z_n z_f)` = 11.
/// - TSM (Martin and Tan 2004): with the trapezoid's height `lambda = far - near`, the focus
///   `delta'` past the near line and the 80% rule `xi = -0.6`, the centre is
///   `eta = lambda delta' (1 + xi) / (lambda - 2 delta' - lambda xi)` before the near line;
///   the focus at view depth `near (far/near)^0.7` (the default `tsm_focus`).
///
/// Walls at three depths: the measured max and mean m must agree with the closed form to 0.2%
/// (the closed form is evaluated at the pixel centres, exactly, so only the GPU's f32 is left:
/// they agree to 5 digits).
#[test]
fn measured_m_of_lispsm_and_tsm_over_a_wall_is_their_papers_closed_form() {
    let Some(gpu) = gpu_or_skip("measured_m_of_lispsm_and_tsm_is_the_closed_form") else {
        return;
    };
    let mut renderer = Renderer::new(
        &gpu.device,
        &gpu.queue,
        ssm::platform::headless::COLOR_FORMAT,
    );
    let target = Target::new(&gpu.device, W, H);
    let cam = camera();
    let light = Light {
        direction: DVec3::NEG_Y,
    };
    let rs = RenderSettings {
        measure: true,
        ..Default::default()
    };
    let (near, far) = (cam.near, cam.far);
    let lambda = far - near;
    let delta = near * (far / near).powf(0.7) - near;
    let xi = -0.6;
    let eta = lambda * delta * (1.0 + xi) / (lambda - 2.0 * delta - lambda * xi);
    let atlas = 1024u32;
    for (method, apex) in [
        (Method::Lispsm, near + (near * far).sqrt()),
        (Method::Tsm, eta),
    ] {
        let warp = PaperWarp {
            cam,
            apex,
            atlas: f64::from(atlas),
        };
        if method == Method::Tsm {
            // The 80% rule, by the fresh map: the focus lands on the 80% line.
            let s = warp.texel(cam.point_at(0.0, 0.0, near + delta)).y / f64::from(atlas);
            assert!((s - 0.8).abs() < 1e-9, "the focus at {s}");
        }
        let settings = MethodSettings {
            method,
            atlas_size: atlas,
            gutter: 0,
            adaptive: false,
            ..Default::default()
        };
        let plan = build_plan(&cam, &light, None, &settings).expect("plan");
        for d in [1.0005, 10.0, 99.0] {
            let gs = GpuScene::new(&gpu.device, &gpu.queue, &wall(d)).expect("scene fits");
            let f =
                render_frame(&gpu, &mut renderer, &target, &gs, &plan, &cam, &rs).expect("frame");
            let e = f.error.expect("error statistics");
            assert!(e.pixels as f64 > 0.95 * f64::from(W * H), "{}", e.pixels);
            let (max, mean) = warp.over_wall(d);
            for (what, m, expected) in [("max", e.max_m, max), ("mean", e.mean_m, mean)] {
                let rel = (m - expected).abs() / expected;
                eprintln!("{method:?}, wall at {d}: {what} m {m:.5}, closed form {expected:.5}");
                assert!(
                    rel <= 0.002,
                    "{method:?}, wall at {d}: {what} m {m:.5} against the closed form \
                     {expected:.5} ({:.2}% off)",
                    100.0 * rel
                );
            }
        }
    }
}
