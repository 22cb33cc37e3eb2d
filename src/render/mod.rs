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

pub mod depth_range;
pub mod error;
pub mod gpu;
pub mod readback;
pub mod shaders;
pub mod shimmer;

use std::collections::HashMap;

use serde::Serialize;
use wgpu::util::DeviceExt;

use crate::math::{AtlasRect, Camera, ShadowPlan, geom};
use crate::scene::{Object, Scene, Vertex};
use gpu::{FrameUniform, MAX_SUBDIVISIONS, ShadowDrawUniform, SubdivisionUniform};

/// What the main pass shows.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, serde::Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum ViewMode {
    /// The lit, shadowed image.
    Final,
    /// Each subdivision tinted its own colour.
    Subdivisions,
    /// A checkerboard of shadow-map texels projected onto the scene.
    Texels,
    /// The perspective aliasing error m as a heat map (green m <= 1, red m >= 10, log scale).
    Error,
    /// The depth atlas with each subdivision's rectangle outlined.
    Atlas,
    /// The final image with the pixels whose shadow changed since the previous frame marked
    /// (live probes of [`shimmer`]; needs compute shaders).
    Shimmer,
}

impl ViewMode {
    /// Every view, in menu order.
    pub const ALL: [ViewMode; 6] = [
        ViewMode::Final,
        ViewMode::Subdivisions,
        ViewMode::Texels,
        ViewMode::Error,
        ViewMode::Atlas,
        ViewMode::Shimmer,
    ];

    /// Lower-case name (command line, URL).
    pub fn name(self) -> &'static str {
        match self {
            ViewMode::Final => "final",
            ViewMode::Subdivisions => "subdivisions",
            ViewMode::Texels => "texels",
            ViewMode::Error => "error",
            ViewMode::Atlas => "atlas",
            ViewMode::Shimmer => "shimmer",
        }
    }

    fn shader_index(self) -> u32 {
        match self {
            ViewMode::Final | ViewMode::Atlas | ViewMode::Shimmer => 0,
            ViewMode::Subdivisions => 1,
            ViewMode::Texels => 2,
            ViewMode::Error => 3,
        }
    }
}

impl std::str::FromStr for ViewMode {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        ViewMode::ALL
            .into_iter()
            .find(|v| v.name() == s)
            .ok_or_else(|| {
                format!(
                    "unknown view '{s}' (expected final, subdivisions, texels, error, atlas or shimmer)"
                )
            })
    }
}

/// Percentage-closer filtering kernel.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, serde::Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Pcf {
    /// One (bilinear) comparison.
    Off,
    /// 3x3 comparisons.
    X3,
    /// 5x5 comparisons.
    X5,
}

impl Pcf {
    pub(crate) fn radius(self) -> i32 {
        match self {
            Pcf::Off => 0,
            Pcf::X3 => 1,
            Pcf::X5 => 2,
        }
    }
}

/// Plain render settings (edited by the UI, parsed from the command line).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, serde::Deserialize)]
pub struct RenderSettings {
    /// What to show.
    pub view: ViewMode,
    /// PCF kernel.
    pub pcf: Pcf,
    /// Constant bias toward the light, in texels of the local shadow map.
    pub bias_constant: f32,
    /// Slope-scaled bias toward the light (times tan of the light incidence angle), in texels.
    pub bias_slope: f32,
    /// Normal-offset bias along the surface normal, in texels.
    pub bias_normal: f32,
    /// Ambient light in [0, 1].
    pub ambient: f32,
    /// Whether shadows are looked up at all (off: the shader skips the lookup entirely).
    pub shadows: bool,
    /// Whether to measure the error m per pixel and reduce it on the GPU (off: no extra
    /// target, no compute pass).
    pub measure: bool,
    /// Whether to reduce the depth buffer to the visible depth range (for
    /// [`crate::math::build_plan_visible`]; off: no compute pass). Needs compute shaders.
    pub depth_range: bool,
    /// Whether to measure shimmer live ([`shimmer::Shimmer::live`]: this frame's map against
    /// the previous frame's pixels), as the shimmer view always does. Needs compute shaders.
    #[serde(default)]
    pub shimmer: bool,
}

impl Default for RenderSettings {
    fn default() -> Self {
        Self {
            view: ViewMode::Final,
            pcf: Pcf::X3,
            bias_constant: 1.0,
            bias_slope: 1.0,
            bias_normal: 1.0,
            ambient: 0.25,
            shadows: true,
            measure: false,
            depth_range: false,
            shimmer: false,
        }
    }
}

impl RenderSettings {
    /// Checks that the numbers are finite and in range.
    pub fn validate(&self) -> Result<(), String> {
        let biases = [self.bias_constant, self.bias_slope, self.bias_normal];
        if biases
            .iter()
            .any(|b| !b.is_finite() || *b < 0.0 || *b > 100.0)
        {
            return Err("biases must be finite numbers in [0, 100] texels".into());
        }
        if !(self.ambient.is_finite() && (0.0..=1.0).contains(&self.ambient)) {
            return Err("ambient must be in [0, 1]".into());
        }
        Ok(())
    }
}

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
}

/// A scene uploaded to the GPU.
pub struct GpuScene {
    vertices: wgpu::Buffer,
    indices: wgpu::Buffer,
    /// The scene's objects (index ranges and bounds), for culling.
    pub objects: Vec<Object>,
}

impl GpuScene {
    /// Uploads vertices and indices.
    pub fn new(device: &wgpu::Device, scene: &Scene) -> Self {
        let vertices = device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
            label: Some("scene vertices"),
            contents: bytemuck::cast_slice(&scene.vertices),
            usage: wgpu::BufferUsages::VERTEX,
        });
        let indices = device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
            label: Some("scene indices"),
            contents: bytemuck::cast_slice(&scene.indices),
            usage: wgpu::BufferUsages::INDEX,
        });
        Self {
            vertices,
            indices,
            objects: scene.objects.clone(),
        }
    }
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
    main_pipelines: HashMap<(u32, i32, bool, bool), wgpu::RenderPipeline>,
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
}

/// Stride of the per-subdivision shadow uniforms (the minimum dynamic offset alignment).
const SHADOW_DRAW_STRIDE: u64 = 256;

impl Renderer {
    /// Format of the shadow atlas.
    pub const ATLAS_FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::Depth32Float;
    /// Format of the main pass's depth buffer.
    pub const DEPTH_FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::Depth32Float;

    /// The device features the renderer uses when the adapter has them.
    pub fn wanted_features() -> wgpu::Features {
        wgpu::Features::TIMESTAMP_QUERY
    }

    /// Creates pipelines for targets of `color_format`.
    pub fn new(
        device: &wgpu::Device,
        queue: &wgpu::Queue,
        color_format: wgpu::TextureFormat,
    ) -> Self {
        let features = device.features();
        let encode_srgb = if color_format.is_srgb() { 0.0 } else { 1.0 };
        let uniform = |binding, dynamic: bool, size: u64| wgpu::BindGroupLayoutEntry {
            binding,
            visibility: wgpu::ShaderStages::VERTEX_FRAGMENT,
            ty: wgpu::BindingType::Buffer {
                ty: wgpu::BufferBindingType::Uniform,
                has_dynamic_offset: dynamic,
                min_binding_size: wgpu::BufferSize::new(size),
            },
            count: None,
        };
        let depth_tex = |binding| wgpu::BindGroupLayoutEntry {
            binding,
            visibility: wgpu::ShaderStages::FRAGMENT,
            ty: wgpu::BindingType::Texture {
                sample_type: wgpu::TextureSampleType::Depth,
                view_dimension: wgpu::TextureViewDimension::D2,
                multisampled: false,
            },
            count: None,
        };
        let frame_size = std::mem::size_of::<FrameUniform>() as u64;
        let subs_size = (std::mem::size_of::<SubdivisionUniform>() * MAX_SUBDIVISIONS) as u64;
        let main_bgl = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("main bind group layout"),
            entries: &[
                uniform(0, false, frame_size),
                uniform(1, false, subs_size),
                depth_tex(2),
                wgpu::BindGroupLayoutEntry {
                    binding: 3,
                    visibility: wgpu::ShaderStages::FRAGMENT,
                    ty: wgpu::BindingType::Sampler(wgpu::SamplerBindingType::Comparison),
                    count: None,
                },
            ],
        });
        let atlas_bgl = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("atlas view bind group layout"),
            entries: &[
                uniform(0, false, frame_size),
                uniform(1, false, subs_size),
                wgpu::BindGroupLayoutEntry {
                    binding: 2,
                    visibility: wgpu::ShaderStages::FRAGMENT,
                    ty: wgpu::BindingType::Texture {
                        sample_type: wgpu::TextureSampleType::Float { filterable: false },
                        view_dimension: wgpu::TextureViewDimension::D2,
                        multisampled: false,
                    },
                    count: None,
                },
                wgpu::BindGroupLayoutEntry {
                    binding: 3,
                    visibility: wgpu::ShaderStages::FRAGMENT,
                    ty: wgpu::BindingType::Sampler(wgpu::SamplerBindingType::NonFiltering),
                    count: None,
                },
            ],
        });
        let shadow_bgl = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("shadow bind group layout"),
            entries: &[uniform(
                0,
                true,
                std::mem::size_of::<ShadowDrawUniform>() as u64,
            )],
        });
        let layout = |label, bgl: &wgpu::BindGroupLayout| {
            device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
                label: Some(label),
                bind_group_layouts: &[Some(bgl)],
                immediate_size: 0,
            })
        };
        let module = |label, src: String| {
            device.create_shader_module(wgpu::ShaderModuleDescriptor {
                label: Some(label),
                source: wgpu::ShaderSource::Wgsl(src.into()),
            })
        };
        let shadow_module = module("shadow shader", shaders::shadow());
        let main_module = module("main shader", shaders::main_pass());
        let atlas_module = module("atlas view shader", shaders::atlas_view());
        let shadow_layout = layout("shadow pipeline layout", &shadow_bgl);
        let main_layout = layout("main pipeline layout", &main_bgl);
        let atlas_layout = layout("atlas view pipeline layout", &atlas_bgl);

        let position_only = wgpu::VertexBufferLayout {
            array_stride: std::mem::size_of::<Vertex>() as u64,
            step_mode: wgpu::VertexStepMode::Vertex,
            attributes: &wgpu::vertex_attr_array![0 => Float32x3],
        };
        let shadow_pipeline = device.create_render_pipeline(&wgpu::RenderPipelineDescriptor {
            label: Some("shadow pipeline"),
            layout: Some(&shadow_layout),
            vertex: wgpu::VertexState {
                module: &shadow_module,
                entry_point: Some("vs_shadow"),
                compilation_options: Default::default(),
                buffers: &[Some(position_only)],
            },
            primitive: wgpu::PrimitiveState {
                cull_mode: None,
                ..Default::default()
            },
            depth_stencil: Some(wgpu::DepthStencilState {
                format: Self::ATLAS_FORMAT,
                depth_write_enabled: Some(true),
                depth_compare: Some(wgpu::CompareFunction::Less),
                stencil: wgpu::StencilState::default(),
                bias: wgpu::DepthBiasState::default(),
            }),
            multisample: wgpu::MultisampleState::default(),
            fragment: Some(wgpu::FragmentState {
                module: &shadow_module,
                entry_point: Some("fs_shadow"),
                compilation_options: Default::default(),
                targets: &[],
            }),
            multiview_mask: None,
            cache: None,
        });
        let atlas_pipeline = device.create_render_pipeline(&wgpu::RenderPipelineDescriptor {
            label: Some("atlas view pipeline"),
            layout: Some(&atlas_layout),
            vertex: wgpu::VertexState {
                module: &atlas_module,
                entry_point: Some("vs_atlas"),
                compilation_options: Default::default(),
                buffers: &[],
            },
            primitive: wgpu::PrimitiveState::default(),
            depth_stencil: None,
            multisample: wgpu::MultisampleState::default(),
            fragment: Some(wgpu::FragmentState {
                module: &atlas_module,
                entry_point: Some("fs_atlas"),
                compilation_options: wgpu::PipelineCompilationOptions {
                    constants: &[("ENCODE_SRGB", encode_srgb)],
                    ..Default::default()
                },
                targets: &[Some(color_format.into())],
            }),
            multiview_mask: None,
            cache: None,
        });
        let buffer = |label, size: u64| {
            device.create_buffer(&wgpu::BufferDescriptor {
                label: Some(label),
                size,
                usage: wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST,
                mapped_at_creation: false,
            })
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
        let timestamps = features
            .contains(wgpu::Features::TIMESTAMP_QUERY)
            .then(|| Timestamps {
                set: device.create_query_set(&wgpu::QuerySetDescriptor {
                    label: Some("pass timestamps"),
                    ty: wgpu::QueryType::Timestamp,
                    count: 6,
                }),
                resolve: device.create_buffer(&wgpu::BufferDescriptor {
                    label: Some("timestamp resolve"),
                    size: 48,
                    usage: wgpu::BufferUsages::QUERY_RESOLVE | wgpu::BufferUsages::COPY_SRC,
                    mapped_at_creation: false,
                }),
                readback: readback::Readback::new(device, "timestamp readback", 48),
                period_ns: queue.get_timestamp_period(),
                last: None,
                measured: Default::default(),
            });
        Self {
            color_format,
            shadow_pipeline,
            main_module,
            main_layout,
            main_pipelines: HashMap::new(),
            atlas_pipeline,
            main_bgl,
            atlas_bgl,
            shadow_bgl,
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
            depth_range: None,
            shimmer: None,
        }
    }

    /// Attaches a probe set (or detaches with `None`): every later frame is followed by the
    /// probe pass of [`shimmer`]. Needs compute shaders ([`Renderer::can_measure`]).
    pub fn set_probes(
        &mut self,
        device: &wgpu::Device,
        probes: Option<&[shimmer::Probe]>,
        pcf: Pcf,
    ) {
        self.shimmer = probes
            .filter(|_| self.measure_supported)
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

    /// The largest atlas side the device allows.
    pub fn max_atlas(&self) -> u32 {
        self.max_atlas
    }

    fn main_pipeline(
        &mut self,
        device: &wgpu::Device,
        view: u32,
        pcf: i32,
        shadows: bool,
        measure: bool,
    ) -> &wgpu::RenderPipeline {
        let (module, layout, format) = (&self.main_module, &self.main_layout, self.color_format);
        self.main_pipelines.entry((view, pcf, shadows, measure)).or_insert_with(|| {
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
    /// format). `camera` must be the camera the plan was built for.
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
    ) -> FrameStats {
        let size = (size.0.max(1), size.1.max(1));
        let atlas_size = plan.atlas_size.clamp(1, self.max_atlas);
        self.ensure_targets(device, atlas_size, size);
        let subs = &plan.subdivisions[..plan.subdivisions.len().min(MAX_SUBDIVISIONS)];

        // Uniforms.
        let mut cam = *camera;
        cam.aspect = f64::from(size.0) / f64::from(size.1);
        cam.height_px = f64::from(size.1);
        // Eye-relative space: world translated by -eye (see wgsl/common.wgsl). The f32 eye is
        // what the shaders subtract, so the f64 translation uses exactly that value.
        let eye = cam.position.as_vec3().as_dvec3();
        let world_from_rel = glam::DMat4::from_translation(eye);
        let clip_from_world = cam.clip_from_view() * cam.view_from_world() * world_from_rel;
        let frame = FrameUniform {
            clip_from_world: gpu::mat4_f32(&clip_from_world),
            camera_pos: [
                eye.x as f32,
                eye.y as f32,
                eye.z as f32,
                (2.0 * cam.tan_half_fov_y() / cam.height_px) as f32,
            ],
            camera_fwd: [
                cam.forward.x as f32,
                cam.forward.y as f32,
                cam.forward.z as f32,
                settings.ambient,
            ],
            light_dir: [
                plan.light_dir.x as f32,
                plan.light_dir.y as f32,
                plan.light_dir.z as f32,
                0.0,
            ],
            bias: [
                settings.bias_constant,
                settings.bias_slope,
                settings.bias_normal,
                0.0,
            ],
            atlas: [
                atlas_size as f32,
                1.0 / atlas_size as f32,
                size.0 as f32,
                size.1 as f32,
            ],
            counts: [subs.len() as u32, 0, 0, 0],
        };
        queue.write_buffer(&self.frame_buf, 0, bytemuck::bytes_of(&frame));
        self.last_frame = frame;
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
        let mut sub_data = vec![SubdivisionUniform::zeroed(); MAX_SUBDIVISIONS];
        for (i, s) in subs.iter().enumerate() {
            // n . (p_rel + eye) + d = n . p_rel + (d + n . eye); the unused planes' 1e30 is
            // clamped so that f32 sums stay finite.
            let planes = s.planes.map(|p| {
                let d = (p.w + p.truncate().dot(eye)).clamp(-1e30, 1e30);
                [p.x as f32, p.y as f32, p.z as f32, d as f32]
            });
            let clip_from_rel = s.clip_from_world * world_from_rel;
            sub_data[i] = SubdivisionUniform {
                clip_from_world: gpu::mat4_f32(&clip_from_rel),
                planes,
                rect: [
                    s.rect.x as f32,
                    s.rect.y as f32,
                    s.rect.w as f32,
                    s.rect.h as f32,
                ],
                color: gpu::palette(i),
                group: [group_end(subs, i) as u32, 0, 0, 0],
            };
            let draw = ShadowDrawUniform {
                clip_from_world: gpu::mat4_f32(&clip_from_rel),
                origin: [eye.x as f32, eye.y as f32, eye.z as f32, 0.0],
            };
            queue.write_buffer(
                &self.shadow_draw_buf,
                i as u64 * SHADOW_DRAW_STRIDE,
                bytemuck::bytes_of(&draw),
            );
        }
        queue.write_buffer(&self.subs_buf, 0, bytemuck::cast_slice(&sub_data));

        // Per-subdivision caster culling; each caster's footprint is projected once.
        let footprints: Vec<_> = scene
            .objects
            .iter()
            .map(|o| plan.caster_footprint(&o.bounds))
            .collect();
        let lists: Vec<Vec<usize>> = (0..subs.len())
            .map(|i| {
                (0..footprints.len())
                    .filter(|&j| plan.may_cast_footprint_into(i, &footprints[j]))
                    .collect()
            })
            .collect();
        let mut drawn = vec![false; scene.objects.len()];
        for l in &lists {
            for &j in l {
                drawn[j] = true;
            }
        }
        let distinct = drawn.iter().filter(|d| **d).count() as u32;
        let renderings: usize = lists.iter().map(Vec::len).sum();

        // Camera frustum culling for the main pass.
        let planes = geom::frustum_planes(&cam, cam.near, cam.far);
        let visible: Vec<usize> = scene
            .objects
            .iter()
            .enumerate()
            .filter(|(_, o)| {
                planes.iter().all(|(n, d)| {
                    // The box corner farthest along the plane normal.
                    let p = glam::DVec3::new(
                        if n.x >= 0.0 {
                            o.bounds.max.x
                        } else {
                            o.bounds.min.x
                        },
                        if n.y >= 0.0 {
                            o.bounds.max.y
                        } else {
                            o.bounds.min.y
                        },
                        if n.z >= 0.0 {
                            o.bounds.max.z
                        } else {
                            o.bounds.min.z
                        },
                    );
                    n.dot(p) + d >= 0.0
                })
            })
            .map(|(j, _)| j)
            .collect();

        let view = settings.view;
        let measure = settings.measure && self.measure_supported && view != ViewMode::Atlas;
        let live = (settings.shimmer || view == ViewMode::Shimmer) && self.measure_supported;
        if live
            && self
                .shimmer
                .as_ref()
                .is_none_or(|sh| sh.live_size().is_some_and(|s| s != size))
        {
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
        // The depth range needs compute shaders too, and a main pass that writes depth.
        let fit_depth = settings.depth_range && self.measure_supported && view != ViewMode::Atlas;
        if measure && self.measure.as_ref().is_none_or(|m| m.size != size) {
            self.measure = Some(error::ErrorMeasure::new(device, size));
        }
        let main_pipeline = if view == ViewMode::Atlas {
            None
        } else {
            Some(
                self.main_pipeline(
                    device,
                    view.shader_index(),
                    settings.pcf.radius(),
                    settings.shadows,
                    measure,
                )
                .clone(),
            )
        };
        let Some((_, atlas_view, _)) = self.atlas.as_ref() else {
            return FrameStats::default();
        };
        let Some((_, depth_view, _)) = self.depth.as_ref() else {
            return FrameStats::default();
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
        let main_bg = self.frame_bind_group(
            device,
            "main bind group",
            &self.main_bgl,
            atlas_view,
            &self.compare_sampler,
        );
        let atlas_bg = self.atlas_bind_group(device, atlas_view);

        let mut encoder = device.create_command_encoder(&wgpu::CommandEncoderDescriptor {
            label: Some("frame"),
        });
        let ts = self.timestamps.as_ref();
        {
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
                    beginning_of_pass_write_index: Some(0),
                    end_of_pass_write_index: Some(1),
                }),
                occlusion_query_set: None,
                multiview_mask: None,
            });
            pass.set_pipeline(&self.shadow_pipeline);
            pass.set_vertex_buffer(0, scene.vertices.slice(..));
            pass.set_index_buffer(scene.indices.slice(..), wgpu::IndexFormat::Uint32);
            pass.set_viewport(0.0, 0.0, atlas_size as f32, atlas_size as f32, 0.0, 1.0);
            for (i, (s, list)) in subs.iter().zip(&lists).enumerate() {
                let r = s.rect;
                let (x, y) = (r.x.min(atlas_size), r.y.min(atlas_size));
                let (w, h) = (r.w.min(atlas_size - x), r.h.min(atlas_size - y));
                if list.is_empty() || w == 0 || h == 0 {
                    continue;
                }
                pass.set_scissor_rect(x, y, w, h);
                pass.set_bind_group(0, &shadow_bg, &[(i as u64 * SHADOW_DRAW_STRIDE) as u32]);
                for &j in list {
                    let o = &scene.objects[j];
                    pass.draw_indexed(o.first_index..o.first_index + o.index_count, 0, 0..1);
                }
            }
        }
        let ts = self.timestamps.as_ref();
        let measure_view = self.measure.as_ref().filter(|_| measure).map(|m| &m.view);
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
        {
            let mut pass = encoder.begin_render_pass(&wgpu::RenderPassDescriptor {
                label: Some("main pass"),
                color_attachments: attachments,
                depth_stencil_attachment: main_pipeline.as_ref().map(|_| {
                    wgpu::RenderPassDepthStencilAttachment {
                        view: depth_view,
                        depth_ops: Some(wgpu::Operations {
                            load: wgpu::LoadOp::Clear(1.0),
                            store: if fit_depth || probing {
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
                    beginning_of_pass_write_index: Some(2),
                    end_of_pass_write_index: Some(3),
                }),
                occlusion_query_set: None,
                multiview_mask: None,
            });
            match &main_pipeline {
                Some(p) => {
                    pass.set_pipeline(p);
                    pass.set_bind_group(0, &main_bg, &[]);
                    pass.set_vertex_buffer(0, scene.vertices.slice(..));
                    pass.set_index_buffer(scene.indices.slice(..), wgpu::IndexFormat::Uint32);
                    for &j in &visible {
                        let o = &scene.objects[j];
                        pass.draw_indexed(o.first_index..o.first_index + o.index_count, 0, 0..1);
                    }
                }
                None => {
                    pass.set_pipeline(&self.atlas_pipeline);
                    pass.set_bind_group(0, &atlas_bg, &[]);
                    pass.draw(0..3, 0..1);
                }
            }
        }
        if fit_depth && self.depth_range.is_none() {
            self.depth_range = Some(depth_range::DepthRange::new(device));
        }
        let depth_copy = match self.depth_range.as_mut().filter(|_| fit_depth) {
            Some(d) => d.encode(
                device,
                queue,
                &mut encoder,
                depth_view,
                size,
                cam.near,
                cam.far,
            ),
            None => false,
        };
        let probe_copy = match self.shimmer.as_mut().filter(|_| probing) {
            Some(sh) => {
                let inputs = shimmer::ProbeInputs {
                    frame: &self.frame_buf,
                    subdivisions: &self.subs_buf,
                    atlas: atlas_view,
                    compare: &self.compare_sampler,
                    depth: depth_view,
                    near_far: (cam.near, cam.far),
                    rel_from_clip: clip_from_world.inverse(),
                };
                let overlay = (view == ViewMode::Shimmer).then_some(target);
                sh.encode(device, queue, &mut encoder, &inputs, overlay)
            }
            None => false,
        };
        let error_ts = ts.map(|t| wgpu::ComputePassTimestampWrites {
            query_set: &t.set,
            beginning_of_pass_write_index: Some(4),
            end_of_pass_write_index: Some(5),
        });
        let measured_copy = self
            .measure
            .as_ref()
            .filter(|_| measure)
            .is_some_and(|m| m.encode(device, &mut encoder, error_ts));
        let readback = ts.filter(|t| t.readback.is_idle());
        if let Some(t) = readback {
            // The error pass's two timestamps exist only in measured frames.
            let n = if measure { 6 } else { 4 };
            encoder.resolve_query_set(&t.set, 0..n, &t.resolve, 0);
            encoder.copy_buffer_to_buffer(&t.resolve, 0, &t.readback.buffer, 0, u64::from(n) * 8);
            t.measured
                .store(measure, std::sync::atomic::Ordering::Release);
        }
        queue.submit([encoder.finish()]);
        #[cfg(target_arch = "wasm32")]
        if let Some(t) = readback {
            // The browser cannot block: map now, read at a later frame (collect_pass_times).
            t.readback.begin_map();
        }
        #[cfg(target_arch = "wasm32")]
        if let Some(m) = self.measure.as_ref().filter(|_| measured_copy) {
            m.begin_map();
        }
        #[cfg(target_arch = "wasm32")]
        if let Some(d) = self.depth_range.as_ref().filter(|_| depth_copy) {
            d.begin_map();
        }
        #[cfg(target_arch = "wasm32")]
        if let Some(sh) = self.shimmer.as_ref().filter(|_| probe_copy) {
            sh.begin_map();
        }
        #[cfg(not(target_arch = "wasm32"))]
        let _ = (readback, measured_copy, depth_copy, probe_copy);

        FrameStats {
            subdivisions_drawn: lists.iter().filter(|l| !l.is_empty()).count(),
            rects: subs.iter().map(|s| s.rect).collect(),
            objects_per_subdivision: lists.iter().map(|l| l.len() as u32).collect(),
            shadow_objects: distinct,
            overdraw: if distinct > 0 {
                renderings as f64 / f64::from(distinct)
            } else {
                0.0
            },
            main_objects: visible.len() as u32,
            atlas_size,
        }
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

/// One past the last subdivision of the run starting at `i` that shares its first two
/// selection planes (see `select_subdivision` in `wgsl/common.wgsl`).
fn group_end(subs: &[crate::math::Subdivision], i: usize) -> usize {
    let shared = |s: &crate::math::Subdivision| s.planes[..2] == subs[i].planes[..2];
    subs[i + 1..]
        .iter()
        .position(|s| !shared(s))
        .map_or(subs.len(), |n| i + 1 + n)
}

/// A compute pipeline of one WGSL module with one bind group: binding 0 a 2D texture of
/// `texture` sample type, bindings `1..=storage_buffers` read-write storage buffers.
pub(crate) fn compute_pipeline(
    device: &wgpu::Device,
    label: &str,
    source: String,
    entry_point: &str,
    texture: wgpu::TextureSampleType,
    storage_buffers: u32,
) -> (wgpu::ComputePipeline, wgpu::BindGroupLayout) {
    let module = device.create_shader_module(wgpu::ShaderModuleDescriptor {
        label: Some(label),
        source: wgpu::ShaderSource::Wgsl(source.into()),
    });
    let mut entries = vec![wgpu::BindGroupLayoutEntry {
        binding: 0,
        visibility: wgpu::ShaderStages::COMPUTE,
        ty: wgpu::BindingType::Texture {
            sample_type: texture,
            view_dimension: wgpu::TextureViewDimension::D2,
            multisampled: false,
        },
        count: None,
    }];
    entries.extend(
        (1..=storage_buffers).map(|binding| wgpu::BindGroupLayoutEntry {
            binding,
            visibility: wgpu::ShaderStages::COMPUTE,
            ty: wgpu::BindingType::Buffer {
                ty: wgpu::BufferBindingType::Storage { read_only: false },
                has_dynamic_offset: false,
                min_binding_size: None,
            },
            count: None,
        }),
    );
    let bgl = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
        label: Some(label),
        entries: &entries,
    });
    let layout = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
        label: Some(label),
        bind_group_layouts: &[Some(&bgl)],
        immediate_size: 0,
    });
    let pipeline = device.create_compute_pipeline(&wgpu::ComputePipelineDescriptor {
        label: Some(label),
        layout: Some(&layout),
        module: &module,
        entry_point: Some(entry_point),
        compilation_options: Default::default(),
        cache: None,
    });
    (pipeline, bgl)
}

/// A 2D texture with one mip level and one sample, and its default view.
pub fn texture_2d(
    device: &wgpu::Device,
    label: &str,
    size: (u32, u32),
    format: wgpu::TextureFormat,
    usage: wgpu::TextureUsages,
) -> (wgpu::Texture, wgpu::TextureView) {
    let texture = device.create_texture(&wgpu::TextureDescriptor {
        label: Some(label),
        size: wgpu::Extent3d {
            width: size.0,
            height: size.1,
            depth_or_array_layers: 1,
        },
        mip_level_count: 1,
        sample_count: 1,
        dimension: wgpu::TextureDimension::D2,
        format,
        usage,
        view_formats: &[],
    });
    let view = texture.create_view(&Default::default());
    (texture, view)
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

#[cfg(test)]
mod tests {
    use super::group_end;
    use crate::math::{Camera, Light, Method, MethodSettings, build_plan};
    use glam::DVec3;

    #[test]
    fn groups_are_the_face_runs_of_ssm_and_single_otherwise() {
        let cam = Camera::look_at(DVec3::ZERO, DVec3::NEG_Z, DVec3::Y);
        let light = Light::from_view_angle(&cam, 0.1, 0.3);
        let plan = |method, k| {
            let s = MethodSettings {
                method,
                k,
                ..Default::default()
            };
            build_plan(&cam, &light, None, &s)
                .expect("plan")
                .subdivisions
        };
        let ssm = plan(Method::Ssm, 3);
        assert_eq!(ssm.len(), 12, "four faces of three");
        let starts: Vec<usize> = (0..ssm.len()).step_by(3).collect();
        for &i in &starts {
            assert_eq!(group_end(&ssm, i), i + 3, "face starting at {i}");
        }
        let cascades = plan(Method::Cascades, 4);
        for i in 0..cascades.len() {
            assert_eq!(group_end(&cascades, i), i + 1);
        }
        let uniform = plan(Method::Uniform, 1);
        assert_eq!(group_end(&uniform, 0), 1);
    }
}
