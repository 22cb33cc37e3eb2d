//! `ssm serve`: builds the browser bundle when it is missing or stale, then serves the page.
//!
//! The bundle (`web/pkg/`, never committed) is: the crate built for `wasm32-unknown-unknown`
//! with the size-optimised `wasm-release` profile (opt-level "s", LTO, one codegen unit), then
//! `wasm-bindgen --target web` at exactly the version in Cargo.lock, dropping the name and
//! producers sections. That meets the size budget (README) without wasm-opt: npm's binaryen,
//! the one that produces loadable modules, is a JS build that took over 5 minutes on this 9 MB
//! module on 2 cores, for about 1 MB more. Missing tools are brought in: the rustup target and
//! the pinned wasm-bindgen-cli (`cargo install`); where that fails the error names the command.
//!
//! The server binds 127.0.0.1 by default and serves only `index.html`, files under `web/`
//! (not `web/node_modules`), the bundle, and at `/paper/` the report of `ssm paper` where it
//! has been written to `paper-out/` (`paper.html` and the files its `paper.json` lists). The
//! bundle's module and script are also written gzipped (level 9) when it is built, and a
//! browser that accepts gzip gets that copy
//! (`Content-Encoding: gzip`): 2.3 MB on the wire for the 7.8 MB module.

use std::net::SocketAddr;
use std::path::{Path, PathBuf};
use std::process::Command;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};

/// The wasm-bindgen version pinned in Cargo.lock.
pub fn locked_wasm_bindgen_version(root: &Path) -> Result<String, String> {
    let lock =
        std::fs::read_to_string(root.join("Cargo.lock")).map_err(|e| format!("Cargo.lock: {e}"))?;
    let mut lines = lock.lines();
    while let Some(l) = lines.next() {
        if l.trim() == "name = \"wasm-bindgen\""
            && let Some(v) = lines.next()
        {
            return v
                .trim()
                .strip_prefix("version = \"")
                .and_then(|v| v.strip_suffix('"'))
                .map(str::to_string)
                .ok_or_else(|| "malformed Cargo.lock".to_string());
        }
    }
    Err("wasm-bindgen is not in Cargo.lock".into())
}

fn run(cmd: &mut Command, what: &str) -> Result<(), String> {
    eprintln!("ssm: {what}");
    let status = cmd
        .status()
        .map_err(|e| format!("could not run {:?}: {e}", cmd.get_program()))?;
    if status.success() {
        Ok(())
    } else {
        Err(format!("{what} failed ({status})"))
    }
}

fn output(cmd: &mut Command) -> Option<String> {
    let out = cmd.output().ok()?;
    out.status
        .success()
        .then(|| String::from_utf8_lossy(&out.stdout).trim().to_string())
}

/// A fingerprint of everything the bundle is built from (paths, sizes, modification times).
fn fingerprint(root: &Path) -> String {
    let mut items = Vec::new();
    let mut stack = vec![root.join("src"), root.join("wgsl")];
    while let Some(dir) = stack.pop() {
        let Ok(entries) = std::fs::read_dir(&dir) else {
            continue;
        };
        for e in entries.flatten() {
            let p = e.path();
            if p.is_dir() {
                stack.push(p);
            } else if let Ok(m) = e.metadata() {
                let t = m
                    .modified()
                    .ok()
                    .and_then(|t| t.duration_since(std::time::UNIX_EPOCH).ok())
                    .map_or(0, |d| d.as_nanos());
                items.push(format!("{}:{}:{t}", p.display(), m.len()));
            }
        }
    }
    for f in ["Cargo.toml", "Cargo.lock"] {
        if let Ok(text) = std::fs::read_to_string(root.join(f)) {
            items.push(format!("{f}:{}", text.len()));
            items.push(text);
        }
    }
    items.sort();
    // FNV-1a: a stamp, not security.
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for b in items.join("\n").bytes() {
        h = (h ^ u64::from(b)).wrapping_mul(0x0100_0000_01b3);
    }
    format!("{h:016x}")
}

/// The cargo command that builds the wasm module. The crate is a plain `rlib` (Cargo.toml), so
/// that no native build links a shared library nobody loads; the module is the `cdylib` asked
/// for here. `.ci/check` runs exactly this command, side by side with the native test build, so
/// that the browser test finds the module built.
pub const WASM_BUILD: [&str; 8] = [
    "rustc",
    "--lib",
    "--crate-type",
    "cdylib",
    "--target",
    "wasm32-unknown-unknown",
    "--profile",
    "wasm-release",
];

/// The bundle directory.
pub fn bundle_dir(root: &Path) -> PathBuf {
    root.join("web").join("pkg")
}

/// Builds the bundle unless it is up to date. Returns the bundle directory.
pub fn ensure_bundle(root: &Path, force: bool) -> Result<PathBuf, String> {
    let out = bundle_dir(root);
    let stamp_path = out.join(".ssm-stamp");
    let stamp = fingerprint(root);
    let fresh = std::fs::read_to_string(&stamp_path).is_ok_and(|s| s.trim() == stamp)
        && out.join("ssm_bg.wasm").exists()
        && out.join("ssm.js").exists()
        && COMPRESSED
            .iter()
            .all(|n| out.join(format!("{n}.gz")).exists());
    if fresh && !force {
        return Ok(out);
    }
    let mut step = Steps::new();

    // 1. The wasm target.
    step.next("checking the wasm32 target");
    let targets =
        output(Command::new("rustup").args(["target", "list", "--installed"])).unwrap_or_default();
    if !targets
        .lines()
        .any(|l| l.trim() == "wasm32-unknown-unknown")
    {
        run(
            Command::new("rustup").args(["target", "add", "wasm32-unknown-unknown"]),
            "installing the wasm32 target (rustup target add wasm32-unknown-unknown)",
        )?;
    }
    // 2. The module.
    step.next("the wasm module (cargo shows its own progress)");
    let cargo = std::env::var("CARGO").unwrap_or_else(|_| "cargo".into());
    run(
        Command::new(&cargo).current_dir(root).args(WASM_BUILD),
        &format!("building the wasm module (cargo {})", WASM_BUILD.join(" ")),
    )?;
    let target_dir =
        std::env::var_os("CARGO_TARGET_DIR").map_or_else(|| root.join("target"), PathBuf::from);
    let wasm = target_dir
        .join("wasm32-unknown-unknown")
        .join("wasm-release")
        .join("ssm.wasm");
    // 3. wasm-bindgen at exactly the locked version.
    step.next("the JS bindings");
    let want = locked_wasm_bindgen_version(root)?;
    let have = output(Command::new("wasm-bindgen").arg("--version")).unwrap_or_default();
    if !have.ends_with(&want) {
        run(
            Command::new(&cargo).args(["install", "wasm-bindgen-cli", "--version", &want]),
            &format!(
                "installing wasm-bindgen-cli {want} (cargo install wasm-bindgen-cli --version {want})"
            ),
        )?;
    }
    std::fs::create_dir_all(&out).map_err(|e| format!("{}: {e}", out.display()))?;
    run(
        Command::new("wasm-bindgen")
            .args(["--target", "web", "--no-typescript", "--out-name", "ssm"])
            .args([
                "--remove-name-section",
                "--remove-producers-section",
                "--out-dir",
            ])
            .arg(&out)
            .arg(&wasm),
        "generating the JS bindings (wasm-bindgen)",
    )?;
    let bg = out.join("ssm_bg.wasm");
    step.next("compressing the bundle (gzip level 9)");
    compress_bundle(&out)?;
    std::fs::write(&stamp_path, &stamp).map_err(|e| e.to_string())?;
    if let Ok(m) = std::fs::metadata(&bg) {
        eprintln!(
            "ssm: bundle ready ({:.2} MB wasm) after {}",
            m.len() as f64 / 1e6,
            super::progress::duration_text(step.start.elapsed())
        );
    }
    Ok(out)
}

/// The bundle build's steps, one line each on stderr with the count and the time so far (the
/// module's step, minutes long, shows cargo's own progress bar under it on a terminal).
struct Steps {
    start: std::time::Instant,
    done: usize,
}

impl Steps {
    const TOTAL: usize = 4;

    fn new() -> Self {
        Self {
            start: std::time::Instant::now(),
            done: 0,
        }
    }

    fn next(&mut self, what: &str) {
        self.done += 1;
        eprintln!(
            "ssm: bundle step {}/{} ({} elapsed): {what}",
            self.done,
            Self::TOTAL,
            super::progress::duration_text(self.start.elapsed())
        );
    }
}

/// The files of the bundle written gzipped beside themselves (`NAME.gz`).
pub const COMPRESSED: [&str; 2] = ["ssm_bg.wasm", "ssm.js"];

/// Writes `NAME.gz` (gzip, level 9) beside each of the bundle's [`COMPRESSED`] files in `dir`.
pub fn compress_bundle(dir: &Path) -> Result<(), String> {
    use std::io::Write;
    for name in COMPRESSED {
        let path = dir.join(name);
        let bytes = std::fs::read(&path).map_err(|e| format!("{}: {e}", path.display()))?;
        let mut gz = flate2::write::GzEncoder::new(Vec::new(), flate2::Compression::best());
        gz.write_all(&bytes)
            .and_then(|()| gz.finish())
            .and_then(|data| std::fs::write(dir.join(format!("{name}.gz")), data))
            .map_err(|e| format!("compressing {}: {e}", path.display()))?;
    }
    Ok(())
}

/// The gzipped copy to send for `file` when the request accepts gzip: `FILE.gz`, where it
/// exists and is not older than the file.
fn gzipped(file: &Path, accept_encoding: Option<&str>) -> Option<PathBuf> {
    let accepts = accept_encoding.is_some_and(|a| {
        a.split(',').any(|e| {
            let mut parts = e.split(';');
            let name = parts.next().unwrap_or("").trim();
            // "gzip;q=0" refuses it.
            let refused = parts.any(|p| p.trim().replace(' ', "") == "q=0");
            name.eq_ignore_ascii_case("gzip") && !refused
        })
    });
    let name = file.file_name()?.to_str()?;
    if !accepts || !COMPRESSED.contains(&name) {
        return None;
    }
    let gz = file.with_file_name(format!("{name}.gz"));
    let modified = |p: &Path| std::fs::metadata(p).and_then(|m| m.modified()).ok();
    (modified(&gz)? >= modified(file)?).then_some(gz)
}

/// Maps a request path to a file, or `None` when it is not one of the served files.
pub fn resolve(root: &Path, url: &str) -> Option<PathBuf> {
    let path = url.split(['?', '#']).next().unwrap_or("/");
    if path
        .split('/')
        .any(|seg| seg == ".." || seg.starts_with('.') && !seg.is_empty())
    {
        return None;
    }
    let rel = path.trim_start_matches('/');
    let file = if rel.is_empty() || rel == "index.html" {
        root.join("index.html")
    } else if let Some(rest) = rel.strip_prefix("pkg/") {
        bundle_dir(root).join(rest)
    } else if rel == "paper" || rel.starts_with("paper/") {
        // The report of `ssm paper` (its default output directory): only the files it lists.
        return super::paper::served_file(&root.join(super::paper::DEFAULT_OUT), &rel[5..]);
    } else if let Some(rest) = rel.strip_prefix("web/") {
        if rest.starts_with("node_modules") || rest.starts_with("pkg") {
            return None;
        }
        root.join("web").join(rest)
    } else {
        return None;
    };
    file.is_file().then_some(file)
}

fn content_type(p: &Path) -> &'static str {
    match p.extension().and_then(|e| e.to_str()) {
        Some("html") => "text/html; charset=utf-8",
        Some("js" | "mjs") => "text/javascript; charset=utf-8",
        Some("wasm") => "application/wasm",
        Some("css") => "text/css; charset=utf-8",
        Some("json") => "application/json",
        Some("png") => "image/png",
        _ => "application/octet-stream",
    }
}

/// A running server; dropping it does not stop it, [`Server::stop`] does.
pub struct Server {
    /// The bound address.
    pub addr: SocketAddr,
    stop: Arc<AtomicBool>,
    thread: Option<std::thread::JoinHandle<()>>,
}

impl Server {
    /// Stops the server and waits for its thread.
    pub fn stop(mut self) {
        self.stop.store(true, Ordering::Release);
        if let Some(t) = self.thread.take() {
            let _ = t.join();
        }
    }
}

/// Starts serving `root` on `host:port` (port 0: any free port) in a background thread.
pub fn spawn(root: &Path, host: &str, port: u16) -> Result<Server, String> {
    let server = tiny_http::Server::http((host, port))
        .map_err(|e| format!("cannot listen on {host}:{port}: {e}"))?;
    let addr = server
        .server_addr()
        .to_ip()
        .ok_or_else(|| "not an IP listener".to_string())?;
    let stop = Arc::new(AtomicBool::new(false));
    let root = root.to_path_buf();
    let flag = stop.clone();
    let thread = std::thread::spawn(move || {
        while !flag.load(Ordering::Acquire) {
            let Ok(Some(req)) = server.recv_timeout(std::time::Duration::from_millis(100)) else {
                continue;
            };
            let response = if *req.method() != tiny_http::Method::Get
                && *req.method() != tiny_http::Method::Head
            {
                tiny_http::Response::from_string("method not allowed")
                    .with_status_code(405)
                    .boxed()
            } else if let Some(file) = resolve(&root, req.url()) {
                let accept = req
                    .headers()
                    .iter()
                    .find(|h| h.field.equiv("Accept-Encoding"))
                    .map(|h| h.value.as_str().to_string());
                file_response(&file, accept.as_deref())
            } else {
                tiny_http::Response::from_string("not found")
                    .with_status_code(404)
                    .boxed()
            };
            let _ = req.respond(response);
        }
    });
    Ok(Server {
        addr,
        stop,
        thread: Some(thread),
    })
}

/// The response for a served file: its bytes (or their gzipped copy, where the request accepts
/// it) with its content type.
fn file_response(file: &Path, accept_encoding: Option<&str>) -> tiny_http::ResponseBox {
    let gz = gzipped(file, accept_encoding);
    let Ok(bytes) = std::fs::read(gz.as_deref().unwrap_or(file)) else {
        return tiny_http::Response::from_string("not found")
            .with_status_code(404)
            .boxed();
    };
    let header = |k: &str, v: &str| tiny_http::Header::from_bytes(k.as_bytes(), v.as_bytes()).ok();
    let mut r = tiny_http::Response::from_data(bytes);
    let mut headers = vec![
        header("Content-Type", content_type(file)),
        header("Cache-Control", "no-cache"),
        header("Vary", "Accept-Encoding"),
    ];
    if gz.is_some() {
        headers.push(header("Content-Encoding", "gzip"));
    }
    for h in headers.into_iter().flatten() {
        r.add_header(h);
    }
    r.boxed()
}

/// `ssm serve`: build if needed, then serve until killed.
pub fn serve(root: &Path, host: &str, port: u16, rebuild: bool) -> Result<String, String> {
    ensure_bundle(root, rebuild)?;
    let server = spawn(root, host, port)?;
    println!("ssm: serving http://{}/", server.addr);
    if let Some(t) = server.thread {
        let _ = t.join();
    }
    Ok(String::new())
}

/// The repository root: the directory with Cargo.toml and index.html, from the build or cwd.
pub fn repo_root() -> PathBuf {
    let built = PathBuf::from(env!("CARGO_MANIFEST_DIR"));
    if built.join("index.html").exists() {
        return built;
    }
    std::env::current_dir().unwrap_or(built)
}
