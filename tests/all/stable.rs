//! The stable plans (`ssm::math::choice::stable`): the standard map's grid is fixed in the world, held
//! plans cover every receiver of the frames that hold them, and they hold while the camera
//! moves slowly.

use glam::DVec3;
use ssm::math::{Camera, Light, Method, MethodSettings, ShadowPlan, Stabilizer};
use ssm::scene::{Scene, SceneKind};

fn settings(method: Method, k: u32) -> MethodSettings {
    MethodSettings {
        method,
        k,
        atlas_size: 1024,
        stable: true,
        ..Default::default()
    }
}

/// Every receiver the renderer draws for `cam`, its frustum from its own near plane to its far
/// plane in the bounds, selects a subdivision that maps it inside its rectangle. Not from the
/// plan's near: a held plan's near and far are depths from the widened camera's eye, pushed
/// back behind the real one, and the slab between the real near plane and that depth is drawn
/// too. The receiver volume's vertices (the nearest receivers among them) and points mixed
/// from them are checked besides the frustum's sample points, so the slab nearest the eye has
/// points of its own wherever the bounds begin. Returns how many points were checked.
fn covers(plan: &ShadowPlan, cam: &Camera, scene: &Scene) -> Result<usize, String> {
    let mut rng = crate::common::Rng(7);
    let vertices =
        ssm::math::geometry::frustum::receiver_points(cam, cam.near, cam.far, Some(&scene.bounds));
    let mut points: Vec<DVec3> = crate::common::frustum_points(cam, 400, &mut rng)
        .into_iter()
        .filter(|p| scene.bounds.contains(*p, 0.0))
        .collect();
    points.extend(&vertices);
    if !vertices.is_empty() {
        // Each a mix of a vertex with its nearest neighbours by view depth and random others.
        let mut by_depth = vertices.clone();
        by_depth.sort_by(|a, b| cam.view_depth(*a).total_cmp(&cam.view_depth(*b)));
        for i in 0..300 {
            let a = by_depth[i % by_depth.len().min(4)];
            let b = vertices[(rng.next_u64() % vertices.len() as u64) as usize];
            let c = vertices[(rng.next_u64() % vertices.len() as u64) as usize];
            let (u, v) = (rng.unit(), rng.unit());
            points.push(a + (b - a) * u * 0.5 + (c - a) * v * 0.5);
        }
    }
    if points.is_empty() {
        return Err("no receiver checked".into());
    }
    for p in &points {
        crate::common::check_point(plan, *p, scene.bounds.diagonal())?;
    }
    Ok(points.len())
}

#[test]
fn the_snapped_uniform_grid_is_fixed_in_the_world() {
    let scene = Scene::build(SceneKind::Boxes, 0);
    let base = scene.camera.camera(4.0 / 3.0, 480.0);
    let light = Light::from_view_angle(&base, 0.6, 0.4);
    for method in [Method::Uniform, Method::Cascades] {
        let mut stab = Stabilizer::default();
        let s = settings(method, 3);
        // A ground point well inside the first view.
        let seen = base.point_at(0.1, -0.4, 1.0) - base.position;
        let probe = base.position + seen * (-base.position.y / seen.y);
        let mut first: Option<(ssm::math::Region, glam::DVec2)> = None;
        let mut compared = 0;
        let mut rebuilds = 0;
        for f in 0..12 {
            let f = f64::from(f);
            // Moving and turning a little: the map moves by whole texels.
            let mut cam = Camera {
                position: base.position + DVec3::new(0.31 * f, 0.05 * f, -0.17 * f),
                ..base
            };
            cam.forward = (base.forward + base.right() * 0.01 * f).normalize();
            cam.up = cam.right().cross(cam.forward).normalize();
            let plan = stab
                .plan(&cam, &light, Some(&scene.bounds), None, &s)
                .expect("plan");
            covers(&plan, &cam, &scene).unwrap_or_else(|e| panic!("{method:?} frame {f}: {e}"));
            let i = plan.select(probe).expect("selected");
            let (t, _) = plan.atlas_coords(i, probe);
            let region = plan.subdivisions[i].region;
            // A new held range resizes the maps: compare within one.
            if stab.rebuilds != rebuilds {
                rebuilds = stab.rebuilds;
                first = None;
            }
            match &first {
                None => first = Some((region, t)),
                Some((r0, t0)) if *r0 == region => {
                    let d = t - *t0;
                    let off = (d - d.round()).abs();
                    assert!(
                        off.max_element() < 1e-6,
                        "{method:?} frame {f}: moved by {d} texels"
                    );
                    compared += 1;
                }
                Some(_) => {}
            }
        }
        assert!(compared >= 8, "{method:?}: {compared} frames compared");
    }
}

#[test]
fn held_plans_cover_every_receiver_and_hold_while_the_camera_moves_slowly() {
    for kind in [SceneKind::Boxes, SceneKind::City, SceneKind::Forest] {
        let scene = Scene::build(kind, 0);
        for method in [Method::Ssm, Method::Lispsm, Method::Tsm] {
            let mut stab = Stabilizer::default();
            let s = settings(method, 3);
            let cam0 = scene.path.sample(0.0).camera(4.0 / 3.0, 480.0);
            let light = Light::from_view_angle(&cam0, 20f64.to_radians(), 0.5);
            let mut previous: Option<ShadowPlan> = None;
            let mut held = 0;
            for f in 0..40 {
                let cam = scene
                    .path
                    .sample(f64::from(f) / 3600.0)
                    .camera(4.0 / 3.0, 480.0);
                let plan = stab
                    .plan(&cam, &light, Some(&scene.bounds), None, &s)
                    .expect("plan");
                covers(&plan, &cam, &scene)
                    .unwrap_or_else(|e| panic!("{kind:?} {method:?} frame {f}: {e}"));
                if let Some(p) = &previous
                    && p.subdivisions.len() == plan.subdivisions.len()
                    && p.subdivisions
                        .iter()
                        .zip(&plan.subdivisions)
                        .all(|(a, b)| a.clip_from_world == b.clip_from_world)
                {
                    held += 1;
                }
                // What holding costs is bounded: the held plan's prediction for this camera
                // is at most 1.6x a fresh plan's. (Not bounded below by it: a stable plan is
                // built otherwise, and the first one on the city path predicts 6.22 where
                // the fresh plan predicts 6.90.)
                let fresh = ssm::math::build_plan(
                    &cam,
                    &light,
                    Some(&scene.bounds),
                    &MethodSettings { stable: false, ..s },
                )
                .expect("fresh");
                assert!(
                    plan.predicted_max_m <= 1.6 * fresh.predicted_max_m * (1.0 + 1e-9),
                    "{kind:?} {method:?} frame {f}: held {} against fresh {}",
                    plan.predicted_max_m,
                    fresh.predicted_max_m
                );
                previous = Some(plan);
            }
            assert_eq!(stab.frames, 40);
            assert!(
                held >= 20,
                "{kind:?} {method:?}: held in {held} of 39 transitions ({} rebuilds)",
                stab.rebuilds
            );
        }
    }
}

/// The held plans of the moving camera cover the receivers from the real camera's near plane
/// with the light at any angle to the view, not only nearly along it: across the view (60 and
/// 90 degrees) a receiver in front of the plan's near face lies beside the region it would
/// project into. Coverage only; enough of the frames must be held plans.
#[test]
fn held_plans_cover_the_receivers_from_the_real_near_plane_at_any_light_angle() {
    let mut held_frames = 0;
    for kind in [SceneKind::Boxes, SceneKind::City, SceneKind::Forest] {
        let scene = Scene::build(kind, 0);
        for angle in [60.0f64, 90.0] {
            for method in [Method::Ssm, Method::Lispsm, Method::Tsm] {
                let mut stab = Stabilizer::default();
                let s = settings(method, 3);
                let cam0 = scene.path.sample(0.0).camera(4.0 / 3.0, 480.0);
                let light = Light::from_view_angle(&cam0, angle.to_radians(), 0.5);
                for f in 0..20 {
                    let cam = scene
                        .path
                        .sample(f64::from(f) / 3600.0)
                        .camera(4.0 / 3.0, 480.0);
                    let rebuilds = stab.rebuilds;
                    let plan = stab
                        .plan(&cam, &light, Some(&scene.bounds), None, &s)
                        .expect("plan");
                    held_frames += usize::from(stab.rebuilds == rebuilds);
                    covers(&plan, &cam, &scene).unwrap_or_else(|e| {
                        panic!("{kind:?} {angle} degrees {method:?} frame {f}: {e}")
                    });
                }
            }
        }
    }
    assert!(held_frames >= 100, "{held_frames} of 360 frames held");
}

#[test]
fn without_stable_every_frame_is_the_fresh_plan() {
    let scene = Scene::build(SceneKind::Plant, 0);
    let cam = scene.camera.camera(4.0 / 3.0, 480.0);
    let light = scene.default_light(&cam);
    let s = MethodSettings {
        method: Method::Ssm,
        k: 3,
        ..Default::default()
    };
    let mut stab = Stabilizer::default();
    let a = stab
        .plan(&cam, &light, Some(&scene.bounds), None, &s)
        .expect("plan");
    let b = ssm::math::build_plan(&cam, &light, Some(&scene.bounds), &s).expect("plan");
    assert_eq!(a.predicted_max_m, b.predicted_max_m);
    assert_eq!(a.subdivisions.len(), b.subdivisions.len());
    assert_eq!(stab.rebuilds, 1);
}
