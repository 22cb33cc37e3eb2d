//! A small GPU-to-CPU readback buffer that works both ways the renderer runs: blocking
//! (native: map, poll, read) and asynchronous (browser: map after the submit that copied into it,
//! read at a later frame once the mapping is done; the buffer takes no new copy meanwhile).

use std::sync::Arc;
use std::sync::atomic::{AtomicU8, Ordering};

const IDLE: u8 = 0;
const MAPPING: u8 = 1;
const MAPPED: u8 = 2;

/// A `MAP_READ | COPY_DST` buffer with the state of its asynchronous mapping.
pub struct Readback {
    /// The buffer to copy into.
    pub buffer: wgpu::Buffer,
    state: Arc<AtomicU8>,
}

impl Readback {
    /// A readback buffer of `size` bytes.
    pub fn new(device: &wgpu::Device, label: &str, size: u64) -> Self {
        Self {
            buffer: super::resources::buffer(
                device,
                label,
                size,
                wgpu::BufferUsages::MAP_READ | wgpu::BufferUsages::COPY_DST,
            ),
            state: Arc::default(),
        }
    }

    /// Whether a copy may go into the buffer now (it is not being mapped or read).
    pub fn is_idle(&self) -> bool {
        self.state.load(Ordering::Acquire) == IDLE
    }

    /// Browser path: starts mapping, after the submit that copied into the buffer.
    pub fn begin_map(&self) {
        self.state.store(MAPPING, Ordering::Release);
        let state = self.state.clone();
        self.buffer
            .slice(..)
            .map_async(wgpu::MapMode::Read, move |r| {
                state.store(if r.is_ok() { MAPPED } else { IDLE }, Ordering::Release);
            });
    }

    /// Browser path: if the mapping is done, reads the bytes with `f` and frees the buffer.
    pub fn take<T>(&self, f: impl FnOnce(&[u8]) -> T) -> Option<T> {
        if self.state.load(Ordering::Acquire) != MAPPED {
            return None;
        }
        let out = self
            .buffer
            .slice(..)
            .get_mapped_range()
            .ok()
            .map(|data| f(&data));
        self.buffer.unmap();
        self.state.store(IDLE, Ordering::Release);
        out
    }

    /// Native path: maps the buffer, waits for the GPU, reads the bytes with `f`.
    #[cfg(not(target_arch = "wasm32"))]
    pub fn read_blocking<T>(&self, device: &wgpu::Device, f: impl FnOnce(&[u8]) -> T) -> Option<T> {
        let slice = self.buffer.slice(..);
        let (tx, rx) = std::sync::mpsc::channel();
        slice.map_async(wgpu::MapMode::Read, move |r| {
            let _ = tx.send(r);
        });
        device.poll(wgpu::PollType::wait_indefinitely()).ok()?;
        rx.recv().ok()?.ok()?;
        let out = slice.get_mapped_range().ok().map(|data| f(&data));
        self.buffer.unmap();
        out
    }
}
