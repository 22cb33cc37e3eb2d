//! The `ssm` command line: see `ssm --help`.

/// See the dependency's note in Cargo.toml: a plan's many small vectors.
#[cfg(not(target_arch = "wasm32"))]
#[global_allocator]
static ALLOCATOR: mimalloc::MiMalloc = mimalloc::MiMalloc;

#[cfg(not(target_arch = "wasm32"))]
fn main() -> std::process::ExitCode {
    quiet_window_system_probe();
    ssm::platform::cli::main()
}

/// Every command here renders off-screen, yet Mesa's Vulkan device-select layer (an implicit
/// layer of mesa-vulkan-drivers) connects to the Wayland display to rank the GPUs, and
/// libwayland prints "error: XDG_RUNTIME_DIR is invalid or not set in the environment." on a
/// machine without a session. With no session there is no display to rank by: the layer is
/// turned off (`NODEVICE_SELECT=1`, Mesa's documented switch) before anything else runs.
#[cfg(not(target_arch = "wasm32"))]
#[allow(unsafe_code)]
fn quiet_window_system_probe() {
    if std::env::var_os("XDG_RUNTIME_DIR").is_none()
        && std::env::var_os("NODEVICE_SELECT").is_none()
    {
        // SAFETY: the first statement of `main`, before any thread is started, so no other
        // thread can read or write the environment concurrently.
        unsafe { std::env::set_var("NODEVICE_SELECT", "1") };
    }
}

#[cfg(target_arch = "wasm32")]
fn main() {}
