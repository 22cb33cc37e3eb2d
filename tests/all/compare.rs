//! The compare view (`compare=`, `ssm render --compare`): two methods side by side on one
//! frame's camera and light. Its half is checked against the compared method drawn alone (the
//! same frame, a separate app), its picture against a blessed reference, and the command line
//! against its report, each half of its picture against that half's method drawn alone by the
//! command line, and bad input.

use crate::common::gpu_or_skip;
use image::RgbaImage;
use ssm::app::App;
use ssm::math::{Method, MethodSettings};
use ssm::platform::headless::{Gpu, Target};
use ssm::platform::label;
use ssm::render::{RenderSettings, ViewMode};
use ssm::scene::SceneKind;
use ssm::ui::AppSettings;

const SIZE: (u32, u32) = (640, 240);

/// Fig. 1's setting on the city: SSM at 1K beside TSM at 4K, light 5 degrees from the view,
/// the error view, measured, fitted to the pixels.
fn fig1_settings() -> AppSettings {
    AppSettings {
        scene: SceneKind::City,
        method: MethodSettings {
            atlas_size: 1024,
            ..MethodSettings::default_for(Method::Ssm)
        },
        render: RenderSettings {
            view: ViewMode::Error,
            measure: true,
            depth_range: true,
            sample_bounds: true,
            ..Default::default()
        },
        light_view_angle_deg: 5.0,
        compare: Some(Method::Tsm),
        compare_atlas: Some(4096),
        atlas_window: false,
        ..AppSettings::default()
    }
}

/// Two frames of `app` (the first reads the pixels the second is fitted to), the compare
/// view's half into `b` where it is on; the last frame's pictures.
fn two_frames(gpu: &Gpu, app: &mut App, a: &Target, b: &Target) -> (RgbaImage, RgbaImage) {
    app.reset_camera();
    for _ in 0..2 {
        app.frame(&gpu.device, &gpu.queue, a.view(), a.size)
            .unwrap_or_else(|| panic!("{:?}", app.frame_messages));
        if app.settings.compare.is_some() {
            app.frame_compare(&gpu.device, &gpu.queue, b.view(), b.size)
                .unwrap_or_else(|| panic!("{:?}", app.frame_messages));
        }
    }
    (a.read(gpu).expect("read a"), b.read(gpu).expect("read b"))
}

#[test]
fn the_compared_half_is_that_method_drawn_alone() {
    let Some(gpu) = gpu_or_skip("the_compared_half_is_that_method_drawn_alone") else {
        return;
    };
    let (a, b) = (
        Target::new(&gpu.device, SIZE.0, SIZE.1),
        Target::new(&gpu.device, SIZE.0, SIZE.1),
    );
    let mut app = crate::common::app(&gpu, fig1_settings());
    let (img_a, img_b) = two_frames(&gpu, &mut app, &a, &b);
    let fb = app
        .figures
        .compare
        .clone()
        .expect("the compared half's figures");
    assert_eq!((fb.method, fb.atlas), ("tsm", 4096));
    let fa = app.figures.side(Method::Ssm);
    assert_eq!(fa.atlas, 1024);
    let (ma, mb) = (
        fa.measured_max_m.expect("measured"),
        fb.measured_max_m.expect("measured"),
    );
    // TSM alone, at its defaults and 4K, on a separate app: the same picture and error.
    let alone = AppSettings {
        method: MethodSettings {
            atlas_size: 4096,
            ..MethodSettings::default_for(Method::Tsm)
        },
        compare: None,
        compare_atlas: None,
        ..fig1_settings()
    };
    let mut single = crate::common::app(&gpu, alone);
    let (img_alone, _) = two_frames(&gpu, &mut single, &a, &b);
    let off = crate::screenshots::failing_pixels(&img_b, &img_alone);
    assert!(
        off <= 10,
        "{off} pixels of the compared half differ from TSM drawn alone"
    );
    let m_alone = single.figures.measured_m.expect("measured").0;
    assert!((mb - m_alone).abs() <= 1e-4 * m_alone, "{mb} vs {m_alone}");
    // And the two halves are different methods' frames: the error differs.
    assert!((ma - mb).abs() > 0.01 * mb, "{ma} vs {mb}");
    assert!(crate::screenshots::failing_pixels(&img_a, &img_b) > 1000);
    // The picture: the left half of one beside the right half of the other.
    let pic = label::compare_halves(&img_a, &img_b, (&fa, &fb), false);
    let mid = SIZE.0 / 2;
    for (x, y) in [
        (40, 200),
        (mid - 10, 120),
        (mid + 10, 120),
        (SIZE.0 - 20, 200),
    ] {
        let want = if x < mid { &img_a } else { &img_b };
        assert_eq!(pic.get_pixel(x, y), want.get_pixel(x, y), "({x}, {y})");
    }
    assert_eq!(
        pic.get_pixel(mid, 100).0,
        [255, 255, 255, 255],
        "the split line"
    );
    if let Err(e) = crate::screenshots::compare("city_compare_ssm1k_tsm4k_error", &pic) {
        panic!("{e}");
    }
}

#[test]
fn the_compare_view_turns_off_with_a_message_in_the_observer_view() {
    let Some(gpu) = gpu_or_skip("the_compare_view_turns_off_in_the_observer_view") else {
        return;
    };
    let t = Target::new(&gpu.device, 160, 120);
    let mut s = fig1_settings();
    s.render.measure = false;
    let mut app = crate::common::app(&gpu, s);
    app.frame(&gpu.device, &gpu.queue, t.view(), t.size)
        .expect("frame");
    assert!(
        app.frame_compare(&gpu.device, &gpu.queue, t.view(), t.size)
            .is_some()
    );
    app.settings.observer = true;
    app.frame(&gpu.device, &gpu.queue, t.view(), t.size)
        .expect("frame");
    assert!(
        app.frame_compare(&gpu.device, &gpu.queue, t.view(), t.size)
            .is_none()
    );
    assert!(app.figures.compare.is_none());
    let said = app.frame_messages.iter().any(|m| m.contains("observer"));
    assert!(said, "{:?}", app.frame_messages);
    // The teaching window open: the tour's last step has the other method predicted best.
    app.settings.observer = false;
    app.settings.teach_window = true;
    app.frame(&gpu.device, &gpu.queue, t.view(), t.size)
        .expect("frame");
    let best = app.figures.best_other;
    assert!(best.is_some_and(|m| m != Method::Ssm), "{best:?}");
    assert_eq!(app.figures.teach.as_ref().and_then(|t| t.best_other), best);
    app.settings.teach_window = false;
    // Off: nothing drawn, nothing said.
    app.settings.compare = None;
    app.frame(&gpu.device, &gpu.queue, t.view(), t.size)
        .expect("frame");
    assert!(
        app.frame_compare(&gpu.device, &gpu.queue, t.view(), t.size)
            .is_none()
    );
    assert!(app.frame_messages.is_empty(), "{:?}", app.frame_messages);
}

/// A region of a picture: its columns and rows.
type Region = (std::ops::Range<u32>, std::ops::Range<u32>);

/// The left and right halves of a compare picture of `size`, without the split line and the
/// labels' rows at the top (three lines of 8 pixels below 4, at the small scale of a picture
/// under 480 pixels wide: `label::compare_halves`).
fn halves((w, h): (u32, u32)) -> (Region, Region) {
    let (mid, rows) = (w / 2, 32..h);
    ((0..mid - 1, rows.clone()), (mid + 1..w, rows))
}

/// Pixels of `region` where `a` and `b` differ by more than the screenshot tests' threshold
/// in a channel.
fn differing(a: &RgbaImage, b: &RgbaImage, (xs, ys): &Region) -> usize {
    ys.clone()
        .flat_map(|y| xs.clone().map(move |x| (x, y)))
        .filter(|&(x, y)| {
            let (p, q) = (a.get_pixel(x, y), b.get_pixel(x, y));
            (0..3).any(|c| p[c].abs_diff(q[c]) > 24)
        })
        .count()
}

/// `ssm render` with `args` into a PNG; exit status, stdout and stderr.
fn render(args: &[&str], out: &std::path::Path) -> (bool, String, String) {
    let run = std::process::Command::new(env!("CARGO_BIN_EXE_ssm"))
        .arg("render")
        .args(args)
        .arg("--out")
        .arg(out)
        .output()
        .expect("run ssm render");
    (
        run.status.success(),
        String::from_utf8_lossy(&run.stdout).into_owned(),
        String::from_utf8_lossy(&run.stderr).into_owned(),
    )
}

#[test]
fn render_compare_writes_both_halves_and_refuses_bad_input() {
    if gpu_or_skip("render_compare_writes_both_halves_and_refuses_bad_input").is_none() {
        return;
    }
    let dir = std::env::temp_dir().join(format!("ssm-compare-test-{}", std::process::id()));
    let _ = std::fs::create_dir_all(&dir);
    let out = dir.join("compare.png");
    // The error view at small atlases (m from 1 to 10, where its colours change; below 1 it
    // is one green): the two methods' pictures differ in most of the ground, not only in the
    // edges of shadows.
    let base = [
        "--scene", "boxes", "--width", "320", "--height", "160", "--view", "error",
    ];
    let (ok, stdout, stderr) = render(
        &[
            &base[..],
            &[
                "--atlas",
                "128",
                "--compare",
                "tsm",
                "--atlas-b",
                "256",
                "--json",
            ],
        ]
        .concat(),
        &out,
    );
    assert!(ok, "{stderr}");
    let v: serde_json::Value = serde_json::from_str(&stdout).expect("JSON report");
    let c = &v["compare"];
    assert_eq!(c["method"], "tsm");
    assert_eq!(c["atlas"], 256);
    assert_eq!(v["atlas"], 128, "the settings' own atlas is --atlas");
    assert!(c["error"]["max_m"].as_f64().expect("measured") > 0.0, "{c}");
    // A figure of the report, not a bound: only that it is there and a number.
    assert!(c["frame_ms"].as_f64().is_some_and(f64::is_finite), "{c}");
    let img = image::open(&out).expect("png").to_rgba8();
    assert_eq!(img.dimensions(), (320, 160));
    // Each half is its own method's frame: the left SSM's (the settings' method) drawn alone,
    // the right TSM's at its atlas drawn alone, both of the same camera and light.
    let alone = |extra: &[&str], name: &str| {
        let path = dir.join(name);
        let (ok, _, stderr) = render(&[&base[..], extra].concat(), &path);
        assert!(ok, "{name}: {stderr}");
        image::open(&path).expect("png").to_rgba8()
    };
    let ssm_alone = alone(&["--atlas", "128"], "ssm.png");
    let tsm_alone = alone(&["--method", "tsm", "--atlas", "256"], "tsm.png");
    let (left, right) = halves(img.dimensions());
    let pixels = (left.0.len() * left.1.len()) as f64;
    // The methods differ where the halves are compared, so a half drawn by the wrong one shows.
    let apart = differing(&ssm_alone, &tsm_alone, &right);
    assert!(
        apart as f64 > 0.2 * pixels,
        "SSM and TSM alone differ in only {apart} of {pixels} pixels of the right half"
    );
    for (half, want, what) in [
        (&left, &ssm_alone, "left half vs SSM alone"),
        (&right, &tsm_alone, "right half vs TSM alone"),
    ] {
        let off = differing(&img, want, half);
        assert!(
            off as f64 <= 0.003 * pixels,
            "{what}: {off} of {pixels} pixels differ"
        );
    }
    // Without --compare there is no compared half in the report.
    let (ok, stdout, stderr) = render(&[&base[..], &["--json"]].concat(), &out);
    assert!(ok, "{stderr}");
    let v: serde_json::Value = serde_json::from_str(&stdout).expect("JSON report");
    assert!(v["compare"].is_null(), "{}", v["compare"]);
    for (bad, says) in [
        (&["--compare", "nope"][..], "nope"),
        (&["--compare", "tsm", "--atlas-b", "3"][..], "--atlas-b"),
        (&["--atlas-b", "1024"][..], "--compare"),
        (&["--compare", "tsm", "--view", "curves"][..], "--compare"),
    ] {
        // The base without its view: one case names a view of its own.
        let (ok, _, stderr) = render(&[&base[..6], bad].concat(), &out);
        assert!(!ok, "{bad:?} accepted");
        assert_eq!(stderr.trim().lines().count(), 1, "{bad:?}: {stderr}");
        assert!(stderr.contains(says), "{bad:?}: {stderr}");
        assert!(!stderr.contains("panicked"), "{stderr}");
    }
}
