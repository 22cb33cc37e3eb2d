// Main pass: diffuse + ambient shading with the shadow lookup, and the debug views.

// 0 final, 1 subdivisions, 2 texels, 3 error. Pipeline constants: the branches of views that
// are off are compiled out.
override VIEW: u32 = 0u;
// PCF kernel radius in texels: 0 (one comparison), 1 (3x3), 2 (5x5).
override PCF_RADIUS: i32 = 0;
// Set when the target is not an sRGB format (egui's user textures in the browser): the shader
// then encodes to sRGB itself.
override ENCODE_SRGB: bool = false;
// False: no shadow lookup at all (the "shadows off" setting).
override SHADOWS: bool = true;
// The textured entry points: whether the objects drawn are alpha-masked (wgsl/material.wgsl).
override ALPHA_TEST: bool = false;

@group(0) @binding(0) var<uniform> frame: Frame;
@group(0) @binding(1) var<uniform> subdivisions: array<Subdivision, MAX_SUBDIVISIONS>;
@group(0) @binding(2) var atlas_depth: texture_depth_2d;
@group(0) @binding(3) var atlas_compare: sampler_comparison;
// A paged plan's page table (wgsl/pages.wgsl).
@group(0) @binding(4) var page_table: texture_2d<f32>;

struct VertexOut {
    @builtin(position) clip: vec4<f32>,
    // Eye-relative position (world minus the eye, see wgsl/common.wgsl).
    @location(0) rel: vec3<f32>,
    @location(1) normal: vec3<f32>,
    @location(2) color: vec3<f32>,
}

fn transform(position: vec3<f32>, normal: vec3<f32>, color: vec3<f32>) -> VertexOut {
    var out: VertexOut;
    // Eye-relative position (see wgsl/common.wgsl).
    out.rel = position - frame.camera_pos.xyz;
    out.clip = frame.clip_from_rel * vec4<f32>(out.rel, 1.0);
    out.normal = normal;
    out.color = color;
    return out;
}

@vertex
fn vs_main(
    @location(0) position: vec3<f32>,
    @location(1) normal: vec3<f32>,
    @location(2) color: vec3<f32>,
) -> VertexOut {
    return transform(position, normal, color);
}

// A vertex of a textured scene: the same, with its texture coordinate and material.
struct SurfaceOut {
    @builtin(position) clip: vec4<f32>,
    @location(0) rel: vec3<f32>,
    @location(1) normal: vec3<f32>,
    @location(2) color: vec3<f32>,
    @location(3) uv: vec2<f32>,
    @location(4) @interpolate(flat) material: u32,
}

@vertex
fn vs_surface(
    @location(0) position: vec3<f32>,
    @location(1) normal: vec3<f32>,
    @location(2) color: vec3<f32>,
    @location(3) uv: vec2<f32>,
    @location(4) material: u32,
) -> SurfaceOut {
    let v = transform(position, normal, color);
    return SurfaceOut(v.clip, v.rel, v.normal, v.color, uv, material);
}

// Fraction of light reaching p (1 lit, 0 shadowed) through `map`, whose texel coordinate
// gradients at p are g: wgsl/lookup.wgsl, with the pipeline's PCF kernel.
fn visibility(map: Map, p: vec3<f32>, n: vec3<f32>, to_light: vec3<f32>, g: TexelGradients) -> f32 {
    return pcf(map, lookup_at(map, p, n, to_light, g), PCF_RADIUS);
}

fn output(linear: vec3<f32>) -> vec4<f32> {
    if (ENCODE_SRGB) {
        return vec4<f32>(srgb_encode(linear), 1.0);
    }
    return vec4<f32>(linear, 1.0);
}

fn heat(m: f32) -> vec3<f32> {
    // log scale: m <= 1 green, m >= 10 red.
    let t = clamp(log2(max(m, 1e-6)) / log2(10.0), 0.0, 1.0);
    return mix(vec3<f32>(0.1, 0.8, 0.2), vec3<f32>(0.95, 0.1, 0.05), t)
        + vec3<f32>(0.6, 0.5, 0.0) * (1.0 - abs(2.0 * t - 1.0));
}

struct Shaded {
    color: vec4<f32>,
    // x: perspective aliasing error m (texel beam width / pixel beam width, worse axis),
    // y: image-space texel footprint in pixels (worse axis, includes projective aliasing),
    // z: shadow visibility in [0, 1], w: 1 (0 where nothing was drawn).
    measure: vec4<f32>,
}

// in shaded with albedo `base` (the vertex colour, times the texture where there is one).
fn shade(in: VertexOut, base: vec3<f32>) -> Shaded {
    let n = normalize(in.normal);
    let to_light = -frame.light_dir.xyz;
    let ambient = frame.camera_fwd.w;
    let diffuse = max(dot(n, to_light), 0.0);
    let count = frame.counts.x;
    // Texel coordinates and their screen derivatives, in uniform control flow.
    let selected = select_subdivision(in.rel, count);
    // In a paged plan, the page of the point's tile (the fallback where it has none).
    let map = page_map(selected, in.rel);
    let i = map.sub;
    let m_sub = map.clip_from_rel;
    let c = m_sub * vec4<f32>(in.rel, 1.0);
    let texel_xy = vec2<f32>(c.x / c.w * 0.5 + 0.5, 0.5 - 0.5 * c.y / c.w) * frame.atlas.x;
    let dx = dpdx(texel_xy);
    let dy = dpdy(texel_xy);
    var vis = 1.0;
    var albedo = base;
    var m = 0.0;
    var m_paper = 0.0;
    var m_image = 0.0;
    if (count > 0u) {
        let grads = texel_gradients(m_sub, in.rel, frame.atlas.x);
        if (SHADOWS && diffuse > 0.0) {
            vis = visibility(map, in.rel, n, to_light, grads);
        }
        let depth = dot(in.rel, frame.camera_fwd.xyz);
        let widths = texel_widths(grads);
        let pixel = max(depth * frame.camera_pos.w, 1e-30);
        m = texel_extent(grads) / pixel;
        m_paper = max(widths.x, widths.y) / pixel;
        // Pixels between adjacent iso-texel lines on screen: 1 / |screen gradient|.
        let gx = length(vec2<f32>(dx.x, dy.x));
        let gy = length(vec2<f32>(dx.y, dy.y));
        // Capped at 1e4 (the histogram's top): a surface parallel to the light has an
        // unbounded footprint.
        m_image = min(1.0 / max(min(gx, gy), 1e-30), 1e4);
        if (VIEW == 1u) {
            // A page's tint darkened on every other tile, so that the pages read apart.
            let tint = subdivisions[i].color.rgb * select(1.0, 0.65, map.page == 2u);
            albedo = mix(albedo, tint, 0.6);
        }
        if (VIEW == 2u) {
            let t = floor(texel_xy);
            let odd = (i32(t.x) + i32(t.y)) & 1;
            albedo = albedo * select(1.0, 0.45, odd == 1);
        }
    }
    let lit = ambient + (1.0 - ambient) * diffuse * vis;
    var out: Shaded;
    out.color = output(albedo * lit);
    if (VIEW == 3u && count > 0u) {
        out.color = output(heat(m) * (0.55 + 0.45 * lit));
    }
    // m (largest extent), image-space m, m (the paper's per-axis), 1 + visibility + 4 i with
    // i the subdivision (0 where nothing is drawn: the target's clear value). Must match
    // src/render/error.rs and platform::headless::MeasuredPixel.
    out.measure = vec4<f32>(m, m_image, m_paper, 1.0 + vis + 4.0 * f32(i));
    return out;
}

@fragment
fn fs_main(in: VertexOut) -> @location(0) vec4<f32> {
    return shade(in, in.color).color;
}

// A textured fragment: the vertex colour times the base colour texture; cut away where the
// pipeline tests alpha (ALPHA_TEST, masked objects only) and the material's mask says so.
fn shade_surface(in: SurfaceOut) -> Shaded {
    let base = base_color_at(in.material, in.uv);
    let s = shade(VertexOut(in.clip, in.rel, in.normal, in.color), in.color * base.rgb);
    if (ALPHA_TEST && masked_out(in.material, base.a)) {
        discard;
    }
    return s;
}

@fragment
fn fs_surface(in: SurfaceOut) -> @location(0) vec4<f32> {
    return shade_surface(in).color;
}

struct MeasuredOut {
    @location(0) color: vec4<f32>,
    @location(1) measure: vec4<f32>,
}

// The same shading plus the per-pixel measurement target (error statistics, ground truth).
@fragment
fn fs_measure(in: VertexOut) -> MeasuredOut {
    return measured(shade(in, in.color));
}

fn measured(s: Shaded) -> MeasuredOut {
    var out: MeasuredOut;
    out.color = s.color;
    out.measure = s.measure;
    return out;
}

@fragment
fn fs_measure_surface(in: SurfaceOut) -> MeasuredOut {
    return measured(shade_surface(in));
}
