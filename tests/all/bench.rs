//! `ssm bench --quick`: runs end to end (lavapipe in CI) and writes the report it promises.

use std::process::Command;

/// Runs `ssm bench ARGS --out OUT`; its stderr, or `None` when it skipped for want of a GPU
/// adapter.
fn bench_stderr(args: &[&str], out: &std::path::Path, test: &str) -> Option<String> {
    let run = Command::new(env!("CARGO_BIN_EXE_ssm"))
        .arg("bench")
        .args(args)
        .arg("--out")
        .arg(out)
        .output()
        .expect("run ssm bench");
    let stderr = String::from_utf8_lossy(&run.stderr);
    if !run.status.success() && stderr.contains("no GPU adapter") {
        crate::common::skip(test, &stderr);
        return None;
    }
    assert!(run.status.success(), "{stderr}");
    Some(stderr.into_owned())
}

/// Progress where stderr is not a terminal (here a pipe, as in a CI log): plain lines with
/// the counts, the elapsed time and the time left, the first at the start and the last at the
/// end; nothing with `--quiet`.
fn progress_lines(stderr: &str, task: &str, total: usize) {
    let lines: Vec<&str> = stderr
        .lines()
        .filter(|l| l.starts_with(&format!("{task}: ")))
        .collect();
    assert!(lines.len() >= 2, "progress lines: {stderr}");
    assert!(
        lines[0].starts_with(&format!("{task}: 0/{total} (0%), ")),
        "{}",
        lines[0]
    );
    assert!(lines[0].contains("time left unknown yet"), "{}", lines[0]);
    let last = lines[lines.len() - 1];
    assert!(
        last.starts_with(&format!("{task}: {total}/{total} (100%), ")) && last.ends_with(": done"),
        "{last}"
    );
    assert!(last.contains(" elapsed, about "), "{last}");
}

#[test]
fn quick_bench_writes_json_markdown_and_plots() {
    let out = std::env::temp_dir().join(format!("ssm-bench-test-{}", std::process::id()));
    let Some(stderr) = bench_stderr(&["--quick"], &out, "quick_bench") else {
        return;
    };
    let json = std::fs::read_to_string(out.join("bench.json")).expect("bench.json");
    let records: Vec<serde_json::Value> = serde_json::from_str(&json).expect("an array");
    progress_lines(&stderr, "bench", records.len());
    assert!(records.len() >= 30, "{} records", records.len());
    check_record_fields(&records);
    for r in &records {
        check_record_figures(r);
    }
    let md = std::fs::read_to_string(out.join("bench.md")).expect("bench.md");
    assert!(
        md.contains("## Headline") && md.contains("## Stability") && md.contains("ranked by max m")
    );
    check_headline(&md, &records);
    storage_agrees(&md, &records);
    rankings_agree(&md, &records);
    plots_agree(&out, &records);
    pages_agree(&md, &records);
    frame_cost_is_reported(&md, &records);
    assert!(
        md.contains(&format!(
            "Coverage (ground truth): in {0} of {0} configurations",
            records.len()
        )),
        "{md}"
    );
    assert!(
        md.contains("Held in every case"),
        "a stiff case did not hold:\n{md}"
    );
    check_plot_images(&out);
    let _ = std::fs::remove_dir_all(&out);
}

/// The paged records (virtual shadow maps, SSM with pages): every tile that asked got a page,
/// the pages fit the pool, few pixels take the fallback map, VSM's max m is at most its level
/// scale s (the closed form: a level of texel 2^L gives view depth z m = 2^L / (w z), at most s
/// for the level its depth selects), and bench.md's pages section has a row for each; in
/// every cell, the best paged plan needs less storage than the best plan of rectangles.
/// bench.md's frame cost section: a row per cell of the sweep with a finite fit, and the
/// median draw cost beside the setting's default.
fn frame_cost_is_reported(md: &str, records: &[serde_json::Value]) {
    let at = md
        .find("## Frame cost of a subdivision")
        .unwrap_or_else(|| panic!("no frame cost section: {md}"));
    let section = &md[at..md[at..].find("\n## ").map_or(md.len(), |e| at + e + 1)];
    let mut cells: Vec<String> = records
        .iter()
        .map(|r| {
            format!(
                "| {} {} deg, atlas {} |",
                r["scene"].as_str().unwrap_or(""),
                r["light_view_angle_deg"],
                r["atlas"]
            )
        })
        .collect();
    cells.sort();
    cells.dedup();
    for c in &cells {
        let c = c.replace(".0 deg", " deg");
        let row = section
            .lines()
            .find(|l| l.starts_with(&c))
            .unwrap_or_else(|| panic!("no row {c}: {section}"));
        let f: f64 = row
            .split(" | ")
            .nth(2)
            .and_then(|v| v.trim().parse().ok())
            .expect("F");
        assert!(f.is_finite() && f > 0.0, "{row}");
    }
    let median = section
        .split("Median c over the cells: ")
        .nth(1)
        .and_then(|t| t.split(';').next())
        .and_then(|t| t.trim().parse::<f64>().ok())
        .expect("the median");
    assert!(median.is_finite(), "{section}");
}

fn pages_agree(md: &str, records: &[serde_json::Value]) {
    assert!(
        md.contains("## Pages: texels only where pixels need them"),
        "{md}"
    );
    let paged: Vec<&serde_json::Value> = records
        .iter()
        .filter(|r| r.get("pages").is_some())
        .collect();
    assert!(paged.len() >= 12, "{} paged records", paged.len());
    let num = |v: &serde_json::Value| v.as_f64().expect("a number");
    for r in &paged {
        let p = &r["pages"];
        assert_eq!(p["dropped"].as_u64(), Some(0), "{r}");
        assert!(
            num(&p["pool_use"]) <= 1.0 && num(&p["pool_use"]) > 0.2,
            "{r}"
        );
        assert!(num(&p["fallback_share"]) < 0.01, "{r}");
        assert!(p["pages"].as_u64().expect("pages") > 10, "{r}");
        // Every paged frame ran the sample reduction and the marking pass, timed apart.
        assert!(
            num(&r["samples_ms"]) > 0.0 && num(&r["marks_ms"]) > 0.0,
            "{r}"
        );
        if r["method"] == "vsm" {
            let s = num(&p["vsm_scale"]);
            assert!(num(&r["max_m"]) <= s * 1.01, "max m above s {s}: {r}");
        }
    }
    // A plan of rectangles marks no pages; fitted to the samples, it reduces them.
    for r in records.iter().filter(|r| r.get("pages").is_none()) {
        assert!(r["marks_ms"].is_null(), "{r}");
        assert_eq!(r["samples_ms"].is_number(), r["fit"] == "samples", "{r}");
    }
    let rows = md
        .lines()
        .filter(|l| l.starts_with("| ") && (l.contains(" page=") || l.contains(" pages grid=")))
        .count();
    // The pages section's rows, and the rankings' (one row per record there too).
    assert!(
        rows >= paged.len(),
        "{rows} rows for {} paged records",
        paged.len()
    );
    for angle in [5.0, 45.0, 90.0] {
        for scene in ["city", "forest"] {
            let cell = |paged: bool| {
                records
                    .iter()
                    .filter(|r| {
                        r["scene"] == scene
                            && r["light_view_angle_deg"].as_f64() == Some(angle)
                            && r.get("pages").is_some() == paged
                    })
                    .map(|r| num(&r["storage"]))
                    .fold(f64::INFINITY, f64::min)
            };
            assert!(
                cell(true) < cell(false),
                "{scene} {angle}: paged {} against {}",
                cell(true),
                cell(false)
            );
        }
    }
}

/// Every record of bench.json has every field, and only the parameters a method may lack are
/// null.
fn check_record_fields(records: &[serde_json::Value]) {
    for f in [
        "scene",
        "method",
        "k",
        "xi",
        "atlas",
        "light_view_angle_deg",
        "max_m",
        "mean_m",
        "p95_m",
        "p99_m",
        "frac_m_gt_1",
        "predicted_max_m",
        "max_m_paper",
        "mean_m_paper",
        "p95_m_paper",
        "p99_m_paper",
        "frac_m_gt_1_paper",
        "predicted_max_m_paper",
        "kept_k",
        "uniform_fallback",
        "default",
        "lambda",
        "tsm_focus",
        "misclassified",
        "shadowed",
        "uncovered",
        "shadow_ms",
        "main_ms",
        "frame_ms",
        "plan_us",
        "subdivisions",
        "overdraw",
        "pixels",
        "storage",
        "storage_p99",
        "storage_paper",
    ] {
        assert!(
            records.iter().all(|r| r.get(f).is_some()),
            "field {f} missing"
        );
        // Null only where a method has no such parameter (checked below for k and xi); every
        // figure is a number on lavapipe (which has timestamps).
        if !["k", "xi", "lambda", "tsm_focus"].contains(&f) {
            for r in records {
                assert!(!r[f].is_null(), "{f} is null: {r}");
            }
        }
    }
}

/// One record's figures: measured against predicted m, the ray-cast truth, the storage
/// factor and its parts, and the paper's per-axis measure.
fn check_record_figures(r: &serde_json::Value) {
    let max = r["max_m"].as_f64().expect("max_m");
    let p95 = r["p95_m"].as_f64().expect("p95");
    let predicted = r["predicted_max_m"].as_f64().expect("predicted");
    assert!(max > 0.0 && max.is_finite(), "{r}");
    assert!(p95 <= max * 1.04, "{r}");
    // The prediction bounds the frustum ("never below the maximum"); the measurement sees
    // only some of it. Slack for rounding only: the GPU evaluates m in f32 from the plan's
    // matrices rounded to f32 (a few ulps, 6e-8 each, grown by the cancellation in
    // `W dX - X dW`); the quick bench's closest pixel is 2e-5 below its prediction.
    assert!(
        max <= predicted * (1.0 + 1e-4),
        "measured above predicted: {r}"
    );
    // Against the ray-cast truth: a renderer that drew no shadows would misclassify every
    // shadowed pixel (`shadowed`); each method gets most of them right.
    let mis = r["misclassified"].as_f64().expect("misclassified");
    let shadowed = r["shadowed"].as_f64().expect("shadowed");
    assert!(shadowed > 0.02, "the scenes have shadows: {r}");
    assert!(
        mis < 0.3 * shadowed,
        "misclassified {mis} of {shadowed} in shadow: {r}"
    );
    // The storage factor: the pixels that looked the map up are some of the image's
    // 256 x 192, and S from p99 m is at most S from max m.
    let pixels = r["pixels"].as_f64().expect("pixels");
    assert!(pixels > 1000.0 && pixels <= 256.0 * 192.0, "{r}");
    let atlas = r["atlas"].as_f64().expect("atlas");
    let s = r["storage"].as_f64().expect("storage");
    assert!(
        (s - max * max * atlas * atlas / pixels).abs() <= 1e-9 * s,
        "{r}"
    );
    assert!(
        r["storage_p99"].as_f64().expect("S p99") <= s * (1.0 + 1e-12),
        "{r}"
    );
    // Its two parts, summed on the CPU over the measurement target's pixels, multiply to
    // the S of the GPU's maximum and count.
    let parts = r["storage_unseen"].as_f64().expect("unseen")
        * r["storage_spread"].as_f64().expect("spread");
    assert!(
        (parts - s).abs() <= 0.02 * s,
        "unseen x spread {parts} against S {s}: {r}"
    );
    // Every drawn pixel's ray-cast surface point is one the plan shadows.
    assert_eq!(r["uncovered"].as_f64(), Some(0.0), "{r}");
    // The largest extent is never below the per-axis width (same pixels, f32 rounding).
    let paper = r["max_m_paper"].as_f64().expect("paper");
    assert!(paper > 0.0 && max >= paper * (1.0 - 1e-5), "{r}");
    assert!(
        predicted >= r["predicted_max_m_paper"].as_f64().expect("pp") * (1.0 - 1e-9),
        "{r}"
    );
    // Single-map methods have no k: null, never a made-up number.
    if r["method"] == "uniform" || r["method"] == "tsm" {
        assert!(r["k"].is_null() && r["xi"].is_null());
    }
}

/// The headline agrees with bench.json: per cell, SSM's default against the best of every
/// other method (uniform and cascades included) and against its own best of rectangles, SSM
/// with pages at the default's settings against the same best other and its best paged
/// setting, and every method has its default.
fn check_headline(md: &str, records: &[serde_json::Value]) {
    let mut cells = 0;
    for angle in [5.0, 45.0, 90.0] {
        for scene in ["city", "forest"] {
            let cell: Vec<&serde_json::Value> = records
                .iter()
                .filter(|r| {
                    r["scene"] == scene && r["light_view_angle_deg"].as_f64() == Some(angle)
                })
                .collect();
            for m in ["uniform", "lispsm", "tsm", "cascades", "zpw", "ssm", "vsm"] {
                assert_eq!(
                    cell.iter()
                        .filter(|r| r["method"] == m && r["default"] == true)
                        .count(),
                    1,
                    "{scene} {angle}: one default {m}"
                );
            }
            let max = |r: &&serde_json::Value| r["max_m"].as_f64().expect("max");
            let ssm_default = cell
                .iter()
                .filter(|r| r["method"] == "ssm" && r["default"] == true)
                .map(max)
                .fold(f64::INFINITY, f64::min);
            let best_other = cell
                .iter()
                .filter(|r| r["method"] != "ssm")
                .map(max)
                .fold(f64::INFINITY, f64::min);
            // SSM's default against its own best of the same kind: its rectangles (a paged
            // record counted as "ssm best" made the default look 2x to 3x off its best).
            let ssm_best = cell
                .iter()
                .filter(|r| r["method"] == "ssm" && !r["pages"].is_object())
                .map(max)
                .fold(f64::INFINITY, f64::min);
            let row = format!(
                "| {scene} | {angle} | 1024 | {ssm_default:.3} ({}) | {ssm_best:.3} (",
                cell.iter()
                    .find(|r| r["method"] == "ssm" && r["default"] == true)
                    .and_then(|r| r["subdivisions"].as_u64())
                    .expect("subdivisions")
            );
            let line = md
                .lines()
                .find(|l| l.starts_with(&row))
                .unwrap_or_else(|| panic!("no headline row {row}\n{md}"));
            // The row's columns: scene, angle, atlas, SSM's default, its best, the best other,
            // the two ratios, default / best, then the paged default, the best paged, the paged
            // default's ratio and paged default / best.
            let cols: Vec<&str> = line.split('|').map(str::trim).collect();
            assert_eq!(cols.len(), 15, "{line}");
            assert_eq!(cols[9], format!("{:.3}", ssm_default / ssm_best), "{line}");
            // The paged default, one per cell: the defaults with pages switched on.
            let paged_default: Vec<f64> = cell
                .iter()
                .filter(|r| r["method"] == "ssm" && r["default_paged"] == true)
                .map(max)
                .collect();
            assert_eq!(paged_default.len(), 1, "{scene} {angle}: one paged default");
            assert!(
                cell.iter()
                    .filter(|r| r["default_paged"] == true)
                    .all(|r| r["pages"].is_object() && r["k"] == 8 && r["default"] == false),
                "{scene} {angle}: the paged default is SSM's default with pages"
            );
            let paged_best = cell
                .iter()
                .filter(|r| r["method"] == "ssm" && r["pages"].is_object())
                .map(max)
                .fold(f64::INFINITY, f64::min);
            assert_eq!(cols[10], format!("{:.3}", paged_default[0]), "{line}");
            assert!(
                cols[11].starts_with(&format!("{paged_best:.3} (")),
                "{line}"
            );
            assert_eq!(
                cols[12],
                format!("{:.2}x", best_other / paged_default[0]),
                "{line}"
            );
            assert_eq!(
                cols[13],
                format!("{:.3}", paged_default[0] / paged_best),
                "{line}"
            );
            assert!(
                line.contains(&format!("| {best_other:.3} (")),
                "best other {best_other:.3} not in {line}"
            );
            assert!(
                line.contains(&format!("| {:.2}x (", best_other / ssm_default)),
                "{line}"
            );
            cells += 1;
        }
    }
    assert_eq!(cells, 6);
}

/// The five plots are written, at least 600 pixels wide, each with every method's points.
fn check_plot_images(out: &std::path::Path) {
    for png in [
        "error_vs_time",
        "storage_vs_time",
        "max_m_vs_angle",
        "measured_vs_predicted",
        "misclassified_vs_max_m",
    ] {
        let img = image::open(out.join(format!("{png}.png")))
            .expect(png)
            .to_rgba8();
        assert!(img.width() >= 600);
        plot_has_every_method(png, &img);
    }
}

/// Each method's points are drawn: its colour (the plots' palette, `src/platform/bench/plots.rs`,
/// in `Method::ALL` order) covers more pixels than its legend marker alone (a disc of radius 4,
/// about 50 pixels): more than 100 pixels, twice the marker.
fn plot_has_every_method(name: &str, img: &image::RgbaImage) {
    let palette = [
        ("uniform", [220, 60, 50]),
        ("lispsm", [50, 120, 220]),
        ("tsm", [60, 170, 70]),
        ("cascades", [230, 160, 30]),
        ("ssm", [150, 80, 200]),
        ("zpw", [40, 180, 180]),
        ("vsm", [230, 90, 170]),
    ];
    for (method, rgb) in palette {
        let n = img.pixels().filter(|p| p.0[..3] == rgb).count();
        eprintln!("{name}: {method} {n} pixels");
        assert!(
            n > 100,
            "{name}: {method}'s points are not drawn ({n} pixels)"
        );
    }
}

/// bench.md's storage section names, for every cell, the lowest S of bench.json's records.
fn storage_agrees(md: &str, records: &[serde_json::Value]) {
    assert!(md.contains("## Storage factor against its limit"), "{md}");
    let line = md
        .lines()
        .find(|l| l.starts_with("Lowest S of each cell: "))
        .expect("the lowest S line");
    for angle in [5.0, 45.0, 90.0] {
        for scene in ["city", "forest"] {
            let lowest = records
                .iter()
                .filter(|r| {
                    r["scene"] == scene && r["light_view_angle_deg"].as_f64() == Some(angle)
                })
                .map(|r| r["storage"].as_f64().expect("storage"))
                .fold(f64::INFINITY, f64::min);
            let part = line
                .split("; ")
                .find(|p| {
                    p.trim_start_matches("Lowest S of each cell: ")
                        .starts_with(&format!("{scene} {angle} deg: "))
                })
                .unwrap_or_else(|| panic!("{scene} {angle} in {line}"));
            assert!(
                part.trim_end_matches('.')
                    .ends_with(&format!(" at {lowest:.2}")),
                "{part}: lowest {lowest}"
            );
        }
    }
}

/// Every "ranked by max m" table of bench.md lists its cell's records of bench.json, in order
/// of max m.
fn rankings_agree(md: &str, records: &[serde_json::Value]) {
    let mut tables = 0;
    let mut lines = md.lines().peekable();
    while let Some(line) = lines.next() {
        let Some(title) = line.strip_prefix("### ") else {
            continue;
        };
        // "### city, light-view angle 5 deg, atlas 1024"
        let (scene, rest) = title
            .split_once(", light-view angle ")
            .expect("a cell title");
        let (angle, atlas) = rest.split_once(" deg, atlas ").expect("angle and atlas");
        let (angle, atlas): (f64, u64) =
            (angle.parse().expect("angle"), atlas.parse().expect("atlas"));
        let mut expected: Vec<f64> = records
            .iter()
            .filter(|r| {
                r["scene"] == scene
                    && r["light_view_angle_deg"].as_f64() == Some(angle)
                    && r["atlas"].as_u64() == Some(atlas)
            })
            .map(|r| r["max_m"].as_f64().expect("max m"))
            .collect();
        expected.sort_by(f64::total_cmp);
        let rows: Vec<String> = lines
            .by_ref()
            .skip_while(|l| !l.starts_with("| method"))
            .skip(2)
            .take_while(|l| l.starts_with("| "))
            .map(|l| {
                l.split('|')
                    .nth(2)
                    .expect("max m column")
                    .trim()
                    .to_string()
            })
            .collect();
        let expected: Vec<String> = expected.iter().map(|m| format!("{m:.3}")).collect();
        assert_eq!(rows, expected, "{title}");
        tables += 1;
    }
    assert!(tables >= 6, "{tables} ranking tables");
}

/// plots.json (what each plot drew) agrees with bench.json: one series per method swept, and
/// the points each should have.
fn plots_agree(out: &std::path::Path, records: &[serde_json::Value]) {
    let text = std::fs::read_to_string(out.join("plots.json")).expect("plots.json");
    let plots: Vec<serde_json::Value> = serde_json::from_str(&text).expect("an array");
    assert_eq!(plots.len(), 5);
    let methods = ["uniform", "lispsm", "tsm", "cascades", "zpw", "ssm", "vsm"];
    let count = |f: &dyn Fn(&serde_json::Value) -> bool| records.iter().filter(|r| f(r)).count();
    let atlases: Vec<u64> = records.iter().filter_map(|r| r["atlas"].as_u64()).collect();
    let max_atlas = atlases.iter().copied().max().expect("an atlas");
    let plot_atlas = if atlases.contains(&1024) {
        1024
    } else {
        max_atlas
    };
    let distinct = |f: &dyn Fn(&serde_json::Value) -> bool, key: &str| {
        let mut v: Vec<String> = records
            .iter()
            .filter(|r| f(r))
            .map(|r| r[key].to_string())
            .collect();
        v.sort();
        v.dedup();
        v.len()
    };
    for plot in &plots {
        let file = plot["file"].as_str().expect("file");
        assert!(out.join(file).exists(), "{file}");
        let series: Vec<(String, u64)> = plot["series"]
            .as_array()
            .expect("series")
            .iter()
            .map(|s| {
                (
                    s[0].as_str().expect("name").to_string(),
                    s[1].as_u64().expect("points"),
                )
            })
            .collect();
        let names: Vec<&str> = series.iter().map(|(n, _)| n.as_str()).collect();
        let timed = file == "error_vs_time.png" || file == "storage_vs_time.png";
        if timed {
            // SSM's pages a series of their own beside its rectangles (the quick sweep has them).
            let mut kinds = methods.to_vec();
            kinds.insert(6, "ssm, pages");
            assert_eq!(
                names, kinds,
                "{file}: one series per method and SSM's pages"
            );
        } else {
            assert_eq!(names, methods, "{file}: one series per method");
        }
        for (m, points) in &series {
            let expected = match file {
                "error_vs_time.png" | "storage_vs_time.png" => count(&|r| {
                    let paged = r["pages"].is_object() && r["method"] != "vsm";
                    let (method, of_pages) = match m.strip_suffix(", pages") {
                        Some(method) => (method, true),
                        None => (m.as_str(), false),
                    };
                    r["method"] == method && paged == of_pages && r["atlas"] == plot_atlas
                }),
                "max_m_vs_angle.png" => distinct(
                    &|r| r["method"] == *m && r["atlas"] == max_atlas,
                    "light_view_angle_deg",
                ),
                _ => count(&|r| r["method"] == *m),
            };
            assert_eq!(*points as usize, expected, "{file}: {m}");
        }
        if timed {
            let at = |r: &serde_json::Value| r["atlas"] == plot_atlas;
            let panels = distinct(&at, "scene") * distinct(&at, "light_view_angle_deg");
            assert_eq!(plot["panels"].as_u64(), Some(panels as u64), "{file}");
        }
    }
}

/// Refitted every frame to the frame before's pixels, a method is no coarser than its
/// stable mode on the same path (issue 31's point 6). A moving camera's plan once split the
/// scene bounds' depth range instead of the samples' (its fallback map's range): the city
/// camera path's cascades measured a mean max m of 46 against 12.4 stable, zpw 46 against
/// 6.7. SSM's refitted run is 0.8% above its stable one there (1.20 against 1.19: the
/// fallback map's pixels), hence the 10%.
fn refitted_runs_are_no_coarser_than_stable_ones(records: &[serde_json::Value]) {
    let num = |r: &serde_json::Value, f: &str| r[f].as_f64().unwrap_or(f64::NAN);
    // SSM with pages on the camera paths: drawn with pages from the fourth frame on, and its
    // pages' pixels (the fallback map's left out) finer than stable SSM's. (With the fallback
    // map's pixels it is not always: a moving camera's pixels that cross into tiles without a
    // page take the fallback map; bench.md says so.)
    for r in records
        .iter()
        .filter(|r| r["variant"] == "pages" && r["path"] == "camera")
    {
        let stable = records
            .iter()
            .find(|s| {
                s["stable"] == true
                    && s["variant"] == "default"
                    && ["scene", "path", "method", "light_view_angle_deg"]
                        .iter()
                        .all(|f| s[*f] == r[*f])
            })
            .unwrap_or_else(|| panic!("no stable run beside {r}"));
        assert!(num(r, "paged_frames") >= num(r, "frames") - 3.0, "{r}");
        assert!(
            num(r, "max_m_fitted_mean") < num(stable, "max_m_mean"),
            "paged SSM's pages coarser than stable SSM: {r} against {stable}"
        );
    }
    // (Virtual shadow maps have no stable mode of their own: their pages are snapped to the
    // world. SSM with pages is held to stable SSM below, without its fallback map's pixels.)
    for r in records.iter().filter(|r| {
        r["stable"] == false
            && r["method"] != "vsm"
            && !r["variant"].as_str().unwrap_or("").starts_with("pages")
    }) {
        let stable = records
            .iter()
            .find(|s| {
                s["stable"] == true
                    && s["variant"] == "default"
                    && ["scene", "path", "method", "light_view_angle_deg"]
                        .iter()
                        .all(|f| s[*f] == r[*f])
            })
            .unwrap_or_else(|| panic!("no stable run beside {r}"));
        assert!(
            num(r, "max_m_mean") <= 1.1 * num(stable, "max_m_mean"),
            "refitted coarser than stable: {} {} {}: {:.3} against {:.3}",
            r["scene"],
            r["path"],
            r["method"],
            num(r, "max_m_mean"),
            num(stable, "max_m_mean")
        );
        assert!(
            num(r, "max_m_fitted_mean") <= num(r, "max_m_mean") + 1e-12,
            "{r}"
        );
    }
}

/// The paged runs along the paths: every frame paged (from the marks of the frame before,
/// the frames before the path included), the texel changes a share, and a page cache keeps
/// most of virtual shadow maps' pages along the camera paths (their levels are snapped to
/// whole pages of a world-fixed grid, so a page's map into its texels stays while the camera
/// moves; seen failing with the snapping left out: 0% kept). Each paged run's twin with the
/// page cache draws the same pixels (the same max m and flips) and, for virtual shadow maps on
/// the camera paths, fewer than half the pages.
fn pages_in_motion(records: &[serde_json::Value]) {
    let num = |r: &serde_json::Value, f: &str| r[f].as_f64().unwrap_or(f64::NAN);
    let paged: Vec<_> = records
        .iter()
        .filter(|r| {
            r["method"] == "vsm" || r["variant"].as_str().unwrap_or("").starts_with("pages")
        })
        .collect();
    assert_eq!(
        paged.len(),
        16,
        "vsm and paged ssm, drawn in full and cached, on two paths and two scenes"
    );
    for r in paged
        .iter()
        .filter(|r| r["variant"] == "cached" || r["variant"] == "pages cached")
    {
        let full = paged
            .iter()
            .find(|o| {
                o["variant"] != r["variant"]
                    && ["scene", "path", "method", "light_view_angle_deg"]
                        .iter()
                        .all(|f| o[*f] == r[*f])
            })
            .unwrap_or_else(|| panic!("no run drawn in full beside {r}"));
        let (a, b) = (num(r, "max_m_mean"), num(full, "max_m_mean"));
        assert!(
            (a - b).abs() <= 0.01 * b,
            "cached {a} against in full {b}: {r}"
        );
        let (a, b) = (num(r, "flip_mean"), num(full, "flip_mean"));
        assert!(
            (a - b).abs() <= 5e-4,
            "cached flips {a} against in full {b}: {r}"
        );
        assert!(
            num(r, "pages_drawn_mean") <= num(full, "pages_drawn_mean"),
            "{r}"
        );
        if r["method"] == "vsm" && r["path"] == "camera" {
            assert!(
                num(r, "pages_drawn_mean") < 0.5 * num(r, "pages_mean"),
                "the cache drew most of vsm's pages: {r}"
            );
        }
    }
    for r in records {
        assert!((0.0..=1.0).contains(&num(r, "texel_change_mean")), "{r}");
    }
    for r in paged {
        assert_eq!(num(r, "paged_frames"), num(r, "frames"), "{r}");
        let kept = num(r, "pages_kept_mean");
        assert!((0.0..=1.0).contains(&kept), "{r}");
        if r["method"] == "vsm" && r["path"] == "camera" {
            assert!(kept > 0.5, "a cache keeps {kept} of vsm's pages: {r}");
        }
    }
}

#[test]
fn quick_motion_bench_writes_motion_json_its_section_and_plot() {
    let out = std::env::temp_dir().join(format!("ssm-motion-test-{}", std::process::id()));
    let Some(stderr) = bench_stderr(&["--motion", "--quick"], &out, "quick_motion_bench") else {
        return;
    };
    let json = std::fs::read_to_string(out.join("motion.json")).expect("motion.json");
    let records: Vec<serde_json::Value> = serde_json::from_str(&json).expect("an array");
    progress_lines(&stderr, "bench --motion", records.len());
    // Two scenes, a camera and a light path, six methods each stable or not, virtual shadow
    // maps, and SSM with pages, the paged two each with the page cache too.
    assert_eq!(
        records.len(),
        2 * 2 * (6 * 2 + 2 + 2),
        "{} records",
        records.len()
    );
    for f in [
        "scene",
        "method",
        "k",
        "xi",
        "atlas",
        "stable",
        "path",
        "frames",
        "flip_mean",
        "flip_p99",
        "pcf_delta_mean",
        "max_m_mean",
        "max_m_worst",
        "max_m_fitted_mean",
        "frame_ms",
        "plan_us",
        "plan_us_p90",
        "fit",
        "uncovered_worst",
        "uncovered_frames",
        "fallback_worst",
        "fallback_frames",
        "sample_fitted",
    ] {
        assert!(
            records.iter().all(|r| r.get(f).is_some()),
            "field {f} missing"
        );
    }
    let num = |r: &serde_json::Value, f: &str| r[f].as_f64().unwrap_or(f64::NAN);
    for r in &records {
        let (mean, p99) = (num(r, "flip_mean"), num(r, "flip_p99"));
        assert!((0.0..=1.0).contains(&mean) && p99 >= mean - 1e-12, "{r}");
        assert!(num(r, "max_m_worst") >= num(r, "max_m_mean") - 1e-12, "{r}");
        assert!(num(r, "max_m_mean") > 0.0, "{r}");
        // Every frame planned and timed (a figure, not a bound).
        let (plan, p90) = (num(r, "plan_us"), num(r, "plan_us_p90"));
        assert!(
            plan > 0.0 && p90 >= plan,
            "plan {plan} us, p90 {p90} us: {r}"
        );
        assert!(
            num(r, "seen_mean") > 0.3,
            "most first-frame probes stay seen: {r}"
        );
    }
    // Coverage in motion: every pixel of every frame is covered, by the stable plans (fitted
    // to the visible depth, held) and by the plans fitted to the frame before's pixels (with
    // their fallback map for what the frame before did not see, a small part of a frame).
    for r in &records {
        assert_eq!(num(r, "uncovered_worst"), 0.0, "{r}");
        if r["stable"] == true {
            assert_eq!(r["fit"], "visible", "{r}");
            assert_eq!(num(r, "fallback_worst"), 0.0, "{r}");
        } else {
            // Every frame after the first is fitted to the frame before's pixels (on the light
            // path seen from the turned light).
            assert_eq!(r["fit"], "samples", "{r}");
            // A paged run's path starts after frames at its first camera (whose samples the
            // path's first frame is fitted to).
            let first = if num(r, "warmup_frames") > 0.0 {
                0.0
            } else {
                1.0
            };
            assert_eq!(num(r, "sample_fitted"), num(r, "frames") - first, "{r}");
            assert!(num(r, "fallback_worst") < 0.05, "{r}");
        }
    }
    refitted_runs_are_no_coarser_than_stable_ones(&records);
    pages_in_motion(&records);
    // The standard stable uniform map does not shimmer along a camera path, and holds its
    // range for most frames.
    for r in records
        .iter()
        .filter(|r| r["method"] == "uniform" && r["stable"] == true && r["path"] == "camera")
    {
        assert!(num(r, "flip_mean") < 1e-4, "{r}");
        assert!(num(r, "rebuilds") < num(r, "frames") / 2.0, "{r}");
    }
    let md = std::fs::read_to_string(out.join("bench.md")).expect("bench.md");
    assert!(md.contains(ssm::platform::bench::motion::SECTION), "{md}");
    assert!(md.contains("Stable SSM against stable cascades"), "{md}");
    assert!(md.contains("Coverage in motion: "), "{md}");
    assert!(
        md.contains("](motion.png)"),
        "the section shows the plot: {md}"
    );
    let rows = md
        .lines()
        .filter(|l| l.starts_with("| ") && (l.contains(" camera |") || l.contains(" light |")))
        .count();
    assert_eq!(rows, records.len(), "one table row per record");
    let png = std::fs::read(out.join("motion.png")).expect("motion.png");
    assert!(png.starts_with(b"\x89PNG"), "a PNG");
    let _ = std::fs::remove_dir_all(&out);
}

#[test]
fn quick_scale_bench_writes_scale_json_its_section_and_plot() {
    let out = std::env::temp_dir().join(format!("ssm-scale-test-{}", std::process::id()));
    let Some(stderr) = bench_stderr(&["--scale", "--quick"], &out, "quick_scale_bench") else {
        return;
    };
    let json = std::fs::read_to_string(out.join("scale.json")).expect("scale.json");
    let records: Vec<serde_json::Value> = serde_json::from_str(&json).expect("an array");
    progress_lines(&stderr, "bench --scale", records.len());
    // --quiet: no progress at all.
    let quiet = out.join("quiet");
    let err = bench_stderr(
        &["--scale", "--quick", "--quiet"],
        &quiet,
        "quick_scale_bench",
    )
    .expect("ran before");
    assert!(!err.contains("bench --scale: "), "{err}");
    let _ = std::fs::remove_dir_all(&quiet);
    // Statue at three sizes, four methods.
    assert_eq!(records.len(), 3 * 4, "{} records", records.len());
    for f in [
        "scene",
        "triangles",
        "method",
        "k",
        "shadow_ms",
        "main_ms",
        "frame_ms",
        "frame_ms_range",
        "plan_us",
        "gpu_bytes",
        "overdraw",
        "culled",
    ] {
        assert!(
            records.iter().all(|r| r.get(f).is_some()),
            "field {f} missing"
        );
    }
    let num = |r: &serde_json::Value, f: &str| r[f].as_f64().unwrap_or(f64::NAN);
    let mut sizes: Vec<u64> = records
        .iter()
        .filter_map(|r| r["triangles"].as_u64())
        .collect();
    sizes.sort_unstable();
    sizes.dedup();
    // About 100k, 1M and 4M (within the scale table's factor 1.6).
    assert_eq!(sizes.len(), 3, "{sizes:?}");
    for (got, want) in sizes.iter().zip(ssm::scene::SCALE_SIZES) {
        let ratio = *got as f64 / want as f64;
        assert!((0.6..=1.6).contains(&ratio), "{got} for {want}");
    }
    for r in &records {
        // Times are figures, not bounds: only that they were recorded (a number each).
        for f in ["frame_ms", "plan_us", "cull_us"] {
            assert!(r[f].as_f64().is_some_and(f64::is_finite), "{f}: {r}");
        }
        assert_eq!(r["frame_ms_range"].as_array().map(Vec::len), Some(2), "{r}");
        assert!(num(r, "overdraw") >= 1.0, "{r}");
        // Nothing is created per frame in steady state.
        assert_eq!(r["created_in_frames"].as_u64(), Some(0), "{r}");
        // The memory held covers the scene's buffers: 36 bytes a vertex, 12 a triangle.
        let tris = num(r, "triangles");
        assert!(num(r, "scene_bytes") >= 12.0 * tris, "{r}");
        assert!(num(r, "gpu_bytes") > num(r, "scene_bytes"), "{r}");
    }
    // SSM k 3 culls more caster renderings than it draws on the statue at 4M: its twelve
    // subdivisions each see a part.
    let largest = sizes[2];
    let at = |m: &str, k: u64| {
        records
            .iter()
            .find(|r| {
                r["method"] == m
                    && r["k"].as_u64() == Some(k)
                    && r["triangles"].as_u64() == Some(largest)
            })
            .unwrap_or_else(|| panic!("no {m} k{k} at {largest}"))
    };
    assert!(num(at("ssm", 3), "culled") > num(at("uniform", 1), "culled"));
    let md = std::fs::read_to_string(out.join("bench.md")).expect("bench.md");
    assert!(md.contains(ssm::platform::bench::scale::SECTION), "{md}");
    assert!(
        md.contains("growth exponent") && md.contains("Budget (SSM at most"),
        "{md}"
    );
    // The exponents in the section are those of scale.json.
    for (method, k, name) in [("uniform", 1, "uniform"), ("ssm", 3, "ssm k3")] {
        let pts: Vec<(f64, f64)> = records
            .iter()
            .filter(|r| r["method"] == method && r["k"].as_u64() == Some(k))
            .map(|r| (num(r, "triangles").ln(), num(r, "frame_ms").ln()))
            .collect();
        let (_, slope) = ssm::platform::bench::scale::fit_line(&pts).expect("a slope");
        let row = format!("| {name} | {slope:.2} |");
        assert!(md.contains(&row), "no {row} in\n{md}");
    }
    let plot = std::fs::read_to_string(out.join("scale_plot.json")).expect("scale_plot.json");
    let plot: serde_json::Value = serde_json::from_str(&plot).expect("json");
    let series = plot["series"].as_array().expect("series");
    assert_eq!(series.len(), 4, "a series per method: {plot}");
    assert!(
        series.iter().all(|s| s[1].as_u64() == Some(3)),
        "three sizes each: {plot}"
    );
    let png = std::fs::read(out.join("scale.png")).expect("scale.png");
    assert!(png.starts_with(b"\x89PNG"), "a PNG");
    let _ = std::fs::remove_dir_all(&out);
}
