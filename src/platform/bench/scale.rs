//! `ssm bench --scale`: how cost grows with the scene's size. For uniform, cascades (k 3) and
//! SSM (k 1 and 3), on each scale scene at about 100k, 1M and 4M triangles
//! ([`crate::scene::SCALE_SIZES`], [`Scene::detail_for`]), and on a glTF file where one is
//! given: the shadow, main and whole-frame times (median and range of the timed frames), the
//! plan's CPU time, the GPU memory held, the paper's overdraw factor and the caster renderings
//! culled. Writes `scale.json`, `scale.png` (frame time against triangles, log-log, with what it
//! drew in `scale_plot.json`) and the scale section of `bench.md`: each method's growth exponent (the least-squares slope of log
//! frame time over log triangles), SSM's frame time over uniform's at each size, the memory's
//! linear fit and the budgets.
//!
//! Every method runs with `adaptive` off here, so that `k` is the subdivisions drawn: the
//! question is what k subdivisions cost, not which k pays (that is the still-frame sweep's).

use crate::platform::progress::{Progress, Style};
use std::path::{Path, PathBuf};
use std::time::Instant;

pub use super::record::{ScaleRecord, scale_label as label};
use super::sweep::{median, range};
use crate::math::{Camera, Light, Method, MethodSettings, build_plan};
use crate::platform::headless::{Gpu, Target, render_frame};
use crate::render::{GpuScene, RenderSettings, Renderer, resources};
use crate::scene::{SCALE_SIZES, Scene, SceneKind};

/// Heading of the scale section in `bench.md`.
pub const SECTION: &str = "## At scale: cost against triangles";

/// The most SSM's frame time may be over uniform's at 1M triangles (the budget).
pub const SSM_OVER_UNIFORM_BUDGET: f64 = 1.5;

/// What the scale bench runs.
struct ScaleSweep {
    scenes: Vec<SceneKind>,
    sizes: Vec<usize>,
    warmup: usize,
    frames: usize,
    size: (u32, u32),
    atlas: u32,
}

fn scale_sweep(quick: bool) -> ScaleSweep {
    ScaleSweep {
        scenes: if quick {
            vec![SceneKind::Statue]
        } else {
            vec![
                SceneKind::Plant,
                SceneKind::Statue,
                SceneKind::City,
                SceneKind::Forest,
            ]
        },
        sizes: SCALE_SIZES.to_vec(),
        warmup: if quick { 1 } else { 2 },
        frames: if quick { 2 } else { 5 },
        size: (512, 384),
        atlas: 2048,
    }
}

/// The methods measured: uniform, cascades k 3, SSM k 1 and k 3.
const METHODS: [(Method, u32); 4] = [
    (Method::Uniform, 1),
    (Method::Cascades, 3),
    (Method::Ssm, 1),
    (Method::Ssm, 3),
];

/// Runs the scale bench (`only`: these scenes; `gltf`: a file measured at its own size as
/// well). Returns a one-line summary.
pub fn run(
    quick: bool,
    only: Option<Vec<SceneKind>>,
    gltf: Option<&PathBuf>,
    out: &Path,
    style: Style,
) -> Result<String, String> {
    let start = Instant::now();
    let mut sw = scale_sweep(quick);
    if let Some(v) = only {
        sw.scenes = v;
    }
    let mut scenes: Vec<(Option<u32>, Scene)> = Vec::new();
    if let Some(path) = gltf {
        scenes.push((None, crate::scene::gltf_import::load_file(path)?));
    }
    std::fs::create_dir_all(out).map_err(|e| format!("{}: {e}", out.display()))?;
    let gpu = Gpu::new()?;
    let mut renderer = Renderer::new(
        &gpu.device,
        &gpu.queue,
        crate::platform::headless::COLOR_FORMAT,
    );
    let target = Target::new(&gpu.device, sw.size.0, sw.size.1);
    let mut records = Vec::new();
    let runs = (scenes.len() + sw.scenes.len() * sw.sizes.len()) * METHODS.len();
    let mut progress = Progress::new("bench --scale", runs as u64, style);
    let mut measure = |detail: Option<u32>, scene: &Scene, records: &mut Vec<ScaleRecord>| {
        let gpu_scene = GpuScene::new(&gpu.device, &gpu.queue, scene)?;
        for (method, k) in METHODS {
            progress.start(&format!(
                "{} at {} triangles, {} k {k}",
                scene.kind.name(),
                scene.triangle_count(),
                method.name()
            ));
            records.push(measure_one(
                &gpu,
                &mut renderer,
                &target,
                (detail, scene, &gpu_scene),
                method,
                k,
                &sw,
            )?);
            progress.finish_one();
        }
        Ok::<(), String>(())
    };
    for (detail, scene) in &scenes {
        measure(*detail, scene, &mut records)?;
    }
    for &kind in &sw.scenes {
        for &size in &sw.sizes {
            let Some(detail) = Scene::detail_for(kind, size) else {
                return Err(format!(
                    "{kind} has no scale table (plant, statue, city, forest)"
                ));
            };
            // One scene at a time: a 4M scene holds about 250 MB on each side.
            let scene = Scene::build(kind, detail);
            measure(Some(detail), &scene, &mut records)?;
        }
    }
    progress.finish();
    super::finish_device(&gpu, &mut renderer)?;
    super::report::write_json(&out.join("scale.json"), &records)?;
    let section = report(
        &records,
        &sw,
        &gpu.adapter_name,
        start.elapsed().as_secs_f64(),
    );
    super::report::write_section(&out.join("bench.md"), SECTION, &section)?;
    let plot =
        super::plots::scale(&out.join("scale.png"), &records).map_err(|e| format!("plots: {e}"))?;
    super::report::write_json(&out.join("scale_plot.json"), &plot)?;
    Ok(format!(
        "{} scale runs in {:.1} s; wrote {}",
        records.len(),
        start.elapsed().as_secs_f64(),
        out.display()
    ))
}

/// One method on one scene: the plan timed, `warmup` frames, then `frames` timed ones.
fn measure_one(
    gpu: &Gpu,
    renderer: &mut Renderer,
    target: &Target,
    (detail, scene, gpu_scene): (Option<u32>, &Scene, &GpuScene),
    method: Method,
    k: u32,
    sw: &ScaleSweep,
) -> Result<ScaleRecord, String> {
    let cam: Camera = scene.camera.camera(
        f64::from(sw.size.0) / f64::from(sw.size.1),
        f64::from(sw.size.1),
    );
    let light: Light = scene.default_light(&cam);
    let settings = MethodSettings {
        method,
        k,
        atlas_size: sw.atlas.min(renderer.max_atlas()),
        adaptive: false,
        ..Default::default()
    };
    let mut plan_us = Vec::new();
    let mut plan = None;
    for _ in 0..sw.frames.max(3) {
        let t = Instant::now();
        plan = Some(
            build_plan(&cam, &light, Some(&scene.bounds), &settings).map_err(|e| e.to_string())?,
        );
        plan_us.push(t.elapsed().as_secs_f64() * 1e6);
    }
    let plan = plan.ok_or("no plan")?;
    let rs = RenderSettings::default();
    let (mut frame_ms, mut shadow_ms, mut main_ms) = (Vec::new(), Vec::new(), Vec::new());
    let mut stats = None;
    let mut created = 0;
    for i in 0..sw.warmup + sw.frames {
        let before = resources::created();
        let f = render_frame(gpu, renderer, target, gpu_scene, &plan, &cam, &rs)?;
        if i >= sw.warmup {
            created += resources::created() - before;
            frame_ms.push(f.frame_ms);
            if let Some(t) = f.pass_times {
                shadow_ms.push(t.shadow_ms);
                main_ms.push(t.main_ms);
            }
        }
        stats = Some(f.stats);
    }
    let stats = stats.unwrap_or_default();
    let subs = plan
        .subdivisions
        .len()
        .min(crate::render::gpu::MAX_SUBDIVISIONS);
    let mut cull_us: Vec<f64> = (0..sw.frames.max(3))
        .map(|_| {
            let t = Instant::now();
            let culled = crate::render::culling::Culled::new(&plan, subs, &gpu_scene.objects, &cam);
            std::hint::black_box(&culled);
            t.elapsed().as_secs_f64() * 1e6
        })
        .collect();
    Ok(ScaleRecord {
        cull_us: median(&mut cull_us),
        scene: scene.kind.name().to_string(),
        detail,
        triangles: scene.triangle_count(),
        objects: scene.objects.len(),
        method,
        k,
        subdivisions: plan.subdivisions.len(),
        shadow_ms: (!shadow_ms.is_empty()).then(|| median(&mut shadow_ms)),
        main_ms: (!main_ms.is_empty()).then(|| median(&mut main_ms)),
        frame_ms_range: range(&frame_ms),
        frame_ms: median(&mut frame_ms),
        plan_us: median(&mut plan_us),
        gpu_bytes: gpu_scene.gpu_bytes() + renderer.gpu_bytes(),
        scene_bytes: gpu_scene.gpu_bytes(),
        overdraw: stats.overdraw,
        culled: stats.left_out.culled.0,
        shadow_draws: stats.draws.0,
        created_in_frames: created,
    })
}

/// Least-squares line through `(x, y)`: `(intercept, slope)`; `None` for fewer than two
/// distinct x.
pub fn fit_line(points: &[(f64, f64)]) -> Option<(f64, f64)> {
    let n = points.len() as f64;
    let (sx, sy) = points
        .iter()
        .fold((0.0, 0.0), |(a, b), p| (a + p.0, b + p.1));
    let (mx, my) = (sx / n, sy / n);
    let sxx: f64 = points.iter().map(|p| (p.0 - mx).powi(2)).sum();
    let sxy: f64 = points.iter().map(|p| (p.0 - mx) * (p.1 - my)).sum();
    (points.len() >= 2 && sxx > 0.0).then(|| (my - sxy / sxx * mx, sxy / sxx))
}

/// The growth exponent of frame time in triangles: the slope of log frame time over log
/// triangles across the records given.
pub fn growth_exponent(records: &[&ScaleRecord]) -> Option<f64> {
    let pts: Vec<(f64, f64)> = records
        .iter()
        .filter(|r| r.frame_ms > 0.0 && r.triangles > 0)
        .map(|r| ((r.triangles as f64).ln(), r.frame_ms.ln()))
        .collect();
    fit_line(&pts).map(|(_, slope)| slope)
}

/// The scale section of bench.md.
fn report(records: &[ScaleRecord], sw: &ScaleSweep, adapter: &str, secs: f64) -> String {
    let mut md = format!(
        "{SECTION}\n\n{} runs on {adapter} in {secs:.0} s: image {}x{}, atlas {}, {} warm-up + {} timed frames each, every method with `adaptive` off (k is what is drawn). Frame time is the CPU's, from encoding to the GPU's end (lavapipe: the GPU is the CPU). Growth exponent: the least-squares slope of log frame time over log triangles, over every scene and size.\n\n",
        records.len(),
        sw.size.0,
        sw.size.1,
        sw.atlas,
        sw.warmup,
        sw.frames
    );
    md += "| method | growth exponent | frame ms at the largest size (median of scenes) |\n|---|---|---|\n";
    for (method, k) in METHODS {
        let rs: Vec<&ScaleRecord> = records
            .iter()
            .filter(|r| r.method == method && r.k == k)
            .collect();
        let largest = rs.iter().map(|r| r.triangles).max().unwrap_or(0);
        let mut at: Vec<f64> = rs
            .iter()
            .filter(|r| r.triangles * 2 > largest)
            .map(|r| r.frame_ms)
            .collect();
        md += &format!(
            "| {} | {} | {:.1} |\n",
            label(method, k),
            growth_exponent(&rs).map_or("n/a".into(), |e| format!("{e:.2}")),
            median(&mut at)
        );
    }
    md += &ratios(records);
    md += &memory(records);
    md += "\n| scene | triangles | objects | method | subdivisions | shadow ms | main ms | frame ms (range) | plan us | cull us | overdraw | culled | shadow draws | GPU MB |\n|---|---|---|---|---|---|---|---|---|---|---|---|---|---|\n";
    let opt = |v: Option<f64>| v.map_or("n/a".into(), |x| format!("{x:.1}"));
    for r in records {
        md += &format!(
            "| {} | {} | {} | {} | {} | {} | {} | {:.1} ({:.1}-{:.1}) | {:.0} | {:.0} | {:.2} | {} | {} | {:.0} |\n",
            r.scene,
            r.triangles,
            r.objects,
            label(r.method, r.k),
            r.subdivisions,
            opt(r.shadow_ms),
            opt(r.main_ms),
            r.frame_ms,
            r.frame_ms_range.0,
            r.frame_ms_range.1,
            r.plan_us,
            r.cull_us,
            r.overdraw,
            r.culled,
            r.shadow_draws,
            r.gpu_bytes as f64 / 1e6
        );
    }
    md
}

/// SSM k 3's frame time over uniform's at each size (geometric mean over scenes), against the
/// budget at 1M.
fn ratios(records: &[ScaleRecord]) -> String {
    let mut md = String::from(
        "\nSSM k 3's frame time over uniform's, same scene and size (geometric mean over the scenes):\n\n| size | ssm k3 / uniform | cascades k3 / uniform |\n|---|---|---|\n",
    );
    let mut budget = None;
    for &size in &SCALE_SIZES {
        let near = |r: &&ScaleRecord| {
            r.detail.is_some() && (r.triangles as f64 / size as f64).ln().abs() < 0.6f64.ln().abs()
        };
        let ratio_of = |method: Method| {
            let logs: Vec<f64> = records
                .iter()
                .filter(|r| near(r) && r.method == method && r.k == 3)
                .filter_map(|r| {
                    records
                        .iter()
                        .find(|u| {
                            u.method == Method::Uniform
                                && u.scene == r.scene
                                && u.triangles == r.triangles
                        })
                        .map(|u| (r.frame_ms / u.frame_ms).ln())
                })
                .collect();
            (!logs.is_empty()).then(|| (logs.iter().sum::<f64>() / logs.len() as f64).exp())
        };
        let (ssm, cascades) = (ratio_of(Method::Ssm), ratio_of(Method::Cascades));
        if size == 1_000_000 {
            budget = ssm;
        }
        let f = |v: Option<f64>| v.map_or("n/a".into(), |x| format!("{x:.2}x"));
        md += &format!("| {size} | {} | {} |\n", f(ssm), f(cascades));
    }
    md += &match budget {
        Some(r) if r <= SSM_OVER_UNIFORM_BUDGET => format!(
            "\nBudget (SSM at most {SSM_OVER_UNIFORM_BUDGET}x uniform's frame time at 1M triangles): met, {r:.2}x.\n"
        ),
        Some(r) => format!(
            "\nBudget (SSM at most {SSM_OVER_UNIFORM_BUDGET}x uniform's frame time at 1M triangles): **not met**, {r:.2}x.\n"
        ),
        None => String::new(),
    };
    md
}

/// The GPU memory's linear fit in triangles, and the buffers created in steady state.
fn memory(records: &[ScaleRecord]) -> String {
    let pts: Vec<(f64, f64)> = records
        .iter()
        .map(|r| (r.triangles as f64, r.scene_bytes as f64))
        .collect();
    let created: u64 = records.iter().map(|r| r.created_in_frames).sum();
    let renderer: Vec<u64> = records
        .iter()
        .map(|r| r.gpu_bytes - r.scene_bytes)
        .collect();
    let (lo, hi) = (
        renderer.iter().copied().min().unwrap_or(0),
        renderer.iter().copied().max().unwrap_or(0),
    );
    let per_triangle: Vec<f64> = records
        .iter()
        .filter(|r| r.triangles > 0)
        .map(|r| r.scene_bytes as f64 / r.triangles as f64)
        .collect();
    let (pmin, pmax) = range(&per_triangle);
    let mut md = String::new();
    if let Some((a, b)) = fit_line(&pts) {
        md += &format!(
            "\nGPU memory: the scene's buffers are linear in its size, exactly 36 bytes a vertex and 12 a triangle (its indices): {pmin:.1} to {pmax:.1} bytes a triangle by scene (vertices shared or not), {b:.1} over all records (least squares, intercept {:.2} MB). The renderer holds {:.1}-{:.1} MB more (atlas, targets, uniforms), which does not grow with the scene.\n",
            a / 1e6,
            lo as f64 / 1e6,
            hi as f64 / 1e6
        );
    }
    md += &format!(
        "Buffers and textures created during the timed frames, all runs together: {created}{}.\n",
        if created == 0 {
            " (none in steady state)"
        } else {
            " (**some were created per frame**)"
        }
    );
    md
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_fitted_line_and_exponent_are_those_of_exact_data() {
        let pts = [(1.0, 3.0), (2.0, 5.0), (4.0, 9.0)];
        let (a, b) = fit_line(&pts).expect("a line");
        assert!((a - 1.0).abs() < 1e-12 && (b - 2.0).abs() < 1e-12);
        assert!(fit_line(&[(1.0, 1.0)]).is_none());
        assert!(fit_line(&[(1.0, 1.0), (1.0, 2.0)]).is_none());
        // frame = c * triangles^0.75
        let rec = |t: usize| ScaleRecord {
            scene: "s".into(),
            detail: Some(0),
            triangles: t,
            objects: 1,
            method: Method::Ssm,
            k: 3,
            subdivisions: 1,
            shadow_ms: None,
            main_ms: None,
            frame_ms: 2.0 * (t as f64).powf(0.75),
            frame_ms_range: (0.0, 0.0),
            plan_us: 0.0,
            gpu_bytes: 0,
            scene_bytes: 0,
            overdraw: 1.0,
            culled: 0,
            shadow_draws: 1,
            cull_us: 0.0,
            created_in_frames: 0,
        };
        let rs = [rec(1000), rec(100_000), rec(4_000_000)];
        let e = growth_exponent(&rs.iter().collect::<Vec<_>>()).expect("exponent");
        assert!((e - 0.75).abs() < 1e-9, "{e}");
    }
}
