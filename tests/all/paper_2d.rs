//! The constructed matrices against the analysis, in the paper's 2D setting: light perpendicular
//! to the view direction, in the camera's vertical plane, so that one frustum face (the top)
//! is seen by the light. The texel-to-pixel width ratio is measured from the actual
//! `clip_from_world` matrices at many depths and its maximum compared with Eq. 5 / 7 / 9.

use glam::DVec3;
use ssm::math::error::analysis;
use ssm::math::error::texel::m_at;
use ssm::math::{Camera, Light, Method, MethodSettings, ShadowPlan, build_plan};

const ATLAS: u32 = 4096;

fn setup(alpha: f64) -> (Camera, Light) {
    let mut cam = Camera::look_at(DVec3::ZERO, DVec3::NEG_Z, DVec3::Y);
    cam.near = 1.0;
    cam.far = alpha;
    cam.fov_y = 60f64.to_radians();
    cam.aspect = 4.0 / 3.0;
    cam.height_px = 768.0;
    (
        cam,
        Light {
            direction: DVec3::NEG_Y,
        },
    )
}

fn plan(cam: &Camera, light: &Light, method: Method, xi: f64, k: u32) -> ShadowPlan {
    let settings = MethodSettings {
        method,
        xi,
        k,
        atlas_size: ATLAS,
        gutter: 0,
        // The paper's layout (one column, heights by Eq. 6), which its equations assume.
        packed_layout: false,
        // Exactly the k and the warp asked for: the equations are of those.
        adaptive: false,
        ..Default::default()
    };
    build_plan(cam, light, None, &settings).expect("plan")
}

/// Max of the measured (m_x, m_y) over points of the top face: m_y over a grid of depths and
/// lateral positions, m_x on the centre line where Eq. 8 holds.
fn measured_max(plan: &ShadowPlan, cam: &Camera) -> (f64, f64) {
    let (mut mx, mut my) = (0.0f64, 0.0f64);
    let steps = 4000;
    for i in 0..=steps {
        let z = cam.near * (cam.far / cam.near).powf(f64::from(i) / f64::from(steps));
        for x in [-1.0, -0.5, 0.0, 0.5, 1.0] {
            let p = cam.point_at(x, 1.0, z);
            let s = plan.select(p).expect("selected");
            let m = m_at(&plan.subdivisions[s], plan.atlas_size, cam, p);
            my = my.max(m.y);
            if x == 0.0 {
                mx = mx.max(m.x);
            }
        }
    }
    (mx, my)
}

fn assert_within(measured: f64, predicted: f64, rel: f64, what: &str) {
    let err = (measured - predicted).abs() / predicted;
    assert!(
        err <= rel,
        "{what}: measured {measured:.6}, predicted {predicted:.6} ({:.3}% off)",
        100.0 * err
    );
}

#[test]
fn ssm_matches_eq7_and_eq9() {
    for alpha in [10.0, 100.0, 1000.0] {
        let (cam, light) = setup(alpha);
        let two_tan = 2.0 * cam.tan_half_fov_y();
        let rp_y = cam.height_px / f64::from(ATLAS);
        let rp_x = cam.width_px() / f64::from(ATLAS);
        for k in [1, 2, 3, 4] {
            for xi in [-1.0, -0.5, 0.0, 0.5, 1.0] {
                let p = plan(&cam, &light, Method::Ssm, xi, k);
                assert_eq!(p.subdivisions.len(), k as usize, "one face, k splits");
                let (mx, my) = measured_max(&p, &cam);
                let what = format!("alpha {alpha} k {k} xi {xi}");
                let eq7 = analysis::m_max_z_k(xi, alpha, k, rp_y, two_tan);
                assert_within(my, eq7, 0.01, &format!("{what}: m_z vs Eq. 7"));
                let alpha_k = alpha.powf(1.0 / f64::from(k));
                let eq9 = analysis::m_max_x(xi, alpha_k, rp_x);
                assert_within(mx, eq9, 0.01, &format!("{what}: m_x vs Eq. 9"));
                // The plan's own per-axis prediction is the same closed form; by the texel's
                // largest extent (the iso-t lines fan out from the centre of projection, so
                // texels off the centre line are sheared even here) it is never less.
                assert_within(
                    p.predicted_max_m_paper,
                    eq7.max(eq9),
                    0.01,
                    &format!("{what}: plan"),
                );
                assert!(p.predicted_max_m >= p.predicted_max_m_paper, "{what}");
            }
        }
    }
}

#[test]
fn lispsm_matches_eq5_and_eq9_at_90_degrees() {
    for alpha in [10.0, 100.0, 1000.0] {
        let (cam, light) = setup(alpha);
        let two_tan = 2.0 * cam.tan_half_fov_y();
        for xi in [-0.5, 0.0, 0.5, 1.0] {
            let p = plan(&cam, &light, Method::Lispsm, xi, 1);
            let (mx, my) = measured_max(&p, &cam);
            let eq5 = analysis::m_max_z(xi, alpha, cam.height_px / f64::from(ATLAS), two_tan);
            let eq9 = analysis::m_max_x(xi, alpha, cam.width_px() / f64::from(ATLAS));
            assert_within(
                my,
                eq5,
                0.01,
                &format!("alpha {alpha} xi {xi}: lispsm m_z vs Eq. 5"),
            );
            assert_within(
                mx,
                eq9,
                0.01,
                &format!("alpha {alpha} xi {xi}: lispsm m_x vs Eq. 9"),
            );
        }
    }
}

#[test]
fn uniform_matches_eq5_at_xi_minus_one() {
    let alpha = 100.0;
    let (cam, light) = setup(alpha);
    let p = plan(&cam, &light, Method::Uniform, 0.0, 1);
    let (_, my) = measured_max(&p, &cam);
    let eq5 = analysis::m_max_z(
        -1.0,
        alpha,
        cam.height_px / f64::from(ATLAS),
        2.0 * cam.tan_half_fov_y(),
    );
    assert_within(my, eq5, 0.01, "uniform m_z vs Eq. 5 at xi = -1");
}

#[test]
fn face_subdivision_lowers_the_measured_error_as_eq7_says() {
    let alpha = 1000.0;
    let (cam, light) = setup(alpha);
    let m: Vec<f64> = (1..=4)
        .map(|k| measured_max(&plan(&cam, &light, Method::Ssm, 0.0, k), &cam).1)
        .collect();
    for w in m.windows(2) {
        assert!(
            w[1] < w[0],
            "more face subdivisions must lower the z error: {m:?}"
        );
    }
}
