// Shimmer probes (compute): each probe is a world point on a receiver, classified by the shadow
// lookup of the main pass (wgsl/lookup.wgsl) each frame; the changes since the previous frame
// are counted. Fixed probes (the bench) are uploaded once; live probes (the browser's figure and
// shimmer view) are captured from each frame's depth buffer by cs_capture, after cs_probe has
// compared the previous frame's with this frame's map. Must match src/render/shimmer.rs.

// The PCF kernel of the soft value (as the main pass's PCF_RADIUS).
override PCF_RADIUS: i32 = 1;

@group(0) @binding(0) var<uniform> frame: Frame;
@group(0) @binding(1) var<uniform> subdivisions: array<Subdivision, MAX_SUBDIVISIONS>;
@group(0) @binding(2) var atlas_depth: texture_depth_2d;
// Bilinear comparisons (PCF), as the main pass.
@group(0) @binding(3) var atlas_compare: sampler_comparison;
// Nearest comparison: the hard test, one texel.
@group(0) @binding(4) var atlas_nearest: sampler_comparison;
// The main pass's depth buffer: whether a probe is seen this frame.
@group(0) @binding(5) var main_depth: texture_depth_2d;

struct ProbeFrame {
    // Eye-relative position from camera clip space (cs_capture).
    rel_from_clip: mat4x4<f32>,
    // x: probes, y: 1 on the first frame (no previous state), z: width of the capture grid
    // (live probes), w: its stride, pixels per grid cell on each axis.
    counts: vec4<u32>,
    // x: camera near, y: camera far, z: relative depth tolerance of "seen", w: unused.
    depth: vec4<f32>,
}
@group(0) @binding(6) var<uniform> probe: ProbeFrame;
// Two per probe: (world position, exact visibility 1 lit / 0 shadowed), (normal, 0; -1 where
// there is no probe: a captured pixel without geometry).
@group(0) @binding(7) var<storage, read_write> probes: array<vec4<f32>>;
// Per probe, the previous frame's: x flags (bit 0 seen, 1 hard lit, 2 exactly lit, 3 flipped
// in the last comparison), y the PCF value's bits.
@group(0) @binding(8) var<storage, read_write> state: array<vec2<u32>>;
// 0: probes seen in both frames, 1: of those, hard flips, 2: hard flips where the exact
// visibility did not change, 3: exact changes, 4: sum of |PCF change| x 1024, 5: probes seen.
@group(0) @binding(9) var<storage, read_write> counts: array<atomic<u32>, 8>;
// A paged plan's page table (wgsl/pages.wgsl).
@group(0) @binding(10) var page_table: texture_2d<f32>;

fn linear_depth(z_ndc: f32) -> f32 {
    let n = probe.depth.x;
    let f = probe.depth.y;
    return n * f / (f - z_ndc * (f - n));
}

// Whether eye-relative point p is in the camera's image and not hidden behind what was drawn.
fn seen(p: vec3<f32>) -> bool {
    let c = frame.clip_from_rel * vec4<f32>(p, 1.0);
    if (c.w <= 0.0) {
        return false;
    }
    let ndc = c.xyz / c.w;
    if (any(abs(ndc.xy) > vec2<f32>(1.0)) || ndc.z < 0.0 || ndc.z > 1.0) {
        return false;
    }
    let size = vec2<f32>(frame.atlas.z, frame.atlas.w);
    let px = vec2<f32>(ndc.x * 0.5 + 0.5, 0.5 - 0.5 * ndc.y) * size;
    let texel = vec2<i32>(clamp(floor(px), vec2<f32>(0.0), size - vec2<f32>(1.0)));
    let drawn = textureLoad(main_depth, texel, 0);
    if (drawn >= 1.0) {
        return false;
    }
    let z = linear_depth(ndc.z);
    return abs(z - linear_depth(drawn)) <= probe.depth.z * z;
}

struct Class {
    hard: u32,
    soft: f32,
}

// The hard test and PCF value of world point `world` with normal `n` in this frame's map.
fn classify(world: vec3<f32>, n: vec3<f32>) -> Class {
    let p = world - frame.camera_pos.xyz;
    let to_light = -frame.light_dir.xyz;
    let count = frame.counts.x;
    if (dot(n, to_light) <= 0.0) {
        // Facing away from the light: in its own shadow, whatever the map says.
        return Class(0u, 0.0);
    }
    if (count == 0u) {
        return Class(1u, 1.0);
    }
    let i = select_subdivision(p, count);
    // In a paged plan, the page of the probe's tile, as the main pass reads it.
    let map = page_map(i, p);
    let g = texel_gradients(map.clip_from_rel, p, frame.atlas.x);
    let l = lookup_at(map, p, n, to_light, g);
    let t = tap(map, l, 0, 0);
    let lit = textureSampleCompareLevel(atlas_depth, atlas_nearest, t.texel * frame.atlas.y, t.depth);
    return Class(select(0u, 1u, lit > 0.5), pcf(map, l, PCF_RADIUS));
}

@compute @workgroup_size(64)
fn cs_probe(
    @builtin(global_invocation_id) gid: vec3<u32>,
    @builtin(num_workgroups) nwg: vec3<u32>,
) {
    // A 2D dispatch where one dimension cannot hold the probes' workgroups.
    let k = gid.x + gid.y * nwg.x * 64u;
    if (k >= probe.counts.x) {
        return;
    }
    let pw = probes[2u * k];
    let nw = probes[2u * k + 1u];
    let c = classify(pw.xyz, normalize(nw.xyz));
    let visible = nw.w >= 0.0 && seen(pw.xyz - frame.camera_pos.xyz);
    let exact = select(0u, 1u, pw.w > 0.5);
    var flags = select(0u, 1u, visible) | (c.hard << 1u) | (exact << 2u);
    let prev = state[k];
    if (visible) {
        atomicAdd(&counts[5], 1u);
    }
    if (visible && probe.counts.y == 0u && (prev.x & 1u) == 1u) {
        atomicAdd(&counts[0], 1u);
        let flip = ((prev.x >> 1u) & 1u) != c.hard;
        let exact_flip = ((prev.x >> 2u) & 1u) != exact;
        if (flip) {
            flags = flags | 8u;
            atomicAdd(&counts[1], 1u);
            if (!exact_flip) {
                atomicAdd(&counts[2], 1u);
            }
        }
        if (exact_flip) {
            atomicAdd(&counts[3], 1u);
        }
        atomicAdd(&counts[4], u32(round(abs(c.soft - bitcast<f32>(prev.y)) * 1024.0)));
    }
    state[k] = vec2<u32>(flags, bitcast<u32>(c.soft));
}

// The eye-relative position drawn at pixel `px` (w < 0: nothing drawn there).
fn drawn_at(px: vec2<i32>) -> vec4<f32> {
    let size = vec2<i32>(i32(frame.atlas.z), i32(frame.atlas.w));
    let q = clamp(px, vec2<i32>(0), size - vec2<i32>(1));
    let d = textureLoad(main_depth, q, 0);
    let uv = (vec2<f32>(q) + vec2<f32>(0.5)) / vec2<f32>(size);
    let h = probe.rel_from_clip * vec4<f32>(uv.x * 2.0 - 1.0, 1.0 - uv.y * 2.0, d, 1.0);
    return vec4<f32>(h.xyz / h.w, select(1.0, -1.0, d >= 1.0));
}

// The position step along one image axis at c: to the neighbour `a` one pixel along the axis
// (`sign` its direction) or from `b` one pixel against it, whichever is nearer c in depth (so
// an edge does not bend the normal); a neighbour with nothing drawn is not used. Zero when
// neither can be.
fn axis_step(c: vec4<f32>, a: vec4<f32>, b: vec4<f32>, sign: f32) -> vec3<f32> {
    let z = length(c.xyz);
    let da = select(3.0e38, abs(length(a.xyz) - z), a.w >= 0.0);
    let db = select(3.0e38, abs(length(b.xyz) - z), b.w >= 0.0 && any(b.xyz != c.xyz));
    if (da >= 3.0e38 && db >= 3.0e38) {
        return vec3<f32>(0.0);
    }
    return sign * select(c.xyz - b.xyz, a.xyz - c.xyz, da <= db);
}

// Live probes: the surface drawn at every pixel of this frame becomes a probe, its normal from
// the neighbouring pixels' positions (the nearer in depth on each axis, so an edge does not
// bend it), classified in this frame's map for the next frame to compare with.
@compute @workgroup_size(8, 8)
fn cs_capture(@builtin(global_invocation_id) gid: vec3<u32>) {
    let w = probe.counts.z;
    if (gid.x >= w || gid.x + gid.y * w >= probe.counts.x) {
        return;
    }
    let k = gid.x + gid.y * w;
    let px = vec2<i32>(gid.xy * probe.counts.w);
    let size = vec2<i32>(i32(frame.atlas.z), i32(frame.atlas.w));
    let c = drawn_at(px);
    // One step to each side along each axis, toward the inside at the image's border.
    let sx = select(1, -1, px.x + 1 >= size.x);
    let sy = select(1, -1, px.y + 1 >= size.y);
    let ex = axis_step(c, drawn_at(px + vec2<i32>(sx, 0)), drawn_at(px - vec2<i32>(sx, 0)), f32(sx));
    let ey = axis_step(c, drawn_at(px + vec2<i32>(0, sy)), drawn_at(px - vec2<i32>(0, sy)), f32(sy));
    var n = cross(ex, ey);
    if (c.w < 0.0 || !(length(n) > 0.0)) {
        // Nothing drawn, or no surface to take a normal of: no probe.
        probes[2u * k + 1u] = vec4<f32>(0.0, 1.0, 0.0, -1.0);
        state[k] = vec2<u32>(0u, 0u);
        return;
    }
    n = normalize(n);
    if (dot(n, -c.xyz) < 0.0) {
        n = -n;
    }
    let world = c.xyz + frame.camera_pos.xyz;
    probes[2u * k] = vec4<f32>(world, 0.0);
    probes[2u * k + 1u] = vec4<f32>(n, 0.0);
    let cl = classify(world, n);
    state[k] = vec2<u32>(1u | (cl.hard << 1u), bitcast<u32>(cl.soft));
}
