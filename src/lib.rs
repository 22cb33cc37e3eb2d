//! `ssm`: the reference implementation of Subdivided Shadow Maps (Lloyd, Yoon, Tuft, Manocha,
//! UNC TR05-024), with the methods it is compared against.
//!
//! # Conventions
//! - World and view space are right-handed, y up; the camera looks down -z in view space.
//! - Clip space follows wgpu: x, y in `[-1, 1]` with y up, depth in `[0, 1]`.
//! - Matrices are named `a_from_b` and read right to left:
//!   `clip_from_world = clip_from_light * light_from_world`.
//! - Light space is `(u, v, w)`: `(u, v)` the light plane, `w = dot(p, d)` growing along the
//!   direction `d` in which the light travels.
//! - Atlas texel coordinates: x right, y down, row 0 at the top (texture rows).
//! - Lengths are in world units; angles are radians in code, degrees on the command line.
//! - CPU math is f64; conversion to f32 happens only at the GPU boundary.

pub mod math;
pub mod render;
pub mod scene;
pub mod ui;

pub mod app;

pub mod platform;
