//! Thin shells around the library: the command line and headless rendering.

pub mod cli;
pub mod headless;
pub mod label;
pub mod render_cmd;
