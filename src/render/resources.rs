//! Small constructors of GPU resources the passes share, and the count of the buffers and
//! textures created (a frame in steady state creates none: tested in `tests/all/scale.rs`).

use std::cell::Cell;

thread_local! {
    static CREATED: Cell<u64> = const { Cell::new(0) };
}

/// Counts `n` GPU buffers or textures created on this thread. Every creation in `render` goes
/// through here (the constructors below call it).
pub(crate) fn count_created(n: u64) {
    CREATED.with(|c| c.set(c.get() + n));
}

/// The GPU buffers and textures `render` has created on this thread so far (per thread: each
/// test counts its own).
pub fn created() -> u64 {
    CREATED.with(Cell::get)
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
    count_created(1);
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

/// A buffer of `size` bytes for `usage`, not mapped at creation.
pub fn buffer(
    device: &wgpu::Device,
    label: &str,
    size: u64,
    usage: wgpu::BufferUsages,
) -> wgpu::Buffer {
    count_created(1);
    device.create_buffer(&wgpu::BufferDescriptor {
        label: Some(label),
        size,
        usage,
        mapped_at_creation: false,
    })
}

/// A render pipeline that draws one full-screen triangle (no vertex buffer, no depth) into a
/// target of `format`: entry points `vs` and `fs` of `module`, the fragment stage with the
/// pipeline constants `constants`.
#[allow(clippy::too_many_arguments)]
pub(crate) fn fullscreen_pipeline(
    device: &wgpu::Device,
    label: &str,
    layout: &wgpu::PipelineLayout,
    module: &wgpu::ShaderModule,
    vs: &str,
    fs: &str,
    constants: &[(&str, f64)],
    format: wgpu::TextureFormat,
) -> wgpu::RenderPipeline {
    device.create_render_pipeline(&wgpu::RenderPipelineDescriptor {
        label: Some(label),
        layout: Some(layout),
        vertex: wgpu::VertexState {
            module,
            entry_point: Some(vs),
            compilation_options: Default::default(),
            buffers: &[],
        },
        primitive: wgpu::PrimitiveState::default(),
        depth_stencil: None,
        multisample: wgpu::MultisampleState::default(),
        fragment: Some(wgpu::FragmentState {
            module,
            entry_point: Some(fs),
            compilation_options: wgpu::PipelineCompilationOptions {
                constants,
                ..Default::default()
            },
            targets: &[Some(format.into())],
        }),
        multiview_mask: None,
        cache: None,
    })
}

/// Bytes a texture holds (its one mip level; 4 a texel where the format has no fixed size).
pub fn texture_bytes(t: &wgpu::Texture) -> u64 {
    let s = t.size();
    let texel = t.format().block_copy_size(None).unwrap_or(4);
    u64::from(s.width) * u64::from(s.height) * u64::from(s.depth_or_array_layers) * u64::from(texel)
}
