//! The shadow pass (`wgsl/shadow.wgsl`): each subdivision's casters (a paged plan: each page's)
//! into its rectangle of the one depth atlas, with its own clip matrix (a dynamic offset into
//! one uniform buffer) under a scissor of its rectangle; runs of adjacent casters are one draw. Alpha-masked casters
//! (and only they) are drawn with the pipeline that tests their material's alpha.

use super::culling;
use super::gpu::ShadowDrawUniform;
use super::gpu_scene::GpuScene;
use super::page_cache::Redraw;
use super::timestamps::Timestamps;
use crate::math::Subdivision;

/// Stride of the per-subdivision shadow uniforms (the minimum dynamic offset alignment).
const DRAW_STRIDE: u64 = 256;

/// Most rectangles one shadow pass draws: every page of a paged plan, a coarse page per
/// subdivision and its fallback map ([`crate::math::pages::MAX_PAGES`] +
/// [`super::gpu::MAX_SUBDIVISIONS`], the fallback being one of the subdivisions).
pub const MAX_DRAWS: usize = crate::math::pages::MAX_PAGES + super::gpu::MAX_SUBDIVISIONS;

/// The shadow pass's pipeline, layout and per-subdivision uniforms.
pub(super) struct ShadowPass {
    pipeline: wgpu::RenderPipeline,
    masked: wgpu::RenderPipeline,
    clear: wgpu::RenderPipeline,
    bgl: wgpu::BindGroupLayout,
    pub(super) draw_buf: wgpu::Buffer,
}

impl ShadowPass {
    pub(super) fn new(
        device: &wgpu::Device,
        (pipeline, masked, clear): (
            wgpu::RenderPipeline,
            wgpu::RenderPipeline,
            wgpu::RenderPipeline,
        ),
        bgl: wgpu::BindGroupLayout,
    ) -> Self {
        let draw_buf = super::resources::buffer(
            device,
            "shadow draw uniforms",
            DRAW_STRIDE * MAX_DRAWS as u64,
            wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST,
        );
        Self {
            pipeline,
            masked,
            clear,
            bgl,
            draw_buf,
        }
    }

    /// Writes each subdivision's draw uniform at its stride, in one write (a paged plan has
    /// thousands: one write each was a staging copy each).
    pub(super) fn write(&self, queue: &wgpu::Queue, draws: &[ShadowDrawUniform]) {
        let n = draws.len().min(MAX_DRAWS);
        if n == 0 {
            return;
        }
        let size = std::mem::size_of::<ShadowDrawUniform>();
        let mut bytes = vec![0u8; (n - 1) * DRAW_STRIDE as usize + size];
        for (i, draw) in draws.iter().take(n).enumerate() {
            let at = i * DRAW_STRIDE as usize;
            bytes[at..at + size].copy_from_slice(bytemuck::bytes_of(draw));
        }
        queue.write_buffer(&self.draw_buf, 0, &bytes);
    }

    /// Encodes the pass: subdivision `i`'s `casters[i]` into its rectangle of `atlas`, those
    /// `redraw` draws (the rest kept from an earlier frame: the atlas loaded, each drawn
    /// rectangle cleared first, [`super::page_cache`]). Returns the draw calls made.
    #[allow(clippy::too_many_arguments)]
    pub(super) fn encode(
        &self,
        device: &wgpu::Device,
        encoder: &mut wgpu::CommandEncoder,
        scene: &GpuScene,
        (subs, casters, redraw): (&[Subdivision], &[Vec<usize>], &Redraw),
        (atlas, atlas_size): (&wgpu::TextureView, u32),
        timestamps: Option<&Timestamps>,
    ) -> u32 {
        let shadow_bg = device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("shadow bind group"),
            layout: &self.bgl,
            entries: &[wgpu::BindGroupEntry {
                binding: 0,
                resource: wgpu::BindingResource::Buffer(wgpu::BufferBinding {
                    buffer: &self.draw_buf,
                    offset: 0,
                    size: wgpu::BufferSize::new(std::mem::size_of::<ShadowDrawUniform>() as u64),
                }),
            }],
        });
        let mut pass = encoder.begin_render_pass(&wgpu::RenderPassDescriptor {
            label: Some("shadow pass"),
            color_attachments: &[],
            depth_stencil_attachment: Some(wgpu::RenderPassDepthStencilAttachment {
                view: atlas,
                depth_ops: Some(wgpu::Operations {
                    load: if redraw.keep {
                        wgpu::LoadOp::Load
                    } else {
                        wgpu::LoadOp::Clear(1.0)
                    },
                    store: wgpu::StoreOp::Store,
                }),
                stencil_ops: None,
            }),
            timestamp_writes: timestamps.map(|t| t.render_writes(Timestamps::SHADOW)),
            occlusion_query_set: None,
            multiview_mask: None,
        });
        pass.set_pipeline(&self.pipeline);
        let mut masked_bound = false;
        if let Some(surface) = &scene.surface {
            pass.set_vertex_buffer(1, surface.buffer.slice(..));
            pass.set_bind_group(1, &surface.bind_group, &[]);
        }
        pass.set_vertex_buffer(0, scene.vertices.slice(..));
        pass.set_index_buffer(scene.indices.slice(..), wgpu::IndexFormat::Uint32);
        pass.set_viewport(0.0, 0.0, atlas_size as f32, atlas_size as f32, 0.0, 1.0);
        let in_atlas = |r: &crate::math::plan::atlas::AtlasRect| {
            let (x, y) = (r.x.min(atlas_size), r.y.min(atlas_size));
            let (w, h) = (r.w.min(atlas_size - x), r.h.min(atlas_size - y));
            (w > 0 && h > 0).then_some((x, y, w, h))
        };
        let drawn: Vec<bool> = (0..subs.len())
            .map(|i| redraw.draw.get(i).copied().unwrap_or(true))
            .collect();
        // Keeping the atlas: the rectangles drawn this frame, and those the last frame drew and
        // this one does not, cleared first as the pass's clear would have (one frame's
        // rectangles are disjoint, so the order of clears and draws does not matter).
        if redraw.keep {
            pass.set_pipeline(&self.clear);
            pass.set_bind_group(0, &shadow_bg, &[0]);
            let cleared = subs
                .iter()
                .zip(&drawn)
                .take(MAX_DRAWS)
                .filter(|(_, d)| **d)
                .map(|(s, _)| &s.rect)
                .chain(&redraw.vacated);
            for (x, y, w, h) in cleared.filter_map(in_atlas) {
                pass.set_scissor_rect(x, y, w, h);
                pass.draw(0..3, 0..1);
            }
            pass.set_pipeline(&self.pipeline);
            if let Some(surface) = &scene.surface {
                pass.set_bind_group(1, &surface.bind_group, &[]);
            }
        }
        let mut draws = 0;
        for (i, (s, list)) in subs.iter().zip(casters).take(MAX_DRAWS).enumerate() {
            let Some((x, y, w, h)) = in_atlas(&s.rect).filter(|_| drawn[i]) else {
                continue;
            };
            if list.is_empty() {
                continue;
            }
            pass.set_scissor_rect(x, y, w, h);
            pass.set_bind_group(0, &shadow_bg, &[(i as u64 * DRAW_STRIDE) as u32]);
            for (range, masked) in culling::draw_runs(&scene.objects, list) {
                // Masked only with the scene's materials (a scene has both or neither).
                let masked = masked && scene.surface.is_some();
                if masked != masked_bound {
                    pass.set_pipeline(if masked { &self.masked } else { &self.pipeline });
                    masked_bound = masked;
                }
                pass.draw_indexed(range, 0, 0..1);
                draws += 1;
            }
        }
        draws
    }
}
