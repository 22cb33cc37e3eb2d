//! The shimmer measure on the GPU: a fixed set of world-space probe points on the receivers
//! (for `ssm bench --motion`, the surfaces seen at the pixels of a path's first frame, facing
//! the light), classified each frame by the main pass's own shadow lookup (`wgsl/lookup.wgsl`):
//! the hard test (one nearest texel) and the PCF value. For a static scene and light the exact
//! visibility of a probe never changes, so every change between two consecutive frames is
//! shimmer. A compute pass (`wgsl/probe.wgsl`) compares each probe with its state of the
//! previous frame and counts, over the probes *seen* in both frames (inside the image and not
//! hidden: their depth within a relative [`SEEN_TOLERANCE`] of the depth buffer's):
//!
//! - the hard flips (lit to shadowed or back),
//! - the hard flips where the exact visibility did not change (with a moving light the exact
//!   one changes too: these are the flips beyond it),
//! - the sum of the PCF value's absolute change (in 1/1024 steps).
//!
//! Eight words come back per frame.
//!
//! **Live probes** ([`Shimmer::live`], the browser's figure and shimmer view): the probes are
//! the surfaces drawn at the previous frame's pixels, captured from its depth buffer (position
//! from the inverse projection, normal from the neighbouring pixels) and classified in its map;
//! each frame compares them in its own map, then captures its own pixels for the next. The same
//! measure as the bench's with the probe set renewed every frame, so it follows a camera that
//! travels far; a flipped probe also marks its pixel for the shimmer view's overlay
//! (`wgsl/shimmer_view.wgsl`).

use bytemuck::{Pod, Zeroable};
use glam::DVec3;
use wgpu::util::DeviceExt;

use super::settings::Pcf;

/// A probe's depth may differ from the depth buffer's by this fraction and still count as
/// seen (neighbouring pixels of a surface at 80 degrees differ by about 1.5% at 480 rows).
pub const SEEN_TOLERANCE: f32 = 0.02;

/// Probes per workgroup of `cs_probe`, and the side of `cs_capture`'s workgroup: must match
/// their `@workgroup_size` (checked by `tests/all/shaders.rs` through naga).
pub const PROBE_WORKGROUP: u32 = 64;
/// See [`PROBE_WORKGROUP`].
pub const CAPTURE_WORKGROUP: u32 = 8;

/// One probe point.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Probe {
    /// World position, on a receiver.
    pub position: DVec3,
    /// The receiver's unit normal (facing the camera that found it).
    pub normal: DVec3,
    /// The exact visibility (ray cast): whether the light reaches it.
    pub lit: bool,
}

/// The uniform of the probe pass. Must match `ProbeFrame` in `wgsl/probe.wgsl`.
#[repr(C)]
#[derive(Clone, Copy, Debug, Pod, Zeroable)]
pub struct ProbeFrameUniform {
    /// Eye-relative position from camera clip space (live capture).
    pub rel_from_clip: [[f32; 4]; 4],
    /// x probes, y 1 on the first frame, z width of the capture grid.
    pub counts: [u32; 4],
    /// x near, y far, z relative depth tolerance.
    pub depth: [f32; 4],
}

/// The counts of one frame against the previous one.
#[derive(Clone, Copy, Debug, Default, PartialEq, serde::Serialize)]
pub struct ShimmerCounts {
    /// Probes seen in this frame and the previous one.
    pub seen_both: u32,
    /// Of those, probes whose hard classification changed.
    pub flips: u32,
    /// Of those, the changes where the exact visibility did not change.
    pub flips_beyond_exact: u32,
    /// Probes seen in both frames whose exact visibility changed.
    pub exact_changes: u32,
    /// Sum over the probes seen in both frames of the PCF value's absolute change.
    pub pcf_delta_sum: f64,
    /// Probes seen in this frame.
    pub seen: u32,
}

impl ShimmerCounts {
    fn from_words(w: &[u32]) -> Self {
        let at = |i: usize| w.get(i).copied().unwrap_or(0);
        Self {
            seen_both: at(0),
            flips: at(1),
            flips_beyond_exact: at(2),
            exact_changes: at(3),
            pcf_delta_sum: f64::from(at(4)) / 1024.0,
            seen: at(5),
        }
    }

    /// The fraction of the probes seen in both frames whose hard classification flipped
    /// (0 when none was seen in both).
    pub fn flip_rate(&self) -> f64 {
        ratio(self.flips, self.seen_both)
    }

    /// The fraction that flipped while the exact visibility did not.
    pub fn flip_rate_beyond_exact(&self) -> f64 {
        ratio(self.flips_beyond_exact, self.seen_both)
    }

    /// The mean absolute change of the PCF value over the probes seen in both frames.
    pub fn pcf_delta_mean(&self) -> f64 {
        if self.seen_both == 0 {
            0.0
        } else {
            self.pcf_delta_sum / f64::from(self.seen_both)
        }
    }
}

fn ratio(a: u32, b: u32) -> f64 {
    if b == 0 {
        0.0
    } else {
        f64::from(a) / f64::from(b)
    }
}

const COUNT_WORDS: u64 = 8;

/// The GPU side of a probe set.
pub struct Shimmer {
    pipeline: wgpu::ComputePipeline,
    /// The probe shader and its layout (the live capture pass is built from them too).
    module: wgpu::ShaderModule,
    layout: wgpu::PipelineLayout,
    bgl: wgpu::BindGroupLayout,
    nearest: wgpu::Sampler,
    uniform: wgpu::Buffer,
    probes: wgpu::Buffer,
    state: wgpu::Buffer,
    counts: wgpu::Buffer,
    readback: super::readback::Readback,
    count: u32,
    first: bool,
    /// The PCF kernel of the soft values.
    pcf: Pcf,
    /// Whether the last probe pass copied its counts into the readback.
    copied: bool,
    /// Live probes: the capture grid (the viewport) and its passes.
    live: Option<Live>,
    /// Browser path: the counts read at an earlier frame.
    pub last: Option<ShimmerCounts>,
}

/// What live probes add: the capture pass and the shimmer view's overlay.
struct Live {
    /// The viewport.
    size: (u32, u32),
    /// The capture grid: one probe every `stride` pixels on each axis.
    grid: (u32, u32),
    stride: u32,
    capture: wgpu::ComputePipeline,
    overlay: wgpu::RenderPipeline,
    overlay_bgl: wgpu::BindGroupLayout,
    overlay_uniform: wgpu::Buffer,
}

/// The probes as the shader reads them: two `vec4` each.
fn probe_words(probes: &[Probe]) -> Vec<[f32; 4]> {
    probes
        .iter()
        .flat_map(|p| {
            let (x, n) = (p.position.as_vec3(), p.normal.as_vec3());
            [
                [x.x, x.y, x.z, if p.lit { 1.0 } else { 0.0 }],
                [n.x, n.y, n.z, 0.0],
            ]
        })
        .collect()
}

impl Shimmer {
    /// Bytes of GPU memory it holds (the buffers; a live capture's overlay uniform too).
    pub fn gpu_bytes(&self) -> u64 {
        let live = self.live.as_ref().map_or(0, |l| l.overlay_uniform.size());
        self.uniform.size()
            + self.probes.size()
            + self.state.size()
            + self.counts.size()
            + self.readback.buffer.size()
            + live
    }

    /// Uploads a fixed probe set; the PCF value uses `pcf`'s kernel.
    pub fn new(device: &wgpu::Device, probes: &[Probe], pcf: Pcf) -> Self {
        Self::with_probes(device, &probe_words(probes), probes.len() as u32, pcf)
    }

    /// Live probes over a viewport of `size` pixels drawn in `format` (see the module docs).
    pub fn live(
        device: &wgpu::Device,
        size: (u32, u32),
        format: wgpu::TextureFormat,
        pcf: Pcf,
    ) -> Self {
        let stride = live_stride(device, size);
        let grid = (size.0.div_ceil(stride), size.1.div_ceil(stride));
        let count = grid.0 * grid.1;
        // No probe until the first capture (a normal's w of -1).
        let words: Vec<[f32; 4]> = (0..2 * count as usize)
            .map(|i| {
                if i % 2 == 0 {
                    [0.0; 4]
                } else {
                    [0.0, 1.0, 0.0, -1.0]
                }
            })
            .collect();
        let mut out = Self::with_probes(device, &words, count, pcf);
        let capture = probe_pipeline(device, &out.layout, &out.module, "cs_capture", pcf);
        let (overlay, overlay_bgl) = overlay_pipeline(device, format);
        out.live = Some(Live {
            size,
            grid,
            stride,
            capture,
            overlay,
            overlay_bgl,
            overlay_uniform: super::resources::buffer(
                device,
                "shimmer overlay uniform",
                16,
                wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST,
            ),
        });
        out
    }

    /// The viewport size of live probes (`None` for a fixed set).
    pub fn live_size(&self) -> Option<(u32, u32)> {
        self.live.as_ref().map(|l| l.size)
    }

    /// The PCF kernel of the soft values.
    pub fn pcf(&self) -> Pcf {
        self.pcf
    }

    /// Whether the device can run the probes (compute, and three storage buffers in a stage:
    /// the probes, their state and the counts; WebGL2 has none).
    pub fn supported(device: &wgpu::Device) -> bool {
        device.limits().max_storage_buffers_per_shader_stage >= 3
            && device.limits().max_compute_workgroups_per_dimension > 0
    }

    fn with_probes(device: &wgpu::Device, words: &[[f32; 4]], count: u32, pcf: Pcf) -> Self {
        let module = device.create_shader_module(wgpu::ShaderModuleDescriptor {
            label: Some("shimmer probes"),
            source: wgpu::ShaderSource::Wgsl(super::shaders::probe().into()),
        });
        let bgl = probe_layout(device);
        let layout = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
            label: Some("shimmer probes"),
            bind_group_layouts: &[Some(&bgl)],
            immediate_size: 0,
        });
        let pipeline = probe_pipeline(device, &layout, &module, "cs_probe", pcf);
        let nearest = device.create_sampler(&wgpu::SamplerDescriptor {
            label: Some("shimmer hard test"),
            compare: Some(wgpu::CompareFunction::LessEqual),
            ..Default::default()
        });
        use wgpu::BufferUsages as U;
        // A buffer is never empty: one unused probe where there are none.
        let contents: &[u8] = if words.is_empty() {
            &[0; 32]
        } else {
            bytemuck::cast_slice(words)
        };
        let buf = |label, size, usage| super::resources::buffer(device, label, size, usage);
        Self {
            pipeline,
            module,
            layout,
            bgl,
            nearest,
            uniform: buf(
                "shimmer uniform",
                std::mem::size_of::<ProbeFrameUniform>() as u64,
                U::UNIFORM | U::COPY_DST,
            ),
            probes: {
                super::resources::count_created(1);
                device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
                    label: Some("shimmer probes"),
                    contents,
                    usage: U::STORAGE | U::COPY_DST,
                })
            },
            state: buf("shimmer state", u64::from(count.max(1)) * 8, U::STORAGE),
            counts: buf(
                "shimmer counts",
                COUNT_WORDS * 4,
                U::STORAGE | U::COPY_SRC | U::COPY_DST,
            ),
            readback: super::readback::Readback::new(device, "shimmer readback", COUNT_WORDS * 4),
            count,
            first: true,
            pcf,
            copied: false,
            live: None,
            last: None,
        }
    }

    /// Number of probes.
    pub fn len(&self) -> usize {
        self.count as usize
    }

    /// Whether the set is empty.
    pub fn is_empty(&self) -> bool {
        self.count == 0
    }

    /// Replaces the probes' exact visibility (a moving light); positions must be the same.
    pub fn set_exact(&self, queue: &wgpu::Queue, probes: &[Probe]) {
        if probes.len() == self.len() && !probes.is_empty() {
            queue.write_buffer(&self.probes, 0, bytemuck::cast_slice(&probe_words(probes)));
        }
    }

    /// Starts over: the next frame has no previous one (and the last frame has no counts).
    pub fn restart(&mut self) {
        self.first = true;
        self.copied = false;
    }

    /// Encodes the probe pass after the main pass and, for live probes, the shimmer view's
    /// overlay into `overlay` (when given) and the capture of this frame's pixels; then, when
    /// the readback is free, the copy of the counts. Returns whether it copied.
    pub(crate) fn encode(
        &mut self,
        device: &wgpu::Device,
        queue: &wgpu::Queue,
        encoder: &mut wgpu::CommandEncoder,
        inputs: &ProbeInputs<'_>,
        overlay: Option<&wgpu::TextureView>,
    ) -> bool {
        let (grid_width, stride) = self.live.as_ref().map_or((0, 1), |l| (l.grid.0, l.stride));
        let u = ProbeFrameUniform {
            rel_from_clip: super::gpu::mat4_f32(&inputs.rel_from_clip),
            counts: [self.count, u32::from(self.first), grid_width, stride],
            depth: [
                inputs.near_far.0 as f32,
                inputs.near_far.1 as f32,
                SEEN_TOLERANCE,
                0.0,
            ],
        };
        let compared = !self.first;
        self.first = false;
        queue.write_buffer(&self.uniform, 0, bytemuck::bytes_of(&u));
        let bg = self.bind_group(device, inputs);
        encoder.clear_buffer(&self.counts, 0, None);
        {
            let mut pass = encoder.begin_compute_pass(&wgpu::ComputePassDescriptor {
                label: Some("shimmer probe pass"),
                timestamp_writes: None,
            });
            pass.set_pipeline(&self.pipeline);
            pass.set_bind_group(0, &bg, &[]);
            let (x, y) = probe_dispatch(self.count);
            pass.dispatch_workgroups(x, y, 1);
        }
        if let Some(live) = &self.live {
            if let Some(target) = overlay {
                let grid = [live.grid.0, self.count, u32::from(compared), live.stride];
                queue.write_buffer(&live.overlay_uniform, 0, bytemuck::cast_slice(&grid));
                draw_overlay(device, encoder, live, &self.state, target);
            }
            let mut pass = encoder.begin_compute_pass(&wgpu::ComputePassDescriptor {
                label: Some("shimmer capture pass"),
                timestamp_writes: None,
            });
            pass.set_pipeline(&live.capture);
            pass.set_bind_group(0, &bg, &[]);
            pass.dispatch_workgroups(
                live.grid.0.div_ceil(CAPTURE_WORKGROUP),
                live.grid.1.div_ceil(CAPTURE_WORKGROUP),
                1,
            );
        }
        self.copied = self.readback.is_idle();
        if self.copied {
            encoder.copy_buffer_to_buffer(
                &self.counts,
                0,
                &self.readback.buffer,
                0,
                COUNT_WORDS * 4,
            );
        }
        self.copied
    }

    fn bind_group(&self, device: &wgpu::Device, inputs: &ProbeInputs<'_>) -> wgpu::BindGroup {
        let entry = |binding, resource| wgpu::BindGroupEntry { binding, resource };
        use wgpu::BindingResource as R;
        device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("shimmer probes"),
            layout: &self.bgl,
            entries: &[
                entry(0, inputs.frame.as_entire_binding()),
                entry(1, inputs.subdivisions.as_entire_binding()),
                entry(2, R::TextureView(inputs.atlas)),
                entry(3, R::Sampler(inputs.compare)),
                entry(4, R::Sampler(&self.nearest)),
                entry(5, R::TextureView(inputs.depth)),
                entry(6, self.uniform.as_entire_binding()),
                entry(7, self.probes.as_entire_binding()),
                entry(8, self.state.as_entire_binding()),
                entry(9, self.counts.as_entire_binding()),
                entry(10, R::TextureView(inputs.pages)),
            ],
        })
    }

    /// Browser path: starts mapping the readback after the submit that copied into it.
    pub fn begin_map(&self) {
        self.readback.begin_map();
    }

    /// Browser path: reads a mapped readback into [`Shimmer::last`].
    pub fn collect(&mut self) {
        if let Some(c) = self
            .readback
            .take(|d| ShimmerCounts::from_words(&bytemuck::pod_collect_to_vec(d)))
        {
            self.last = Some(c);
        }
    }

    /// Reads the counts of the last frame, blocking (`None` when the last frame ran no probe
    /// pass or could not copy its counts).
    #[cfg(not(target_arch = "wasm32"))]
    pub fn read(&self, device: &wgpu::Device) -> Option<ShimmerCounts> {
        if !self.copied {
            return None;
        }
        self.readback.read_blocking(device, |d| {
            ShimmerCounts::from_words(&bytemuck::pod_collect_to_vec(d))
        })
    }
}

/// One of the probe module's compute pipelines, its `PCF_RADIUS` that of `pcf`.
fn probe_pipeline(
    device: &wgpu::Device,
    layout: &wgpu::PipelineLayout,
    module: &wgpu::ShaderModule,
    entry: &str,
    pcf: Pcf,
) -> wgpu::ComputePipeline {
    device.create_compute_pipeline(&wgpu::ComputePipelineDescriptor {
        label: Some(entry),
        layout: Some(layout),
        module,
        entry_point: Some(entry),
        compilation_options: wgpu::PipelineCompilationOptions {
            constants: &[("PCF_RADIUS", f64::from(pcf.radius()))],
            ..Default::default()
        },
        cache: None,
    })
}

/// What the probe passes read of the renderer's frame.
pub(crate) struct ProbeInputs<'a> {
    /// The frame uniform.
    pub frame: &'a wgpu::Buffer,
    /// The subdivision uniforms.
    pub subdivisions: &'a wgpu::Buffer,
    /// This frame's atlas.
    pub atlas: &'a wgpu::TextureView,
    /// The main pass's comparison sampler (PCF).
    pub compare: &'a wgpu::Sampler,
    /// The main pass's depth buffer.
    pub depth: &'a wgpu::TextureView,
    /// The page table.
    pub pages: &'a wgpu::TextureView,
    /// The camera's near and far.
    pub near_far: (f64, f64),
    /// Eye-relative position from camera clip space.
    pub rel_from_clip: glam::DMat4,
}

fn overlay_pipeline(
    device: &wgpu::Device,
    format: wgpu::TextureFormat,
) -> (wgpu::RenderPipeline, wgpu::BindGroupLayout) {
    let module = device.create_shader_module(wgpu::ShaderModuleDescriptor {
        label: Some("shimmer overlay"),
        source: wgpu::ShaderSource::Wgsl(super::shaders::shimmer_view().into()),
    });
    let f = wgpu::ShaderStages::FRAGMENT;
    let bgl = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
        label: Some("shimmer overlay"),
        entries: &[
            wgpu::BindGroupLayoutEntry {
                binding: 0,
                visibility: f,
                ty: wgpu::BindingType::Buffer {
                    ty: wgpu::BufferBindingType::Uniform,
                    has_dynamic_offset: false,
                    min_binding_size: None,
                },
                count: None,
            },
            wgpu::BindGroupLayoutEntry {
                binding: 1,
                visibility: f,
                ty: wgpu::BindingType::Buffer {
                    ty: wgpu::BufferBindingType::Storage { read_only: true },
                    has_dynamic_offset: false,
                    min_binding_size: None,
                },
                count: None,
            },
        ],
    });
    let layout = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
        label: Some("shimmer overlay"),
        bind_group_layouts: &[Some(&bgl)],
        immediate_size: 0,
    });
    let pipeline = super::resources::fullscreen_pipeline(
        device,
        "shimmer overlay",
        &layout,
        &module,
        "vs_overlay",
        "fs_overlay",
        &[],
        format,
    );
    (pipeline, bgl)
}

fn draw_overlay(
    device: &wgpu::Device,
    encoder: &mut wgpu::CommandEncoder,
    live: &Live,
    state: &wgpu::Buffer,
    target: &wgpu::TextureView,
) {
    let bg = device.create_bind_group(&wgpu::BindGroupDescriptor {
        label: Some("shimmer overlay"),
        layout: &live.overlay_bgl,
        entries: &[
            wgpu::BindGroupEntry {
                binding: 0,
                resource: live.overlay_uniform.as_entire_binding(),
            },
            wgpu::BindGroupEntry {
                binding: 1,
                resource: state.as_entire_binding(),
            },
        ],
    });
    let mut pass = encoder.begin_render_pass(&wgpu::RenderPassDescriptor {
        label: Some("shimmer overlay pass"),
        color_attachments: &[Some(wgpu::RenderPassColorAttachment {
            view: target,
            depth_slice: None,
            resolve_target: None,
            ops: wgpu::Operations {
                load: wgpu::LoadOp::Load,
                store: wgpu::StoreOp::Store,
            },
        })],
        depth_stencil_attachment: None,
        timestamp_writes: None,
        occlusion_query_set: None,
        multiview_mask: None,
    });
    pass.set_pipeline(&live.overlay);
    pass.set_bind_group(0, &bg, &[]);
    pass.draw(0..3, 0..1);
}

/// The dispatch of `cs_probe` for `count` probes: 1D where one dimension holds the workgroups,
/// else 2D (the shader folds `y` back in).
fn probe_dispatch(count: u32) -> (u32, u32) {
    const MAX: u32 = 65_535;
    let groups = count.div_ceil(PROBE_WORKGROUP).max(1);
    let x = groups.min(MAX);
    (x, groups.div_ceil(x))
}

/// Pixels per live probe on each axis: 1 where the probes of every pixel fit the device's
/// largest storage binding (32 bytes a probe), else the smallest stride that fits.
fn live_stride(device: &wgpu::Device, size: (u32, u32)) -> u32 {
    let max = device.limits().max_storage_buffer_binding_size;
    (1..=64u32)
        .find(|s| {
            let n = u64::from(size.0.div_ceil(*s)) * u64::from(size.1.div_ceil(*s));
            n * 32 <= max
        })
        .unwrap_or(64)
}

/// The probes' bind group layout (`wgsl/probe.wgsl`'s bindings 0 to 10).
fn probe_layout(device: &wgpu::Device) -> wgpu::BindGroupLayout {
    let c = wgpu::ShaderStages::COMPUTE;
    let uniform = |binding| wgpu::BindGroupLayoutEntry {
        binding,
        visibility: c,
        ty: wgpu::BindingType::Buffer {
            ty: wgpu::BufferBindingType::Uniform,
            has_dynamic_offset: false,
            min_binding_size: None,
        },
        count: None,
    };
    let depth = |binding| wgpu::BindGroupLayoutEntry {
        binding,
        visibility: c,
        ty: wgpu::BindingType::Texture {
            sample_type: wgpu::TextureSampleType::Depth,
            view_dimension: wgpu::TextureViewDimension::D2,
            multisampled: false,
        },
        count: None,
    };
    let compare = |binding| wgpu::BindGroupLayoutEntry {
        binding,
        visibility: c,
        ty: wgpu::BindingType::Sampler(wgpu::SamplerBindingType::Comparison),
        count: None,
    };
    let storage = |binding, read_only| wgpu::BindGroupLayoutEntry {
        binding,
        visibility: c,
        ty: wgpu::BindingType::Buffer {
            ty: wgpu::BufferBindingType::Storage { read_only },
            has_dynamic_offset: false,
            min_binding_size: None,
        },
        count: None,
    };
    device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
        label: Some("shimmer probes"),
        entries: &[
            uniform(0),
            uniform(1),
            depth(2),
            compare(3),
            compare(4),
            depth(5),
            uniform(6),
            storage(7, false),
            storage(8, false),
            storage(9, false),
            // The page table (`wgsl/pages.wgsl`): the probes read a paged plan's pages.
            wgpu::BindGroupLayoutEntry {
                binding: 10,
                visibility: c,
                ty: wgpu::BindingType::Texture {
                    sample_type: wgpu::TextureSampleType::Float { filterable: false },
                    view_dimension: wgpu::TextureViewDimension::D2,
                    multisampled: false,
                },
                count: None,
            },
        ],
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn probe_dispatches_cover_every_probe_within_the_limits() {
        for count in [0, 1, 64, 65, 4_194_240, 4_194_241, 8_294_400, 33_177_600] {
            let (x, y) = probe_dispatch(count);
            assert!(x <= 65_535 && y <= 65_535, "{count}: {x} x {y}");
            assert!(
                u64::from(x) * u64::from(y) * 64 >= u64::from(count),
                "{count}"
            );
        }
    }
}
