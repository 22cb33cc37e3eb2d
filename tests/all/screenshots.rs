//! Screenshot tests, rendered headless (lavapipe in CI) and compared with committed references
//! in `tests/snapshots/` using a per-pixel threshold plus a small budget of failing pixels.
//!
//! - A missing reference fails and prints the command that blesses it.
//! - A failure writes `NAME.new.png` and `NAME.diff.png` next to the reference.
//! - References are blessed only on purpose: `UPDATE_SNAPSHOTS=1 cargo test --test all screenshots::`,
//!   and never under CI (`CI=true`), where the request fails the test instead.
//! - With `CI=true` a missing GPU adapter fails; elsewhere the tests skip loudly.

use crate::common::gpu_or_skip;
use std::path::{Path, PathBuf};

use glam::DVec3;
use image::{Rgba, RgbaImage};
use ssm::math::{Aabb, Light, Method, MethodSettings, build_plan};
use ssm::platform::headless::{Target, render_frame};
use ssm::platform::label;
use ssm::render::{GpuScene, RenderSettings, Renderer, ViewMode};
use ssm::scene::{CameraPath, CameraPose, Object, Scene, SceneKind, Vertex};
use ssm::ui::AppSettings;

const WIDTH: u32 = 320;
const HEIGHT: u32 = 240;
/// A pixel fails when a channel differs by more than this.
const PIXEL_THRESHOLD: u8 = 24;
/// At most this fraction of pixels may fail.
const FAILING_BUDGET: f64 = 0.003;

fn snapshot_dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("tests")
        .join("snapshots")
}

/// Whether [`compare`] blesses instead of comparing, from the values of `UPDATE_SNAPSHOTS` and
/// `CI`: blessing is asked for with `UPDATE_SNAPSHOTS=1`, and refused under CI (`CI=true`),
/// where it would re-bless every reference and pass whatever the renderer drew.
pub fn blessing(update_snapshots: Option<&str>, ci: Option<&str>) -> Result<bool, String> {
    let asked = update_snapshots == Some("1");
    if asked && ci == Some("true") {
        return Err(
            "UPDATE_SNAPSHOTS=1 is refused under CI (CI=true): references are blessed on purpose, \
             on a developer's machine, never by the gate"
                .into(),
        );
    }
    Ok(asked)
}

#[test]
fn blessing_is_refused_under_ci() {
    assert_eq!(blessing(None, None), Ok(false));
    assert_eq!(blessing(Some("0"), Some("true")), Ok(false));
    assert_eq!(blessing(Some("1"), None), Ok(true));
    assert_eq!(blessing(Some("1"), Some("false")), Ok(true));
    let refused = blessing(Some("1"), Some("true"));
    assert!(
        refused.as_ref().is_err_and(|e| e.contains("CI=true")),
        "UPDATE_SNAPSHOTS=1 under CI=true must be refused, got {refused:?}"
    );
}

/// Compares with the reference; returns a description of the failure.
pub fn compare(name: &str, image: &RgbaImage) -> Result<(), String> {
    let dir = snapshot_dir();
    let reference = dir.join(format!("{name}.png"));
    let new = dir.join(format!("{name}.new.png"));
    let _ = std::fs::create_dir_all(&dir);
    let diff_path = dir.join(format!("{name}.diff.png"));
    if blessing(
        std::env::var("UPDATE_SNAPSHOTS").ok().as_deref(),
        std::env::var("CI").ok().as_deref(),
    )? {
        std::fs::create_dir_all(&dir).map_err(|e| e.to_string())?;
        image.save(&reference).map_err(|e| e.to_string())?;
        let _ = std::fs::remove_file(&new);
        let _ = std::fs::remove_file(&diff_path);
        eprintln!("blessed {}", reference.display());
        return Ok(());
    }
    let Ok(old) = image::open(&reference).map(|i| i.to_rgba8()) else {
        let _ = image.save(&new);
        return Err(format!(
            "{name}: missing reference {} (new image at {}); bless it with: UPDATE_SNAPSHOTS=1 cargo test --test all screenshots::",
            reference.display(),
            new.display()
        ));
    };
    if old.dimensions() != image.dimensions() {
        let _ = image.save(&new);
        return Err(format!(
            "{name}: size {:?} differs from the reference's {:?}; new image at {}",
            image.dimensions(),
            old.dimensions(),
            new.display()
        ));
    }
    let mut diff = RgbaImage::new(image.width(), image.height());
    let mut failing = 0usize;
    for (x, y, p) in image.enumerate_pixels() {
        let q = old.get_pixel(x, y);
        let worst = (0..3).map(|c| p[c].abs_diff(q[c])).max().unwrap_or(0);
        if worst > PIXEL_THRESHOLD {
            failing += 1;
            diff.put_pixel(x, y, Rgba([255, 0, 0, 255]));
        } else {
            let g = (u16::from(q[0]) + u16::from(q[1]) + u16::from(q[2])) / 9;
            diff.put_pixel(x, y, Rgba([g as u8, g as u8, g as u8, 255]));
        }
    }
    let total = (image.width() * image.height()) as usize;
    if failing as f64 > FAILING_BUDGET * total as f64 {
        let _ = image.save(&new);
        let _ = diff.save(&diff_path);
        return Err(format!(
            "{name}: {failing} of {total} pixels differ by more than {PIXEL_THRESHOLD}; see {} and {}",
            new.display(),
            diff_path.display()
        ));
    }
    let _ = std::fs::remove_file(&new);
    let _ = std::fs::remove_file(&diff_path);
    Ok(())
}

struct Case {
    name: String,
    kind: SceneKind,
    method: Method,
    view: ViewMode,
    angle: Option<f64>,
}

fn cases() -> Vec<Case> {
    let mut v = Vec::new();
    for kind in SceneKind::ALL {
        for method in [Method::Uniform, Method::Lispsm, Method::Ssm] {
            v.push(Case {
                name: format!("{}_{}_final", kind.name(), method.name()),
                kind,
                method,
                view: ViewMode::Final,
                angle: None,
            });
        }
    }
    for angle in [5.0, 45.0, 90.0] {
        for view in [ViewMode::Atlas, ViewMode::Subdivisions] {
            v.push(Case {
                name: format!("boxes_ssm_{}_{angle}", view.name()),
                kind: SceneKind::Boxes,
                method: Method::Ssm,
                view,
                angle: Some(angle),
            });
        }
    }
    for method in [Method::Cascades, Method::Tsm] {
        v.push(Case {
            name: format!("boxes_{}_final", method.name()),
            kind: SceneKind::Boxes,
            method,
            view: ViewMode::Final,
            angle: None,
        });
    }
    v
}

/// The demo's settings of a case, as `ssm render` builds them: the scene's camera and light
/// (the case's angle where it has one), near and far fitted to the bounds.
fn case_settings(case: &Case, scene: &Scene) -> AppSettings {
    AppSettings {
        scene: case.kind,
        method: MethodSettings {
            method: case.method,
            k: if case.method == Method::Cascades {
                3
            } else {
                2
            },
            atlas_size: 1024,
            // The atlas and subdivision views show the subdivisions asked for; the final
            // pictures are what a user gets by default.
            adaptive: case.view == ViewMode::Final,
            ..Default::default()
        },
        render: RenderSettings {
            view: case.view,
            ..Default::default()
        },
        light_view_angle_deg: case.angle.unwrap_or(scene.light_view_angle_deg),
        light_azimuth_deg: scene.light_azimuth_deg,
        ..AppSettings::default()
    }
}

#[test]
fn screenshots_match_references() {
    let Some(gpu) = gpu_or_skip("screenshots_match_references") else {
        return;
    };
    let target = Target::new(&gpu.device, WIDTH, HEIGHT);
    let mut failures = Vec::new();
    // One app for every case, as the panel changes settings.
    let mut app = crate::common::app(&gpu, AppSettings::default());
    for case in cases() {
        app.settings.scene = case.kind;
        app.sync_scene(&gpu.device, false);
        app.settings = case_settings(&case, &app.scene);
        app.reset_camera();
        let plan = app
            .frame(&gpu.device, &gpu.queue, target.view(), (WIDTH, HEIGHT))
            .unwrap_or_else(|| panic!("{}: {:?}", case.name, app.frame_messages));
        let mut image = target.read(&gpu).expect("read back");
        if case.view == ViewMode::Atlas {
            label::label_atlas(&mut image, &plan);
        }
        // Not blank and not one colour, whatever the reference says.
        let first = *image.get_pixel(0, 0);
        let distinct = image.pixels().filter(|p| **p != first).count();
        if distinct < (WIDTH * HEIGHT / 20) as usize {
            failures.push(format!("{}: the image is (nearly) one colour", case.name));
        }
        if let Err(e) = compare(&case.name, &image) {
            failures.push(e);
        }
    }
    assert!(
        failures.is_empty(),
        "{} screenshot failures:\n{}",
        failures.len(),
        failures.join("\n")
    );
}

/// A box on a plane, built here so the geometry is known exactly.
fn box_on_plane() -> (Scene, Aabb) {
    let mut vertices = Vec::new();
    let mut indices = Vec::new();
    let mut objects = Vec::new();
    let quad = |vertices: &mut Vec<Vertex>,
                indices: &mut Vec<u32>,
                c: [DVec3; 4],
                n: DVec3,
                color: [f32; 3]| {
        let base = vertices.len() as u32;
        for p in c {
            vertices.push(Vertex {
                position: p.as_vec3().to_array(),
                normal: n.as_vec3().to_array(),
                color,
            });
        }
        indices.extend([base, base + 1, base + 2, base, base + 2, base + 3]);
    };
    let ground = 20.0;
    quad(
        &mut vertices,
        &mut indices,
        [
            DVec3::new(-ground, 0.0, ground),
            DVec3::new(ground, 0.0, ground),
            DVec3::new(ground, 0.0, -ground),
            DVec3::new(-ground, 0.0, -ground),
        ],
        DVec3::Y,
        [0.9, 0.9, 0.9],
    );
    objects.push(Object {
        first_index: 0,
        index_count: 6,
        bounds: Aabb::new(
            DVec3::new(-ground, 0.0, -ground),
            DVec3::new(ground, 0.0, ground),
        ),
        masked: false,
    });
    let b = Aabb::new(DVec3::new(-1.0, 0.0, -1.0), DVec3::new(1.0, 4.0, 1.0));
    let (lo, hi) = (b.min, b.max);
    let start = indices.len() as u32;
    for axis in 0..3 {
        for side in [-1.0, 1.0] {
            let mut n = DVec3::ZERO;
            n[axis] = side;
            let (u, v) = ((axis + 1) % 3, (axis + 2) % 3);
            let corner = |a: f64, c: f64| {
                let mut p = DVec3::ZERO;
                p[axis] = if side > 0.0 { hi[axis] } else { lo[axis] };
                p[u] = if a > 0.0 { hi[u] } else { lo[u] };
                p[v] = if c > 0.0 { hi[v] } else { lo[v] };
                p
            };
            quad(
                &mut vertices,
                &mut indices,
                [
                    corner(-1.0, -1.0),
                    corner(1.0, -1.0),
                    corner(1.0, 1.0),
                    corner(-1.0, 1.0),
                ],
                n,
                [0.8, 0.4, 0.3],
            );
        }
    }
    objects.push(Object {
        first_index: start,
        index_count: indices.len() as u32 - start,
        bounds: b,
        masked: false,
    });
    let pose = CameraPose {
        position: DVec3::new(0.0, 9.0, 14.0),
        target: DVec3::new(0.0, 0.0, -2.0),
        fov_y_deg: 50.0,
        near: 0.1,
        far: 80.0,
    };
    let scene = Scene {
        kind: SceneKind::Boxes,
        vertices,
        indices,
        objects,
        bounds: Aabb::new(
            DVec3::new(-ground, 0.0, -ground),
            DVec3::new(ground, 3.0, ground),
        ),
        camera: pose,
        path: CameraPath { keys: vec![pose] },
        light_view_angle_deg: 45.0,
        light_azimuth_deg: 0.0,
        surfaces: Vec::new(),
        materials: None,
        notes: Vec::new(),
    };
    (scene, b)
}

/// Whether the ray from `p` toward the light (against `d`) hits the box.
fn in_shadow(p: DVec3, d: DVec3, b: &Aabb) -> bool {
    let dir = -d;
    let (mut t0, mut t1) = (1e-6, f64::INFINITY);
    for a in 0..3 {
        if dir[a].abs() < 1e-12 {
            if p[a] < b.min[a] || p[a] > b.max[a] {
                return false;
            }
            continue;
        }
        let (mut ta, mut tb) = ((b.min[a] - p[a]) / dir[a], (b.max[a] - p[a]) / dir[a]);
        if ta > tb {
            std::mem::swap(&mut ta, &mut tb);
        }
        t0 = f64::max(t0, ta);
        t1 = f64::min(t1, tb);
    }
    t0 <= t1
}

#[test]
fn shadow_of_a_box_lies_where_geometry_says() {
    let Some(gpu) = gpu_or_skip("shadow_of_a_box_lies_where_geometry_says") else {
        return;
    };
    let (scene, b) = box_on_plane();
    let mut renderer = Renderer::new(
        &gpu.device,
        &gpu.queue,
        ssm::platform::headless::COLOR_FORMAT,
    );
    let target = Target::new(&gpu.device, WIDTH, HEIGHT);
    let gpu_scene = GpuScene::new(&gpu.device, &gpu.queue, &scene).expect("scene fits");
    let camera = scene
        .camera
        .camera(f64::from(WIDTH) / f64::from(HEIGHT), f64::from(HEIGHT));
    let light = Light {
        direction: DVec3::new(1.0, -0.7, -0.4).normalize(),
    };
    for method in [
        Method::Uniform,
        Method::Lispsm,
        Method::Tsm,
        Method::Cascades,
        Method::Ssm,
    ] {
        let settings = MethodSettings {
            method,
            k: 2,
            atlas_size: 2048,
            ..Default::default()
        };
        let plan = build_plan(&camera, &light, Some(&scene.bounds), &settings).expect("plan");
        let rs = RenderSettings {
            ambient: 0.2,
            ..Default::default()
        };
        let frame = render_frame(
            &gpu,
            &mut renderer,
            &target,
            &gpu_scene,
            &plan,
            &camera,
            &rs,
        )
        .expect("frame");
        // Lit ground: 0.9 * (0.2 + 0.8 cos); shadowed: 0.9 * 0.2 (in linear; compare in sRGB).
        let cos = (-light.direction).dot(DVec3::Y);
        let lit = 0.9 * (0.2 + 0.8 * cos);
        let dark = 0.9 * 0.2;
        let to_srgb = |l: f64| if l <= 0.0031308 { 12.92 * l } else { 1.055 * l.powf(1.0 / 2.4) - 0.055 } * 255.0;
        let threshold = 0.5 * (to_srgb(lit) + to_srgb(dark));
        let (mut agree, mut total, mut shadowed) = (0usize, 0usize, 0usize);
        let ray = |px: f64, py: f64| {
            let x = 2.0 * px / f64::from(WIDTH) - 1.0;
            let y = 1.0 - 2.0 * py / f64::from(HEIGHT);
            (camera.point_at(x, y, 1.0) - camera.position).normalize()
        };
        let ground_hit = |px: f64, py: f64| -> Option<DVec3> {
            let dir = ray(px, py);
            if dir.y >= -1e-9 {
                return None;
            }
            let t = -camera.position.y / dir.y;
            let p = camera.position + dir * t;
            // Hidden by the box? (The box stands on the ground, so any hit is in front.)
            if in_shadow(camera.position, -dir, &b) {
                return None;
            }
            (p.x.abs() < 19.0 && p.z.abs() < 19.0).then_some(p)
        };
        for py in 0..HEIGHT {
            for px in 0..WIDTH {
                let c = (f64::from(px) + 0.5, f64::from(py) + 0.5);
                let Some(p) = ground_hit(c.0, c.1) else {
                    continue;
                };
                let expected = in_shadow(p, light.direction, &b);
                // Skip pixels within 2 pixels of the shadow boundary.
                let near_edge = [(-2.0, 0.0), (2.0, 0.0), (0.0, -2.0), (0.0, 2.0)]
                    .iter()
                    .any(|(dx, dy)| {
                        ground_hit(c.0 + dx, c.1 + dy)
                            .is_none_or(|q| in_shadow(q, light.direction, &b) != expected)
                    });
                if near_edge {
                    continue;
                }
                let v = f64::from(frame.image.get_pixel(px, py)[0]);
                let rendered_shadow = v < threshold;
                total += 1;
                shadowed += usize::from(expected);
                agree += usize::from(rendered_shadow == expected);
            }
        }
        let rate = agree as f64 / total.max(1) as f64;
        if let Ok(dir) = std::env::var("SSM_TEST_OUT") {
            let _ = frame
                .image
                .save(Path::new(&dir).join(format!("box_{}.png", method.name())));
        }
        assert!(
            total > 10_000,
            "{method:?}: only {total} ground pixels checked"
        );
        assert!(
            shadowed > 500,
            "{method:?}: the box should cast a visible shadow ({shadowed} pixels)"
        );
        assert!(
            rate >= 0.995,
            "{method:?}: {agree} of {total} ground pixels agree with the geometric shadow ({:.2}%)",
            100.0 * rate
        );
    }
}

#[test]
fn an_atlas_larger_than_the_device_allows_is_clamped_with_a_warning() {
    let Some(gpu) = gpu_or_skip("an_atlas_larger_than_the_device_allows_is_clamped") else {
        return;
    };
    let target = Target::new(&gpu.device, WIDTH, HEIGHT);
    let mut app = crate::common::app(&gpu, AppSettings::default());
    app.renderer.limit_atlas(4096);
    app.settings.method.atlas_size = 16384;
    let plan = app
        .frame(&gpu.device, &gpu.queue, target.view(), (WIDTH, HEIGHT))
        .expect("a frame at the device's largest atlas");
    assert_eq!(plan.atlas_size, 4096);
    assert_eq!(app.frame_messages.len(), 1, "{:?}", app.frame_messages);
    assert!(
        app.frame_messages[0].contains("using 4096"),
        "{:?}",
        app.frame_messages
    );
    // The setting is kept: the panel still shows what was asked for.
    assert_eq!(app.settings.method.atlas_size, 16384);
    // Bad input is an error, not a panic, and the app renders again once it is fixed.
    app.settings.light_view_angle_deg = f64::NAN;
    assert!(
        app.frame(&gpu.device, &gpu.queue, target.view(), (WIDTH, HEIGHT))
            .is_none()
    );
    assert_eq!(app.frame_messages.len(), 2, "{:?}", app.frame_messages);
    app.settings.light_view_angle_deg = 30.0;
    assert!(
        app.frame(&gpu.device, &gpu.queue, target.view(), (WIDTH, HEIGHT))
            .is_some()
    );
}

#[test]
fn render_command_writes_a_png_and_reports_the_frame() {
    if gpu_or_skip("render_command_writes_a_png_and_reports_the_frame").is_none() {
        return;
    }
    let dir = std::env::temp_dir().join(format!("ssm-render-test-{}", std::process::id()));
    let _ = std::fs::create_dir_all(&dir);
    let out = dir.join("frame.png");
    let run = std::process::Command::new(env!("CARGO_BIN_EXE_ssm"))
        .args([
            "render", "--scene", "boxes", "--method", "ssm", "--k", "2", "--view", "final",
        ])
        .args(["--width", "160", "--height", "120", "--json", "--out"])
        .arg(&out)
        .output()
        .expect("run ssm render");
    assert!(
        run.status.success(),
        "{}",
        String::from_utf8_lossy(&run.stderr)
    );
    let v: serde_json::Value = serde_json::from_slice(&run.stdout).expect("JSON report");
    for f in [
        "adapter",
        "subdivisions_drawn",
        "rects",
        "objects_per_subdivision",
        "overdraw",
        "shadow_ms",
        "main_ms",
        "frame_ms",
    ] {
        assert!(v.get(f).is_some(), "missing {f}");
    }
    let subs = v["subdivisions"].as_u64().expect("count");
    assert!(subs >= 1 && v["rects"].as_array().map(Vec::len) == Some(subs as usize));
    assert!(v["overdraw"].as_f64().expect("overdraw") >= 1.0);
    let img = image::open(&out).expect("png written").to_rgba8();
    assert_eq!(img.dimensions(), (160, 120));
    assert_drawn(&img, "the frame", 20);
    // Bad input: a clear one-line error, no panic.
    // A teaching page, headless: a PNG, and the report names the page.
    let run = std::process::Command::new(env!("CARGO_BIN_EXE_ssm"))
        .args([
            "render", "--view", "curves", "--width", "200", "--height", "150", "--json",
        ])
        .arg("--out")
        .arg(&out)
        .output()
        .expect("run ssm render --view curves");
    assert!(
        run.status.success(),
        "{}",
        String::from_utf8_lossy(&run.stderr)
    );
    let v: serde_json::Value = serde_json::from_slice(&run.stdout).expect("JSON report");
    assert_eq!(v["view"], "curves");
    let img = image::open(&out).expect("png written").to_rgba8();
    assert_eq!(img.dimensions(), (200, 150));
    assert_drawn(&img, "the curves page", 4);
    // The observer view too.
    let run = std::process::Command::new(env!("CARGO_BIN_EXE_ssm"))
        .args([
            "render", "--view", "observer", "--width", "200", "--height", "150", "--json",
        ])
        .arg("--out")
        .arg(&out)
        .output()
        .expect("run ssm render --view observer");
    assert!(
        run.status.success(),
        "{}",
        String::from_utf8_lossy(&run.stderr)
    );
    let v: serde_json::Value = serde_json::from_slice(&run.stdout).expect("JSON report");
    assert_eq!(v["view"], "observer");
    let img = image::open(&out).expect("png written").to_rgba8();
    assert_drawn(&img, "the observer view", 20);
    for bad in [
        &["--scene", "nope"][..],
        &["--view", "x"],
        &["--view", "canonical", "--subdivision", "99"],
        &["--view", "observer", "--subdivision", "99"],
        &["--pcf", "9x9"],
        &["--width", "0"],
    ] {
        let run = std::process::Command::new(env!("CARGO_BIN_EXE_ssm"))
            .arg("render")
            .args(bad)
            .arg("--out")
            .arg(&out)
            .output()
            .expect("run");
        assert!(!run.status.success(), "{bad:?} should fail");
        let err = String::from_utf8_lossy(&run.stderr);
        assert_eq!(err.trim().lines().count(), 1, "{bad:?}: {err}");
    }
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn teaching_views_match_references() {
    let Some(gpu) = gpu_or_skip("teaching_views_match_references") else {
        return;
    };
    // Larger than the scene cases: the pages carry text and plots.
    let (w, h) = (480, 360);
    let target = Target::new(&gpu.device, w, h);
    let settings = AppSettings {
        method: MethodSettings {
            method: Method::Ssm,
            k: 2,
            atlas_size: 1024,
            adaptive: false,
            ..Default::default()
        },
        teach_window: true,
        ..AppSettings::default()
    };
    let mut app = crate::common::app(&gpu, settings);
    app.frame(&gpu.device, &gpu.queue, target.view(), (w, h))
        .expect("a frame");
    let data = app.figures.teach.clone().expect("teaching data");
    let mut failures = Vec::new();
    for page in ssm::ui::teach::Page::ALL {
        let image = ssm::platform::teach_view::render_page(&gpu, &target, page, 0, &data)
            .expect("the page");
        // Drawn: not one colour.
        let first = *image.get_pixel(0, 0);
        let distinct = image.pixels().filter(|p| **p != first).count();
        if distinct < (w * h / 100) as usize {
            failures.push(format!("teach_{}: (nearly) one colour", page.name()));
        }
        if let Err(e) = compare(&format!("teach_{}", page.name()), &image) {
            failures.push(e);
        }
    }
    // The observer view of the same camera, and of its subdivision 1 alone.
    for (name, only) in [("teach_observer", None), ("teach_observer_1", Some(1))] {
        app.settings.observer = true;
        app.observer_only = only;
        app.frame(&gpu.device, &gpu.queue, target.view(), (w, h))
            .expect("a frame");
        let image = target.read(&gpu).expect("read back");
        if let Err(e) = compare(name, &image) {
            failures.push(e);
        }
    }
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}

/// Pixels of `a` whose colour differs from `b`'s by more than [`PIXEL_THRESHOLD`] in a channel.
pub fn failing_pixels(a: &RgbaImage, b: &RgbaImage) -> usize {
    a.pixels()
        .zip(b.pixels())
        .filter(|(p, q)| (0..3).any(|c| p[c].abs_diff(q[c]) > PIXEL_THRESHOLD))
        .count()
}

/// `ssm render` of the boxes with SSM into `out`, with `env` set; its exit status and stderr.
fn render_boxes(out: &Path, extra: &[&str], env: &[(&str, &str)]) -> (bool, String, String) {
    let mut cmd = std::process::Command::new(env!("CARGO_BIN_EXE_ssm"));
    cmd.args(["render", "--scene", "boxes", "--method", "ssm", "--k", "2"])
        .args(["--width", "320", "--height", "240", "--json", "--out"])
        .arg(out)
        .args(extra)
        .env_remove("WGPU_BACKEND");
    for (k, v) in env {
        cmd.env(k, v);
    }
    let run = cmd.output().expect("run ssm render");
    (
        run.status.success(),
        String::from_utf8_lossy(&run.stdout).into_owned(),
        String::from_utf8_lossy(&run.stderr).into_owned(),
    )
}

/// A machine without Mesa's Vulkan driver (hidden here: `VK_ICD_FILENAMES=/nonexistent.json`)
/// renders on llvmpipe through GL. There the visible depth range's compute shader is refused
/// (naga's GLSL has no depth `textureLoad`): the command runs with it off, says so in one
/// line, never panics, and draws what Vulkan draws with near/far fitted to the bounds (what
/// GL falls back to) within the screenshot tolerance: at most 0.3% of the pixels off by more
/// than 24/255.
#[test]
fn gl_without_a_vulkan_driver_draws_what_vulkan_draws() {
    if gpu_or_skip("gl_without_a_vulkan_driver_draws_what_vulkan_draws").is_none() {
        return;
    }
    let dir = std::env::temp_dir().join(format!("ssm-gl-test-{}", std::process::id()));
    let _ = std::fs::create_dir_all(&dir);
    let (vk_png, gl_png) = (dir.join("vulkan.png"), dir.join("gl.png"));
    let (ok, out, err) = render_boxes(&vk_png, &["--fit", "bounds"], &[]);
    assert!(ok, "Vulkan: {err}");
    let vk: serde_json::Value = serde_json::from_str(&out).expect("JSON");
    assert_eq!(vk["backend"], "Vulkan", "{out}");
    let hidden = [("VK_ICD_FILENAMES", "/nonexistent.json")];
    let (ok, out, err) = render_boxes(&gl_png, &[], &hidden);
    assert!(!err.contains("panicked"), "stderr: {err}");
    if !ok && err.contains("no GPU adapter") {
        crate::common::skip("gl_without_a_vulkan_driver", "no GL adapter (libegl-mesa0)");
        return;
    }
    assert!(ok, "GL: {err}");
    let gl: serde_json::Value = serde_json::from_str(&out).expect("JSON");
    assert_eq!(gl["backend"], "Gl", "{out}");
    let notes: Vec<&str> = err.lines().filter(|l| l.starts_with("note:")).collect();
    assert_eq!(notes.len(), 1, "one line of what is off: {err}");
    assert!(notes[0].contains("visible depth range"), "{}", notes[0]);
    assert_eq!(
        err.trim().lines().count(),
        1,
        "nothing else on stderr: {err}"
    );
    let a = image::open(&vk_png).expect("vulkan png").to_rgba8();
    let b = image::open(&gl_png).expect("gl png").to_rgba8();
    assert_eq!(a.dimensions(), b.dimensions());
    let failing = failing_pixels(&a, &b);
    let total = (a.width() * a.height()) as usize;
    eprintln!(
        "GL against Vulkan: {failing} of {total} pixels differ by more than {PIXEL_THRESHOLD}"
    );
    assert!(
        failing as f64 <= FAILING_BUDGET * total as f64,
        "GL differs from Vulkan on {failing} of {total} pixels"
    );
    // The bench measures m on the GPU, which GL cannot (it refuses the float target): one
    // line saying so and exit code 1, no panic.
    let run = std::process::Command::new(env!("CARGO_BIN_EXE_ssm"))
        .args(["bench", "--quick", "--out"])
        .arg(dir.join("bench"))
        .env("VK_ICD_FILENAMES", "/nonexistent.json")
        .env_remove("WGPU_BACKEND")
        .output()
        .expect("run ssm bench");
    let err = String::from_utf8_lossy(&run.stderr);
    assert_eq!(run.status.code(), Some(1), "{err}");
    assert!(!err.contains("panicked"), "{err}");
    let last = err.trim().lines().last().unwrap_or("");
    assert!(last.contains("measures m on the GPU"), "{err}");
    // Not two blank frames alike: the picture has the scene's colours and shades.
    let mut colours: Vec<[u8; 3]> = b
        .pixels()
        .map(|p| [p[0] >> 4, p[1] >> 4, p[2] >> 4])
        .collect();
    colours.sort_unstable();
    colours.dedup();
    assert!(colours.len() > 40, "{} colours", colours.len());
    let _ = std::fs::remove_dir_all(&dir);
}

/// No adapter at all (no backend wgpu can open): one line naming the package to install,
/// exit code 1, no panic.
#[test]
fn no_adapter_is_one_line_naming_the_driver_package() {
    // Metal does not exist on Linux: wgpu finds no adapter, as on a machine without Mesa.
    let out = std::env::temp_dir().join(format!("ssm-noadapter-{}.png", std::process::id()));
    let run = std::process::Command::new(env!("CARGO_BIN_EXE_ssm"))
        .args(["render", "--scene", "boxes", "--out"])
        .arg(&out)
        .env("WGPU_BACKEND", "metal")
        .output()
        .expect("run ssm render");
    let err = String::from_utf8_lossy(&run.stderr);
    assert_eq!(run.status.code(), Some(1), "stderr: {err}");
    assert_eq!(err.trim().lines().count(), 1, "one line: {err}");
    assert!(
        err.contains("mesa-vulkan-drivers"),
        "names the package: {err}"
    );
    assert!(!err.contains("panicked"), "{err}");
    assert!(!out.exists());
}

/// `img` is a picture, not a blank: over 5% of its pixels differ from the first, in more than
/// `colours` colours (to 4 bits a channel).
fn assert_drawn(img: &RgbaImage, what: &str, colours: usize) {
    let first = *img.get_pixel(0, 0);
    let other = img.pixels().filter(|p| **p != first).count();
    assert!(
        other * 20 > (img.width() * img.height()) as usize,
        "{what} is (nearly) one colour"
    );
    let mut v: Vec<[u8; 3]> = img
        .pixels()
        .map(|p| [p[0] >> 4, p[1] >> 4, p[2] >> 4])
        .collect();
    v.sort_unstable();
    v.dedup();
    assert!(v.len() > colours, "{what} has {} colours", v.len());
}

/// The CPU's subdivision of each pixel of the app's last frame (row by row; `None` where
/// nothing was drawn): [`ssm::math::ShadowPlan::select`] of the pixel's surface point, rebuilt
/// from the depth buffer with the frame's camera, with the point and the other subdivisions it
/// selects within a rounding error of it (a step of 2e-4 of its distance from the eye along
/// each axis, far below a pixel's footprint of 5e-3 of it, far above the error of the depth
/// and the GPU's f32).
#[allow(clippy::type_complexity)]
fn cpu_selection(
    gpu: &ssm::platform::headless::Gpu,
    app: &ssm::app::App,
    plan: &ssm::math::ShadowPlan,
) -> Vec<Option<(usize, DVec3, Vec<usize>)>> {
    use ssm::platform::headless::{depth_points, read_depth_image};
    let (w, h, depth) = read_depth_image(gpu, &app.renderer).expect("the depth buffer");
    assert_eq!((w, h), (WIDTH, HEIGHT));
    let cam = app.camera((w, h));
    // depth_points rebuilds the drawn pixels' points in row order.
    let mut points = depth_points(&cam, (w, h), &depth).into_iter();
    depth
        .iter()
        .map(|&d| {
            if d >= 1.0 {
                return None;
            }
            let p = points.next().expect("a point per drawn pixel");
            let i = plan.select(p).expect("a subdivision");
            let r = 2e-4 * (p - cam.position).length();
            let mut near: Vec<usize> = [DVec3::X, DVec3::Y, DVec3::Z]
                .into_iter()
                .flat_map(|e| [p + r * e, p - r * e])
                .filter_map(|q| plan.select(q))
                .filter(|&j| j != i)
                .collect();
            near.sort_unstable();
            near.dedup();
            Some((i, p, near))
        })
        .collect()
}

/// sRGB byte to linear.
fn linear(c: u8) -> f64 {
    let c = f64::from(c) / 255.0;
    if c <= 0.04045 {
        c / 12.92
    } else {
        ((c + 0.055) / 1.055).powf(2.4)
    }
}

/// The directions of the palette's first 8 tints in linear colour (the palette repeats darker
/// after 8).
fn palette_hues() -> Vec<DVec3> {
    (0..8)
        .map(|i| {
            let c = ssm::render::gpu::palette(i);
            DVec3::new(c[0].into(), c[1].into(), c[2].into()).normalize()
        })
        .collect()
}

/// One frame of `app` in `view` into `target`: its plan and picture.
fn frame_in(
    gpu: &ssm::platform::headless::Gpu,
    target: &Target,
    app: &mut ssm::app::App,
    view: ViewMode,
) -> (ssm::math::ShadowPlan, RgbaImage) {
    app.settings.render.view = view;
    let plan = app
        .frame(&gpu.device, &gpu.queue, target.view(), (WIDTH, HEIGHT))
        .expect("a frame");
    (plan, target.read(gpu).expect("read back"))
}

/// Sets `app` to the boxes' SSM subdivisions view at the light's `angle`, measuring.
fn set_subdivisions_case(gpu: &ssm::platform::headless::Gpu, app: &mut ssm::app::App, angle: f64) {
    let case = Case {
        name: format!("boxes_ssm_subdivisions_{angle}"),
        kind: SceneKind::Boxes,
        method: Method::Ssm,
        view: ViewMode::Subdivisions,
        angle: Some(angle),
    };
    app.settings.scene = case.kind;
    app.sync_scene(&gpu.device, false);
    app.settings = case_settings(&case, &app.scene);
    // Near and far fitted to the visible depth (which keeps the depth buffer for the CPU's
    // selection): two frames settle the range, after which the frames of this still
    // camera are planned alike (the final view's plan is checked to be the same below).
    app.settings.render.depth_range = true;
    app.settings.render.measure = true;
    app.reset_camera();
}

/// Every pixel the CPU gives a subdivision (`expected`) is shaded with it in the measurement
/// `px`, but for points within a rounding error of another region.
#[allow(clippy::type_complexity)]
fn check_selection(
    angle: f64,
    px: &[ssm::platform::headless::MeasuredPixel],
    expected: &[Option<(usize, DVec3, Vec<usize>)>],
) {
    let drawn = px.iter().filter(|p| p.drawn).count();
    let points = expected.iter().flatten().count();
    assert_eq!(
        points, drawn,
        "{angle}: pixels in the depth buffer and the measurement"
    );
    assert!(drawn * 2 > px.len(), "{angle}: {drawn} pixels drawn");
    let mut wrong = Vec::new();
    for (k, (p, e)) in px.iter().zip(expected).enumerate() {
        let Some((i, point, ambiguous)) = e else {
            continue;
        };
        let gpu_i = p.subdivision as usize;
        if gpu_i != *i && !ambiguous.contains(&gpu_i) {
            wrong.push((k as u32 % WIDTH, k as u32 / WIDTH, *i, gpu_i, *point));
        }
    }
    assert!(
        wrong.is_empty(),
        "{angle}: {} pixels shaded with another subdivision than the CPU selects for their \
         surface point (x, y, CPU's, GPU's, point), the first: {:?}",
        wrong.len(),
        &wrong[..wrong.len().min(4)]
    );
}

/// Every subdivision of `n` the CPU gives (`expected`) at least 30 pixels shows there in its
/// own tint in the subdivisions view (`tinted`, against the final picture `plain`), and at
/// least two do.
#[allow(clippy::type_complexity)]
fn check_tints(
    angle: f64,
    n: usize,
    expected: &[Option<(usize, DVec3, Vec<usize>)>],
    (tinted, plain): (&RgbaImage, &RgbaImage),
    hues: &[DVec3],
) {
    let (mut pixels, mut matched) = (vec![0usize; n], vec![0usize; n]);
    for (k, e) in expected.iter().enumerate() {
        let Some(&(i, _, _)) = e.as_ref() else {
            continue;
        };
        let (x, y) = (k as u32 % WIDTH, k as u32 / WIDTH);
        let (s, f) = (tinted.get_pixel(x, y), plain.get_pixel(x, y));
        let v = DVec3::new(
            linear(s[0]) - 0.4 * linear(f[0]),
            linear(s[1]) - 0.4 * linear(f[1]),
            linear(s[2]) - 0.4 * linear(f[2]),
        );
        pixels[i] += 1;
        let Some(v) = v.try_normalize() else {
            continue;
        };
        let nearest = (0..8)
            .max_by(|&a, &b| v.dot(hues[a]).total_cmp(&v.dot(hues[b])))
            .unwrap_or(0);
        matched[i] += usize::from(nearest == i % 8);
    }
    for i in 0..n {
        if pixels[i] < 30 {
            continue;
        }
        let share = matched[i] as f64 / pixels[i] as f64;
        assert!(
            share > 0.6,
            "{angle}: subdivision {i} ({} pixels) shows its tint on {:.0}% of them",
            pixels[i],
            100.0 * share
        );
    }
    assert!(
        pixels.iter().filter(|&&c| c >= 30).count() >= 2,
        "{angle}: {pixels:?}"
    );
}

/// The atlas view: each rectangle of `plan`, letterboxed into the square of side min(W, H),
/// shows depth greys inside its outline.
fn check_atlas(angle: f64, plan: &ssm::math::ShadowPlan, atlas: &RgbaImage) {
    let side = f64::from(WIDTH.min(HEIGHT));
    let origin = (
        0.5 * (f64::from(WIDTH) - side),
        0.5 * (f64::from(HEIGHT) - side),
    );
    let size = f64::from(plan.atlas_size);
    for (i, s) in plan.subdivisions.iter().enumerate() {
        let r = s.rect;
        let to = |t: u32, o: f64| o + f64::from(t) / size * side;
        let (x0, x1) = (to(r.x, origin.0) + 3.0, to(r.x + r.w, origin.0) - 3.0);
        let (y0, y1) = (to(r.y, origin.1) + 3.0, to(r.y + r.h, origin.1) - 3.0);
        if x1 - x0 < 2.0 || y1 - y0 < 2.0 {
            continue; // too thin to look inside at this size
        }
        let greys = (y0.ceil() as u32..y1 as u32)
            .flat_map(|y| (x0.ceil() as u32..x1 as u32).map(move |x| (x, y)))
            .filter(|&(x, y)| {
                let p = atlas.get_pixel(x, y);
                p[0] == p[1] && p[1] == p[2]
            })
            .count();
        assert!(
            greys > 0,
            "{angle}: rectangle {i} {r:?} shows no depths in the atlas view"
        );
    }
}

/// No subdivision can vanish from the pictures, whatever the pixel budget of the references
/// lets through. Each pixel's subdivision is the CPU's ([`ssm::math::ShadowPlan::select`]) of
/// the pixel's surface point, rebuilt from the depth buffer, not the GPU's own: every pixel the
/// CPU gives a subdivision must be shaded with it (the measurement's per-pixel subdivision),
/// but for points within a rounding error of another region, which may go either way; in the
/// subdivisions view every subdivision the CPU gives at least 30 pixels shows there in its own
/// tint; and in the atlas view every rectangle shows depths.
///
/// The tint is read without the shader's formulas for the rest of the shading: the view mixes
/// the albedo with the tint (0.6) before lighting, so with the final picture `F` of the same
/// plan, `S - 0.4 F = 0.6 lit tint` in linear colour: its direction is the tint's. A pixel
/// counts for subdivision `i` where the nearest palette direction is `i`'s (or of an entry of
/// the same hue: the palette repeats darker after 8). The atlas view draws a rectangle's
/// depths in greys and texels no caster reached in blue-grey; on the boxes' ground every
/// rectangle has casters, so each must show greys.
#[test]
fn every_subdivision_shows_in_the_subdivisions_and_atlas_views() {
    let Some(gpu) = gpu_or_skip("every_subdivision_shows") else {
        return;
    };
    let target = Target::new(&gpu.device, WIDTH, HEIGHT);
    let mut app = crate::common::app(&gpu, AppSettings::default());
    let hues = palette_hues();
    for angle in [5.0, 45.0, 90.0] {
        set_subdivisions_case(&gpu, &mut app, angle);
        let frame = |app: &mut ssm::app::App, view| frame_in(&gpu, &target, app, view);
        for _ in 0..2 {
            frame(&mut app, ViewMode::Subdivisions);
        }
        let (plan, tinted) = frame(&mut app, ViewMode::Subdivisions);
        let (_, _, px) = ssm::platform::headless::read_measure_image(&gpu, &app.renderer)
            .expect("the measurement");
        let expected = cpu_selection(&gpu, &app, &plan);
        check_selection(angle, &px, &expected);
        let (plan_f, plain) = frame(&mut app, ViewMode::Final);
        let rects =
            |p: &ssm::math::ShadowPlan| p.subdivisions.iter().map(|s| s.rect).collect::<Vec<_>>();
        assert_eq!(rects(&plan), rects(&plan_f), "{angle}: the same plan");
        let n = plan.subdivisions.len();
        assert!(n >= 2, "{angle}: {n} subdivisions");
        check_tints(angle, n, &expected, (&tinted, &plain), &hues);
        let (_, atlas) = frame(&mut app, ViewMode::Atlas);
        check_atlas(angle, &plan, &atlas);
    }
}

/// Paged SSM and virtual shadow maps on the city (light 45 degrees from the view), drawn as
/// the demo draws them (each frame paged from the marks of the one before), against blessed
/// references: the shadows cross many page boundaries, so a page table that sends a tile to
/// another tile's page (or a page transform one page off) moves the shadow edges there.
#[test]
fn paged_plans_match_references_across_page_boundaries() {
    let Some(gpu) = gpu_or_skip("paged_screenshots") else {
        return;
    };
    let target = Target::new(&gpu.device, WIDTH, HEIGHT);
    let mut failures = Vec::new();
    for (name, fragment) in [
        ("city_ssm_pages_final", "method=ssm&k=3&onexi=1&pages=1"),
        ("city_vsm_final", "method=vsm"),
    ] {
        let mut settings = AppSettings::default();
        let ignored = settings.apply_fragment(&format!(
            "scene=city&{fragment}&view=final&angle=45&atlas=1024&atlaswin=0&camera=orbit"
        ));
        assert!(ignored.is_empty(), "{ignored:?}");
        let mut app = crate::common::app(&gpu, settings);
        app.reset_camera();
        let mut last = None;
        for _ in 0..8 {
            last = app.frame(&gpu.device, &gpu.queue, target.view(), (WIDTH, HEIGHT));
        }
        let plan = last.unwrap_or_else(|| panic!("{name}: {:?}", app.frame_messages));
        let pages = plan.pages.as_ref().expect("a paged plan");
        assert!(
            pages.pages.len() > 50,
            "{name}: {} pages",
            pages.pages.len()
        );
        let image = target.read(&gpu).expect("read back");
        if let Err(e) = compare(name, &image) {
            failures.push(e);
        }
    }
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}
