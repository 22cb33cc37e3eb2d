//! Every integration test, in one binary: each module below was a test binary of its own, and
//! each of those linked wgpu, naga and egui again (eighteen links, a third of the test build on
//! a 2-core machine). Run one module with a filter: `cargo test --test all screenshots::`.

mod common;

mod analysis;
mod app;
mod bench;
mod browser;
mod cli;
mod compare;
mod coverage;
mod device;
mod error_gpu;
mod fairness;
mod gltf;
mod maxima;
mod pages;
mod paper;
mod paper_2d;
mod plan_fixture;
mod rooms;
mod samples;
mod scale;
mod screenshots;
mod shaders;
mod shimmer;
mod stable;
mod stiff;
