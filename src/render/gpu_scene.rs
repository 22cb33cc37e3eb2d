//! A scene's vertices and indices on the GPU: one vertex and one index buffer shared by every
//! pass and subdivision, drawn by the objects' index ranges; and, only for a scene with
//! [`Scene::materials`], its surfaces (a second vertex stream), texture array and material
//! table ([`crate::scene::material`]).

use wgpu::util::DeviceExt;

use crate::scene::material::MAX_MATERIALS;
use crate::scene::{Materials, Object, Scene};

/// A scene uploaded to the GPU.
pub struct GpuScene {
    pub(super) vertices: wgpu::Buffer,
    pub(super) indices: wgpu::Buffer,
    /// The scene's objects (index ranges and bounds), for culling.
    pub objects: Vec<Object>,
    /// The objects cut into clusters of a few triangles ([`crate::scene::clusters`]): the
    /// casters a paged frame drawn batched culls to its pages.
    pub clusters: Vec<Object>,
    /// Textures and materials, where the scene has them.
    pub(super) surface: Option<SurfaceGpu>,
    /// This upload's number, unique in the process (cached pages are of one scene).
    pub(super) generation: u64,
}

/// A scene's surfaces on the GPU: what the textured and masked pipelines read.
pub(super) struct SurfaceGpu {
    /// [`crate::scene::Surface`] per vertex (vertex buffer slot 1).
    pub(super) buffer: wgpu::Buffer,
    /// The material table, texture array and sampler ([`super::pipelines::material_layout`]).
    pub(super) bind_group: wgpu::BindGroup,
    /// Whether any object is alpha-masked (the main pass then needs its masked pipeline).
    pub(super) any_masked: bool,
    bytes: u64,
}

impl GpuScene {
    /// Uploads vertices and indices; refuses, with a one-line error, a scene whose buffers
    /// are larger than the device allows (`max_buffer_size`), instead of the device's
    /// validation error.
    pub fn new(device: &wgpu::Device, queue: &wgpu::Queue, scene: &Scene) -> Result<Self, String> {
        let vertex_bytes = std::mem::size_of_val(&scene.vertices[..]) as u64;
        let index_bytes = std::mem::size_of_val(&scene.indices[..]) as u64;
        let max = device.limits().max_buffer_size;
        if vertex_bytes.max(index_bytes) > max {
            return Err(format!(
                "the scene ({} triangles) needs a {} MB vertex buffer; this device allows {} MB: \
                 lower the detail",
                scene.triangle_count(),
                vertex_bytes.max(index_bytes) >> 20,
                max >> 20
            ));
        }
        let vertices = device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
            label: Some("scene vertices"),
            contents: bytemuck::cast_slice(&scene.vertices),
            usage: wgpu::BufferUsages::VERTEX,
        });
        let indices = device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
            label: Some("scene indices"),
            contents: bytemuck::cast_slice(&scene.indices),
            usage: wgpu::BufferUsages::INDEX,
        });
        super::resources::count_created(2);
        let surface = match &scene.materials {
            Some(m) if scene.surfaces.len() == scene.vertices.len() => {
                let mut s = SurfaceGpu::new(device, queue, &scene.surfaces, m)?;
                s.any_masked = scene.objects.iter().any(|o| o.masked);
                Some(s)
            }
            _ => None,
        };
        static UPLOADS: std::sync::atomic::AtomicU64 = std::sync::atomic::AtomicU64::new(0);
        Ok(Self {
            vertices,
            indices,
            objects: scene.objects.clone(),
            clusters: crate::scene::clusters::shadow_clusters(scene),
            surface,
            generation: UPLOADS.fetch_add(1, std::sync::atomic::Ordering::Relaxed),
        })
    }

    /// Bytes of GPU memory the scene holds (its buffers and textures).
    pub fn gpu_bytes(&self) -> u64 {
        self.vertices.size() + self.indices.size() + self.surface.as_ref().map_or(0, |s| s.bytes)
    }

    /// Whether the scene is drawn with its textures and materials.
    pub fn textured(&self) -> bool {
        self.surface.is_some()
    }
}

impl SurfaceGpu {
    fn new(
        device: &wgpu::Device,
        queue: &wgpu::Queue,
        surfaces: &[crate::scene::Surface],
        m: &Materials,
    ) -> Result<Self, String> {
        let limits = device.limits();
        if m.layer_size > limits.max_texture_dimension_2d
            || m.layers.len() as u32 > limits.max_texture_array_layers
        {
            return Err(format!(
                "the model's {} textures of {} texels do not fit this device",
                m.layers.len() - 1,
                m.layer_size
            ));
        }
        let buffer = device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
            label: Some("scene surfaces"),
            contents: bytemuck::cast_slice(surfaces),
            usage: wgpu::BufferUsages::VERTEX,
        });
        let mut table = vec![[0f32; 4]; MAX_MATERIALS];
        for (slot, material) in table.iter_mut().zip(&m.materials) {
            *slot = material.packed();
        }
        let materials = device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
            label: Some("scene materials"),
            contents: bytemuck::cast_slice(&table),
            usage: wgpu::BufferUsages::UNIFORM,
        });
        let data: Vec<u8> = m.layers.iter().flatten().flatten().copied().collect();
        let texture = device.create_texture_with_data(
            queue,
            &wgpu::TextureDescriptor {
                label: Some("scene base colour textures"),
                size: wgpu::Extent3d {
                    width: m.layer_size,
                    height: m.layer_size,
                    depth_or_array_layers: m.layers.len() as u32,
                },
                mip_level_count: m.mip_levels(),
                sample_count: 1,
                dimension: wgpu::TextureDimension::D2,
                format: wgpu::TextureFormat::Rgba8UnormSrgb,
                usage: wgpu::TextureUsages::TEXTURE_BINDING,
                view_formats: &[],
            },
            wgpu::util::TextureDataOrder::LayerMajor,
            &data,
        );
        let view = texture.create_view(&wgpu::TextureViewDescriptor {
            dimension: Some(wgpu::TextureViewDimension::D2Array),
            ..Default::default()
        });
        let sampler = device.create_sampler(&wgpu::SamplerDescriptor {
            label: Some("base colour sampler"),
            address_mode_u: wgpu::AddressMode::Repeat,
            address_mode_v: wgpu::AddressMode::Repeat,
            mag_filter: wgpu::FilterMode::Linear,
            min_filter: wgpu::FilterMode::Linear,
            mipmap_filter: wgpu::MipmapFilterMode::Linear,
            ..Default::default()
        });
        let bind_group = device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("material bind group"),
            layout: &super::pipelines::material_layout(device),
            entries: &[
                wgpu::BindGroupEntry {
                    binding: 0,
                    resource: materials.as_entire_binding(),
                },
                wgpu::BindGroupEntry {
                    binding: 1,
                    resource: wgpu::BindingResource::TextureView(&view),
                },
                wgpu::BindGroupEntry {
                    binding: 2,
                    resource: wgpu::BindingResource::Sampler(&sampler),
                },
            ],
        });
        super::resources::count_created(3);
        Ok(Self {
            bytes: buffer.size() + materials.size() + data.len() as u64,
            buffer,
            bind_group,
            any_masked: false,
        })
    }
}
