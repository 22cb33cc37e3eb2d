// The observer view's overlay (src/render/overlay.rs): the frozen camera's frustum, the
// subdivisions' volumes (translucent), the warps' frusta and the light, drawn over the scene
// seen from the observer camera, depth-tested against it.

// Set when the target is not an sRGB format (see main.wgsl).
override ENCODE_SRGB: bool = false;

@group(0) @binding(0) var<uniform> frame: Frame;
// Declared for common.wgsl's functions; the overlay's entry points do not read it.
@group(0) @binding(1) var<uniform> subdivisions: array<Subdivision, MAX_SUBDIVISIONS>;

struct OverlayOut {
    @builtin(position) clip: vec4<f32>,
    @location(0) color: vec4<f32>,
}

@vertex
fn vs_overlay(@location(0) rel: vec3<f32>, @location(1) color: vec4<f32>) -> OverlayOut {
    var out: OverlayOut;
    out.clip = frame.clip_from_rel * vec4<f32>(rel, 1.0);
    out.color = color;
    return out;
}

@fragment
fn fs_overlay(in: OverlayOut) -> @location(0) vec4<f32> {
    if (ENCODE_SRGB) {
        return vec4<f32>(srgb_encode(in.color.rgb), in.color.a);
    }
    return in.color;
}
