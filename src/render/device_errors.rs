//! wgpu's errors caught and kept as one line each, never a panic.
//!
//! wgpu reports an error it is not asked about to the device's uncaptured-error handler, whose
//! default natively is to panic (a backtrace for, say, a shader that one backend cannot
//! translate). [`DeviceErrors::watch`] replaces that handler with one that records the error as
//! a line; [`guarded`] wraps the creation of what may not exist on every adapter (the compute
//! passes) in error scopes, so that the caller can turn the feature off and say so.
//!
//! On the GL backend (llvmpipe through EGL where no Vulkan driver is installed) the visible
//! depth range's compute shader is refused: naga's GLSL backend has no `textureLoad` from a
//! depth texture. That is what [`guarded`] was written for.

use std::sync::{Arc, Mutex};

/// wgpu's multi-line error message as one line: its non-empty lines, trimmed, joined by ": "
/// (without the "Caused by:" headings).
pub fn one_line(text: &str) -> String {
    let parts: Vec<&str> = text
        .lines()
        .map(str::trim)
        .filter(|l| !l.is_empty() && *l != "Caused by:")
        .collect();
    let mut line = parts.join(": ");
    const MAX: usize = 400;
    if line.len() > MAX {
        let cut = (0..=MAX)
            .rev()
            .find(|&i| line.is_char_boundary(i))
            .unwrap_or(0);
        line.truncate(cut);
        line.push_str("...");
    }
    line
}

/// What to do after a device loss: in the browser, reload the page (as the page said before
/// this module); natively the command ends with the line.
const LOST_HINT: &str = if cfg!(target_arch = "wasm32") {
    ". Reload the page."
} else {
    ""
};

/// The errors a device reported outside any error scope (and its loss), one line each.
#[derive(Clone, Debug, Default)]
pub struct DeviceErrors(Arc<Mutex<Vec<String>>>);

impl DeviceErrors {
    /// Installs the recording handler on `device` (replacing wgpu's, which panics natively)
    /// and the device-lost callback. `also` sees each line as it comes (the browser's console).
    pub fn watch(device: &wgpu::Device, also: fn(&str)) -> Self {
        let errors = Self::default();
        let e = errors.clone();
        device.on_uncaptured_error(Arc::new(move |err| {
            let line = format!("GPU error: {}", one_line(&err.to_string()));
            also(&line);
            e.push(line);
        }));
        let e = errors.clone();
        device.set_device_lost_callback(move |reason, msg| {
            // Dropping the device reports a loss too: not a problem.
            if reason == wgpu::DeviceLostReason::Destroyed {
                return;
            }
            let line = format!(
                "the GPU device was lost ({reason:?}): {}{LOST_HINT}",
                one_line(&msg.to_string())
            );
            also(&line);
            e.push(line);
        });
        errors
    }

    fn push(&self, line: String) {
        if let Ok(mut v) = self.0.lock() {
            v.push(line);
        }
    }

    /// How many errors were recorded.
    pub fn len(&self) -> usize {
        self.0.lock().map_or(0, |v| v.len())
    }

    /// Whether none was.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// The recorded lines, oldest first (a copy).
    pub fn lines(&self) -> Vec<String> {
        self.0.lock().map(|v| v.clone()).unwrap_or_default()
    }

    /// The recorded lines, removed.
    pub fn take(&self) -> Vec<String> {
        self.0
            .lock()
            .map(|mut v| std::mem::take(&mut *v))
            .unwrap_or_default()
    }
}

/// Runs `make` (creating pipelines or resources) inside validation and internal error scopes
/// and returns what it made, or the first error as one line. Natively this waits for the
/// scopes (wgpu answers them at once there). In the browser the scopes answer asynchronously,
/// so `make`'s result is returned as it is and an error reaches the uncaptured-error handler
/// ([`DeviceErrors`]); what may fail there is decided from the device's limits instead.
pub fn guarded<T>(device: &wgpu::Device, make: impl FnOnce() -> T) -> Result<T, String> {
    #[cfg(not(target_arch = "wasm32"))]
    {
        let internal = device.push_error_scope(wgpu::ErrorFilter::Internal);
        let validation = device.push_error_scope(wgpu::ErrorFilter::Validation);
        let made = make();
        let first = pollster::block_on(validation.pop());
        let second = pollster::block_on(internal.pop());
        match first.or(second) {
            Some(e) => Err(one_line(&e.to_string())),
            None => Ok(made),
        }
    }
    #[cfg(target_arch = "wasm32")]
    {
        let _ = device;
        Ok(make())
    }
}

#[cfg(test)]
mod tests {
    use super::one_line;

    #[test]
    fn a_wgpu_message_becomes_one_line() {
        let text = "Validation Error\n\nCaused by:\n  In Device::create_compute_pipeline, label = \
                    'depth range'\n    Internal error: WGSL textureLoad from depth textures is \
                    not supported in GLSL\n";
        assert_eq!(
            one_line(text),
            "Validation Error: In Device::create_compute_pipeline, label = 'depth range': \
             Internal error: WGSL textureLoad from depth textures is not supported in GLSL"
        );
        let long = "x".repeat(1000);
        assert!(one_line(&long).len() <= 403);
        assert!(!one_line(&format!("{}\u{e9}\u{e9}", "a".repeat(399))).contains('\n'));
    }
}
