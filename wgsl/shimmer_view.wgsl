// The shimmer view's overlay (a full-screen triangle drawn over the final image): the pixels
// of the previous frame whose surface's hard shadow test changed in this frame's map, from the
// live probes' flags (src/render/shimmer.rs). Needs storage buffers in the fragment stage
// (WebGPU; not WebGL2).

struct Overlay {
    // x: width of the probe grid, y: probes, z: 1 when there is a comparison, w: the grid's
    // stride (pixels per cell on each axis).
    grid: vec4<u32>,
}

@group(0) @binding(0) var<uniform> overlay: Overlay;
@group(0) @binding(1) var<storage, read> state: array<vec2<u32>>;

@vertex
fn vs_overlay(@builtin(vertex_index) i: u32) -> @builtin(position) vec4<f32> {
    let x = f32((i << 1u) & 2u);
    let y = f32(i & 2u);
    return vec4<f32>(x * 2.0 - 1.0, 1.0 - y * 2.0, 0.0, 1.0);
}

@fragment
fn fs_overlay(@builtin(position) pos: vec4<f32>) -> @location(0) vec4<f32> {
    let s = max(overlay.grid.w, 1u);
    let k = u32(pos.x) / s + (u32(pos.y) / s) * overlay.grid.x;
    if (overlay.grid.z == 0u || k >= overlay.grid.y || (state[k].x & 8u) == 0u) {
        discard;
    }
    // Magenta, opaque: a flipped pixel stands out of any shading.
    return vec4<f32>(1.0, 0.0, 1.0, 1.0);
}
