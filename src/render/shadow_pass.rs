//! The shadow pass (`wgsl/shadow.wgsl`): each subdivision's casters (a paged plan: each page's)
//! into its rectangle of the one depth atlas, with its own clip matrix (a dynamic offset into
//! one uniform buffer) under a scissor of its rectangle; runs of adjacent casters are one draw. Alpha-masked casters
//! (and only they) are drawn with the pipeline that tests their material's alpha.
//!
//! A paged plan's thousands of pages are drawn batched where the device has clip distances
//! (`wgsl/shadow_pages.wgsl`, [`batch`]): the scene's clusters ([`crate::scene::clusters`],
//! runs of at most 16 triangles with their own bounds) are culled to the pages instead of its
//! objects, and each run of adjacent clusters culled to the same pages is one instanced draw,
//! an instance per page, each clipped to its page's rectangle; the clears of a kept atlas one
//! instanced draw. The same texels at the same depths up to the rasteriser's rounding at
//! triangle edges (a test draws both ways), in as many draw calls as runs of clusters, not
//! pages times runs; batched from [`BATCH_PAGES`] pages.

use super::culling;
use super::gpu::ShadowDrawUniform;
use super::gpu_scene::GpuScene;
use super::page_cache::Redraw;
use super::pipelines::PagedShadow;
use super::timestamps::Timestamps;
use crate::math::Subdivision;
use crate::scene::Object;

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
    /// The batched pass, where the device has clip distances.
    paged: Option<PagedShadow>,
    /// How a paged plan's pages are drawn ([`PageDraws`]; the tests compare the ways).
    pub(super) page_draws: PageDraws,
    /// Each instance's draw, and the clears' rectangles (grown as needed).
    instances: Option<wgpu::Buffer>,
    clears: Option<wgpu::Buffer>,
    /// This frame's batch, made by [`Self::prepare`] (`None`: the scissored draws).
    batch: Option<Batch>,
}

/// The pages from which a paged frame is drawn batched where the device can (unless told,
/// [`PageDraws`]). On lavapipe the batched pass's clipped instances cost more a triangle than
/// scissored draws and less a draw call: on the quick sweep (2026-12-24, culling objects) it
/// drew SSM's paged default (1.9k to 4k pages, 4.6k to 12k scissored draws) 3% to 30% faster,
/// and a virtual shadow map's pages of 64 (0.9k to 2k draws, a few hundred pages) up to 1.9x
/// slower; its pages of 32 (about 800 to 1000 pages) are drawn scissored. Decided before the
/// culling, which culls clusters for a batched frame and objects for a scissored one.
pub const BATCH_PAGES: usize = 1500;

/// How a paged plan's shadow pass draws its pages (see the module docs).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum PageDraws {
    /// Batched from [`BATCH_PAGES`] pages where the device can, else scissored.
    #[default]
    Auto,
    /// A draw per page and run of the objects culled to it, under the page's scissor.
    Scissored,
    /// The scene's clusters culled to the pages, an instanced draw per run of them, an
    /// instance per page (clip distances); scissored where the device has no clip distances.
    Instanced,
}

/// A paged frame's shadow pass batched (see the module docs).
#[derive(Debug, Default, PartialEq)]
pub struct Batch {
    /// Each instance's draw (index into the frame's draws), run by run.
    pub instances: Vec<u32>,
    /// Each run: its index range, whether it is alpha-masked, its instances.
    pub runs: Vec<(std::ops::Range<u32>, bool, std::ops::Range<u32>)>,
    /// The rectangles cleared first (atlas NDC, [`super::uniforms::ndc_rect`]).
    pub clears: Vec<[f32; 4]>,
}

/// The batch of draws `drawn[i]` with casters `casters[i]` (indices into `objects`): every
/// object's draws, in draw order; runs of objects adjacent in the index buffer with the same
/// draws and masking are one run.
pub fn batch(objects: &[Object], casters: &[Vec<usize>], drawn: &[bool]) -> Batch {
    // Per object the draws it is culled to, by counting (objects x draws can be large).
    let mut start = vec![0u32; objects.len() + 1];
    let lists = || {
        casters
            .iter()
            .enumerate()
            .filter(|(i, _)| drawn.get(*i).copied().unwrap_or(false))
    };
    for (_, list) in lists() {
        for &j in list.iter().filter(|&&j| j < objects.len()) {
            start[j + 1] += 1;
        }
    }
    for j in 1..start.len() {
        start[j] += start[j - 1];
    }
    let mut at = start.clone();
    let mut per_object = vec![0u32; start[objects.len()] as usize];
    for (i, list) in lists() {
        for &j in list.iter().filter(|&&j| j < objects.len()) {
            per_object[at[j] as usize] = i as u32;
            at[j] += 1;
        }
    }
    let mut out = Batch::default();
    let mut last: Option<usize> = None;
    for (j, o) in objects.iter().enumerate() {
        let draws = &per_object[start[j] as usize..start[j + 1] as usize];
        if draws.is_empty() {
            continue;
        }
        let (first, end) = (o.first_index, o.first_index + o.index_count);
        let joins = last.is_some_and(|l| {
            let (range, masked, _) = &out.runs[out.runs.len() - 1];
            range.end == first
                && *masked == o.masked
                && per_object[start[l] as usize..start[l + 1] as usize] == *draws
        });
        if joins {
            let run = out.runs.len() - 1;
            out.runs[run].0.end = end;
        } else {
            let n = out.instances.len() as u32;
            out.instances.extend_from_slice(draws);
            out.runs
                .push((first..end, o.masked, n..n + draws.len() as u32));
        }
        last = Some(j);
    }
    out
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
        paged: Option<PagedShadow>,
    ) -> Self {
        let draw_buf = super::resources::buffer(
            device,
            "shadow draw uniforms",
            DRAW_STRIDE * MAX_DRAWS as u64,
            wgpu::BufferUsages::UNIFORM
                | wgpu::BufferUsages::STORAGE
                | wgpu::BufferUsages::COPY_DST,
        );
        Self {
            pipeline,
            masked,
            clear,
            bgl,
            draw_buf,
            paged,
            page_draws: PageDraws::Auto,
            instances: None,
            clears: None,
            batch: None,
        }
    }

    /// Whether the device can draw a batch (clip distances).
    pub(super) fn can_batch(&self) -> bool {
        self.paged.is_some()
    }

    /// Whether a paged frame of `pages` pages is drawn batched: its casters are then the
    /// scene's clusters ([`crate::scene::clusters`]).
    pub(super) fn batches(&self, pages: usize) -> bool {
        self.can_batch()
            && match self.page_draws {
                PageDraws::Auto => pages >= BATCH_PAGES,
                PageDraws::Scissored => false,
                PageDraws::Instanced => true,
            }
    }

    /// Makes this frame's batch where it is drawn batched (a paged frame, see the module
    /// docs), and writes its instances and clears; else none. `draws`: the frame's draw
    /// uniforms (their rectangles), into an atlas of side `atlas_size`.
    pub(super) fn prepare(
        &mut self,
        device: &wgpu::Device,
        queue: &wgpu::Queue,
        batched: bool,
        (objects, casters, redraw): (&[Object], &[Vec<usize>], &Redraw),
        (draws, atlas_size): (&[ShadowDrawUniform], u32),
    ) {
        self.batch = None;
        if !(batched && self.paged.is_some()) {
            return;
        }
        let n = casters.len().min(MAX_DRAWS).min(draws.len());
        let drawn: Vec<bool> = (0..n)
            .map(|i| redraw.draw.get(i).copied().unwrap_or(true) && !casters[i].is_empty())
            .collect();
        let mut b = batch(objects, &casters[..n], &drawn);
        if redraw.keep {
            b.clears = (0..n)
                .filter(|&i| redraw.draw.get(i).copied().unwrap_or(true))
                .map(|i| draws[i].rect)
                .chain(
                    redraw
                        .vacated
                        .iter()
                        .map(|r| super::uniforms::ndc_rect(r, atlas_size)),
                )
                .collect();
        }
        let write = |buf: &mut Option<wgpu::Buffer>, label: &str, bytes: &[u8]| {
            // At least 16 bytes: a binding is never empty.
            let need = (bytes.len() as u64).max(16).next_power_of_two();
            if buf.as_ref().is_none_or(|b| b.size() < need) {
                *buf = Some(super::resources::buffer(
                    device,
                    label,
                    need,
                    wgpu::BufferUsages::STORAGE | wgpu::BufferUsages::COPY_DST,
                ));
            }
            if let Some(b) = buf.as_ref().filter(|_| !bytes.is_empty()) {
                queue.write_buffer(b, 0, bytes);
            }
        };
        write(
            &mut self.instances,
            "batched shadow instances",
            bytemuck::cast_slice(&b.instances),
        );
        write(
            &mut self.clears,
            "batched shadow clears",
            bytemuck::cast_slice(&b.clears),
        );
        self.batch = Some(b);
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
        if let (Some(b), Some(p), Some(inst), Some(clears)) =
            (&self.batch, &self.paged, &self.instances, &self.clears)
        {
            return self.encode_batched(
                device,
                encoder,
                scene,
                (b, p, inst, clears),
                (atlas, atlas_size, redraw.keep),
                timestamps,
            );
        }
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
        let mut pass = begin(encoder, "shadow pass", atlas, redraw.keep, timestamps);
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

/// The shadow pass over `atlas`, kept (`keep`: loaded) or cleared to the far depth.
fn begin<'a>(
    encoder: &'a mut wgpu::CommandEncoder,
    label: &str,
    atlas: &wgpu::TextureView,
    keep: bool,
    timestamps: Option<&Timestamps>,
) -> wgpu::RenderPass<'a> {
    encoder.begin_render_pass(&wgpu::RenderPassDescriptor {
        label: Some(label),
        color_attachments: &[],
        depth_stencil_attachment: Some(wgpu::RenderPassDepthStencilAttachment {
            view: atlas,
            depth_ops: Some(wgpu::Operations {
                load: if keep {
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
    })
}

impl ShadowPass {
    /// [`ShadowPass::encode`] of this frame's batch (see the module docs).
    #[allow(clippy::too_many_arguments)]
    fn encode_batched(
        &self,
        device: &wgpu::Device,
        encoder: &mut wgpu::CommandEncoder,
        scene: &GpuScene,
        (b, p, instances, clears): (&Batch, &PagedShadow, &wgpu::Buffer, &wgpu::Buffer),
        (atlas, atlas_size, keep): (&wgpu::TextureView, u32, bool),
        timestamps: Option<&Timestamps>,
    ) -> u32 {
        let whole = |buffer| {
            wgpu::BindingResource::Buffer(wgpu::BufferBinding {
                buffer,
                offset: 0,
                size: None,
            })
        };
        let bg = device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("batched shadow bind group"),
            layout: &p.bgl,
            entries: &[
                wgpu::BindGroupEntry {
                    binding: 1,
                    resource: whole(&self.draw_buf),
                },
                wgpu::BindGroupEntry {
                    binding: 2,
                    resource: whole(instances),
                },
                wgpu::BindGroupEntry {
                    binding: 3,
                    resource: whole(clears),
                },
            ],
        });
        let mut pass = begin(encoder, "shadow pass (batched)", atlas, keep, timestamps);
        pass.set_viewport(0.0, 0.0, atlas_size as f32, atlas_size as f32, 0.0, 1.0);
        pass.set_bind_group(0, &bg, &[]);
        if keep && !b.clears.is_empty() {
            pass.set_pipeline(&p.clear);
            pass.draw(0..6, 0..b.clears.len() as u32);
        }
        pass.set_pipeline(&p.pipeline);
        if let Some(surface) = &scene.surface {
            pass.set_vertex_buffer(1, surface.buffer.slice(..));
            pass.set_bind_group(1, &surface.bind_group, &[]);
        }
        pass.set_vertex_buffer(0, scene.vertices.slice(..));
        pass.set_index_buffer(scene.indices.slice(..), wgpu::IndexFormat::Uint32);
        let mut masked_bound = false;
        let mut draws = 0;
        for (range, masked, instances) in &b.runs {
            let masked = *masked && scene.surface.is_some();
            if masked != masked_bound {
                pass.set_pipeline(if masked { &p.masked } else { &p.pipeline });
                masked_bound = masked;
            }
            pass.draw_indexed(range.clone(), 0, instances.clone());
            draws += 1;
        }
        draws
    }
}

#[cfg(test)]
mod tests {
    use super::batch;
    use crate::math::Aabb;
    use crate::scene::Object;

    fn object(first_index: u32, index_count: u32, masked: bool) -> Object {
        Object {
            first_index,
            index_count,
            bounds: Aabb {
                min: glam::DVec3::ZERO,
                max: glam::DVec3::ONE,
            },
            masked,
        }
    }

    /// Each object drawn once with an instance per draw it is culled to, in draw order;
    /// neighbours in the index buffer with the same draws and masking one run; a draw kept
    /// from an earlier frame (not drawn) and an object no draw holds left out.
    #[test]
    fn a_batch_draws_each_object_once_into_the_draws_that_hold_it() {
        let objects = [
            object(0, 3, false),
            object(3, 6, false),
            object(9, 3, false),
            object(12, 3, true),
            object(15, 3, false),
            object(18, 3, false),
        ];
        // Draws 0 and 2 hold objects 0, 1 (same draws: one run); 2 also holds 2 and 3 (3 is
        // masked: a run of its own); draw 1 is kept (not drawn); nothing holds 4; 5 is in 3.
        let casters = vec![vec![0, 1], vec![0, 1, 2, 4], vec![0, 1, 2, 3], vec![5]];
        let b = batch(&objects, &casters, &[true, false, true, true]);
        assert_eq!(
            b.runs,
            vec![
                (0..9, false, 0..2),
                (9..12, false, 2..3),
                (12..15, true, 3..4),
                (18..21, false, 4..5),
            ]
        );
        assert_eq!(b.instances, vec![0, 2, 2, 2, 3]);
        assert!(b.clears.is_empty());
    }
}
