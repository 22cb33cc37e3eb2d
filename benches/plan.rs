//! Plan building on the CPU (issue 13's budget: SSM with 4 faces and k = 3 under 20
//! microseconds natively). `cargo bench --bench plan`; the figures go into the README.
//!
//! The light is 5 degrees off the view, so all four side faces are lit (4 faces x 3 splits);
//! the receivers are the city scene's bounds. From the paper's plan to ours:
//! - `paper`: subdivisions, warps and the paper's layout, as a renderer needs them (no
//!   sampled prediction: `predict` off);
//! - `packed`: with our packing of the rectangles;
//! - `exact`: packed, with the sampled predicted maxima the figures show (`adaptive` off);
//! - `adaptive`: the default plan, which also builds and predicts the k = 1 and 2 candidates
//!   and the uniform fallback and keeps the best.

use criterion::{Criterion, criterion_group, criterion_main};
use ssm::math::{Light, Method, MethodSettings, build_plan};
use ssm::scene::{Scene, SceneKind};

fn plans(c: &mut Criterion) {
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
    let other = |method, k| MethodSettings {
        method,
        k,
        adaptive: false,
        ..Default::default()
    };
    for (name, settings) in [
        ("ssm k3 paper", ssm(false, false, false)),
        ("ssm k3 packed", ssm(true, false, false)),
        ("ssm k3 exact", ssm(true, true, false)),
        ("ssm k3 adaptive", ssm(true, true, true)),
        ("cascades k3 exact", other(Method::Cascades, 3)),
        ("uniform", other(Method::Uniform, 1)),
    ] {
        let (method, adaptive) = (settings.method, settings.adaptive);
        let plan = build_plan(&camera, &light, Some(&scene.bounds), &settings).expect("plan");
        if method == Method::Ssm && !adaptive {
            assert_eq!(plan.subdivisions.len(), 12, "4 faces x 3 splits");
        }
        group.bench_function(name, |b| {
            b.iter(|| build_plan(&camera, &light, Some(&scene.bounds), &settings))
        });
    }
    group.finish();
}

criterion_group!(benches, plans);
criterion_main!(benches);
