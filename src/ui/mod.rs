//! egui only: the control panel edits plain [`AppSettings`], and the atlas window shows a
//! texture the platform shell registered. Never calls wgpu.

pub mod compare;
pub mod curves;
pub mod input;
pub mod settings;
pub mod steps;
pub mod teach;
pub mod teach_data;

pub use input::{RigInput, rig_input};
pub use settings::{AppSettings, CameraMode};

use crate::math::{AtlasRect, CanonicalFrame, Method, MethodSettings};
use crate::render::{Pcf, ViewMode};
use crate::scene::{Scene, SceneKind};

/// One atlas rectangle as the atlas window labels it.
#[derive(Clone, Debug)]
pub struct RectInfo {
    /// Region label, e.g. `top.1`.
    pub label: String,
    /// Short label drawn in the rectangle, e.g. `T.1`.
    pub short: String,
    /// The rectangle.
    pub rect: AtlasRect,
    /// Its share of the atlas texels.
    pub share: f64,
    /// Its predicted maximum error.
    pub predicted_max_m: f64,
    /// A page (the atlas window outlines it; its label only where it fits).
    pub page: bool,
}

/// Figures the shell measured, shown live in the panel.
#[derive(Clone, Debug, Default)]
pub struct LiveFigures {
    /// GPU adapter name.
    pub adapter: String,
    /// "WebGPU", "WebGL2", "Vulkan", ...
    pub backend: String,
    /// Features this backend cannot do, said plainly.
    pub degraded: Vec<String>,
    /// Subdivisions in the plan.
    pub subdivisions: usize,
    /// Subdivisions that received casters.
    pub subdivisions_drawn: usize,
    /// The paper's overdraw factor.
    pub overdraw: f64,
    /// A paged plan's pages, its coarse pages, and the pages the page cache kept from the
    /// frame before (not drawn again).
    pub pages: Option<(usize, usize, usize)>,
    /// Whether the last frame asked for pages and could not page (no compute shaders, or the
    /// fit to the samples off): drawn without them, with one line saying so.
    pub pages_off: bool,
    /// CPU time of the last frame, ms.
    pub frame_ms: f64,
    /// CPU time of building the plan, µs.
    pub plan_us: f64,
    /// GPU shadow and main pass times, ms, where timestamps exist.
    pub pass_ms: Option<(f64, f64)>,
    /// GPU sample reduction and marking pass times (compute), ms, where the frame ran them.
    pub compute_ms: (Option<f64>, Option<f64>),
    /// The plan's predicted maximum error (the texel's largest extent).
    pub predicted_max_m: f64,
    /// The same by the paper's per-axis measure.
    pub predicted_max_m_paper: f64,
    /// What the plan left out of the settings, in one line (empty: nothing).
    pub choice: String,
    /// The plan's near and far after fitting, and what it was fitted to (samples only where
    /// samples were read; visible where a visible depth range was).
    pub fit: Option<(f64, f64, crate::math::Fit)>,
    /// What the teaching window draws (computed while it is open).
    pub teach: Option<teach_data::TeachingData>,
    /// Measured max and p95 of m, and the storage factor from the max (atlas texels per
    /// pixel for max m <= 1, [`crate::math::error::texel::storage_factor`]), where the error
    /// measurement runs.
    pub measured_m: Option<(f64, f64, f64)>,
    /// The live shimmer figure, where it runs (a path playing, or the shimmer view): the
    /// fraction of the previous frame's pixels whose hard shadow test flipped, and how many
    /// were seen in both frames.
    pub shimmer: Option<(f64, u32)>,
    /// Stable plans: frames planned and of those rebuilt.
    pub stable_rebuilds: Option<(u64, u64)>,
    /// Atlas side used.
    pub atlas_size: u32,
    /// The atlas rectangles.
    pub rects: Vec<RectInfo>,
    /// Messages for the user (bad URL values, clamped settings, a lost device).
    pub messages: Vec<String>,
    /// What the last frame left out (empty subdivisions, culled casters, features off), in
    /// one line.
    pub left_out: String,
    /// The compare view's other half, where it is on and was drawn.
    pub compare: Option<compare::SideFigures>,
    /// The other method predicted lowest on this frame at its defaults and the same atlas
    /// (computed while the teaching window is open, for the tour's last step).
    pub best_other: Option<Method>,
}

impl LiveFigures {
    /// The figures of the settings' own method as a half of the compare view.
    pub fn side(&self, method: Method) -> compare::SideFigures {
        compare::SideFigures {
            method: method.name(),
            atlas: self.atlas_size,
            subdivisions: self.subdivisions,
            predicted_max_m: self.predicted_max_m,
            measured_max_m: self.measured_m.map(|m| m.0),
            gpu_ms: self.pass_ms.map(|(s, m)| s + m),
            cpu_ms: self.frame_ms,
            plan_us: self.plan_us,
        }
    }
}

/// What the panel changed that the shell must act on.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct PanelChanges {
    /// The scene or its detail changed: rebuild and upload it.
    pub scene: bool,
    /// The camera should go back to the scene's default.
    pub reset_camera: bool,
    /// "Load glTF" was clicked: the shell opens its file picker (the page's file input).
    pub open_model: bool,
}

/// Builds the atlas window's rectangle list from a plan.
pub fn rect_infos(plan: &crate::math::ShadowPlan) -> Vec<RectInfo> {
    let total = f64::from(plan.atlas_size).powi(2);
    let info = |s: &crate::math::Subdivision| RectInfo {
        label: s.region.label(),
        short: s.region.short_label(),
        rect: s.rect,
        share: s.rect.area() as f64 / total,
        predicted_max_m: s.predicted.m_max,
        page: false,
    };
    let Some(pages) = &plan.pages else {
        return plan.subdivisions.iter().map(info).collect();
    };
    // A paged plan: each page (labelled with its subdivision and tile, and the m its pixels
    // were given), each coarse page (its subdivision's whole rectangle at 1 / scale: the m of
    // the rectangle's prediction times the scale), then the fallback map.
    let mut out: Vec<RectInfo> = pages
        .pages
        .iter()
        .filter_map(|p| {
            let s = plan.subdivisions.get(p.sub as usize)?;
            Some(RectInfo {
                label: format!("{} {},{}", s.region.short_label(), p.tile[0], p.tile[1]),
                short: s.region.short_label(),
                rect: p.rect,
                share: p.rect.area() as f64 / total,
                predicted_max_m: p.predicted_m,
                page: true,
            })
        })
        .collect();
    for (i, s) in plan.subdivisions.iter().enumerate() {
        if let Some(c) = pages.coarse_of(i) {
            out.push(RectInfo {
                label: format!("{} coarse 1/{}", s.region.short_label(), pages.coarse_scale),
                short: s.region.short_label(),
                rect: *c,
                share: c.area() as f64 / total,
                predicted_max_m: s.predicted.m_max * f64::from(pages.coarse_scale),
                page: true,
            });
        }
    }
    out.extend(
        plan.fallback
            .and_then(|f| plan.subdivisions.get(f))
            .map(info),
    );
    out
}

/// What this device cannot do: one line, or (several, as on WebGL2) one line that opens to
/// the list, so that the notes do not push the controls down the panel.
fn degraded_notes(ui: &mut egui::Ui, notes: &[String]) {
    let orange = egui::Color32::from_rgb(230, 170, 60);
    match notes {
        [] => {}
        [one] => {
            ui.colored_label(orange, format!("Degraded: {one}"));
        }
        many => {
            let title = egui::RichText::new(format!(
                "Degraded: {} things this device cannot do",
                many.len()
            ))
            .color(orange);
            egui::CollapsingHeader::new(title)
                .id_salt("degraded notes")
                .default_open(false)
                .show(ui, |ui| {
                    for d in many {
                        ui.colored_label(orange, d);
                    }
                });
        }
    }
}

/// The control panel. Returns what the shell must rebuild.
pub fn panel(ui: &mut egui::Ui, s: &mut AppSettings, f: &LiveFigures) -> PanelChanges {
    let mut changes = PanelChanges::default();
    ui.heading("Subdivided shadow maps");
    ui.label(format!("{} ({})", f.adapter, f.backend));
    degraded_notes(ui, &f.degraded);
    for m in &f.messages {
        ui.colored_label(egui::Color32::from_rgb(230, 110, 90), m);
    }
    ui.separator();
    scene_section(ui, s, &mut changes);
    light_section(ui, s);
    method_section(ui, s, f.best_other);
    shading_section(ui, s);
    ui.separator();
    figures(ui, f);
    changes
}

fn scene_section(ui: &mut egui::Ui, s: &mut AppSettings, changes: &mut PanelChanges) {
    egui::CollapsingHeader::new("Scene and camera")
        .default_open(true)
        .show(ui, |ui| {
            egui::ComboBox::from_label("scene")
                .selected_text(s.scene.name())
                .show_ui(ui, |ui| {
                    for k in SceneKind::ALL {
                        if ui.selectable_value(&mut s.scene, k, k.name()).changed() {
                            changes.scene = true;
                            changes.reset_camera = true;
                        }
                    }
                });
            let load = ui.button("Load glTF...").on_hover_text(
                "a .glb, or a .gltf with embedded buffers (or drop one on the page)",
            );
            if load.clicked() {
                changes.open_model = true;
            }
            // Up to about a million triangles (the scale table's detail for 1M, 10 without one).
            let most = Scene::detail_for(s.scene, 1_000_000)
                .unwrap_or(10)
                .max(s.detail);
            let detail = egui::Slider::new(&mut s.detail, 0..=most).text("detail");
            if ui.add(detail).changed() {
                changes.scene = true;
            }

            ui.horizontal(|ui| {
                for c in CameraMode::ALL {
                    ui.selectable_value(&mut s.camera, c, c.name());
                }
            });
            if s.camera == CameraMode::Path {
                ui.horizontal(|ui| {
                    let label = if s.playing { "pause" } else { "play" };
                    if ui.button(label).clicked() {
                        s.playing = !s.playing;
                    }
                    ui.add(egui::Slider::new(&mut s.path_t, 0.0..=1.0).text("t"));
                });
            }
            if ui.button("reset camera").clicked() {
                changes.reset_camera = true;
            }
        });
}

fn light_section(ui: &mut egui::Ui, s: &mut AppSettings) {
    egui::CollapsingHeader::new("Light")
        .default_open(true)
        .show(ui, |ui| {
            ui.horizontal(|ui| {
                ui.selectable_value(&mut s.light_in_world, false, "relative to view");
                ui.selectable_value(&mut s.light_in_world, true, "fixed in world");
            });
            if s.light_in_world {
                ui.add(
                    egui::Slider::new(&mut s.light_world_azimuth_deg, -180.0..=180.0)
                        .text("azimuth (deg)"),
                );
                ui.add(
                    egui::Slider::new(&mut s.light_world_elevation_deg, 0.0..=90.0)
                        .text("elevation (deg)"),
                );
            } else {
                ui.add(
                    egui::Slider::new(&mut s.light_view_angle_deg, 0.0..=180.0)
                        .text("light-view angle (deg)"),
                );
                ui.add(
                    egui::Slider::new(&mut s.light_azimuth_deg, -180.0..=180.0)
                        .text("turn around view (deg)"),
                );
            }
        });
}

fn method_section(ui: &mut egui::Ui, s: &mut AppSettings, best: Option<Method>) {
    egui::CollapsingHeader::new("Method")
        .default_open(true)
        .show(ui, |ui| {
            let m = &mut s.method;
            ui.horizontal_wrapped(|ui| {
                for method in Method::ALL {
                    ui.selectable_value(&mut m.method, method, method.name());
                }
            });
            match m.method {
                Method::Ssm => {
                    ui.add(egui::Slider::new(&mut m.xi, -1.0..=1.0).text("xi"));
                    ui.add(
                        egui::Slider::new(&mut m.k, 1..=MethodSettings::MAX_K)
                            .text("k (face subdivisions)"),
                    );
                    ui.horizontal(|ui| {
                        ui.label("canonical frame");
                        for f in CanonicalFrame::ALL {
                            ui.selectable_value(&mut m.frame, f, f.name());
                        }
                    })
                    .response
                    .on_hover_text(
                        "altitude: each face's depth axis perpendicular to its far edge (no \
                         shear). median: the paper's symmetric frame, which shears the texels of \
                         a face that is not symmetric about the light.",
                    );
                    ui.checkbox(&mut m.packed_layout, "packed atlas")
                        .on_hover_text(
                            "Pack the rectangles at the smallest common error, turning them \
                             where that fits better. Off: the paper's layout, a column per \
                             pair of opposite faces.",
                        );
                    ui.checkbox(&mut m.one_xi, "one xi for every face (the paper's)")
                        .on_hover_text(
                            "Off: the choice gives a face a weaker warp, halfway to none, \
                             where that is predicted lower. The paper's SSM is k 3 with this \
                             on (paper=1 in the URL).",
                        );
                }
                Method::Lispsm => {
                    ui.add(egui::Slider::new(&mut m.xi, -1.0..=1.0).text("xi"));
                }
                Method::Cascades => {
                    ui.add(egui::Slider::new(&mut m.k, 1..=MethodSettings::MAX_K).text("cascades"));
                    ui.add(egui::Slider::new(&mut m.lambda, 0.0..=1.0).text("lambda"));
                }
                Method::Zpw => {
                    ui.add(egui::Slider::new(&mut m.k, 1..=MethodSettings::MAX_K).text("slabs"));
                    ui.add(egui::Slider::new(&mut m.lambda, 0.0..=1.0).text("lambda"));
                    ui.add(egui::Slider::new(&mut m.xi, -1.0..=1.0).text("xi"))
                        .on_hover_text(
                            "Each slab's LiSPSM warp: xi 0 is Wimmer's n_opt for the slab, \
                             -1 uniform, 1 the strongest.",
                        );
                }
                Method::Tsm => {
                    ui.add(egui::Slider::new(&mut m.tsm_focus, 0.01..=0.99).text("focus"));
                }
                Method::Vsm => {
                    ui.add(
                        egui::Slider::new(&mut m.page_texels, 8..=128)
                            .logarithmic(true)
                            .text("page side (texels)"),
                    );
                }
                Method::Uniform => {}
            }
            if m.method != Method::Vsm {
                ui.checkbox(&mut m.pages, "pages (texels only where pixels need them)")
                    .on_hover_text(
                        "Each rectangle a grid of tiles; only the tiles the pixels select get \
                         texels, each at the resolution its pixels need. Needs the fit to the \
                         samples (WebGPU).",
                    );
            }
            if m.method != Method::Uniform {
                ui.checkbox(&mut m.adaptive, "leave out what does not pay")
                    .on_hover_text(
                        "Split only where a split lowers the predicted maximum error, and use \
                         the uniform map where it is predicted better than the method. Off: \
                         exactly the k and the warp asked for.",
                    );
                cost_sliders(ui, m);
            }
            ui.checkbox(&mut m.stable, "stable (hold the maps still)")
                .on_hover_text(
                    "Uniform and cascades: fixed-size maps snapped to whole texels, near/far \
                     held. SSM, LiSPSM, TSM: the plan is built for a slightly wider view and \
                     held while it covers the view and its error stays within 1.6x of a fresh \
                     plan's. See the shimmer view.",
                );
            egui::ComboBox::from_label("atlas")
                .selected_text(format!("{0} x {0}", m.atlas_size))
                .show_ui(ui, |ui| {
                    for size in [256, 512, 1024, 2048, 4096, 8192] {
                        ui.selectable_value(&mut m.atlas_size, size, format!("{size}"));
                    }
                });
            compare::picker(ui, s, best);
        });
}

/// The adaptive choice's costs (`MethodSettings::draw_cost`, `page_cost`, `paging_cost`), where
/// they are used.
fn cost_sliders(ui: &mut egui::Ui, m: &mut MethodSettings) {
    if !m.adaptive {
        return;
    }
    if m.k > 1 {
        ui.add(
            egui::Slider::new(&mut m.draw_cost, 0.0..=1.0)
                .logarithmic(true)
                .text("draw cost"),
        )
        .on_hover_text(
            "A subdivision's shadow-pass cost over the atlas texels': a split is kept where it \
             lowers the maximum by more than that buys in resolution. ssm bench measures it; \
             0.006 is lavapipe's.",
        );
    }
    if m.pages {
        ui.add(
            egui::Slider::new(&mut m.page_cost, 0.0..=1.0)
                .logarithmic(true)
                .text("page cost"),
        )
        .on_hover_text(
            "A page draw's cost over the atlas texels': pages are drawn where they lower the \
             maximum by more than that buys in resolution, else the rectangles. 0.003 is \
             lavapipe's.",
        );
        ui.add(
            egui::Slider::new(&mut m.paging_cost, 0.0..=100.0)
                .logarithmic(true)
                .text("paging cost"),
        )
        .on_hover_text(
            "The marking pass's cost over the atlas texels', whatever the pages: added to the \
             pages' draws. ssm bench measures it; 1.5 is lavapipe's.",
        );
    }
}

fn shading_section(ui: &mut egui::Ui, s: &mut AppSettings) {
    egui::CollapsingHeader::new("Shading and view")
        .default_open(true)
        .show(ui, |ui| {
            let r = &mut s.render;
            ui.horizontal_wrapped(|ui| {
                for v in ViewMode::ALL {
                    ui.selectable_value(&mut r.view, v, v.name());
                }
            });
            ui.horizontal(|ui| {
                ui.label("PCF");
                for pcf in Pcf::ALL {
                    ui.selectable_value(&mut r.pcf, pcf, pcf.name());
                }
            });
            ui.add(
                egui::Slider::new(&mut r.bias_constant, 0.0..=8.0).text("constant bias (texels)"),
            );
            ui.add(egui::Slider::new(&mut r.bias_slope, 0.0..=8.0).text("slope bias (texels)"));
            ui.add(egui::Slider::new(&mut r.bias_normal, 0.0..=8.0).text("normal offset (texels)"));
            ui.checkbox(&mut r.shadows, "shadows");
            ui.checkbox(&mut r.measure, "measure m on the GPU");
            let mut fit = crate::math::Fit::of(r.depth_range, r.sample_bounds);
            egui::ComboBox::from_label("fit to")
                .selected_text(fit.name())
                .show_ui(ui, |ui| {
                    for f in crate::math::Fit::ALL {
                        ui.selectable_value(&mut fit, f, f.name());
                    }
                })
                .response
                .on_hover_text(
                    "samples: every plan's near/far and regions fitted to the pixels that \
                     select them (the frame before's, widened by the camera's motion), as \
                     sample distribution shadow maps do for cascades. visible: near/far fitted \
                     to the nearest and farthest drawn pixel (widened by 10%). bounds: the \
                     scene bounds only. samples and visible need compute shaders (not on \
                     WebGL2, which fits to the bounds).",
                );
            (r.depth_range, r.sample_bounds) = fit.reductions();
            ui.checkbox(&mut r.cache_pages, "cache pages")
                .on_hover_text(
                    "Paged plans: a page is drawn only where the atlas does not already hold it                      from an earlier frame (its map into its own texels and its casters                      unchanged), as virtual shadow maps cache their pages; off: every page                      drawn every frame.",
                );
            ui.checkbox(&mut s.atlas_window, "atlas window");
            ui.checkbox(&mut s.teach_window, "teaching window")
                .on_hover_text("The light's view of the frustum, a subdivision in canonical space with its warp, the paper's error curves.");
            ui.checkbox(&mut s.observer, "observer camera")
                .on_hover_text(
                    "Freeze the camera and its shadow plan, and orbit around them: the view \
                     frustum (white), each subdivision's volume in its colour, each warp's \
                     frustum and centre of projection (darker), the light (yellow).",
                );
        });
}

/// The live figures, in a grid, and what the plan left out below it.
fn figures(ui: &mut egui::Ui, f: &LiveFigures) {
    egui::Grid::new("figures").num_columns(2).show(ui, |ui| {
        let mut row = |k: &str, v: String| {
            ui.label(k);
            ui.monospace(v);
            ui.end_row();
        };
        row(
            "subdivisions",
            format!("{} ({} drawn)", f.subdivisions, f.subdivisions_drawn),
        );
        row("overdraw", format!("{:.2}", f.overdraw));
        if let Some((pages, coarse, kept)) = f.pages {
            row(
                "pages",
                format!("{pages} (+{coarse} coarse), {kept} kept by the cache"),
            );
        }
        row("frame (CPU)", format!("{:.1} ms", f.frame_ms));
        row("plan (CPU)", format!("{:.0} us", f.plan_us));
        match f.pass_ms {
            Some((shadow, main)) => row(
                "GPU passes",
                format!("shadow {shadow:.2} ms, main {main:.2} ms"),
            ),
            None => row("GPU passes", "no timestamps here".into()),
        }
        let ms = |v: Option<f64>| v.map(|v| format!("{v:.2} ms"));
        match (ms(f.compute_ms.0), ms(f.compute_ms.1)) {
            (None, None) => {}
            (samples, marks) => row(
                "GPU compute",
                format!(
                    "samples {}, page marks {}",
                    samples.unwrap_or_else(|| "off".into()),
                    marks.unwrap_or_else(|| "off".into())
                ),
            ),
        }
        row(
            "predicted max m",
            format!(
                "{:.3} (paper {:.3})",
                f.predicted_max_m, f.predicted_max_m_paper
            ),
        );
        if let Some((near, far, fit)) = f.fit {
            let how = match fit {
                crate::math::Fit::Samples => "the pixels",
                crate::math::Fit::Visible => "visible depth",
                crate::math::Fit::Bounds => "scene bounds",
            };
            row("near / far", format!("{near:.2} / {far:.1} ({how})"));
        }
        if let Some((rate, seen)) = f.shimmer {
            row(
                "shimmer",
                format!("{:.3}% of {seen} pixels flipped", 100.0 * rate),
            );
        }
        if let Some((frames, rebuilds)) = f.stable_rebuilds {
            row("stable plans", format!("{rebuilds} rebuilt of {frames}"));
        }
        if let Some((max, p95, storage)) = f.measured_m {
            row("measured m", format!("max {max:.3}, p95 {p95:.3}"));
            row(
                "storage S",
                format!("{storage:.2} texels/pixel for max m <= 1 (limit 1)"),
            );
        }
    });
    if !f.choice.is_empty() {
        // Wrapped below the grid: a long line in a grid cell would widen the whole panel.
        ui.add(egui::Label::new(format!("Left out: {}.", f.choice)).wrap());
    }
    if !f.left_out.is_empty() {
        ui.add(egui::Label::new(format!("This frame left out: {}.", f.left_out)).wrap());
    }
}

/// The atlas debug window: the atlas image with each rectangle labelled with its region, its
/// share of texels and its predicted maximum error.
pub fn atlas_window(
    ctx: &egui::Context,
    open: &mut bool,
    texture: egui::TextureId,
    f: &LiveFigures,
) {
    let right = ctx.content_rect().right();
    egui::Window::new("Shadow atlas")
        .open(open)
        .default_pos([right - 380.0, 10.0])
        .default_size([360.0, 400.0])
        .resizable(true)
        .show(ctx, |ui| {
            let side = ui
                .available_width()
                .min(ui.available_height() - 20.0)
                .max(64.0);
            let (rect, _) = ui.allocate_exact_size(egui::vec2(side, side), egui::Sense::hover());
            let uv = egui::Rect::from_min_max(egui::pos2(0.0, 0.0), egui::pos2(1.0, 1.0));
            ui.painter().image(texture, rect, uv, egui::Color32::WHITE);
            let k = side / f.atlas_size.max(1) as f32;
            for r in &f.rects {
                let min = rect.min + egui::vec2(r.rect.x as f32 * k, r.rect.y as f32 * k);
                let size = egui::vec2(r.rect.w as f32 * k, r.rect.h as f32 * k);
                if r.page {
                    ui.painter().rect_stroke(
                        egui::Rect::from_min_size(min, size),
                        0.0,
                        egui::Stroke::new(0.5, egui::Color32::from_rgb(120, 170, 230)),
                        egui::StrokeKind::Inside,
                    );
                }
                // As much of the label as fits inside the rectangle (rectangles are disjoint,
                // so labels never overlap): three lines, the name alone, or nothing (the
                // outline in its colour still marks it).
                let full = format!(
                    "{}\n{:.1}%\nm {:.2}",
                    r.label,
                    100.0 * r.share,
                    r.predicted_max_m
                );
                let font = egui::FontId::monospace(10.0);
                let color = egui::Color32::from_rgb(255, 230, 120);
                let fits = |text: &str| {
                    let galley = ui
                        .painter()
                        .layout_no_wrap(text.to_string(), font.clone(), color);
                    galley.size().x + 6.0 <= size.x && galley.size().y + 4.0 <= size.y
                };
                let Some(text) = [full, r.label.clone()].into_iter().find(|t| fits(t)) else {
                    continue;
                };
                ui.painter().text(
                    min + egui::vec2(4.0, 3.0),
                    egui::Align2::LEFT_TOP,
                    text,
                    font,
                    color,
                );
            }
            ui.label(format!("{} x {} texels", f.atlas_size, f.atlas_size));
        });
}

/// The legend of the error view (same scale as `heat()` in `wgsl/main.wgsl`): log scale from
/// m <= 1 (green) to m >= 10 (red).
pub fn error_legend(painter: &egui::Painter, view: egui::Rect) {
    let w = 180.0;
    let bar = egui::Rect::from_min_size(
        view.right_bottom() - egui::vec2(w + 16.0, 40.0),
        egui::vec2(w, 12.0),
    );
    painter.rect_filled(bar.expand(18.0), 4.0, egui::Color32::from_black_alpha(160));
    let steps = 32;
    for i in 0..steps {
        let t = i as f32 / (steps - 1) as f32;
        let c = heat_color(t);
        let x0 = bar.left() + w * i as f32 / steps as f32;
        let r = egui::Rect::from_min_max(
            egui::pos2(x0, bar.top()),
            egui::pos2(x0 + w / steps as f32 + 0.5, bar.bottom()),
        );
        painter.rect_filled(r, 0.0, c);
    }
    let font = egui::FontId::proportional(11.0);
    for (at, align, text) in [
        (bar.left_bottom(), egui::Align2::LEFT_TOP, "m <= 1"),
        (bar.center_bottom(), egui::Align2::CENTER_TOP, "3"),
        (bar.right_bottom(), egui::Align2::RIGHT_TOP, ">= 10"),
    ] {
        painter.text(
            at + egui::vec2(0.0, 3.0),
            align,
            text,
            font.clone(),
            egui::Color32::WHITE,
        );
    }
}

/// The heat colour at `t = log10(m)` clamped to [0, 1], as `heat()` in `wgsl/main.wgsl`.
pub fn heat_color(t: f32) -> egui::Color32 {
    let t = t.clamp(0.0, 1.0);
    let mix = |a: f32, b: f32| a + (b - a) * t;
    let bump = 1.0 - (2.0 * t - 1.0).abs();
    let c = [
        mix(0.1, 0.95) + 0.6 * bump,
        mix(0.8, 0.1) + 0.5 * bump,
        mix(0.2, 0.05),
    ];
    let to8 = |x: f32| (x.clamp(0.0, 1.0) * 255.0) as u8;
    egui::Color32::from_rgb(to8(c[0]), to8(c[1]), to8(c[2]))
}

#[cfg(test)]
mod degraded_tests {
    /// The height the notes take in a panel 300 points wide.
    fn height(n: usize) -> f32 {
        let ctx = egui::Context::default();
        let input = egui::RawInput {
            screen_rect: Some(egui::Rect::from_min_size(
                egui::Pos2::ZERO,
                egui::vec2(300.0, 800.0),
            )),
            ..Default::default()
        };
        let notes: Vec<String> = (0..n)
            .map(|i| format!("note {i}: a feature this device cannot run, said in a sentence"))
            .collect();
        let mut h = 0.0;
        for _ in 0..2 {
            let mut out = ctx.run_ui(input.clone(), |ui| {
                let top = ui.cursor().top();
                super::degraded_notes(ui, &notes);
                h = ui.cursor().top() - top;
            });
            out.textures_delta.clear();
        }
        h
    }

    #[test]
    fn many_notes_fold_into_one_line() {
        let (none, one, five) = (height(0), height(1), height(5));
        assert!(none < 1.0, "{none}");
        assert!(one > 5.0, "{one}");
        // Folded: one row (the heading), not five wrapped notes.
        assert!(
            five < 1.5 * one,
            "five notes take {five} against one's {one}"
        );
    }
}

#[cfg(test)]
mod rect_tests {
    /// The atlas window of a paged plan outlines every page, every coarse page (labelled with
    /// its scale) and the fallback map, each at its own rectangle.
    #[test]
    fn the_atlas_window_outlines_pages_coarse_pages_and_the_fallback() {
        use crate::math::plan::pages::PageNeeds;
        let plan = crate::math::pages::test_plan();
        let g = 4u32;
        let need = vec![[1.0f32, 1.0]; plan.subdivisions.len() * (g * g) as usize];
        let paged = plan.with_pages(
            &PageNeeds {
                grid: g,
                need,
                cells: Vec::new(),
            },
            false,
        );
        let pages = paged.pages.as_ref().expect("pages");
        let coarse: Vec<_> = pages.coarse.iter().flatten().collect();
        assert!(!coarse.is_empty() && !pages.pages.is_empty());
        let infos = super::rect_infos(&paged);
        assert_eq!(
            infos.len(),
            pages.pages.len() + coarse.len() + usize::from(paged.fallback.is_some())
        );
        for c in coarse {
            let info = infos
                .iter()
                .find(|i| i.rect == *c)
                .expect("a coarse page outlined");
            assert!(
                info.page && info.label.contains("coarse 1/"),
                "{}",
                info.label
            );
        }
    }
}
