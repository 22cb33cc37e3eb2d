//! The browser shell (wasm32 only): eframe runs the egui panel on the page's canvas; the 3D view
//! and the atlas view are rendered by [`crate::render::Renderer`] into off-screen textures that
//! egui shows. WebGPU where the browser has it, WebGL2 otherwise (wgpu picks; what WebGL2
//! cannot do is listed in the panel).
//!
//! The page (index.html) reads `#status` for the state of the app: `data-state` (`running`,
//! `error`), `data-backend`, `data-adapter`, `data-frames`, `data-method`, `data-view`,
//! `data-subdivisions`, `data-errors`, `data-left-out` (`1` when the plan left out splits or fell
//! back to the uniform map), `data-adaptive` (`1` with the adaptive choice on), `data-k`,
//! `data-hash` (the URL fragment last applied, without its `#`, as the page was given it, before
//! the app wrote its own form back) and `data-hash-frame` (the frame count when it was applied: a
//! frame counted later is drawn with it), `data-size` (the 3D view's pixels, `WxH`), `data-fit`
//! (`samples` when the plan was fitted to an earlier frame's pixels, `visible` when to the visible
//! depth range, else `bounds`), `data-stable` (`1` with stable plans), `data-flips` (the live flip
//! rate, or `none`), `data-measured-m` (the measured max m, or `none`), `data-triangles` (the
//! scene's), `data-frame-ms` (the last frame's CPU time), `data-plan-us` (the last frame's plan,
//! microseconds), `data-scene`, `data-compare` (the compare view's other method, or `none`),
//! `data-compare-subdivisions`, `data-compare-atlas`, `data-pages` (the plan's pages, drawn or kept
//! by the page cache; 0 for a plan without pages), `data-pages-off` (`1` where the frame asked
//! for pages and could not page: no compute shaders, or the fit to the samples off), `data-messages` (how many the panel shows),
//! and `data-plan-bench` (with `?planbench=N` in the URL: the plan benchmark's rows,
//! [`crate::app::plan_bench`], as JSON, written once after the second frame). The browser test
//! relies on them.
//!
//! glTF models load from the page's file input (`#gltf-file`, read by `web/main.js`, handed
//! to [`load_model`]) or by dropping a file on the page; a broken file is a one-line message in
//! the panel and the scene is kept. The importer guards the `gltf` crate's known panics by
//! checking the document first (`scene::gltf_check`); in the browser a panic cannot be caught
//! (wasm aborts), so that check is what stands between a hostile file and the page. The frame itself is [`crate::app::App`]'s, the same as natively.

use std::sync::Arc;

use wasm_bindgen::prelude::*;

mod offscreen;
mod page;

use offscreen::Offscreen;
use page::{location_hash, status};

use crate::app::App;
use crate::render::Renderer;
use crate::ui::{self, AppSettings, LiveFigures};

/// Queues a glTF model's bytes, read by the page from a file named `name`, for the next frame.
#[wasm_bindgen]
pub fn load_model(name: String, bytes: Vec<u8>) {
    page::queue_model(name, Ok(bytes));
}

/// Starts the app on the canvas with id `canvas_id`.
#[wasm_bindgen]
pub async fn start(canvas_id: String) -> Result<(), JsValue> {
    eframe::WebLogger::init(log::LevelFilter::Warn).ok();
    let document = web_sys::window()
        .and_then(|w| w.document())
        .ok_or("no document")?;
    let canvas = document
        .get_element_by_id(&canvas_id)
        .ok_or_else(|| format!("no element with id '{canvas_id}'"))?
        .dyn_into::<web_sys::HtmlCanvasElement>()?;
    let mut options = eframe::WebOptions::default();
    if let egui_wgpu::WgpuSetup::CreateNew(setup) = &mut options.wgpu_options.wgpu_setup {
        setup.device_descriptor = Arc::new(|adapter| wgpu::DeviceDescriptor {
            label: Some("ssm web device"),
            required_features: adapter.features() & Renderer::wanted_features(),
            required_limits: Renderer::wanted_limits(adapter),
            ..Default::default()
        });
    }
    eframe::WebRunner::new()
        .start(
            canvas,
            options,
            Box::new(|cc| Ok(Box::new(WebApp::new(cc)?) as Box<dyn eframe::App>)),
        )
        .await
}

/// The browser shell around [`App`]: the URL, the egui panel and windows, the off-screen
/// textures egui shows, and the page's status element.
struct WebApp {
    app: App,
    url_messages: Vec<String>,
    view: Option<Offscreen>,
    /// The compare view's other half.
    view_b: Option<Offscreen>,
    atlas: Option<Offscreen>,
    last_hash: String,
    last_fragment: String,
    /// The fragment last applied from the URL and the frame count then (`data-hash`,
    /// `data-hash-frame`).
    applied: (String, u64),
    frames: u64,
    problems: crate::render::device_errors::DeviceErrors,
    /// The subdivision of the teaching window's canonical view.
    teach_selected: usize,
    /// The plans per case of the plan benchmark the URL asked for, until it has run.
    plan_bench: Option<usize>,
}

impl WebApp {
    fn new(cc: &eframe::CreationContext<'_>) -> Result<Self, String> {
        let rs = cc
            .wgpu_render_state
            .as_ref()
            .ok_or("this page needs WebGPU or WebGL2, and neither could be started")?;
        let mut info = rs.adapter.get_info();
        if info.name.is_empty() {
            info.name = "adapter not named by the browser".into();
        }
        let backend = match info.backend {
            wgpu::Backend::BrowserWebGpu => "WebGPU".to_string(),
            wgpu::Backend::Gl => "WebGL2".to_string(),
            b => format!("{b:?}"),
        };
        let problems = page::watch_device(&rs.device);
        let mut settings = AppSettings::default();
        let hash = location_hash();
        let mut url_messages = settings.apply_fragment(&hash);
        let plan_bench = page::plan_bench_reps().unwrap_or_else(|e| {
            url_messages.push(e);
            None
        });
        for m in &url_messages {
            log::warn!("{m}");
        }
        let mut app = App::new(
            &rs.device,
            &rs.queue,
            wgpu::TextureFormat::Rgba8Unorm,
            settings,
        )?;
        let degraded = app.degraded(info.backend == wgpu::Backend::Gl);
        status(|el| {
            let _ = el.set_attribute("data-backend", &backend);
            let _ = el.set_attribute("data-adapter", &info.name);
        });
        app.figures = LiveFigures {
            adapter: info.name.clone(),
            backend,
            degraded,
            ..Default::default()
        };
        Ok(Self {
            app,
            url_messages,
            view: None,
            view_b: None,
            atlas: None,
            applied: (hash.clone(), 0),
            last_hash: hash,
            last_fragment: String::new(),
            frames: 0,
            problems,
            teach_selected: 0,
            plan_bench,
        })
    }
}

impl eframe::App for WebApp {
    fn ui(&mut self, ui: &mut egui::Ui, frame: &mut eframe::Frame) {
        let Some(rs) = frame.wgpu_render_state().cloned() else {
            return;
        };
        let start = crate::app::now_ms();
        self.follow_url(&rs);
        self.controls(ui, &rs);
        egui::CentralPanel::default().show(ui, |ui| self.central(ui, &rs));
        self.windows(ui, &rs);
        self.app.figures.frame_ms = crate::app::now_ms() - start;
        self.publish();
        if self.frames >= 2
            && let Some(reps) = self.plan_bench.take()
        {
            run_plan_bench(reps);
        }
        ui.ctx().request_repaint();
    }
}

/// Runs the plan benchmark in this page (it holds the page for a few seconds) and writes its
/// rows to `#status`'s `data-plan-bench`.
fn run_plan_bench(reps: usize) {
    use crate::app::plan_bench;
    let cases = plan_bench::cases();
    // A first pass warms the engine up (wasm starts in a baseline compiler and is optimized
    // as it runs); the second is the one reported.
    let _ = plan_bench::run(&cases, reps, &crate::app::now_ms);
    // A failing plan is reported in place of the rows (the browser test wants every row).
    let json = match plan_bench::run(&cases, reps, &crate::app::now_ms) {
        Ok(rows) => serde_json::to_string(&rows).unwrap_or_default(),
        Err(e) => serde_json::json!({ "error": e }).to_string(),
    };
    status(|el| {
        let _ = el.set_attribute("data-plan-bench", &json);
    });
}

impl WebApp {
    /// Settings shared through the URL: follows edits of the fragment (the URL describes the
    /// whole view: it starts from the defaults).
    fn follow_url(&mut self, rs: &egui_wgpu::RenderState) {
        let hash = location_hash();
        if hash != self.last_hash {
            let mut settings = AppSettings::default();
            self.url_messages = settings.apply_fragment(&hash);
            // A loaded model cannot be named in the URL: one that names no scene keeps it.
            if self.app.settings.scene == crate::scene::SceneKind::Gltf && !hash.contains("scene=")
            {
                settings.scene = crate::scene::SceneKind::Gltf;
            }
            self.applied = (hash.clone(), self.frames);
            self.last_hash = hash;
            self.app.reset(&rs.device, settings);
        }
    }

    /// The messages, dropped files and the control panel, and what its changes rebuild.
    fn controls(&mut self, ui: &mut egui::Ui, rs: &egui_wgpu::RenderState) {
        let mut messages = self.url_messages.clone();
        messages.extend(self.problems.lines());
        messages.extend(self.app.frame_messages.iter().cloned());
        self.app.figures.messages = messages;
        // glTF models dropped on the page or picked with the page's file input.
        for (name, bytes) in page::models(ui) {
            match bytes {
                Ok(bytes) => self.app.load_gltf(&rs.device, &name, &bytes),
                Err(e) => self.url_messages.push(format!("{name}: {e}")),
            }
        }
        let app = &mut self.app;
        // The panel's width is the user's (the resize handle) and never its content's: content
        // wider than it wraps or scrolls sideways (360 points fit the sliders' labels). An egui
        // panel otherwise grows to its widest content and keeps that width, so a figure gaining
        // a digit narrowed the 3D view, whose new aspect dropped the samples the plans are
        // fitted to for some frames (seen in the browser test: 718 -> 711 -> 617 pixels wide as
        // the figures arrived).
        let changes = egui::Panel::left("controls")
            .resizable(true)
            .default_size(360.0)
            .show(ui, |ui| {
                egui::ScrollArea::both()
                    .show(ui, |ui| ui::panel(ui, &mut app.settings, &app.figures))
                    .inner
            })
            .inner;
        if changes.open_model {
            page::open_model_picker();
        }
        self.app.sync_scene(&rs.device, changes.scene);
        if changes.reset_camera {
            self.app.reset_camera();
        }
    }

    /// The 3D view: input, then the app's frame into the view's texture.
    fn central(&mut self, ui: &mut egui::Ui, rs: &egui_wgpu::RenderState) {
        let avail = ui.available_size();
        let ppp = ui.ctx().pixels_per_point();
        let size = (
            ((avail.x * ppp) as u32).clamp(16, 4096),
            ((avail.y * ppp) as u32).clamp(16, 4096),
        );
        Offscreen::ensure(&mut self.view, rs, size, "3d view");
        let (rect, response) = ui.allocate_exact_size(avail, egui::Sense::click_and_drag());
        self.app.advance(&ui::rig_input(ui, &response));
        let Some(view) = &self.view else {
            return;
        };
        if self
            .app
            .frame(&rs.device, &rs.queue, &view.view, view.size)
            .is_some()
        {
            if self.app.settings.compare.is_some() {
                Offscreen::ensure(&mut self.view_b, rs, view.size, "compare view");
                if let Some(b) = &self.view_b {
                    self.app
                        .frame_compare(&rs.device, &rs.queue, &b.view, b.size);
                }
            } else {
                self.view_b = None;
            }
            let uv = |x0: f32, x1: f32| {
                egui::Rect::from_min_max(egui::pos2(x0, 0.0), egui::pos2(x1, 1.0))
            };
            match (&self.app.figures.compare, &self.view_b) {
                (Some(fb), Some(b)) => {
                    // The settings' method on the left half, the compared one on the right,
                    // each the same half of its own full frame.
                    let (left, right) = rect.split_left_right_at_fraction(0.5);
                    ui.painter()
                        .image(view.id, left, uv(0.0, 0.5), egui::Color32::WHITE);
                    ui.painter()
                        .image(b.id, right, uv(0.5, 1.0), egui::Color32::WHITE);
                    let fa = self.app.figures.side(self.app.settings.method.method);
                    ui::compare::labels(ui.painter(), rect, &fa, fb);
                }
                _ => {
                    ui.painter()
                        .image(view.id, rect, uv(0.0, 1.0), egui::Color32::WHITE);
                }
            }
            // The error view's colour scale, as the headless render burns it in.
            if self.app.settings.render.view == crate::render::ViewMode::Error {
                ui::error_legend(ui.painter(), rect);
            }
        }
    }

    /// The teaching and atlas windows.
    fn windows(&mut self, ui: &mut egui::Ui, rs: &egui_wgpu::RenderState) {
        let app = &mut self.app;
        if app.settings.teach_window
            && let Some(data) = &app.figures.teach
        {
            let mut open = true;
            ui::teach::teaching_window(
                ui.ctx(),
                &mut open,
                &mut app.settings,
                &mut self.teach_selected,
                data,
            );
            app.settings.teach_window = open;
        }
        if app.settings.atlas_window {
            Offscreen::ensure(&mut self.atlas, rs, (512, 512), "atlas view");
            if let Some(a) = &self.atlas {
                app.renderer
                    .draw_atlas_view(&rs.device, &rs.queue, &a.view, a.size);
                let mut open = true;
                ui::atlas_window(ui.ctx(), &mut open, a.id, &app.figures);
                app.settings.atlas_window = open;
            }
        }
    }

    /// The URL and the status element's attributes (read by the browser test).
    fn publish(&mut self) {
        self.frames += 1;
        let fragment = self.app.settings.to_fragment();
        if fragment != self.last_fragment {
            page::replace_fragment(&fragment);
            self.last_hash = location_hash();
            self.last_fragment = fragment;
        }
        let errors = self.problems.len();
        let frames = self.frames;
        let messages = self.app.figures.messages.len();
        let attributes = self.app.status_attributes();
        let (hash, hash_frame) = &self.applied;
        status(|el| {
            let _ = el.set_attribute("data-hash", hash.trim_start_matches('#'));
            let _ = el.set_attribute("data-hash-frame", &hash_frame.to_string());
            let _ = el.set_attribute("data-state", "running");
            let _ = el.set_attribute("data-frames", &frames.to_string());
            let _ = el.set_attribute("data-errors", &errors.to_string());
            let _ = el.set_attribute("data-messages", &messages.to_string());
            for (name, value) in &attributes {
                let _ = el.set_attribute(name, value);
            }
        });
    }
}
