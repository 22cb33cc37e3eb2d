//! The compare view's other half ([`App::frame_compare`]): a second method drawn from the
//! camera and light of the frame [`App::frame`] just drew, on the same scene upload, with a
//! renderer, atlas, choice memory and pixel samples of its own (the samples are binned by its
//! own plan's subdivisions, so they cannot be shared). The shells put the two images side by
//! side: the settings' method on the left half, this one on the right, split at the middle of
//! the window.

use super::{App, now_ms};
use crate::math::{Camera, Light, Method, MethodSettings, ShadowPlan, Stabilizer};
use crate::render::{RenderSettings, Renderer};
use crate::ui::compare::SideFigures;

/// Samples of an earlier frame widened for this frame's camera, and whether it moved.
type Widened = (crate::math::build::samples::Samples, bool);

/// The compared method's own state from frame to frame.
pub(super) struct Compare {
    renderer: Renderer,
    stabilizer: Stabilizer,
    /// The method it was made for: another starts over.
    method: Method,
    #[cfg(not(target_arch = "wasm32"))]
    readback: super::Readback,
}

impl Compare {
    fn new(
        device: &wgpu::Device,
        queue: &wgpu::Queue,
        format: wgpu::TextureFormat,
        method: Method,
    ) -> Self {
        Self {
            renderer: Renderer::new(device, queue, format),
            stabilizer: Stabilizer::default(),
            method,
            #[cfg(not(target_arch = "wasm32"))]
            readback: super::Readback::default(),
        }
    }

    /// Drops what earlier frames left: the choices, the samples, the figures read.
    pub(super) fn forget(&mut self) {
        self.stabilizer.reset();
        self.renderer.forget_samples();
        #[cfg(not(target_arch = "wasm32"))]
        {
            self.readback = super::Readback::default();
        }
    }

    /// The visible depth range and the widened samples of its earlier frame for `camera`.
    fn fit_inputs(&self, camera: &Camera) -> (Option<(f64, f64)>, Option<Widened>) {
        #[cfg(not(target_arch = "wasm32"))]
        let (visible, read) = (self.readback.visible, self.readback.samples.as_ref());
        #[cfg(target_arch = "wasm32")]
        let (visible, read) = (self.renderer.visible_depth(), self.renderer.last_samples());
        (visible, super::widened(read, camera, false))
    }
}

impl App {
    /// The compared method's settings: its defaults ([`MethodSettings::default_for`], as the
    /// bench runs it) at the compare atlas (the settings' own atlas unless one is asked),
    /// stable where the settings' own method is.
    pub fn compare_settings(&self) -> Option<MethodSettings> {
        let method = self.settings.compare?;
        Some(MethodSettings {
            atlas_size: self
                .settings
                .compare_atlas
                .unwrap_or(self.settings.method.atlas_size),
            stable: self.settings.method.stable,
            ..MethodSettings::default_for(method)
        })
    }

    /// Renders the compare view's other half into `target` (of `size` pixels, the size of the
    /// last [`App::frame`]'s): the compared method ([`App::compare_settings`]) from that
    /// frame's cameras and light, with the same render settings. Fills
    /// [`crate::ui::LiveFigures::compare`] and returns its plan; `None` (and the figures
    /// cleared) where the compare view is off, no frame was drawn yet, or in the observer
    /// view (one frozen camera seen from outside: said in the frame's messages).
    pub fn frame_compare(
        &mut self,
        device: &wgpu::Device,
        queue: &wgpu::Queue,
        target: &wgpu::TextureView,
        size: (u32, u32),
    ) -> Option<ShadowPlan> {
        self.figures.compare = None;
        let Some(mut method) = self.compare_settings() else {
            self.compare = None;
            return None;
        };
        if self.observer.is_some() {
            self.frame_messages
                .push("the compare view is off in the observer view".into());
            return None;
        }
        let (camera, view_camera) = self.last_cameras?;
        let format = self.color_format;
        let side = self
            .compare
            .get_or_insert_with(|| Compare::new(device, queue, format, method.method));
        if side.method != method.method {
            side.forget();
            side.method = method.method;
        }
        let clamped = super::clamp_atlas(&mut method, side.renderer.max_atlas(), "compare atlas");
        self.frame_messages.extend(clamped);
        let light = self.settings.light(&camera);
        let render = self.frame_render_settings();
        let t0 = now_ms();
        let plan = self.compare_plan(&camera, &light, &method, &render);
        let plan_us = (now_ms() - t0) * 1e3;
        let plan = match plan {
            Ok(plan) => plan,
            Err(e) => {
                self.frame_messages
                    .push(format!("cannot build the compared plan: {e}"));
                return None;
            }
        };
        let side = self.compare.as_mut()?;
        let t0 = now_ms();
        let drawn = side.renderer.render(
            device,
            queue,
            target,
            size,
            &self.gpu_scene,
            &plan,
            &view_camera,
            &render,
        );
        let stats = match drawn {
            Ok(stats) => stats,
            Err(e) => {
                self.frame_messages.push(e);
                return None;
            }
        };
        self.device_notes.extend(side.renderer.take_notes());
        #[cfg(not(target_arch = "wasm32"))]
        {
            side.readback = super::Readback::read(&side.renderer, device, &render);
        }
        let cpu_ms = now_ms() - t0;
        self.figures.compare = Some(side.figures(&plan, &stats, &render, (cpu_ms, plan_us)));
        Some(plan)
    }

    /// The compared method's plan for this frame: fitted to its own pixels where the settings
    /// fit samples (and it has read some), else to its visible depth or the bounds.
    fn compare_plan(
        &mut self,
        camera: &Camera,
        light: &Light,
        method: &MethodSettings,
        render: &RenderSettings,
    ) -> Result<ShadowPlan, crate::math::PlanError> {
        let bounds = &self.scene.bounds;
        let Some(side) = self.compare.as_mut() else {
            return Err(crate::math::PlanError(
                "internal error: no compare side".into(),
            ));
        };
        let (visible, samples) = side.fit_inputs(camera);
        if render.sample_bounds
            && !method.stable
            && let Some((s, moved)) = &samples
            && let Some(plan) = super::fit_to_samples(
                s,
                *moved,
                (camera, light, bounds),
                method,
                &mut side.stabilizer,
            )
        {
            return plan;
        }
        let visible = visible.filter(|_| render.depth_range);
        side.stabilizer
            .plan(camera, light, Some(bounds), visible, method)
    }

    /// Every few frames while the teaching window is open: the other method (at its defaults
    /// and the settings' atlas) whose plan is predicted lowest for this camera and light, for
    /// the tour's last step and the picker ([`crate::ui::LiveFigures::best_other`]).
    pub(super) fn predict_best_other(
        &mut self,
        camera: &Camera,
        light: &Light,
        visible: Option<(f64, f64)>,
    ) {
        const EVERY: u32 = 30;
        if !self.settings.teach_window {
            self.since_best = 0;
            return;
        }
        self.since_best = (self.since_best + 1) % EVERY;
        if self.since_best != 1 && self.figures.best_other.is_some() {
            return;
        }
        let own = self.settings.method.method;
        let atlas = self.settings.method.atlas_size;
        let bounds = Some(&self.scene.bounds);
        // Predicted: the methods of rectangles (a paged plan's error is the pixels' to say).
        self.figures.best_other = Method::RECTANGLES
            .into_iter()
            .filter(|&m| m != own)
            .filter_map(|m| {
                let s = MethodSettings {
                    atlas_size: atlas,
                    ..MethodSettings::default_for(m)
                };
                let plan = crate::math::build_plan_visible(camera, light, bounds, visible, &s);
                plan.ok().map(|p| (m, p.predicted_max_m))
            })
            .filter(|(_, m)| m.is_finite())
            .min_by(|a, b| a.1.total_cmp(&b.1))
            .map(|(m, _)| m);
        if let Some(t) = &mut self.figures.teach {
            t.best_other = self.figures.best_other;
        }
    }
}

impl Compare {
    /// The half's figures after a frame: its plan and stats, and what it measured.
    fn figures(
        &self,
        plan: &ShadowPlan,
        stats: &crate::render::FrameStats,
        render: &RenderSettings,
        (cpu_ms, plan_us): (f64, f64),
    ) -> SideFigures {
        #[cfg(not(target_arch = "wasm32"))]
        let (pass, measured) = (self.readback.pass, self.readback.measured);
        #[cfg(target_arch = "wasm32")]
        let (pass, measured) = (
            self.renderer.last_pass_times(),
            self.renderer.last_error_stats(),
        );
        SideFigures {
            method: self.method.name(),
            atlas: stats.atlas_size,
            subdivisions: plan.subdivisions.len(),
            predicted_max_m: plan.predicted_max_m,
            measured_max_m: measured.filter(|_| render.measure).map(|e| e.max_m),
            gpu_ms: pass.map(|t| t.shadow_ms + t.main_ms),
            cpu_ms,
            plan_us,
        }
    }

    /// The error statistics its last frame measured (native).
    #[cfg(not(target_arch = "wasm32"))]
    pub(super) fn error_stats(&self) -> Option<crate::render::error::ErrorStats> {
        self.readback.measured
    }
}

impl App {
    /// Native: the full error statistics the compare view's half measured in its last frame.
    #[cfg(not(target_arch = "wasm32"))]
    pub fn compare_error_stats(&self) -> Option<crate::render::error::ErrorStats> {
        self.compare.as_ref()?.error_stats()
    }
}
