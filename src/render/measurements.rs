//! The compute passes that follow the main pass and what they read back: the error
//! statistics (`error`), the visible depth range (`depth_range`) and the shimmer probes
//! (`shimmer`), each created on first use, with whether the device can run them.

use super::depth_range::DepthRange;
use super::device_errors::guarded;
use super::error::{ErrorMeasure, ErrorStats};
use super::sample_bounds::{SampleBounds, SampleInputs};
use super::settings::{Pcf, RenderSettings, ViewMode};
use super::shimmer::{self, Probe, Shimmer, ShimmerCounts};
use super::timestamps::{Timed, Timestamps};
use super::uniforms::{EyeFrame, FrameBuffers};

/// Which of the compute passes a frame runs.
#[derive(Clone, Copy, Debug, Default)]
pub(super) struct Wanted {
    pub measure: bool,
    pub fit_depth: bool,
    pub fit_samples: bool,
    pub probing: bool,
}

/// Which readbacks a frame copied into (the browser maps them after the submit).
#[derive(Clone, Copy, Debug, Default)]
#[cfg_attr(not(target_arch = "wasm32"), allow(dead_code))]
pub(super) struct Copies {
    pub measured: bool,
    pub depth: bool,
    pub samples: bool,
    pub probes: bool,
    /// Which passes with optional timestamps ran.
    pub timed: Timed,
}

/// What a frame's compute passes read.
pub(super) struct ComputeInputs<'a> {
    pub target: &'a wgpu::TextureView,
    pub atlas: &'a wgpu::TextureView,
    pub depth: &'a wgpu::TextureView,
    pub compare: &'a wgpu::Sampler,
    pub buffers: &'a FrameBuffers,
    pub eye: &'a EyeFrame,
    pub view: ViewMode,
    /// The plan drawn (the sample bounds' boxes are in its warps).
    pub plan: &'a crate::math::ShadowPlan,
    /// The plan to mark the pages of (see [`super::Renderer::mark_next`]).
    pub mark: Option<&'a crate::math::ShadowPlan>,
}

/// The measurement passes and their support on the device: decided from its limits, and
/// where a pass's pipelines are refused when first made (GL: no depth `textureLoad` in
/// compute), turned off with a line in `notes`.
pub(super) struct Measurements {
    pub(super) measure: Option<ErrorMeasure>,
    /// Compute shaders and storage buffers, by the device's limits.
    pub(super) has_compute: bool,
    pub(super) measure_supported: bool,
    pub(super) depth_range: Option<DepthRange>,
    pub(super) depth_range_supported: bool,
    pub(super) sample_bounds: Option<SampleBounds>,
    pub(super) sample_bounds_supported: bool,
    pub(super) shimmer: Option<Shimmer>,
    /// The shimmer probes' compute and storage buffers, by the device's limits.
    pub(super) has_probes: bool,
    pub(super) shimmer_supported: bool,
    /// What was turned off, one line each, not yet read ([`super::Renderer::take_notes`]).
    pub(super) notes: Vec<String>,
}

/// `made`, or `None` with `supported` turned off and a line saying so.
fn kept<T>(
    made: Result<T, String>,
    supported: &mut bool,
    notes: &mut Vec<String>,
    what: &str,
) -> Option<T> {
    made.map_err(|e| {
        *supported = false;
        notes.push(format!("{what} turned off: this adapter refused it ({e})"));
    })
    .ok()
}

impl Measurements {
    pub(super) fn new(device: &wgpu::Device) -> Self {
        let compute = ErrorMeasure::supported(device);
        let probes = Shimmer::supported(device);
        Self {
            measure: None,
            has_compute: compute,
            measure_supported: compute,
            depth_range: None,
            depth_range_supported: compute,
            sample_bounds: None,
            sample_bounds_supported: compute,
            shimmer: None,
            has_probes: probes,
            shimmer_supported: probes,
            notes: Vec::new(),
        }
    }

    /// Attaches a fixed probe set (or detaches with `None`), where the device can run it.
    pub(super) fn set_probes(&mut self, device: &wgpu::Device, probes: Option<&[Probe]>, pcf: Pcf) {
        self.shimmer = probes.filter(|_| self.shimmer_supported).and_then(|p| {
            let made = guarded(device, || Shimmer::new(device, p, pcf));
            kept(
                made,
                &mut self.shimmer_supported,
                &mut self.notes,
                "the shimmer probes",
            )
        });
    }

    /// Which passes this frame runs; creates the targets and live probes they need.
    pub(super) fn prepare(
        &mut self,
        device: &wgpu::Device,
        settings: &RenderSettings,
        size: (u32, u32),
        color_format: wgpu::TextureFormat,
    ) -> Wanted {
        let view = settings.view;
        let measure = settings.measure && self.measure_supported && view != ViewMode::Atlas;
        // The depth range needs compute shaders too, and a main pass that writes depth.
        let fit_depth =
            settings.depth_range && self.depth_range_supported && view != ViewMode::Atlas;
        let live = (settings.shimmer || view == ViewMode::Shimmer) && self.shimmer_supported;
        // A fixed probe set (the bench) stays; live probes follow the viewport and the PCF.
        let stale = |sh: &Shimmer| {
            sh.live_size()
                .is_some_and(|s| s != size || sh.pcf() != settings.pcf)
        };
        if live && self.shimmer.as_ref().is_none_or(stale) {
            let made = guarded(device, || {
                Shimmer::live(device, size, color_format, settings.pcf)
            });
            self.shimmer = kept(
                made,
                &mut self.shimmer_supported,
                &mut self.notes,
                "the live shimmer measure",
            );
        }
        if !live
            && self
                .shimmer
                .as_ref()
                .is_some_and(|sh| sh.live_size().is_some())
        {
            self.shimmer = None;
        }
        let probing = self.shimmer.is_some() && view != ViewMode::Atlas;
        if !probing && let Some(sh) = self.shimmer.as_mut() {
            // A frame without the probe pass: the next one has nothing to compare with.
            sh.restart();
        }
        if measure && self.measure.as_ref().is_none_or(|m| m.size != size) {
            let made = guarded(device, || ErrorMeasure::new(device, size));
            self.measure = kept(
                made,
                &mut self.measure_supported,
                &mut self.notes,
                "the GPU measurement of m",
            );
        }
        if fit_depth && self.depth_range.is_none() {
            let made = guarded(device, || DepthRange::new(device));
            self.depth_range = kept(
                made,
                &mut self.depth_range_supported,
                &mut self.notes,
                "the visible depth range (near/far fitted to the scene bounds instead)",
            );
        }
        let fit_samples =
            settings.sample_bounds && self.sample_bounds_supported && view != ViewMode::Atlas;
        if fit_samples && self.sample_bounds.is_none() {
            let made = guarded(device, || SampleBounds::new(device));
            self.sample_bounds = kept(
                made,
                &mut self.sample_bounds_supported,
                &mut self.notes,
                "the visible pixels' bounds (plans fitted to the visible depth instead)",
            );
        }
        Wanted {
            measure: measure && self.measure.is_some(),
            fit_depth: fit_depth && self.depth_range.is_some(),
            fit_samples: fit_samples && self.sample_bounds.is_some(),
            probing,
        }
    }

    /// The measurement target's view, in measured frames.
    pub(super) fn measure_view(&self, wanted: Wanted) -> Option<&wgpu::TextureView> {
        self.measure
            .as_ref()
            .filter(|_| wanted.measure)
            .map(|m| &m.view)
    }

    /// Encodes the compute passes after the main pass (visible depth range, shimmer probes,
    /// error statistics), with the copies into their readbacks.
    pub(super) fn encode(
        &mut self,
        device: &wgpu::Device,
        queue: &wgpu::Queue,
        encoder: &mut wgpu::CommandEncoder,
        inputs: &ComputeInputs,
        wanted: Wanted,
        timestamps: Option<&Timestamps>,
    ) -> Copies {
        let (eye, cam) = (inputs.eye, &inputs.eye.cam);
        let depth = match self.depth_range.as_mut().filter(|_| wanted.fit_depth) {
            Some(d) => d.encode(
                device,
                queue,
                encoder,
                inputs.depth,
                eye.size,
                cam.near,
                cam.far,
            ),
            None => false,
        };
        let mut timed = Timed::default();
        let samples = match self.sample_bounds.as_mut().filter(|_| wanted.fit_samples) {
            Some(s) => {
                let d = inputs.plan.light_dir;
                let sample_inputs = SampleInputs {
                    buffers: inputs.buffers,
                    depth: inputs.depth,
                    size: eye.size,
                    rel_from_clip: eye.clip_from_rel.inverse(),
                    eye_rel: cam.position - eye.origin,
                    near_far: (cam.near, cam.far),
                    plan: inputs.plan,
                    camera: cam,
                    eye_light_depth: d.dot(eye.origin),
                    mark: inputs.mark,
                    eye,
                };
                let ran = s.encode(device, queue, encoder, &sample_inputs, timestamps);
                timed.samples = true;
                timed.marks = ran.marked;
                ran.copied
            }
            None => false,
        };
        let probes = match self.shimmer.as_mut().filter(|_| wanted.probing) {
            Some(sh) => {
                let probe_inputs = shimmer::ProbeInputs {
                    frame: &inputs.buffers.frame,
                    subdivisions: &inputs.buffers.subs,
                    atlas: inputs.atlas,
                    compare: inputs.compare,
                    depth: inputs.depth,
                    pages: &inputs.buffers.page_view,
                    near_far: (cam.near, cam.far),
                    rel_from_clip: eye.clip_from_rel.inverse(),
                };
                let overlay = (inputs.view == ViewMode::Shimmer).then_some(inputs.target);
                sh.encode(device, queue, encoder, &probe_inputs, overlay)
            }
            None => false,
        };
        let error_ts = timestamps.map(|t| t.compute_writes(Timestamps::ERROR));
        let measured = self
            .measure
            .as_ref()
            .filter(|_| wanted.measure)
            .is_some_and(|m| m.encode(device, encoder, error_ts));
        timed.error = measured;
        Copies {
            measured,
            depth,
            samples,
            probes,
            timed,
        }
    }

    /// Browser path: starts mapping the readbacks the frame just submitted copied into (the
    /// browser cannot block; they are read at a later frame). Native reads block instead.
    pub(super) fn begin_maps(&self, copies: Copies) {
        #[cfg(target_arch = "wasm32")]
        {
            if let Some(m) = self.measure.as_ref().filter(|_| copies.measured) {
                m.begin_map();
            }
            if let Some(d) = self.depth_range.as_ref().filter(|_| copies.depth) {
                d.begin_map();
            }
            if let Some(s) = self.sample_bounds.as_ref().filter(|_| copies.samples) {
                s.begin_map();
            }
            if let Some(sh) = self.shimmer.as_ref().filter(|_| copies.probes) {
                sh.begin_map();
            }
        }
        #[cfg(not(target_arch = "wasm32"))]
        let _ = copies;
    }

    /// Reads what earlier frames' asynchronous readbacks brought (browser path).
    pub(super) fn collect(&mut self) {
        if let Some(m) = self.measure.as_mut() {
            m.collect();
        }
        if let Some(d) = self.depth_range.as_mut() {
            d.collect();
        }
        if let Some(s) = self.sample_bounds.as_mut() {
            s.collect();
        }
        if let Some(sh) = self.shimmer.as_mut() {
            sh.collect();
        }
    }

    /// The error statistics read asynchronously (browser), a few frames old.
    pub(super) fn last_error_stats(&self) -> Option<ErrorStats> {
        self.measure.as_ref().and_then(|m| m.last)
    }

    /// The visible depth range read asynchronously (browser), a few frames old.
    pub(super) fn visible_depth(&self) -> Option<(f64, f64)> {
        self.depth_range.as_ref().and_then(|d| d.last)
    }

    /// The shimmer counts read asynchronously (browser), a few frames old.
    pub(super) fn last_shimmer(&self) -> Option<ShimmerCounts> {
        self.shimmer.as_ref().and_then(|s| s.last)
    }

    /// Bytes of GPU memory held.
    pub(super) fn gpu_bytes(&self) -> u64 {
        self.measure.as_ref().map_or(0, ErrorMeasure::gpu_bytes)
            + self.depth_range.as_ref().map_or(0, DepthRange::gpu_bytes)
            + self
                .sample_bounds
                .as_ref()
                .map_or(0, SampleBounds::gpu_bytes)
            + self.shimmer.as_ref().map_or(0, Shimmer::gpu_bytes)
    }
}
