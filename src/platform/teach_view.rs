//! The teaching window's pages drawn headless (`ssm render --view light|canonical|curves`):
//! the same `ui::teach` painter code the browser runs, laid out by egui and drawn by egui-wgpu
//! into an off-screen target, so CI checks the teaching views and the docs can show them.

use image::RgbaImage;

use super::headless::{COLOR_FORMAT, Gpu, Target};
use crate::ui::teach::{self, Page, TeachingData};

/// Draws `page` of the teaching window for `data` (`selected`: the canonical page's
/// subdivision) filling `target`, and reads it back.
pub fn render_page(
    gpu: &Gpu,
    target: &Target,
    page: Page,
    selected: usize,
    data: &TeachingData,
) -> Result<RgbaImage, String> {
    let (w, h) = target.size;
    let ctx = egui::Context::default();
    ctx.set_visuals(egui::Visuals::dark());
    let input = egui::RawInput {
        screen_rect: Some(egui::Rect::from_min_size(
            egui::Pos2::ZERO,
            egui::vec2(w as f32, h as f32),
        )),
        ..Default::default()
    };
    let mut selected = selected;
    // Two passes: the first loads the fonts and lays out, the second draws at rest. Every
    // pass's texture changes are kept (the font atlas comes with the first).
    let mut deltas = Vec::new();
    let mut last = None;
    for _ in 0..2 {
        let mut out = ctx.run_ui(input.clone(), |ui| {
            let size = ui.available_size();
            teach::page_view(ui, page, &mut selected, data, size);
        });
        deltas.push(std::mem::take(&mut out.textures_delta));
        last = Some(out);
    }
    let out = last.ok_or("no egui pass")?;
    let prims = ctx.tessellate(out.shapes, out.pixels_per_point);
    let (device, queue) = (&gpu.device, &gpu.queue);
    let mut painter = egui_wgpu::Renderer::new(device, COLOR_FORMAT, Default::default());
    for delta in &mut deltas {
        for (id, images) in &delta.set {
            for image in images {
                painter.update_texture(device, queue, *id, image);
            }
        }
        // Applied (egui checks that none is dropped unapplied).
        delta.clear();
    }
    let screen = egui_wgpu::ScreenDescriptor {
        size_in_pixels: [w, h],
        pixels_per_point: out.pixels_per_point,
    };
    let mut encoder = device.create_command_encoder(&wgpu::CommandEncoderDescriptor {
        label: Some("teaching view"),
    });
    let extra = painter.update_buffers(device, queue, &mut encoder, &prims, &screen);
    {
        let pass = encoder.begin_render_pass(&wgpu::RenderPassDescriptor {
            label: Some("teaching view"),
            color_attachments: &[Some(wgpu::RenderPassColorAttachment {
                view: target.view(),
                depth_slice: None,
                resolve_target: None,
                ops: wgpu::Operations {
                    load: wgpu::LoadOp::Clear(wgpu::Color {
                        r: 0.02,
                        g: 0.02,
                        b: 0.025,
                        a: 1.0,
                    }),
                    store: wgpu::StoreOp::Store,
                },
            })],
            depth_stencil_attachment: None,
            timestamp_writes: None,
            occlusion_query_set: None,
            multiview_mask: None,
        });
        painter.render(&mut pass.forget_lifetime(), &prims, &screen);
    }
    queue.submit(extra.into_iter().chain([encoder.finish()]));
    target.read(gpu)
}
