//! The browser shell (wasm32 only): eframe runs the egui panel on the page's canvas; the 3D view
//! and the atlas view are rendered by [`crate::render::Renderer`] into off-screen textures that
//! egui shows. WebGPU where the browser has it, WebGL2 otherwise (wgpu picks; what WebGL2
//! cannot do is listed in the panel).
//!
//! The page (index.html) reads `#status` for the state of the app: `data-state` (`running`,
//! `error`), `data-backend`, `data-adapter`, `data-frames`, `data-method`, `data-view`,
//! `data-subdivisions`, `data-errors`, `data-left-out` (`1` when the plan left out splits or
//! fell back to the uniform map), `data-fit` (`visible` when the plan was fitted to the
//! visible depth range, else `bounds`), `data-stable` (`1` with stable plans), `data-flips` (the
//! live flip rate, or `none`), `data-measured-m` (the measured max m, or `none`). The browser
//! test relies on them. The frame itself is [`crate::app::App`]'s, the same as natively.

use std::sync::{Arc, Mutex};

use wasm_bindgen::prelude::*;

use crate::app::{App, RigInput};
use crate::math::MethodSettings;
use crate::render::{Renderer, ViewMode};
use crate::ui::{self, AppSettings, LiveFigures};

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
        setup.device_descriptor = Arc::new(|adapter| {
            let base = if adapter.get_info().backend == wgpu::Backend::Gl {
                wgpu::Limits::downlevel_webgl2_defaults()
            } else {
                wgpu::Limits::default()
            };
            wgpu::DeviceDescriptor {
                label: Some("ssm web device"),
                required_features: adapter.features() & Renderer::wanted_features(),
                required_limits: wgpu::Limits {
                    max_texture_dimension_2d: adapter.limits().max_texture_dimension_2d,
                    ..base
                },
                ..Default::default()
            }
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

/// An off-screen colour texture registered with egui.
struct Offscreen {
    _texture: wgpu::Texture,
    view: wgpu::TextureView,
    id: egui::TextureId,
    size: (u32, u32),
}

/// The browser shell around [`App`]: the URL, the egui panel and windows, the off-screen
/// textures egui shows, and the page's status element.
struct WebApp {
    app: App,
    url_messages: Vec<String>,
    view: Option<Offscreen>,
    atlas: Option<Offscreen>,
    last_hash: String,
    last_fragment: String,
    frames: u64,
    problems: Arc<Mutex<Vec<String>>>,
    /// The subdivision of the teaching window's canonical view.
    teach_selected: usize,
}

fn status(f: impl FnOnce(&web_sys::Element)) {
    if let Some(el) = web_sys::window()
        .and_then(|w| w.document())
        .and_then(|d| d.get_element_by_id("status"))
    {
        f(&el);
    }
}

fn location_hash() -> String {
    web_sys::window()
        .and_then(|w| w.location().hash().ok())
        .unwrap_or_default()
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
        let problems: Arc<Mutex<Vec<String>>> = Arc::default();
        {
            let p = problems.clone();
            rs.device.on_uncaptured_error(Arc::new(move |e| {
                web_sys::console::error_1(&format!("wgpu error: {e}").into());
                if let Ok(mut v) = p.lock() {
                    v.push(format!("GPU error: {e}"));
                }
            }));
            let p = problems.clone();
            rs.device.set_device_lost_callback(move |reason, msg| {
                web_sys::console::error_1(&format!("GPU device lost ({reason:?}): {msg}").into());
                if let Ok(mut v) = p.lock() {
                    v.push(format!(
                        "The GPU device was lost ({reason:?}): {msg}. Reload the page."
                    ));
                }
            });
        }
        let mut settings = AppSettings::default();
        let hash = location_hash();
        let url_messages = settings.apply_fragment(&hash);
        for m in &url_messages {
            log::warn!("{m}");
        }
        let mut app = App::new(
            &rs.device,
            &rs.queue,
            wgpu::TextureFormat::Rgba8Unorm,
            settings,
        );
        let renderer = &app.renderer;
        let mut degraded = Vec::new();
        if !renderer.can_measure() {
            degraded.push(
                "no compute shaders: the error m is not measured (the error view still shows it), \
                 and near/far are fitted to the scene bounds only (no visible depth range)"
                    .into(),
            );
        }
        if !renderer.can_measure() {
            degraded.push(
                "no compute shaders: no live shimmer figure, and the shimmer view shows the \
                 final image only"
                    .into(),
            );
        }
        if !renderer.has_timestamps() {
            degraded.push("no GPU timestamp queries: pass times are not measured".into());
        }
        if renderer.max_atlas() < MethodSettings::MAX_ATLAS {
            degraded.push(format!(
                "shadow atlas limited to {0} x {0} by this device",
                renderer.max_atlas()
            ));
        }
        if info.backend == wgpu::Backend::Gl {
            degraded.push("WebGL2 fallback: this browser has no WebGPU".into());
        }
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
            atlas: None,
            last_hash: hash,
            last_fragment: String::new(),
            frames: 0,
            problems,
            teach_selected: 0,
        })
    }

    fn offscreen(
        slot: &mut Option<Offscreen>,
        rs: &egui_wgpu::RenderState,
        size: (u32, u32),
        label: &str,
    ) {
        if slot.as_ref().is_some_and(|o| o.size == size) {
            return;
        }
        let (texture, view) = crate::render::texture_2d(
            &rs.device,
            label,
            size,
            wgpu::TextureFormat::Rgba8Unorm,
            wgpu::TextureUsages::RENDER_ATTACHMENT | wgpu::TextureUsages::TEXTURE_BINDING,
        );
        let mut egui_renderer = rs.renderer.write();
        let id = match slot.take() {
            Some(old) => {
                egui_renderer.update_egui_texture_from_wgpu_texture(
                    &rs.device,
                    &view,
                    wgpu::FilterMode::Linear,
                    old.id,
                );
                old.id
            }
            None => {
                egui_renderer.register_native_texture(&rs.device, &view, wgpu::FilterMode::Linear)
            }
        };
        *slot = Some(Offscreen {
            _texture: texture,
            view,
            id,
            size,
        });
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
        ui.ctx().request_repaint();
    }
}

impl WebApp {
    /// Settings shared through the URL: follows edits of the fragment (the URL describes the
    /// whole view: it starts from the defaults).
    fn follow_url(&mut self, rs: &egui_wgpu::RenderState) {
        let hash = location_hash();
        if hash != self.last_hash {
            let mut settings = AppSettings::default();
            self.url_messages = settings.apply_fragment(&hash);
            self.last_hash = hash;
            self.app.reset(&rs.device, settings);
        }
    }

    /// The messages, dropped files and the control panel, and what its changes rebuild.
    fn controls(&mut self, ui: &mut egui::Ui, rs: &egui_wgpu::RenderState) {
        let mut messages = self.url_messages.clone();
        if let Ok(p) = self.problems.lock() {
            messages.extend(p.iter().cloned());
        }
        messages.extend(self.app.frame_messages.iter().cloned());
        self.app.figures.messages = messages;
        // The glTF importer is native only (it would push the bundle over its size budget):
        // say so instead of ignoring a dropped file.
        for file in ui.input(|i| i.raw.dropped_files.clone()) {
            self.url_messages.push(format!(
                "{}: glTF files load with `ssm render --gltf` and `ssm bench --gltf`; the \
                 browser build leaves the importer out to stay within its size budget",
                file.path().display()
            ));
        }
        let app = &mut self.app;
        let changes = egui::Panel::left("controls")
            .resizable(true)
            .default_size(300.0)
            .show(ui, |ui| {
                egui::ScrollArea::vertical()
                    .show(ui, |ui| ui::panel(ui, &mut app.settings, &app.figures))
                    .inner
            })
            .inner;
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
        Self::offscreen(&mut self.view, rs, size, "3d view");
        let (rect, response) = ui.allocate_exact_size(avail, egui::Sense::click_and_drag());
        self.app.advance(&rig_input(ui, &response));
        let Some(view) = &self.view else {
            return;
        };
        if self
            .app
            .frame(&rs.device, &rs.queue, &view.view, view.size)
            .is_some()
        {
            ui.painter().image(
                view.id,
                rect,
                egui::Rect::from_min_max(egui::pos2(0.0, 0.0), egui::pos2(1.0, 1.0)),
                egui::Color32::WHITE,
            );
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
                &mut app.settings.teach_page,
                &mut self.teach_selected,
                data,
            );
            app.settings.teach_window = open;
        }
        if app.settings.atlas_window {
            Self::offscreen(&mut self.atlas, rs, (512, 512), "atlas view");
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
            if let Some(h) = web_sys::window().and_then(|w| w.history().ok()) {
                let _ = h.replace_state_with_url(&JsValue::NULL, "", Some(&format!("#{fragment}")));
            }
            self.last_hash = location_hash();
            self.last_fragment = fragment;
        }
        let errors = self.problems.lock().map(|p| p.len()).unwrap_or(0);
        let (frames, method, view, subs) = (
            self.frames,
            self.app.settings.method.method.name(),
            self.app.settings.render.view,
            self.app.figures.subdivisions,
        );
        let fit = match self.app.figures.fit {
            Some((_, _, true)) => "visible",
            _ => "bounds",
        };
        let left_out = if self.app.figures.choice.is_empty() {
            "0"
        } else {
            "1"
        };
        let stable = if self.app.settings.method.stable {
            "1"
        } else {
            "0"
        };
        let flips = self
            .app
            .figures
            .shimmer
            .map_or_else(|| "none".to_string(), |(r, _)| format!("{r}"));
        let measured_m = self
            .app
            .figures
            .measured_m
            .map_or_else(|| "none".to_string(), |(m, _)| format!("{m}"));
        status(|el| {
            let _ = el.set_attribute("data-state", "running");
            let _ = el.set_attribute("data-frames", &frames.to_string());
            let _ = el.set_attribute("data-method", method);
            let _ = el.set_attribute("data-view", view_name(view));
            let _ = el.set_attribute("data-subdivisions", &subs.to_string());
            let _ = el.set_attribute("data-errors", &errors.to_string());
            let _ = el.set_attribute("data-fit", fit);
            let _ = el.set_attribute("data-left-out", left_out);
            let _ = el.set_attribute("data-stable", stable);
            let _ = el.set_attribute("data-flips", &flips);
            let _ = el.set_attribute("data-measured-m", &measured_m);
        });
    }
}

/// This frame's egui input as the camera rig reads it: drag, scroll over the view, time, and
/// W/A/S/D/Q/E.
fn rig_input(ui: &egui::Ui, response: &egui::Response) -> RigInput {
    let drag = response.drag_delta();
    let scroll = if response.hovered() {
        ui.input(|i| i.smooth_scroll_delta.y)
    } else {
        0.0
    };
    let key = |k| {
        if ui.input(|i| i.key_down(k)) {
            1.0
        } else {
            0.0
        }
    };
    use egui::Key;
    RigInput {
        drag: (f64::from(drag.x), f64::from(drag.y)),
        scroll: f64::from(scroll),
        dt: f64::from(ui.input(|i| i.stable_dt)).min(0.1),
        motion: (
            key(Key::W) - key(Key::S),
            key(Key::D) - key(Key::A),
            key(Key::E) - key(Key::Q),
        ),
    }
}

fn view_name(v: ViewMode) -> &'static str {
    v.name()
}
