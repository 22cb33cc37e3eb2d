//! Plan building on the CPU: `cargo bench -p ssm-benches`; the figures go into the README.
//!
//! `default/<method>/<scene> <angle> held|fresh`: the cases of `ssm::app::plan_bench` (every
//! method at its default, as `ssm bench` and the demo run it, with its predicted maxima, on city
//! and forest with the light 5, 45 and 90 degrees off the view, fitted to the scene's pixels;
//! the browser times the same, `?planbench=N`): `held` as the demo plans every frame (from the
//! last frame's choice, `ChoiceMemory`), `fresh` for a first frame (every alternative built).
//!
//! `paged/ssm paged/<scene> <angle> held`: SSM's paged default (`ssm::app::plan_bench`'s
//! paged cases, marked on the CPU at 256 x 192): a held frame's plan and page allocation, as
//! the demo makes them with a still camera (issue 31's budget: 100 us).
//!
//! `moving/ssm paged/<scene> <angle> frame|plan|pages`: the same along the scene's camera path
//! (`ssm::app::plan_bench::moving_cases`, 12 frames replayed forward and back): a frame's plan
//! from the frame before's pixels widened for the motion, and the frame before's plan paged
//! from its marks (dilated, whole tiles), as the demo plans while the camera moves.
//!
//! `ssm k3 *`: from the paper's plan to ours on city at 5 degrees (four faces x 3 splits):
//! - `paper`: subdivisions, warps and the paper's layout (no prediction: `predict` off);
//! - `packed`: with our packing of the rectangles;
//! - `exact`: packed, with the predicted maxima (`adaptive` off);
//! - `adaptive`: the default choice of k and fallbacks, fitted to the bounds.

use criterion::{Criterion, criterion_group, criterion_main};
use ssm::app::plan_bench;
use ssm::math::pages::PageMemory;
use ssm::math::{ChoiceMemory, Light, Method, MethodSettings, build_plan};
use ssm::scene::{Scene, SceneKind};

/// The allocator of the `ssm` binary (see Cargo.toml), so the figures are the demo's.
#[global_allocator]
static ALLOCATOR: mimalloc::MiMalloc = mimalloc::MiMalloc;

fn defaults(c: &mut Criterion) {
    let mut group = c.benchmark_group("default");
    for case in plan_bench::cases() {
        // A plan that fails is no figure: every timed plan is unwrapped, so a failure stops
        // the benchmark, naming its case, instead of timing an early return.
        let failed = |e| panic!("{}: {e}", case.name);
        case.fresh().unwrap_or_else(failed);
        group.bench_function(format!("{} fresh", case.name), |b| {
            b.iter(|| case.fresh().unwrap_or_else(failed))
        });
        // As the demo plans: each frame from the last one's choice (the held alternative and
        // one other, in turn).
        let mut memory = ChoiceMemory::default();
        group.bench_function(format!("{} held", case.name), |b| {
            b.iter(|| case.held(&mut memory).unwrap_or_else(failed))
        });
    }
    group.finish();
}

fn paged(c: &mut Criterion) {
    let mut group = c.benchmark_group("paged");
    for case in plan_bench::paged_cases() {
        let failed = |e| panic!("{}: {e}", case.name);
        let mut memory = ChoiceMemory::default();
        let mut pages = PageMemory::default();
        // Two frames in, as `ssm bench` times a held allocation.
        for _ in 0..2 {
            case.held(&mut memory, &mut pages).unwrap_or_else(failed);
        }
        group.bench_function(format!("{} held", case.name), |b| {
            b.iter(|| case.held(&mut memory, &mut pages).unwrap_or_else(failed))
        });
        // Its two parts on their own.
        group.bench_function(format!("{} plan held", case.name), |b| {
            b.iter(|| case.plan(&mut memory).unwrap_or_else(failed))
        });
        let plan = case.plan(&mut memory).unwrap_or_else(failed);
        group.bench_function(format!("{} pages held", case.name), |b| {
            b.iter_batched(
                || plan.clone(),
                |p| case.allocate(p, &mut pages),
                criterion::BatchSize::PerIteration,
            )
        });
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
            b.iter(|| {
                build_plan(&camera, &light, Some(&scene.bounds), &settings)
                    .unwrap_or_else(|e| panic!("{name}: {e}"))
            })
        });
    }
    group.finish();
}

fn moving(c: &mut Criterion) {
    let mut group = c.benchmark_group("moving");
    for case in plan_bench::moving_cases(MOVING_FRAMES) {
        let name = case.name.clone();
        let failed =
            move |e: ssm::math::PlanError| -> ssm::math::ShadowPlan { panic!("{name}: {e}") };
        let mut memory = ChoiceMemory::default();
        let mut pages = PageMemory::default();
        // Once along the replay, so that the memories hold what a moving camera's do.
        let mut at = 0;
        for _ in 0..case.cycle() {
            case.frame(at, &mut memory, &mut pages)
                .unwrap_or_else(|e| panic!("{}: {e}", case.name));
            at += 1;
        }
        group.bench_function(format!("{} frame", case.name), |b| {
            b.iter(|| {
                at += 1;
                case.frame(at, &mut memory, &mut pages)
                    .unwrap_or_else(|e| panic!("{}: {e}", case.name))
            })
        });
        // Its two parts on their own, each along the replay.
        group.bench_function(format!("{} plan", case.name), |b| {
            b.iter(|| {
                at += 1;
                case.plan_at(at, &mut memory).unwrap_or_else(&failed)
            })
        });
        group.bench_function(format!("{} pages", case.name), |b| {
            b.iter(|| {
                at += 1;
                case.pages_at(at, &mut pages)
            })
        });
    }
    group.finish();
}

/// The frames of the moving cases' camera path (a fifth of a second at 60 frames a second).
const MOVING_FRAMES: usize = 12;

criterion_group!(benches, defaults, paged, moving, steps);
criterion_main!(benches);
