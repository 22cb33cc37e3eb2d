// The shadow pass of a paged plan, batched (src/render/shadow_pass.rs, `encode_batched`): one
// instanced draw per run of casters, an instance per page the run's casters are culled to,
// instead of one draw per page and run. Instance `i` draws into `page_draws[instance_draw[i]]`
// (its page's clip matrix and rectangle); the page's rectangle is kept by four clip distances
// instead of a scissor (the viewport is the whole atlas, as for the scissored draws). The page's
// edges lie on texel edges and texels are covered where their centres are inside, so a clipped
// triangle covers the texels the scissor would have left it, at the same depth (the clipped
// polygon is on the triangle's plane). Loaded after shadow.wgsl, with `enable clip_distances;`
// first (shaders.rs); needs the device's CLIP_DISTANCES feature, else the scissored draws run.

// One draw of `ShadowDrawUniform` (src/render/gpu.rs) at the uniform buffer's 256-byte stride.
struct PageDraw {
    clip_from_rel: mat4x4<f32>,
    origin: vec4<f32>,
    // Left, right, bottom, top in atlas NDC.
    rect: vec4<f32>,
    pad: array<vec4<f32>, 10>,
}

@group(0) @binding(1) var<storage, read> page_draws: array<PageDraw>;
// Per instance, the draw it draws into.
@group(0) @binding(2) var<storage, read> instance_draw: array<u32>;
// The rectangles cleared first over a kept atlas (cached pages), in atlas NDC as `rect`.
@group(0) @binding(3) var<storage, read> clear_rects: array<vec4<f32>>;

struct PagedOut {
    @builtin(position) clip: vec4<f32>,
    @builtin(clip_distances) inside: array<f32, 4>,
    @location(0) depth: f32,
}

fn paged_vertex(position: vec3<f32>, instance: u32) -> PagedOut {
    let d = page_draws[instance_draw[instance]];
    let clip = d.clip_from_rel * vec4<f32>(position - d.origin.xyz, 1.0);
    var out: PagedOut;
    out.clip = vec4<f32>(clip.xy, 0.5 * clip.w, clip.w);
    // x / w in [left, right], y / w in [bottom, top] (w > 0 inside the clip volume).
    out.inside[0] = clip.x - d.rect.x * clip.w;
    out.inside[1] = d.rect.y * clip.w - clip.x;
    out.inside[2] = clip.y - d.rect.z * clip.w;
    out.inside[3] = d.rect.w * clip.w - clip.y;
    out.depth = clip.z;
    return out;
}

@vertex
fn vs_shadow_paged(
    @location(0) position: vec3<f32>,
    @builtin(instance_index) instance: u32,
) -> PagedOut {
    return paged_vertex(position, instance);
}

@fragment
fn fs_shadow_paged(@location(0) depth: f32) -> @builtin(frag_depth) f32 {
    return clamp(depth, 0.0, 1.0);
}

struct PagedMaskedOut {
    @builtin(position) clip: vec4<f32>,
    @builtin(clip_distances) inside: array<f32, 4>,
    @location(0) depth: f32,
    @location(1) uv: vec2<f32>,
    @location(2) @interpolate(flat) material: u32,
}

@vertex
fn vs_shadow_masked_paged(
    @location(0) position: vec3<f32>,
    @location(1) uv: vec2<f32>,
    @location(2) material: u32,
    @builtin(instance_index) instance: u32,
) -> PagedMaskedOut {
    let s = paged_vertex(position, instance);
    var out: PagedMaskedOut;
    out.clip = s.clip;
    out.inside = s.inside;
    out.depth = s.depth;
    out.uv = uv;
    out.material = material;
    return out;
}

@fragment
fn fs_shadow_masked_paged(
    @location(0) depth: f32,
    @location(1) uv: vec2<f32>,
    @location(2) @interpolate(flat) material: u32,
) -> @builtin(frag_depth) f32 {
    let base = base_color_at(material, uv);
    if (masked_out(material, base.a)) {
        discard;
    }
    return clamp(depth, 0.0, 1.0);
}

// The clears, one instance a rectangle: two triangles over it at the far depth (the pipeline
// writes whatever is there).
@vertex
fn vs_clear_paged(
    @builtin(vertex_index) v: u32,
    @builtin(instance_index) instance: u32,
) -> @builtin(position) vec4<f32> {
    let r = clear_rects[instance];
    // Corners 0, 1, 2, 2, 1, 3 of (left, bottom), (right, bottom), (left, top), (right, top).
    let corner = array<u32, 6>(0u, 1u, 2u, 2u, 1u, 3u)[v];
    let x = select(r.x, r.y, (corner & 1u) != 0u);
    let y = select(r.z, r.w, (corner & 2u) != 0u);
    return vec4<f32>(x, y, 0.5, 1.0);
}

@fragment
fn fs_clear_paged() -> @builtin(frag_depth) f32 {
    return 1.0;
}
