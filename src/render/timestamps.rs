//! GPU timestamp queries around the shadow, main and error passes, with named query slots,
//! read back blocking (native) or a few frames late (browser).

use serde::Serialize;

use super::readback::Readback;

/// Pass times read back from GPU timestamps, milliseconds.
#[derive(Clone, Copy, Debug, Default, Serialize)]
pub struct PassTimes {
    /// Shadow atlas pass.
    pub shadow_ms: f64,
    /// Main (or atlas view) pass.
    pub main_ms: f64,
    /// Error statistics pass (compute), when the frame was measured.
    pub error_ms: Option<f64>,
}

/// The query set, its resolve and readback buffers, and the last times read.
pub(super) struct Timestamps {
    set: wgpu::QuerySet,
    pub(super) resolve: wgpu::Buffer,
    pub(super) readback: Readback,
    /// The last times read asynchronously.
    last: Option<PassTimes>,
    /// Whether the copied timestamps include the error pass.
    measured: std::sync::atomic::AtomicBool,
    period_ns: f32,
}

impl Timestamps {
    /// Query slots: shadow pass, main pass, error pass (measured frames only), begin and end.
    pub(super) const SHADOW: (u32, u32) = (0, 1);
    pub(super) const MAIN: (u32, u32) = (2, 3);
    pub(super) const ERROR: (u32, u32) = (4, 5);
    const COUNT: u32 = 6;

    /// The queries, where the device has them.
    pub(super) fn new(device: &wgpu::Device, queue: &wgpu::Queue) -> Option<Self> {
        device
            .features()
            .contains(wgpu::Features::TIMESTAMP_QUERY)
            .then(|| Timestamps {
                set: device.create_query_set(&wgpu::QuerySetDescriptor {
                    label: Some("pass timestamps"),
                    ty: wgpu::QueryType::Timestamp,
                    count: Timestamps::COUNT,
                }),
                resolve: super::resources::buffer(
                    device,
                    "timestamp resolve",
                    48,
                    wgpu::BufferUsages::QUERY_RESOLVE | wgpu::BufferUsages::COPY_SRC,
                ),
                readback: Readback::new(device, "timestamp readback", 48),
                period_ns: queue.get_timestamp_period(),
                last: None,
                measured: Default::default(),
            })
    }

    /// A render pass's writes into the `slots` (begin, end).
    pub(super) fn render_writes(&self, slots: (u32, u32)) -> wgpu::RenderPassTimestampWrites<'_> {
        wgpu::RenderPassTimestampWrites {
            query_set: &self.set,
            beginning_of_pass_write_index: Some(slots.0),
            end_of_pass_write_index: Some(slots.1),
        }
    }

    /// A compute pass's writes into the `slots` (begin, end).
    pub(super) fn compute_writes(&self, slots: (u32, u32)) -> wgpu::ComputePassTimestampWrites<'_> {
        wgpu::ComputePassTimestampWrites {
            query_set: &self.set,
            beginning_of_pass_write_index: Some(slots.0),
            end_of_pass_write_index: Some(slots.1),
        }
    }

    /// Resolves the frame's queries into the readback, unless it is still being read; the
    /// error pass's two exist only in `measured` frames. Returns whether it copied.
    pub(super) fn encode_resolve(
        &self,
        encoder: &mut wgpu::CommandEncoder,
        measured: bool,
    ) -> bool {
        if !self.readback.is_idle() {
            return false;
        }
        let n = if measured {
            Timestamps::COUNT
        } else {
            Timestamps::ERROR.0
        };
        encoder.resolve_query_set(&self.set, 0..n, &self.resolve, 0);
        encoder.copy_buffer_to_buffer(&self.resolve, 0, &self.readback.buffer, 0, u64::from(n) * 8);
        self.measured
            .store(measured, std::sync::atomic::Ordering::Release);
        true
    }

    /// Reads an asynchronously mapped timestamp buffer, if one is ready (browser path).
    pub(super) fn collect(&mut self) {
        if let Some(ticks) = self.readback.take(bytemuck::pod_collect_to_vec::<u8, u64>) {
            self.last = Some(self.times(&ticks));
        }
    }

    /// The most recent times read asynchronously (a few frames old).
    pub(super) fn last(&self) -> Option<PassTimes> {
        self.last
    }

    /// Reads the times of the last submitted frame, blocking until it finished.
    #[cfg(not(target_arch = "wasm32"))]
    pub(super) fn read(&self, device: &wgpu::Device) -> Option<PassTimes> {
        let ticks = self
            .readback
            .read_blocking(device, bytemuck::pod_collect_to_vec::<u8, u64>)?;
        Some(self.times(&ticks))
    }

    /// Bytes of GPU memory held.
    pub(super) fn gpu_bytes(&self) -> u64 {
        self.resolve.size() + self.readback.buffer.size()
    }

    /// Pass times from the resolved ticks (shadow, main, and the error pass if measured).
    fn times(&self, ticks: &[u64]) -> PassTimes {
        let measured = self.measured.load(std::sync::atomic::Ordering::Acquire);
        let period = f64::from(self.period_ns);
        let ms = |a: u64, b: u64| b.saturating_sub(a) as f64 * period * 1e-6;
        match ticks {
            [a, b, c, d, e, f, ..] => PassTimes {
                shadow_ms: ms(*a, *b),
                main_ms: ms(*c, *d),
                error_ms: measured.then(|| ms(*e, *f)),
            },
            _ => PassTimes::default(),
        }
    }
}
