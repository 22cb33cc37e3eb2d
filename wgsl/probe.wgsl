// Shimmer probes (compute): each probe is a fixed world point on a receiver, classified by the
// shadow lookup of the main pass (wgsl/lookup.wgsl) each frame; the changes since the previous
// frame are counted. Must match src/render/shimmer.rs.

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
    // x: probes, y: 1 on the first frame (no previous state), z, w: unused.
    counts: vec4<u32>,
    // x: camera near, y: camera far, z: relative depth tolerance of "seen", w: unused.
    depth: vec4<f32>,
}
@group(0) @binding(6) var<uniform> probe: ProbeFrame;
// Two per probe: (world position, exact visibility 1 lit / 0 shadowed), (normal, 0).
@group(0) @binding(7) var<storage, read> probes: array<vec4<f32>>;
// Per probe, the previous frame's: x flags (bit 0 seen, 1 hard lit, 2 exactly lit), y the PCF
// value's bits.
@group(0) @binding(8) var<storage, read_write> state: array<vec2<u32>>;
// 0: probes seen in both frames, 1: of those, hard flips, 2: hard flips where the exact
// visibility did not change, 3: exact changes, 4: sum of |PCF change| x 1024, 5: probes seen.
@group(0) @binding(9) var<storage, read_write> counts: array<atomic<u32>, 8>;

fn linear_depth(z_ndc: f32) -> f32 {
    let n = probe.depth.x;
    let f = probe.depth.y;
    return n * f / (f - z_ndc * (f - n));
}

// Whether eye-relative point p is in the camera's image and not hidden behind what was drawn.
fn seen(p: vec3<f32>) -> bool {
    let c = frame.clip_from_world * vec4<f32>(p, 1.0);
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

@compute @workgroup_size(64)
fn cs_probe(@builtin(global_invocation_id) gid: vec3<u32>) {
    let k = gid.x;
    if (k >= probe.counts.x) {
        return;
    }
    let pw = probes[2u * k];
    let p = pw.xyz - frame.camera_pos.xyz;
    let n = normalize(probes[2u * k + 1u].xyz);
    let to_light = -frame.light_dir.xyz;
    let count = frame.counts.x;
    var hard = 1u;
    var soft = 1.0;
    if (dot(n, to_light) <= 0.0) {
        // Facing away from the light: in its own shadow, whatever the map says.
        hard = 0u;
        soft = 0.0;
    } else if (count > 0u) {
        let i = select_subdivision(p, count);
        let g = texel_gradients(subdivisions[i].clip_from_world, p, frame.atlas.x);
        let l = lookup_at(i, p, n, to_light, g);
        soft = pcf(i, l, PCF_RADIUS);
        let t = tap(i, l, 0, 0);
        let lit = textureSampleCompareLevel(atlas_depth, atlas_nearest, t.texel * frame.atlas.y, t.depth);
        hard = select(0u, 1u, lit > 0.5);
    }
    let visible = seen(p);
    let exact = select(0u, 1u, pw.w > 0.5);
    let flags = select(0u, 1u, visible) | (hard << 1u) | (exact << 2u);
    let prev = state[k];
    state[k] = vec2<u32>(flags, bitcast<u32>(soft));
    if (!visible) {
        return;
    }
    atomicAdd(&counts[5], 1u);
    if (probe.counts.y == 1u || (prev.x & 1u) == 0u) {
        return;
    }
    atomicAdd(&counts[0], 1u);
    let flip = ((prev.x >> 1u) & 1u) != hard;
    let exact_flip = ((prev.x >> 2u) & 1u) != exact;
    if (flip) {
        atomicAdd(&counts[1], 1u);
        if (!exact_flip) {
            atomicAdd(&counts[2], 1u);
        }
    }
    if (exact_flip) {
        atomicAdd(&counts[3], 1u);
    }
    atomicAdd(&counts[4], u32(round(abs(soft - bitcast<f32>(prev.y)) * 1024.0)));
}
