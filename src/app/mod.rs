//! The demo's frame, the same natively and in the browser: [`App`] owns the settings, the scene
//! on the GPU, the camera rig, the stable planner, the renderer and the figures, and
//! [`App::frame`] turns them into one rendered frame and its [`LiveFigures`]. The shells only
//! translate: the browser's (`platform::web`) its events, URL and egui textures; native tests
//! drive it directly. Above `ui` (it fills the panel's figures) and `render`; no egui, no
//! window.

mod compare;
pub mod observer;
mod paging;
pub mod plan_bench;
pub mod rig;

use crate::math::build::samples;
use crate::math::error::observer::Overlay;
use crate::math::{Camera, Fit, ShadowPlan, Stabilizer, build_plan_samples_next};
use crate::render::{FrameStats, GpuScene, RenderSettings, Renderer, ViewMode};
use crate::scene::{Scene, SceneKind};
use crate::ui::{self, AppSettings, CameraMode, LiveFigures};

pub use crate::math::pages::next_scale;
pub use crate::ui::RigInput;
pub use rig::CameraRig;

/// The demo's state from frame to frame.
pub struct App {
    /// Everything the panel edits (and the URL holds).
    pub settings: AppSettings,
    /// The scene.
    pub scene: Scene,
    gpu_scene: GpuScene,
    /// The device's queue, for the uploads of scenes loaded or rebuilt later.
    queue: wgpu::Queue,
    /// The renderer.
    pub renderer: Renderer,
    /// Orbit and fly camera.
    pub rig: CameraRig,
    /// The observer view's frozen camera and orbit, while [`AppSettings::observer`] is on.
    pub observer: Option<observer::Observer>,
    /// The one subdivision the observer view draws (all where `None`).
    pub observer_only: Option<usize>,
    /// The samples the last plan was fitted to: the observer, turned on, freezes them with
    /// the camera.
    fit_samples: Option<(samples::Samples, bool)>,
    stabilizer: Stabilizer,
    /// The figures of the last frame.
    pub figures: LiveFigures,
    /// What the last frame had to say (an atlas clamped, a plan refused), for the panel.
    pub frame_messages: Vec<String>,
    /// The renderer's statistics of the last frame (what was drawn).
    pub stats: Option<FrameStats>,
    /// Why the last scene asked for was not loaded, repeated in every frame's messages.
    scene_message: Option<String>,
    /// What the renderer turned off because this adapter refused it (one line each).
    device_notes: Vec<String>,
    /// The size of the last frame's image.
    last_size: (u32, u32),
    /// The scene kind and detail the scene was built from.
    built: (SceneKind, u32),
    /// Whether the last frame's plan was stable.
    was_stable: bool,
    /// Native: the figures read back (blocking) after the last frame, for the next one.
    #[cfg(not(target_arch = "wasm32"))]
    readback: Readback,
    /// The targets' colour format (the compare view's renderer is made for it).
    color_format: wgpu::TextureFormat,
    /// The compare view's other method, made on first use ([`App::frame_compare`]).
    compare: Option<compare::Compare>,
    /// The last frame's plan camera and view camera: the compare view's half is drawn from
    /// them.
    last_cameras: Option<(Camera, Camera)>,
    /// Frames since the best other method was last predicted (the tour's last step).
    since_best: u32,
    /// The pages' state from frame to frame ([`paging`]).
    paging: paging::Paging,
}

/// What native frames read back after they are rendered (the browser reads asynchronously).
#[cfg(not(target_arch = "wasm32"))]
#[derive(Clone, Debug, Default)]
struct Readback {
    visible: Option<(f64, f64)>,
    samples: Option<crate::render::sample_bounds::SampleRead>,
    measured: Option<crate::render::error::ErrorStats>,
    shimmer: Option<crate::render::shimmer::ShimmerCounts>,
    pass: Option<crate::render::PassTimes>,
}

impl App {
    /// The app with `settings`, its scene built and uploaded, rendering into targets of
    /// `color_format`. Fails only where the scene does not fit the device.
    pub fn new(
        device: &wgpu::Device,
        queue: &wgpu::Queue,
        color_format: wgpu::TextureFormat,
        settings: AppSettings,
    ) -> Result<Self, String> {
        let scene = Scene::build(settings.scene, settings.detail);
        Self::with_scene(device, queue, color_format, settings, scene)
    }

    /// [`App::new`] with a scene built elsewhere (a glTF file); it is kept until the settings'
    /// scene kind or detail change.
    pub fn with_scene(
        device: &wgpu::Device,
        queue: &wgpu::Queue,
        color_format: wgpu::TextureFormat,
        settings: AppSettings,
        scene: Scene,
    ) -> Result<Self, String> {
        let gpu_scene = GpuScene::new(device, queue, &scene)?;
        Ok(Self {
            queue: queue.clone(),
            rig: CameraRig::from_scene(&scene),
            observer: None,
            observer_only: None,
            fit_samples: None,
            built: (settings.scene, settings.detail),
            was_stable: settings.method.stable,
            settings,
            scene,
            gpu_scene,
            renderer: Renderer::new(device, queue, color_format),
            stabilizer: Stabilizer::default(),
            figures: LiveFigures::default(),
            frame_messages: Vec::new(),
            stats: None,
            scene_message: None,
            device_notes: Vec::new(),
            last_size: (0, 0),
            #[cfg(not(target_arch = "wasm32"))]
            readback: Readback::default(),
            color_format,
            compare: None,
            last_cameras: None,
            since_best: 0,
            paging: paging::Paging::default(),
        })
    }

    /// Starts over from `settings` (a new URL): the scene rebuilt, the camera at its default.
    pub fn reset(&mut self, device: &wgpu::Device, settings: AppSettings) {
        self.settings = settings;
        self.rebuild_scene(device);
        self.reset_camera();
    }

    /// Rebuilds the scene where the settings' kind or detail changed, or when `force`.
    pub fn sync_scene(&mut self, device: &wgpu::Device, force: bool) {
        if force || self.built != (self.settings.scene, self.settings.detail) {
            self.rebuild_scene(device);
        }
    }

    /// Loads a glTF model (`.glb`, or `.gltf` with embedded buffers) from its bytes, read from
    /// a file named `name`: it becomes the scene, with the camera at its default. Where the
    /// file is broken or too large for the device, the current scene is kept and the error,
    /// one line naming the file, is in every frame's messages until a scene loads. What the
    /// import left out (a texture it could not decode) is said there the same way.
    pub fn load_gltf(&mut self, device: &wgpu::Device, name: &str, bytes: &[u8]) {
        let loaded =
            crate::scene::gltf_import::load(bytes, crate::scene::gltf_import::BufferSource::None)
                .and_then(|scene| GpuScene::new(device, &self.queue, &scene).map(|g| (scene, g)));
        match loaded {
            Ok((scene, gpu_scene)) => {
                self.settings.scene = SceneKind::Gltf;
                let notes = (!scene.notes.is_empty())
                    .then(|| format!("{name}: {}", scene.notes.join("; ")));
                self.install(scene, gpu_scene);
                self.scene_message = notes;
                self.reset_camera();
            }
            Err(e) => self.scene_message = Some(format!("{name}: {e}; the scene is kept")),
        }
    }

    /// Builds and uploads the settings' scene; where it does not fit the device, keeps the
    /// current one (and its settings) and says why in every frame's messages until a scene
    /// fits. A loaded model has no detail to rebuild at: it stays.
    fn rebuild_scene(&mut self, device: &wgpu::Device) {
        if self.settings.scene == SceneKind::Gltf && self.scene.kind == SceneKind::Gltf {
            self.built = (SceneKind::Gltf, self.settings.detail);
            return;
        }
        let scene = Scene::build(self.settings.scene, self.settings.detail);
        match GpuScene::new(device, &self.queue, &scene) {
            Ok(gpu_scene) => self.install(scene, gpu_scene),
            Err(e) => {
                (self.settings.scene, self.settings.detail) = self.built;
                self.scene_message = Some(format!("{e}; the scene is kept"));
            }
        }
        self.stabilizer.reset();
    }

    /// Makes `scene` (uploaded as `gpu_scene`) the app's, built from the settings' kind and
    /// detail, and clears the message of a scene that did not load.
    fn install(&mut self, scene: Scene, gpu_scene: GpuScene) {
        self.scene = scene;
        self.gpu_scene = gpu_scene;
        // Marks of another scene's pixels serve no plan of this one.
        self.paging.held = None;
        self.built = (self.settings.scene, self.settings.detail);
        self.scene_message = None;
        // The frozen camera was the old scene's: the observer freezes the new one's.
        self.observer = None;
        // The samples were the old scene's pixels: the new one's first frames fit to its
        // visible depth until its own are read.
        self.fit_samples = None;
        #[cfg(not(target_arch = "wasm32"))]
        {
            self.readback.samples = None;
        }
        self.renderer.forget_samples();
        // The compare view's samples and choices were the old scene's too.
        self.compare = None;
    }

    /// The camera back at the scene's default.
    pub fn reset_camera(&mut self) {
        self.rig = CameraRig::from_scene(&self.scene);
        self.stabilizer.reset();
        if let Some(c) = &mut self.compare {
            c.forget();
        }
    }

    /// One frame of input: the rig moves, a playing path advances (a loop a minute).
    pub fn advance(&mut self, input: &RigInput) {
        let s = &mut self.settings;
        match &mut self.observer {
            Some(o) => o.apply(input, self.scene.bounds.diagonal()),
            None => self
                .rig
                .apply(s.camera, input, self.scene.bounds.diagonal()),
        }
        if s.camera == CameraMode::Path && s.playing {
            s.path_t = (s.path_t + input.dt / 60.0).rem_euclid(1.0);
        }
    }

    /// The plan's camera, the camera the frame is seen from, and the visible depth range the
    /// plan is fitted to. Both cameras are the rig's, except in the observer view: it freezes
    /// the rig's camera and its depth range when turned on (the plan is built for them) and
    /// sees them from its orbit; turned off, it lets go.
    fn cameras(&mut self, size: (u32, u32)) -> (Camera, Camera, Option<(f64, f64)>) {
        let reach = self.scene.bounds.diagonal();
        let visible = self
            .visible_depth()
            .filter(|_| self.settings.render.depth_range);
        if !self.settings.observer {
            self.observer = None;
        } else if self.observer.is_none() {
            let frozen = self.camera(size);
            self.observer = Some(observer::Observer::new(&frozen, visible, reach));
        }
        match &self.observer {
            Some(o) => (o.frozen_camera(size), o.camera(size, reach), o.visible),
            None => {
                let c = self.camera(size);
                (c, c, visible)
            }
        }
    }

    /// The render settings of this frame: shimmer measured live while a path plays (and in
    /// its view); in the observer view nothing measured (the figures are the frozen camera's,
    /// not the observer's) and no depth fitted.
    fn frame_render_settings(&self) -> RenderSettings {
        let s = &self.settings;
        let playing = s.camera == CameraMode::Path && s.playing;
        let observing = self.observer.is_some();
        RenderSettings {
            shimmer: (s.render.shimmer || playing) && !observing,
            measure: s.render.measure && !observing,
            depth_range: s.render.depth_range && !observing,
            sample_bounds: s.render.sample_bounds && !observing,
            ..s.render
        }
    }

    /// The camera of this frame for an image of `size` pixels.
    pub fn camera(&self, size: (u32, u32)) -> Camera {
        let aspect = f64::from(size.0) / f64::from(size.1.max(1));
        self.rig.camera(
            self.settings.camera,
            &self.scene,
            self.settings.path_t,
            aspect,
            f64::from(size.1.max(1)),
        )
    }

    /// Renders one frame into `target` (of `size` pixels) and fills [`App::figures`]: the
    /// plan (stable where asked), the frame, and the figures measured so far (natively those of
    /// this frame, in the browser a few frames late). Returns the plan.
    pub fn frame(
        &mut self,
        device: &wgpu::Device,
        queue: &wgpu::Queue,
        target: &wgpu::TextureView,
        size: (u32, u32),
    ) -> Option<ShadowPlan> {
        self.frame_messages.clear();
        self.frame_messages.extend(self.scene_message.clone());
        self.last_size = size;
        self.stats = None;
        let mut method = self.settings.method;
        if method.stable != self.was_stable {
            // The panel's rebuild count is of the stable plans since they were turned on.
            self.stabilizer.reset();
            self.was_stable = method.stable;
        }
        let clamped = clamp_atlas(&mut method, self.renderer.max_atlas(), "atlas");
        method.vsm_scale = self.paging.memory.vsm_scale;
        self.frame_messages.extend(clamped);
        let (camera, view_camera, visible) = self.cameras(size);
        self.last_cameras = Some((camera, view_camera));
        let light = self.settings.light(&camera);
        let t0 = now_ms();
        let fitted = self.sample_fit(&camera, &light, &method);
        let fit = match (&fitted, visible) {
            (Some(_), _) => Fit::Samples,
            (None, Some(_)) => Fit::Visible,
            (None, None) => Fit::Bounds,
        };
        let plan = match fitted {
            Some(plan) => plan,
            None => {
                self.stabilizer
                    .plan(&camera, &light, Some(&self.scene.bounds), visible, &method)
            }
        };
        let plan_us = (now_ms() - t0) * 1e3;
        let plan = match plan {
            Ok(plan) => self.paged_plan(plan, &method, (&camera, &light, visible)),
            Err(e) => {
                self.frame_messages
                    .push(format!("cannot build the shadow plan: {e}"));
                return None;
            }
        };
        let render = self.frame_render_settings();
        let overlay = self
            .observer
            .is_some()
            .then(|| Overlay::new(&plan, &camera, self.observer_only));
        self.renderer.set_overlay(device, overlay);
        let t0 = now_ms();
        let stats = match self.renderer.render(
            device,
            queue,
            target,
            size,
            &self.gpu_scene,
            &plan,
            &view_camera,
            &render,
        ) {
            Ok(stats) => stats,
            Err(e) => {
                self.frame_messages.push(e);
                return None;
            }
        };
        self.device_notes.extend(self.renderer.take_notes());
        #[cfg(not(target_arch = "wasm32"))]
        self.read_back(device, &render);
        let f = &mut self.figures;
        f.frame_ms = now_ms() - t0;
        f.subdivisions = plan.subdivisions.len();
        f.subdivisions_drawn = stats.subdivisions_drawn;
        f.overdraw = stats.overdraw;
        f.pages = plan.pages.as_ref().map(|p| {
            (
                p.pages.len(),
                p.coarse.iter().flatten().count(),
                stats.pages_kept,
            )
        });
        f.plan_us = plan_us;
        f.predicted_max_m = plan.predicted_max_m;
        f.predicted_max_m_paper = plan.predicted_max_m_paper;
        f.choice = plan.choice.why.clone();
        f.fit = Some((plan.near, plan.far, fit));
        f.teach = self
            .settings
            .teach_window
            .then(|| ui::teach::teaching_data(&plan, &camera));
        f.atlas_size = stats.atlas_size;
        f.rects = ui::rect_infos(&plan);
        f.left_out = left_out_line(&stats);
        self.stats = Some(stats);
        f.stable_rebuilds = method
            .stable
            .then_some((self.stabilizer.frames, self.stabilizer.rebuilds));
        self.measured_figures(&render);
        self.predict_best_other(&camera, &light, visible);
        Some(plan)
    }

    /// Native: the full error statistics measured in the last frame (measurement on).
    #[cfg(not(target_arch = "wasm32"))]
    pub fn error_stats(&self) -> Option<crate::render::error::ErrorStats> {
        self.readback.measured
    }

    /// The plan fitted to the pixels of an earlier frame (natively the last, in the browser a
    /// few frames old), widened by the camera's motion since ([`samples::widening`]); `None`
    /// where the settings do not ask for it, the plan is stable, no samples were read yet or
    /// they hold no pixel, or the camera's lens changed since. The observer's plan is fitted
    /// to the samples frozen with its camera.
    fn sample_fit(
        &mut self,
        camera: &Camera,
        light: &crate::math::Light,
        method: &crate::math::MethodSettings,
    ) -> Option<Result<ShadowPlan, crate::math::PlanError>> {
        if !self.settings.render.sample_bounds || method.stable {
            self.fit_samples = None;
            return None;
        }
        if self.observer.is_none() {
            self.fit_samples = self.widened_samples(camera);
        }
        let (s, moved) = self.fit_samples.as_ref()?;
        let bounds = &self.scene.bounds;
        fit_to_samples(
            s,
            *moved,
            (camera, light, bounds),
            method,
            &mut self.stabilizer,
        )
    }

    /// The samples of an earlier frame widened for `camera`, and whether it moved since (see
    /// [`App::sample_fit`]).
    fn widened_samples(&self, camera: &Camera) -> Option<(samples::Samples, bool)> {
        #[cfg(not(target_arch = "wasm32"))]
        let read = self.readback.samples.as_ref();
        #[cfg(target_arch = "wasm32")]
        let read = self.renderer.last_samples();
        widened(read, camera, paging::paged(&self.settings.method))
    }

    /// The visible depth range of an earlier frame.
    fn visible_depth(&self) -> Option<(f64, f64)> {
        #[cfg(not(target_arch = "wasm32"))]
        return self.readback.visible;
        #[cfg(target_arch = "wasm32")]
        return self.renderer.visible_depth();
    }

    /// Native: reads the frame's figures back, blocking (the browser cannot block).
    #[cfg(not(target_arch = "wasm32"))]
    fn read_back(&mut self, device: &wgpu::Device, render: &RenderSettings) {
        self.readback = Readback::read(&self.renderer, device, render);
    }

    /// The measured figures: GPU pass times, the error m, the live shimmer.
    fn measured_figures(&mut self, render: &RenderSettings) {
        #[cfg(not(target_arch = "wasm32"))]
        let (pass, measured, shimmer) = (
            self.readback.pass,
            self.readback.measured,
            self.readback.shimmer,
        );
        #[cfg(target_arch = "wasm32")]
        let (pass, measured, shimmer) = (
            self.renderer.last_pass_times(),
            self.renderer.last_error_stats(),
            self.renderer.last_shimmer(),
        );
        let live = render.shimmer || render.view == ViewMode::Shimmer;
        let f = &mut self.figures;
        f.pass_ms = pass.map(|t| (t.shadow_ms, t.main_ms));
        f.compute_ms = pass.map_or((None, None), |t| (t.samples_ms, t.marks_ms));
        let atlas = f.atlas_size;
        f.measured_m = measured.filter(|_| render.measure).map(|e| {
            let storage = crate::math::error::texel::storage_factor(e.max_m, atlas, e.pixels);
            (e.max_m, e.p95_m, storage)
        });
        f.shimmer = shimmer
            .filter(|_| live)
            .map(|c| (c.flip_rate(), c.seen_both));
        if let (Some(teach), Some(e)) = (&mut f.teach, measured.filter(|_| render.measure)) {
            teach.storage = f.measured_m.map(|m| m.2);
            for (r, &m) in teach.regions.iter_mut().zip(&e.max_m_by_subdivision) {
                r.measured_m = (m > 0.0).then_some(m);
            }
        }
    }
}

#[cfg(not(target_arch = "wasm32"))]
impl Readback {
    /// What `r`'s last frame, rendered with `render`, measured (blocking).
    fn read(r: &Renderer, device: &wgpu::Device, render: &RenderSettings) -> Self {
        Self {
            visible: render
                .depth_range
                .then(|| r.read_visible_depth(device))
                .flatten(),
            samples: render
                .sample_bounds
                .then(|| r.read_samples(device))
                .flatten(),
            measured: render.measure.then(|| r.read_error_stats(device)).flatten(),
            shimmer: r.read_shimmer(device),
            pass: r.read_pass_times(device),
        }
    }
}

/// The samples `read` of an earlier frame widened for `camera`, and whether it moved since.
fn widened(
    read: Option<&crate::render::sample_bounds::SampleRead>,
    camera: &Camera,
    paged: bool,
) -> Option<(samples::Samples, bool)> {
    let read = read?;
    // A paged plan is drawn a frame after it is marked: widened for two frames.
    if paged {
        samples::for_camera_ahead(&read.samples, &read.camera, camera)
    } else {
        samples::for_camera(&read.samples, &read.camera, camera)
    }
}

/// The plan of `method` fitted to the samples `s` (of an earlier frame where `moved`), from
/// the choices `stabilizer` remembers; `None` where that plan cannot be drawn from them.
fn fit_to_samples(
    s: &samples::Samples,
    moved: bool,
    (camera, light, bounds): (&Camera, &crate::math::Light, &crate::math::Aabb),
    method: &crate::math::MethodSettings,
    stabilizer: &mut Stabilizer,
) -> Option<Result<ShadowPlan, crate::math::PlanError>> {
    let memory = &mut stabilizer.choices;
    // A paged plan keeps the fallback map: its tiles without a page take it.
    let fallback = moved || paging::paged(method);
    let plan = build_plan_samples_next(camera, light, Some(bounds), s, method, fallback, memory);
    match plan {
        Ok(p) if !samples::drawable(&p, moved) => None,
        p => Some(p),
    }
}

/// Lowers `method`'s atlas to `max` (the device's largest) where it is larger, and says so
/// (`what`: whose atlas).
fn clamp_atlas(method: &mut crate::math::MethodSettings, max: u32, what: &str) -> Option<String> {
    let asked = method.atlas_size;
    (asked > max).then(|| {
        method.atlas_size = max;
        format!("{what} {asked} is larger than this device allows; using {max}")
    })
}

/// The panel's line of what a frame left out ([`crate::render::LeftOut`]).
fn left_out_line(stats: &FrameStats) -> String {
    let l = &stats.left_out;
    let mut parts = Vec::new();
    if l.empty_subdivisions > 0 {
        parts.push(format!(
            "{} empty subdivisions ({:.0}% of the atlas to the rest)",
            l.empty_subdivisions,
            100.0 * l.texels_handed
        ));
    }
    if l.splits_not_kept > 0 {
        parts.push(format!("{} splits that do not pay", l.splits_not_kept));
    }
    parts.push(format!(
        "{} caster renderings culled, {} objects out of view",
        l.culled.0, l.culled.1
    ));
    if !l.features_off.is_empty() {
        parts.push(format!("off: {}", l.features_off.join(", ")));
    }
    parts.join("; ")
}

impl App {
    /// The size in pixels of the last frame's image.
    pub fn last_size(&self) -> (u32, u32) {
        self.last_size
    }

    /// Bytes of GPU memory held: the scene's buffers and the renderer's.
    pub fn gpu_bytes(&self) -> (u64, u64) {
        (self.gpu_scene.gpu_bytes(), self.renderer.gpu_bytes())
    }

    /// What this device cannot do that the demo would, one line each, for the panel.
    pub fn degraded(&self, webgl: bool) -> Vec<String> {
        let r = &self.renderer;
        let mut notes = Vec::new();
        if !r.has_compute() {
            notes.push(
                "no compute shaders: the error m is not measured (the error view still shows it), \
                 and plans are fitted to the scene bounds only (not to the pixels drawn nor to \
                 their depth range)"
                    .into(),
            );
        }
        // Where the limits allow the probes but the adapter refused them, its note (below)
        // says so instead.
        if !r.has_probes() {
            notes.push(
                "no compute shaders or too few storage buffers: no live shimmer figure, and the \
                 shimmer view shows the final image only"
                    .into(),
            );
        }
        if !r.has_timestamps() {
            notes.push("no GPU timestamp queries: pass times are not measured".into());
        }
        notes.extend(self.device_notes.iter().cloned());
        if r.max_atlas() < crate::math::MethodSettings::MAX_ATLAS {
            notes.push(format!(
                "shadow atlas limited to {0} x {0} by this device",
                r.max_atlas()
            ));
        }
        if webgl {
            notes.push("WebGL2 fallback: this browser has no WebGPU".into());
        }
        notes
    }

    /// The page's status attributes after a frame (`platform::web` writes them on `#status` for the
    /// browser test): the method, view, subdivision count, fit (`samples`, `visible` or `bounds`),
    /// the 3D view's size in pixels (`WxH`), whether the plan left something out, stable plans, the
    /// live flip rate, the measured max m (`none` where not measured), the scene's triangles, the
    /// frame time and the plan's CPU time (microseconds); the compare view's method (`none` where
    /// it is off or was not drawn), its subdivisions and atlas; the plan's pages (drawn or kept
    /// by the page cache; 0 for a plan without pages) and whether the frame asked for pages and
    /// could not page (`data-pages-off`: it said so in the one line `paging::pages_off` gives).
    pub fn status_attributes(&self) -> Vec<(&'static str, String)> {
        let (s, f) = (&self.settings, &self.figures);
        let flag = |b: bool| if b { "1" } else { "0" }.to_string();
        let or_none = |v: Option<f64>| v.map_or_else(|| "none".to_string(), |x| format!("{x}"));
        let fit = f.fit.map_or("bounds", |(_, _, fit)| fit.name());
        vec![
            ("data-method", s.method.method.name().to_string()),
            ("data-view", s.render.view.name().to_string()),
            ("data-subdivisions", f.subdivisions.to_string()),
            ("data-fit", fit.to_string()),
            (
                "data-size",
                format!("{}x{}", self.last_size.0, self.last_size.1),
            ),
            ("data-left-out", flag(!f.choice.is_empty())),
            ("data-adaptive", flag(s.method.adaptive)),
            ("data-k", s.method.k.to_string()),
            ("data-stable", flag(s.method.stable)),
            ("data-flips", or_none(f.shimmer.map(|(r, _)| r))),
            ("data-measured-m", or_none(f.measured_m.map(|(m, _, _)| m))),
            ("data-triangles", self.scene.triangle_count().to_string()),
            ("data-scene", s.scene.name().to_string()),
            ("data-frame-ms", format!("{:.1}", f.frame_ms)),
            ("data-plan-us", format!("{:.0}", f.plan_us)),
            (
                "data-compare",
                f.compare.as_ref().map_or("none", |c| c.method).to_string(),
            ),
            (
                "data-compare-subdivisions",
                f.compare.as_ref().map_or(0, |c| c.subdivisions).to_string(),
            ),
            (
                "data-compare-atlas",
                f.compare.as_ref().map_or(0, |c| c.atlas).to_string(),
            ),
            ("data-pages", f.pages.map_or(0, |p| p.0).to_string()),
            ("data-pages-off", flag(f.pages_off)),
        ]
    }
}

/// Milliseconds on a monotonic clock (the browser's `performance.now()` in wasm).
pub fn now_ms() -> f64 {
    #[cfg(not(target_arch = "wasm32"))]
    {
        static START: std::sync::OnceLock<std::time::Instant> = std::sync::OnceLock::new();
        START
            .get_or_init(std::time::Instant::now)
            .elapsed()
            .as_secs_f64()
            * 1e3
    }
    #[cfg(target_arch = "wasm32")]
    {
        web_sys::window()
            .and_then(|w| w.performance())
            .map(|p| p.now())
            .unwrap_or(0.0)
    }
}
