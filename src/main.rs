//! The `ssm` command line: see `ssm --help`.

#[cfg(not(target_arch = "wasm32"))]
fn main() -> std::process::ExitCode {
    ssm::platform::cli::main()
}

#[cfg(target_arch = "wasm32")]
fn main() {}
