//! The visible pixels' bounds per subdivision, reduced on the GPU from the main pass's depth
//! buffer (`wgsl/sample_bounds.wgsl`, 1280 bytes read back), for plans fitted to the pixels
//! they serve ([`crate::math::build::samples`]). Needs compute shaders, so not on WebGL2.

use glam::{DMat4, DVec2, DVec3};

use super::readback::Readback;
use super::uniforms::FrameBuffers;
use crate::math::build::samples::{SELECT_TOLERANCE, SampleBox, Samples};
use crate::math::pages::PageNeeds;
use crate::math::{Camera, ShadowPlan};

/// Side of the reduction's workgroup (`cs_sample_bounds`' `@workgroup_size`).
pub const WORKGROUP: u32 = 8;
/// Pixels per thread along each axis (`TILE` in the shader): a workgroup covers
/// `WORKGROUP * TILE` pixels square.
pub const TILE: u32 = 4;
/// Words per subdivision in the bounds buffer (`WORDS` in the shader).
pub const WORDS: usize = 10;
/// The bounds buffer's words: [`WORDS`] for each of the shader's `MAX_SUBDIVISIONS`.
pub const BOUNDS_WORDS: usize = WORDS * super::gpu::MAX_SUBDIVISIONS;
/// Words per tile in the marks buffer: the need's two (f32 bits) and the cells' two masks
/// ([`crate::math::plan::pages::PageNeeds::cells`]).
pub const TILE_WORDS: usize = 4;
/// The marks buffer's words (the pages' marking pass): [`TILE_WORDS`] for each tile of a
/// [`crate::math::pages::MAX_GRID`] grid of every subdivision.
pub const MARK_WORDS: usize = TILE_WORDS
    * super::gpu::MAX_SUBDIVISIONS
    * (crate::math::pages::MAX_GRID * crate::math::pages::MAX_GRID) as usize;

/// `SampleFrame` in the shader.
#[repr(C)]
#[derive(Clone, Copy, bytemuck::Pod, bytemuck::Zeroable)]
struct SampleFrameUniform {
    rel_from_clip: [[f32; 4]; 4],
    eye: [f32; 4],
    params: [f32; 4],
}

/// The inverse of the shader's `key`: the f32 an order-preserving key stands for.
pub fn from_key(k: u32) -> f32 {
    if k & 0x8000_0000 != 0 {
        f32::from_bits(k & 0x7fff_ffff)
    } else {
        f32::from_bits(!k)
    }
}

/// The shader's `key`, for the tests.
pub fn to_key(f: f32) -> u32 {
    let b = f.to_bits();
    if b & 0x8000_0000 != 0 {
        !b
    } else {
        b | 0x8000_0000
    }
}

/// The boxes of the first `count` subdivisions from the bounds buffer's words; the light
/// depths (eye-relative on the GPU) moved by `eye_light_depth`.
pub fn decode(words: &[u32], count: usize, eye_light_depth: f64) -> Vec<Option<SampleBox>> {
    (0..count.min(super::gpu::MAX_SUBDIVISIONS))
        .map(|i| {
            let w = words.get(i * WORDS..(i + 1) * WORDS)?;
            if w[8] == 0 {
                return None;
            }
            let f = |k: usize| f64::from(from_key(w[k]));
            let b = SampleBox {
                texel_lo: DVec2::new(f(0), f(2)),
                texel_hi: DVec2::new(f(1), f(3)),
                light_depth: (f(4) + eye_light_depth, f(5) + eye_light_depth),
                view_depth: (f(6), f(7)),
                pixels: u64::from(w[8]),
            };
            b.is_sound().then_some(b)
        })
        .collect()
}

/// The cleared bounds: minima at the largest key, maxima and counts at 0.
fn cleared() -> Vec<u32> {
    (0..BOUNDS_WORDS)
        .map(|k| {
            let word = k % WORDS;
            if word < 8 && word.is_multiple_of(2) {
                u32::MAX
            } else {
                0
            }
        })
        .collect()
}

/// What [`SampleBounds::encode`] needs of the frame.
pub(crate) struct SampleInputs<'a> {
    pub buffers: &'a FrameBuffers,
    pub depth: &'a wgpu::TextureView,
    pub size: (u32, u32),
    pub rel_from_clip: DMat4,
    /// The eye in eye-relative space (the f32 rounding of its position).
    pub eye_rel: DVec3,
    /// The camera's near and far.
    pub near_far: (f64, f64),
    /// The plan drawn and the camera it was seen from (the reduction's boxes are in its
    /// subdivisions' warps).
    pub plan: &'a ShadowPlan,
    pub camera: &'a Camera,
    /// The eye's light depth (`dot(d, origin)`): the shader's light depths are eye-relative.
    pub eye_light_depth: f64,
    /// The plan to mark the pages of (`cs_mark`, its grid [`ShadowPlan::page_grid`]): the
    /// plan drawn, or the one the demo will draw next; `None`: no marking.
    pub mark: Option<&'a ShadowPlan>,
    /// The frame as the GPU sees it (the marked plan's uniforms are made from it).
    pub eye: &'a super::uniforms::EyeFrame,
}

/// What a frame's reduction found: the boxes of its plan's subdivisions, the pieces they
/// make, and the plan and camera of that frame.
#[derive(Clone, Debug)]
pub struct SampleRead {
    /// One per subdivision drawn (`None`: no pixel selected it).
    pub boxes: Vec<Option<SampleBox>>,
    /// [`Samples::from_boxes`] of them.
    pub samples: Samples,
    /// The plan drawn.
    pub plan: ShadowPlan,
    /// The camera the frame was seen from.
    pub camera: Camera,
    /// The plan marked and what its pixels need of its pages (the marking pass), where it ran.
    pub needs: Option<(ShadowPlan, PageNeeds)>,
}

/// The frame whose bounds are in the readback.
/// What [`SampleBounds::encode`] encoded: whether it copied into the readback, and whether the
/// marking pass ran.
pub(super) struct Encoded {
    pub(super) copied: bool,
    pub(super) marked: bool,
}

struct Copied {
    plan: ShadowPlan,
    camera: Camera,
    eye_light_depth: f64,
    /// [`SampleBounds::forget`]'s count when it was copied: older reads are dropped.
    epoch: u64,
    /// The plan marked and the marking's grid.
    marked: Option<(ShadowPlan, u32)>,
}

impl Copied {
    /// The marks' words copied: [`TILE_WORDS`] per tile of every subdivision.
    fn mark_words(&self) -> usize {
        self.marked.as_ref().map_or(0, |(p, g)| {
            let g = *g as usize;
            TILE_WORDS * p.subdivisions.len() * g * g
        })
    }

    fn read(&self, words: &[u32]) -> SampleRead {
        let count = self.plan.subdivisions.len();
        let boxes = decode(words, count, self.eye_light_depth);
        let needs = self.marked.as_ref().map(|(plan, grid)| {
            let marks = words
                .get(BOUNDS_WORDS..BOUNDS_WORDS + self.mark_words())
                .unwrap_or(&[]);
            let tiles = marks.chunks_exact(TILE_WORDS);
            let needs = PageNeeds {
                grid: *grid,
                need: tiles
                    .clone()
                    .map(|w| [f32::from_bits(w[0]), f32::from_bits(w[1])])
                    .collect(),
                cells: tiles.map(|w| [w[2], w[3]]).collect(),
            };
            (plan.clone(), needs)
        });
        SampleRead {
            samples: Samples::from_boxes(&self.plan, &boxes),
            boxes,
            plan: self.plan.clone(),
            camera: self.camera,
            needs,
        }
    }
}

/// The reduction and its readback.
pub struct SampleBounds {
    pipeline: wgpu::ComputePipeline,
    /// The marking pass (`cs_mark`).
    mark_pipeline: wgpu::ComputePipeline,
    /// The marked plan's frame and subdivision uniforms.
    mark_buffers: super::uniforms::FrameBuffers,
    bgl: wgpu::BindGroupLayout,
    uniform: wgpu::Buffer,
    bounds: wgpu::Buffer,
    /// The pages' marks (`marks` in the shader).
    marks: wgpu::Buffer,
    /// The bounds, then the marks copied.
    readback: Readback,
    copied: Option<Copied>,
    epoch: u64,
    /// Browser path: what was read at an earlier frame.
    pub last: Option<SampleRead>,
}

impl SampleBounds {
    /// Bytes of GPU memory it holds.
    pub fn gpu_bytes(&self) -> u64 {
        self.uniform.size() + self.bounds.size() + self.marks.size() + self.readback.buffer.size()
    }

    /// Creates the pipeline and buffers.
    pub fn new(device: &wgpu::Device) -> Self {
        let module = device.create_shader_module(wgpu::ShaderModuleDescriptor {
            label: Some("sample bounds"),
            source: wgpu::ShaderSource::Wgsl(super::shaders::sample_bounds().into()),
        });
        let entry = |binding, ty| wgpu::BindGroupLayoutEntry {
            binding,
            visibility: wgpu::ShaderStages::COMPUTE,
            ty,
            count: None,
        };
        let buffer = |ty| wgpu::BindingType::Buffer {
            ty,
            has_dynamic_offset: false,
            min_binding_size: None,
        };
        let uniform = buffer(wgpu::BufferBindingType::Uniform);
        let bgl = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("sample bounds"),
            entries: &[
                entry(0, uniform),
                entry(1, uniform),
                entry(
                    2,
                    wgpu::BindingType::Texture {
                        sample_type: wgpu::TextureSampleType::Depth,
                        view_dimension: wgpu::TextureViewDimension::D2,
                        multisampled: false,
                    },
                ),
                entry(3, uniform),
                entry(
                    4,
                    buffer(wgpu::BufferBindingType::Storage { read_only: false }),
                ),
                entry(
                    5,
                    buffer(wgpu::BufferBindingType::Storage { read_only: false }),
                ),
            ],
        });
        let layout = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
            label: Some("sample bounds"),
            bind_group_layouts: &[Some(&bgl)],
            immediate_size: 0,
        });
        let pipeline = device.create_compute_pipeline(&wgpu::ComputePipelineDescriptor {
            label: Some("sample bounds"),
            layout: Some(&layout),
            module: &module,
            entry_point: Some("cs_sample_bounds"),
            compilation_options: Default::default(),
            cache: None,
        });
        let mark_pipeline = device.create_compute_pipeline(&wgpu::ComputePipelineDescriptor {
            label: Some("page marks"),
            layout: Some(&layout),
            module: &module,
            entry_point: Some("cs_mark"),
            compilation_options: Default::default(),
            cache: None,
        });
        use wgpu::BufferUsages as U;
        let bytes = (BOUNDS_WORDS * 4) as u64;
        Self {
            pipeline,
            mark_pipeline,
            mark_buffers: super::uniforms::FrameBuffers::new(device),
            bgl,
            uniform: super::resources::buffer(
                device,
                "sample frame",
                std::mem::size_of::<SampleFrameUniform>() as u64,
                U::UNIFORM | U::COPY_DST,
            ),
            bounds: super::resources::buffer(
                device,
                "sample bounds",
                bytes,
                U::STORAGE | U::COPY_SRC | U::COPY_DST,
            ),
            marks: super::resources::buffer(
                device,
                "page marks",
                (MARK_WORDS * 4) as u64,
                U::STORAGE | U::COPY_SRC | U::COPY_DST,
            ),
            readback: Readback::new(
                device,
                "sample bounds readback",
                bytes + (MARK_WORDS * 4) as u64,
            ),
            copied: None,
            epoch: 0,
            last: None,
        }
    }

    /// Encodes the reduction (and the marking pass where `inputs.mark` asks for it), with
    /// their timestamps where the device has them, and, when the readback is free, the copy
    /// into it.
    pub(super) fn encode(
        &mut self,
        device: &wgpu::Device,
        queue: &wgpu::Queue,
        encoder: &mut wgpu::CommandEncoder,
        inputs: &SampleInputs,
        timestamps: Option<&super::timestamps::Timestamps>,
    ) -> Encoded {
        let m = inputs.rel_from_clip.as_mat4().to_cols_array_2d();
        let marked = inputs
            .mark
            .map(|p| (p, p.page_grid().min(crate::math::pages::MAX_GRID)))
            .filter(|(_, g)| *g > 0);
        let mark_count = marked.map_or(0, |(p, _)| {
            p.subdivisions.len().min(super::gpu::MAX_SUBDIVISIONS)
        });
        let grid = marked.map_or(0, |(_, g)| g);
        let mark_bytes = (TILE_WORDS * mark_count * (grid * grid) as usize * 4) as u64;
        let e = inputs.eye_rel.as_vec3();
        let u = SampleFrameUniform {
            rel_from_clip: m,
            eye: [e.x, e.y, e.z, 0.0],
            params: [
                inputs.near_far.0 as f32,
                inputs.near_far.1 as f32,
                SELECT_TOLERANCE as f32,
                grid as f32,
            ],
        };
        queue.write_buffer(&self.uniform, 0, bytemuck::bytes_of(&u));
        queue.write_buffer(&self.bounds, 0, bytemuck::cast_slice(&cleared()));
        if mark_bytes > 0 {
            encoder.clear_buffer(&self.marks, 0, Some(mark_bytes));
        }
        let bg = self.bind_group(device, inputs, inputs.buffers);
        {
            let mut pass = encoder.begin_compute_pass(&wgpu::ComputePassDescriptor {
                label: Some("sample bounds pass"),
                timestamp_writes: timestamps
                    .map(|t| t.compute_writes(super::timestamps::Timestamps::SAMPLES)),
            });
            pass.set_pipeline(&self.pipeline);
            pass.set_bind_group(0, &bg, &[]);
            let (w, h) = inputs.size;
            let side = WORKGROUP * TILE;
            pass.dispatch_workgroups(w.div_ceil(side), h.div_ceil(side), 1);
        }
        let marks_ts = timestamps.map(|t| t.compute_writes(super::timestamps::Timestamps::MARKS));
        if let Some((plan, _)) = marked {
            self.encode_marks(device, queue, encoder, (inputs, plan), marks_ts);
        }
        let ran = |copied| Encoded {
            copied,
            marked: marked.is_some(),
        };
        if !self.readback.is_idle() {
            return ran(false);
        }
        let bounds_bytes = (BOUNDS_WORDS * 4) as u64;
        encoder.copy_buffer_to_buffer(&self.bounds, 0, &self.readback.buffer, 0, bounds_bytes);
        if mark_bytes > 0 {
            encoder.copy_buffer_to_buffer(
                &self.marks,
                0,
                &self.readback.buffer,
                bounds_bytes,
                mark_bytes,
            );
        }
        let mut plan = inputs.plan.clone();
        plan.subdivisions
            .truncate(super::gpu::MAX_SUBDIVISIONS.min(plan.subdivisions.len()));
        self.copied = Some(Copied {
            plan,
            camera: *inputs.camera,
            eye_light_depth: inputs.eye_light_depth,
            epoch: self.epoch,
            marked: marked.map(|(p, g)| {
                let mut p = ShadowPlan {
                    pages: None,
                    ..p.clone()
                };
                p.subdivisions.truncate(super::gpu::MAX_SUBDIVISIONS);
                (p, g)
            }),
        });
        ran(true)
    }

    /// The marking pass of `plan` (`cs_mark`) over the frame's depth buffer, with `plan`'s
    /// frame and subdivision uniforms.
    fn encode_marks(
        &self,
        device: &wgpu::Device,
        queue: &wgpu::Queue,
        encoder: &mut wgpu::CommandEncoder,
        (inputs, plan): (&SampleInputs, &ShadowPlan),
        timestamp_writes: Option<wgpu::ComputePassTimestampWrites<'_>>,
    ) {
        let unpaged = ShadowPlan {
            pages: None,
            ..plan.clone()
        };
        let count = unpaged.subdivisions.len().min(super::gpu::MAX_SUBDIVISIONS);
        let atlas = unpaged.atlas_size.max(1);
        let rs = super::RenderSettings::default();
        let mut frame = super::gpu::FrameUniform::new(inputs.eye, &unpaged, &rs, atlas, count);
        // The marks are of the plan's own rectangles: not paged.
        frame.counts[2] = 0;
        let subs = super::uniforms::subdivision_uniforms(
            &unpaged.subdivisions[..count],
            inputs.eye.origin,
        );
        let b = &self.mark_buffers;
        queue.write_buffer(&b.frame, 0, bytemuck::bytes_of(&frame));
        queue.write_buffer(&b.subs, 0, bytemuck::cast_slice(&subs));
        let bg = self.bind_group(device, inputs, b);
        let mut pass = encoder.begin_compute_pass(&wgpu::ComputePassDescriptor {
            label: Some("page marks pass"),
            timestamp_writes,
        });
        pass.set_pipeline(&self.mark_pipeline);
        pass.set_bind_group(0, &bg, &[]);
        let (w, h) = inputs.size;
        pass.dispatch_workgroups(w.div_ceil(WORKGROUP), h.div_ceil(WORKGROUP), 1);
    }

    fn bind_group(
        &self,
        device: &wgpu::Device,
        inputs: &SampleInputs,
        buffers: &super::uniforms::FrameBuffers,
    ) -> wgpu::BindGroup {
        device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("sample bounds"),
            layout: &self.bgl,
            entries: &[
                wgpu::BindGroupEntry {
                    binding: 0,
                    resource: buffers.frame.as_entire_binding(),
                },
                wgpu::BindGroupEntry {
                    binding: 1,
                    resource: buffers.subs.as_entire_binding(),
                },
                wgpu::BindGroupEntry {
                    binding: 2,
                    resource: wgpu::BindingResource::TextureView(inputs.depth),
                },
                wgpu::BindGroupEntry {
                    binding: 3,
                    resource: self.uniform.as_entire_binding(),
                },
                wgpu::BindGroupEntry {
                    binding: 4,
                    resource: self.bounds.as_entire_binding(),
                },
                wgpu::BindGroupEntry {
                    binding: 5,
                    resource: self.marks.as_entire_binding(),
                },
            ],
        })
    }

    /// Browser path: starts mapping the readback after the submit that copied into it.
    pub fn begin_map(&self) {
        self.readback.begin_map();
    }

    /// Browser path: reads a mapped readback into [`SampleBounds::last`] (unless it was
    /// copied before the last [`SampleBounds::forget`]).
    pub fn collect(&mut self) {
        let Some(c) = self.copied.as_ref() else {
            return;
        };
        if let Some(r) = self
            .readback
            .take(|bytes| words(bytes, c.mark_words()).map(|w| c.read(&w)))
        {
            self.last = r.filter(|_| c.epoch == self.epoch);
        }
    }

    /// Drops what was read and what is being read: the scene changed, its pixels are others.
    pub fn forget(&mut self) {
        self.last = None;
        self.epoch += 1;
    }

    /// Reads what the last frame's reduction found, blocking.
    #[cfg(not(target_arch = "wasm32"))]
    pub fn read(&self, device: &wgpu::Device) -> Option<SampleRead> {
        let c = self.copied.as_ref().filter(|c| c.epoch == self.epoch)?;
        self.readback
            .read_blocking(device, |bytes| {
                words(bytes, c.mark_words()).map(|w| c.read(&w))
            })
            .flatten()
    }
}

fn words(bytes: &[u8], marks: usize) -> Option<Vec<u32>> {
    let w: &[u32] = bytemuck::try_cast_slice(bytes.get(..(BOUNDS_WORDS + marks) * 4)?).ok()?;
    Some(w.to_vec())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn keys_order_as_the_floats_do() {
        let v = [-1e30f32, -2.5, -1e-30, -0.0, 0.0, 1e-30, 0.75, 3.0, 1e30];
        for w in v.windows(2) {
            assert!(to_key(w[0]) <= to_key(w[1]), "{w:?}");
        }
        for x in v {
            assert_eq!(from_key(to_key(x)).to_bits(), x.to_bits());
        }
        // The cleared words decode to nothing: no pixel counted.
        assert!(decode(&cleared(), 32, 0.0).iter().all(Option::is_none));
    }
}
