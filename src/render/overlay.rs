//! The observer view's overlay pass (`wgsl/overlay.wgsl`): the lines and translucent volumes
//! of a [`math::error::observer::Overlay`](crate::math::error::observer::Overlay), drawn after the main pass
//! into its colour target, tested against (not writing) its depth. Each subdivision's volume and
//! warp are in its colour (the subdivisions view's palette), the view frustum white, the light
//! yellow.
//!
//! The vertex buffer is made on first use and grown (to a power of two) only when an overlay
//! needs more; a frame writes into it, so a steady observer view creates nothing per frame.

use glam::DVec3;

use super::gpu::palette;
use super::pipelines::DEPTH_FORMAT;
use super::uniforms::FrameBuffers;
use crate::math::error::observer::{Overlay, Part};

/// One overlay vertex: eye-relative position and colour (28 bytes).
#[repr(C)]
#[derive(Clone, Copy, Debug, bytemuck::Pod, bytemuck::Zeroable)]
struct OverlayVertex {
    rel: [f32; 3],
    color: [f32; 4],
}

/// The colour of `part`: `fill` for the volumes' faces, else their lines.
fn color(part: Part, fill: bool) -> [f32; 4] {
    match part {
        Part::ViewFrustum => [1.0, 1.0, 1.0, 1.0],
        Part::Light => [1.0, 0.85, 0.15, 1.0],
        Part::Volume(i) => {
            let c = palette(i);
            [c[0], c[1], c[2], if fill { 0.22 } else { 0.9 }]
        }
        Part::Warp(i) => {
            let c = palette(i);
            [0.55 * c[0], 0.55 * c[1], 0.55 * c[2], 1.0]
        }
    }
}

/// The overlay pass: its two pipelines (lines, translucent triangles), its bind group layout
/// (the frame uniform) and its vertex buffer.
pub(super) struct OverlayPass {
    lines: wgpu::RenderPipeline,
    fills: wgpu::RenderPipeline,
    bgl: wgpu::BindGroupLayout,
    buffer: Option<wgpu::Buffer>,
    /// The overlay to draw, world space; `None`: no overlay pass.
    pub(super) overlay: Option<Overlay>,
    /// Vertices written this frame: triangles first, then lines.
    counts: (u32, u32),
}

impl OverlayPass {
    pub(super) fn new(device: &wgpu::Device, color_format: wgpu::TextureFormat) -> Self {
        let bgl = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("overlay bind group layout"),
            entries: &[wgpu::BindGroupLayoutEntry {
                binding: 0,
                visibility: wgpu::ShaderStages::VERTEX,
                ty: wgpu::BindingType::Buffer {
                    ty: wgpu::BufferBindingType::Uniform,
                    has_dynamic_offset: false,
                    min_binding_size: None,
                },
                count: None,
            }],
        });
        let layout = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
            label: Some("overlay pipeline layout"),
            bind_group_layouts: &[Some(&bgl)],
            immediate_size: 0,
        });
        let module = device.create_shader_module(wgpu::ShaderModuleDescriptor {
            label: Some("overlay shader"),
            source: wgpu::ShaderSource::Wgsl(super::shaders::overlay().into()),
        });
        let encode = [(
            "ENCODE_SRGB",
            if color_format.is_srgb() { 0.0 } else { 1.0 },
        )];
        let pipeline = |topology| {
            device.create_render_pipeline(&wgpu::RenderPipelineDescriptor {
                label: Some("overlay pipeline"),
                layout: Some(&layout),
                vertex: wgpu::VertexState {
                    module: &module,
                    entry_point: Some("vs_overlay"),
                    compilation_options: Default::default(),
                    buffers: &[Some(wgpu::VertexBufferLayout {
                        array_stride: std::mem::size_of::<OverlayVertex>() as u64,
                        step_mode: wgpu::VertexStepMode::Vertex,
                        attributes: &wgpu::vertex_attr_array![0 => Float32x3, 1 => Float32x4],
                    })],
                },
                primitive: wgpu::PrimitiveState {
                    topology,
                    cull_mode: None,
                    ..Default::default()
                },
                depth_stencil: Some(wgpu::DepthStencilState {
                    format: DEPTH_FORMAT,
                    depth_write_enabled: Some(false),
                    depth_compare: Some(wgpu::CompareFunction::LessEqual),
                    stencil: wgpu::StencilState::default(),
                    bias: wgpu::DepthBiasState::default(),
                }),
                multisample: wgpu::MultisampleState::default(),
                fragment: Some(wgpu::FragmentState {
                    module: &module,
                    entry_point: Some("fs_overlay"),
                    compilation_options: wgpu::PipelineCompilationOptions {
                        constants: &encode,
                        ..Default::default()
                    },
                    targets: &[Some(wgpu::ColorTargetState {
                        format: color_format,
                        blend: Some(wgpu::BlendState::ALPHA_BLENDING),
                        write_mask: wgpu::ColorWrites::ALL,
                    })],
                }),
                multiview_mask: None,
                cache: None,
            })
        };
        Self {
            lines: pipeline(wgpu::PrimitiveTopology::LineList),
            fills: pipeline(wgpu::PrimitiveTopology::TriangleList),
            bgl,
            buffer: None,
            overlay: None,
            counts: (0, 0),
        }
    }

    /// Writes the overlay's vertices relative to `origin` (the frame's eye); returns whether
    /// there is anything to draw.
    pub(super) fn write(
        &mut self,
        device: &wgpu::Device,
        queue: &wgpu::Queue,
        origin: DVec3,
    ) -> bool {
        let Some(o) = &self.overlay else {
            return false;
        };
        let vertex = |p: DVec3, c: [f32; 4]| OverlayVertex {
            rel: (p - origin).as_vec3().to_array(),
            color: c,
        };
        let mut data: Vec<OverlayVertex> = Vec::new();
        for (t, part) in &o.triangles {
            data.extend(t.iter().map(|p| vertex(*p, color(*part, true))));
        }
        let fills = data.len() as u32;
        for (l, part) in &o.lines {
            data.extend(l.iter().map(|p| vertex(*p, color(*part, false))));
        }
        self.counts = (fills, data.len() as u32 - fills);
        let bytes: &[u8] = bytemuck::cast_slice(&data);
        if bytes.is_empty() {
            return false;
        }
        if self
            .buffer
            .as_ref()
            .is_none_or(|b| b.size() < bytes.len() as u64)
        {
            self.buffer = Some(super::resources::buffer(
                device,
                "overlay vertices",
                (bytes.len() as u64).next_power_of_two(),
                wgpu::BufferUsages::VERTEX | wgpu::BufferUsages::COPY_DST,
            ));
        }
        let Some(buffer) = &self.buffer else {
            return false;
        };
        queue.write_buffer(buffer, 0, bytes);
        true
    }

    /// Encodes the pass over `color` and `depth` (both kept from the main pass).
    pub(super) fn encode(
        &self,
        device: &wgpu::Device,
        encoder: &mut wgpu::CommandEncoder,
        buffers: &FrameBuffers,
        (color, depth): (&wgpu::TextureView, &wgpu::TextureView),
    ) {
        let Some(buffer) = &self.buffer else {
            return;
        };
        let bind_group = device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("overlay bind group"),
            layout: &self.bgl,
            entries: &[wgpu::BindGroupEntry {
                binding: 0,
                resource: buffers.frame.as_entire_binding(),
            }],
        });
        let mut pass = encoder.begin_render_pass(&wgpu::RenderPassDescriptor {
            label: Some("overlay pass"),
            color_attachments: &[Some(wgpu::RenderPassColorAttachment {
                view: color,
                depth_slice: None,
                resolve_target: None,
                ops: wgpu::Operations {
                    load: wgpu::LoadOp::Load,
                    store: wgpu::StoreOp::Store,
                },
            })],
            depth_stencil_attachment: Some(wgpu::RenderPassDepthStencilAttachment {
                view: depth,
                depth_ops: Some(wgpu::Operations {
                    load: wgpu::LoadOp::Load,
                    store: wgpu::StoreOp::Store,
                }),
                stencil_ops: None,
            }),
            timestamp_writes: None,
            occlusion_query_set: None,
            multiview_mask: None,
        });
        pass.set_bind_group(0, &bind_group, &[]);
        pass.set_vertex_buffer(0, buffer.slice(..));
        let (fills, lines) = self.counts;
        if fills > 0 {
            pass.set_pipeline(&self.fills);
            pass.draw(0..fills, 0..1);
        }
        if lines > 0 {
            pass.set_pipeline(&self.lines);
            pass.draw(fills..fills + lines, 0..1);
        }
    }

    /// Bytes of GPU memory held.
    pub(super) fn gpu_bytes(&self) -> u64 {
        self.buffer.as_ref().map_or(0, wgpu::Buffer::size)
    }
}
