//! Every method as its practitioners run it, and none worse than the uniform map by default
//! (the m measured from each plan's matrices against a uniform plan built on its own):
//! property tests over random cameras (fov 1..170 degrees, far/near 1.0001..1e6), lights and
//! bounds; the LiSPSM formula against its classic special case; the adaptive split count; and
//! the two error measures against each other.

use crate::common::{Rng, bounds_points, frustum_points};
use glam::DVec3;
use proptest::prelude::*;
use ssm::math::error::texel::{m_at, m_full_at};
use ssm::math::{Aabb, Camera, Light, Method, MethodSettings, build_plan, split_pays};

fn random_case(seed: u64) -> (Camera, Light, Option<Aabb>) {
    let mut rng = Rng(seed);
    let pos = DVec3::new(rng.range(-20.0, 20.0), rng.range(-20.0, 20.0), 0.0);
    let fwd = rng.unit_vector();
    let mut camera = Camera::look_at(pos, pos + fwd, rng.unit_vector());
    camera.fov_y = rng.range(1.0, 170.0).to_radians();
    camera.aspect = rng.range(0.5, 2.5);
    camera.near = 10f64.powf(rng.range(-2.0, 0.5));
    camera.far = camera.near * 10f64.powf(rng.range(0.0, 6.0)).max(1.0001);
    camera.height_px = rng.range(128.0, 1440.0).round();
    let light = match rng.next_u64() % 3 {
        0 => Light {
            direction: rng.unit_vector(),
        },
        1 => Light::from_view_angle(
            &camera,
            rng.range(0.0, 30.0).to_radians(),
            rng.range(0.0, 6.3),
        ),
        _ => Light::from_view_angle(
            &camera,
            rng.range(150.0, 180.0).to_radians(),
            rng.range(0.0, 6.3),
        ),
    };
    let bounds = rng.next_u64().is_multiple_of(2).then(|| {
        let c = camera.point_at(
            rng.range(-0.5, 0.5),
            rng.range(-0.5, 0.5),
            camera.near + rng.unit() * (camera.far - camera.near),
        );
        let half =
            DVec3::new(rng.unit(), rng.unit(), rng.unit()) * camera.far * rng.range(0.05, 1.0);
        Aabb::new(c - half, c + half)
    });
    (camera, light, bounds)
}

/// Rounding allowed between m measured at a point (`m_full_at`, from the plan's matrices) and
/// the predicted maximum (the branch and bound, never below the maximum): both f64, by
/// different formulas; the gradients of points millions of units from the origin lose digits
/// to cancellation (coverage.rs saw 1.02e-6 at 1e5 units).
const ROUNDING: f64 = 1e-5;

/// The largest m measured from `plan`'s matrices at receivers of `camera` in `bounds` (the
/// frustum's sample points, and the bounds' points in the frustum), with how many there were.
/// Independent of the plan's predictions and of its adaptive choice.
fn measured_max_m(
    plan: &ssm::math::ShadowPlan,
    camera: &Camera,
    bounds: Option<&Aabb>,
    seed: u64,
) -> (f64, usize) {
    let mut rng = Rng(seed ^ 0xFA1E);
    let mut points: Vec<DVec3> = frustum_points(camera, 200, &mut rng)
        .into_iter()
        .filter(|p| bounds.is_none_or(|b| b.contains(*p, 0.0)))
        .collect();
    if let Some(b) = bounds {
        points.extend(bounds_points(camera, b, 64, &mut rng));
    }
    let mut max = 0.0f64;
    for p in &points {
        let i = plan.select(*p).expect("a subdivision for a receiver");
        max = max.max(m_full_at(
            &plan.subdivisions[i],
            plan.atlas_size,
            camera,
            *p,
        ));
    }
    (max, points.len())
}

fn defaults(method: Method, k: u32) -> MethodSettings {
    MethodSettings {
        method,
        k,
        atlas_size: 1024,
        ..Default::default()
    }
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 160, ..ProptestConfig::default() })]

    /// Measured, not predicted: the adaptive choice swaps in the uniform map where it is
    /// predicted lower, so a comparison of predictions would hold by construction. Here the m
    /// measured at the receivers from each method's plan stays under the predicted maximum of
    /// a uniform plan built on its own (a uniform map's maximum, within 0.1% above it).
    #[test]
    fn no_method_measures_worse_than_a_separate_uniform_plan_by_default(seed in any::<u64>()) {
        let (camera, light, bounds) = random_case(seed);
        let uniform = build_plan(&camera, &light, bounds.as_ref(), &defaults(Method::Uniform, 1))
            .expect("uniform plan");
        for (method, k) in [
            (Method::Lispsm, 1),
            (Method::Tsm, 1),
            (Method::Cascades, 4),
            (Method::Ssm, 1),
            (Method::Ssm, 3),
            (Method::Ssm, 8),
        ] {
            let plan = build_plan(&camera, &light, bounds.as_ref(), &defaults(method, k))
                .expect("plan");
            let (measured, points) = measured_max_m(&plan, &camera, bounds.as_ref(), seed);
            prop_assert!(points > 0, "no receiver measured");
            prop_assert!(
                measured <= uniform.predicted_max_m * (1.0 + ROUNDING),
                "{method:?} k {k}: measured max m {measured} ({points} points) vs uniform's predicted {} ({:?})\n{camera:?}\n{light:?}\n{bounds:?}",
                uniform.predicted_max_m, plan.choice
            );
            prop_assert!(plan.choice.kept_k <= k);
        }
    }

    #[test]
    fn the_largest_extent_is_never_below_the_per_axis_width(seed in any::<u64>()) {
        let (camera, light, bounds) = random_case(seed);
        let plan = build_plan(&camera, &light, bounds.as_ref(), &defaults(Method::Ssm, 3))
            .expect("plan");
        prop_assert!(plan.predicted_max_m >= plan.predicted_max_m_paper);
        let mut rng = Rng(seed ^ 0x5EED);
        for _ in 0..40 {
            let z = camera.near * (camera.far / camera.near).powf(rng.unit());
            let p = camera.point_at(rng.range(-1.0, 1.0), rng.range(-1.0, 1.0), z);
            if bounds.is_some_and(|b| !b.contains(p, 0.0)) {
                continue;
            }
            let Some(i) = plan.select(p) else { continue };
            let s = &plan.subdivisions[i];
            let full = m_full_at(s, plan.atlas_size, &camera, p);
            let axis = m_at(s, plan.atlas_size, &camera, p);
            prop_assert!(full >= axis.x.max(axis.y) * (1.0 - 1e-9), "{full} < {axis}");
        }
    }
}

/// The plan of `method` exactly as asked (no split or warp left out), no bounds.
fn exact_plan(cam: &Camera, light: &Light, method: Method) -> ssm::math::ShadowPlan {
    let s = MethodSettings {
        adaptive: false,
        ..defaults(method, 1)
    };
    build_plan(cam, light, None, &s).expect("plan")
}

/// A street-like camera: at the origin looking down -z, near 0.1, far 100, fov 60, 4:3.
fn street() -> Camera {
    let mut c = Camera::look_at(DVec3::ZERO, DVec3::NEG_Z, DVec3::Y);
    c.height_px = 384.0;
    c
}

#[test]
fn lispsm_at_90_degrees_is_the_classic_n_opt() {
    // Light perpendicular to the view in its vertical plane, no bounds: the receivers span the
    // frustum, the warp's near side is the near plane at view depth `near`, and Wimmer and
    // Scherzer's n = d / (sqrt(z1 / z0) - 1) is n_opt = near + sqrt(near far) (Eq. 4, xi = 0).
    let cam = street();
    let light = Light {
        direction: DVec3::NEG_Y,
    };
    let plan = exact_plan(&cam, &light, Method::Lispsm);
    let n = plan.subdivisions[0].n.expect("a warp");
    let alpha = plan.subdivisions[0].alpha;
    assert!(
        (alpha - cam.far / cam.near).abs() < 1e-6 * alpha,
        "alpha_L {alpha}"
    );
    assert!(
        (n - (1.0 + alpha.sqrt())).abs() < 1e-9 * n,
        "n {n} vs n_opt {}",
        1.0 + alpha.sqrt()
    );
}

#[test]
fn lispsm_is_uniform_when_the_frustum_surrounds_the_eye_in_the_light_plane() {
    // Light 5 degrees from the view: the frustum's projection surrounds the eye, z0 <= 0.
    let cam = street();
    let light = Light::from_view_angle(&cam, 5f64.to_radians(), 0.3);
    let plan = exact_plan(&cam, &light, Method::Lispsm);
    assert_eq!(plan.subdivisions[0].n, None, "no warp");
}

#[test]
fn splits_are_kept_only_where_they_lower_the_predicted_maximum() {
    let cam = street();
    let mut cases = 0;
    for angle in [2.0f64, 20.0, 45.0, 90.0, 135.0] {
        let light = Light::from_view_angle(&cam, angle.to_radians(), 0.3);
        for method in [Method::Ssm, Method::Cascades] {
            let plan = build_plan(&cam, &light, None, &defaults(method, 8)).expect("plan");
            let c = &plan.choice;
            if c.uniform_fallback {
                continue;
            }
            let exact = |k| {
                build_plan(
                    &cam,
                    &light,
                    None,
                    &MethodSettings {
                        adaptive: false,
                        ..defaults(method, k)
                    },
                )
                .expect("plan")
                .predicted_max_m
            };
            let capped = |k| build_plan(&cam, &light, None, &defaults(method, k)).expect("plan");
            // Capping k at what was kept builds the same plan.
            assert_eq!(capped(c.kept_k).predicted_max_m, plan.predicted_max_m);
            if method == Method::Cascades {
                // Nothing else is chosen for cascades: it is the exact plan of that k.
                assert_eq!(exact(c.kept_k), plan.predicted_max_m, "{method:?} {angle}");
                if c.kept_k < 8 {
                    // The next split (one more cascade) did not pay for its draw.
                    let cost = MethodSettings::default().draw_cost;
                    assert!(
                        !split_pays(plan.predicted_max_m, exact(c.kept_k + 1), 1, cost),
                        "{method:?} {angle}: {c:?}"
                    );
                }
            } else {
                // SSM may also unshear faces; never to its loss against the exact plan.
                assert!(
                    plan.predicted_max_m <= exact(c.kept_k),
                    "{method:?} {angle}"
                );
            }
            if c.kept_k < 8 {
                assert!(!c.why.is_empty());
            }
            if c.kept_k > 1 {
                assert!(
                    capped(c.kept_k - 1).predicted_max_m > plan.predicted_max_m,
                    "{method:?} {angle}"
                );
            }
            cases += 1;
        }
    }
    assert!(cases >= 5, "{cases} cases without the fallback");
}

#[test]
fn extreme_views_measure_no_worse_than_a_separate_uniform_plan() {
    // The cases: fov 170 degrees, and far/near 1.0001 where one map is best. Measured
    // from each plan's matrices (a comparison of predictions holds by construction: the
    // adaptive choice swaps in the uniform map where it is predicted lower).
    let mut wide = street();
    wide.fov_y = 170f64.to_radians();
    let mut thin = street();
    thin.far = thin.near * 1.0001;
    for cam in [wide, thin] {
        for angle in [0.0f64, 5.0, 30.0, 90.0] {
            let light = Light::from_view_angle(&cam, angle.to_radians(), 0.3);
            let u = build_plan(&cam, &light, None, &defaults(Method::Uniform, 1))
                .expect("plan")
                .predicted_max_m;
            for (method, k) in [
                (Method::Lispsm, 1),
                (Method::Tsm, 1),
                (Method::Cascades, 3),
                (Method::Ssm, 8),
            ] {
                let p = build_plan(&cam, &light, None, &defaults(method, k)).expect("plan");
                let (measured, points) = measured_max_m(&p, &cam, None, 7);
                assert!(points > 0);
                assert!(
                    measured <= u * (1.0 + ROUNDING),
                    "fov {} far/near {}: {method:?} measured {measured} vs uniform's predicted {u}",
                    cam.fov_y.to_degrees(),
                    cam.far / cam.near,
                );
            }
        }
    }
}

#[test]
fn faces_nearly_along_the_light_lose_their_warp_where_its_shear_costs_more() {
    // The street box: camera at the origin down -z, far 300, receivers in
    // x -12..12, y -2..25, z -300..0, light azimuth 30 degrees.
    let mut cam = street();
    cam.far = 300.0;
    let bounds = Aabb::new(DVec3::new(-12.0, -2.0, -300.0), DVec3::new(12.0, 25.0, 0.0));
    let mut unsheared = 0;
    for angle in [5.0f64, 30.0, 45.0, 90.0] {
        let light = Light::from_view_angle(&cam, angle.to_radians(), 30f64.to_radians());
        let exact = MethodSettings {
            adaptive: false,
            ..defaults(Method::Ssm, 3)
        };
        let fixed = build_plan(&cam, &light, Some(&bounds), &exact).expect("plan");
        let plan =
            build_plan(&cam, &light, Some(&bounds), &defaults(Method::Ssm, 3)).expect("plan");
        assert!(
            plan.predicted_max_m <= fixed.predicted_max_m,
            "{angle}: {} vs {}",
            plan.predicted_max_m,
            fixed.predicted_max_m
        );
        for s in &plan.subdivisions {
            if let ssm::math::Region::Face { face, .. } = s.region {
                // A face without its warp has rectangular texels (the altitude frame).
                if plan.choice.unsheared.contains(&face) {
                    assert_eq!(s.n, None, "{angle}: {face:?}");
                    assert!(
                        s.predicted.m_max <= s.predicted.m_max_paper * (1.0 + 1e-3),
                        "{angle}: {face:?} still sheared: {} vs {}",
                        s.predicted.m_max,
                        s.predicted.m_max_paper
                    );
                }
            }
        }
        if !plan.choice.unsheared.is_empty() {
            unsheared += 1;
            // Where faces were unsheared, it paid: by more than a third here.
            assert!(
                plan.predicted_max_m < 0.67 * fixed.predicted_max_m,
                "{angle}: {} vs {}",
                plan.predicted_max_m,
                fixed.predicted_max_m
            );
        }
    }
    assert!(unsheared >= 2, "30 and 45 degrees unshear a face");
}
