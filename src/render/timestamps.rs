//! GPU timestamp queries around the shadow, main, sample reduction, page marking and error
//! passes, with named query slots, read back blocking (native) or a few frames late (browser).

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
    /// The sample reduction (compute, `cs_sample_bounds`), when the frame ran it.
    pub samples_ms: Option<f64>,
    /// The marking pass of pages (compute, `cs_mark`), when the frame ran it.
    pub marks_ms: Option<f64>,
}

/// Which of the passes with optional timestamps a frame ran (the shadow and main passes always
/// run).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub(super) struct Timed {
    pub(super) samples: bool,
    pub(super) marks: bool,
    pub(super) error: bool,
}

impl Timed {
    fn bits(self) -> u32 {
        u32::from(self.samples) | u32::from(self.marks) << 1 | u32::from(self.error) << 2
    }

    fn from_bits(b: u32) -> Timed {
        Timed {
            samples: b & 1 != 0,
            marks: b & 2 != 0,
            error: b & 4 != 0,
        }
    }
}

/// The query set, its resolve and readback buffers, and the last times read.
pub(super) struct Timestamps {
    set: wgpu::QuerySet,
    pub(super) resolve: wgpu::Buffer,
    pub(super) readback: Readback,
    /// The last times read asynchronously.
    last: Option<PassTimes>,
    /// Which optional passes the copied timestamps include ([`Timed`]'s bits).
    timed: std::sync::atomic::AtomicU32,
    period_ns: f32,
}

impl Timestamps {
    /// Query slots, begin and end: shadow pass, main pass, and where a frame runs them, the
    /// sample reduction, the marking pass and the error pass (measured frames only).
    pub(super) const SHADOW: (u32, u32) = (0, 1);
    pub(super) const MAIN: (u32, u32) = (2, 3);
    pub(super) const SAMPLES: (u32, u32) = (4, 5);
    pub(super) const MARKS: (u32, u32) = (6, 7);
    pub(super) const ERROR: (u32, u32) = (8, 9);
    const COUNT: u32 = 10;
    /// Each pass's pair resolves at its own offset (`wgpu::QUERY_RESOLVE_BUFFER_ALIGNMENT`), then
    /// is copied to its slots' place in the readback.
    const RESOLVE_STEP: u64 = wgpu::QUERY_RESOLVE_BUFFER_ALIGNMENT;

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
                    u64::from(Timestamps::COUNT / 2) * Timestamps::RESOLVE_STEP,
                    wgpu::BufferUsages::QUERY_RESOLVE | wgpu::BufferUsages::COPY_SRC,
                ),
                readback: Readback::new(
                    device,
                    "timestamp readback",
                    u64::from(Timestamps::COUNT) * 8,
                ),
                period_ns: queue.get_timestamp_period(),
                last: None,
                timed: Default::default(),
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

    /// Resolves the frame's queries into the readback, unless it is still being read: the
    /// shadow and main passes' and those of the optional passes the frame ran (`timed`; a
    /// query no pass wrote is not resolved). Returns whether it copied.
    pub(super) fn encode_resolve(&self, encoder: &mut wgpu::CommandEncoder, timed: Timed) -> bool {
        if !self.readback.is_idle() {
            return false;
        }
        let optional = [
            (timed.samples, Timestamps::SAMPLES),
            (timed.marks, Timestamps::MARKS),
            (timed.error, Timestamps::ERROR),
        ];
        let written = [Timestamps::SHADOW, Timestamps::MAIN]
            .into_iter()
            .chain(optional.into_iter().filter(|o| o.0).map(|o| o.1));
        for (a, b) in written {
            let at = u64::from(a / 2) * Timestamps::RESOLVE_STEP;
            encoder.resolve_query_set(&self.set, a..b + 1, &self.resolve, at);
            let bytes = u64::from(b + 1 - a) * 8;
            encoder.copy_buffer_to_buffer(
                &self.resolve,
                at,
                &self.readback.buffer,
                u64::from(a) * 8,
                bytes,
            );
        }
        self.timed
            .store(timed.bits(), std::sync::atomic::Ordering::Release);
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

    /// Pass times from the resolved ticks (shadow, main, and the optional passes the frame
    /// ran).
    fn times(&self, ticks: &[u64]) -> PassTimes {
        let timed = Timed::from_bits(self.timed.load(std::sync::atomic::Ordering::Acquire));
        let period = f64::from(self.period_ns);
        let ms = |(a, b): (u32, u32)| match (ticks.get(a as usize), ticks.get(b as usize)) {
            (Some(a), Some(b)) => b.saturating_sub(*a) as f64 * period * 1e-6,
            _ => 0.0,
        };
        if ticks.len() < Timestamps::COUNT as usize {
            return PassTimes::default();
        }
        PassTimes {
            shadow_ms: ms(Timestamps::SHADOW),
            main_ms: ms(Timestamps::MAIN),
            error_ms: timed.error.then(|| ms(Timestamps::ERROR)),
            samples_ms: timed.samples.then(|| ms(Timestamps::SAMPLES)),
            marks_ms: timed.marks.then(|| ms(Timestamps::MARKS)),
        }
    }
}
