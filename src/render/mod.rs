//! wgpu only: turns a [`ShadowPlan`] and a scene into GPU passes, drawn into any `TextureView`
//! it is handed (a window surface, a canvas, an off-screen texture). Never imports egui.
//!
//! Passes, in order:
//! 1. **shadow**: one depth atlas ([`Renderer::ATLAS_FORMAT`]); each subdivision's casters,
//!    culled against its light-space region, are drawn with its `clip_from_world` (which covers
//!    the whole atlas) under a scissor of its rectangle. The fragment shader writes the linear
//!    light depth (see `wgsl/shadow.wgsl`), so nothing is clipped by depth: casters in front of
//!    the near plane clamp to 0 and still cast, on every adapter (no `DEPTH_CLIP_CONTROL`
//!    needed, which WebGPU in some browsers and WebGL2 lack).
//! 2. **main**: diffuse + ambient with the shadow lookup (subdivision selection by planes,
//!    comparison sampler, optional PCF, biases in texels of the local map), or a debug view.
//!    View and PCF are pipeline constants: what is off costs nothing.
//! 3. **atlas** (only in [`ViewMode::Atlas`]): the depth atlas with the rectangles outlined.

pub mod culling;
pub mod depth_range;
pub mod error;
pub mod gpu;
mod gpu_scene;
mod pipelines;
pub mod readback;
pub mod resources;
pub mod settings;
pub mod shaders;
pub mod shimmer;
mod uniforms;

use std::collections::HashMap;

use serde::Serialize;

use crate::math::{AtlasRect, Camera, ShadowPlan};
use crate::scene::Vertex;
use gpu::{FrameUniform, MAX_SUBDIVISIONS, ShadowDrawUniform, SubdivisionUniform};
pub use gpu_scene::GpuScene;
pub use resources::texture_2d;
pub use settings::{Pcf, RenderSettings, ViewMode};
use uniforms::EyeFrame;

/// Figures of one frame.
#[derive(Clone, Debug, Default, Serialize)]
pub struct FrameStats {
    /// Subdivisions drawn into the atlas (those with at least one caster).
    pub subdivisions_drawn: usize,
    /// Atlas rectangles of all subdivisions.
    pub rects: Vec<AtlasRect>,
    /// Casters drawn into each subdivision.
    pub objects_per_subdivision: Vec<u32>,
    /// Distinct objects drawn into the atlas.
    pub shadow_objects: u32,
    /// Object renderings into the atlas / distinct objects drawn (the paper's overdraw factor).
    pub overdraw: f64,
    /// Objects drawn in the main pass (after frustum culling).
    pub main_objects: u32,
    /// Atlas side actually used (after clamping to the device).
    pub atlas_size: u32,
    /// Draw calls of the shadow and the main pass (runs of adjacent objects are one draw,
    /// [`culling::draw_ranges`]).
    pub draws: (u32, u32),
    /// What the frame left out.
    pub left_out: LeftOut,
}

/// What a frame left out, and where the work it saved went.
#[derive(Clone, Debug, Default, Serialize)]
pub struct LeftOut {
    /// Subdivisions the plan left out for holding no receivers ([`crate::math::PlanChoice::empty`]).
    pub empty_subdivisions: u32,
    /// The share of the atlas those would have had, had every subdivision the same (`empty /
    /// (empty + built)`): the layout gave it to the subdivisions that remain.
    pub texels_handed: f64,
    /// Splits the adaptive plan did not make because they do not lower the predicted maximum
    /// (`k` asked minus `k` kept; the uniform fallback counts as all of them).
    pub splits_not_kept: u32,
    /// Per subdivision, the scene's objects not drawn into its rectangle (their light-plane
    /// footprint misses its region, or they lie beyond its receivers).
    pub casters_culled: Vec<u32>,
    /// All of them together, and the objects the camera does not see (not drawn in the main
    /// pass).
    pub culled: (u64, u32),
    /// Shader features compiled out of this frame's main pipeline (pipeline constants and
    /// entry points), and passes not run.
    pub features_off: Vec<&'static str>,
}

/// The main pass's pipeline variants: its pipeline constants and whether it writes the
/// measurement target.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
struct MainKey {
    /// `VIEW` ([`ViewMode`]'s shader index).
    view: u32,
    /// `PCF_RADIUS`.
    pcf: i32,
    /// `SHADOWS`.
    shadows: bool,
    /// The `fs_measure` entry point with the measurement target.
    measure: bool,
}

/// Which passes a frame runs.
struct Passes {
    view: ViewMode,
    measure: bool,
    fit_depth: bool,
    probing: bool,
    /// The main pipeline; `None` draws the atlas view instead.
    main: Option<wgpu::RenderPipeline>,
}

/// Which readbacks a frame copied into (the browser maps them after the submit).
#[derive(Clone, Copy, Debug, Default)]
#[cfg_attr(not(target_arch = "wasm32"), allow(dead_code))]
struct Copies {
    timestamps: bool,
    measured: bool,
    depth: bool,
    probes: bool,
}

/// GPU timestamp queries around the shadow and main passes.
struct Timestamps {
    set: wgpu::QuerySet,
    resolve: wgpu::Buffer,
    readback: readback::Readback,
    /// The last times read asynchronously.
    last: Option<PassTimes>,
    /// Whether the copied timestamps include the error pass.
    measured: std::sync::atomic::AtomicBool,
    period_ns: f32,
}

impl Timestamps {
    /// The queries, where the device has them.
    fn new(device: &wgpu::Device, queue: &wgpu::Queue) -> Option<Self> {
        device
            .features()
            .contains(wgpu::Features::TIMESTAMP_QUERY)
            .then(|| Timestamps {
                set: device.create_query_set(&wgpu::QuerySetDescriptor {
                    label: Some("pass timestamps"),
                    ty: wgpu::QueryType::Timestamp,
                    count: Timestamps::COUNT,
                }),
                resolve: resources::buffer(
                    device,
                    "timestamp resolve",
                    48,
                    wgpu::BufferUsages::QUERY_RESOLVE | wgpu::BufferUsages::COPY_SRC,
                ),
                readback: readback::Readback::new(device, "timestamp readback", 48),
                period_ns: queue.get_timestamp_period(),
                last: None,
                measured: Default::default(),
            })
    }

    /// Query slots: shadow pass, main pass, error pass (measured frames only), begin and end.
    const SHADOW_BEGIN: u32 = 0;
    const SHADOW_END: u32 = 1;
    const MAIN_BEGIN: u32 = 2;
    const MAIN_END: u32 = 3;
    const ERROR_BEGIN: u32 = 4;
    const ERROR_END: u32 = 5;
    const COUNT: u32 = 6;
}

/// Pass times read back from GPU timestamps, milliseconds.
#[derive(Clone, Copy, Debug, Default, Serialize)]
pub struct PassTimes {
    /// Shadow atlas pass.
    pub shadow_ms: f64,
    /// Main (or atlas view) pass.
    pub main_ms: f64,
    /// Error statistics pass (compute), when the frame was measured.
    pub error_ms: Option<f64>,
}

/// The renderer: pipelines, the atlas and the per-frame buffers.
pub struct Renderer {
    color_format: wgpu::TextureFormat,
    shadow_pipeline: wgpu::RenderPipeline,
    main_module: wgpu::ShaderModule,
    main_layout: wgpu::PipelineLayout,
    main_pipelines: HashMap<MainKey, wgpu::RenderPipeline>,
    atlas_pipeline: wgpu::RenderPipeline,
    main_bgl: wgpu::BindGroupLayout,
    atlas_bgl: wgpu::BindGroupLayout,
    shadow_bgl: wgpu::BindGroupLayout,
    frame_buf: wgpu::Buffer,
    subs_buf: wgpu::Buffer,
    shadow_draw_buf: wgpu::Buffer,
    compare_sampler: wgpu::Sampler,
    /// Nearest, no comparison: the atlas debug view reads depths through it.
    nearest_sampler: wgpu::Sampler,
    atlas: Option<(wgpu::Texture, wgpu::TextureView, u32)>,
    depth: Option<(wgpu::Texture, wgpu::TextureView, (u32, u32))>,
    timestamps: Option<Timestamps>,
    max_atlas: u32,
    /// The last frame uniform, reused by [`Renderer::draw_atlas_view`].
    last_frame: FrameUniform,
    /// The error measurement, created on first use.
    measure: Option<error::ErrorMeasure>,
    measure_supported: bool,
    /// The visible depth range reduction, created on first use.
    depth_range: Option<depth_range::DepthRange>,
    /// The shimmer probes, when a probe set is attached ([`Renderer::set_probes`]).
    shimmer: Option<shimmer::Shimmer>,
    shimmer_supported: bool,
}

/// Stride of the per-subdivision shadow uniforms (the minimum dynamic offset alignment).
const SHADOW_DRAW_STRIDE: u64 = 256;

impl Renderer {
    /// Format of the shadow atlas.
    pub const ATLAS_FORMAT: wgpu::TextureFormat = pipelines::ATLAS_FORMAT;
    /// Format of the main pass's depth buffer.
    pub const DEPTH_FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::Depth32Float;

    /// The device features the renderer uses when the adapter has them.
    pub fn wanted_features() -> wgpu::Features {
        wgpu::Features::TIMESTAMP_QUERY
    }

    /// The limits to ask of `adapter`: the defaults of its kind (WebGL2's downlevel ones on
    /// GL) with the largest 2D texture and buffer it has, so the atlas and the scene can be as
    /// large as it allows.
    pub fn wanted_limits(adapter: &wgpu::Adapter) -> wgpu::Limits {
        let base = if adapter.get_info().backend == wgpu::Backend::Gl {
            wgpu::Limits::downlevel_webgl2_defaults()
        } else {
            wgpu::Limits::default()
        };
        wgpu::Limits {
            max_texture_dimension_2d: adapter.limits().max_texture_dimension_2d,
            max_buffer_size: adapter.limits().max_buffer_size,
            ..base
        }
    }

    /// Creates pipelines for targets of `color_format`.
    pub fn new(
        device: &wgpu::Device,
        queue: &wgpu::Queue,
        color_format: wgpu::TextureFormat,
    ) -> Self {
        let layouts = pipelines::Layouts::new(device);
        let fixed = pipelines::Fixed::new(device, &layouts, color_format);
        let frame_size = std::mem::size_of::<FrameUniform>() as u64;
        let subs_size = (std::mem::size_of::<SubdivisionUniform>() * MAX_SUBDIVISIONS) as u64;
        let buffer = |label, size| {
            let usage = wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST;
            resources::buffer(device, label, size, usage)
        };
        let compare_sampler = device.create_sampler(&wgpu::SamplerDescriptor {
            label: Some("shadow comparison sampler"),
            mag_filter: wgpu::FilterMode::Linear,
            min_filter: wgpu::FilterMode::Linear,
            compare: Some(wgpu::CompareFunction::LessEqual),
            ..Default::default()
        });
        let nearest_sampler = device.create_sampler(&wgpu::SamplerDescriptor {
            label: Some("atlas view sampler"),
            ..Default::default()
        });
        let timestamps = Timestamps::new(device, queue);
        Self {
            color_format,
            shadow_pipeline: fixed.shadow,
            main_module: fixed.main_module,
            main_layout: fixed.main_layout,
            main_pipelines: HashMap::new(),
            atlas_pipeline: fixed.atlas,
            main_bgl: layouts.main,
            atlas_bgl: layouts.atlas,
            shadow_bgl: layouts.shadow,
            frame_buf: buffer("frame uniform", frame_size),
            subs_buf: buffer("subdivision uniforms", subs_size),
            shadow_draw_buf: buffer(
                "shadow draw uniforms",
                SHADOW_DRAW_STRIDE * MAX_SUBDIVISIONS as u64,
            ),
            compare_sampler,
            nearest_sampler,
            atlas: None,
            depth: None,
            timestamps,
            max_atlas: device.limits().max_texture_dimension_2d,
            last_frame: FrameUniform::zeroed(),
            measure: None,
            measure_supported: error::ErrorMeasure::supported(device),
            shimmer_supported: shimmer::Shimmer::supported(device),
            depth_range: None,
            shimmer: None,
        }
    }

    /// Attaches a probe set (or detaches with `None`): every later frame is followed by the
    /// probe pass of [`shimmer`]. Needs compute shaders and three storage buffers a stage
    /// ([`shimmer::Shimmer::supported`]); ignored without.
    pub fn set_probes(
        &mut self,
        device: &wgpu::Device,
        probes: Option<&[shimmer::Probe]>,
        pcf: Pcf,
    ) {
        self.shimmer = probes
            .filter(|_| self.shimmer_supported)
            .map(|p| shimmer::Shimmer::new(device, p, pcf));
    }

    /// The attached probe set.
    pub fn probes_mut(&mut self) -> Option<&mut shimmer::Shimmer> {
        self.shimmer.as_mut()
    }

    /// The shimmer counts read asynchronously (browser), a few frames old.
    pub fn last_shimmer(&self) -> Option<shimmer::ShimmerCounts> {
        self.shimmer.as_ref().and_then(|s| s.last)
    }

    /// Reads the shimmer counts of the last frame, blocking.
    #[cfg(not(target_arch = "wasm32"))]
    pub fn read_shimmer(&self, device: &wgpu::Device) -> Option<shimmer::ShimmerCounts> {
        self.shimmer.as_ref()?.read(device)
    }

    /// The visible depth range (smallest and largest view depth of a drawn pixel) read
    /// asynchronously (browser), a few frames old; `None` before the first or without compute.
    pub fn visible_depth(&self) -> Option<(f64, f64)> {
        self.depth_range.as_ref().and_then(|d| d.last)
    }

    /// Reads the visible depth range of the last frame rendered with
    /// [`RenderSettings::depth_range`], blocking.
    #[cfg(not(target_arch = "wasm32"))]
    pub fn read_visible_depth(&self, device: &wgpu::Device) -> Option<(f64, f64)> {
        self.depth_range.as_ref()?.read(device)
    }

    /// Whether the device can measure the error on the GPU (WebGL2 cannot: no compute).
    pub fn can_measure(&self) -> bool {
        self.measure_supported
    }

    /// Whether the live shimmer measure can run (compute and three storage buffers a stage).
    pub fn can_measure_shimmer(&self) -> bool {
        self.shimmer_supported
    }

    /// The measurement target of the last measured frame (m, image-space m, visibility, 1).
    pub fn measure_texture(&self) -> Option<&wgpu::Texture> {
        self.measure.as_ref().map(|m| &m.texture)
    }

    /// The error statistics read asynchronously (browser), a few frames old.
    pub fn last_error_stats(&self) -> Option<error::ErrorStats> {
        self.measure.as_ref().and_then(|m| m.last)
    }

    /// Reads the error statistics of the last measured frame, blocking.
    #[cfg(not(target_arch = "wasm32"))]
    pub fn read_error_stats(&self, device: &wgpu::Device) -> Option<error::ErrorStats> {
        self.measure.as_ref()?.read(device)
    }

    /// Bytes of GPU memory the renderer holds now: the atlas, the depth target, the uniform
    /// buffers, the timestamp buffers and the measurement passes created so far (not the
    /// pipelines, nor the scene: [`GpuScene::gpu_bytes`]).
    pub fn gpu_bytes(&self) -> u64 {
        let tex = |t: Option<&wgpu::Texture>| t.map_or(0, resources::texture_bytes);
        tex(self.atlas.as_ref().map(|a| &a.0))
            + tex(self.depth.as_ref().map(|d| &d.0))
            + self.frame_buf.size()
            + self.subs_buf.size()
            + self.shadow_draw_buf.size()
            + self
                .timestamps
                .as_ref()
                .map_or(0, |t| t.resolve.size() + t.readback.buffer.size())
            + self
                .measure
                .as_ref()
                .map_or(0, error::ErrorMeasure::gpu_bytes)
            + self
                .depth_range
                .as_ref()
                .map_or(0, depth_range::DepthRange::gpu_bytes)
            + self.shimmer.as_ref().map_or(0, shimmer::Shimmer::gpu_bytes)
    }

    /// The largest atlas side the device allows.
    pub fn max_atlas(&self) -> u32 {
        self.max_atlas
    }

    /// Lowers the largest atlas side to `side` (never raises it past the device's): a device
    /// shared with other work, or a test of what happens at the limit.
    pub fn limit_atlas(&mut self, side: u32) {
        self.max_atlas = self.max_atlas.min(side);
    }

    fn main_pipeline(&mut self, device: &wgpu::Device, key: MainKey) -> &wgpu::RenderPipeline {
        let (module, layout, format) = (&self.main_module, &self.main_layout, self.color_format);
        let MainKey {
            view,
            pcf,
            shadows,
            measure,
        } = key;
        self.main_pipelines.entry(key).or_insert_with(|| {
            let encode = if format.is_srgb() { 0.0 } else { 1.0 };
            let targets_plain = [Some(format.into())];
            let targets_measured = [
                Some(format.into()),
                Some(error::ErrorMeasure::FORMAT.into()),
            ];
            let constants = [
                ("VIEW", f64::from(view)),
                ("PCF_RADIUS", f64::from(pcf)),
                ("ENCODE_SRGB", encode),
                ("SHADOWS", if shadows { 1.0 } else { 0.0 }),
            ];
            device.create_render_pipeline(&wgpu::RenderPipelineDescriptor {
                label: Some("main pipeline"),
                layout: Some(layout),
                vertex: wgpu::VertexState {
                    module,
                    entry_point: Some("vs_main"),
                    compilation_options: Default::default(),
                    buffers: &[Some(wgpu::VertexBufferLayout {
                        array_stride: std::mem::size_of::<Vertex>() as u64,
                        step_mode: wgpu::VertexStepMode::Vertex,
                        attributes: &wgpu::vertex_attr_array![0 => Float32x3, 1 => Float32x3, 2 => Float32x3],
                    })],
                },
                primitive: wgpu::PrimitiveState {
                    cull_mode: None,
                    ..Default::default()
                },
                depth_stencil: Some(wgpu::DepthStencilState {
                    format: Self::DEPTH_FORMAT,
                    depth_write_enabled: Some(true),
                    depth_compare: Some(wgpu::CompareFunction::Less),
                    stencil: wgpu::StencilState::default(),
                    bias: wgpu::DepthBiasState::default(),
                }),
                multisample: wgpu::MultisampleState::default(),
                fragment: Some(wgpu::FragmentState {
                    module,
                    entry_point: Some(if measure { "fs_measure" } else { "fs_main" }),
                    compilation_options: wgpu::PipelineCompilationOptions {
                        constants: &constants,
                        ..Default::default()
                    },
                    targets: if measure {
                        &targets_measured
                    } else {
                        &targets_plain
                    },
                }),
                multiview_mask: None,
                cache: None,
            })
        })
    }

    fn ensure_targets(&mut self, device: &wgpu::Device, atlas: u32, size: (u32, u32)) {
        if self.atlas.as_ref().is_none_or(|a| a.2 != atlas) {
            let (tex, view) = texture_2d(
                device,
                "shadow atlas",
                (atlas, atlas),
                Self::ATLAS_FORMAT,
                wgpu::TextureUsages::RENDER_ATTACHMENT | wgpu::TextureUsages::TEXTURE_BINDING,
            );
            self.atlas = Some((tex, view, atlas));
        }
        if self.depth.as_ref().is_none_or(|d| d.2 != size) {
            let (tex, view) = texture_2d(
                device,
                "main depth",
                size,
                Self::DEPTH_FORMAT,
                wgpu::TextureUsages::RENDER_ATTACHMENT | wgpu::TextureUsages::TEXTURE_BINDING,
            );
            self.depth = Some((tex, view, size));
        }
    }

    /// Encodes and submits one frame into `target` (of `size` pixels and the renderer's colour
    /// format). `camera` must be the camera the plan was built for. A plan whose atlas is
    /// larger than the device allows ([`Renderer::max_atlas`]) is refused, not clamped: its
    /// rectangles and matrices are laid out for that size.
    #[allow(clippy::too_many_arguments)]
    pub fn render(
        &mut self,
        device: &wgpu::Device,
        queue: &wgpu::Queue,
        target: &wgpu::TextureView,
        size: (u32, u32),
        scene: &GpuScene,
        plan: &ShadowPlan,
        camera: &Camera,
        settings: &RenderSettings,
    ) -> Result<FrameStats, String> {
        if plan.atlas_size > self.max_atlas {
            return Err(format!(
                "the plan's atlas ({0} x {0}) is larger than this device allows ({1} x {1})",
                plan.atlas_size, self.max_atlas
            ));
        }
        let size = (size.0.max(1), size.1.max(1));
        let atlas_size = plan.atlas_size.max(1);
        self.ensure_targets(device, atlas_size, size);
        let subs = &plan.subdivisions[..plan.subdivisions.len().min(MAX_SUBDIVISIONS)];
        let eye = EyeFrame::new(camera, size);
        self.write_uniforms(queue, plan, subs, &eye, settings, atlas_size);
        self.collect_async();
        let culled = culling::Culled::new(plan, subs.len(), &scene.objects, &eye.cam);
        let passes = self.prepare_passes(device, settings, size);
        let mut encoder = device.create_command_encoder(&wgpu::CommandEncoderDescriptor {
            label: Some("frame"),
        });
        self.encode_shadow_pass(
            device,
            &mut encoder,
            scene,
            subs,
            &culled.casters,
            atlas_size,
        );
        self.encode_main_pass(
            device,
            &mut encoder,
            target,
            scene,
            &culled.visible,
            &passes,
        );
        let copies = self.encode_compute(device, queue, &mut encoder, target, &eye, &passes);
        queue.submit([encoder.finish()]);
        self.begin_maps(copies);
        let draws = (
            culled
                .casters
                .iter()
                .map(|l| culling::draw_ranges(&scene.objects, l).len() as u32)
                .sum(),
            culling::draw_ranges(&scene.objects, &culled.visible).len() as u32,
        );
        let left_out = left_out(plan, &culled, scene.objects.len(), settings, &passes);
        Ok(FrameStats {
            draws,
            left_out,
            subdivisions_drawn: culled.casters.iter().filter(|l| !l.is_empty()).count(),
            rects: subs.iter().map(|s| s.rect).collect(),
            objects_per_subdivision: culled.casters.iter().map(|l| l.len() as u32).collect(),
            shadow_objects: culled.shadow_objects(),
            overdraw: culled.overdraw(),
            main_objects: culled.visible.len() as u32,
            atlas_size,
        })
    }

    /// Reads what earlier frames' asynchronous readbacks brought (browser path).
    fn collect_async(&mut self) {
        self.collect_pass_times();
        if let Some(m) = self.measure.as_mut() {
            m.collect();
        }
        if let Some(d) = self.depth_range.as_mut() {
            d.collect();
        }
        if let Some(sh) = self.shimmer.as_mut() {
            sh.collect();
        }
    }

    /// Writes the frame, subdivision and shadow-draw uniforms.
    #[allow(clippy::too_many_arguments)]
    fn write_uniforms(
        &mut self,
        queue: &wgpu::Queue,
        plan: &ShadowPlan,
        subs: &[crate::math::Subdivision],
        eye: &EyeFrame,
        settings: &RenderSettings,
        atlas_size: u32,
    ) {
        let frame = FrameUniform::new(eye, plan, settings, atlas_size, subs.len());
        queue.write_buffer(&self.frame_buf, 0, bytemuck::bytes_of(&frame));
        self.last_frame = frame;
        let (sub_data, draws) = uniforms::subdivision_uniforms(subs, eye.origin);
        for (i, draw) in draws.iter().enumerate() {
            queue.write_buffer(
                &self.shadow_draw_buf,
                i as u64 * SHADOW_DRAW_STRIDE,
                bytemuck::bytes_of(draw),
            );
        }
        queue.write_buffer(&self.subs_buf, 0, bytemuck::cast_slice(&sub_data));
    }

    /// What this frame's passes are: which run, with which main pipeline; creates the
    /// measurement targets and live probes they need.
    fn prepare_passes(
        &mut self,
        device: &wgpu::Device,
        settings: &RenderSettings,
        size: (u32, u32),
    ) -> Passes {
        let view = settings.view;
        let measure = settings.measure && self.measure_supported && view != ViewMode::Atlas;
        // The depth range needs compute shaders too, and a main pass that writes depth.
        let fit_depth = settings.depth_range && self.measure_supported && view != ViewMode::Atlas;
        let live = (settings.shimmer || view == ViewMode::Shimmer) && self.shimmer_supported;
        // A fixed probe set (the bench) stays; live probes follow the viewport and the PCF.
        let stale = |sh: &shimmer::Shimmer| {
            sh.live_size()
                .is_some_and(|s| s != size || sh.pcf() != settings.pcf)
        };
        if live && self.shimmer.as_ref().is_none_or(stale) {
            self.shimmer = Some(shimmer::Shimmer::live(
                device,
                size,
                self.color_format,
                settings.pcf,
            ));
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
            self.measure = Some(error::ErrorMeasure::new(device, size));
        }
        if fit_depth && self.depth_range.is_none() {
            self.depth_range = Some(depth_range::DepthRange::new(device));
        }
        let main = (view != ViewMode::Atlas).then(|| {
            let key = MainKey {
                view: view.shader_index(),
                pcf: settings.pcf.radius(),
                shadows: settings.shadows,
                measure,
            };
            self.main_pipeline(device, key).clone()
        });
        Passes {
            view,
            measure,
            fit_depth,
            probing,
            main,
        }
    }

    /// The shadow pass: each subdivision's casters into its rectangle of the atlas.
    fn encode_shadow_pass(
        &self,
        device: &wgpu::Device,
        encoder: &mut wgpu::CommandEncoder,
        scene: &GpuScene,
        subs: &[crate::math::Subdivision],
        casters: &[Vec<usize>],
        atlas_size: u32,
    ) {
        let Some((_, atlas_view, _)) = self.atlas.as_ref() else {
            return;
        };
        let shadow_bg = device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("shadow bind group"),
            layout: &self.shadow_bgl,
            entries: &[wgpu::BindGroupEntry {
                binding: 0,
                resource: wgpu::BindingResource::Buffer(wgpu::BufferBinding {
                    buffer: &self.shadow_draw_buf,
                    offset: 0,
                    size: wgpu::BufferSize::new(std::mem::size_of::<ShadowDrawUniform>() as u64),
                }),
            }],
        });
        let ts = self.timestamps.as_ref();
        let mut pass = encoder.begin_render_pass(&wgpu::RenderPassDescriptor {
            label: Some("shadow pass"),
            color_attachments: &[],
            depth_stencil_attachment: Some(wgpu::RenderPassDepthStencilAttachment {
                view: atlas_view,
                depth_ops: Some(wgpu::Operations {
                    load: wgpu::LoadOp::Clear(1.0),
                    store: wgpu::StoreOp::Store,
                }),
                stencil_ops: None,
            }),
            timestamp_writes: ts.map(|t| wgpu::RenderPassTimestampWrites {
                query_set: &t.set,
                beginning_of_pass_write_index: Some(Timestamps::SHADOW_BEGIN),
                end_of_pass_write_index: Some(Timestamps::SHADOW_END),
            }),
            occlusion_query_set: None,
            multiview_mask: None,
        });
        pass.set_pipeline(&self.shadow_pipeline);
        pass.set_vertex_buffer(0, scene.vertices.slice(..));
        pass.set_index_buffer(scene.indices.slice(..), wgpu::IndexFormat::Uint32);
        pass.set_viewport(0.0, 0.0, atlas_size as f32, atlas_size as f32, 0.0, 1.0);
        for (i, (s, list)) in subs.iter().zip(casters).enumerate() {
            let r = s.rect;
            let (x, y) = (r.x.min(atlas_size), r.y.min(atlas_size));
            let (w, h) = (r.w.min(atlas_size - x), r.h.min(atlas_size - y));
            if list.is_empty() || w == 0 || h == 0 {
                continue;
            }
            pass.set_scissor_rect(x, y, w, h);
            pass.set_bind_group(0, &shadow_bg, &[(i as u64 * SHADOW_DRAW_STRIDE) as u32]);
            for range in culling::draw_ranges(&scene.objects, list) {
                pass.draw_indexed(range, 0, 0..1);
            }
        }
    }

    /// The main pass (or the atlas view) into `target`, with the measurement target where the
    /// frame is measured.
    fn encode_main_pass(
        &self,
        device: &wgpu::Device,
        encoder: &mut wgpu::CommandEncoder,
        target: &wgpu::TextureView,
        scene: &GpuScene,
        visible: &[usize],
        passes: &Passes,
    ) {
        let (Some((_, atlas_view, _)), Some((_, depth_view, _))) =
            (self.atlas.as_ref(), self.depth.as_ref())
        else {
            return;
        };
        let measure_view = self
            .measure
            .as_ref()
            .filter(|_| passes.measure)
            .map(|m| &m.view);
        let color = Some(wgpu::RenderPassColorAttachment {
            view: target,
            depth_slice: None,
            resolve_target: None,
            ops: wgpu::Operations {
                load: wgpu::LoadOp::Clear(wgpu::Color {
                    r: 0.55,
                    g: 0.68,
                    b: 0.85,
                    a: 1.0,
                }),
                store: wgpu::StoreOp::Store,
            },
        });
        let measured = measure_view.map(|view| wgpu::RenderPassColorAttachment {
            view,
            depth_slice: None,
            resolve_target: None,
            ops: wgpu::Operations {
                load: wgpu::LoadOp::Clear(wgpu::Color::TRANSPARENT),
                store: wgpu::StoreOp::Store,
            },
        });
        let with_measure = measured.is_some();
        let attachments = [color, measured];
        let attachments = if with_measure {
            &attachments[..]
        } else {
            &attachments[..1]
        };
        let keep_depth = passes.fit_depth || passes.probing;
        let ts = self.timestamps.as_ref();
        let mut pass = encoder.begin_render_pass(&wgpu::RenderPassDescriptor {
            label: Some("main pass"),
            color_attachments: attachments,
            depth_stencil_attachment: passes.main.as_ref().map(|_| {
                wgpu::RenderPassDepthStencilAttachment {
                    view: depth_view,
                    depth_ops: Some(wgpu::Operations {
                        load: wgpu::LoadOp::Clear(1.0),
                        store: if keep_depth {
                            wgpu::StoreOp::Store
                        } else {
                            wgpu::StoreOp::Discard
                        },
                    }),
                    stencil_ops: None,
                }
            }),
            timestamp_writes: ts.map(|t| wgpu::RenderPassTimestampWrites {
                query_set: &t.set,
                beginning_of_pass_write_index: Some(Timestamps::MAIN_BEGIN),
                end_of_pass_write_index: Some(Timestamps::MAIN_END),
            }),
            occlusion_query_set: None,
            multiview_mask: None,
        });
        match &passes.main {
            Some(p) => {
                let main_bg = self.frame_bind_group(
                    device,
                    "main bind group",
                    &self.main_bgl,
                    atlas_view,
                    &self.compare_sampler,
                );
                pass.set_pipeline(p);
                pass.set_bind_group(0, &main_bg, &[]);
                pass.set_vertex_buffer(0, scene.vertices.slice(..));
                pass.set_index_buffer(scene.indices.slice(..), wgpu::IndexFormat::Uint32);
                for range in culling::draw_ranges(&scene.objects, visible) {
                    pass.draw_indexed(range, 0, 0..1);
                }
            }
            None => {
                let atlas_bg = self.atlas_bind_group(device, atlas_view);
                pass.set_pipeline(&self.atlas_pipeline);
                pass.set_bind_group(0, &atlas_bg, &[]);
                pass.draw(0..3, 0..1);
            }
        }
    }

    /// The compute passes after the main pass (visible depth range, shimmer probes, error
    /// statistics) and the timestamps' resolve, with the copies into their readbacks.
    fn encode_compute(
        &mut self,
        device: &wgpu::Device,
        queue: &wgpu::Queue,
        encoder: &mut wgpu::CommandEncoder,
        target: &wgpu::TextureView,
        eye: &EyeFrame,
        passes: &Passes,
    ) -> Copies {
        let (Some((_, atlas_view, _)), Some((_, depth_view, _))) =
            (self.atlas.as_ref(), self.depth.as_ref())
        else {
            return Copies::default();
        };
        let cam = &eye.cam;
        let depth = match self.depth_range.as_mut().filter(|_| passes.fit_depth) {
            Some(d) => d.encode(
                device, queue, encoder, depth_view, eye.size, cam.near, cam.far,
            ),
            None => false,
        };
        let probes = match self.shimmer.as_mut().filter(|_| passes.probing) {
            Some(sh) => {
                let inputs = shimmer::ProbeInputs {
                    frame: &self.frame_buf,
                    subdivisions: &self.subs_buf,
                    atlas: atlas_view,
                    compare: &self.compare_sampler,
                    depth: depth_view,
                    near_far: (cam.near, cam.far),
                    rel_from_clip: eye.clip_from_rel.inverse(),
                };
                let overlay = (passes.view == ViewMode::Shimmer).then_some(target);
                sh.encode(device, queue, encoder, &inputs, overlay)
            }
            None => false,
        };
        let ts = self.timestamps.as_ref();
        let error_ts = ts.map(|t| wgpu::ComputePassTimestampWrites {
            query_set: &t.set,
            beginning_of_pass_write_index: Some(Timestamps::ERROR_BEGIN),
            end_of_pass_write_index: Some(Timestamps::ERROR_END),
        });
        let measured = self
            .measure
            .as_ref()
            .filter(|_| passes.measure)
            .is_some_and(|m| m.encode(device, encoder, error_ts));
        let timestamps = match ts.filter(|t| t.readback.is_idle()) {
            Some(t) => {
                // The error pass's two timestamps exist only in measured frames.
                let n = if passes.measure {
                    Timestamps::COUNT
                } else {
                    Timestamps::ERROR_BEGIN
                };
                encoder.resolve_query_set(&t.set, 0..n, &t.resolve, 0);
                encoder.copy_buffer_to_buffer(
                    &t.resolve,
                    0,
                    &t.readback.buffer,
                    0,
                    u64::from(n) * 8,
                );
                t.measured
                    .store(passes.measure, std::sync::atomic::Ordering::Release);
                true
            }
            None => false,
        };
        Copies {
            timestamps,
            measured,
            depth,
            probes,
        }
    }

    /// Browser path: starts mapping the readbacks copied into by the frame just submitted (the
    /// browser cannot block; they are read at a later frame). Native reads block instead.
    fn begin_maps(&self, copies: Copies) {
        #[cfg(target_arch = "wasm32")]
        {
            if let Some(t) = self.timestamps.as_ref().filter(|_| copies.timestamps) {
                t.readback.begin_map();
            }
            if let Some(m) = self.measure.as_ref().filter(|_| copies.measured) {
                m.begin_map();
            }
            if let Some(d) = self.depth_range.as_ref().filter(|_| copies.depth) {
                d.begin_map();
            }
            if let Some(sh) = self.shimmer.as_ref().filter(|_| copies.probes) {
                sh.begin_map();
            }
        }
        #[cfg(not(target_arch = "wasm32"))]
        let _ = copies;
    }

    /// Reads an asynchronously mapped timestamp buffer, if one is ready (browser path).
    fn collect_pass_times(&mut self) {
        let Some(t) = self.timestamps.as_mut() else {
            return;
        };
        if let Some(ticks) = t.readback.take(bytemuck::pod_collect_to_vec::<u8, u64>) {
            t.last = Some(pass_times(
                &ticks,
                t.period_ns,
                t.measured.load(std::sync::atomic::Ordering::Acquire),
            ));
        }
    }

    /// The most recent GPU pass times read asynchronously (a few frames old), if any.
    pub fn last_pass_times(&self) -> Option<PassTimes> {
        self.timestamps.as_ref().and_then(|t| t.last)
    }

    /// Whether the device has timestamp queries.
    pub fn has_timestamps(&self) -> bool {
        self.timestamps.is_some()
    }

    fn atlas_bind_group(
        &self,
        device: &wgpu::Device,
        atlas_view: &wgpu::TextureView,
    ) -> wgpu::BindGroup {
        self.frame_bind_group(
            device,
            "atlas view bind group",
            &self.atlas_bgl,
            atlas_view,
            &self.nearest_sampler,
        )
    }

    /// The bind group the main and atlas passes share the shape of: frame uniform, subdivision
    /// uniforms, the atlas and a sampler of it.
    fn frame_bind_group(
        &self,
        device: &wgpu::Device,
        label: &str,
        layout: &wgpu::BindGroupLayout,
        atlas_view: &wgpu::TextureView,
        sampler: &wgpu::Sampler,
    ) -> wgpu::BindGroup {
        device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some(label),
            layout,
            entries: &[
                wgpu::BindGroupEntry {
                    binding: 0,
                    resource: self.frame_buf.as_entire_binding(),
                },
                wgpu::BindGroupEntry {
                    binding: 1,
                    resource: self.subs_buf.as_entire_binding(),
                },
                wgpu::BindGroupEntry {
                    binding: 2,
                    resource: wgpu::BindingResource::TextureView(atlas_view),
                },
                wgpu::BindGroupEntry {
                    binding: 3,
                    resource: wgpu::BindingResource::Sampler(sampler),
                },
            ],
        })
    }

    /// Draws the atlas debug view alone into `target` (of `size` pixels), from the atlas of the
    /// last [`Renderer::render`].
    pub fn draw_atlas_view(
        &mut self,
        device: &wgpu::Device,
        queue: &wgpu::Queue,
        target: &wgpu::TextureView,
        size: (u32, u32),
    ) {
        let Some((_, atlas_view, _)) = self.atlas.as_ref() else {
            return;
        };
        let mut frame = self.last_frame;
        frame.atlas[2] = size.0.max(1) as f32;
        frame.atlas[3] = size.1.max(1) as f32;
        queue.write_buffer(&self.frame_buf, 0, bytemuck::bytes_of(&frame));
        let bg = self.atlas_bind_group(device, atlas_view);
        let mut encoder = device.create_command_encoder(&wgpu::CommandEncoderDescriptor {
            label: Some("atlas view"),
        });
        {
            let mut pass = encoder.begin_render_pass(&wgpu::RenderPassDescriptor {
                label: Some("atlas view pass"),
                color_attachments: &[Some(wgpu::RenderPassColorAttachment {
                    view: target,
                    depth_slice: None,
                    resolve_target: None,
                    ops: wgpu::Operations {
                        load: wgpu::LoadOp::Clear(wgpu::Color::BLACK),
                        store: wgpu::StoreOp::Store,
                    },
                })],
                depth_stencil_attachment: None,
                timestamp_writes: None,
                occlusion_query_set: None,
                multiview_mask: None,
            });
            pass.set_pipeline(&self.atlas_pipeline);
            pass.set_bind_group(0, &bg, &[]);
            pass.draw(0..3, 0..1);
        }
        queue.submit([encoder.finish()]);
    }

    /// Reads the GPU pass times of the last submitted frame, blocking until it finished.
    /// `None` when the adapter has no timestamp queries.
    #[cfg(not(target_arch = "wasm32"))]
    pub fn read_pass_times(&self, device: &wgpu::Device) -> Option<PassTimes> {
        let t = self.timestamps.as_ref()?;
        let ticks = t
            .readback
            .read_blocking(device, bytemuck::pod_collect_to_vec::<u8, u64>)?;
        Some(pass_times(
            &ticks,
            t.period_ns,
            t.measured.load(std::sync::atomic::Ordering::Acquire),
        ))
    }
}

/// What a frame with `passes` left out of `plan` and of the `objects` (see [`LeftOut`]).
fn left_out(
    plan: &ShadowPlan,
    culled: &culling::Culled,
    objects: usize,
    settings: &RenderSettings,
    passes: &Passes,
) -> LeftOut {
    let empty = plan.choice.empty;
    let built = plan.subdivisions.len() as u32;
    let casters_culled: Vec<u32> = culled
        .casters
        .iter()
        .map(|l| (objects - l.len()) as u32)
        .collect();
    let mut features_off = Vec::new();
    let main = passes.main.is_some();
    if main && !settings.shadows {
        features_off.push("shadow lookup");
    }
    if main && settings.shadows && settings.pcf == Pcf::Off {
        features_off.push("pcf");
    }
    if !passes.measure {
        features_off.push("error measurement");
    }
    if !passes.fit_depth {
        features_off.push("visible depth range");
    }
    if !passes.probing {
        features_off.push("shimmer probes");
    }
    if !main {
        features_off.push("main pass (atlas view)");
    }
    LeftOut {
        empty_subdivisions: empty,
        texels_handed: if empty + built > 0 {
            f64::from(empty) / f64::from(empty + built)
        } else {
            0.0
        },
        splits_not_kept: plan.choice.asked_k.saturating_sub(plan.choice.kept_k),
        culled: (
            casters_culled.iter().map(|&c| u64::from(c)).sum(),
            (objects - culled.visible.len()) as u32,
        ),
        casters_culled,
        features_off,
    }
}

/// Pass times from the resolved timestamps (shadow, main, and the error pass if measured).
fn pass_times(ticks: &[u64], period_ns: f32, measured: bool) -> PassTimes {
    let ms = |a: u64, b: u64| b.saturating_sub(a) as f64 * f64::from(period_ns) * 1e-6;
    match ticks {
        [a, b, c, d, e, f, ..] => PassTimes {
            shadow_ms: ms(*a, *b),
            main_ms: ms(*c, *d),
            error_ms: measured.then(|| ms(*e, *f)),
        },
        _ => PassTimes::default(),
    }
}

use bytemuck::Zeroable;
