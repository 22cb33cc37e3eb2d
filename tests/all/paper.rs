//! `ssm paper --quick`: writes paper.md, a self-contained paper.html and paper.json, with
//! every section of the TR present in both, each with the paper's figure, ours and a verdict;
//! the numbers of the Markdown are the JSON's, every claim has a measurement (a report whose
//! measurements broke fails here, not as a column of "not"), the paper's figures are the
//! paper's (the quoted ones as printed, Eq. 7's factors from their closed form), and every
//! verdict is the library's rule (`ssm::platform::paper::verdict`, tested at its edges in
//! `claim.rs`) on the numbers. Nothing here asserts that the paper's claims hold.

use std::path::Path;
use std::process::Command;

use serde_json::Value;
use ssm::platform::paper::{Rule, verdict};
use ssm::platform::serve;

/// The sections, by anchor: one per figure and table of the TR, EGSR 2006, pages.
const SECTIONS: [&str; 10] = [
    "fig1", "steps", "fig4", "fig7", "fig9", "table2", "fig10", "sec52", "egsr", "pages",
];

/// Runs `ssm paper ARGS`; `(success, stderr)`.
fn paper(args: &[&str]) -> (bool, String) {
    let run = Command::new(env!("CARGO_BIN_EXE_ssm"))
        .arg("paper")
        .args(args)
        .output()
        .expect("run ssm paper");
    (
        run.status.success(),
        String::from_utf8_lossy(&run.stderr).into_owned(),
    )
}

/// The verdict of a claim by the library's rule, from the rule's name in the JSON; the
/// constants the report states are the library's.
fn rule(kind: &str, paper: f64, ours: f64, json: &Value) -> &'static str {
    let f = |k: &str| json[k].as_f64().expect(k);
    assert_eq!(
        (
            f("factor"),
            f("side_margin"),
            f("at_most_slack"),
            f("at_least_share")
        ),
        (2.0, 1.1, 1.25, 0.8),
        "the stated constants"
    );
    let rule = match kind {
        "at_least" => Rule::AtLeast,
        "at_most" => Rule::AtMost,
        "side" => Rule::Side,
        other => panic!("unknown rule {other}"),
    };
    verdict(rule, paper, ours).name()
}

/// The paper's figure of a claim from outside the report: the numbers the TR and EGSR 2006
/// print, and Eq. 7's factor at `xi = 0` in closed form, `k (alpha^(1/2k) - alpha^(-1/2k))`
/// (the claim's "k = 1 over k = 3"). `None` for a figure the report derives from its own
/// geometry (Fig. 4's wall, Sec. 5.2's sides).
fn paper_figure(text: &str) -> Option<f64> {
    let eq7 = |alpha: f64, k: f64| k * (alpha.powf(0.5 / k) - alpha.powf(-0.5 / k));
    if let Some(rest) = text.strip_prefix("alpha ")
        && text.contains("k = 3 lowers max error by Eq. 7's factor")
    {
        let alpha: f64 = rest.split(':').next()?.parse().ok()?;
        return Some(eq7(alpha, 1.0) / eq7(alpha, 3.0));
    }
    let printed = [
        ("A frustum in general position needs at most 4", 4.0),
        (
            "At alpha = 100 face subdivision lowers max error nearly 5 times",
            5.0,
        ),
        ("Face subdivision raises the statue's overdraw", 1.25 / 1.16),
        ("Face subdivision raises the plant's overdraw", 2.48 / 1.67),
        ("The plant's overdraw is above the statue's", 2.48 / 1.25),
        ("Where overdraw is low the frame costs about twice", 2.0),
        ("FP+W's frame costs 143/115", 143.0 / 115.0),
        ("ZP4+W's frame costs 143/107", 143.0 / 107.0),
    ];
    printed
        .iter()
        .find(|(start, _)| text.starts_with(start))
        .map(|&(_, v)| v)
}

/// A number written by the report, parsed back, against the JSON's (to the digits written).
fn same_number(cell: &str, value: f64, what: &str) {
    let parsed: f64 = cell
        .trim()
        .parse()
        .unwrap_or_else(|_| panic!("{what}: '{cell}'"));
    let tol = 1e-4_f64.max(value.abs() * 1e-3);
    assert!(
        (parsed - value).abs() <= tol,
        "{what}: md {parsed}, json {value}"
    );
}

/// The rows of the Markdown's closing table, as cells.
fn closing_rows(md: &str) -> Vec<Vec<String>> {
    let at = md.find("## Verdicts {#verdicts}").expect("closing table");
    md[at..]
        .lines()
        .filter(|l| l.starts_with("| ") && !l.starts_with("| section"))
        .map(|l| {
            l.trim_matches('|')
                .split(" | ")
                .map(|c| c.trim().to_string())
                .collect()
        })
        .collect()
}

fn check_sections(md: &str, html: &str, json: &Value) {
    let sections = json["sections"].as_array().expect("sections");
    let ids: Vec<&str> = sections
        .iter()
        .map(|s| s["id"].as_str().expect("id"))
        .collect();
    assert_eq!(ids, SECTIONS, "every section, in order");
    for s in sections {
        let id = s["id"].as_str().expect("id");
        assert!(md.contains(&format!("{{#{id}}}")), "{id} in paper.md");
        assert!(html.contains(&format!("id=\"{id}\"")), "{id} in paper.html");
        for f in ["paper", "ours", "title"] {
            assert!(!s[f].as_str().expect(f).is_empty(), "{id}: {f}");
        }
        let claims = s["claims"].as_array().expect("claims");
        assert!(!claims.is_empty(), "{id} has a claim");
        for c in claims {
            assert!(
                c["paper"].is_number() && c["verdict"].is_string(),
                "{id}: {c}"
            );
        }
        let paper = s["paper"].as_str().expect("paper");
        assert!(
            html.contains(&paper.replace('"', "&quot;")),
            "{id}: the paper's text in html"
        );
    }
    assert!(md.contains("{#verdicts}") && html.contains("id=\"verdicts\""));
}

fn check_numbers_and_verdicts(md: &str, json: &Value) {
    let claims = json["claims"].as_array().expect("claims");
    let rows = closing_rows(md);
    assert_eq!(rows.len(), claims.len(), "one row per claim");
    let mut checked = 0;
    for (row, c) in rows.iter().zip(claims) {
        let text = c["text"].as_str().expect("text");
        assert_eq!(row[1], text);
        let p = c["paper"].as_f64().expect("paper");
        // A NaN is written as null: a measurement that broke fails the report, it does not
        // pass as a verdict of "not".
        let m = c["measured"]
            .as_f64()
            .filter(|m| m.is_finite())
            .unwrap_or_else(|| panic!("{text}: no measurement ({})", c["measured"]));
        same_number(&row[2], p, text);
        if let Some(want) = paper_figure(text) {
            assert!(
                (p - want).abs() <= 1e-9 * want,
                "{text}: the paper's figure {p}, the paper says {want}"
            );
            checked += 1;
        }
        same_number(&row[3], m, text);
        same_number(&row[4], c["ratio"].as_f64().expect("ratio"), text);
        let want = rule(c["rule"].as_str().expect("rule"), p, m, json);
        assert_eq!(row[5], want, "{text}: the closing table's verdict");
        assert_eq!(
            c["verdict"].as_str(),
            Some(want),
            "{text}: the JSON's verdict"
        );
    }
    // Each printed figure once, and Eq. 7's factor for every alpha of Fig. 7 (two in --quick).
    assert!(checked >= 10, "{checked} of the paper's figures checked");
}

fn check_images(dir: &Path, md: &str, html: &str) {
    let mut n = 0;
    for part in md.split("](").skip(1) {
        let name = part.split(')').next().expect("name");
        let bytes = std::fs::read(dir.join(name)).unwrap_or_else(|e| panic!("{name}: {e}"));
        assert!(bytes.starts_with(b"\x89PNG\r\n\x1a\n"), "{name} is a PNG");
        let img = image::load_from_memory(&bytes).expect("decodes");
        assert!(img.width() > 0 && img.height() > 0, "{name}");
        n += 1;
    }
    assert!(n >= 7, "{n} images");
    // Self-contained: every image inline, nothing fetched.
    assert_eq!(html.matches("src=\"data:image/png;base64,").count(), n);
    assert_eq!(html.matches("src=").count(), n);
    for external in ["http://", "https://", "<link", "<script", "url(", "href="] {
        assert!(
            !html.contains(external),
            "paper.html refers outside: {external}"
        );
    }
}

#[test]
fn quick_paper_writes_the_report_with_computed_verdicts() {
    let out = std::env::temp_dir().join(format!("ssm-paper-test-{}", std::process::id()));
    let (ok, stderr) = paper(&["--quick", "--out", out.to_str().expect("utf-8")]);
    if !ok && stderr.contains("no GPU adapter") {
        crate::common::skip("quick_paper", &stderr);
        return;
    }
    assert!(ok, "{stderr}");
    assert!(
        stderr.lines().any(|l| l.starts_with("paper: 0/10 (0%)")),
        "{stderr}"
    );
    assert!(
        stderr
            .lines()
            .any(|l| l.starts_with("paper: 10/10 (100%)") && l.ends_with(": done")),
        "{stderr}"
    );
    let read = |n: &str| std::fs::read_to_string(out.join(n)).expect(n);
    let (md, html) = (read("paper.md"), read("paper.html"));
    let json: Value = serde_json::from_str(&read("paper.json")).expect("json");
    check_sections(&md, &html, &json);
    check_numbers_and_verdicts(&md, &json);
    check_images(&out, &md, &html);
    // The files the server may send: the report's own, each of them there.
    for f in json["files"].as_array().expect("files") {
        assert!(out.join(f.as_str().expect("name")).is_file(), "{f}");
    }
    let _ = std::fs::remove_dir_all(&out);
}

#[test]
fn an_output_that_cannot_be_written_is_one_line() {
    let file = std::env::temp_dir().join(format!("ssm-paper-file-{}", std::process::id()));
    std::fs::write(&file, "not a directory").expect("file");
    let (ok, stderr) = paper(&[
        "--quick",
        "--out",
        file.join("sub").to_str().expect("utf-8"),
    ]);
    assert!(!ok);
    assert_eq!(stderr.trim().lines().count(), 1, "{stderr}");
    assert!(stderr.starts_with("error: cannot create"), "{stderr}");
    let _ = std::fs::remove_file(&file);
}

#[test]
fn serve_sends_the_report_and_only_its_files() {
    let root = std::env::temp_dir().join(format!("ssm-paper-serve-{}", std::process::id()));
    let dir = root.join("paper-out");
    std::fs::create_dir_all(&dir).expect("dirs");
    std::fs::write(root.join("index.html"), "<html></html>").expect("index");
    std::fs::write(root.join("secret.txt"), "no").expect("secret");
    for f in ["paper.html", "fig1.png", "other.png", ".hidden"] {
        std::fs::write(dir.join(f), f).expect(f);
    }
    let json = r#"{"files": ["paper.html", "paper.json", "fig1.png", "missing.png", ".hidden"]}"#;
    std::fs::write(dir.join("paper.json"), json).expect("json");
    let at = |url: &str| serve::resolve(&root, url);
    assert_eq!(at("/paper/"), Some(dir.join("paper.html")));
    assert_eq!(at("/paper"), Some(dir.join("paper.html")));
    assert_eq!(at("/paper/fig1.png?x=1"), Some(dir.join("fig1.png")));
    assert_eq!(at("/paper/paper.json"), Some(dir.join("paper.json")));
    for refused in [
        "/paper/other.png",
        "/paper/missing.png",
        "/paper/.hidden",
        "/paper/../secret.txt",
        "/paper/%2e%2e/secret.txt",
        "/paper//etc/passwd",
        "/paper/sub/fig1.png",
        "/paperfig1.png",
        "/paper-out/fig1.png",
    ] {
        assert_eq!(at(refused), None, "{refused}");
    }
    // No report written: nothing at /paper/.
    std::fs::remove_file(dir.join("paper.json")).expect("rm");
    assert_eq!(at("/paper/"), None);
    let _ = std::fs::remove_dir_all(&root);
}
