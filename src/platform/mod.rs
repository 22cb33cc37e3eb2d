//! Thin shells around the library: the command line (headless) for now.

pub mod cli;
