//! The command line, run as a process.

use std::process::Command;

fn ssm(args: &[&str]) -> (i32, String, String) {
    let out = Command::new(env!("CARGO_BIN_EXE_ssm"))
        .args(args)
        .output()
        .expect("run ssm");
    (
        out.status.code().unwrap_or(-1),
        String::from_utf8_lossy(&out.stdout).into_owned(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

#[test]
fn analyze_prints_the_fields_with_the_paper_values() {
    let (code, out, err) = ssm(&["analyze", "--alpha", "100", "--xi", "0", "--k", "2"]);
    assert_eq!(code, 0, "stderr: {err}");
    let v: serde_json::Value = serde_json::from_str(out.trim()).expect("one JSON object");
    for f in [
        "alpha",
        "xi",
        "k",
        "n",
        "n_opt",
        "g0",
        "m_max_z",
        "m_max_x",
        "log_limit",
    ] {
        assert!(v.get(f).is_some(), "missing field {f}");
    }
    // alpha = 100, k = 2: one face subdivision has alpha_k = 10.
    let num = |f: &str| v[f].as_f64().expect("number");
    assert!((num("n_opt") - (1.0 + 10f64.sqrt())).abs() < 1e-12);
    assert!((num("n") - num("n_opt")).abs() < 1e-12, "xi = 0 is n_opt");
    assert!((num("g0") - 1.0 / 10f64.sqrt()).abs() < 1e-12);
    // Eq. 7: 2 (10 - 1) / sqrt(10).
    assert!((num("m_max_z") - 18.0 / 10f64.sqrt()).abs() < 1e-9);
    // Eq. 9 at xi = 0: alpha_k / sqrt(alpha_k) = sqrt(10).
    assert!((num("m_max_x") - 10f64.sqrt()).abs() < 1e-9);
    assert!((num("log_limit") - 100f64.ln()).abs() < 1e-12);
}

#[test]
fn analyze_prints_null_for_infinite_n() {
    let (code, out, _) = ssm(&["analyze", "--alpha", "10", "--xi", "-1"]);
    assert_eq!(code, 0);
    let v: serde_json::Value = serde_json::from_str(out.trim()).expect("JSON");
    assert!(v["n"].is_null());
}

#[test]
fn analyze_refuses_bad_arguments_in_one_line() {
    for args in [
        &["analyze", "--alpha", "1"][..],
        &["analyze", "--alpha", "0.5"],
        &["analyze", "--alpha", "NaN"],
        &["analyze", "--alpha", "10", "--xi", "1.5"],
        &["analyze", "--alpha", "10", "--xi", "-2"],
        &["analyze", "--alpha", "10", "--xi", "nan"],
        &["analyze", "--alpha", "10", "--k", "0"],
        &["analyze", "--alpha", "10", "--k", "-1"],
        &["analyze", "--alpha", "abc"],
        &["analyze"],
    ] {
        let (code, out, err) = ssm(args);
        assert_ne!(code, 0, "{args:?} should fail");
        assert!(out.is_empty(), "{args:?} printed {out}");
        assert_eq!(
            err.trim().lines().count(),
            1,
            "{args:?}: not one line: {err}"
        );
    }
}

#[test]
fn plan_json_has_subdivisions_with_rectangles_and_errors() {
    let (code, out, err) = ssm(&[
        "plan",
        "--method",
        "ssm",
        "--k",
        "2",
        "--exact",
        "--light-view-angle-deg",
        "5",
        "--json",
    ]);
    assert_eq!(code, 0, "stderr: {err}");
    let v: serde_json::Value = serde_json::from_str(&out).expect("JSON");
    let subs = v["subdivisions"].as_array().expect("subdivisions");
    // Light 5 degrees from the view direction: all four side faces, two splits each.
    assert_eq!(subs.len(), 8);
    for s in subs {
        assert!(s["rect"]["w"].as_u64().expect("w") >= 1);
        assert!(s["predicted"]["m_max"].as_f64().expect("m").is_finite());
        assert_eq!(s["clip_from_world"].as_array().map(|a| a.len()), Some(16));
    }
    assert!(v["predicted_max_m"].as_f64().expect("total") > 0.0);
}

#[test]
fn plan_refuses_bad_settings() {
    for args in [
        &["plan", "--method", "nope"][..],
        &["plan", "--near", "0"],
        &["plan", "--near", "10", "--far", "1"],
        &["plan", "--fov-deg", "180"],
        &["plan", "--atlas", "32"],
        &["plan", "--atlas", "100000"],
        &["plan", "--light-view-angle-deg", "NaN"],
        &["plan", "--xi", "2"],
        &["plan", "--bounds", "1,2,3"],
    ] {
        let (code, _, err) = ssm(args);
        assert_ne!(code, 0, "{args:?} should fail");
        assert_eq!(err.trim().lines().count(), 1, "{args:?}: {err}");
    }
}

#[test]
fn render_and_bench_refuse_a_broken_gltf_in_one_line() {
    let dir = std::env::temp_dir().join(format!("ssm-cli-gltf-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("dir");
    let broken = dir.join("broken.glb");
    std::fs::write(&broken, b"glTF\x02\x00\x00\x00garbage").expect("write");
    let missing = dir.join("missing.glb");
    let out = dir.join("out.png");
    for file in [&broken, &missing] {
        let file = file.to_str().expect("utf-8 path");
        let out = out.to_str().expect("utf-8 path");
        for args in [
            &["render", "--gltf", file, "--out", out][..],
            &["bench", "--gltf", file, "--out", out],
        ] {
            let (code, _, err) = ssm(args);
            assert_ne!(code, 0, "{args:?} should fail");
            assert_eq!(err.trim().lines().count(), 1, "{args:?}: {err}");
            assert!(
                err.contains(file),
                "{args:?}: the message names the file: {err}"
            );
        }
    }
    assert!(!out.exists());
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_headless_command_without_a_session_prints_no_window_system_error() {
    // On a machine without a desktop session (no XDG_RUNTIME_DIR), nothing about the window
    // system may reach the user: every command here renders off-screen.
    if crate::common::gpu_or_skip("a_headless_command_without_a_session").is_none() {
        return;
    }
    let out_png = std::env::temp_dir().join(format!("ssm-xdg-{}.png", std::process::id()));
    let out = Command::new(env!("CARGO_BIN_EXE_ssm"))
        .args([
            "render", "--scene", "boxes", "--width", "64", "--height", "48", "--out",
        ])
        .arg(&out_png)
        .env_remove("XDG_RUNTIME_DIR")
        .env_remove("NODEVICE_SELECT")
        .output()
        .expect("run ssm");
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(!err.contains("XDG_RUNTIME_DIR"), "stderr: {err}");
    // And it rendered: without a session the command still succeeds and writes its picture.
    assert!(out.status.success(), "stderr: {err}");
    assert!(err.trim().is_empty(), "nothing on stderr: {err}");
    let img = image::open(&out_png)
        .expect("the PNG is written")
        .to_rgba8();
    assert_eq!(img.dimensions(), (64, 48));
    let first = *img.get_pixel(0, 0);
    assert!(img.pixels().any(|p| *p != first), "a blank picture");
    let _ = std::fs::remove_file(&out_png);
}

#[test]
fn plan_json_predicts_no_default_above_uniform_at_small_angles_and_extreme_views() {
    // The check, through the command line: light-view angles 0..30 degrees on the
    // default camera, a 170 degree field of view, and far/near 1.0001. What it checks is that
    // the command plans with the defaults' adaptive choice, which swaps in the uniform map
    // where that is predicted lower: the predictions compared are equal or below by
    // construction then, so no margin. Whether the plans *measure* no worse than uniform is
    // fairness.rs's (the m from the plans' matrices).
    let predicted = |method: &str, extra: &[&str]| {
        let mut args = vec!["plan", "--json", "--method", method];
        if method == "ssm" || method == "cascades" {
            args.extend(["--k", "8"]);
        }
        args.extend_from_slice(extra);
        let (code, out, err) = ssm(&args);
        assert_eq!(code, 0, "{args:?}: {err}");
        let v: serde_json::Value = serde_json::from_str(&out).expect("JSON");
        v["predicted_max_m"].as_f64().expect("predicted_max_m")
    };
    let mut views: Vec<Vec<String>> = (0..=6)
        .map(|i| vec!["--light-view-angle-deg".into(), format!("{}", 5 * i)])
        .collect();
    views.push(vec!["--fov-deg".into(), "170".into()]);
    views.push(vec!["--far".into(), "0.10001".into()]);
    for view in &views {
        let view: Vec<&str> = view.iter().map(String::as_str).collect();
        let u = predicted("uniform", &view);
        for m in ["lispsm", "tsm", "cascades", "zpw", "ssm"] {
            let p = predicted(m, &view);
            assert!(p <= u, "{view:?}: {m} {p} vs uniform {u}");
        }
    }
}

#[test]
fn negative_values_are_taken_as_users_type_them() {
    // A leading minus is a value where one is expected, with or without `=`.
    let (code, out, err) = ssm(&["plan", "--json", "--bounds", "-12,0,-12,12,30,300"]);
    assert_eq!(code, 0, "stderr: {err}");
    let spaced: serde_json::Value = serde_json::from_str(&out).expect("JSON");
    let (code, out, err) = ssm(&["plan", "--json", "--bounds=-12,0,-12,12,30,300"]);
    assert_eq!(code, 0, "stderr: {err}");
    let joined: serde_json::Value = serde_json::from_str(&out).expect("JSON");
    assert_eq!(spaced, joined, "the two spellings give the same plan");
    // And the bounds were read: other bounds give another plan.
    let (_, out, _) = ssm(&["plan", "--json", "--bounds", "-1,0,-1,1,3,30"]);
    let other: serde_json::Value = serde_json::from_str(&out).expect("JSON");
    assert_ne!(spaced["predicted_max_m"], other["predicted_max_m"]);
    // And each negative value was read as typed, not dropped or taken as its magnitude.
    let json = |args: &[&str]| -> serde_json::Value {
        let (code, out, err) = ssm(args);
        assert_eq!(code, 0, "{args:?}: {err}");
        serde_json::from_str(&out).unwrap_or_else(|e| panic!("{args:?}: {e}: {out}"))
    };
    let plan = json(&["plan", "--json", "--method", "ssm", "--xi", "-0.5"]);
    assert_eq!(
        plan["settings"]["xi"].as_f64(),
        Some(-0.5),
        "plan --xi -0.5"
    );
    let analysis = json(&["analyze", "--alpha", "100", "--xi", "-0.5"]);
    assert_eq!(analysis["xi"].as_f64(), Some(-0.5), "analyze --xi -0.5");
    // The default light is 45 degrees from the view direction, tilted toward the camera's
    // down (-y, +x to the right); turned by -30 degrees about the view direction it leans to
    // the left: x = -sin 45 sin 30, y = -sin 45 cos 30.
    let turned = json(&["plan", "--json", "--light-azimuth-deg", "-30"]);
    let dir: Vec<f64> = turned["light_dir"]
        .as_array()
        .expect("light_dir")
        .iter()
        .map(|c| c.as_f64().expect("number"))
        .collect();
    let s45 = std::f64::consts::FRAC_1_SQRT_2;
    let want = [-s45 * 0.5, -s45 * 0.75f64.sqrt()];
    assert!(
        (dir[0] - want[0]).abs() < 1e-9 && (dir[1] - want[1]).abs() < 1e-9,
        "--light-azimuth-deg -30: light_dir {dir:?}, want x, y {want:?}"
    );
    // A flag where a value is expected is still a one-line error, not a value.
    let (code, _, err) = ssm(&["plan", "--bounds", "--json"]);
    assert_ne!(code, 0);
    assert_eq!(err.trim().lines().count(), 1, "{err}");
}

/// `ssm plan --method vsm` prints virtual shadow maps' levels: each a level region with its
/// grid, every level's texel twice the one before's (the virtual rectangles all of one
/// size, so the matrices' scale halves level to level); and `ssm render` draws them paged
/// (its JSON has the pages: none refused, in the pool), as it does SSM with `--pages`.
#[test]
fn vsm_plans_print_their_levels_and_render_paged() {
    let (code, out, err) = ssm(&[
        "plan",
        "--method",
        "vsm",
        "--light-view-angle-deg",
        "45",
        "--json",
    ]);
    assert_eq!(code, 0, "stderr: {err}");
    let v: serde_json::Value = serde_json::from_str(&out).expect("JSON");
    let subs = v["subdivisions"].as_array().expect("subdivisions");
    let levels: Vec<i64> = subs
        .iter()
        .filter_map(|s| s["region"]["level"].as_i64())
        .collect();
    assert!(levels.len() >= 3, "{levels:?}");
    assert!(levels.windows(2).all(|w| w[1] == w[0] + 1), "{levels:?}");
    // clip x per world unit along the light plane's u (the first column's x... any column
    // with a u component): compare the matrices' largest |entry| of row x level to level.
    let scale = |s: &serde_json::Value| {
        let m: Vec<f64> = s["clip_from_world"]
            .as_array()
            .expect("matrix")
            .iter()
            .map(|x| x.as_f64().expect("number"))
            .collect();
        // Column-major: row x is m[0], m[4], m[8].
        (m[0] * m[0] + m[4] * m[4] + m[8] * m[8]).sqrt()
    };
    let level_subs: Vec<&serde_json::Value> = subs
        .iter()
        .filter(|s| s["region"]["level"].is_i64())
        .collect();
    for w in level_subs.windows(2) {
        let r = scale(w[0]) / scale(w[1]);
        assert!((r - 2.0).abs() < 1e-9, "texel ratio {r} between levels");
    }
    let Some(_gpu) = crate::common::gpu_or_skip("cli_vsm_render") else {
        return;
    };
    let dir = std::env::temp_dir().join(format!("ssm-cli-vsm-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("dir");
    for method in [
        &["--method", "vsm"][..],
        // The atlas view draws no scene: its probe frames must draw one to be paged.
        &["--method", "ssm", "--pages", "--view", "atlas"][..],
    ] {
        let png = dir.join("frame.png");
        let png = png.to_str().expect("path");
        let mut args = vec![
            "render", "--scene", "city", "--atlas", "1024", "--json", "--out", png,
        ];
        args.extend_from_slice(method);
        let (code, out, err) = ssm(&args);
        assert_eq!(code, 0, "{method:?}: {err}");
        let v: serde_json::Value = serde_json::from_str(&out).expect("JSON");
        let p = &v["pages"];
        assert!(
            p["pages"].as_u64().expect("pages") > 10,
            "{method:?}: {out}"
        );
        assert_eq!(p["dropped"].as_u64(), Some(0), "{method:?}: {out}");
        let pool = p["pool_use"].as_f64().expect("pool use");
        assert!(pool > 0.0 && pool <= 1.0, "{method:?}: {out}");
    }
    let _ = std::fs::remove_dir_all(&dir);
}
