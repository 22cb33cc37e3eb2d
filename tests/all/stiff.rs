//! Stiff and extreme cases, each a named test. In every one, for every method and a spread of
//! settings: no NaN or infinity in any output, coverage holds, and the error stays finite.

use crate::common::{Rng, check_coverage};
use glam::DVec3;
use ssm::math::{Camera, Light, Method, MethodSettings, build_plan};

fn camera(near: f64, far: f64, fov_deg: f64) -> Camera {
    let mut c = Camera::look_at(
        DVec3::new(1.0, 3.0, -2.0),
        DVec3::new(1.0, 2.0, -12.0),
        DVec3::Y,
    );
    c.near = near;
    c.far = far;
    c.fov_y = fov_deg.to_radians();
    c
}

/// Every method with xi in {-1, 0, 1}, k in {1, 3, 8}, atlas in {64, 2048, 16384}.
fn check_all(cam: &Camera, light: &Light) {
    let mut rng = Rng(42);
    for method in Method::ALL {
        for xi in [-1.0, 0.0, 1.0] {
            for k in [1, 3, 8] {
                for atlas in [64, 2048, 16384] {
                    let s = MethodSettings {
                        method,
                        xi,
                        k,
                        atlas_size: atlas,
                        ..Default::default()
                    };
                    let plan =
                        build_plan(cam, light, None, &s).unwrap_or_else(|e| panic!("{s:?}: {e}"));
                    assert!(!plan.subdivisions.is_empty(), "{s:?}: no subdivisions");
                    assert!(plan.predicted_max_m.is_finite() && plan.predicted_max_m > 0.0);
                    if let Err(e) = check_coverage(&plan, cam, None, 300, &mut rng) {
                        panic!("{s:?}: {e}");
                    }
                }
            }
        }
    }
}

fn light_at(cam: &Camera, deg: f64) -> Light {
    Light::from_view_angle(cam, deg.to_radians(), 0.3)
}

#[test]
fn far_near_1_0001() {
    let cam = camera(1.0, 1.0001, 60.0);
    for g in [0.0, 30.0, 90.0, 150.0] {
        check_all(&cam, &light_at(&cam, g));
    }
}

#[test]
fn far_near_10() {
    let cam = camera(1.0, 10.0, 60.0);
    check_all(&cam, &light_at(&cam, 20.0));
}

#[test]
fn far_near_1e3() {
    let cam = camera(0.1, 100.0, 60.0);
    check_all(&cam, &light_at(&cam, 20.0));
}

#[test]
fn far_near_1e4() {
    let cam = camera(0.1, 1e3, 60.0);
    check_all(&cam, &light_at(&cam, 60.0));
}

#[test]
fn far_near_1e6() {
    let cam = camera(0.01, 1e4, 60.0);
    for g in [0.0, 5.0, 90.0, 175.0] {
        check_all(&cam, &light_at(&cam, g));
    }
}

#[test]
fn light_exactly_parallel_to_view() {
    let cam = camera(0.1, 100.0, 60.0);
    check_all(
        &cam,
        &Light {
            direction: cam.forward,
        },
    );
}

#[test]
fn light_exactly_anti_parallel_to_view() {
    let cam = camera(0.1, 100.0, 60.0);
    check_all(
        &cam,
        &Light {
            direction: -cam.forward,
        },
    );
}

#[test]
fn light_within_1e_7_rad_of_parallel_and_anti_parallel() {
    let cam = camera(0.1, 100.0, 60.0);
    for g in [1e-7, std::f64::consts::PI - 1e-7] {
        for az in [0.0, 0.7, 2.0] {
            check_all(&cam, &Light::from_view_angle(&cam, g, az));
        }
    }
}

#[test]
fn light_along_a_frustum_edge() {
    let cam = camera(0.1, 100.0, 60.0);
    for corner in cam.corners_at(1.0) {
        let along = (corner - cam.position).normalize();
        check_all(&cam, &Light { direction: along });
        check_all(&cam, &Light { direction: -along });
        // Within 1e-7 rad of the edge, on both sides.
        let off = along.any_orthonormal_vector() * 1e-7;
        check_all(
            &cam,
            &Light {
                direction: (along + off).normalize(),
            },
        );
        check_all(
            &cam,
            &Light {
                direction: (along - off).normalize(),
            },
        );
    }
}

#[test]
fn light_perpendicular_faces_edge_on() {
    // Light in the camera's vertical plane at 90 degrees: near, far, left and right faces are
    // all edge-on; one face remains.
    let cam = camera(0.1, 100.0, 60.0);
    let light = Light { direction: -cam.up };
    let plan = build_plan(&cam, &light, None, &MethodSettings::default()).expect("plan");
    assert_eq!(plan.subdivisions.len(), 1);
    check_all(&cam, &light);
}

#[test]
fn fov_from_1_to_170_degrees() {
    for fov in [1.0, 10.0, 90.0, 150.0, 170.0] {
        let cam = camera(0.1, 100.0, fov);
        for g in [0.0, 3.0, 45.0, 90.0, 180.0] {
            check_all(&cam, &light_at(&cam, g));
        }
    }
}

#[test]
fn ssm_error_grows_gracefully_near_parallel() {
    // The whole point of frustum subdivision: SSM stays finite and low at small angles where a
    // single warp degenerates to uniform.
    let cam = camera(0.1, 100.0, 60.0);
    let s = |method| MethodSettings {
        method,
        atlas_size: 2048,
        ..Default::default()
    };
    for g in [0.0, 1e-7, 1.0, 5.0] {
        let light = light_at(&cam, g);
        let ssm = build_plan(&cam, &light, None, &s(Method::Ssm)).expect("ssm");
        let lispsm = build_plan(&cam, &light, None, &s(Method::Lispsm)).expect("lispsm");
        assert!(
            ssm.predicted_max_m * 5.0 < lispsm.predicted_max_m,
            "at {g} deg: ssm {} lispsm {}",
            ssm.predicted_max_m,
            lispsm.predicted_max_m
        );
    }
}

#[test]
fn faces_nearly_edge_on_map_texels_in_f32_where_the_cpu_says() {
    // Light perpendicular to the view in its vertical plane, tilted by eps toward the side: the
    // left and right faces are within eps of edge-on. The GPU evaluates each subdivision's map
    // in f32, eye-relative (src/render: clip_from_world times the f32 eye's translation, applied
    // to the f32 position minus the f32 eye); texels must land where the f64 plan says.
    let cam = camera(0.1, 100.0, 60.0);
    let atlas = 16384;
    let mut worst = 0.0f64;
    for eps in [1e-9, 1e-8, 1e-7] {
        let d = (-cam.up + cam.right() * eps).normalize();
        let light = Light { direction: d };
        for k in [1, 3] {
            let s = MethodSettings {
                method: Method::Ssm,
                k,
                atlas_size: atlas,
                adaptive: false,
                ..Default::default()
            };
            let plan = build_plan(&cam, &light, None, &s).expect("plan");
            let eye32 = cam.position.as_vec3();
            let eye = eye32.as_dvec3();
            let mut rng = Rng(7);
            for _ in 0..4000 {
                let z = cam.near * (cam.far / cam.near).powf(rng.unit());
                let p32 = cam
                    .point_at(rng.range(-1.0, 1.0), rng.range(-1.0, 1.0), z)
                    .as_vec3();
                let p = p32.as_dvec3();
                let Some(i) = plan.select(p) else { continue };
                let (cpu, _) = plan.atlas_coords(i, p);
                let m = (plan.subdivisions[i].clip_from_world * glam::DMat4::from_translation(eye))
                    .as_mat4();
                let c = m * (p32 - eye32).extend(1.0);
                let r = atlas as f32;
                let gpu = glam::Vec2::new((c.x / c.w + 1.0) * 0.5 * r, (1.0 - c.y / c.w) * 0.5 * r);
                worst = worst.max((gpu.as_dvec2() - cpu).abs().max_element());
            }
        }
    }
    eprintln!("nearly edge-on faces, atlas {atlas}: worst f32 texel error {worst:.2e}");
    // One f32 ulp of a texel coordinate near 16384 is 2^-9 = 1.95e-3 texel: the error can be no
    // smaller than that, and measured here it is 2.0e-3 (two ulps allowed).
    assert!(worst < 4e-3, "worst f32 texel error {worst}");
}

#[test]
fn far_near_1e6_with_receivers_only_near_the_eye() {
    // far/near 1e6 where every receiver lies within 20 near distances of the eye: the faces'
    // splits cover only what the receivers span, and no point falls into a neighbour that
    // maps it outside its rectangle.
    let cam = camera(0.01, 1e4, 60.0);
    let c = cam.point_at(0.0, 0.0, 0.1);
    let bounds = ssm::math::Aabb::new(c - DVec3::splat(0.1), c + DVec3::splat(0.1));
    let mut rng = Rng(3);
    for g in [0.0, 5.0, 45.0, 90.0, 170.0] {
        let light = light_at(&cam, g);
        for method in Method::ALL {
            for k in [1, 3, 8] {
                for adaptive in [false, true] {
                    let s = MethodSettings {
                        method,
                        k,
                        adaptive,
                        ..Default::default()
                    };
                    let plan = build_plan(&cam, &light, Some(&bounds), &s).expect("plan");
                    assert!(plan.far / plan.near < 1e3, "fitted far/near");
                    if let Err(e) = check_coverage(&plan, &cam, Some(&bounds), 400, &mut rng) {
                        panic!("{g} deg {s:?}: {e}");
                    }
                }
            }
        }
    }
}
