//! A scene's vertices and indices on the GPU: one vertex and one index buffer shared by every
//! pass and subdivision, drawn by the objects' index ranges.

use wgpu::util::DeviceExt;

use crate::scene::{Object, Scene};

/// A scene uploaded to the GPU.
pub struct GpuScene {
    pub(super) vertices: wgpu::Buffer,
    pub(super) indices: wgpu::Buffer,
    /// The scene's objects (index ranges and bounds), for culling.
    pub objects: Vec<Object>,
}

impl GpuScene {
    /// Uploads vertices and indices; refuses, with a one-line error, a scene whose buffers
    /// are larger than the device allows (`max_buffer_size`), instead of the device's
    /// validation error.
    pub fn new(device: &wgpu::Device, scene: &Scene) -> Result<Self, String> {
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
        Ok(Self {
            vertices,
            indices,
            objects: scene.objects.clone(),
        })
    }

    /// Bytes of GPU memory the scene holds (its two buffers).
    pub fn gpu_bytes(&self) -> u64 {
        self.vertices.size() + self.indices.size()
    }
}
