//! The visible depth range: the smallest and largest view depth of the pixels the main pass
//! drew, reduced on the GPU from its depth buffer (8 bytes read back), for
//! [`crate::math::build_plan_visible`]. Needs compute shaders, so not on WebGL2.

use super::readback::Readback;

/// Side of the reduction's workgroup. Must match `cs_depth_range`'s `@workgroup_size` (checked
/// by `tests/all/shaders.rs` through naga).
pub const WORKGROUP: u32 = 8;

/// The reduction and its readback.
pub struct DepthRange {
    pipeline: wgpu::ComputePipeline,
    bgl: wgpu::BindGroupLayout,
    range: wgpu::Buffer,
    readback: Readback,
    /// Near and far of the projection whose depths are in the readback.
    copied_projection: (f64, f64),
    /// Browser path: the range read at an earlier frame.
    pub last: Option<(f64, f64)>,
}

/// View depth of a `[0, 1]` depth-buffer value of the renderer's projection (D3D-style depth,
/// `d = f (z - n) / (z (f - n))`), inverted: `z = n f / (f - d (f - n))`.
pub fn view_depth(d: f64, near: f64, far: f64) -> f64 {
    near * far / (far - d * (far - near))
}

/// The range from the two words the shader leaves: `None` when no pixel was drawn.
pub fn from_words(words: [u32; 2], near: f64, far: f64) -> Option<(f64, f64)> {
    if words[0] > words[1] {
        return None;
    }
    let lo = f64::from(f32::from_bits(words[0]));
    let hi = f64::from(f32::from_bits(words[1]));
    let range = (view_depth(lo, near, far), view_depth(hi, near, far));
    (range.0.is_finite() && range.1.is_finite() && range.0 > 0.0).then_some(range)
}

impl DepthRange {
    /// Bytes of GPU memory it holds.
    pub fn gpu_bytes(&self) -> u64 {
        self.range.size() + self.readback.buffer.size()
    }

    /// Creates the pipeline and buffers.
    pub fn new(device: &wgpu::Device) -> Self {
        let (pipeline, bgl) = super::resources::compute_pipeline(
            device,
            "depth range",
            super::shaders::depth_range(),
            "cs_depth_range",
            wgpu::TextureSampleType::Depth,
            1,
        );
        let range = super::resources::buffer(
            device,
            "depth range",
            8,
            wgpu::BufferUsages::STORAGE
                | wgpu::BufferUsages::COPY_SRC
                | wgpu::BufferUsages::COPY_DST,
        );
        Self {
            pipeline,
            bgl,
            range,
            readback: Readback::new(device, "depth range readback", 8),
            copied_projection: (1.0, 2.0),
            last: None,
        }
    }

    /// Encodes the reduction of `depth` (a frame of `size` pixels drawn with the projection
    /// `near`, `far`) and, when the readback is free, the copy into it. Returns whether it copied.
    #[allow(clippy::too_many_arguments)]
    pub fn encode(
        &mut self,
        device: &wgpu::Device,
        queue: &wgpu::Queue,
        encoder: &mut wgpu::CommandEncoder,
        depth: &wgpu::TextureView,
        size: (u32, u32),
        near: f64,
        far: f64,
    ) -> bool {
        queue.write_buffer(&self.range, 0, bytemuck::cast_slice(&[u32::MAX, 0u32]));
        let bg = device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("depth range bind group"),
            layout: &self.bgl,
            entries: &[
                wgpu::BindGroupEntry {
                    binding: 0,
                    resource: wgpu::BindingResource::TextureView(depth),
                },
                wgpu::BindGroupEntry {
                    binding: 1,
                    resource: self.range.as_entire_binding(),
                },
            ],
        });
        {
            let mut pass = encoder.begin_compute_pass(&wgpu::ComputePassDescriptor {
                label: Some("depth range pass"),
                timestamp_writes: None,
            });
            pass.set_pipeline(&self.pipeline);
            pass.set_bind_group(0, &bg, &[]);
            pass.dispatch_workgroups(size.0.div_ceil(WORKGROUP), size.1.div_ceil(WORKGROUP), 1);
        }
        if !self.readback.is_idle() {
            return false;
        }
        encoder.copy_buffer_to_buffer(&self.range, 0, &self.readback.buffer, 0, 8);
        self.copied_projection = (near, far);
        true
    }

    /// Browser path: starts mapping the readback after the submit that copied into it.
    pub fn begin_map(&self) {
        self.readback.begin_map();
    }

    /// Browser path: reads a mapped readback into [`DepthRange::last`].
    pub fn collect(&mut self) {
        let (near, far) = self.copied_projection;
        if let Some(r) = self.readback.take(words) {
            self.last = r.and_then(|w| from_words(w, near, far));
        }
    }

    /// Reads the range of the last frame, blocking.
    #[cfg(not(target_arch = "wasm32"))]
    pub fn read(&self, device: &wgpu::Device) -> Option<(f64, f64)> {
        let (near, far) = self.copied_projection;
        self.readback
            .read_blocking(device, words)
            .flatten()
            .and_then(|w| from_words(w, near, far))
    }
}

fn words(bytes: &[u8]) -> Option<[u32; 2]> {
    let w: &[u32] = bytemuck::try_cast_slice(bytes.get(..8)?).ok()?;
    Some([w[0], w[1]])
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn depth_values_invert_the_projection() {
        let cam =
            crate::math::Camera::look_at(glam::DVec3::ZERO, glam::DVec3::NEG_Z, glam::DVec3::Y);
        let (n, f) = (cam.near, cam.far);
        let proj = cam.clip_from_view();
        for z in [n, 2.0 * n, 0.37 * f, f] {
            let c = proj * glam::DVec4::new(0.0, 0.0, -z, 1.0);
            let d = c.z / c.w;
            assert!((view_depth(d, n, f) - z).abs() < 1e-9 * z, "{z}");
        }
        let words = [0.25f32.to_bits(), 0.5f32.to_bits()];
        let (lo, hi) = from_words(words, 1.0, 100.0).expect("range");
        assert!(lo < hi && (view_depth(0.25, 1.0, 100.0) - lo).abs() < 1e-6);
        // Nothing drawn: the cleared words.
        assert_eq!(from_words([u32::MAX, 0], 1.0, 100.0), None);
    }
}
