//! wgpu only: turns a [`ShadowPlan`] and a scene into GPU passes, drawn into any `TextureView`
//! it is handed (a window surface, a canvas, an off-screen texture). Never imports egui.
//!
//! Passes, in order, one file each beside its shader:
//! 1. **shadow** (`shadow_pass`, `wgsl/shadow.wgsl`): one depth atlas
//!    ([`Renderer::ATLAS_FORMAT`]); each subdivision's casters, culled against its light-space
//!    region (`culling`), are drawn with its clip matrix (which covers the whole atlas) under a
//!    scissor of its rectangle. The fragment shader writes the linear light depth, so nothing is
//!    clipped by depth: casters in front of the near plane clamp to 0 and still cast, on every
//!    adapter (no `DEPTH_CLIP_CONTROL` needed, which WebGPU in some browsers and WebGL2 lack).
//! 2. **main** (`main_pass`, `wgsl/main.wgsl`): diffuse + ambient with the shadow lookup
//!    (subdivision selection by planes, comparison sampler, optional PCF, biases in texels of
//!    the local map), or a debug view. View and PCF are pipeline constants: what is off costs
//!    nothing. In [`ViewMode::Atlas`] the **atlas view** (`atlas_view`, `wgsl/atlas.wgsl`)
//!    takes its place.
//! 3. **compute** (`measurements`): the visible depth range, the shimmer probes and the error
//!    statistics, where asked and where the device has compute shaders; GPU times from
//!    `timestamps`.
//!
//! This module only orchestrates: the uniforms (`uniforms`), culling, the passes and the
//! figures of a frame (`stats`).

mod atlas_view;
pub mod culling;
pub mod depth_range;
pub mod device_errors;
pub mod error;
pub mod gpu;
mod gpu_scene;
mod main_pass;
mod measurements;
mod overlay;
mod page_cache;
mod pipelines;
pub mod readback;
pub mod resources;
pub mod sample_bounds;
pub mod settings;
pub mod shaders;
mod shadow_pass;
pub mod shimmer;
mod stats;
mod timestamps;
mod uniforms;

use bytemuck::Zeroable;

use crate::math::{Camera, ShadowPlan};
use atlas_view::AtlasView;
use gpu::{FrameUniform, MAX_SUBDIVISIONS};
pub use gpu_scene::GpuScene;
use main_pass::{MainDraw, MainKey, MainPass, MainTargets, Stream};
use measurements::{ComputeInputs, Measurements};
pub use resources::texture_2d;
pub use settings::{Pcf, RenderSettings, ViewMode};
use shadow_pass::ShadowPass;
pub use shadow_pass::{MAX_DRAWS, PageDraws};
pub use stats::{FrameStats, LeftOut};
pub use timestamps::PassTimes;
use timestamps::Timestamps;
use uniforms::{EyeFrame, FrameBuffers};

/// One frame's inputs to [`Renderer::encode_and_submit`].
struct Frame<'a> {
    scene: &'a GpuScene,
    /// What the shadow pass draws: the subdivisions, or a paged plan's pages and fallback map.
    draws: &'a [crate::math::Subdivision],
    culled: &'a culling::Culled,
    eye: &'a EyeFrame,
    settings: &'a RenderSettings,
    wanted: measurements::Wanted,
    /// The main pass's pipeline and its masked variant; `None` in the atlas view.
    main: Option<(&'a wgpu::RenderPipeline, Option<&'a wgpu::RenderPipeline>)>,
    overlay_on: bool,
    atlas_size: u32,
    /// The plan drawn.
    plan: &'a ShadowPlan,
    /// The plan whose pages the marking pass marks.
    mark: Option<&'a ShadowPlan>,
    /// Which draws are drawn (cached pages kept).
    redraw: &'a page_cache::Redraw,
}

/// A texture the renderer owns, its view and its size.
struct Owned {
    texture: wgpu::Texture,
    view: wgpu::TextureView,
    size: (u32, u32),
}

/// The renderer: the passes, the atlas and depth targets, the per-frame buffers.
pub struct Renderer {
    color_format: wgpu::TextureFormat,
    shadow: ShadowPass,
    main: MainPass,
    atlas_view: AtlasView,
    buffers: FrameBuffers,
    atlas: Option<Owned>,
    depth: Option<Owned>,
    timestamps: Option<Timestamps>,
    max_atlas: u32,
    /// The last frame uniform, reused by [`Renderer::draw_atlas_view`].
    last_frame: FrameUniform,
    measurements: Measurements,
    /// The observer view's overlay pass, made on first use.
    overlay: Option<overlay::OverlayPass>,
    /// The plan the next frame marks the pages of ([`Renderer::mark_next`]).
    mark_next: Option<ShadowPlan>,
    /// What the atlas holds of earlier frames' pages.
    page_cache: page_cache::PageCache,
    /// Atlases made so far (the cache's records are of one).
    atlases_made: u64,
}

impl Renderer {
    /// Format of the shadow atlas.
    pub const ATLAS_FORMAT: wgpu::TextureFormat = pipelines::ATLAS_FORMAT;
    /// Format of the main pass's depth buffer.
    pub const DEPTH_FORMAT: wgpu::TextureFormat = pipelines::DEPTH_FORMAT;

    /// The device features the renderer uses when the adapter has them.
    pub fn wanted_features() -> wgpu::Features {
        // Clip distances: a paged plan's shadow pass batched (`wgsl/shadow_pages.wgsl`).
        wgpu::Features::TIMESTAMP_QUERY | wgpu::Features::CLIP_DISTANCES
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
        Self {
            color_format,
            shadow: ShadowPass::new(
                device,
                (fixed.shadow, fixed.shadow_masked, fixed.shadow_clear),
                layouts.shadow,
                fixed.shadow_pages,
            ),
            main: MainPass::new(
                device,
                fixed.main_module,
                fixed.main_layout,
                layouts.main,
                color_format,
            ),
            atlas_view: AtlasView::new(device, fixed.atlas, layouts.atlas),
            buffers: FrameBuffers::new(device),
            atlas: None,
            depth: None,
            timestamps: Timestamps::new(device, queue),
            max_atlas: device.limits().max_texture_dimension_2d,
            last_frame: FrameUniform::zeroed(),
            measurements: Measurements::new(device),
            overlay: None,
            mark_next: None,
            page_cache: Default::default(),
            atlases_made: 0,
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
        // A paged plan draws its pages (and its fallback map), each culled on its own.
        let paged = plan.paged().then(|| ShadowPlan {
            subdivisions: plan.draws(),
            pages: None,
            ..plan.clone()
        });
        let drawn = paged.as_ref().unwrap_or(plan);
        let draws = &drawn.subdivisions[..drawn.subdivisions.len().min(shadow_pass::MAX_DRAWS)];
        // A batched paged frame culls the scene's clusters to its pages (see `shadow_pass`).
        let pages = plan.pages.as_ref().map_or(0, |p| p.pages.len());
        let batched = paged.is_some() && self.shadow.batches(pages);
        let casters = if batched {
            &scene.clusters[..]
        } else {
            &scene.objects[..]
        };
        let culled =
            culling::Culled::with_casters(drawn, draws.len(), (casters, &scene.objects), &eye.cam);
        // The cache's scene: the upload, and whether the casters' indices are of clusters.
        let redraw = self.page_cache.frame(
            draws,
            pages.min(draws.len()),
            &culled.casters,
            (
                scene.generation << 1 | u64::from(batched),
                (atlas_size, self.atlases_made),
            ),
            settings.cache_pages && paged.is_some(),
        );
        let depths = if paged.is_some() {
            vec![[0.0, 1.0]; subs.len()]
        } else {
            uniforms::caster_depths(subs, &culled.casters, &scene.objects)
        };
        self.write_uniforms(queue, plan, subs, &depths, &eye, settings, atlas_size);
        let draw_uniforms = uniforms::draw_uniforms(draws, eye.origin, atlas_size);
        self.shadow.write(queue, &draw_uniforms);
        self.shadow.prepare(
            device,
            queue,
            batched,
            (casters, &culled.casters, &redraw),
            (&draw_uniforms, atlas_size),
        );
        self.buffers.write_pages(queue, plan, subs.len());
        // The marking pass: the plan asked for, else the plan drawn (its own rectangles).
        let mark = self.mark_next.take().or_else(|| {
            (settings.mark_pages > 0).then(|| ShadowPlan {
                pages: None,
                ..plan.clone()
            })
        });
        self.collect_async();
        let wanted = self
            .measurements
            .prepare(device, settings, size, self.color_format);
        let (pipeline, masked) = self.main_pipelines(device, scene, settings, wanted);
        let overlay_on = pipeline.is_some()
            && self
                .overlay
                .as_mut()
                .is_some_and(|o| o.write(device, queue, eye.origin));
        let frame = Frame {
            scene,
            draws,
            culled: &culled,
            eye: &eye,
            settings,
            wanted,
            main: pipeline.as_ref().map(|p| (p, masked.as_ref())),
            overlay_on,
            atlas_size,
            plan,
            mark: mark.as_ref(),
            redraw: &redraw,
        };
        let draws = self.encode_and_submit(device, queue, target, &frame)?;
        let ran = stats::Ran {
            main: pipeline.is_some(),
            measure: wanted.measure,
            fit_depth: wanted.fit_depth,
            probing: wanted.probing,
        };
        let mut stats = FrameStats::new(
            plan,
            subs,
            &culled,
            (scene, casters.len()),
            settings,
            ran,
            atlas_size,
            draws,
        );
        stats.pages_kept = redraw.kept();
        Ok(stats)
    }

    /// The main pass's pipelines for this frame: the scene's (none in the atlas view) and,
    /// where the scene has alpha-masked objects, the masked variant.
    fn main_pipelines(
        &mut self,
        device: &wgpu::Device,
        scene: &GpuScene,
        settings: &RenderSettings,
        wanted: measurements::Wanted,
    ) -> (Option<wgpu::RenderPipeline>, Option<wgpu::RenderPipeline>) {
        let key = (settings.view != ViewMode::Atlas).then(|| MainKey {
            view: settings.view.shader_index(),
            pcf: settings.pcf.radius(),
            shadows: settings.shadows,
            measure: wanted.measure,
            stream: if scene.textured() {
                Stream::Textured
            } else {
                Stream::Plain
            },
        });
        let pipeline = key.map(|k| self.main.pipeline(device, k).clone());
        let masked = key
            .filter(|_| scene.surface.as_ref().is_some_and(|s| s.any_masked))
            .map(|k| {
                let k = MainKey {
                    stream: Stream::Masked,
                    ..k
                };
                self.main.pipeline(device, k).clone()
            });
        (pipeline, masked)
    }

    /// Encodes the passes of `frame` (shadow, main or atlas view, overlay, compute, timestamp
    /// resolve), submits them and starts the readbacks' maps. Returns the shadow and main
    /// passes' draw counts.
    fn encode_and_submit(
        &mut self,
        device: &wgpu::Device,
        queue: &wgpu::Queue,
        target: &wgpu::TextureView,
        frame: &Frame,
    ) -> Result<(u32, u32), String> {
        let (Some(atlas), Some(depth)) = (self.atlas.as_ref(), self.depth.as_ref()) else {
            return Err("internal error: no render targets".into());
        };
        let mut encoder = device.create_command_encoder(&wgpu::CommandEncoderDescriptor {
            label: Some("frame"),
        });
        let ts = self.timestamps.as_ref();
        let shadow_draws = self.shadow.encode(
            device,
            &mut encoder,
            frame.scene,
            (frame.draws, &frame.culled.casters, frame.redraw),
            (&atlas.view, frame.atlas_size),
            ts,
        );
        let draw = match frame.main {
            Some((pipeline, masked)) => MainDraw::Scene {
                pipeline,
                masked,
                visible: &frame.culled.visible,
            },
            None => MainDraw::Atlas(&self.atlas_view),
        };
        let wanted = frame.wanted;
        let targets = MainTargets {
            color: target,
            depth: &depth.view,
            measure: self.measurements.measure_view(wanted),
            keep_depth: wanted.fit_depth
                || wanted.fit_samples
                || wanted.probing
                || frame.overlay_on,
        };
        let main_draws = self.main.encode(
            device,
            &mut encoder,
            &targets,
            &self.buffers,
            &atlas.view,
            frame.scene,
            draw,
            ts,
        );
        if let Some(o) = self.overlay.as_ref().filter(|_| frame.overlay_on) {
            o.encode(device, &mut encoder, &self.buffers, (target, &depth.view));
        }
        let inputs = ComputeInputs {
            target,
            atlas: &atlas.view,
            depth: &depth.view,
            compare: &self.main.compare_sampler,
            buffers: &self.buffers,
            eye: frame.eye,
            view: frame.settings.view,
            plan: frame.plan,
            mark: frame.mark,
        };
        let copies = self
            .measurements
            .encode(device, queue, &mut encoder, &inputs, wanted, ts);
        let timestamps_copied = ts.is_some_and(|t| t.encode_resolve(&mut encoder, copies.timed));
        queue.submit([encoder.finish()]);
        self.measurements.begin_maps(copies);
        #[cfg(target_arch = "wasm32")]
        if let Some(t) = self.timestamps.as_ref().filter(|_| timestamps_copied) {
            t.readback.begin_map();
        }
        #[cfg(not(target_arch = "wasm32"))]
        let _ = timestamps_copied;
        Ok((shadow_draws, main_draws))
    }

    /// The plan whose pages the next frame's marking pass marks (with the sample reduction
    /// on): the demo marks the plan it will draw next, one frame late as the sample fit is.
    /// Without, a frame with [`RenderSettings::mark_pages`] marks the plan it draws.
    pub fn mark_next(&mut self, plan: Option<ShadowPlan>) {
        self.mark_next = plan;
    }

    /// Sets the overlay drawn over the scene in every following frame (the observer view:
    /// [`crate::math::error::observer::Overlay`], world space), or none. Not drawn in the atlas view.
    pub fn set_overlay(
        &mut self,
        device: &wgpu::Device,
        overlay: Option<crate::math::error::observer::Overlay>,
    ) {
        match overlay {
            Some(o) => {
                let format = self.color_format;
                self.overlay
                    .get_or_insert_with(|| overlay::OverlayPass::new(device, format))
                    .overlay = Some(o);
            }
            None => {
                if let Some(pass) = &mut self.overlay {
                    pass.overlay = None;
                }
            }
        }
    }

    fn ensure_targets(&mut self, device: &wgpu::Device, atlas: u32, size: (u32, u32)) {
        let usage = wgpu::TextureUsages::RENDER_ATTACHMENT | wgpu::TextureUsages::TEXTURE_BINDING;
        let make = |label, size, format, usage| {
            let (texture, view) = texture_2d(device, label, size, format, usage);
            Owned {
                texture,
                view,
                size,
            }
        };
        if self.atlas.as_ref().is_none_or(|a| a.size != (atlas, atlas)) {
            self.atlases_made += 1;
            // Copied out by the test of the batched shadow pass.
            self.atlas = Some(make(
                "shadow atlas",
                (atlas, atlas),
                Self::ATLAS_FORMAT,
                usage | wgpu::TextureUsages::COPY_SRC,
            ));
        }
        if self.depth.as_ref().is_none_or(|d| d.size != size) {
            // Copied out by the tests of the reductions that read it.
            let usage = usage | wgpu::TextureUsages::COPY_SRC;
            self.depth = Some(make("main depth", size, Self::DEPTH_FORMAT, usage));
        }
    }

    /// Writes the frame, subdivision and shadow-draw uniforms (`depths`: each subdivision's
    /// casters' depth range, for the atlas view).
    #[allow(clippy::too_many_arguments)]
    fn write_uniforms(
        &mut self,
        queue: &wgpu::Queue,
        plan: &ShadowPlan,
        subs: &[crate::math::Subdivision],
        depths: &[[f32; 2]],
        eye: &EyeFrame,
        settings: &RenderSettings,
        atlas_size: u32,
    ) {
        let frame = FrameUniform::new(eye, plan, settings, atlas_size, subs.len());
        queue.write_buffer(&self.buffers.frame, 0, bytemuck::bytes_of(&frame));
        self.last_frame = frame;
        let mut sub_data = uniforms::subdivision_uniforms(subs, eye.origin);
        for (u, d) in sub_data.iter_mut().zip(depths) {
            u.depth = [d[0], d[1], 0.0, 0.0];
        }
        if let Some(pages) = &plan.pages {
            for (i, u) in sub_data.iter_mut().enumerate() {
                if let Some(c) = pages.coarse_of(i) {
                    u.group[1] = c.x | (c.y << 16);
                    u.group[2] = c.w | (c.h << 16);
                    u.group[3] = 1;
                }
            }
        }
        queue.write_buffer(&self.buffers.subs, 0, bytemuck::cast_slice(&sub_data));
    }

    /// Reads what earlier frames' asynchronous readbacks brought (browser path).
    fn collect_async(&mut self) {
        if let Some(t) = self.timestamps.as_mut() {
            t.collect();
        }
        self.measurements.collect();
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
        if let Some(atlas) = self.atlas.as_ref() {
            let frame = self.last_frame;
            let buffers = &self.buffers;
            self.atlas_view
                .draw(device, queue, target, size, buffers, &atlas.view, frame);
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
        self.measurements.set_probes(device, probes, pcf);
    }

    /// The attached probe set.
    pub fn probes_mut(&mut self) -> Option<&mut shimmer::Shimmer> {
        self.measurements.shimmer.as_mut()
    }

    /// The shimmer counts read asynchronously (browser), a few frames old.
    pub fn last_shimmer(&self) -> Option<shimmer::ShimmerCounts> {
        self.measurements.last_shimmer()
    }

    /// The visible depth range (smallest and largest view depth of a drawn pixel) read
    /// asynchronously (browser), a few frames old; `None` before the first or without compute.
    pub fn visible_depth(&self) -> Option<(f64, f64)> {
        self.measurements.visible_depth()
    }

    /// The bounds of the visible pixels per subdivision read asynchronously (browser), a few
    /// frames old, with the plan and camera of that frame.
    pub fn last_samples(&self) -> Option<&sample_bounds::SampleRead> {
        self.measurements.sample_bounds.as_ref()?.last.as_ref()
    }

    /// The marks of the last samples read and their frame's camera, taken out (a later call
    /// gets none until another frame's marks are read).
    pub fn take_last_marks(
        &mut self,
    ) -> Option<((ShadowPlan, crate::math::pages::PageNeeds), Camera)> {
        let last = self.measurements.sample_bounds.as_mut()?.last.as_mut()?;
        Some((last.needs.take()?, last.camera))
    }

    /// Drops the samples read so far and those being read (the scene changed).
    pub fn forget_samples(&mut self) {
        if let Some(s) = self.measurements.sample_bounds.as_mut() {
            s.forget();
        }
    }

    /// Whether plans can be fitted to the visible pixels (the reduction: compute, and a
    /// compute shader that reads the depth buffer; not on GL).
    pub fn can_fit_samples(&self) -> bool {
        self.measurements.sample_bounds_supported
    }

    /// The error statistics read asynchronously (browser), a few frames old.
    pub fn last_error_stats(&self) -> Option<error::ErrorStats> {
        self.measurements.last_error_stats()
    }

    /// The most recent GPU pass times read asynchronously (a few frames old), if any.
    pub fn last_pass_times(&self) -> Option<PassTimes> {
        self.timestamps.as_ref().and_then(Timestamps::last)
    }

    /// Whether the device has compute shaders and storage buffers enough for the measurement
    /// passes, by its limits (WebGL2 has none); a pass may still be refused when made
    /// ([`Renderer::take_notes`]).
    pub fn has_compute(&self) -> bool {
        self.measurements.has_compute
    }

    /// Whether the device has what the shimmer probes need (compute, three storage buffers a
    /// stage), by its limits; they may still be refused when made ([`Renderer::take_notes`]).
    pub fn has_probes(&self) -> bool {
        self.measurements.has_probes
    }

    /// Whether the device can measure the error on the GPU (WebGL2 cannot: no compute).
    pub fn can_measure(&self) -> bool {
        self.measurements.measure_supported
    }

    /// Whether the live shimmer measure can run (compute and three storage buffers a stage).
    pub fn can_measure_shimmer(&self) -> bool {
        self.measurements.shimmer_supported
    }

    /// Whether near and far can be fitted to the visible depth range (compute, and a compute
    /// shader that reads the depth buffer: not on GL).
    pub fn can_fit_depth(&self) -> bool {
        self.measurements.depth_range_supported
    }

    /// What the renderer turned off since the last call because the adapter refused its
    /// pipelines, one line each (for the panel or the command line).
    pub fn take_notes(&mut self) -> Vec<String> {
        std::mem::take(&mut self.measurements.notes)
    }

    /// Whether the device has timestamp queries.
    pub fn has_timestamps(&self) -> bool {
        self.timestamps.is_some()
    }

    /// The shadow atlas of the last frame (`Depth32Float`).
    pub fn atlas_texture(&self) -> Option<&wgpu::Texture> {
        self.atlas.as_ref().map(|a| &a.texture)
    }

    /// Whether a paged plan's shadow pass can be drawn batched on this device (it has clip
    /// distances; see `shadow_pass`).
    pub fn batches_pages(&self) -> bool {
        self.shadow.can_batch()
    }

    /// How a paged plan's shadow pass draws its pages ([`PageDraws`]: by default batched, its
    /// clusters culled to the pages, from `shadow_pass::BATCH_PAGES` pages where the device
    /// can, else scissored). The same atlas either way (a test compares).
    pub fn set_page_draws(&mut self, how: PageDraws) {
        self.shadow.page_draws = how;
    }

    /// The main pass's depth buffer of the last frame (`Depth32Float`, `[0, 1]`, cleared to 1).
    pub fn depth_texture(&self) -> Option<&wgpu::Texture> {
        self.depth.as_ref().map(|d| &d.texture)
    }

    /// The measurement target of the last measured frame (m, image-space m, visibility, 1).
    pub fn measure_texture(&self) -> Option<&wgpu::Texture> {
        self.measurements.measure.as_ref().map(|m| &m.texture)
    }

    /// Bytes of GPU memory the renderer holds now: the atlas, the depth target, the uniform
    /// buffers, the timestamp buffers and the measurement passes created so far (not the
    /// pipelines, nor the scene: [`GpuScene::gpu_bytes`]).
    pub fn gpu_bytes(&self) -> u64 {
        let tex = |t: &Option<Owned>| {
            t.as_ref()
                .map_or(0, |o| resources::texture_bytes(&o.texture))
        };
        tex(&self.atlas)
            + tex(&self.depth)
            + self.buffers.gpu_bytes()
            + self.shadow.draw_buf.size()
            + self.timestamps.as_ref().map_or(0, Timestamps::gpu_bytes)
            + self.measurements.gpu_bytes()
            + self
                .overlay
                .as_ref()
                .map_or(0, overlay::OverlayPass::gpu_bytes)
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
}

/// Native readbacks: each blocks until the last submitted frame finished.
#[cfg(not(target_arch = "wasm32"))]
impl Renderer {
    /// The GPU pass times of the last frame; `None` without timestamp queries.
    pub fn read_pass_times(&self, device: &wgpu::Device) -> Option<PassTimes> {
        self.timestamps.as_ref()?.read(device)
    }

    /// The error statistics of the last measured frame.
    pub fn read_error_stats(&self, device: &wgpu::Device) -> Option<error::ErrorStats> {
        self.measurements.measure.as_ref()?.read(device)
    }

    /// The visible depth range of the last frame rendered with [`RenderSettings::depth_range`].
    pub fn read_visible_depth(&self, device: &wgpu::Device) -> Option<(f64, f64)> {
        self.measurements.depth_range.as_ref()?.read(device)
    }

    /// The bounds of the visible pixels per subdivision of the last frame rendered with
    /// [`RenderSettings::sample_bounds`] (one per subdivision drawn, `None` where no pixel
    /// selected it).
    pub fn read_samples(&self, device: &wgpu::Device) -> Option<sample_bounds::SampleRead> {
        self.measurements.sample_bounds.as_ref()?.read(device)
    }

    /// The shimmer counts of the last frame.
    pub fn read_shimmer(&self, device: &wgpu::Device) -> Option<shimmer::ShimmerCounts> {
        self.measurements.shimmer.as_ref()?.read(device)
    }
}
