//! Plan building on the CPU: `cargo bench --bench plan`; the figures go into the README.
//!
//! `default/<method>/<scene> <angle> held|fresh`: every method at its default (as `ssm bench`
//! and the demo run it: adaptive, SSM up to k 3, cascades and zpw up to k 4, a 2048 atlas,
//! fitted to the visible pixels), with its predicted maxima, on city and forest with the light
//! 5, 45 and 90 degrees off the view: `held` as the demo plans every frame (from the last
//! frame's choice, `ChoiceMemory`), `fresh` for a first frame (every alternative built). The pixels are the scene's own, ray cast on the CPU at 160 x
//! 120 from the bench camera (the GPU's reduction gives the same boxes, `tests/all/samples.rs`),
//! reduced to boxes against the plan fitted to the bounds, as the demo's previous frame is.
//!
//! `ssm k3 *`: from the paper's plan to ours on city at 5 degrees (four faces x 3 splits):
//! - `paper`: subdivisions, warps and the paper's layout (no prediction: `predict` off);
//! - `packed`: with our packing of the rectangles;
//! - `exact`: packed, with the predicted maxima (`adaptive` off);
//! - `adaptive`: the default choice of k and fallbacks, fitted to the bounds.

use criterion::{Criterion, criterion_group, criterion_main};
use glam::DVec3;
use ssm::math::samples::{Samples, boxes_from_points};
use ssm::math::{
    Camera, ChoiceMemory, Light, Method, MethodSettings, build_plan, build_plan_samples,
    build_plan_samples_next,
};
use ssm::scene::raycast::Raycaster;
use ssm::scene::{Scene, SceneKind};

/// The allocator of the `ssm` binary (see Cargo.toml), so the figures are the demo's.
#[global_allocator]
static ALLOCATOR: mimalloc::MiMalloc = mimalloc::MiMalloc;

/// The scene's visible points from `cam`, ray cast at `w x h`.
fn pixels(rc: &Raycaster, cam: &Camera, w: u32, h: u32) -> Vec<DVec3> {
    let mut out = Vec::new();
    for j in 0..h {
        for i in 0..w {
            let x = 2.0 * (f64::from(i) + 0.5) / f64::from(w) - 1.0;
            let y = 1.0 - 2.0 * (f64::from(j) + 0.5) / f64::from(h);
            let dir = (cam.point_at(x, y, 1.0) - cam.position).normalize();
            if let Some(hit) = rc.primary(cam.position, dir) {
                out.push(hit.position);
            }
        }
    }
    out
}

fn defaults(c: &mut Criterion) {
    let mut group = c.benchmark_group("default");
    for kind in [SceneKind::City, SceneKind::Forest] {
        let scene = Scene::build(kind, 0);
        let rc = Raycaster::new(&scene);
        let cam = scene.camera.camera(4.0 / 3.0, 720.0);
        let points = pixels(&rc, &cam, 160, 120);
        for angle in [5.0f64, 45.0, 90.0] {
            let azimuth = scene.light_azimuth_deg.to_radians();
            let light = Light::from_view_angle(&cam, angle.to_radians(), azimuth);
            for method in Method::ALL {
                let settings = MethodSettings::default_for(method);
                let first = build_plan(&cam, &light, Some(&scene.bounds), &settings).expect("plan");
                let boxes = boxes_from_points(&first, cam.position, cam.forward, &points);
                let samples = Samples::from_boxes(&first, &boxes);
                let name = format!("{}/{} {angle}", method.name(), kind.name());
                let plan = |s: &Samples| {
                    build_plan_samples(&cam, &light, Some(&scene.bounds), s, &settings, false)
                };
                plan(&samples).expect("fitted plan");
                group.bench_function(format!("{name} fresh"), |b| b.iter(|| plan(&samples)));
                // As the demo plans: each frame from the last one's choice (the held
                // alternative and one other, in turn).
                let mut memory = ChoiceMemory::default();
                group.bench_function(format!("{name} held"), |b| {
                    b.iter(|| {
                        build_plan_samples_next(
                            &cam,
                            &light,
                            Some(&scene.bounds),
                            &samples,
                            &settings,
                            false,
                            &mut memory,
                        )
                    })
                });
            }
        }
    }
    group.finish();
}

fn steps(c: &mut Criterion) {
    let scene = Scene::build(SceneKind::City, 0);
    let camera = scene.camera.camera(4.0 / 3.0, 720.0);
    let light = Light::from_view_angle(&camera, 5f64.to_radians(), 0.5);
    let mut group = c.benchmark_group("plan");
    let ssm = |packed_layout, predict, adaptive| MethodSettings {
        method: Method::Ssm,
        k: 3,
        packed_layout,
        predict,
        adaptive,
        ..Default::default()
    };
    for (name, settings) in [
        ("ssm k3 paper", ssm(false, false, false)),
        ("ssm k3 packed", ssm(true, false, false)),
        ("ssm k3 exact", ssm(true, true, false)),
        ("ssm k3 adaptive", ssm(true, true, true)),
    ] {
        let plan = build_plan(&camera, &light, Some(&scene.bounds), &settings).expect("plan");
        if !settings.adaptive {
            assert_eq!(plan.subdivisions.len(), 12, "4 faces x 3 splits");
        }
        group.bench_function(name, |b| {
            b.iter(|| build_plan(&camera, &light, Some(&scene.bounds), &settings))
        });
    }
    group.finish();
}

criterion_group!(benches, defaults, steps);
criterion_main!(benches);
