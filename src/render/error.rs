//! Error measurement on the GPU: the main pass writes, per pixel, the perspective aliasing error
//! m by both measures of src/math/error.rs (the texel's largest extent, the headline, and the
//! paper's per-axis widths), the image-space texel footprint and the shadow visibility into
//! [`ErrorMeasure::FORMAT`]; a compute pass (`wgsl/error.wgsl`) reduces
//! it to a histogram of log10(m), exact maxima and per-workgroup sums. Only ~4 KB come back to
//! the CPU per frame, never the image (except for the CPU ground truth of `ssm bench`).
//!
//! Percentiles come from the histogram: 64 bins per decade, so a percentile is reported as the
//! upper edge of its bin, at most 3.7% above the true value. Max and mean are exact.

use serde::Serialize;

use super::gpu::MAX_SUBDIVISIONS;

/// Histogram bins. Must match `BINS` in `wgsl/error.wgsl`.
pub const BINS: usize = 512;
/// Bins per decade of m. Must match `PER_DECADE`.
pub const PER_DECADE: f64 = 64.0;
/// log10 of the lower edge of bin 0. Must match `LOG_MIN`.
pub const LOG_MIN: f64 = -4.0;
/// Side of the reduction's workgroup. Must match `cs_error`'s `@workgroup_size`. These four
/// are checked against the WGSL by `tests/all/shaders.rs` through naga.
pub const WORKGROUP: u32 = 16;

/// Statistics of m over the visible pixels of one frame.
#[derive(Clone, Copy, Debug, Default, Serialize, PartialEq)]
pub struct ErrorStats {
    /// Pixels measured (visible geometry).
    pub pixels: u64,
    /// Maximum of m (exact).
    pub max_m: f64,
    /// Mean of m (exact up to f32 sums).
    pub mean_m: f64,
    /// 95th percentile of m (upper edge of its histogram bin).
    pub p95_m: f64,
    /// 99th percentile of m (upper edge of its histogram bin).
    pub p99_m: f64,
    /// Fraction of pixels with m > 1 (exact: bin edges fall on m = 1).
    pub frac_m_gt_1: f64,
    /// Maximum of the image-space footprint (texel size in pixels).
    pub max_m_image: f64,
    /// Mean of the image-space footprint.
    pub mean_m_image: f64,
    /// 95th percentile of the image-space footprint.
    pub p95_m_image: f64,
    /// Maximum of m by the paper's per-axis measure (exact).
    pub max_m_paper: f64,
    /// Mean of the paper's m.
    pub mean_m_paper: f64,
    /// 95th percentile of the paper's m.
    pub p95_m_paper: f64,
    /// 99th percentile of the paper's m.
    pub p99_m_paper: f64,
    /// Fraction of pixels with the paper's m > 1.
    pub frac_m_gt_1_paper: f64,
    /// Maximum of m over the pixels shaded with each subdivision (exact; 0 where none is),
    /// by index in the plan: the teaching window's measured against predicted. Not in the
    /// bench's JSON (its records are per frame).
    #[serde(skip)]
    pub max_m_by_subdivision: [f64; MAX_SUBDIVISIONS],
}

/// Upper edge of histogram bin `b`.
pub fn bin_upper_edge(b: usize) -> f64 {
    10f64.powf((b as f64 + 1.0) / PER_DECADE + LOG_MIN)
}

fn percentile(hist: &[u32], total: u64, q: f64) -> f64 {
    if total == 0 {
        return 0.0;
    }
    let want = (q * total as f64).ceil().max(1.0) as u64;
    let mut acc = 0u64;
    for (b, &c) in hist.iter().enumerate() {
        acc += u64::from(c);
        if acc >= want {
            return bin_upper_edge(b);
        }
    }
    bin_upper_edge(hist.len().saturating_sub(1))
}

impl ErrorStats {
    /// Reduces the read-back histograms (`3 BINS + 3 + MAX_SUBDIVISIONS` words: m,
    /// image-space m, the paper's m, their maxima, then m's maximum per subdivision) and the
    /// per-workgroup sums.
    pub fn from_readback(words: &[u32], partials: &[[f32; 4]]) -> Self {
        if words.len() < HIST_WORDS {
            return Self::default();
        }
        let hm = &words[..BINS];
        let hi = &words[BINS..2 * BINS];
        let hp = &words[2 * BINS..3 * BINS];
        let maxes = &words[3 * BINS..];
        let pixels: u64 = hm.iter().map(|&c| u64::from(c)).sum();
        if pixels == 0 {
            return Self::default();
        }
        let sum = |c: usize| partials.iter().map(|p| f64::from(p[c])).sum::<f64>();
        // Bin 256 starts exactly at log10(m) = 0.
        let one = ((0.0 - LOG_MIN) * PER_DECADE) as usize;
        let above = |h: &[u32]| h[one..].iter().map(|&c| u64::from(c)).sum::<u64>() as f64;
        let n = pixels as f64;
        let max_of = |i: usize| f64::from(f32::from_bits(maxes[i]));
        Self {
            pixels,
            max_m: max_of(0),
            mean_m: sum(0) / n,
            p95_m: percentile(hm, pixels, 0.95),
            p99_m: percentile(hm, pixels, 0.99),
            frac_m_gt_1: above(hm) / n,
            max_m_image: max_of(1),
            mean_m_image: sum(1) / n,
            p95_m_image: percentile(hi, pixels, 0.95),
            max_m_paper: max_of(2),
            mean_m_paper: sum(2) / n,
            p95_m_paper: percentile(hp, pixels, 0.95),
            p99_m_paper: percentile(hp, pixels, 0.99),
            frac_m_gt_1_paper: above(hp) / n,
            max_m_by_subdivision: std::array::from_fn(|i| max_of(3 + i)),
        }
    }
}

/// Words of the histogram buffer: three histograms, three maxima and one per subdivision.
const HIST_WORDS: usize = 3 * BINS + 3 + MAX_SUBDIVISIONS;

/// GPU resources of the measurement.
pub struct ErrorMeasure {
    /// The per-pixel measurement target.
    pub texture: wgpu::Texture,
    /// Its view.
    pub view: wgpu::TextureView,
    /// Its size.
    pub size: (u32, u32),
    pipeline: wgpu::ComputePipeline,
    bgl: wgpu::BindGroupLayout,
    hist: wgpu::Buffer,
    partial: wgpu::Buffer,
    readback: super::readback::Readback,
    workgroups: (u32, u32),
    /// Browser path: the statistics read at an earlier frame.
    pub last: Option<ErrorStats>,
}

impl ErrorMeasure {
    /// Bytes of GPU memory it holds.
    pub fn gpu_bytes(&self) -> u64 {
        super::resources::texture_bytes(&self.texture)
            + self.hist.size()
            + self.partial.size()
            + self.readback.buffer.size()
    }

    /// Format of the measurement target: m, image-space m, the paper's m, 1 + visibility.
    pub const FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::Rgba32Float;
    const HIST_BYTES: u64 = (HIST_WORDS * 4) as u64;

    /// Whether the device can run the reduction (WebGL2 has no compute shaders).
    pub fn supported(device: &wgpu::Device) -> bool {
        device.limits().max_storage_buffers_per_shader_stage >= 2
            && device.limits().max_compute_workgroups_per_dimension > 0
    }

    /// Creates the target and the reduction for frames of `size`.
    pub fn new(device: &wgpu::Device, size: (u32, u32)) -> Self {
        let (texture, view) = super::resources::texture_2d(
            device,
            "error measurement target",
            size,
            Self::FORMAT,
            wgpu::TextureUsages::RENDER_ATTACHMENT
                | wgpu::TextureUsages::TEXTURE_BINDING
                | wgpu::TextureUsages::COPY_SRC,
        );
        let (pipeline, bgl) = super::resources::compute_pipeline(
            device,
            "error statistics",
            super::shaders::error_stats(),
            "cs_error",
            wgpu::TextureSampleType::Float { filterable: false },
            2,
        );
        let workgroups = (size.0.div_ceil(WORKGROUP), size.1.div_ceil(WORKGROUP));
        let partial_bytes = u64::from(workgroups.0 * workgroups.1) * 16;
        let buf = |label, size, usage| super::resources::buffer(device, label, size, usage);
        use wgpu::BufferUsages as U;
        Self {
            texture,
            view,
            size,
            pipeline,
            bgl,
            hist: buf(
                "error histogram",
                Self::HIST_BYTES,
                U::STORAGE | U::COPY_SRC | U::COPY_DST,
            ),
            partial: buf(
                "error partial sums",
                partial_bytes,
                U::STORAGE | U::COPY_SRC,
            ),
            readback: super::readback::Readback::new(
                device,
                "error readback",
                Self::HIST_BYTES + partial_bytes,
            ),
            workgroups,
            last: None,
        }
    }

    /// Encodes the reduction of the measurement target and, when the readback buffer is free,
    /// the copy into it. Returns whether it copied.
    pub fn encode(
        &self,
        device: &wgpu::Device,
        encoder: &mut wgpu::CommandEncoder,
        timestamps: Option<wgpu::ComputePassTimestampWrites<'_>>,
    ) -> bool {
        let bg = device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("error statistics bind group"),
            layout: &self.bgl,
            entries: &[
                wgpu::BindGroupEntry {
                    binding: 0,
                    resource: wgpu::BindingResource::TextureView(&self.view),
                },
                wgpu::BindGroupEntry {
                    binding: 1,
                    resource: self.hist.as_entire_binding(),
                },
                wgpu::BindGroupEntry {
                    binding: 2,
                    resource: self.partial.as_entire_binding(),
                },
            ],
        });
        encoder.clear_buffer(&self.hist, 0, None);
        {
            let mut pass = encoder.begin_compute_pass(&wgpu::ComputePassDescriptor {
                label: Some("error statistics pass"),
                timestamp_writes: timestamps,
            });
            pass.set_pipeline(&self.pipeline);
            pass.set_bind_group(0, &bg, &[]);
            pass.dispatch_workgroups(self.workgroups.0, self.workgroups.1, 1);
        }
        if !self.readback.is_idle() {
            return false;
        }
        let readback = &self.readback.buffer;
        encoder.copy_buffer_to_buffer(&self.hist, 0, readback, 0, Self::HIST_BYTES);
        encoder.copy_buffer_to_buffer(
            &self.partial,
            0,
            readback,
            Self::HIST_BYTES,
            self.partial.size(),
        );
        true
    }

    /// Browser path: starts mapping the readback after the submit that copied into it.
    pub fn begin_map(&self) {
        self.readback.begin_map();
    }

    /// Browser path: reads a mapped readback into [`ErrorMeasure::last`].
    pub fn collect(&mut self) {
        if let Some(stats) = self.readback.take(Self::parse) {
            self.last = Some(stats);
        }
    }

    /// Reads the statistics of the last frame, blocking.
    #[cfg(not(target_arch = "wasm32"))]
    pub fn read(&self, device: &wgpu::Device) -> Option<ErrorStats> {
        self.readback.read_blocking(device, Self::parse)
    }

    fn parse(data: &[u8]) -> ErrorStats {
        let (h, p) = data.split_at(Self::HIST_BYTES as usize);
        let words: Vec<u32> = bytemuck::pod_collect_to_vec(h);
        let partials: Vec<[f32; 4]> = bytemuck::pod_collect_to_vec(p);
        ErrorStats::from_readback(&words, &partials)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn stats_from_a_known_histogram() {
        let mut words = vec![0u32; HIST_WORDS];
        // 90 pixels at m in bin of 0.5, 10 pixels in the bin of 2.0; by the paper's measure
        // all 100 at 0.5.
        let bin = |m: f64| ((m.log10() - LOG_MIN) * PER_DECADE).floor() as usize;
        words[bin(0.5)] = 90;
        words[bin(2.0)] = 10;
        words[BINS + bin(1.0)] = 100;
        words[2 * BINS + bin(0.5)] = 100;
        words[3 * BINS] = 2.0f32.to_bits();
        words[3 * BINS + 1] = 1.0f32.to_bits();
        words[3 * BINS + 2] = 0.5f32.to_bits();
        words[3 * BINS + 3 + 1] = 2.0f32.to_bits();
        words[3 * BINS + 3] = 0.75f32.to_bits();
        let s = ErrorStats::from_readback(&words, &[[65.0, 100.0, 50.0, 0.0]]);
        assert_eq!(s.max_m_paper, 0.5);
        assert!((s.mean_m_paper - 0.5).abs() < 1e-12);
        assert_eq!(s.frac_m_gt_1_paper, 0.0);
        assert!((0.5..0.5 * 1.04).contains(&s.p99_m_paper));
        assert_eq!(s.pixels, 100);
        assert_eq!(s.max_m, 2.0);
        assert_eq!(s.max_m_by_subdivision[..3], [0.75, 2.0, 0.0]);
        assert!((s.mean_m - 0.65).abs() < 1e-12);
        assert!((s.frac_m_gt_1 - 0.1).abs() < 1e-12);
        assert!((2.0..2.0 * 1.04).contains(&s.p95_m), "{}", s.p95_m);
        assert!(s.p99_m >= 2.0);
        let p90 = percentile(&words[..BINS], 100, 0.9);
        assert!((0.5..0.5 * 1.04).contains(&p90));
    }
}
