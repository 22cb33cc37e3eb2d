//! Coverage, as property tests over random cameras, lights and settings: every point of the
//! view frustum (clipped to the scene bounds) belongs to exactly one subdivision by the shader's
//! selection rule, and that subdivision maps it inside its own rectangle with depth in [0, 1];
//! rectangles are disjoint and inside the atlas. Also: the SSM closed-form errors bound the
//! errors measured from the matrices, in any configuration.

use crate::common::{Rng, bounds_points, check_coverage, check_point, frustum_points};

use glam::DVec3;
use proptest::prelude::*;
use ssm::math::build::samples::{Samples, boxes_from_points};
use ssm::math::error::predict::narrowest_beam_samples;
use ssm::math::error::texel::m_at;
use ssm::math::{
    Aabb, Camera, CanonicalFrame, Light, Method, MethodSettings, build_plan, build_plan_samples,
};

/// One random frame of the property tests (also the plan cost tests' distribution).
#[derive(Debug, Clone)]
pub struct Case {
    pub camera: Camera,
    pub light: Light,
    pub bounds: Option<Aabb>,
    pub settings: MethodSettings,
}

pub fn case_from_seed(seed: u64) -> Case {
    let mut rng = Rng(seed);
    let pos = DVec3::new(
        rng.range(-50.0, 50.0),
        rng.range(-50.0, 50.0),
        rng.range(-50.0, 50.0),
    );
    let fwd = rng.unit_vector();
    let mut camera = Camera::look_at(pos, pos + fwd, rng.unit_vector());
    camera.fov_y = rng.range(1.0, 170.0).to_radians();
    camera.aspect = rng.range(0.3, 3.0);
    camera.near = 10f64.powf(rng.range(-2.0, 1.0));
    camera.far = camera.near * 10f64.powf(rng.range(1e-4, 6.0));
    camera.height_px = rng.range(64.0, 2160.0).round();
    // A third of the lights within a few degrees of the view direction (or its opposite).
    let direction = match rng.next_u64() % 3 {
        0 => rng.unit_vector(),
        1 => {
            let tilt = rng.range(0.0, 5.0).to_radians();
            Light::from_view_angle(&camera, tilt, rng.range(0.0, 6.3)).direction
        }
        _ => {
            let tilt = rng.range(175.0, 180.0).to_radians();
            Light::from_view_angle(&camera, tilt, rng.range(0.0, 6.3)).direction
        }
    };
    let bounds = rng.next_u64().is_multiple_of(2).then(|| {
        let c = camera.point_at(
            rng.range(-1.0, 1.0),
            rng.range(-1.0, 1.0),
            camera.near + rng.unit() * (camera.far - camera.near),
        );
        let half =
            DVec3::new(rng.unit(), rng.unit(), rng.unit()) * camera.far * rng.range(0.05, 1.0);
        Aabb::new(c - half, c + half)
    });
    // The methods of rectangles (virtual shadow maps' levels are virtual until paged: their
    // coverage is tests/all/pages.rs's, drawn).
    let method = Method::RECTANGLES[(rng.next_u64() % Method::RECTANGLES.len() as u64) as usize];
    let settings = MethodSettings {
        method,
        xi: rng.range(-1.0, 1.0),
        k: 1 + (rng.next_u64() % 8) as u32,
        lambda: rng.unit(),
        tsm_focus: rng.range(0.05, 0.95),
        atlas_size: 64 << (rng.next_u64() % 9),
        gutter: (rng.next_u64() % 4) as u32,
        packed_layout: !rng.next_u64().is_multiple_of(4),
        adaptive: rng.next_u64().is_multiple_of(2),
        frame: if rng.next_u64().is_multiple_of(2) {
            CanonicalFrame::Median
        } else {
            CanonicalFrame::Altitude
        },
        stable: rng.next_u64().is_multiple_of(3),
        predict: true,
        ..MethodSettings::default()
    };
    Case {
        camera,
        light: Light { direction },
        bounds,
        settings,
    }
}

fn run_case(case: &Case, seed: u64) -> Result<(), String> {
    let plan = build_plan(
        &case.camera,
        &case.light,
        case.bounds.as_ref(),
        &case.settings,
    )
    .map_err(|e| format!("plan failed: {e}"))?;
    let mut rng = Rng(seed ^ 0xABCD);
    // At least one point is checked: check_coverage refuses to check none.
    check_coverage(&plan, &case.camera, case.bounds.as_ref(), 600, &mut rng).map(|_| ())
}

/// The "pixels" of a frame for the sample fit: points of the receiver volume, all of it or,
/// for most seeds, only those in a random box of it (a frame whose pixels are a few objects,
/// or one subdivision's worth). Never empty: where the frustum's sample points all miss the
/// bounds, the bounds' points in the frustum (their centre is one, by `case_from_seed`).
pub fn pixels_of(case: &Case, rng: &mut Rng) -> Vec<DVec3> {
    let cam = &case.camera;
    let mut all: Vec<DVec3> = frustum_points(cam, 800, rng)
        .into_iter()
        .filter(|p| case.bounds.is_none_or(|b| b.contains(*p, 0.0)))
        .collect();
    if let (true, Some(b)) = (all.is_empty(), &case.bounds) {
        all = bounds_points(cam, b, 64, rng);
    }
    if rng.next_u64().is_multiple_of(4) || all.is_empty() {
        return all;
    }
    let c = all[(rng.next_u64() % all.len() as u64) as usize];
    let half = DVec3::splat((c - cam.position).length() * rng.range(0.01, 0.5));
    all.into_iter()
        .filter(|p| (*p - c).abs().cmple(half).all())
        .collect()
}

/// The light-plane region casters are culled against, of the subdivision that shadows `p`,
/// holds `p`: no caster over it is left out of the map it reads.
fn in_culling_region(plan: &ssm::math::ShadowPlan, p: DVec3, scale: f64) -> Result<(), String> {
    let i = plan.select(p).ok_or("no subdivision")?;
    let q = plan.light_from_world.transform_point3(p);
    let s = &plan.subdivisions[i];
    if ssm::math::geometry::polygon::contains(
        &s.ls_region,
        glam::DVec2::new(q.x, q.y),
        1e-9 * scale,
    ) {
        Ok(())
    } else {
        Err(format!(
            "{p} selects {} outside its caster region",
            s.region.label()
        ))
    }
}

/// A plan fitted to the samples of a first plan's frame covers every one of those pixels,
/// whatever structure it chooses. A case with no pixel to check is an error, not a pass.
fn run_samples_case(case: &Case, seed: u64) -> Result<(), String> {
    let mut settings = case.settings;
    settings.stable = false;
    let first = build_plan(&case.camera, &case.light, case.bounds.as_ref(), &settings)
        .map_err(|e| format!("plan failed: {e}"))?;
    let mut rng = Rng(seed ^ 0x5A5A);
    let pixels = pixels_of(case, &mut rng);
    if pixels.is_empty() {
        return Err("no pixel to check".into());
    }
    let cam = &case.camera;
    let boxes = boxes_from_points(&first, cam.position, cam.forward, &pixels);
    let samples = Samples::from_boxes(&first, &boxes);
    // Half the seeds keep the fallback map of a moving camera's plan: then every point of the
    // receiver volume is covered, not only the samples.
    let fallback = seed.is_multiple_of(2);
    // A third of the seeds turn the light up to 10 degrees between the two frames: the pieces
    // are then seen as prisms from the new light.
    let light = if seed % 3 == 1 {
        let axis = rng.unit_vector();
        let turn = glam::DQuat::from_axis_angle(axis, rng.range(0.0, 10.0).to_radians());
        Light {
            direction: turn * case.light.direction,
        }
    } else {
        case.light
    };
    let plan = build_plan_samples(
        cam,
        &light,
        case.bounds.as_ref(),
        &samples,
        &settings,
        fallback,
    )
    .map_err(|e| format!("fitted plan failed: {e}"))?;
    let scale = case.bounds.map_or(cam.far, |b| b.diagonal().max(cam.far)) + cam.position.length();
    crate::common::check_finite(&plan)?;
    crate::common::check_rects(&plan)?;
    if plan.subdivisions.is_empty() {
        return Err(format!("no subdivisions for {} pixels", pixels.len()));
    }
    if plan.fallback.is_some() {
        // Regions the samples left out hold no subdivision: their points select the nearest
        // one and, outside its rectangle, take the fallback.
        let all = frustum_points(cam, 400, &mut rng)
            .into_iter()
            .filter(|p| case.bounds.is_none_or(|b| b.contains(*p, 0.0)));
        for p in all {
            check_point(&plan, p, scale).map_err(|e| format!("with the fallback: {e}"))?;
            in_culling_region(&plan, p, scale)?;
        }
    }
    for p in &pixels {
        in_culling_region(&plan, *p, scale)?;
        check_point(&plan, *p, scale).map_err(|e| {
            format!(
                "{e} (first plan {} subdivisions, fitted {})",
                first.subdivisions.len(),
                plan.subdivisions.len()
            )
        })?;
    }
    Ok(())
}

/// A random seed of the property test below (session 10): a sample pixel beside the eye lies
/// on the frustum's edge between the top and left faces, at the near plane's canonical depth,
/// in a sliver of the top face's first split. That split was dropped as empty (its area
/// measured against the whole wedge, which reaches 7e5 times the near distance), so the pixel
/// selected the nearest subdivision (`left.0`) and lay 0.057 outside its caster region.
#[test]
fn a_pixel_on_the_frustum_edge_beside_the_eye_keeps_its_subdivision() {
    let seed = 12385129064382502149;
    if let Err(e) = run_samples_case(&case_from_seed(seed), seed) {
        panic!("{e}");
    }
}

/// SSM's closed form (Eq. 7-9) bounds the per-axis m at every receiver on the lit faces of
/// the case of `seed` (exactly the splits asked for). A case checks at least one receiver:
/// where its bounds hold none of the faces' samples, it is checked without them.
fn closed_form_case(seed: u64) -> Result<(), String> {
    let mut case = case_from_seed(seed);
    case.settings.method = Method::Ssm;
    // The closed form of the splits asked for, not the adaptive choice.
    case.settings.adaptive = false;
    // With bounds the warps are fitted to the receivers: the bound must hold at every
    // receiver on the faces (where the pixel beams along each light ray are narrowest).
    let d = case.light.direction;
    let d_view = if d.dot(case.camera.forward) >= 0.0 {
        d
    } else {
        -d
    };
    let samples = narrowest_beam_samples(&case.camera, d_view, 40, 9);
    let in_bounds = |b: &Option<ssm::math::Aabb>| -> Vec<DVec3> {
        samples
            .iter()
            .copied()
            .filter(|p| b.is_none_or(|b| b.contains(*p, 0.0)))
            .collect()
    };
    let mut receivers = in_bounds(&case.bounds);
    if receivers.is_empty() {
        case.bounds = None;
        receivers = in_bounds(&None);
    }
    if receivers.is_empty() {
        return Err(format!("no receiver to check\n{case:#?}"));
    }
    let plan = build_plan(
        &case.camera,
        &case.light,
        case.bounds.as_ref(),
        &case.settings,
    )
    .map_err(|e| e.to_string())?;
    for p in receivers {
        let i = plan.select(p).ok_or("not selected")?;
        let s = &plan.subdivisions[i];
        let m = m_at(s, plan.atlas_size, &case.camera, p);
        let bound = s.predicted;
        // Within 1e-5: the gradients at a point 1e5 from the origin lose some digits to
        // cancellation (seed 11504501750372780170: m_y 1326278.28 measured against
        // 1326276.92, 1.02e-6 above).
        let within = |m: f64, b: f64| m <= b * (1.0 + 1e-5) + 1e-12;
        if !(within(m.x, bound.m_x) && within(m.y, bound.m_y)) {
            return Err(format!(
                "{}: measured {m} above predicted ({}, {}) at {p}\n{case:#?}",
                s.region.label(),
                bound.m_x,
                bound.m_y
            ));
        }
    }
    Ok(())
}

/// A seed where the gradients' rounding put the measured m 1.02e-6 above the closed form.
#[test]
fn the_closed_form_bounds_m_within_rounding_far_from_the_origin() {
    if let Err(e) = closed_form_case(11504501750372780170) {
        panic!("{e}");
    }
}

/// Two random seeds of the property test below (session 10): LiSPSM at a 128 atlas, fitted to
/// samples with the fallback map kept, where a receiver that takes the fallback lay outside its
/// caster region (the receivers' hull in the light plane) by 0.3% and 6% of its size. The
/// hull had a dent: two receivers 1.4e-12 apart, inside it, kept as a reflex pair by the
/// chain's rounding (`polygon::convex_hull` now merges such points and drops reflex vertices).
#[test]
fn a_point_that_takes_the_fallback_lies_in_its_caster_region() {
    for seed in [6230769587166765834, 17163934415149696010] {
        if let Err(e) = run_samples_case(&case_from_seed(seed), seed) {
            panic!("seed {seed}: {e}");
        }
    }
}

/// A paged plan (pages inside any method of rectangles, or virtual shadow maps) fitted to the
/// samples of a first frame and paged from the CPU's marks of those pixels
/// ([`crate::common::cpu_marks`]): every pixel selects a subdivision, its tile's page or the
/// fallback map, and maps into that map's rectangle (`check_point`); and most cases allocate
/// pages (counted by the caller).
fn run_paged_case(case: &Case, seed: u64) -> Result<(usize, usize), String> {
    let mut rng = Rng(seed ^ 0x9E37);
    let all = ssm::math::Method::ALL;
    let method = all[(rng.next_u64() % all.len() as u64) as usize];
    let settings = MethodSettings {
        method,
        stable: false,
        pages: true,
        page_grid: 1 + (rng.next_u64() % 32) as u32,
        page_texels: 8 << (rng.next_u64() % 4),
        vsm_scale: rng.range(0.25, 4.0),
        ..case.settings
    };
    let cam = &case.camera;
    let first = build_plan(cam, &case.light, case.bounds.as_ref(), &settings)
        .map_err(|e| format!("plan failed: {e}"))?;
    let pixels = pixels_of(case, &mut rng);
    let boxes = boxes_from_points(&first, cam.position, cam.forward, &pixels);
    let samples = Samples::from_boxes(&first, &boxes);
    let plan = build_plan_samples(
        cam,
        &case.light,
        case.bounds.as_ref(),
        &samples,
        &settings,
        true,
    )
    .map_err(|e| format!("fitted plan failed: {e}"))?;
    if plan.page_grid() == 0 {
        return Err(format!(
            "{method:?}: a paged setting's plan has no page grid"
        ));
    }
    let marks = crate::common::cpu_marks(&plan, cam, &pixels);
    let paged = plan.with_pages(&marks, method.always_paged());
    crate::common::check_finite(&paged)?;
    // Every rectangle the plan draws fits the shadow pass: its pages, coarse pages and
    // fallback map (a pass that held only the pages and one more dropped the fallback map).
    if paged.draws().len() > ssm::render::MAX_DRAWS {
        return Err(format!(
            "{method:?}: {} draws, the shadow pass holds {}",
            paged.draws().len(),
            ssm::render::MAX_DRAWS
        ));
    }
    let pages = paged.pages.as_ref().map_or(0, |p| p.pages.len());
    let scale = case.bounds.map_or(cam.far, |b| b.diagonal().max(cam.far)) + cam.position.length();
    for p in &pixels {
        check_point(&paged, *p, scale).map_err(|e| format!("{method:?} paged: {e}"))?;
    }
    Ok((pages, pixels.len()))
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 600, ..ProptestConfig::default() })]

    #[test]
    fn a_plan_fitted_to_samples_covers_every_sample(seed in any::<u64>()) {
        let case = case_from_seed(seed);
        if let Err(e) = run_samples_case(&case, seed) {
            prop_assert!(false, "{e}\n{case:#?}");
        }
    }

    #[test]
    fn every_frustum_point_is_covered_exactly_once(seed in any::<u64>()) {
        let case = case_from_seed(seed);
        if let Err(e) = run_case(&case, seed) {
            prop_assert!(false, "{e}\n{case:#?}");
        }
    }

    #[test]
    fn ssm_closed_form_bounds_the_measured_error(seed in any::<u64>()) {
        if let Err(e) = closed_form_case(seed) {
            prop_assert!(false, "{e}");
        }
    }

    /// [`run_paged_case`] on new random cases every run (every method, virtual shadow maps
    /// too, paged), beside the fixed sweep of
    /// [`every_pixel_of_a_paged_plan_is_covered_by_its_page_or_the_fallback`], which also
    /// checks that most cases are paged.
    #[test]
    fn every_pixel_of_a_random_paged_plan_is_covered(seed in any::<u64>()) {
        let case = case_from_seed(seed);
        if let Err(e) = run_paged_case(&case, seed) {
            prop_assert!(false, "{e}\n{case:#?}");
        }
    }
}

#[test]
fn a_frustum_that_misses_the_scene_has_no_subdivisions() {
    let cam = Camera::look_at(DVec3::ZERO, DVec3::NEG_Z, DVec3::Y);
    let light = Light::from_view_angle(&cam, 0.5, 0.0);
    let behind = Aabb::new(DVec3::new(-1.0, -1.0, 5.0), DVec3::new(1.0, 1.0, 6.0));
    for method in Method::ALL {
        let s = MethodSettings {
            method,
            ..Default::default()
        };
        let plan = build_plan(&cam, &light, Some(&behind), &s).expect("plan");
        assert!(plan.subdivisions.is_empty(), "{method:?}");
    }
}

#[test]
fn a_plan_without_the_sampled_prediction_draws_the_same_subdivisions() {
    // SSM's layout reads its closed-form errors, so the renderer's plan (predict off) is the
    // figures' plan (predict on) but for the sampled maxima, on any camera and light.
    let mut compared = 0;
    for seed in 0..64u64 {
        let case = case_from_seed(seed);
        let settings = MethodSettings {
            method: Method::Ssm,
            adaptive: false,
            stable: false,
            ..case.settings
        };
        let with = build_plan(&case.camera, &case.light, case.bounds.as_ref(), &settings);
        let without = build_plan(
            &case.camera,
            &case.light,
            case.bounds.as_ref(),
            &MethodSettings {
                predict: false,
                ..settings
            },
        );
        let (Ok(with), Ok(without)) = (with, without) else {
            continue;
        };
        assert_eq!(
            with.subdivisions.len(),
            without.subdivisions.len(),
            "{seed}"
        );
        for (a, b) in with.subdivisions.iter().zip(&without.subdivisions) {
            assert_eq!(a.clip_from_world, b.clip_from_world, "{seed}");
            assert_eq!(a.planes, b.planes, "{seed}");
            assert_eq!(a.rect, b.rect, "{seed}");
            // The closed form (per axis) is what is left; the sampled extent is never below.
            assert_eq!(b.predicted.m_max, a.predicted.m_max_paper, "{seed}");
            assert!(a.predicted.m_max >= b.predicted.m_max, "{seed}");
        }
        compared += usize::from(!with.subdivisions.is_empty());
    }
    assert!(compared > 30, "{compared} plans compared");
    // Stable plans read the prediction: asking for one without it is a one-line error.
    let case = case_from_seed(1);
    let bad = MethodSettings {
        stable: true,
        predict: false,
        ..case.settings
    };
    let err =
        build_plan(&case.camera, &case.light, case.bounds.as_ref(), &bad).expect_err("refused");
    assert!(err.to_string().contains("predict"), "{err}");
}

#[test]
fn faces_without_receivers_get_no_atlas_space() {
    // Light along the view: in the light plane the four faces are the triangles around the
    // view axis. Receivers only below and left of the axis (x < 0, y < 0 in view space) leave
    // the top and right faces empty.
    let mut cam = Camera::look_at(DVec3::ZERO, DVec3::NEG_Z, DVec3::Y);
    cam.far = 50.0;
    let light = Light {
        direction: cam.forward,
    };
    let corner = Aabb::new(
        DVec3::new(-20.0, -20.0, -45.0),
        DVec3::new(-1.0, -1.0, -5.0),
    );
    let s = MethodSettings {
        method: Method::Ssm,
        k: 2,
        adaptive: false,
        ..Default::default()
    };
    let all = build_plan(&cam, &light, None, &s).expect("plan");
    let clipped = build_plan(&cam, &light, Some(&corner), &s).expect("plan");
    assert_eq!(all.subdivisions.len(), 8);
    let faces: Vec<_> = clipped
        .subdivisions
        .iter()
        .filter_map(|s| match s.region {
            ssm::math::Region::Face { face, .. } => Some(face),
            _ => None,
        })
        .collect();
    assert!(!faces.is_empty());
    assert!(
        faces
            .iter()
            .all(|f| matches!(f, ssm::math::Face::Bottom | ssm::math::Face::Left)),
        "{faces:?}"
    );
    // The plan says what it left out: the empty faces' subdivisions (both splits of two faces).
    assert_eq!(all.choice.empty, 0);
    assert_eq!(
        clipped.choice.empty as usize,
        8 - clipped.subdivisions.len(),
        "{:?}",
        clipped.choice
    );
    assert!(clipped.choice.empty >= 4, "{:?}", clipped.choice);
    // The two remaining faces share the atlas: more texels each than with all four.
    assert!(clipped.subdivisions[0].rect.area() > all.subdivisions[0].rect.area());
    let mut rng = Rng(7);
    check_coverage(&clipped, &cam, Some(&corner), 4000, &mut rng).expect("coverage");
}

/// [`run_paged_case`] over 300 random cases: every method, virtual shadow maps too, paged; no
/// case fails, and pages are allocated in most (a plan whose tiles all took the fallback map
/// would pass the coverage alone).
#[test]
fn every_pixel_of_a_paged_plan_is_covered_by_its_page_or_the_fallback() {
    let (mut cases, mut with_pages, mut points) = (0usize, 0usize, 0usize);
    for seed in 0..300u64 {
        let case = case_from_seed(seed.wrapping_mul(0x9E37_79B9_7F4A_7C15));
        match run_paged_case(&case, seed) {
            Ok((pages, checked)) => {
                cases += 1;
                with_pages += usize::from(pages > 0);
                points += checked;
            }
            Err(e) => panic!("seed {seed}: {e}"),
        }
    }
    eprintln!("{cases} paged cases, {with_pages} with pages, {points} pixels checked");
    assert!(
        with_pages * 4 >= cases * 3,
        "{with_pages} of {cases} cases paged"
    );
    assert!(
        points >= 100 * cases,
        "{points} pixels checked in {cases} cases"
    );
}
