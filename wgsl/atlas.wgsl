// Atlas debug view: the depth atlas as an image, letterboxed into the viewport, each
// subdivision's rectangle at its own depth contrast and outlined in its colour.

// Set when the target is not an sRGB format (see main.wgsl).
override ENCODE_SRGB: bool = false;

@group(0) @binding(0) var<uniform> frame: Frame;
@group(0) @binding(1) var<uniform> subdivisions: array<Subdivision, MAX_SUBDIVISIONS>;
// The depth atlas read as unfilterable float (allowed for depth formats) through a nearest,
// non-comparing sampler. Not textureLoad: on WebGL2 a texel fetch uses the texture's own
// sampling state, whose default minification filter wants mipmaps the atlas does not have, so
// it read as incomplete (black); a sampler object makes the texture complete.
@group(0) @binding(2) var atlas_depth: texture_2d<f32>;
@group(0) @binding(3) var atlas_nearest: sampler;

@vertex
fn vs_atlas(@builtin(vertex_index) i: u32) -> @builtin(position) vec4<f32> {
    // One triangle covering the viewport.
    let uv = vec2<f32>(f32((i << 1u) & 2u), f32(i & 2u));
    return vec4<f32>(uv * 2.0 - 1.0, 0.0, 1.0);
}

@fragment
fn fs_atlas(@builtin(position) frag: vec4<f32>) -> @location(0) vec4<f32> {
    let viewport = frame.atlas.zw;
    let side = min(viewport.x, viewport.y);
    let origin = 0.5 * (viewport - vec2<f32>(side));
    let uv = (frag.xy - origin) / side;
    if (any(uv < vec2<f32>(0.0)) || any(uv >= vec2<f32>(1.0))) {
        return vec4<f32>(0.12, 0.12, 0.14, 1.0);
    }
    if (frame.counts.x == 0u) {
        // No subdivisions: the atlas holds nothing this frame.
        return vec4<f32>(0.3, 0.3, 0.32, 1.0);
    }
    let size = frame.atlas.x;
    let texel = uv * size;
    let d = textureSampleLevel(atlas_depth, atlas_nearest, (floor(texel) + 0.5) / size, 0.0).x;
    // Outside every rectangle: unused texels, dark.
    var color = vec3<f32>(0.08, 0.08, 0.1);
    if (frame.counts.z > 0u) {
        // A paged plan: the rectangles are virtual and the pages many; the depths at the
        // atlas's own contrast (the panel's atlas window outlines the pages).
        color = select(vec3<f32>(0.06 + 0.88 * d), vec3<f32>(0.32, 0.36, 0.44), d >= 1.0);
        if (ENCODE_SRGB) {
            return vec4<f32>(srgb_encode(color), 1.0);
        }
        return vec4<f32>(color, 1.0);
    }
    // Inside one: its depths stretched over the range of its casters (near dark, far light),
    // so each rectangle shows its own relief whatever the scene's depth range (one range for
    // the whole atlas left a city's near rectangles black); texels no caster reached (the
    // cleared 1) a flat blue-grey. Each outlined within 1.5 screen pixels of its border.
    let px = size / side;
    for (var i = 0u; i < frame.counts.x; i = i + 1u) {
        let r = subdivisions[i].rect;
        let inside = all(texel >= r.xy) && all(texel <= r.xy + r.zw);
        if (!inside) {
            continue;
        }
        let range = subdivisions[i].depth.xy;
        if (d >= 1.0) {
            color = vec3<f32>(0.32, 0.36, 0.44);
        } else {
            let t = clamp((d - range.x) / max(range.y - range.x, 1e-6), 0.0, 1.0);
            color = vec3<f32>(0.06 + 0.88 * t);
        }
        let edge = min(min(texel.x - r.x, r.x + r.z - texel.x), min(texel.y - r.y, r.y + r.w - texel.y));
        if (edge < 1.5 * px) {
            color = subdivisions[i].color.rgb;
        }
    }
    if (ENCODE_SRGB) {
        return vec4<f32>(srgb_encode(color), 1.0);
    }
    return vec4<f32>(color, 1.0);
}
