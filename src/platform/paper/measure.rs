//! What the sections measure with: one GPU, renderer and target; the scenes loaded once; each
//! configuration measured once by the bench's own code ([`measure_one`], fitted to the visible
//! depth, its picture kept); and frames of the paper's 2D setting (a frustum of far/near
//! `alpha`, the light perpendicular to the view, a wall for receivers), as
//! `tests/all/error_gpu.rs` makes them.

use std::collections::HashMap;
use std::path::{Path, PathBuf};

use glam::DVec3;
use image::RgbaImage;

use crate::math::{Camera, Fit, Light, Method, MethodSettings, build_plan};
use crate::platform::bench::{Record, Sweep, measure_one, require_measurement};
use crate::platform::headless::{COLOR_FORMAT, Gpu, Target, render_frame};
use crate::platform::progress::{Progress, Style};
use crate::render::error::ErrorStats;
use crate::render::{GpuScene, RenderSettings, Renderer};
use crate::scene::raycast::Raycaster;
use crate::scene::{Scene, SceneKind};

/// A scene on the GPU with its ray caster, camera and visible depth range.
struct Loaded {
    scene: Scene,
    gs: GpuScene,
    rc: Raycaster,
    cam: Camera,
    visible: Option<(f64, f64)>,
}

/// One configuration measured: the bench's record and the measured frame's picture.
#[derive(Clone)]
pub(super) struct Measured {
    /// The bench's record of it.
    pub(super) record: Record,
    /// Its picture.
    pub(super) image: RgbaImage,
}

/// A 2D-setting frame measured: the GPU's statistics and the plan's predictions.
pub(super) struct WallFrame {
    /// The GPU's error statistics.
    pub(super) error: ErrorStats,
    /// The plan's predicted max m (largest extent) and by the paper's per-axis measure.
    pub(super) predicted: (f64, f64),
}

/// The measuring context of `ssm paper`.
pub(super) struct Ctx {
    pub(super) gpu: Gpu,
    pub(super) renderer: Renderer,
    target: Target,
    /// The image size of every measured frame.
    pub(super) size: (u32, u32),
    /// `--quick`.
    pub(super) quick: bool,
    /// The output directory.
    pub(super) out: PathBuf,
    pub(super) progress: Progress,
    scenes: HashMap<SceneKind, Loaded>,
    cache: HashMap<String, Measured>,
    sw: Sweep,
}

/// A method's settings as the paper runs it: exactly the method and `k` asked for (no split
/// left out, no fallback to the uniform map), on an `atlas` side.
pub(super) fn exact(method: Method, k: u32, atlas: u32) -> MethodSettings {
    MethodSettings {
        k,
        atlas_size: atlas,
        adaptive: false,
        ..MethodSettings::default_for(method)
    }
}

impl Ctx {
    /// The GPU (one that can measure m), and `sections` items of progress.
    pub(super) fn new(
        quick: bool,
        out: &Path,
        style: Style,
        sections: usize,
    ) -> Result<Self, String> {
        let gpu = Gpu::new()?;
        let mut renderer = Renderer::new(&gpu.device, &gpu.queue, COLOR_FORMAT);
        let size = if quick { (320, 240) } else { (640, 480) };
        let target = Target::new(&gpu.device, size.0, size.1);
        require_measurement(&gpu, &mut renderer, &target)?;
        let (warmup, frames) = if quick { (1, 2) } else { (2, 5) };
        Ok(Self {
            gpu,
            renderer,
            target,
            size,
            quick,
            out: out.to_path_buf(),
            progress: Progress::new("paper", sections as u64, style),
            scenes: HashMap::new(),
            cache: HashMap::new(),
            sw: Sweep::timing(size, warmup, frames),
        })
    }

    /// One frame of `plan` for `cam` on the context's GPU, renderer and target.
    fn frame(
        &mut self,
        gs: &GpuScene,
        plan: &crate::math::ShadowPlan,
        cam: &Camera,
        rs: &RenderSettings,
    ) -> Result<crate::platform::headless::Frame, String> {
        render_frame(
            &self.gpu,
            &mut self.renderer,
            &self.target,
            gs,
            plan,
            cam,
            rs,
        )
    }

    /// The adapter's name.
    pub(super) fn adapter(&self) -> String {
        format!("{} ({})", self.gpu.adapter_name, self.gpu.backend)
    }

    /// What the adapter turned off (one line on stderr) and the GPU errors recorded.
    pub(super) fn finish(&mut self) -> Result<(), String> {
        crate::platform::bench::finish_device(&self.gpu, &mut self.renderer)
    }

    fn load(&mut self, kind: SceneKind) -> Result<&Loaded, String> {
        if !self.scenes.contains_key(&kind) {
            let scene = Scene::build(kind, 0);
            let gs = GpuScene::new(&self.gpu.device, &self.gpu.queue, &scene)?;
            let (w, h) = self.size;
            let cam = scene
                .camera
                .camera(f64::from(w) / f64::from(h), f64::from(h));
            let plan = build_plan(
                &cam,
                &scene.default_light(&cam),
                Some(&scene.bounds),
                &MethodSettings::default(),
            )
            .map_err(|e| e.to_string())?;
            let rs = RenderSettings {
                depth_range: true,
                ..Default::default()
            };
            let f = self.frame(&gs, &plan, &cam, &rs)?;
            let rc = Raycaster::new(&scene);
            let visible = f.visible_depth;
            self.scenes.insert(
                kind,
                Loaded {
                    scene,
                    gs,
                    rc,
                    cam,
                    visible,
                },
            );
        }
        self.scenes
            .get(&kind)
            .ok_or_else(|| "scene not loaded".to_string())
    }

    /// `settings` on `kind` at light-view angle `angle` degrees (`None`: the scene's own
    /// light), fitted to the visible depth as the paper's plans are, measured once by the
    /// bench's code and its picture read back.
    pub(super) fn measure(
        &mut self,
        kind: SceneKind,
        angle: Option<f64>,
        settings: MethodSettings,
    ) -> Result<Measured, String> {
        self.measure_fit(kind, angle, settings, Fit::Visible)
    }

    /// [`Ctx::measure`] with the plan fitted by `fit` (pages need [`Fit::Samples`]: their
    /// plans keep the fallback map of a plan fitted to pixels).
    pub(super) fn measure_fit(
        &mut self,
        kind: SceneKind,
        angle: Option<f64>,
        settings: MethodSettings,
        fit: Fit,
    ) -> Result<Measured, String> {
        let key = format!("{kind:?} {angle:?} {settings:?} {fit:?}");
        if let Some(m) = self.cache.get(&key) {
            return Ok(m.clone());
        }
        self.load(kind)?;
        let l = &self.scenes[&kind];
        let az = l.scene.light_azimuth_deg.to_radians();
        let deg = angle.unwrap_or(l.scene.light_view_angle_deg);
        let light = Light::from_view_angle(&l.cam, deg.to_radians(), az);
        let settings = MethodSettings {
            atlas_size: settings.atlas_size.min(self.renderer.max_atlas()),
            ..settings
        };
        let scale = l.scene.bounds.diagonal() * 1e-3;
        let record = measure_one(
            (&self.gpu, &mut self.renderer, &self.target),
            (&l.scene, &l.gs, &l.rc, scale),
            (&l.cam, &light, l.visible, deg),
            settings,
            fit,
            &self.sw,
        )?;
        // The target holds the measured frame's picture.
        let image = self.target.read(&self.gpu)?;
        let m = Measured { record, image };
        self.cache.insert(key, m.clone());
        Ok(m)
    }

    /// One frame of the paper's 2D setting: a frustum from 1 to `alpha` (60 degrees, the
    /// image's aspect), the light straight down, a wall facing the camera at depth `depth`
    /// (just beyond the near plane, or just before the far plane) filling the view; the plan
    /// is fitted to the whole frustum (no bounds).
    pub(super) fn wall(
        &mut self,
        alpha: f64,
        settings: &MethodSettings,
        depth: f64,
    ) -> Result<WallFrame, String> {
        let (w, h) = self.size;
        let mut cam = Camera::look_at(DVec3::ZERO, DVec3::NEG_Z, DVec3::Y);
        cam.near = 1.0;
        cam.far = alpha;
        cam.fov_y = 60f64.to_radians();
        cam.aspect = f64::from(w) / f64::from(h);
        cam.height_px = f64::from(h);
        let light = Light {
            direction: DVec3::NEG_Y,
        };
        let settings = MethodSettings {
            gutter: 0,
            ..*settings
        };
        let plan = build_plan(&cam, &light, None, &settings).map_err(|e| e.to_string())?;
        let gs = GpuScene::new(
            &self.gpu.device,
            &self.gpu.queue,
            &crate::scene::wall::wall(depth),
        )?;
        let rs = RenderSettings {
            measure: true,
            ..Default::default()
        };
        let f = self.frame(&gs, &plan, &cam, &rs)?;
        Ok(WallFrame {
            error: f.error.ok_or("the 2D-setting frame was not measured")?,
            predicted: (plan.predicted_max_m, plan.predicted_max_m_paper),
        })
    }

    /// The shadow pass's overdraw of `settings` on `scene` (its own camera and light, the plan
    /// fitted to its bounds): one frame.
    pub(super) fn overdraw(
        &mut self,
        scene: &Scene,
        settings: &MethodSettings,
    ) -> Result<f64, String> {
        let gs = GpuScene::new(&self.gpu.device, &self.gpu.queue, scene)?;
        let (w, h) = self.size;
        let cam = scene
            .camera
            .camera(f64::from(w) / f64::from(h), f64::from(h));
        let plan = build_plan(
            &cam,
            &scene.default_light(&cam),
            Some(&scene.bounds),
            settings,
        )
        .map_err(|e| e.to_string())?;
        let f = self.frame(&gs, &plan, &cam, &RenderSettings::default())?;
        Ok(f.stats.overdraw)
    }
}
