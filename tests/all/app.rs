//! The demo's frame (`ssm::app`), driven natively as the browser shell drives it: settings
//! changed, frames rendered, and the panel's figures filled, measured m and shimmer included
//! (lavapipe in CI).

use ssm::app::{App, RigInput};
use ssm::math::MethodSettings;
use ssm::platform::headless::{Gpu, Target};
use ssm::scene::SceneKind;
use ssm::ui::{AppSettings, CameraMode};

const SIZE: (u32, u32) = (160, 120);

#[test]
fn the_app_renders_frames_and_fills_the_panels_figures() {
    let Some(gpu) = crate::common::gpu_or_skip("app_frames") else {
        return;
    };
    let target = Target::new(&gpu.device, SIZE.0, SIZE.1);
    let mut app = crate::common::app(&gpu, AppSettings::default());
    check_first_frame(&gpu, &target, &mut app);
    let max = check_measured_frame(&gpu, &target, &mut app);
    check_status_attributes(&app, max);
    check_still_shimmer(&gpu, &target, &mut app);
    check_stable_path(&gpu, &target, &mut app);
    check_city_scene(&gpu, &target, &mut app);
    check_bad_setting(&gpu, &target, &mut app);
}

/// The default frame: the figures filled, nothing measured, no message.
fn check_first_frame(gpu: &Gpu, target: &Target, app: &mut App) {
    let plan = app
        .frame(&gpu.device, &gpu.queue, target.view(), SIZE)
        .expect("a frame");
    let f = &app.figures;
    assert_eq!(f.subdivisions, plan.subdivisions.len());
    assert!(f.predicted_max_m > 0.0 && f.fit.is_some(), "{f:?}");
    assert!(f.measured_m.is_none(), "measurement is off by default");
    assert!(app.frame_messages.is_empty(), "{:?}", app.frame_messages);
}

/// Measurement on: the measured m shows (natively in the same frame); its maximum.
fn check_measured_frame(gpu: &Gpu, target: &Target, app: &mut App) -> f64 {
    app.settings.render.measure = true;
    app.frame(&gpu.device, &gpu.queue, target.view(), SIZE)
        .expect("a measured frame");
    let (max, p95, storage) = app.figures.measured_m.expect("measured m");
    assert!(max > 0.0 && p95 <= max * 1.04, "{max} {p95}");
    // S = max m^2 R^2 / P with P at most the frame's pixels: at least max m^2 R^2 / (w h).
    let atlas = f64::from(app.settings.method.atlas_size);
    let floor = max * max * atlas * atlas / f64::from(SIZE.0 * SIZE.1);
    assert!(
        storage >= floor * (1.0 - 1e-9) && storage.is_finite(),
        "{storage} {floor}"
    );
    max
}

/// What the page's status element says after the measured frame (the browser test reads it
/// there), and the capability notes.
fn check_status_attributes(app: &App, max: f64) {
    let attrs = app.status_attributes();
    let attr = |name: &str| {
        attrs
            .iter()
            .find(|(n, _)| *n == name)
            .map(|(_, v)| v.clone())
            .unwrap_or_else(|| panic!("no {name} in {attrs:?}"))
    };
    assert_eq!(attr("data-measured-m").parse::<f64>().ok(), Some(max));
    assert_eq!(attr("data-method"), "ssm");
    // The settings the browser test tells its states apart by.
    let adaptive = if app.settings.method.adaptive {
        "1"
    } else {
        "0"
    };
    assert_eq!(attr("data-adaptive"), adaptive);
    assert_eq!(attr("data-k"), app.settings.method.k.to_string());
    assert_eq!(
        attr("data-fit"),
        "samples",
        "the second frame is fitted to the first's pixels"
    );
    assert_eq!(
        attr("data-flips"),
        "none",
        "no shimmer figure while it is off"
    );
    assert_eq!(
        attr("data-subdivisions"),
        app.figures.subdivisions.to_string()
    );
    // The capability notes: WebGL2 adds its line to what this device lacks.
    let (native, webgl) = (app.degraded(false), app.degraded(true));
    assert_eq!(webgl.len(), native.len() + 1, "{webgl:?}");
    assert!(webgl.last().is_some_and(|l| l.contains("WebGL2")));
}

/// With the live shimmer measure on and the camera still: zero flips, a figure, not none.
fn check_still_shimmer(gpu: &Gpu, target: &Target, app: &mut App) {
    app.settings.render.shimmer = true;
    for _ in 0..3 {
        app.frame(&gpu.device, &gpu.queue, target.view(), SIZE)
            .expect("a still frame");
    }
    let attrs = app.status_attributes();
    let flips = attrs
        .iter()
        .find(|(n, _)| *n == "data-flips")
        .map(|(_, v)| v.clone())
        .unwrap_or_default();
    assert_eq!(
        flips.parse::<f64>().ok(),
        Some(0.0),
        "no shimmer while still: {flips}"
    );
    let (_, seen) = app.figures.shimmer.expect("live shimmer");
    assert!(seen > 1000, "the still frames saw {seen} pixels");
}

/// A stable plan on a playing path: the live shimmer figure and the rebuild count.
fn check_stable_path(gpu: &Gpu, target: &Target, app: &mut App) {
    app.settings.method.stable = true;
    app.settings.camera = CameraMode::Path;
    app.settings.playing = true;
    for _ in 0..4 {
        app.advance(&RigInput {
            dt: 1.0 / 60.0,
            ..Default::default()
        });
        app.frame(&gpu.device, &gpu.queue, target.view(), SIZE)
            .expect("a path frame");
    }
    assert!(app.settings.path_t > 0.0, "the path plays");
    let (rate, seen) = app.figures.shimmer.expect("live shimmer");
    assert!((0.0..=1.0).contains(&rate) && seen > 0, "{rate} {seen}");
    let (frames, rebuilds) = app.figures.stable_rebuilds.expect("stable figures");
    assert!(frames >= 4 && rebuilds >= 1 && rebuilds <= frames);
}

/// Another scene through the settings, as the panel changes it.
fn check_city_scene(gpu: &Gpu, target: &Target, app: &mut App) {
    app.settings.scene = SceneKind::City;
    app.sync_scene(&gpu.device, false);
    assert_eq!(app.scene.kind, SceneKind::City);
    app.frame(&gpu.device, &gpu.queue, target.view(), SIZE)
        .expect("a city frame");
}

/// A bad setting: no frame, one message, the app still runs.
fn check_bad_setting(gpu: &Gpu, target: &Target, app: &mut App) {
    app.settings.method.xi = f64::NAN;
    assert!(
        app.frame(&gpu.device, &gpu.queue, target.view(), SIZE)
            .is_none()
    );
    assert_eq!(app.frame_messages.len(), 1, "{:?}", app.frame_messages);
    assert!(
        app.frame_messages[0].contains("xi"),
        "{:?}",
        app.frame_messages
    );
    app.settings.method.xi = 0.0;
    assert!(
        app.frame(&gpu.device, &gpu.queue, target.view(), SIZE)
            .is_some()
    );
}

#[test]
fn a_gltf_model_loads_into_the_app_and_a_broken_one_keeps_the_scene() {
    let Some(gpu) = crate::common::gpu_or_skip("app_gltf") else {
        return;
    };
    let target = Target::new(&gpu.device, SIZE.0, SIZE.1);
    let mut app = crate::common::app(&gpu, AppSettings::default());
    let glb = crate::common::gltf_files::cube_glb(
        serde_json::json!({"mesh": 0, "translation": [0.0, 1.0, 0.0]}),
    );
    app.load_gltf(&gpu.device, "cube.glb", &glb);
    assert_eq!(app.scene.kind, SceneKind::Gltf);
    assert_eq!(app.settings.scene, SceneKind::Gltf);
    let tris = app.scene.triangle_count();
    assert!(tris >= 12, "{tris}");
    app.frame(&gpu.device, &gpu.queue, target.view(), SIZE)
        .expect("a frame of the model");
    assert!(app.frame_messages.is_empty(), "{:?}", app.frame_messages);
    // A detail change has nothing to rebuild in a loaded model: it stays.
    app.settings.detail = 3;
    app.sync_scene(&gpu.device, false);
    assert_eq!(app.scene.triangle_count(), tris);
    // A broken file: one message naming it, the model kept, frames still drawn.
    app.load_gltf(
        &gpu.device,
        "broken.glb",
        b"glTF\x02\x00\x00\x00 not really",
    );
    assert_eq!(app.scene.triangle_count(), tris);
    app.frame(&gpu.device, &gpu.queue, target.view(), SIZE)
        .expect("a frame");
    assert_eq!(app.frame_messages.len(), 1, "{:?}", app.frame_messages);
    assert!(
        app.frame_messages[0].starts_with("broken.glb: ")
            && app.frame_messages[0].lines().count() == 1,
        "{:?}",
        app.frame_messages
    );
    // A procedural scene again: the message goes.
    app.settings.scene = SceneKind::Boxes;
    app.sync_scene(&gpu.device, false);
    app.frame(&gpu.device, &gpu.queue, target.view(), SIZE)
        .expect("a frame");
    assert!(app.frame_messages.is_empty(), "{:?}", app.frame_messages);
}

/// Pixels of `img` that are nearly white (the observer's view frustum lines; nothing else in
/// the boxes scene is that bright).
fn white_pixels(img: &image::RgbaImage) -> usize {
    img.pixels()
        .filter(|p| p.0[..3].iter().all(|&c| c > 240))
        .count()
}

#[test]
fn the_observer_view_freezes_the_plan_and_draws_its_frustum_from_outside() {
    let Some(gpu) = crate::common::gpu_or_skip("observer_view") else {
        return;
    };
    let size = (320, 240);
    let target = Target::new(&gpu.device, size.0, size.1);
    // SSM up to k 2, one xi: a choice that has tried every alternative by the second frame
    // (the default's, up to k 8 with the warp per face, goes on trying one a frame).
    let settings = AppSettings {
        method: MethodSettings {
            k: 2,
            one_xi: true,
            ..Default::default()
        },
        ..AppSettings::default()
    };
    let mut app = crate::common::app(&gpu, settings);
    // Two frames: the second is fitted to the pixels the first drew.
    app.frame(&gpu.device, &gpu.queue, target.view(), size)
        .expect("a frame");
    let plain_plan = app
        .frame(&gpu.device, &gpu.queue, target.view(), size)
        .expect("a frame");
    let plain = target.read(&gpu).expect("read back");
    assert!(white_pixels(&plain) < 20, "{}", white_pixels(&plain));

    app.settings.observer = true;
    let frozen = app
        .frame(&gpu.device, &gpu.queue, target.view(), size)
        .expect("an observer frame");
    let seen = target.read(&gpu).expect("read back");
    assert!(app.observer.is_some());
    // The plan is the frozen camera's: the same subdivisions and predicted error.
    assert_eq!(frozen.subdivisions.len(), plain_plan.subdivisions.len());
    assert!((frozen.predicted_max_m - plain_plan.predicted_max_m).abs() < 1e-9);
    // Seen from outside, with the frustum's white lines.
    assert!(
        white_pixels(&seen) > 200,
        "{} white pixels",
        white_pixels(&seen)
    );
    // Input turns the observer, not the camera: the picture changes, the plan does not.
    app.advance(&RigInput {
        drag: (120.0, 30.0),
        dt: 1.0 / 60.0,
        ..Default::default()
    });
    let turned = app
        .frame(&gpu.device, &gpu.queue, target.view(), size)
        .expect("an observer frame");
    assert!((turned.predicted_max_m - frozen.predicted_max_m).abs() < 1e-9);
    let after = target.read(&gpu).expect("read back");
    let moved = after
        .pixels()
        .zip(seen.pixels())
        .filter(|(a, b)| a != b)
        .count();
    assert!(
        moved > 1000,
        "the observer did not move: {moved} pixels changed"
    );
    // Off again: the camera the rig had, untouched by the observer's input.
    app.settings.observer = false;
    // Again a frame to measure the visible depth, then one fitted to it.
    app.frame(&gpu.device, &gpu.queue, target.view(), size)
        .expect("a frame");
    let back = app
        .frame(&gpu.device, &gpu.queue, target.view(), size)
        .expect("a frame");
    assert!(app.observer.is_none());
    assert!((back.predicted_max_m - plain_plan.predicted_max_m).abs() < 1e-6);
    assert!(!app.rig.moved);
}

#[test]
fn the_teaching_window_gets_each_subdivisions_measured_m_beside_its_prediction() {
    let Some(gpu) = crate::common::gpu_or_skip("teaching_measured_m") else {
        return;
    };
    let target = Target::new(&gpu.device, SIZE.0, SIZE.1);
    let mut settings = AppSettings {
        teach_window: true,
        ..AppSettings::default()
    };
    settings.render.measure = true;
    let mut app = crate::common::app(&gpu, settings);
    app.frame(&gpu.device, &gpu.queue, target.view(), SIZE)
        .expect("a frame");
    let (max, _, _) = app.figures.measured_m.expect("measured");
    let teach = app.figures.teach.as_ref().expect("teaching data");
    let (predicted, measured) = ssm::ui::curves::measured_points(teach);
    assert_eq!(predicted.len(), teach.regions.len());
    assert!(!measured.is_empty(), "no subdivision measured");
    // The frame's maximum is its subdivisions' largest, and each one is drawn at its index.
    let largest = measured.iter().map(|p| p[1]).fold(0.0, f64::max);
    assert_eq!(largest, max);
    for [i, m] in measured {
        let r = &teach.regions[i as usize];
        assert_eq!(r.measured_m, Some(m));
        assert!(m > 0.0 && r.predicted_m > 0.0);
    }
    // Measurement off: nothing claimed measured.
    app.settings.render.measure = false;
    app.frame(&gpu.device, &gpu.queue, target.view(), SIZE)
        .expect("a frame");
    let teach = app.figures.teach.as_ref().expect("teaching data");
    assert!(teach.regions.iter().all(|r| r.measured_m.is_none()));
}

/// A still camera keeps its plan fitted to the pixels: every frame after the first reads the
/// samples of the frame before and is fitted to them (the browser test's base view; its
/// WebGPU run once read `visible` a few frames after `samples`).
#[test]
fn a_still_camera_stays_fitted_to_the_samples_frame_after_frame() {
    let Some(gpu) = crate::common::gpu_or_skip("app_still_fit") else {
        return;
    };
    let size = (320, 200);
    let target = Target::new(&gpu.device, size.0, size.1);
    let mut settings = AppSettings::default();
    let ignored = settings.apply_fragment(
        "scene=boxes&method=ssm&k=2&view=final&angle=30&azimuth=60&atlaswin=0&camera=orbit&adaptive=0",
    );
    assert!(ignored.is_empty(), "{ignored:?}");
    let mut app = crate::common::app(&gpu, settings);
    let mut fits = Vec::new();
    for _ in 0..30 {
        app.frame(&gpu.device, &gpu.queue, target.view(), size)
            .expect("a frame");
        fits.push(app.figures.fit.map(|(_, _, f)| f.name()).unwrap_or("none"));
    }
    assert!(
        fits[1..].iter().all(|f| *f == "samples"),
        "fit by frame: {fits:?}"
    );
}

/// Pages that do not pay are not drawn: at a page cost of 1 (a page's draw as dear as the
/// atlas's texels) the demo asked for pages draws SSM's rectangles, and its plan says why; at
/// a page cost of 0 (and no cost for the marking pass) it draws the pages; at a page cost of
/// 0 and a marking pass as dear as a thousand atlases, the rectangles again.
#[test]
fn the_demo_draws_the_rectangles_where_pages_do_not_pay() {
    let Some(gpu) = crate::common::gpu_or_skip("app_pages_pay") else {
        return;
    };
    let size = (320, 200);
    let target = Target::new(&gpu.device, size.0, size.1);
    for (cost, paging, paged) in [("1", "0", false), ("0", "0", true), ("0", "100", false)] {
        let mut settings = AppSettings::default();
        let ignored = settings.apply_fragment(&format!(
            "scene=city&method=ssm&k=3&pages=1&pagecost={cost}&pagingcost={paging}&view=final&angle=45&atlas=1024&atlaswin=0&camera=orbit"
        ));
        assert!(ignored.is_empty(), "{ignored:?}");
        let mut app = crate::common::app(&gpu, settings);
        let mut plans = Vec::new();
        for _ in 0..8 {
            plans.push(
                app.frame(&gpu.device, &gpu.queue, target.view(), size)
                    .expect("a frame"),
            );
        }
        let drawn: Vec<bool> = plans.iter().map(|p| p.pages.is_some()).collect();
        assert!(
            drawn[3..].iter().all(|d| *d == paged),
            "page cost {cost}, paging cost {paging}: paged by frame {drawn:?}"
        );
        let last = plans.last().expect("a plan");
        assert_eq!(
            last.choice.why.contains("pages do not pay"),
            !paged,
            "page cost {cost}, paging cost {paging}: {}",
            last.choice.why
        );
    }
}

/// The demo pages one frame late: with virtual shadow maps (and with pages inside SSM), the
/// plans drawn after the first frames carry pages that the frame before marked, every one of
/// them inside the pool; the level scale follows the pool until no tile is refused; and a
/// measured frame's largest m is the closed form's bound for VSM (the level scale `s`); a still
/// camera keeps its pages and its marks.
#[test]
fn the_demo_draws_pages_marked_the_frame_before() {
    let Some(gpu) = crate::common::gpu_or_skip("app_pages") else {
        return;
    };
    let size = (320, 200);
    let target = Target::new(&gpu.device, size.0, size.1);
    for fragment in ["method=vsm", "method=ssm&k=3&pages=1"] {
        let mut settings = AppSettings::default();
        let ignored = settings.apply_fragment(&format!(
            "scene=city&{fragment}&view=final&angle=45&atlas=1024&atlaswin=0&camera=orbit&measure=1"
        ));
        assert!(ignored.is_empty(), "{ignored:?}");
        let mut app = crate::common::app(&gpu, settings);
        let mut paged = Vec::new();
        let mut last = None;
        for _ in 0..40 {
            let plan = app
                .frame(&gpu.device, &gpu.queue, target.view(), size)
                .expect("a frame");
            paged.push(plan.pages.is_some());
            last = Some(plan);
        }
        assert!(
            paged[3..].iter().all(|p| *p),
            "{fragment}: paged by frame {paged:?}"
        );
        let plan = last.expect("a plan");
        let pages = plan.pages.as_ref().expect("pages");
        assert_eq!(
            pages.dropped, 0,
            "{fragment}: tiles refused in the last frame"
        );
        assert!(pages.used_texels <= pages.pool_texels);
        // The demo caches its pages: the camera still, the last frame kept nearly all of them.
        let (n, _, kept) = app.figures.pages.expect("the pages' figures");
        assert_eq!(n, pages.pages.len());
        assert!(
            kept * 10 >= n * 9,
            "{fragment}: the cache kept {kept} of {n} pages of a still camera"
        );
        // Nor does it mark them again: its marks still serve its plan (the marking pass ran in
        // the first frames, or nothing would be paged).
        assert_eq!(
            app.figures.compute_ms.1, None,
            "{fragment}: a still camera's last frame marked its pages again"
        );
        assert!(
            app.figures.compute_ms.0.is_some(),
            "{fragment}: no timestamps"
        );
        let stats = app.error_stats().expect("measured");
        if fragment == "method=vsm" {
            let s = plan.settings.vsm_scale;
            // Every level's pixels get at most s (the fallback's are its own).
            let f = plan.fallback.expect("fallback");
            for (i, m) in stats.max_m_by_subdivision.iter().enumerate() {
                if i != f && i < plan.subdivisions.len() {
                    assert!(
                        *m <= s * 1.01,
                        "{fragment}: level {i} max m {m} above s {s}"
                    );
                }
            }
        }
        // The page's status says the pages drawn, and nothing of pages being off.
        assert_eq!(status(&app, "data-pages"), n.to_string(), "{fragment}");
        assert_eq!(status(&app, "data-pages-off"), "0", "{fragment}");
        // Without the fit to the samples (as without compute shaders, on WebGL2) nothing is
        // paged, and one line says so: the plan drawn without pages, virtual shadow maps as
        // the uniform map of the same atlas.
        app.settings.render.sample_bounds = false;
        let plan = app
            .frame(&gpu.device, &gpu.queue, target.view(), size)
            .expect("a frame");
        assert!(plan.pages.is_none(), "{fragment}: paged without the fit");
        assert_eq!(status(&app, "data-pages"), "0", "{fragment}");
        assert_eq!(status(&app, "data-pages-off"), "1", "{fragment}");
        let said: Vec<&String> = app
            .frame_messages
            .iter()
            .filter(|m| m.contains("pages"))
            .collect();
        assert_eq!(said.len(), 1, "{fragment}: {said:?}");
        if fragment == "method=vsm" {
            assert_eq!(
                plan.settings.method,
                ssm::math::Method::Uniform,
                "{fragment}"
            );
            assert!(said[0].contains("uniform map"), "{said:?}");
        } else {
            assert_eq!(plan.settings.method, ssm::math::Method::Ssm, "{fragment}");
        }
    }
}

/// The value of the status attribute `name` after the app's last frame.
fn status(app: &App, name: &str) -> String {
    app.status_attributes()
        .into_iter()
        .find(|(n, _)| *n == name)
        .map(|(_, v)| v)
        .unwrap_or_else(|| panic!("no status attribute {name}"))
}
