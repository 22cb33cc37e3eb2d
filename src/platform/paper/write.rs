//! The report written three ways from the same sections: `paper.md` (the PNGs beside it),
//! `paper.html` (self-contained: the PNGs as `data:` URIs, no external reference) and
//! `paper.json` (every section, every claim, the rules and the files written).

use std::fmt::Write as _;
use std::path::Path;

use base64::Engine as _;
use image::RgbaImage;
use plotters::prelude::*;
use serde::Serialize;

use super::claim::{AT_LEAST_SHARE, AT_MOST_SLACK, Claim, FACTOR, Rule, SIDE_MARGIN};
use super::section::{Section, Table, num};

/// What the report says of its own run.
#[derive(Clone, Debug, Serialize)]
pub struct Meta {
    /// `--quick`.
    pub quick: bool,
    /// The adapter measured on.
    pub adapter: String,
    /// Seconds the measurements took.
    pub seconds: f64,
    /// The image size of the measured frames.
    pub image: (u32, u32),
}

/// `paper.json`.
#[derive(Serialize)]
struct Json<'a> {
    meta: &'a Meta,
    rules: Vec<(Rule, String)>,
    factor: f64,
    side_margin: f64,
    at_most_slack: f64,
    at_least_share: f64,
    sections: &'a [Section],
    claims: &'a [Claim],
    files: Vec<String>,
}

/// `Err` with one line where `dir` cannot be written.
pub fn check_writable(dir: &Path) -> Result<(), String> {
    let probe = dir.join(".ssm-paper-probe");
    std::fs::write(&probe, b"")
        .and_then(|()| std::fs::remove_file(&probe))
        .map_err(|e| format!("cannot write into {}: {e}", dir.display()))
}

/// The images side by side, each with its label in a band above it, as one PNG.
pub fn side_by_side(path: &Path, images: &[(String, &RgbaImage)]) -> Result<(), String> {
    let band = 28u32;
    let w: u32 = images.iter().map(|(_, i)| i.width()).sum();
    let h = images.iter().map(|(_, i)| i.height()).max().unwrap_or(0) + band;
    let mut rgb = vec![255u8; (w * h * 3) as usize];
    let mut x0 = 0;
    for (_, img) in images {
        for (x, y, p) in img.enumerate_pixels() {
            let i = (((y + band) * w + x0 + x) * 3) as usize;
            rgb[i..i + 3].copy_from_slice(&p.0[..3]);
        }
        x0 += img.width();
    }
    label(&mut rgb, (w, h), images).map_err(|e| format!("labels: {e}"))?;
    image::RgbImage::from_raw(w, h, rgb)
        .ok_or("image size")?
        .save(path)
        .map_err(|e| format!("could not write {}: {e}", path.display()))
}

fn label(
    rgb: &mut [u8],
    (w, h): (u32, u32),
    images: &[(String, &RgbaImage)],
) -> Result<(), Box<dyn std::error::Error>> {
    let _ = plotters::style::register_font(
        "sans-serif",
        FontStyle::Normal,
        epaint_default_fonts::UBUNTU_LIGHT,
    );
    let root = BitMapBackend::with_buffer(rgb, (w, h)).into_drawing_area();
    let mut x0 = 0i32;
    for (text, img) in images {
        root.draw(&Text::new(
            text.clone(),
            (x0 + 8, 6),
            ("sans-serif", 18).into_font().color(&BLACK),
        ))?;
        x0 += img.width() as i32;
    }
    root.present()?;
    Ok(())
}

/// Writes the three files; returns every claim, in order.
pub fn all(dir: &Path, sections: &[Section], meta: &Meta) -> Result<Vec<Claim>, String> {
    let claims: Vec<Claim> = sections.iter().flat_map(|s| s.claims.clone()).collect();
    let mut files = vec![
        "paper.md".to_string(),
        "paper.html".into(),
        "paper.json".into(),
    ];
    files.extend(sections.iter().flat_map(|s| s.images.clone()));
    let put = |name: &str, text: String| {
        std::fs::write(dir.join(name), text)
            .map_err(|e| format!("could not write {}: {e}", dir.join(name).display()))
    };
    put("paper.md", markdown(sections, &claims, meta))?;
    put("paper.html", html(dir, sections, &claims, meta)?)?;
    let rules = [Rule::AtLeast, Rule::AtMost, Rule::Side]
        .map(|r| (r, r.text()))
        .to_vec();
    let json = Json {
        meta,
        rules,
        factor: FACTOR,
        side_margin: SIDE_MARGIN,
        at_most_slack: AT_MOST_SLACK,
        at_least_share: AT_LEAST_SHARE,
        sections,
        claims: &claims,
        files,
    };
    put(
        "paper.json",
        serde_json::to_string_pretty(&json).map_err(|e| e.to_string())?,
    )?;
    Ok(claims)
}

fn intro(meta: &Meta) -> String {
    format!(
        "Lloyd, Yoon, Tuft and Manocha, *Subdivided Shadow Maps* (UNC TR05-024), reproduced on our scenes by `ssm paper{}` on {} in {:.0} s ({}x{} pixels). Our scenes are procedural stand-ins, not the paper's models; our m is the texel's largest extent over the pixel's width (the paper's per-axis measure is beside it where it matters); timings are lavapipe's, on 2 CPU cores, so only their ratios mean anything. Every verdict is computed from the measured ratio by the rule of its kind: {}; {}; {}.",
        if meta.quick { " --quick" } else { "" },
        meta.adapter,
        meta.seconds,
        meta.image.0,
        meta.image.1,
        Rule::AtLeast.text(),
        Rule::AtMost.text(),
        Rule::Side.text()
    )
}

fn claim_row(c: &Claim) -> Vec<String> {
    vec![
        c.section.clone(),
        c.text.clone(),
        num(c.paper),
        num(c.measured),
        num(c.ratio),
        c.verdict.name().into(),
        c.why.clone(),
    ]
}

const CLAIM_HEADER: [&str; 7] = [
    "section",
    "claim",
    "paper",
    "ours",
    "ours / paper",
    "verdict",
    "why",
];

fn md_table(out: &mut String, t: &Table) {
    let _ = writeln!(out, "| {} |", t.header.join(" | "));
    let _ = writeln!(out, "|{}|", vec!["---"; t.header.len()].join("|"));
    for r in &t.rows {
        let _ = writeln!(out, "| {} |", r.join(" | "));
    }
    out.push('\n');
}

fn claims_table(claims: &[Claim]) -> Table {
    let mut t = Table::new(&CLAIM_HEADER);
    for c in claims {
        t.row(claim_row(c));
    }
    t
}

fn markdown(sections: &[Section], claims: &[Claim], meta: &Meta) -> String {
    let mut out = format!("# Reproducing the paper\n\n{}\n\n", intro(meta));
    for s in sections {
        let _ = write!(
            out,
            "## {} {{#{}}}\n\n**The paper.** {}\n\n**Ours.** {}\n\n",
            s.title, s.id, s.paper, s.ours
        );
        for i in &s.images {
            let _ = writeln!(out, "![{}]({i})\n", s.title);
        }
        md_table(&mut out, &s.table);
        out += "**Verdicts.**\n\n";
        md_table(&mut out, &claims_table(&s.claims));
    }
    out += "## Verdicts {#verdicts}\n\nEvery claim above, with its verdict.\n\n";
    md_table(&mut out, &claims_table(claims));
    out
}

fn esc(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
        .replace('"', "&quot;")
}

fn html_table(out: &mut String, t: &Table) {
    out.push_str("<table><tr>");
    for h in &t.header {
        let _ = write!(out, "<th>{}</th>", esc(h));
    }
    out.push_str("</tr>");
    for r in &t.rows {
        out.push_str("<tr>");
        for c in r {
            let _ = write!(out, "<td>{}</td>", esc(c));
        }
        out.push_str("</tr>");
    }
    out.push_str("</table>\n");
}

fn html(dir: &Path, sections: &[Section], claims: &[Claim], meta: &Meta) -> Result<String, String> {
    let mut out = String::from(
        "<!DOCTYPE html><html><head><meta charset=\"utf-8\"><title>Reproducing the paper</title><style>body{font-family:sans-serif;max-width:1100px;margin:auto;padding:1em}table{border-collapse:collapse;margin:.5em 0}td,th{border:1px solid #bbb;padding:2px 6px;font-size:90%}img{max-width:100%}</style></head><body>\n",
    );
    let _ = writeln!(
        out,
        "<h1>Reproducing the paper</h1><p>{}</p>",
        esc(&intro(meta))
    );
    for s in sections {
        let _ = writeln!(
            out,
            "<h2 id=\"{}\">{}</h2><p><b>The paper.</b> {}</p><p><b>Ours.</b> {}</p>",
            s.id,
            esc(&s.title),
            esc(&s.paper),
            esc(&s.ours)
        );
        for i in &s.images {
            let bytes = std::fs::read(dir.join(i)).map_err(|e| format!("{i}: {e}"))?;
            let b64 = base64::engine::general_purpose::STANDARD.encode(bytes);
            let _ = writeln!(
                out,
                "<p><img alt=\"{}\" src=\"data:image/png;base64,{b64}\"></p>",
                esc(i)
            );
        }
        html_table(&mut out, &s.table);
        out.push_str("<p><b>Verdicts.</b></p>");
        html_table(&mut out, &claims_table(&s.claims));
    }
    out.push_str("<h2 id=\"verdicts\">Verdicts</h2><p>Every claim above, with its verdict.</p>");
    html_table(&mut out, &claims_table(claims));
    out.push_str("</body></html>\n");
    Ok(out)
}
