//! The visible pixels' bounds (`--fit samples`): the GPU reduction against a CPU reduction of
//! the same depth buffer, and the fitted plan drawn end to end covering every pixel (the
//! ray-cast ground truth) at a lower measured error than the plan it was fitted from.

use crate::common::gpu_or_skip;
use ssm::math::build::samples::{SELECT_TOLERANCE, SampleBox, Samples, boxes_from_points};
use ssm::math::{Camera, Method, MethodSettings, ShadowPlan, build_plan, build_plan_samples};
use ssm::platform::bench::misclassified;
use ssm::platform::headless::{Frame, Gpu, Target, depth_points, read_depth_image, render_frame};
use ssm::render::sample_bounds::SampleRead;
use ssm::render::{GpuScene, RenderSettings, Renderer};
use ssm::scene::raycast::Raycaster;
use ssm::scene::{Scene, SceneKind};

const W: u32 = 256;
const H: u32 = 192;

struct Setup {
    gpu: Gpu,
    renderer: Renderer,
    target: Target,
    scene: Scene,
    gs: GpuScene,
    cam: Camera,
}

fn setup(test: &str, kind: SceneKind) -> Option<Setup> {
    let gpu = gpu_or_skip(test)?;
    let renderer = Renderer::new(
        &gpu.device,
        &gpu.queue,
        ssm::platform::headless::COLOR_FORMAT,
    );
    let target = Target::new(&gpu.device, W, H);
    let scene = Scene::build(kind, 0);
    let gs = GpuScene::new(&gpu.device, &gpu.queue, &scene).expect("scene");
    let cam = scene
        .camera
        .camera(f64::from(W) / f64::from(H), f64::from(H));
    Some(Setup {
        gpu,
        renderer,
        target,
        scene,
        gs,
        cam,
    })
}

fn boxes_on_gpu(s: &mut Setup, plan: &ShadowPlan) -> Vec<Option<SampleBox>> {
    let rs = RenderSettings {
        sample_bounds: true,
        ..Default::default()
    };
    let f = render_frame(&s.gpu, &mut s.renderer, &s.target, &s.gs, plan, &s.cam, &rs)
        .expect("a frame");
    f.samples.expect("the reduction ran").boxes
}

/// On the city at 45 degrees, SSM k 3 and cascades k 4: per subdivision, the GPU's box holds
/// the CPU's (the GPU brackets each depth by 2 ulps and rounds in f32) and is no more than a
/// quarter texel and 0.1% of the depths larger; the pixel counts agree within 1%, and every drawn pixel
/// is counted.
#[test]
fn the_gpu_reduction_agrees_with_a_cpu_reduction_of_the_same_depth_buffer() {
    let Some(mut s) = setup("sample_bounds_reduction", SceneKind::City) else {
        return;
    };
    for (method, k) in [(Method::Ssm, 3), (Method::Cascades, 4)] {
        let light = ssm::math::Light::from_view_angle(&s.cam, 45f64.to_radians(), 0.5);
        let settings = MethodSettings {
            method,
            k,
            ..Default::default()
        };
        let plan = build_plan(&s.cam, &light, Some(&s.scene.bounds), &settings).expect("plan");
        let gpu = boxes_on_gpu(&mut s, &plan);
        let (w, h, depth) = read_depth_image(&s.gpu, &s.renderer).expect("depth");
        assert_eq!((w, h), (W, H));
        let points = depth_points(&s.cam, (W, H), &depth);
        assert!(points.len() > 10_000, "{} pixels drawn", points.len());
        let cpu = boxes_from_points(&plan, s.cam.position, s.cam.forward, &points);
        assert_eq!(gpu.len(), plan.subdivisions.len());
        let counted: u64 = gpu.iter().flatten().map(|b| b.pixels).sum();
        assert!(
            counted >= points.len() as u64,
            "{counted} of {} pixels",
            points.len()
        );
        for (i, (g, c)) in gpu.iter().zip(&cpu).enumerate() {
            let label = plan.subdivisions[i].region.label();
            match (g, c) {
                (None, None) => {}
                (Some(g), Some(c)) => {
                    let (gp, cp) = (g.pixels as f64, c.pixels as f64);
                    assert!(
                        (gp - cp).abs() <= 0.01 * cp + 2.0,
                        "{label}: {gp} against {cp}"
                    );
                    let t = 1e-3;
                    assert!(
                        g.texel_lo.cmple(c.texel_lo + t).all(),
                        "{label}: {g:?} {c:?}"
                    );
                    assert!(
                        g.texel_hi.cmpge(c.texel_hi - t).all(),
                        "{label}: {g:?} {c:?}"
                    );
                    assert!(
                        g.texel_lo.cmpge(c.texel_lo - 0.25).all(),
                        "{label}: {g:?} {c:?}"
                    );
                    assert!(
                        g.texel_hi.cmple(c.texel_hi + 0.25).all(),
                        "{label}: {g:?} {c:?}"
                    );
                    let (gz, cz) = (g.view_depth, c.view_depth);
                    assert!(
                        gz.0 <= cz.0 * (1.0 + 1e-5) && gz.1 >= cz.1 * (1.0 - 1e-5),
                        "{label}: {gz:?} {cz:?}"
                    );
                    assert!(
                        gz.0 >= cz.0 * 0.999 && gz.1 <= cz.1 * 1.001,
                        "{label}: {gz:?} {cz:?}"
                    );
                    let span = (c.light_depth.1 - c.light_depth.0).max(1.0);
                    assert!(
                        (g.light_depth.0 - c.light_depth.0).abs() <= 0.01 * span
                            && (g.light_depth.1 - c.light_depth.1).abs() <= 0.01 * span,
                        "{label}: {:?} {:?}",
                        g.light_depth,
                        c.light_depth
                    );
                }
                // A subdivision that only seam pixels reach, within the tolerance.
                (Some(g), None) | (None, Some(g)) => {
                    assert!(
                        g.pixels <= 2,
                        "{label}: {g:?} on one side only ({SELECT_TOLERANCE})"
                    )
                }
            }
        }
    }
}

/// The plan fitted to the GPU's boxes, drawn: every drawn pixel's ray-cast surface point is
/// covered (selects a subdivision and maps inside its rectangle and depth range), and the
/// measured max m is below the first plan's, for SSM and for cascades (SDSM's per-cascade
/// bounds).
#[test]
fn a_plan_fitted_to_the_pixels_covers_them_at_a_lower_error() {
    let Some(mut s) = setup("sample_fit_end_to_end", SceneKind::Forest) else {
        return;
    };
    let rc = Raycaster::new(&s.scene);
    let light = s.scene.default_light(&s.cam);
    for method in [Method::Ssm, Method::Cascades, Method::Zpw, Method::Lispsm] {
        let settings = MethodSettings {
            method,
            ..Default::default()
        };
        let first = build_plan(&s.cam, &light, Some(&s.scene.bounds), &settings).expect("plan");
        let boxes = boxes_on_gpu(&mut s, &first);
        let samples = Samples::from_boxes(&first, &boxes);
        let plan = build_plan_samples(
            &s.cam,
            &light,
            Some(&s.scene.bounds),
            &samples,
            &settings,
            false,
        )
        .expect("fitted plan");
        let mut max_m = Vec::new();
        for p in [&first, &plan] {
            let rs = RenderSettings {
                measure: true,
                ..Default::default()
            };
            let f = render_frame(&s.gpu, &mut s.renderer, &s.target, &s.gs, p, &s.cam, &rs)
                .expect("a measured frame");
            max_m.push(f.error.expect("measured").max_m);
            let scale = s.scene.bounds.diagonal();
            let truth = misclassified(
                &s.gpu,
                &s.renderer,
                &rc,
                &s.cam,
                &light,
                p,
                scale * 1e-3,
                scale,
            )
            .expect("ground truth");
            assert_eq!(
                truth.uncovered, 0.0,
                "{method:?}: {:?}",
                truth.first_uncovered
            );
        }
        eprintln!(
            "{method:?}: max m {:.3} -> {:.3} fitted",
            max_m[0], max_m[1]
        );
        assert!(max_m[1] < max_m[0], "{method:?}: {max_m:?}");
    }
}

/// A camera that turned since the samples were taken: the plan fitted to them (not widened)
/// keeps the fallback map, the pixels the samples did not hold take it, and the GPU takes it where the
/// CPU rule (`ShadowPlan::select`) does: the measurement target's subdivision index against
/// the CPU's choice at each pixel's ray-cast surface point.
#[test]
fn pixels_outside_a_moving_cameras_samples_take_the_fallback_on_the_gpu_as_on_the_cpu() {
    let Some(mut s) = setup("sample_fit_fallback", SceneKind::City) else {
        return;
    };
    let rc = Raycaster::new(&s.scene);
    let light = ssm::math::Light::from_view_angle(&s.cam, 45f64.to_radians(), 0.5);
    let settings = MethodSettings::default();
    let first = build_plan(&s.cam, &light, Some(&s.scene.bounds), &settings).expect("plan");
    let rs = RenderSettings {
        sample_bounds: true,
        ..Default::default()
    };
    let cam = s.cam;
    let read = draw(&mut s, &first, &cam, &rs)
        .expect("a frame")
        .samples
        .expect("samples");
    // Turn the camera 8 degrees: a strip of the image is new.
    let mut cam = s.cam;
    let turn = glam::DQuat::from_axis_angle(cam.up, 8f64.to_radians());
    cam.forward = turn * cam.forward;
    let (_, moved) =
        ssm::math::build::samples::for_camera(&read.samples, &read.camera, &cam).expect("samples");
    assert!(moved);
    // Not widened, so that the new strip lies outside the samples (widened by the turn's
    // sweep at the far depth, 190 units here, they would hold it).
    let plan = build_plan_samples(
        &cam,
        &light,
        Some(&s.scene.bounds),
        &read.samples,
        &settings,
        true,
    )
    .expect("fitted plan");
    let fallback = plan.fallback.expect("a fallback map");
    let measured = RenderSettings {
        measure: true,
        sample_bounds: true,
        ..Default::default()
    };
    let next = draw(&mut s, &plan, &cam, &measured)
        .expect("a measured frame")
        .samples
        .expect("samples");
    let fell_back = check_the_gpu_selects_as_the_cpu(&s, &rc, &cam, &plan, fallback);
    // The reduction counts the pixels that took the fallback in the fallback's box, so the
    // camera stopping here (no motion, no fallback) gets a plan that covers them all.
    let counted = next.boxes[fallback].expect("the fallback's box").pixels as f64;
    assert!(
        (counted - fell_back as f64).abs() <= 0.02 * fell_back as f64 + 2.0,
        "{counted} {fell_back}"
    );
    check_the_stopped_camera_covers_every_pixel(&mut s, &rc, &cam, &light, &next, &settings);
}

/// `plan` drawn over the setup's scene from `cam`.
fn draw(
    s: &mut Setup,
    plan: &ShadowPlan,
    cam: &Camera,
    rs: &RenderSettings,
) -> Result<Frame, String> {
    render_frame(&s.gpu, &mut s.renderer, &s.target, &s.gs, plan, cam, rs)
}

/// The measured frame's subdivision at each drawn pixel against the CPU's choice at its
/// ray-cast surface point: they agree, more than 100 pixels take the fallback, and every
/// point is covered. Returns how many pixels took the fallback.
fn check_the_gpu_selects_as_the_cpu(
    s: &Setup,
    rc: &Raycaster,
    cam: &Camera,
    plan: &ShadowPlan,
    fallback: usize,
) -> usize {
    let (w, h, px) =
        ssm::platform::headless::read_measure_image(&s.gpu, &s.renderer).expect("measure image");
    let (mut agree, mut total, mut fell_back, mut uncovered) = (0, 0, 0, 0);
    let scale = s.scene.bounds.diagonal();
    for y in 0..h {
        for x in 0..w {
            let p = px[(y * w + x) as usize];
            if !p.drawn {
                continue;
            }
            let nx = 2.0 * (f64::from(x) + 0.5) / f64::from(w) - 1.0;
            let ny = 1.0 - 2.0 * (f64::from(y) + 0.5) / f64::from(h);
            let dir = (cam.point_at(nx, ny, 1.0) - cam.position).normalize();
            let Some(hit) = rc.primary(cam.position, dir) else {
                continue;
            };
            total += 1;
            let cpu = plan.select(hit.position).expect("a subdivision");
            agree += usize::from(cpu as u32 == p.subdivision);
            fell_back += usize::from(cpu == fallback);
            uncovered += usize::from(plan.check_point(hit.position, scale).is_err());
        }
    }
    eprintln!(
        "{fell_back} of {total} pixels took the fallback; {agree} agree; {uncovered} uncovered"
    );
    assert!(fell_back > 100, "{fell_back} of {total} took the fallback");
    assert!(
        agree as f64 >= 0.999 * total as f64,
        "{agree} of {total} agree"
    );
    assert_eq!(uncovered, 0);
    fell_back
}

/// The camera stopping where `next` was seen from: no motion, so its plan from `next`'s
/// samples has no fallback, and drawn it shadows every pixel's ray-cast surface point.
fn check_the_stopped_camera_covers_every_pixel(
    s: &mut Setup,
    rc: &Raycaster,
    cam: &Camera,
    light: &ssm::math::Light,
    next: &SampleRead,
    settings: &MethodSettings,
) {
    let scale = s.scene.bounds.diagonal();
    let (still, moved) =
        ssm::math::build::samples::for_camera(&next.samples, &next.camera, cam).expect("samples");
    assert!(!moved);
    let stopped = build_plan_samples(cam, light, Some(&s.scene.bounds), &still, settings, false)
        .expect("the stopped camera's plan");
    assert!(stopped.fallback.is_none());
    let measured = RenderSettings {
        measure: true,
        sample_bounds: true,
        ..Default::default()
    };
    draw(s, &stopped, cam, &measured).expect("a frame");
    let truth = misclassified(
        &s.gpu,
        &s.renderer,
        rc,
        cam,
        light,
        &stopped,
        scale * 1e-3,
        scale,
    )
    .expect("ground truth");
    assert_eq!(truth.uncovered, 0.0, "{:?}", truth.first_uncovered);
}
