//! bench.md: the coverage line, the headline (SSM against the best of all other methods), each
//! method at its default and best, the rankings per cell, and the stiff cases.

use std::path::Path;

use super::record::{Kind, Record};
use super::stability::StabilityCase;
use super::sweep::Sweep;
use crate::math::{Fit, Method};

fn label(r: &Record) -> String {
    let mut s = r.method.name().to_string();
    if let Some(k) = r.k {
        s += &format!(" k<={k}");
    }
    if let Some(xi) = r.xi {
        s += &format!(" xi={xi}");
    }
    if let Some(l) = r.lambda {
        s += &format!(" lambda={l}");
    }
    if let Some(f) = r.tsm_focus {
        s += &format!(" focus={f}");
    }
    if r.fit != Fit::Samples {
        s += &format!(" fit={}", r.fit.name());
    }
    if let Some(p) = &r.pages {
        s += &match p.page_texels {
            Some(t) => format!(" page={t}"),
            None => format!(" pages grid={}", p.grid),
        };
    }
    if r.default {
        s += " (default)";
    }
    s
}

/// The report's coverage line: in how many configurations every drawn pixel's surface point
/// was one the plan shadows ([`crate::math::ShadowPlan::check_point`]), and the worst where not.
fn coverage(records: &[Record]) -> String {
    let bad: Vec<&Record> = records.iter().filter(|r| r.uncovered > 0.0).collect();
    let mut md = format!(
        "Coverage (ground truth): in {} of {} configurations every drawn pixel's ray-cast surface point selects one subdivision and maps inside its rectangle and depth range.\n",
        records.len() - bad.len(),
        records.len()
    );
    if let Some(w) = bad
        .iter()
        .max_by(|a, b| a.uncovered.total_cmp(&b.uncovered))
    {
        md += &format!(
            "Worst: {} {} at {} degrees, {:.4}% of the pixels uncovered.\n",
            w.scene,
            label(w),
            w.light_view_angle_deg,
            100.0 * w.uncovered
        );
    }
    md + "\n"
}

fn opt(v: Option<f64>) -> String {
    v.map_or("n/a".into(), |x| format!("{x:.2}"))
}

/// The markdown report.
pub(super) fn report(
    records: &[Record],
    stability: &[StabilityCase],
    sw: &Sweep,
    adapter: &str,
    seconds: f64,
) -> String {
    let mut md = String::new();
    md += "# ssm bench\n\n";
    md += &format!(
        "Adapter: {adapter}. Image {}x{}, {} warm-up + {} timed frames per configuration, {} configurations in {seconds:.0} s.\n",
        sw.size.0,
        sw.size.1,
        sw.warmup,
        sw.frames,
        records.len()
    );
    let fits: Vec<&str> = sw.fits.iter().map(|f| f.name()).collect();
    md += &format!(
        "Every configuration runs with each fit of {} (the first is the defaults'; the labels say `fit=` where it is not samples): `samples` fits every method's near/far and each of its regions (a single map's receivers, a cascade's slab, an SSM face and split) to the visible pixels that select it, from a frame of the same camera reduced on the GPU (`src/math/samples.rs`), and its timed frames run that reduction; `visible` fits near and far to the depth range of the drawn pixels (widened by 10%), its frames running that reduction; `bounds` fits to the scene bounds only.\n",
        fits.join(", ")
    );
    md += "m = shadow texel size / pixel beam width, measured per visible pixel on the GPU. The texel's size is its largest extent: the longest one-texel step in any direction in the plane perpendicular to the light (the largest singular value of the texel parallelogram; `src/math/error.rs`). The paper's measure, the texel beam's width across each atlas axis (the parallelogram's heights, the worse of the two), equals it where texels are not sheared and is reported beside it (`*_paper` in bench.json). Percentiles are histogram bin upper edges (<= 3.7% high). Misclassified: fraction of lit-facing pixels whose lit/shadowed class differs from exact ray casting. Times: GPU timestamps (median), CPU frame time (median). Every method runs with `adaptive` on: splits that do not lower the predicted maximum are left out, and the uniform map replaces a method where it is predicted better; `k` is the most splits allowed and `kept` what was built.\n\n";

    md += &coverage(records);
    md += "## Headline: SSM against the best of all other methods\n\n";
    md += &headline(records);
    md += "\n## Storage factor against its limit\n\n";
    md += &storage(records);
    md += "\n## Each method at its default and at its best\n\n";
    md += &defaults_and_best(records);
    md += "\n## Pages: texels only where pixels need them\n\n";
    md += &pages(records);
    md += "\n## Frame cost of a subdivision\n\n";
    md += &super::cost::frame_cost(records);

    md += "\n## Methods ranked by max m\n";
    let mut keys: Vec<(&str, u64, u32)> = records
        .iter()
        .map(|r| (r.scene, r.light_view_angle_deg.to_bits(), r.atlas))
        .collect();
    keys.dedup();
    keys.sort();
    keys.dedup();
    for (scene, angle_bits, atlas) in keys {
        let angle = f64::from_bits(angle_bits);
        let mut rs: Vec<&Record> = records
            .iter()
            .filter(|r| {
                r.scene == scene
                    && r.light_view_angle_deg.to_bits() == angle_bits
                    && r.atlas == atlas
            })
            .collect();
        rs.sort_by(|a, b| a.max_m.total_cmp(&b.max_m));
        md += &format!("\n### {scene}, light-view angle {angle} deg, atlas {atlas}\n\n");
        md += "| method | max m | max m paper | p95 m | mean m | m>1 | predicted | kept | misclassified | shadow ms | main ms | error ms | frame ms | plan us | subdivisions | overdraw |\n";
        md += "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|\n";
        for r in rs {
            md += &format!(
                "| {} | {:.3} | {:.3} | {:.3} | {:.3} | {:.1}% | {:.3} | {} | {:.2}% | {} | {} | {} | {:.2} | {:.0} | {} | {:.2} |\n",
                label(r),
                r.max_m,
                r.max_m_paper,
                r.p95_m,
                r.mean_m,
                100.0 * r.frac_m_gt_1,
                r.predicted_max_m,
                if r.uniform_fallback {
                    "uniform".to_string()
                } else {
                    r.kept_k.to_string()
                },
                100.0 * r.misclassified,
                opt(r.shadow_ms),
                opt(r.main_ms),
                opt(r.error_ms),
                r.frame_ms,
                r.plan_us,
                r.subdivisions,
                r.overdraw
            );
        }
    }

    md += "\n## Stability\n\nEvery stiff case rendered end to end on `boxes` (k = 3, atlas 1024).\n\n";
    md += "| case | method | finite | coverage | not blank | max m | predicted |\n|---|---|---|---|---|---|---|\n";
    for c in stability {
        md += &format!(
            "| {} | {} | {} | {} | {} | {:.3} | {:.3} |\n",
            c.name, c.method, c.finite, c.coverage, c.not_blank, c.max_m, c.predicted_max_m
        );
    }
    let held = stability
        .iter()
        .all(|c| c.finite && c.coverage && c.not_blank);
    md += &format!(
        "\n{}\n",
        if held {
            "Held in every case: finite output, coverage, no blank or fully shadowed frame."
                .to_string()
        } else {
            let bad: Vec<String> = stability
                .iter()
                .filter(|c| !(c.finite && c.coverage && c.not_blank))
                .map(|c| format!("{} / {}", c.name, c.method))
                .collect();
            format!("Did not hold in: {}.", bad.join("; "))
        }
    );
    md
}

/// One (scene, light-view angle, atlas) cell of the sweep and its records.
type Cell<'a> = ((&'static str, f64, u32), Vec<&'a Record>);

/// The sweep's cells, in order of first appearance.
fn cells(records: &[Record]) -> Vec<Cell<'_>> {
    let mut out: Vec<Cell<'_>> = Vec::new();
    for r in records {
        let key = (r.scene, r.light_view_angle_deg, r.atlas);
        match out.iter_mut().find(|(k, _)| *k == key) {
            Some((_, rs)) => rs.push(r),
            None => out.push((key, vec![r])),
        }
    }
    out
}

/// The record of `method` with the lowest `measure` among those `keep` accepts.
fn best_by<'a>(
    rs: &[&'a Record],
    keep: &dyn Fn(&Record) -> bool,
    measure: &dyn Fn(&Record) -> f64,
) -> Option<&'a Record> {
    rs.iter()
        .copied()
        .filter(|r| keep(r))
        .min_by(|a, b| measure(a).total_cmp(&measure(b)))
}

/// The headline: SSM at its default and at its best against the best of *all* other methods at
/// their best (uniform, cascades and virtual shadow maps included), at equal atlas texels, by
/// the texel's largest extent and, beside it, by the paper's per-axis measure; SSM's default
/// against its own best of the same kind (rectangles; pages at the default's settings against
/// the best paged); then every method's default frame time.
fn headline(records: &[Record]) -> String {
    let mut md = String::from(
        "Per scene, light-view angle and atlas: the ratio is the best max m of all other methods (each at its best setting of the sweep, virtual shadow maps included) over SSM's, at SSM's default (k <= 8, the warp chosen per face; pages off, as a user gets it) and at its best setting of rectangles. Above 1 SSM wins; below 1 it loses. In parentheses the same by the paper's per-axis measure. `default / best`: SSM's default's max m over its best setting's of the same kind (1 where the default is its best). The last columns are SSM with pages switched on at the default's settings (`pages=1`), against the same best other and against SSM's best paged setting.\n\n",
    );
    md += "| scene | angle | atlas | ssm default (subdivisions) | ssm best (setting, subdivisions) | best other (setting, subdivisions) | ratio default | ratio best | default / best | ssm paged default | ssm best paged (setting) | ratio paged default | paged default / best |\n|---|---|---|---|---|---|---|---|---|---|---|---|---|\n";
    let full = |r: &Record| r.max_m;
    let paper = |r: &Record| r.max_m_paper;
    let rects = Kind {
        method: Method::Ssm,
        paged: false,
    };
    let pages = Kind {
        paged: true,
        ..rects
    };
    let mut ratios = Vec::new();
    for ((scene, angle, atlas), rs) in cells(records) {
        let other = |r: &Record| r.method != Method::Ssm;
        let (Some(sd), Some(sb), Some(ob)) = (
            best_by(&rs, &|r| rects.is_default(r), &full),
            best_by(&rs, &|r| rects.holds(r), &full),
            best_by(&rs, &other, &full),
        ) else {
            continue;
        };
        let (sdp, sbp, obp) = (
            best_by(&rs, &|r| rects.is_default(r), &paper).map_or(f64::NAN, paper),
            best_by(&rs, &|r| rects.holds(r), &paper).map_or(f64::NAN, paper),
            best_by(&rs, &other, &paper).map_or(f64::NAN, paper),
        );
        let pd = best_by(&rs, &|r| pages.is_default(r), &full);
        let pb = best_by(&rs, &|r| pages.holds(r), &full);
        let paged_cols = match (pd, pb) {
            (Some(pd), Some(pb)) => format!(
                "{:.3} | {:.3} ({}) | {:.2}x | {:.3}",
                pd.max_m,
                pb.max_m,
                label(pb),
                ob.max_m / pd.max_m,
                pd.max_m / pb.max_m
            ),
            _ => "- | - | - | -".to_string(),
        };
        ratios.push(Ratios {
            cell: format!("{scene} at {angle} deg, atlas {atlas}"),
            default: ob.max_m / sd.max_m,
            own_best: sd.max_m / sb.max_m,
            paged: pd.map(|pd| ob.max_m / pd.max_m),
            paged_own_best: pd.zip(pb).map(|(pd, pb)| pd.max_m / pb.max_m),
        });
        md += &format!(
            "| {scene} | {angle} | {atlas} | {:.3} ({}) | {:.3} ({}, {}) | {:.3} ({}, {}) | {:.2}x ({:.2}x) | {:.2}x ({:.2}x) | {:.3} | {paged_cols} |\n",
            sd.max_m,
            sd.subdivisions,
            sb.max_m,
            label(sb),
            sb.subdivisions,
            ob.max_m,
            label(ob),
            ob.subdivisions,
            ob.max_m / sd.max_m,
            obp / sdp,
            ob.max_m / sb.max_m,
            obp / sbp,
            sd.max_m / sb.max_m,
        );
    }
    md += &headline_summary(&ratios);
    md += &frame_ratios(records);
    md
}

/// One cell's ratios in the headline.
struct Ratios {
    cell: String,
    /// The best other method's max m over SSM's default's.
    default: f64,
    /// SSM's default's max m over its best setting of rectangles'.
    own_best: f64,
    /// The best other's over SSM's paged default's, where pages were swept.
    paged: Option<f64>,
    /// SSM's paged default's over its best paged setting's.
    paged_own_best: Option<f64>,
}

/// The headline's sentences: where SSM's default loses, and how far it is from its own best.
fn headline_summary(ratios: &[Ratios]) -> String {
    let losses = |of: &dyn Fn(&Ratios) -> Option<f64>| -> (usize, Vec<String>) {
        let cells: Vec<(&Ratios, f64)> = ratios.iter().filter_map(|r| Some((r, of(r)?))).collect();
        let lost = cells
            .iter()
            .filter(|(_, x)| *x < 1.0)
            .map(|(r, x)| format!("{} ({x:.2}x)", r.cell))
            .collect();
        (cells.len(), lost)
    };
    let said = |(n, lost): (usize, Vec<String>)| {
        format!(
            "{} of {n} cells{}",
            lost.len(),
            if lost.is_empty() {
                String::new()
            } else {
                format!(": {}", lost.join(", "))
            }
        )
    };
    let worst = |of: &dyn Fn(&Ratios) -> Option<f64>| {
        ratios
            .iter()
            .filter_map(|r| Some((r, of(r)?)))
            .max_by(|a, b| a.1.total_cmp(&b.1))
            .map_or("-".to_string(), |(r, x)| format!("{x:.3}x ({})", r.cell))
    };
    let mut md = format!(
        "\nSSM at its default loses to the best other method in {}.\n",
        said(losses(&|r| Some(r.default)))
    );
    md += &format!(
        "SSM's default against its own best setting of rectangles: at most {} in max m.\n",
        worst(&|r| Some(r.own_best))
    );
    if ratios.iter().any(|r| r.paged.is_some()) {
        md += &format!(
            "With pages at the default's settings SSM loses to the best other method in {}; against its own best paged setting at most {} in max m.\n",
            said(losses(&|r| r.paged)),
            worst(&|r| r.paged_own_best)
        );
    }
    md
}

/// The storage factor S of each method at its default and at its best (lowest S) setting per
/// cell, against its limit of 1, with frame times; then the lowest S of each cell.
fn storage(records: &[Record]) -> String {
    let mut md = String::from(
        "S = max m^2 x atlas texels / pixels that looked the map up (counted on the GPU): the texels per pixel the plan would need to keep max m <= 1 (Lloyd et al., EGSR 2006; `src/math/error.rs`). The limit is about 1 (one texel where each pixel needs it), so S is also how many times the limit a plan needs. S p99 is the same from p99 m (99% of the pixels at m <= 1). Within one cell the atlas and the pixels are the same for every method, so S ratios are the squares of the max m ratios. A method with pages inside it has a row of its own (`ssm, pages`: its default is the method's defaults with pages switched on), so a default is set against its best of the same kind.\n\n",
    );
    md += "| scene | angle | atlas | method | S default | S p99 default | frame ms default | S best | best setting | frame ms best |\n|---|---|---|---|---|---|---|---|---|---|\n";
    let mut lowest = Vec::new();
    let kinds = Kind::all(records);
    for ((scene, angle, atlas), rs) in cells(records) {
        for kind in &kinds {
            let d = best_by(&rs, &|r| kind.is_default(r), &|r| r.storage);
            let b = best_by(&rs, &|r| kind.holds(r), &|r| r.storage);
            if let (Some(d), Some(b)) = (d, b) {
                md += &format!(
                    "| {scene} | {angle} | {atlas} | {} | {:.2} | {:.2} | {:.2} | {:.2} | {} | {:.2} |\n",
                    kind.name(),
                    d.storage,
                    d.storage_p99,
                    d.frame_ms,
                    b.storage,
                    label(b),
                    b.frame_ms
                );
            }
        }
        if let Some(b) = best_by(&rs, &|_| true, &|r| r.storage) {
            lowest.push(format!(
                "{scene} {angle} deg: {} at {:.2}",
                label(b),
                b.storage
            ));
        }
    }
    md += &format!("\nLowest S of each cell: {}.\n", lowest.join("; "));
    md += &storage_parts(records);
    md
}

/// Where the storage goes, for SSM's default and the lowest-S record of every other method:
/// S as its two parts (texels no pixel sees, spread of m over the pixels) and the pixel that
/// sets the maximum.
fn storage_parts(records: &[Record]) -> String {
    let mut md = String::from(
        "\nWhere it goes. S is the product of two parts, each measured over the drawn pixels of the measurement target: `unseen` = atlas texels over the texels under the pixels' beams (a pixel of error m covers about 1/m^2 texels: texels on surfaces no pixel sees, beside the receivers, in gutters and unused atlas; below 1 where pixels share texels) and `spread` = the mean over the pixels of (max m / m)^2 (1 if every pixel had the largest m: how unevenly the plan spends its texels). `max m at`: the pixel that sets the maximum, its subdivision, its view depth over near and its distance to its rectangle's edge.\n\n| scene | angle | record | S | unseen | spread | max m at |\n|---|---|---|---|---|---|---|\n",
    );
    for ((scene, angle, _), rs) in cells(records) {
        let mut picks: Vec<&Record> = Vec::new();
        if let Some(d) = best_by(&rs, &|r| r.method == Method::Ssm && r.default, &|r| {
            r.storage
        }) {
            picks.push(d);
        }
        if let Some(o) = best_by(&rs, &|r| r.method != Method::Ssm, &|r| r.storage) {
            picks.push(o);
        }
        for r in picks {
            md += &format!(
                "| {scene} | {angle} | {} | {:.2} | {:.2} | {:.2} | {} |\n",
                label(r),
                r.storage,
                r.storage_unseen,
                r.storage_spread,
                r.max_m_at
            );
        }
    }
    md
}

/// The paged plans against the best plan of rectangles, per cell: S and its parts, the pool's
/// use, the pages and the shadow pass's draw calls, the page table, the allocation's time, the
/// fallback map's share and the frame time against uniform's.
fn pages(records: &[Record]) -> String {
    let mut md = String::from(
        "Paged plans (`src/math/pages`): each subdivision's rectangle a grid of tiles, a page of the atlas for each tile some pixel selects, at the resolution its pixels need and holding only the span of the tile's 32 x 32 cells they cover (matched, inside SSM and the other methods: `pages grid=G`), or of the level's own resolution (virtual shadow maps, `page=P` texels; the level scale s that the pool allows, bisected per configuration, sets every pixel's m in (s/2, s]). Pages are allocated from the marking pass of a frame of the same camera; the pool is the atlas above the fallback map's strip. `pool` = page texels over pool texels; `draws` = shadow-pass draw calls (one per run of objects per page, or, batched where the device has clip distances and there are at least `shadow_pass::BATCH_PAGES` pages, one instanced draw per run of the scene's clusters of at most 16 triangles culled to the same pages (`scene::clusters`; the records' `overdraw` then counts clusters): on a CPU rasterizer the casters drawn again into every page they overlap are most of the frame); `table` = page table bytes (16 per tile); `alloc` = the allocation's CPU time from scratch / held (searched from the common error the same marks gave a frame before, the demo's every frame with a still camera); `plan + alloc` = the held plan's CPU time and the held allocation's, the budget's 100 us; `cached frame` = the frame with the page cache on and the camera still (every page kept from the frame before: `RenderSettings::cache_pages`; no marking pass, as the demo's still view, whose marks still serve its plan), against the uniform map's; `GPU ms` = the median frame's shadow pass, sample reduction and marking pass (compute, over the depth buffer: the sample fit's and the next plan's pages'), by timestamps; `fallback` = share of the pixels the fallback map shadowed; `pays` = whether the adaptive choice would draw these pages rather than the rectangles at the page cost and the marking pass's (`MethodSettings::page_cost`, `paging_cost`; the sweep draws them either way). The best plan of rectangles is the lowest S among the records without pages.\n\n| scene | angle | atlas | record | S | unseen | spread | max m | pool | pages | draws | table KiB | alloc us | plan + alloc us | fallback | pays | frame ms (x uniform) | GPU ms: shadow, samples, marks | cached frame ms (x uniform) |\n|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|\n",
    );
    for ((scene, angle, atlas), rs) in cells(records) {
        let uniform = best_by(&rs, &|r| r.method == Method::Uniform && r.default, &|r| {
            r.frame_ms
        })
        .map_or(f64::NAN, |r| r.frame_ms);
        let mut picks: Vec<&Record> = rs.iter().copied().filter(|r| r.pages.is_some()).collect();
        picks.sort_by(|a, b| a.storage.total_cmp(&b.storage));
        if let Some(b) = best_by(&rs, &|r| r.pages.is_none(), &|r| r.storage) {
            picks.push(b);
        }
        for r in picks {
            let p = r.pages.as_ref();
            let f = |v: Option<String>| v.unwrap_or_else(|| "-".into());
            md += &format!(
                "| {scene} | {angle} | {atlas} | {} | {:.2} | {:.2} | {:.2} | {:.3} | {} | {} | {} | {} | {} | {} | {} | {} | {:.1} ({:.1}x) | {} | {} |\n",
                label(r),
                r.storage,
                r.storage_unseen,
                r.storage_spread,
                r.max_m,
                f(p.map(|p| format!("{:.2}", p.pool_use))),
                f(p.map(|p| p.pages.to_string())),
                r.shadow_draws,
                f(p.map(|p| format!("{:.1}", p.table_bytes as f64 / 1024.0))),
                f(p.map(|p| format!("{:.0} / {:.0}", p.alloc_us, p.alloc_held_us))),
                f(p.map(|p| format!("{:.0}", r.plan_us + p.alloc_held_us))),
                f(p.map(|p| format!("{:.3}%", 100.0 * p.fallback_share))),
                f(p.map(|p| if p.pays { "yes" } else { "no" }.to_string())),
                r.frame_ms,
                r.frame_ms / uniform,
                gpu_passes(r),
                f(p.map(|p| format!(
                    "{:.1} ({:.1}x)",
                    p.frame_cached_ms,
                    p.frame_cached_ms / uniform
                ))),
            );
        }
    }
    md
}

/// A record's shadow pass, sample reduction and marking pass, ms ("-" for one not timed).
fn gpu_passes(r: &Record) -> String {
    let ms = |v: Option<f64>| v.map_or_else(|| "-".to_string(), |v| format!("{v:.1}"));
    format!(
        "{}, {}, {}",
        ms(r.shadow_ms),
        ms(r.samples_ms),
        ms(r.marks_ms)
    )
}

/// Mean frame time of each method's default against the uniform map's, per scene.
fn frame_ratios(records: &[Record]) -> String {
    let mut md = String::new();
    let mut scenes: Vec<&str> = records.iter().map(|r| r.scene).collect();
    scenes.dedup();
    scenes.sort_unstable();
    scenes.dedup();
    for scene in scenes {
        let frame = |m: Method| {
            let v: Vec<f64> = records
                .iter()
                .filter(|r| r.scene == scene && r.method == m && r.default)
                .map(|r| r.frame_ms)
                .collect();
            v.iter().sum::<f64>() / v.len().max(1) as f64
        };
        let u = frame(Method::Uniform);
        let parts: Vec<String> = Method::ALL[1..]
            .iter()
            .map(|&m| format!("{} {:.2}x", m.name(), frame(m) / u))
            .collect();
        md += &format!(
            "- {scene}: mean frame time at the default settings, against uniform's {u:.2} ms: {}\n",
            parts.join(", ")
        );
    }
    md
}

/// Each method at its default and at its best setting, per cell.
fn defaults_and_best(records: &[Record]) -> String {
    let mut md = String::from(
        "A method with pages inside it has a row of its own (`ssm, pages`: its default is the method's defaults with pages switched on), beside its rectangles.\n\n| scene | angle | atlas | method | default max m | default frame ms | best max m | best setting | best frame ms |\n|---|---|---|---|---|---|---|---|---|\n",
    );
    let kinds = Kind::all(records);
    for ((scene, angle, atlas), rs) in cells(records) {
        for kind in &kinds {
            let name = kind.name();
            let d = best_by(&rs, &|r| kind.is_default(r), &|r| r.max_m);
            let b = best_by(&rs, &|r| kind.holds(r), &|r| r.max_m);
            if let (Some(d), Some(b)) = (d, b) {
                md += &format!(
                    "| {scene} | {angle} | {atlas} | {name} | {:.3} | {:.2} | {:.3} | {} | {:.2} |\n",
                    d.max_m,
                    d.frame_ms,
                    b.max_m,
                    label(b),
                    b.frame_ms
                );
            }
        }
    }
    md
}

/// Writes `value` as pretty JSON to `path`.
pub(super) fn write_json(path: &Path, value: &impl serde::Serialize) -> Result<(), String> {
    let json = serde_json::to_string_pretty(value).map_err(|e| e.to_string())?;
    std::fs::write(path, json).map_err(|e| format!("{}: {e}", path.display()))
}

/// Writes `section` (which starts with `heading`) into `bench.md` at `path`: in place of an
/// earlier section of that heading (up to the next `## ` heading), else at the end; the rest
/// of the report is kept.
pub(super) fn write_section(path: &Path, heading: &str, section: &str) -> Result<(), String> {
    let before = std::fs::read_to_string(path).unwrap_or_default();
    let section = section.trim_end();
    let text = match before.find(heading) {
        Some(i) => {
            let after = before[i + heading.len()..]
                .find("\n## ")
                .map_or(before.len(), |j| i + heading.len() + j);
            format!("{}{section}\n{}", &before[..i], &before[after..])
        }
        None if before.trim().is_empty() => format!("# ssm bench\n\n{section}\n"),
        None => format!("{}\n\n{section}\n", before.trim_end()),
    };
    std::fs::write(path, text).map_err(|e| format!("{}: {e}", path.display()))
}

#[cfg(test)]
mod tests {
    use super::write_section;

    #[test]
    fn a_section_replaces_its_earlier_self_and_keeps_the_rest() {
        let dir = std::env::temp_dir().join(format!("ssm-report-md-{}", std::process::id()));
        std::fs::create_dir_all(&dir).expect("dir");
        let path = dir.join("bench.md");
        std::fs::write(&path, "# sweep\n\nfigures\n").expect("write");
        let (a, b) = ("## Motion", "## At scale");
        write_section(&path, a, &format!("{a}\n\nfirst\n")).expect("first");
        write_section(&path, b, &format!("{b}\n\nscale one\n")).expect("scale");
        write_section(&path, a, &format!("{a}\n\nsecond\n")).expect("second");
        write_section(&path, b, &format!("{b}\n\nscale two\n")).expect("scale again");
        let text = std::fs::read_to_string(&path).expect("read");
        assert!(text.starts_with("# sweep\n\nfigures"), "{text}");
        assert!(text.contains("second") && !text.contains("first"), "{text}");
        assert!(
            text.contains("scale two") && !text.contains("scale one"),
            "{text}"
        );
        assert_eq!(text.matches(a).count(), 1);
        assert_eq!(text.matches(b).count(), 1);
        // The motion section stays before the scale section it preceded.
        assert!(text.find(a) < text.find(b));
        let _ = std::fs::remove_dir_all(&dir);
    }
}
