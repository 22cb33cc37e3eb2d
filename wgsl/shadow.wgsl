// Shadow pass: one draw list per subdivision, each into its own atlas rectangle (the clip
// matrix covers the whole atlas; the scissor keeps the rectangle).
//
// The depth written is the *linear* light depth clip.z (see Subdivision::clip_from_world in
// src/math/plan.rs), not clip.z / clip.w: a flat receiver's depth must not vary with the warp's
// W. The rasterised z is a constant inside the clip volume, so nothing is clipped by depth;
// casters in front of the near plane clamp to depth 0 and still cast.

// Must match `ShadowDrawUniform` in src/render/gpu.rs.
struct ShadowDraw {
    // Atlas clip from eye-relative space (see wgsl/common.wgsl).
    clip_from_rel: mat4x4<f32>,
    // xyz: the eye position subtracted from vertex positions.
    origin: vec4<f32>,
    // The draw's rectangle in atlas NDC: left, right, bottom, top (wgsl/shadow_pages.wgsl).
    rect: vec4<f32>,
}

@group(0) @binding(0) var<uniform> draw: ShadowDraw;

struct ShadowOut {
    @builtin(position) clip: vec4<f32>,
    // Linear light depth; affine in space, so perspective-correct interpolation is exact.
    @location(0) depth: f32,
}

fn shadow_vertex(position: vec3<f32>) -> ShadowOut {
    let clip = draw.clip_from_rel * vec4<f32>(position - draw.origin.xyz, 1.0);
    var out: ShadowOut;
    out.clip = vec4<f32>(clip.xy, 0.5 * clip.w, clip.w);
    out.depth = clip.z;
    return out;
}

@vertex
fn vs_shadow(@location(0) position: vec3<f32>) -> ShadowOut {
    return shadow_vertex(position);
}

@fragment
fn fs_shadow(in: ShadowOut) -> @builtin(frag_depth) f32 {
    return clamp(in.depth, 0.0, 1.0);
}

// Alpha-masked casters (glTF alphaMode MASK, src/scene/material.rs): the same depth, with the
// base colour's alpha tested against the material's cutoff. Only objects whose material is
// masked are drawn with it; every other caster keeps the entry points above.
struct MaskedOut {
    @builtin(position) clip: vec4<f32>,
    @location(0) depth: f32,
    @location(1) uv: vec2<f32>,
    @location(2) @interpolate(flat) material: u32,
}

@vertex
fn vs_shadow_masked(
    @location(0) position: vec3<f32>,
    @location(1) uv: vec2<f32>,
    @location(2) material: u32,
) -> MaskedOut {
    let s = shadow_vertex(position);
    var out: MaskedOut;
    out.clip = s.clip;
    out.depth = s.depth;
    out.uv = uv;
    out.material = material;
    return out;
}

@fragment
fn fs_shadow_masked(in: MaskedOut) -> @builtin(frag_depth) f32 {
    let base = base_color_at(in.material, in.uv);
    if (masked_out(in.material, base.a)) {
        discard;
    }
    return clamp(in.depth, 0.0, 1.0);
}

// A page drawn again over a kept atlas (cached pages, src/render/page_cache.rs): its rectangle
// (the scissor) cleared to the far depth first, as the pass's clear would.
@vertex
fn vs_clear(@builtin(vertex_index) i: u32) -> @builtin(position) vec4<f32> {
    let p = vec2<f32>(f32((i << 1u) & 2u), f32(i & 2u));
    return vec4<f32>(p * 4.0 - 1.0, 0.5, 1.0);
}

@fragment
fn fs_clear() -> @builtin(frag_depth) f32 {
    return 1.0;
}
