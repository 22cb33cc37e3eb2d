//! The atlas view (`wgsl/atlas.wgsl`): the depth atlas with each subdivision's rectangle
//! outlined, drawn in place of the main pass ([`super::ViewMode::Atlas`]) or alone into a
//! window's texture ([`super::Renderer::draw_atlas_view`]).

use super::gpu::FrameUniform;
use super::uniforms::FrameBuffers;

/// The atlas view's pipeline, layout and sampler.
pub(super) struct AtlasView {
    pipeline: wgpu::RenderPipeline,
    bgl: wgpu::BindGroupLayout,
    /// Nearest, no comparison: the view reads depths through it.
    sampler: wgpu::Sampler,
}

impl AtlasView {
    pub(super) fn new(
        device: &wgpu::Device,
        pipeline: wgpu::RenderPipeline,
        bgl: wgpu::BindGroupLayout,
    ) -> Self {
        let sampler = device.create_sampler(&wgpu::SamplerDescriptor {
            label: Some("atlas view sampler"),
            ..Default::default()
        });
        Self {
            pipeline,
            bgl,
            sampler,
        }
    }

    /// Draws the view into an open pass (a full-screen triangle).
    pub(super) fn draw_in(
        &self,
        device: &wgpu::Device,
        pass: &mut wgpu::RenderPass,
        buffers: &FrameBuffers,
        atlas: &wgpu::TextureView,
    ) {
        let bg = buffers.bind_group(
            device,
            "atlas view bind group",
            &self.bgl,
            atlas,
            &self.sampler,
            false,
        );
        pass.set_pipeline(&self.pipeline);
        pass.set_bind_group(0, &bg, &[]);
        pass.draw(0..3, 0..1);
    }

    /// Draws the view alone into `target` (of `size` pixels): the frame uniform `frame` of
    /// the last frame with this viewport.
    #[allow(clippy::too_many_arguments)]
    pub(super) fn draw(
        &self,
        device: &wgpu::Device,
        queue: &wgpu::Queue,
        target: &wgpu::TextureView,
        size: (u32, u32),
        buffers: &FrameBuffers,
        atlas: &wgpu::TextureView,
        mut frame: FrameUniform,
    ) {
        frame.atlas[2] = size.0.max(1) as f32;
        frame.atlas[3] = size.1.max(1) as f32;
        queue.write_buffer(&buffers.frame, 0, bytemuck::bytes_of(&frame));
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
            self.draw_in(device, &mut pass, buffers, atlas);
        }
        queue.submit([encoder.finish()]);
    }
}
