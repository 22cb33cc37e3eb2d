//! The browser demo in a real browser: builds the bundle, starts the Rust server, drives
//! Debian's headless Chromium with playwright-core (web/test/browser.mjs), once with WebGPU
//! (SwiftShader) and once with WebGPU disabled (WebGL2), side by side, and checks what the
//! page shows.
//! Screenshots are written to `target/browser-artifacts/`.
//!
//! With `CI=true` or `SSM_REQUIRE_ALL=1`, missing prerequisites (node, chromium,
//! web/node_modules) fail the test; elsewhere it skips, loudly and counted (`common::skip`).
//!
//! Times (how long the first frames took) are written to the artifacts, not asserted: a loaded
//! 2-core machine misses any tight bound. The test only bounds liveness, generously (a frame
//! within a minute, in the driver).

use std::io::{Read, Write};
use std::path::{Path, PathBuf};
use std::process::Command;

use image::RgbaImage;
use ssm::platform::serve;

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

fn http_get(addr: std::net::SocketAddr, path: &str) -> (u16, Vec<u8>) {
    let mut s = std::net::TcpStream::connect(addr).expect("connect");
    write!(
        s,
        "GET {path} HTTP/1.1\r\nHost: x\r\nConnection: close\r\n\r\n"
    )
    .expect("send");
    let mut buf = Vec::new();
    s.read_to_end(&mut buf).expect("read");
    let text = String::from_utf8_lossy(&buf);
    let code = text
        .split_whitespace()
        .nth(1)
        .and_then(|c| c.parse().ok())
        .unwrap_or(0);
    (code, buf)
}

#[test]
fn server_serves_only_the_web_build() {
    let server = serve::spawn(&root(), "127.0.0.1", 0).expect("server");
    assert!(server.addr.ip().is_loopback(), "binds loopback by default");
    assert_eq!(http_get(server.addr, "/").0, 200);
    assert_eq!(http_get(server.addr, "/web/main.js").0, 200);
    for forbidden in [
        "/Cargo.toml",
        "/src/lib.rs",
        "/../Cargo.toml",
        "/web/../Cargo.toml",
        "/web/node_modules/playwright-core/package.json",
        "/pkg/.ssm-stamp",
        "/web/%2e%2e/Cargo.toml",
        "/.git/config",
    ] {
        assert_eq!(
            http_get(server.addr, forbidden).0,
            404,
            "{forbidden} must not be served"
        );
    }
    server.stop();
}

/// A GET with headers; the status, the response's headers (lower-case names) and its body.
fn http_get_with(
    addr: std::net::SocketAddr,
    path: &str,
    headers: &str,
) -> (u16, Vec<(String, String)>, Vec<u8>) {
    let mut s = std::net::TcpStream::connect(addr).expect("connect");
    write!(
        s,
        // HTTP/1.0: the body as it is, never chunked.
        "GET {path} HTTP/1.0\r\nHost: x\r\n{headers}\r\n"
    )
    .expect("send");
    let mut buf = Vec::new();
    s.read_to_end(&mut buf).expect("read");
    let split = buf
        .windows(4)
        .position(|w| w == b"\r\n\r\n")
        .expect("a header");
    let head = String::from_utf8_lossy(&buf[..split]).to_string();
    let mut lines = head.lines();
    let code = lines
        .next()
        .and_then(|l| l.split_whitespace().nth(1))
        .and_then(|c| c.parse().ok())
        .unwrap_or(0);
    let fields = lines
        .filter_map(|l| l.split_once(':'))
        .map(|(k, v)| (k.trim().to_ascii_lowercase(), v.trim().to_string()))
        .collect();
    (code, fields, buf[split + 4..].to_vec())
}

#[test]
fn the_bundle_is_served_gzipped_where_the_browser_accepts_it() {
    use std::io::Read as _;
    // A root of its own: index.html and a bundle of compressible bytes.
    let dir = std::env::temp_dir().join(format!("ssm-serve-gz-{}", std::process::id()));
    let pkg = serve::bundle_dir(&dir);
    std::fs::create_dir_all(&pkg).expect("dirs");
    std::fs::write(dir.join("index.html"), "<html></html>").expect("index");
    let wasm: Vec<u8> = (0..200_000u32).map(|i| (i % 251 / 7) as u8).collect();
    std::fs::write(pkg.join("ssm_bg.wasm"), &wasm).expect("wasm");
    std::fs::write(pkg.join("ssm.js"), "export default 1;\n".repeat(500)).expect("js");
    serve::compress_bundle(&pkg).expect("compress");
    let server = serve::spawn(&dir, "127.0.0.1", 0).expect("server");
    let header = |fields: &[(String, String)], name: &str| {
        fields
            .iter()
            .find(|(k, _)| k == name)
            .map(|(_, v)| v.clone())
    };
    // Accepted: the gzipped copy, smaller, the same bytes once inflated, the same type.
    let (code, fields, body) = http_get_with(
        server.addr,
        "/pkg/ssm_bg.wasm",
        "Accept-Encoding: gzip, deflate, br\r\n",
    );
    assert_eq!(code, 200);
    assert_eq!(header(&fields, "content-encoding").as_deref(), Some("gzip"));
    assert_eq!(
        header(&fields, "content-type").as_deref(),
        Some("application/wasm")
    );
    assert!(body.len() < wasm.len() / 4, "{} bytes", body.len());
    let mut inflated = Vec::new();
    flate2::read::GzDecoder::new(&body[..])
        .read_to_end(&mut inflated)
        .expect("gzip");
    assert!(
        inflated == wasm,
        "inflated {} bytes of {}",
        inflated.len(),
        wasm.len()
    );
    // Not accepted, or refused with q=0: the file as it is.
    for accept in [
        "",
        "Accept-Encoding: br\r\n",
        "Accept-Encoding: gzip;q=0\r\n",
    ] {
        let (code, fields, body) = http_get_with(server.addr, "/pkg/ssm_bg.wasm", accept);
        assert_eq!(code, 200);
        assert_eq!(header(&fields, "content-encoding"), None, "{accept:?}");
        assert!(
            body == wasm,
            "{accept:?}: {} bytes of {}",
            body.len(),
            wasm.len()
        );
    }
    // Only the bundle's files have gzipped copies; the page itself is sent as it is.
    let (_, fields, _) = http_get_with(server.addr, "/", "Accept-Encoding: gzip\r\n");
    assert_eq!(header(&fields, "content-encoding"), None);
    server.stop();
    let _ = std::fs::remove_dir_all(&dir);
}

fn prerequisites() -> Result<(), String> {
    let node = Command::new("node").arg("--version").output();
    if !node.is_ok_and(|o| o.status.success()) {
        return Err("node is not installed".into());
    }
    if !Path::new("/usr/bin/chromium").exists() && std::env::var_os("CHROMIUM").is_none() {
        return Err("chromium is not installed (apt-get install chromium)".into());
    }
    if !root().join("web/node_modules/playwright-core").exists() {
        return Err("web/node_modules is missing (cd web && npm ci)".into());
    }
    Ok(())
}

fn load(path: &str) -> RgbaImage {
    image::open(path)
        .unwrap_or_else(|e| panic!("{path}: {e}"))
        .to_rgba8()
}

/// Fraction of pixels whose colour differs by more than `t` in some channel.
/// The fractions of `img`'s pixels where green dominates and where red does (by 50 of 255).
fn dominant_green_and_red(img: &RgbaImage) -> (f64, f64) {
    let n = f64::from(img.width() * img.height());
    let frac =
        |f: &dyn Fn(&image::Rgba<u8>) -> bool| img.pixels().filter(|p| f(p)).count() as f64 / n;
    (
        frac(&|p| p[1] > p[0].saturating_add(50) && p[1] > p[2].saturating_add(50)),
        frac(&|p| p[0] > p[1].saturating_add(50) && p[0] > p[2].saturating_add(50)),
    )
}

fn differing(a: &RgbaImage, b: &RgbaImage, t: u8) -> f64 {
    let n = a
        .pixels()
        .zip(b.pixels())
        .filter(|(p, q)| (0..3).any(|c| p[c].abs_diff(q[c]) > t))
        .count();
    n as f64 / f64::from(a.width() * a.height())
}

/// Distinct levels among the grey pixels (r = g = b) brighter than black, right of the panel
/// (whose text is grey too).
fn grey_levels(img: &RgbaImage) -> usize {
    let left = img.width() * 2 / 5;
    let mut v: Vec<u8> = img
        .enumerate_pixels()
        .filter(|(x, _, p)| *x > left && p[0] == p[1] && p[1] == p[2] && p[0] > 40)
        .map(|(_, _, p)| p[0])
        .collect();
    v.sort_unstable();
    v.dedup();
    v.len()
}

fn distinct_colours(img: &RgbaImage) -> usize {
    let mut v: Vec<[u8; 3]> = img
        .pixels()
        .map(|p| [p[0] & 0xf0, p[1] & 0xf0, p[2] & 0xf0])
        .collect();
    v.sort_unstable();
    v.dedup();
    v.len()
}

/// Starts the driver for `mode` (its JSON report on stdout): both modes run side by side, each
/// in a Chromium of its own, so the test takes about as long as its longer mode.
fn start_driver(addr: std::net::SocketAddr, mode: &str, out: &Path) -> std::process::Child {
    Command::new("node")
        .arg(root().join("web/test/browser.mjs"))
        .args(["--url", &format!("http://{addr}/"), "--mode", mode, "--out"])
        .arg(out)
        .arg("--model")
        .arg(out.join("model.glb"))
        .arg("--broken")
        .arg(out.join("broken.glb"))
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .expect("run node")
}

/// The driver's report, once it has finished.
fn finish_driver(driver: std::process::Child) -> serde_json::Value {
    let run = driver.wait_with_output().expect("the driver");
    let stdout = String::from_utf8_lossy(&run.stdout);
    assert!(
        run.status.success(),
        "driver failed: {stdout}\n{}",
        String::from_utf8_lossy(&run.stderr)
    );
    serde_json::from_str(stdout.lines().last().unwrap_or(""))
        .unwrap_or_else(|e| panic!("{e}: {stdout}"))
}

#[test]
fn demo_renders_in_headless_chromium_with_webgpu_and_webgl2() {
    if let Err(e) = prerequisites() {
        crate::common::skip("demo_renders_in_headless_chromium", &e);
        return;
    }
    serve::ensure_bundle(&root(), false).expect("web bundle");
    let server = serve::spawn(&root(), "127.0.0.1", 0).expect("server");
    check_bundle(server.addr);
    let out = root().join("target/browser-artifacts");
    let _ = std::fs::create_dir_all(&out);
    // A model to load in the page (an upright card, its texture's left half opaque red and its
    // right half clear green, alpha-masked) and a broken one.
    std::fs::write(
        out.join("model.glb"),
        crate::common::gltf_files::card_glb("MASK"),
    )
    .expect("model.glb");
    std::fs::write(out.join("broken.glb"), b"glTF\x02\x00\x00\x00 not really").expect("broken.glb");
    let drivers = [("webgpu", "WebGPU"), ("webgl", "WebGL2")]
        .map(|(mode, backend)| (mode, backend, start_driver(server.addr, mode, &out)));
    // Both reports into the artifacts before either is checked.
    let reports = drivers.map(|(mode, backend, driver)| {
        let r = finish_driver(driver);
        let report = serde_json::to_string_pretty(&r).unwrap_or_default();
        let _ = std::fs::write(out.join(format!("{mode}.json")), &report);
        (mode, backend, r, report)
    });
    for (mode, backend, r, report) in reports {
        check_report(&out, mode, backend, &r, &report);
    }
    server.stop();
}

/// A state's screenshot by name, and its `#status` as the driver read it.
type Files<'a> = &'a dyn Fn(&str) -> RgbaImage;
type Statuses<'a> = &'a dyn Fn(&str) -> serde_json::Value;

/// The bundle's size budget (9 MB raw with the glTF importer, 3 MB gzip -9) and the server
/// sending it compressed.
fn check_bundle(addr: std::net::SocketAddr) {
    // The size budget of the browser demo: 9 MB raw (with the glTF importer), 3 MB gzip -9.
    let wasm = root().join("web/pkg/ssm_bg.wasm");
    let raw = std::fs::metadata(&wasm).expect("wasm").len();
    assert!(
        raw <= 9_000_000,
        "the wasm module is {raw} bytes (budget 9 MB)"
    );
    // Sent compressed to a browser that accepts it, within the gzip budget.
    let (code, fields, body) = http_get_with(
        addr,
        "/pkg/ssm_bg.wasm",
        "Accept-Encoding: gzip, deflate, br, zstd\r\n",
    );
    assert_eq!(code, 200);
    assert!(
        fields
            .iter()
            .any(|(k, v)| k == "content-encoding" && v == "gzip"),
        "the module is not sent gzipped: {fields:?}"
    );
    // The gzip budget, on what is sent: the bundle's copy compressed at level 9 (flate2's
    // best, as `gzip -9`), which must inflate to exactly the module (an empty or broken copy
    // fails here instead of passing the budget).
    assert!(
        body.len() <= 3_000_000 && (body.len() as u64) < raw / 2,
        "the wasm module is {} bytes gzipped (budget 3 MB)",
        body.len()
    );
    let mut inflated = Vec::new();
    flate2::read::GzDecoder::new(&body[..])
        .read_to_end(&mut inflated)
        .expect("the gzipped module inflates");
    assert!(
        inflated == std::fs::read(&wasm).expect("wasm"),
        "the gzipped copy is not the module"
    );
    eprintln!("wasm: {raw} bytes, {} sent gzipped", body.len());
}

/// One mode's report: the app ran on the backend asked for, without console errors, and each
/// state shows what it should.
fn check_report(out: &Path, mode: &str, backend: &str, r: &serde_json::Value, report: &str) {
    assert_eq!(
        r["state"], "running",
        "{mode}: the app did not start: {report}"
    );
    assert_eq!(r["backend"], backend, "{mode}: wrong backend: {report}");
    let errors = r["errors"].as_array().cloned().unwrap_or_default();
    assert!(
        errors.is_empty(),
        "{mode}: errors in the console: {errors:#?}"
    );
    // A figure for the artifacts ({mode}.json), not a bound: the driver already waited
    // up to a minute for the first frames (liveness).
    let first = r["first_frame_ms"].as_f64().unwrap_or(f64::INFINITY);
    eprintln!("{mode}: first frames after {first:.0} ms");
    plan_times(out, mode, r);
    plan_bench(out, mode, r);
    let file = |name: &str| {
        r["states"]
            .as_array()
            .and_then(|s| s.iter().find(|x| x["name"] == name))
            .and_then(|x| x["file"].as_str())
            .map(load)
            .unwrap_or_else(|| panic!("{mode}: no state {name}: {report}"))
    };
    let status = |name: &str| {
        r["states"]
            .as_array()
            .and_then(|s| s.iter().find(|x| x["name"] == name))
            .map(|x| x["status"].clone())
            .unwrap_or_default()
    };
    check_views(mode, r, report, &file, &status);
    check_figures(mode, &file, &status);
    compare_view(mode, &file, &status);
    check_bad_url_and_million(mode, r, &file, &status);
    check_model(mode, &file, &status);
    check_pages(mode, &file, &status);
}

/// Pages inside SSM and virtual shadow maps (issue 31's point 7): drawn paged on WebGPU (the
/// marking pass is compute), and on WebGL2 drawn without pages with the one line saying so.
fn check_pages(mode: &str, file: Files, status: Statuses) {
    let lit = file("no_shadows");
    for (name, method) in [("pages", "ssm"), ("vsm", "vsm")] {
        let s = status(name);
        assert_eq!(s["method"], method, "{mode}: {name}: {s}");
        let pages: u32 = s["pages"]
            .as_str()
            .and_then(|p| p.parse().ok())
            .unwrap_or(0);
        if mode == "webgpu" {
            assert!(pages > 0, "{mode}: {name} drew no page: {s}");
            assert_eq!(s["pagesOff"], "0", "{mode}: {name}: {s}");
        } else {
            assert_eq!(pages, 0, "{mode}: {name} drew pages without compute: {s}");
            assert_eq!(
                s["pagesOff"], "1",
                "{mode}: {name} did not say pages are off: {s}"
            );
        }
        assert!(
            differing(&file(name), &lit, 12) > 0.01,
            "{mode}: {name}: no visible shadows"
        );
    }
    // The plan of rectangles says nothing of pages.
    assert_eq!(
        status("final")["pagesOff"],
        "0",
        "{mode}: {}",
        status("final")
    );
    assert_eq!(status("final")["pages"], "0", "{mode}: {}", status("final"));
}

/// The messages the panel shows in a state.
fn messages(s: &serde_json::Value) -> u32 {
    s["messages"]
        .as_str()
        .and_then(|m| m.parse::<u32>().ok())
        .unwrap_or(0)
}

/// The views: shadows, the method and view from the URL, the fit, the teaching pages, the
/// atlas, no GPU error and one 3D view size in every state.
fn check_views(mode: &str, r: &serde_json::Value, report: &str, file: Files, status: Statuses) {
    let final_img = file("final");
    assert!(
        distinct_colours(&final_img) > 40,
        "{mode}: the canvas is (nearly) one colour"
    );
    // Shadows: turning them off brightens part of the picture.
    let lit = file("no_shadows");
    let shadowed_fraction = differing(&final_img, &lit, 12);
    assert!(
        shadowed_fraction > 0.01,
        "{mode}: no visible shadows ({shadowed_fraction})"
    );
    // Changing the method and the view through the URL changes the picture.
    assert!(
        differing(&final_img, &file("uniform"), 12) > 0.002,
        "{mode}: method change invisible"
    );
    assert_eq!(status("uniform")["method"], "uniform");
    // Fitting to the pixels needs compute: WebGPU fits every plan to the samples of an
    // earlier frame (the default), still and along a playing path; WebGL2 to the bounds.
    let fit = if mode == "webgpu" {
        "samples"
    } else {
        "bounds"
    };
    assert_eq!(status("final")["fit"], fit, "{mode}: fit");
    assert_eq!(status("fit_path")["fit"], fit, "{mode}: fit in motion");
    assert_eq!(
        status("fit_visible")["fit"],
        if mode == "webgpu" {
            "visible"
        } else {
            "bounds"
        }
    );
    assert!(
        differing(&final_img, &file("subdivisions"), 12) > 0.05,
        "{mode}: subdivisions view"
    );
    // The teaching window's three pages: each changes the picture, each differently.
    let pages = ["teach_light", "teach_canonical", "teach_curves"].map(file);
    for (i, page) in pages.iter().enumerate() {
        assert!(
            differing(&final_img, page, 12) > 0.02,
            "{mode}: teaching page {i} does not show"
        );
        assert!(
            differing(page, &pages[(i + 1) % 3], 12) > 0.005,
            "{mode}: teaching pages {i} and {} look the same",
            (i + 1) % 3
        );
    }
    let atlas = file("atlas");
    assert!(
        differing(&final_img, &atlas, 12) > 0.2,
        "{mode}: atlas view"
    );
    // The depths show as greys (was black on WebGL2): many grey levels in the atlas.
    assert!(
        grey_levels(&atlas) > 40,
        "{mode}: the atlas view shows {} grey levels",
        grey_levels(&atlas)
    );
    assert!(
        differing(&final_img, &file("atlas_window"), 12) > 0.02,
        "{mode}: atlas window"
    );
    let subs: u32 = status("atlas")["subdivisions"]
        .as_str()
        .and_then(|s| s.parse().ok())
        .unwrap_or(0);
    assert!(
        subs >= 2,
        "{mode}: the atlas view should show the subdivisions ({subs})"
    );
    for st in r["states"].as_array().cloned().unwrap_or_default() {
        assert_eq!(
            st["status"]["errors"], "0",
            "{mode}: GPU errors in state {}: {report}",
            st["name"]
        );
        // The 3D view keeps its size whatever the panel shows (a panel that grew with its
        // figures narrowed it, and each new aspect dropped the samples the plans are
        // fitted to).
        assert_eq!(
            st["status"]["size"],
            status("final")["size"],
            "{mode}: the 3D view changed size at state {}",
            st["name"]
        );
    }
    // The error view with the GPU measurement on (compute on WebGPU; WebGL2 has none).
    assert!(
        differing(&final_img, &file("measured"), 12) > 0.2,
        "{mode}: error view"
    );
}

/// The adaptive choice against the exact plan, the measured m, the stable plans' flips.
fn check_figures(mode: &str, file: Files, status: Statuses) {
    let lit = file("no_shadows");
    // The adaptive default: what it leaves out is said in the panel, wrapped below the
    // figures so that the panel does not cover the picture (a long line once widened it
    // over the whole canvas); exactly the plan asked for leaves nothing out.
    // The two differ in the status: the setting itself, and what the choice did (on this
    // view it leaves out splits that do not pay).
    let (adaptive, exact) = (status("adaptive"), status("final"));
    assert_eq!(adaptive["adaptive"], "1", "{mode}: adaptive=1: {adaptive}");
    assert_eq!(exact["adaptive"], "0", "{mode}: adaptive=0: {exact}");
    assert_eq!(adaptive["leftOut"], "1", "{mode}: adaptive=1: {adaptive}");
    assert_eq!(exact["leftOut"], "0", "{mode}: adaptive=0: {exact}");
    assert!(
        differing(&file("adaptive"), &lit, 12) > 0.01,
        "{mode}: no visible shadows with the adaptive default"
    );
    // The measured m shows in the panel where the GPU measures it (compute: WebGPU).
    let measured: Option<f64> = status("measured")["measuredM"]
        .as_str()
        .and_then(|m| m.parse().ok());
    if mode == "webgpu" {
        assert!(
            measured.is_some_and(|m| m > 0.0),
            "{mode}: no measured m in the panel: {}",
            status("measured")
        );
    }
    // Stable plans on a playing path, in the shimmer view: the live flip rate (compute:
    // WebGPU only).
    let stable = status("stable_path");
    assert_eq!(stable["stable"], "1", "{mode}: {stable}");
    let flips: Option<f64> = stable["flips"].as_str().and_then(|m| m.parse().ok());
    if mode == "webgpu" {
        assert!(
            flips.is_some_and(|f| (0.0..=1.0).contains(&f)),
            "{mode}: no live flip rate: {stable}"
        );
    } else {
        assert_eq!(stable["flips"], "none", "{mode}: {stable}");
    }
}

/// A bad URL is ignored entry by entry; a million triangles load and frames keep coming.
fn check_bad_url_and_million(mode: &str, r: &serde_json::Value, file: Files, status: Statuses) {
    let final_img = file("final");
    // A bad URL: each bad entry is ignored with a message of its own (three more than
    // the same view without them shows), the good ones before it are kept (the base's k
    // and scene, not the bad ones after them), and the app keeps running.
    let (bad, good) = (status("bad_url"), status("final"));
    assert_eq!(bad["state"], "running", "{mode}: {bad}");
    assert_eq!(
        messages(&bad),
        messages(&good) + 3,
        "{mode}: k=999, xi=NaN and scene=nope, a message each: {bad}"
    );
    for key in ["scene", "k", "method", "view", "subdivisions"] {
        assert_eq!(bad[key], good[key], "{mode}: {key} after a bad URL: {bad}");
    }
    // A million triangles load and frames keep coming (the driver waited for them, within
    // its minute); the time is a figure of the artifacts, not a bound.
    let million = status("million");
    let triangles: u64 = million["triangles"]
        .as_str()
        .and_then(|t| t.parse().ok())
        .unwrap_or(0);
    assert!(triangles >= 1_000_000, "{mode}: {million}");
    assert_eq!(million["state"], "running", "{mode}: {million}");
    assert!(
        differing(&final_img, &file("million"), 12) > 0.05,
        "{mode}: the statue scene did not show"
    );
    let ms = r["states"]
        .as_array()
        .and_then(|s| s.iter().find(|x| x["name"] == "million"))
        .and_then(|x| x["ms"].as_f64())
        .unwrap_or(f64::NAN);
    eprintln!(
        "{mode}: {triangles} triangles, 4 frames after {ms:.0} ms, frame {} ms (CPU)",
        million["frameMs"]
    );
}

/// A model picked with the page's file input, and a broken one.
fn check_model(mode: &str, file: Files, status: Statuses) {
    let final_img = file("final");
    // A model picked with the page's file input: it shows, textured and masked, with its
    // shadow; a broken file is one more message and the model stays.
    let model = status("gltf");
    assert_eq!(
        model["scene"], "gltf",
        "{mode}: the model did not load: {model}"
    );
    let tris: u64 = model["triangles"]
        .as_str()
        .and_then(|t| t.parse().ok())
        .unwrap_or(0);
    assert!((4..100).contains(&tris), "{mode}: {model}");
    let (green, red) = dominant_green_and_red(&file("gltf"));
    assert!(
        red > 0.01,
        "{mode}: the card's texture is not drawn ({red} red)"
    );
    assert!(
        green < 1e-3,
        "{mode}: the card's clear half is drawn ({green} green)"
    );
    assert!(
        differing(&final_img, &file("gltf"), 12) > 0.05,
        "{mode}: the model's view looks like the boxes'"
    );
    let shadow = differing(&file("gltf"), &file("gltf_no_shadows"), 12);
    assert!(
        shadow > 0.005,
        "{mode}: the model casts no visible shadow ({shadow})"
    );
    let broken = status("gltf_broken");
    assert_eq!(broken["scene"], "gltf", "{mode}: {broken}");
    assert_eq!(broken["state"], "running", "{mode}: {broken}");
    assert!(
        messages(&broken) > messages(&status("gltf_no_shadows")),
        "{mode}: no message for the broken file: {broken}"
    );
}

/// The compare view (state `compare`: SSM of the base beside TSM at 4K, the subdivisions
/// view): the page says both methods; found by its split line, its left half is SSM's picture
/// (state `compare_ssm_alone`) and its right half TSM's drawn alone (`compare_tsm_alone`),
/// below the labels, and each half's top corner carries a label neither picture has.
fn compare_view(
    mode: &str,
    file: &dyn Fn(&str) -> RgbaImage,
    status: &dyn Fn(&str) -> serde_json::Value,
) {
    let st = status("compare");
    assert_eq!(st["compare"], "tsm", "{mode}: {st}");
    assert_eq!(st["compareAtlas"], "4096", "{mode}: {st}");
    assert_eq!(st["method"], "ssm", "{mode}: {st}");
    assert_eq!(status("subdivisions")["compare"], "none", "{mode}");
    let (pic, ssm, tsm) = (
        file("compare"),
        file("compare_ssm_alone"),
        file("compare_tsm_alone"),
    );
    let (w, h) = pic.dimensions();
    let white = |x: u32, y: u32| pic.get_pixel(x, y).0[..3] == [255, 255, 255];
    let split = (w / 3..w)
        .max_by_key(|&x| (h / 6..h - 20).filter(|&y| white(x, y)).count())
        .unwrap_or(0);
    let run = (h / 6..h - 20).filter(|&y| white(split, y)).count();
    assert!(
        run as f64 > 0.9 * f64::from(h - 20 - h / 6),
        "{mode}: no split line ({split}, {run})"
    );
    // The view runs from 2 split - w to w; the halves below the labels' rows.
    let left = (2 * split).saturating_sub(w);
    let body = |x0: u32, x1: u32| (x0, x1, 80, h - 10);
    let l = differing_in(&pic, &ssm, 12, body(left + 10, split - 10));
    let r = differing_in(&pic, &tsm, 12, body(split + 10, w - 10));
    assert!(
        l < 0.02 && r < 0.02,
        "{mode}: halves: left {l} off SSM's, right {r} off TSM's"
    );
    // Not one picture twice: the other method's half differs.
    let other = differing_in(&pic, &ssm, 12, body(split + 10, w - 10))
        + differing_in(&pic, &tsm, 12, body(left + 10, split - 10));
    assert!(
        other > 0.02,
        "{mode}: the two halves show the same method ({other})"
    );
    for x0 in [left + 6, split + 6] {
        let label = differing_in(&pic, &ssm, 12, (x0, x0 + 90, 8, 44)).min(differing_in(
            &pic,
            &tsm,
            12,
            (x0, x0 + 90, 8, 44),
        ));
        assert!(label > 0.1, "{mode}: no label at x {x0} ({label})");
    }
}

/// [`differing`] within the box `(x0, x1, y0, y1)` (pixels, end exclusive).
fn differing_in(
    a: &RgbaImage,
    b: &RgbaImage,
    t: u8,
    (x0, x1, y0, y1): (u32, u32, u32, u32),
) -> f64 {
    let (mut off, mut all) = (0usize, 0usize);
    for y in y0..y1.min(a.height()).min(b.height()) {
        for x in x0..x1.min(a.width()).min(b.width()) {
            let (p, q) = (a.get_pixel(x, y), b.get_pixel(x, y));
            all += 1;
            off += usize::from((0..3).any(|c| p[c].abs_diff(q[c]) > t));
        }
    }
    off as f64 / all.max(1) as f64
}

/// The plan benchmark's cases timed in wasm (`?planbench=100`, `ssm::app::plan_bench`, the
/// criterion benchmark's cases) into the artifacts (`{mode}_plan_bench.json`) and the log:
/// figures, not bounds. Every case has its row.
fn plan_bench(out: &Path, mode: &str, r: &serde_json::Value) {
    let rows = r["plan_bench"].as_array().cloned().unwrap_or_default();
    let cases = ssm::math::Method::ALL.len() * 2 * 3;
    assert_eq!(
        rows.len(),
        cases,
        "{mode}: plan benchmark rows {:?}",
        r["plan_bench"]
    );
    for row in &rows {
        for key in ["held_us", "fresh_us"] {
            assert!(
                row[key].as_f64().is_some_and(f64::is_finite),
                "{mode}: {row}"
            );
        }
    }
    let line: Vec<String> = rows
        .iter()
        .map(|v| {
            format!(
                "{} {:.0} ({:.0})",
                v["case"].as_str().unwrap_or(""),
                v["held_us"].as_f64().unwrap_or(f64::NAN),
                v["fresh_us"].as_f64().unwrap_or(f64::NAN)
            )
        })
        .collect();
    eprintln!(
        "{mode}: plan benchmark in wasm, us held (fresh): {}",
        line.join(", ")
    );
    let _ = std::fs::write(
        out.join(format!("{mode}_plan_bench.json")),
        serde_json::to_string_pretty(&rows).unwrap_or_default(),
    );
}

/// The plan's CPU time in wasm, state by state (method, scene, microseconds), into the
/// artifacts (`{mode}_plan_us.json`) and the log: a figure, not a bound.
fn plan_times(out: &Path, mode: &str, r: &serde_json::Value) {
    let rows: Vec<serde_json::Value> = r["states"]
        .as_array()
        .into_iter()
        .flatten()
        .filter_map(|x| {
            let st = &x["status"];
            let us: f64 = st["planUs"].as_str()?.parse().ok()?;
            Some(serde_json::json!({
                "state": x["name"],
                "method": st["method"],
                "scene": st["scene"],
                "fit": st["fit"],
                "plan_us": us,
            }))
        })
        .collect();
    let line: Vec<String> = rows
        .iter()
        .map(|v| {
            format!(
                "{} {} {}",
                v["state"].as_str().unwrap_or(""),
                v["method"].as_str().unwrap_or(""),
                v["plan_us"]
            )
        })
        .collect();
    eprintln!("{mode}: plan us by state: {}", line.join(", "));
    let _ = std::fs::write(
        out.join(format!("{mode}_plan_us.json")),
        serde_json::to_string_pretty(&rows).unwrap_or_default(),
    );
}
