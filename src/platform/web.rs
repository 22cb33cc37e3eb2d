//! The browser shell (wasm32 only): eframe runs the egui panel on the page's canvas; the 3D view
//! and the atlas view are rendered by [`crate::render::Renderer`] into off-screen textures that
//! egui shows. WebGPU where the browser has it, WebGL2 otherwise (wgpu picks; what WebGL2
//! cannot do is listed in the panel).
//!
//! The page (index.html) reads `#status` for the state of the app: `data-state` (`running`,
//! `error`), `data-backend`, `data-adapter`, `data-frames`, `data-method`, `data-view`,
//! `data-subdivisions`, `data-errors`, `data-left-out` (`1` when the plan left out splits or
//! fell back to the uniform map), `data-fit` (`visible` when the plan was fitted to the
//! visible depth range, else `bounds`). The browser test relies on them.

use std::sync::{Arc, Mutex};

use glam::DVec3;
use wasm_bindgen::prelude::*;

use crate::math::{Camera, MethodSettings, Stabilizer};
use crate::render::{GpuScene, RenderSettings, Renderer, ViewMode};
use crate::scene::Scene;
use crate::ui::{self, AppSettings, CameraMode, LiveFigures};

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

/// Orbit and fly camera state.
#[derive(Clone, Copy)]
struct CameraRig {
    target: DVec3,
    distance: f64,
    position: DVec3,
    yaw: f64,
    pitch: f64,
}

impl CameraRig {
    fn from_scene(scene: &Scene) -> Self {
        let p = scene.camera.position;
        let d = scene.camera.target - p;
        let distance = d.length().max(1e-3);
        let dir = d / distance;
        Self {
            target: scene.camera.target,
            distance,
            position: p,
            yaw: dir.x.atan2(-dir.z),
            pitch: dir.y.clamp(-1.0, 1.0).asin(),
        }
    }

    fn forward(&self) -> DVec3 {
        DVec3::new(
            self.yaw.sin() * self.pitch.cos(),
            self.pitch.sin(),
            -self.yaw.cos() * self.pitch.cos(),
        )
    }
}

struct WebApp {
    settings: AppSettings,
    figures: LiveFigures,
    url_messages: Vec<String>,
    scene: Scene,
    gpu_scene: GpuScene,
    renderer: Renderer,
    view: Option<Offscreen>,
    atlas: Option<Offscreen>,
    rig: CameraRig,
    last_hash: String,
    last_fragment: String,
    frames: u64,
    problems: Arc<Mutex<Vec<String>>>,
    /// The subdivision of the teaching window's canonical view.
    teach_selected: usize,
    /// Plans frame after frame (holds the stable plans' state).
    stabilizer: Stabilizer,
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
        let renderer = Renderer::new(&rs.device, &rs.queue, wgpu::TextureFormat::Rgba8Unorm);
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
        let mut settings = AppSettings::default();
        let hash = location_hash();
        let url_messages = settings.apply_fragment(&hash);
        for m in &url_messages {
            log::warn!("{m}");
        }
        let scene = Scene::build(settings.scene, settings.detail);
        let gpu_scene = GpuScene::new(&rs.device, &scene);
        let rig = CameraRig::from_scene(&scene);
        status(|el| {
            let _ = el.set_attribute("data-backend", &backend);
            let _ = el.set_attribute("data-adapter", &info.name);
        });
        Ok(Self {
            figures: LiveFigures {
                adapter: info.name.clone(),
                backend,
                degraded,
                ..Default::default()
            },
            settings,
            url_messages,
            scene,
            gpu_scene,
            renderer,
            view: None,
            atlas: None,
            rig,
            last_hash: hash,
            last_fragment: String::new(),
            frames: 0,
            problems,
            teach_selected: 0,
            stabilizer: Stabilizer::default(),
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

    fn camera(&mut self, aspect: f64, height_px: f64) -> Camera {
        let pose = &self.scene.camera;
        match self.settings.camera {
            CameraMode::Path => self
                .scene
                .path
                .sample(self.settings.path_t)
                .camera(aspect, height_px),
            CameraMode::Orbit => {
                let eye = self.rig.target - self.rig.forward() * self.rig.distance;
                let mut c = Camera::look_at(eye, self.rig.target, DVec3::Y);
                c.fov_y = pose.fov_y_deg.to_radians();
                c.near = pose.near;
                c.far = pose.far;
                c.aspect = aspect;
                c.height_px = height_px;
                c
            }
            CameraMode::Fly => {
                let mut c = Camera::look_at(
                    self.rig.position,
                    self.rig.position + self.rig.forward(),
                    DVec3::Y,
                );
                c.fov_y = pose.fov_y_deg.to_radians();
                c.near = pose.near;
                c.far = pose.far;
                c.aspect = aspect;
                c.height_px = height_px;
                c
            }
        }
    }

    fn handle_input(&mut self, ui: &egui::Ui, response: &egui::Response) {
        let drag = response.drag_delta();
        let scroll = if response.hovered() {
            ui.input(|i| i.smooth_scroll_delta.y)
        } else {
            0.0
        };
        let dt = f64::from(ui.input(|i| i.stable_dt)).min(0.1);
        let rig = &mut self.rig;
        rig.yaw += f64::from(drag.x) * 0.005;
        rig.pitch = (rig.pitch - f64::from(drag.y) * 0.005).clamp(-1.5, 1.5);
        match self.settings.camera {
            CameraMode::Orbit => {
                rig.distance =
                    (rig.distance * (1.0 - f64::from(scroll) * 0.002)).clamp(0.5, 5000.0);
            }
            CameraMode::Fly => {
                let speed = 0.05 * self.scene.bounds.diagonal() * dt;
                let f = rig.forward();
                let r = f.cross(DVec3::Y).normalize_or_zero();
                let key = |k| ui.input(|i| i.key_down(k));
                let mut m = DVec3::ZERO;
                if key(egui::Key::W) {
                    m += f;
                }
                if key(egui::Key::S) {
                    m -= f;
                }
                if key(egui::Key::D) {
                    m += r;
                }
                if key(egui::Key::A) {
                    m -= r;
                }
                if key(egui::Key::E) {
                    m += DVec3::Y;
                }
                if key(egui::Key::Q) {
                    m -= DVec3::Y;
                }
                rig.position += m * speed + f * f64::from(scroll) * 0.01;
            }
            CameraMode::Path => {
                if self.settings.playing {
                    self.settings.path_t = (self.settings.path_t + dt / 60.0).rem_euclid(1.0);
                }
            }
        }
    }
}

impl eframe::App for WebApp {
    fn ui(&mut self, ui: &mut egui::Ui, frame: &mut eframe::Frame) {
        let Some(rs) = frame.wgpu_render_state().cloned() else {
            return;
        };
        let start = web_time_ms();
        self.follow_url(&rs);
        self.controls(ui, &rs);
        let mut settings = self.settings.method;
        let mut clamp_message = None;
        if settings.atlas_size > self.renderer.max_atlas() {
            clamp_message = Some(format!(
                "atlas {} is larger than this device allows; using {}",
                settings.atlas_size,
                self.renderer.max_atlas()
            ));
            settings.atlas_size = self.renderer.max_atlas();
        }

        egui::CentralPanel::default().show(ui, |ui| self.central(ui, &rs, &settings));
        if let Some(m) = clamp_message {
            self.figures.messages.push(m);
        }
        self.windows(ui, &rs);
        self.figures.frame_ms = web_time_ms() - start;
        self.publish();
        ui.ctx().request_repaint();
    }
}

impl WebApp {
    /// Settings shared through the URL: follows edits of the fragment.
    fn follow_url(&mut self, rs: &egui_wgpu::RenderState) {
        // Settings shared through the URL: follow edits of the fragment.
        let hash = location_hash();
        if hash != self.last_hash {
            // The URL describes the whole view: start from the defaults.
            self.settings = AppSettings::default();
            self.url_messages = self.settings.apply_fragment(&hash);
            self.last_hash = hash;
            self.scene = Scene::build(self.settings.scene, self.settings.detail);
            self.gpu_scene = GpuScene::new(&rs.device, &self.scene);
            self.rig = CameraRig::from_scene(&self.scene);
        }
    }

    /// The messages, dropped files and the control panel, and what its changes rebuild.
    fn controls(&mut self, ui: &mut egui::Ui, rs: &egui_wgpu::RenderState) {
        let mut messages = self.url_messages.clone();
        if let Ok(p) = self.problems.lock() {
            messages.extend(p.iter().cloned());
        }
        self.figures.messages = messages;
        // The glTF importer is native only (it would push the bundle over its size budget):
        // say so instead of ignoring a dropped file.
        for file in ui.input(|i| i.raw.dropped_files.clone()) {
            self.url_messages.push(format!(
                "{}: glTF files load with `ssm render --gltf` and `ssm bench --gltf`; the \
                 browser build leaves the importer out to stay within its size budget",
                file.path().display()
            ));
        }
        let before = (self.settings.scene, self.settings.detail);
        let changes = egui::Panel::left("controls")
            .resizable(true)
            .default_size(300.0)
            .show(ui, |ui| {
                egui::ScrollArea::vertical()
                    .show(ui, |ui| ui::panel(ui, &mut self.settings, &self.figures))
                    .inner
            })
            .inner;
        if changes.scene || before != (self.settings.scene, self.settings.detail) {
            self.scene = Scene::build(self.settings.scene, self.settings.detail);
            self.gpu_scene = GpuScene::new(&rs.device, &self.scene);
        }
        if changes.reset_camera {
            self.rig = CameraRig::from_scene(&self.scene);
        }
    }

    /// The 3D view: input, camera, plan, the frame and its figures.
    fn central(
        &mut self,
        ui: &mut egui::Ui,
        rs: &egui_wgpu::RenderState,
        settings: &MethodSettings,
    ) {
        let avail = ui.available_size();
        let ppp = ui.ctx().pixels_per_point();
        let size = (
            ((avail.x * ppp) as u32).clamp(16, 4096),
            ((avail.y * ppp) as u32).clamp(16, 4096),
        );
        Self::offscreen(&mut self.view, rs, size, "3d view");
        let (rect, response) = ui.allocate_exact_size(avail, egui::Sense::click_and_drag());
        self.handle_input(ui, &response);
        let camera = self.camera(f64::from(size.0) / f64::from(size.1), f64::from(size.1));
        let light = self.settings.light(&camera);
        let t0 = web_time_ms();
        let visible = self
            .renderer
            .visible_depth()
            .filter(|_| self.settings.render.depth_range);
        let plan =
            self.stabilizer
                .plan(&camera, &light, Some(&self.scene.bounds), visible, settings);
        let plan_us = (web_time_ms() - t0) * 1e3;
        match plan {
            Ok(plan) => {
                if let Some(view) = &self.view {
                    // Shimmer is measured live while a path plays (and in its view).
                    let playing = self.settings.camera == CameraMode::Path && self.settings.playing;
                    let render = RenderSettings {
                        shimmer: self.settings.render.shimmer || playing,
                        ..self.settings.render
                    };
                    let stats = self.renderer.render(
                        &rs.device,
                        &rs.queue,
                        &view.view,
                        view.size,
                        &self.gpu_scene,
                        &plan,
                        &camera,
                        &render,
                    );
                    let stats = match stats {
                        Ok(stats) => stats,
                        Err(e) => {
                            self.figures.messages.push(e);
                            return;
                        }
                    };
                    ui.painter().image(
                        view.id,
                        rect,
                        egui::Rect::from_min_max(egui::pos2(0.0, 0.0), egui::pos2(1.0, 1.0)),
                        egui::Color32::WHITE,
                    );
                    let f = &mut self.figures;
                    f.subdivisions = plan.subdivisions.len();
                    f.subdivisions_drawn = stats.subdivisions_drawn;
                    f.overdraw = stats.overdraw;
                    f.plan_us = plan_us;
                    f.predicted_max_m = plan.predicted_max_m;
                    f.predicted_max_m_paper = plan.predicted_max_m_paper;
                    f.choice = plan.choice.why.clone();
                    f.fit = Some((plan.near, plan.far, visible.is_some()));
                    f.teach = self
                        .settings
                        .teach_window
                        .then(|| ui::teach::teaching_data(&plan, &camera));
                    f.atlas_size = stats.atlas_size;
                    f.rects = ui::rect_infos(&plan);
                    f.pass_ms = self
                        .renderer
                        .last_pass_times()
                        .map(|t| (t.shadow_ms, t.main_ms));
                    let live = render.shimmer || render.view == ViewMode::Shimmer;
                    f.shimmer = self
                        .renderer
                        .last_shimmer()
                        .filter(|_| live)
                        .map(|c| (c.flip_rate(), c.seen_both));
                    f.measured_m = self
                        .renderer
                        .last_error_stats()
                        .filter(|_| render.measure)
                        .map(|e| (e.max_m, e.p95_m));
                    f.stable_rebuilds = settings
                        .stable
                        .then_some((self.stabilizer.frames, self.stabilizer.rebuilds));
                }
            }
            Err(e) => {
                self.figures
                    .messages
                    .push(format!("cannot build the shadow plan: {e}"));
            }
        }
    }

    /// The teaching and atlas windows.
    fn windows(&mut self, ui: &mut egui::Ui, rs: &egui_wgpu::RenderState) {
        if self.settings.teach_window
            && let Some(data) = &self.figures.teach
        {
            let mut open = true;
            ui::teach::teaching_window(
                ui.ctx(),
                &mut open,
                &mut self.settings.teach_page,
                &mut self.teach_selected,
                data,
            );
            self.settings.teach_window = open;
        }
        if self.settings.atlas_window {
            Self::offscreen(&mut self.atlas, rs, (512, 512), "atlas view");
            if let Some(a) = &self.atlas {
                self.renderer
                    .draw_atlas_view(&rs.device, &rs.queue, &a.view, a.size);
                let mut open = true;
                ui::atlas_window(ui.ctx(), &mut open, a.id, &self.figures);
                self.settings.atlas_window = open;
            }
        }
    }

    /// The URL and the status element's attributes (read by the browser test).
    fn publish(&mut self) {
        self.frames += 1;
        let fragment = self.settings.to_fragment();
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
            self.settings.method.method.name(),
            self.settings.render.view,
            self.figures.subdivisions,
        );
        let fit = match self.figures.fit {
            Some((_, _, true)) => "visible",
            _ => "bounds",
        };
        let left_out = if self.figures.choice.is_empty() {
            "0"
        } else {
            "1"
        };
        let stable = if self.settings.method.stable {
            "1"
        } else {
            "0"
        };
        let flips = self
            .figures
            .shimmer
            .map_or_else(|| "none".to_string(), |(r, _)| format!("{r}"));
        let measured_m = self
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

fn view_name(v: ViewMode) -> &'static str {
    v.name()
}

fn web_time_ms() -> f64 {
    web_sys::window()
        .and_then(|w| w.performance())
        .map(|p| p.now())
        .unwrap_or(0.0)
}
