//! The renderer's fixed pipelines and their bind group layouts: the shadow pass, the atlas
//! view, and the main pass's module and layout (its variants are made on demand, see
//! `Renderer::main_pipeline`).

use super::gpu::{FrameUniform, MAX_SUBDIVISIONS, ShadowDrawUniform, SubdivisionUniform};
use super::shaders;
use crate::scene::{Surface, Vertex};

/// Format of the shadow atlas (`Renderer::ATLAS_FORMAT`).
pub(crate) const ATLAS_FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::Depth32Float;
/// Format of the main pass's depth buffer (`Renderer::DEPTH_FORMAT`).
pub(crate) const DEPTH_FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::Depth32Float;

/// Depth written and tested (nearer passes) in `format`, no stencil, no bias: the shadow and
/// main passes' depth state.
pub(crate) fn depth_test(format: wgpu::TextureFormat) -> wgpu::DepthStencilState {
    wgpu::DepthStencilState {
        format,
        depth_write_enabled: Some(true),
        depth_compare: Some(wgpu::CompareFunction::Less),
        stencil: wgpu::StencilState::default(),
        bias: wgpu::DepthBiasState::default(),
    }
}

/// The material table, base colour texture array and its sampler (group 1 of the textured
/// main pipelines and the masked shadow pipeline; [`super::gpu_scene`] makes the bind group).
/// Identical layouts are compatible, so each user makes its own.
pub(crate) fn material_layout(device: &wgpu::Device) -> wgpu::BindGroupLayout {
    device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
        label: Some("material bind group layout"),
        entries: &[
            wgpu::BindGroupLayoutEntry {
                binding: 0,
                visibility: wgpu::ShaderStages::FRAGMENT,
                ty: wgpu::BindingType::Buffer {
                    ty: wgpu::BufferBindingType::Uniform,
                    has_dynamic_offset: false,
                    min_binding_size: wgpu::BufferSize::new(
                        (16 * crate::scene::material::MAX_MATERIALS) as u64,
                    ),
                },
                count: None,
            },
            wgpu::BindGroupLayoutEntry {
                binding: 1,
                visibility: wgpu::ShaderStages::FRAGMENT,
                ty: wgpu::BindingType::Texture {
                    sample_type: wgpu::TextureSampleType::Float { filterable: true },
                    view_dimension: wgpu::TextureViewDimension::D2Array,
                    multisampled: false,
                },
                count: None,
            },
            wgpu::BindGroupLayoutEntry {
                binding: 2,
                visibility: wgpu::ShaderStages::FRAGMENT,
                ty: wgpu::BindingType::Sampler(wgpu::SamplerBindingType::Filtering),
                count: None,
            },
        ],
    })
}

/// The bind group layouts: main pass, atlas view, shadow pass.
pub(crate) struct Layouts {
    pub main: wgpu::BindGroupLayout,
    pub atlas: wgpu::BindGroupLayout,
    pub shadow: wgpu::BindGroupLayout,
}

impl Layouts {
    pub(crate) fn new(device: &wgpu::Device) -> Self {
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
                // The page table (`wgsl/pages.wgsl`).
                wgpu::BindGroupLayoutEntry {
                    binding: 4,
                    visibility: wgpu::ShaderStages::FRAGMENT,
                    ty: wgpu::BindingType::Texture {
                        sample_type: wgpu::TextureSampleType::Float { filterable: false },
                        view_dimension: wgpu::TextureViewDimension::D2,
                        multisampled: false,
                    },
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
        Self {
            main: main_bgl,
            atlas: atlas_bgl,
            shadow: shadow_bgl,
        }
    }
}

/// The pipelines made once.
pub(crate) struct Fixed {
    pub shadow: wgpu::RenderPipeline,
    /// The shadow pass for alpha-masked casters (`vs_shadow_masked`, the material group).
    pub shadow_masked: wgpu::RenderPipeline,
    /// A rectangle of the atlas cleared to the far depth under its scissor (`vs_clear`: cached
    /// pages keep the rest of the atlas).
    pub shadow_clear: wgpu::RenderPipeline,
    /// A paged plan's batched shadow pass, where the device has clip distances.
    pub shadow_pages: Option<PagedShadow>,
    pub atlas: wgpu::RenderPipeline,
    pub main_module: wgpu::ShaderModule,
    pub main_layout: wgpu::PipelineLayout,
}

impl Fixed {
    pub(crate) fn new(
        device: &wgpu::Device,
        layouts: &Layouts,
        color_format: wgpu::TextureFormat,
    ) -> Self {
        let (main_bgl, atlas_bgl, shadow_bgl) = (&layouts.main, &layouts.atlas, &layouts.shadow);
        let encode_srgb = if color_format.is_srgb() { 0.0 } else { 1.0 };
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
        let shadow_layout = layout("shadow pipeline layout", shadow_bgl);
        let main_layout = layout("main pipeline layout", main_bgl);
        let atlas_layout = layout("atlas view pipeline layout", atlas_bgl);

        let material_bgl = material_layout(device);
        let masked_layout = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
            label: Some("masked shadow pipeline layout"),
            bind_group_layouts: &[Some(shadow_bgl), Some(&material_bgl)],
            immediate_size: 0,
        });
        let (shadow, shadow_masked) = caster_pipelines(
            device,
            &shadow_module,
            (&shadow_layout, &masked_layout),
            [
                ("vs_shadow", "fs_shadow"),
                ("vs_shadow_masked", "fs_shadow_masked"),
            ],
        );
        let shadow_clear = clear_pipeline(
            device,
            (&shadow_module, "vs_clear", "fs_clear"),
            &shadow_layout,
        );
        let shadow_pages = device
            .features()
            .contains(wgpu::Features::CLIP_DISTANCES)
            .then(|| PagedShadow::new(device, &material_bgl));
        let atlas_pipeline = super::resources::fullscreen_pipeline(
            device,
            "atlas view pipeline",
            &atlas_layout,
            &atlas_module,
            "vs_atlas",
            "fs_atlas",
            &[("ENCODE_SRGB", encode_srgb)],
            color_format,
        );
        Self {
            shadow,
            shadow_masked,
            shadow_clear,
            shadow_pages,
            atlas: atlas_pipeline,
            main_module,
            main_layout,
        }
    }
}

/// The shadow pass's clear of rectangles (entry points `vs`, `fs` of `module`): the far depth
/// written whatever is there, under a scissor (`vs_clear`: a triangle over the whole atlas) or
/// over each instance's rectangle (`vs_clear_paged`).
fn clear_pipeline(
    device: &wgpu::Device,
    (module, vs, fs): (&wgpu::ShaderModule, &str, &str),
    layout: &wgpu::PipelineLayout,
) -> wgpu::RenderPipeline {
    depth_only(
        device,
        (module, layout),
        (vs, fs),
        &[],
        wgpu::CompareFunction::Always,
    )
}

/// A pipeline of `module`'s entry points `vs`, `fs` that only writes depth into the atlas,
/// tested by `compare`, no face culled (a caster's back faces cast too).
fn depth_only(
    device: &wgpu::Device,
    (module, layout): (&wgpu::ShaderModule, &wgpu::PipelineLayout),
    (vs, fs): (&str, &str),
    buffers: &[Option<wgpu::VertexBufferLayout>],
    compare: wgpu::CompareFunction,
) -> wgpu::RenderPipeline {
    device.create_render_pipeline(&wgpu::RenderPipelineDescriptor {
        label: Some(vs),
        layout: Some(layout),
        vertex: wgpu::VertexState {
            module,
            entry_point: Some(vs),
            compilation_options: Default::default(),
            buffers,
        },
        primitive: wgpu::PrimitiveState {
            cull_mode: None,
            ..Default::default()
        },
        depth_stencil: Some(wgpu::DepthStencilState {
            depth_compare: Some(compare),
            ..depth_test(ATLAS_FORMAT)
        }),
        multisample: wgpu::MultisampleState::default(),
        fragment: Some(wgpu::FragmentState {
            module,
            entry_point: Some(fs),
            compilation_options: Default::default(),
            targets: &[],
        }),
        multiview_mask: None,
        cache: None,
    })
}

/// A paged plan's shadow pass batched (`wgsl/shadow_pages.wgsl`): an instanced draw per run of
/// casters, each instance a page, clipped to it by clip distances; the clears instanced too.
pub(crate) struct PagedShadow {
    pub pipeline: wgpu::RenderPipeline,
    pub masked: wgpu::RenderPipeline,
    pub clear: wgpu::RenderPipeline,
    /// The draws (the shadow uniforms' buffer as storage), each instance's draw and the
    /// clears' rectangles.
    pub bgl: wgpu::BindGroupLayout,
}

impl PagedShadow {
    fn new(device: &wgpu::Device, material_bgl: &wgpu::BindGroupLayout) -> Self {
        let storage = |binding| wgpu::BindGroupLayoutEntry {
            binding,
            visibility: wgpu::ShaderStages::VERTEX,
            ty: wgpu::BindingType::Buffer {
                ty: wgpu::BufferBindingType::Storage { read_only: true },
                has_dynamic_offset: false,
                min_binding_size: None,
            },
            count: None,
        };
        let bgl = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("batched shadow bind group layout"),
            entries: &[storage(1), storage(2), storage(3)],
        });
        let module = device.create_shader_module(wgpu::ShaderModuleDescriptor {
            label: Some("batched shadow shader"),
            source: wgpu::ShaderSource::Wgsl(shaders::shadow_pages().into()),
        });
        let layout = |label, groups: &[Option<&wgpu::BindGroupLayout>]| {
            device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
                label: Some(label),
                bind_group_layouts: groups,
                immediate_size: 0,
            })
        };
        let plain = layout("batched shadow pipeline layout", &[Some(&bgl)]);
        let masked_layout = layout(
            "batched masked shadow pipeline layout",
            &[Some(&bgl), Some(material_bgl)],
        );
        let (pipeline, masked) = caster_pipelines(
            device,
            &module,
            (&plain, &masked_layout),
            [
                ("vs_shadow_paged", "fs_shadow_paged"),
                ("vs_shadow_masked_paged", "fs_shadow_masked_paged"),
            ],
        );
        Self {
            pipeline,
            masked,
            clear: clear_pipeline(
                device,
                (&module, "vs_clear_paged", "fs_clear_paged"),
                &plain,
            ),
            bgl,
        }
    }
}

/// The shadow pass's caster pipelines of `module`: the plain one (positions only, `entries[0]`,
/// `layouts.0`) and the alpha-masked one (with the surface stream, `entries[1]`, `layouts.1`):
/// depth written and tested (nearer passes).
fn caster_pipelines(
    device: &wgpu::Device,
    module: &wgpu::ShaderModule,
    layouts: (&wgpu::PipelineLayout, &wgpu::PipelineLayout),
    entries: [(&str, &str); 2],
) -> (wgpu::RenderPipeline, wgpu::RenderPipeline) {
    let position_only = wgpu::VertexBufferLayout {
        array_stride: std::mem::size_of::<Vertex>() as u64,
        step_mode: wgpu::VertexStepMode::Vertex,
        attributes: &wgpu::vertex_attr_array![0 => Float32x3],
    };
    let surface = wgpu::VertexBufferLayout {
        array_stride: std::mem::size_of::<Surface>() as u64,
        step_mode: wgpu::VertexStepMode::Vertex,
        attributes: &wgpu::vertex_attr_array![1 => Float32x2, 2 => Uint32],
    };
    let pipeline = |layout, entry, buffers: &[Option<wgpu::VertexBufferLayout>]| {
        depth_only(
            device,
            (module, layout),
            entry,
            buffers,
            wgpu::CompareFunction::Less,
        )
    };
    (
        pipeline(layouts.0, entries[0], &[Some(position_only.clone())]),
        pipeline(layouts.1, entries[1], &[Some(position_only), Some(surface)]),
    )
}
