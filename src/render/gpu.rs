//! Structs shared with WGSL, laid out for uniform buffers. Each must match `wgsl/common.wgsl`
//! (or the pass's own file); `tests/all/shaders.rs` checks sizes and offsets against naga's layout.

use bytemuck::{Pod, Zeroable};

/// Most subdivisions a plan can have: 4 faces x 8 face subdivisions. Must match
/// `MAX_SUBDIVISIONS` in `wgsl/common.wgsl`.
pub const MAX_SUBDIVISIONS: usize = 32;

/// Per-frame uniform. Must match `Frame` in `wgsl/common.wgsl`.
#[repr(C)]
#[derive(Clone, Copy, Debug, Pod, Zeroable)]
pub struct FrameUniform {
    /// Camera clip from eye-relative space.
    pub clip_from_rel: [[f32; 4]; 4],
    /// xyz eye position, w pixel beam width per unit view depth.
    pub camera_pos: [f32; 4],
    /// xyz view direction, w ambient.
    pub camera_fwd: [f32; 4],
    /// xyz light direction (where it travels).
    pub light_dir: [f32; 4],
    /// Constant, slope and normal-offset bias in texels.
    pub bias: [f32; 4],
    /// Atlas side, its inverse, viewport width, height.
    pub atlas: [f32; 4],
    /// x: subdivision count.
    pub counts: [u32; 4],
}

/// One subdivision. Must match `Subdivision` in `wgsl/common.wgsl`.
#[repr(C)]
#[derive(Clone, Copy, Debug, Pod, Zeroable)]
pub struct SubdivisionUniform {
    /// Atlas clip from eye-relative space.
    pub clip_from_rel: [[f32; 4]; 4],
    /// Selection half-spaces in eye-relative space.
    pub planes: [[f32; 4]; 4],
    /// Atlas rectangle x, y, w, h in texels.
    pub rect: [f32; 4],
    /// Tint for the subdivisions view.
    pub color: [f32; 4],
    /// x: one past the last subdivision of this one's group, the run that shares its first two
    /// selection planes (an SSM face's wedge); in a paged plan with a coarse page for it
    /// (`math::pages::COARSE`), y: its atlas x | y << 16, z: its width | height << 16, w: 1
    /// (else 0, 0, 0).
    pub group: [u32; 4],
    /// x, y: the depth range of the casters drawn into the rectangle (their boxes), which the
    /// atlas view stretches to full contrast; z, w: unused.
    pub depth: [f32; 4],
}

/// Per-draw uniform of the shadow pass. Must match `ShadowDraw` in `wgsl/shadow.wgsl`.
#[repr(C)]
#[derive(Clone, Copy, Debug, Pod, Zeroable)]
pub struct ShadowDrawUniform {
    /// Atlas clip from eye-relative space of the subdivision being drawn.
    pub clip_from_rel: [[f32; 4]; 4],
    /// xyz: the eye position subtracted from vertex positions.
    pub origin: [f32; 4],
    /// The draw's rectangle in the atlas's normalised device coordinates: left, right, bottom,
    /// top (the batched page draws clip to it, `wgsl/shadow_pages.wgsl`).
    pub rect: [f32; 4],
}

/// Converts an f64 matrix at the GPU boundary.
pub fn mat4_f32(m: &glam::DMat4) -> [[f32; 4]; 4] {
    m.as_mat4().to_cols_array_2d()
}

/// A distinct colour per subdivision index (for the subdivisions and atlas views).
pub fn palette(i: usize) -> [f32; 4] {
    const P: [[f32; 3]; 8] = [
        [0.90, 0.30, 0.25],
        [0.25, 0.65, 0.95],
        [0.35, 0.80, 0.35],
        [0.95, 0.75, 0.20],
        [0.70, 0.40, 0.90],
        [0.20, 0.85, 0.80],
        [0.95, 0.50, 0.75],
        [0.60, 0.60, 0.60],
    ];
    let c = P[i % P.len()];
    // Darken later cycles so that 32 subdivisions stay distinguishable.
    let k = 1.0 - 0.22 * (i / P.len()) as f32;
    [c[0] * k, c[1] * k, c[2] * k, 1.0]
}
