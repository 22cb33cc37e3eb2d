//! wgpu's errors are caught, never a panic: inside an error scope ([`guarded`]) and outside
//! one (the device's recording handler, [`ssm::render::device_errors::DeviceErrors`]).

use ssm::render::device_errors::guarded;

/// A shader that does not compile, made inside the scopes: an `Err` of one line.
#[test]
fn an_error_inside_a_scope_is_one_line() {
    let Some(gpu) = crate::common::gpu_or_skip("an_error_inside_a_scope_is_one_line") else {
        return;
    };
    let made = guarded(&gpu.device, || {
        gpu.device
            .create_shader_module(wgpu::ShaderModuleDescriptor {
                label: Some("broken on purpose"),
                source: wgpu::ShaderSource::Wgsl("fn main( { nonsense".into()),
            })
    });
    let e = made.expect_err("the broken shader is refused");
    assert!(!e.contains('\n'), "{e}");
    assert!(e.contains("broken on purpose"), "names what failed: {e}");
    // A good one passes through, and nothing reached the device's handler.
    let ok = guarded(&gpu.device, || {
        gpu.device.create_buffer(&wgpu::BufferDescriptor {
            label: None,
            size: 16,
            usage: wgpu::BufferUsages::UNIFORM,
            mapped_at_creation: false,
        })
    });
    assert!(ok.is_ok());
    assert!(gpu.errors.is_empty(), "{:?}", gpu.errors.lines());
}

/// An error outside any scope reaches the recording handler (wgpu's own panics natively):
/// one line, and the command's check turns it into an `Err`.
#[test]
fn an_uncaptured_error_is_recorded_not_a_panic() {
    let Some(gpu) = crate::common::gpu_or_skip("an_uncaptured_error_is_recorded") else {
        return;
    };
    // MAP_READ with STORAGE is invalid without a feature the device does not have.
    let _bad = gpu.device.create_buffer(&wgpu::BufferDescriptor {
        label: Some("invalid on purpose"),
        size: 16,
        usage: wgpu::BufferUsages::MAP_READ | wgpu::BufferUsages::STORAGE,
        mapped_at_creation: false,
    });
    let lines = gpu.errors.lines();
    assert_eq!(lines.len(), 1, "{lines:?}");
    assert!(lines[0].starts_with("GPU error: "), "{}", lines[0]);
    assert!(!lines[0].contains('\n'));
    let e = gpu.check_errors().expect_err("an Err");
    assert!(e.contains("invalid on purpose"), "{e}");
    assert!(gpu.check_errors().is_ok(), "taken once");
}
