//! The main pass (`wgsl/main.wgsl`): the scene drawn with the shadow lookup, or a debug view,
//! into the target (and the measurement target where the frame is measured), or the atlas view
//! in its place. View, PCF and shadows are pipeline constants, so what is off costs nothing;
//! the pipelines are made on first use and kept, keyed by [`MainKey`].

use std::collections::HashMap;

use super::atlas_view::AtlasView;
use super::culling;
use super::error;
use super::gpu_scene::GpuScene;
use super::pipelines::{DEPTH_FORMAT, depth_test};
use super::timestamps::Timestamps;
use super::uniforms::FrameBuffers;
use crate::scene::{Surface, Vertex};

/// The main pass's pipeline variants: its pipeline constants and whether it writes the
/// measurement target.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub(super) struct MainKey {
    /// `VIEW` ([`super::ViewMode`]'s shader index).
    pub view: u32,
    /// `PCF_RADIUS`.
    pub pcf: i32,
    /// `SHADOWS`.
    pub shadows: bool,
    /// The `fs_measure` entry point with the measurement target.
    pub measure: bool,
    /// The vertex streams and material group the pipeline reads.
    pub stream: Stream,
}

/// What the main pass reads of a scene beyond its vertices.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub(super) enum Stream {
    /// Vertices only (`vs_main`): a scene without materials.
    Plain,
    /// With the surfaces and materials (`vs_surface`), no alpha test.
    Textured,
    /// Textured, with the alpha test (`ALPHA_TEST`): masked objects only.
    Masked,
}

/// What the main pass draws.
pub(super) enum MainDraw<'a> {
    /// The scene's `visible` objects with `pipeline`.
    Scene {
        pipeline: &'a wgpu::RenderPipeline,
        /// The pipeline of masked objects, where the scene has any.
        masked: Option<&'a wgpu::RenderPipeline>,
        visible: &'a [usize],
    },
    /// The atlas view instead (its own pipeline, no depth).
    Atlas(&'a AtlasView),
}

/// The views the main pass writes.
pub(super) struct MainTargets<'a> {
    pub color: &'a wgpu::TextureView,
    pub depth: &'a wgpu::TextureView,
    /// The measurement target, in measured frames.
    pub measure: Option<&'a wgpu::TextureView>,
    /// Whether the depth is kept for the compute passes that read it.
    pub keep_depth: bool,
}

/// The main pass's shader, layouts, comparison sampler and pipelines.
pub(super) struct MainPass {
    module: wgpu::ShaderModule,
    layout: wgpu::PipelineLayout,
    /// The layout with the material group, for the textured streams.
    layout_textured: wgpu::PipelineLayout,
    bgl: wgpu::BindGroupLayout,
    color_format: wgpu::TextureFormat,
    pipelines: HashMap<MainKey, wgpu::RenderPipeline>,
    /// The shadow lookup's sampler (linear, comparison).
    pub(super) compare_sampler: wgpu::Sampler,
}

impl MainPass {
    pub(super) fn new(
        device: &wgpu::Device,
        module: wgpu::ShaderModule,
        layout: wgpu::PipelineLayout,
        bgl: wgpu::BindGroupLayout,
        color_format: wgpu::TextureFormat,
    ) -> Self {
        let compare_sampler = device.create_sampler(&wgpu::SamplerDescriptor {
            label: Some("shadow comparison sampler"),
            mag_filter: wgpu::FilterMode::Linear,
            min_filter: wgpu::FilterMode::Linear,
            compare: Some(wgpu::CompareFunction::LessEqual),
            ..Default::default()
        });
        let layout_textured = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
            label: Some("textured main pipeline layout"),
            bind_group_layouts: &[Some(&bgl), Some(&super::pipelines::material_layout(device))],
            immediate_size: 0,
        });
        Self {
            module,
            layout,
            layout_textured,
            bgl,
            color_format,
            pipelines: HashMap::new(),
            compare_sampler,
        }
    }

    /// The pipeline of `key`, made on first use.
    pub(super) fn pipeline(
        &mut self,
        device: &wgpu::Device,
        key: MainKey,
    ) -> &wgpu::RenderPipeline {
        let format = self.color_format;
        let module = &self.module;
        let MainKey {
            view,
            pcf,
            shadows,
            measure,
            stream,
        } = key;
        let textured = stream != Stream::Plain;
        let layout = if textured {
            &self.layout_textured
        } else {
            &self.layout
        };
        self.pipelines.entry(key).or_insert_with(|| {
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
                ("ALPHA_TEST", if stream == Stream::Masked { 1.0 } else { 0.0 }),
            ];
            let vertices = wgpu::VertexBufferLayout {
                array_stride: std::mem::size_of::<Vertex>() as u64,
                step_mode: wgpu::VertexStepMode::Vertex,
                attributes: &wgpu::vertex_attr_array![0 => Float32x3, 1 => Float32x3, 2 => Float32x3],
            };
            let surfaces = wgpu::VertexBufferLayout {
                array_stride: std::mem::size_of::<Surface>() as u64,
                step_mode: wgpu::VertexStepMode::Vertex,
                attributes: &wgpu::vertex_attr_array![3 => Float32x2, 4 => Uint32],
            };
            let streams = [Some(vertices), Some(surfaces)];
            let fragment_entry = match (measure, textured) {
                (false, false) => "fs_main",
                (true, false) => "fs_measure",
                (false, true) => "fs_surface",
                (true, true) => "fs_measure_surface",
            };
            device.create_render_pipeline(&wgpu::RenderPipelineDescriptor {
                label: Some("main pipeline"),
                layout: Some(layout),
                vertex: wgpu::VertexState {
                    module,
                    entry_point: Some(if textured { "vs_surface" } else { "vs_main" }),
                    compilation_options: Default::default(),
                    buffers: if textured { &streams } else { &streams[..1] },
                },
                primitive: wgpu::PrimitiveState {
                    cull_mode: None,
                    ..Default::default()
                },
                depth_stencil: Some(depth_test(DEPTH_FORMAT)),
                multisample: wgpu::MultisampleState::default(),
                fragment: Some(wgpu::FragmentState {
                    module,
                    entry_point: Some(fragment_entry),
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

    /// Encodes the pass: `draw` into `targets`, the atlas read through `atlas`. Returns the
    /// scene's draw calls (0 for the atlas view).
    #[allow(clippy::too_many_arguments)]
    pub(super) fn encode(
        &self,
        device: &wgpu::Device,
        encoder: &mut wgpu::CommandEncoder,
        targets: &MainTargets,
        buffers: &FrameBuffers,
        atlas: &wgpu::TextureView,
        scene: &GpuScene,
        draw: MainDraw,
        timestamps: Option<&Timestamps>,
    ) -> u32 {
        let color = Some(wgpu::RenderPassColorAttachment {
            view: targets.color,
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
        let measured = targets.measure.map(|view| wgpu::RenderPassColorAttachment {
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
        let scene_pass = matches!(draw, MainDraw::Scene { .. });
        let mut pass = encoder.begin_render_pass(&wgpu::RenderPassDescriptor {
            label: Some("main pass"),
            color_attachments: attachments,
            depth_stencil_attachment: scene_pass.then_some(
                wgpu::RenderPassDepthStencilAttachment {
                    view: targets.depth,
                    depth_ops: Some(wgpu::Operations {
                        load: wgpu::LoadOp::Clear(1.0),
                        store: if targets.keep_depth {
                            wgpu::StoreOp::Store
                        } else {
                            wgpu::StoreOp::Discard
                        },
                    }),
                    stencil_ops: None,
                },
            ),
            timestamp_writes: timestamps.map(|t| t.render_writes(Timestamps::MAIN)),
            occlusion_query_set: None,
            multiview_mask: None,
        });
        match draw {
            MainDraw::Scene {
                pipeline,
                masked,
                visible,
            } => {
                let main_bg = buffers.bind_group(
                    device,
                    "main bind group",
                    &self.bgl,
                    atlas,
                    &self.compare_sampler,
                    true,
                );
                pass.set_pipeline(pipeline);
                pass.set_bind_group(0, &main_bg, &[]);
                pass.set_vertex_buffer(0, scene.vertices.slice(..));
                if let Some(surface) = &scene.surface {
                    pass.set_vertex_buffer(1, surface.buffer.slice(..));
                    pass.set_bind_group(1, &surface.bind_group, &[]);
                }
                pass.set_index_buffer(scene.indices.slice(..), wgpu::IndexFormat::Uint32);
                let runs = culling::draw_runs(&scene.objects, visible);
                let mut masked_bound = false;
                for (range, run_masked) in &runs {
                    let wanted = masked.filter(|_| *run_masked);
                    if wanted.is_some() != masked_bound {
                        pass.set_pipeline(wanted.unwrap_or(pipeline));
                        masked_bound = wanted.is_some();
                    }
                    pass.draw_indexed(range.clone(), 0, 0..1);
                }
                runs.len() as u32
            }
            MainDraw::Atlas(view) => {
                view.draw_in(device, &mut pass, buffers, atlas);
                0
            }
        }
    }
}
