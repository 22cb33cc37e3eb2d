// Error statistics on the GPU: a histogram of log10(m) (and of the image-space footprint), the
// exact maxima, and per-workgroup sums for the means, from the main pass's measurement target.
// Must match src/render/error.rs.

const BINS: u32 = 512u;
// Bins per decade; bin b covers log10(m) in [b / 64 - 4, (b + 1) / 64 - 4).
const PER_DECADE: f32 = 64.0;
const LOG_MIN: f32 = -4.0;
// Subdivisions with a maximum of their own. Must match MAX_SUBDIVISIONS.
const SUBDIVISIONS: u32 = 32u;

// The main pass's measurement target: (m, image-space m, the paper's per-axis m,
// 1 + visibility + 4 i for the pixel's subdivision i), zero where nothing is drawn.
@group(0) @binding(0) var measure: texture_2d<f32>;
// [0, BINS): m; [BINS, 2 BINS): image-space m; [2 BINS, 3 BINS): the paper's m;
// 3 BINS + 0, 1, 2: max bits of each; 3 BINS + 3 + i: max bits of m in subdivision i.
@group(0) @binding(1) var<storage, read_write> hist: array<atomic<u32>>;
// One (sum m, sum image m, sum paper m, 0) per workgroup.
@group(0) @binding(2) var<storage, read_write> partial: array<vec4<f32>>;

var<workgroup> sums: array<vec4<f32>, 256>;

fn bin_of(m: f32) -> u32 {
    let b = floor((log2(max(m, 1e-30)) * 0.30103 - LOG_MIN) * PER_DECADE);
    return u32(clamp(b, 0.0, f32(BINS - 1u)));
}

@compute @workgroup_size(16, 16)
fn cs_error(
    @builtin(global_invocation_id) gid: vec3<u32>,
    @builtin(local_invocation_index) li: u32,
    @builtin(workgroup_id) wid: vec3<u32>,
    @builtin(num_workgroups) nwg: vec3<u32>,
) {
    let dims = textureDimensions(measure);
    var v = vec4<f32>(0.0);
    if (gid.x < dims.x && gid.y < dims.y) {
        let s = textureLoad(measure, vec2<i32>(gid.xy), 0);
        if (s.w > 0.5 && s.x > 0.0) {
            atomicAdd(&hist[bin_of(s.x)], 1u);
            atomicAdd(&hist[BINS + bin_of(s.y)], 1u);
            atomicAdd(&hist[2u * BINS + bin_of(s.z)], 1u);
            atomicMax(&hist[3u * BINS], bitcast<u32>(s.x));
            atomicMax(&hist[3u * BINS + 1u], bitcast<u32>(s.y));
            atomicMax(&hist[3u * BINS + 2u], bitcast<u32>(s.z));
            let i = min(u32(max(floor((s.w - 1.0) / 4.0), 0.0)), SUBDIVISIONS - 1u);
            atomicMax(&hist[3u * BINS + 3u + i], bitcast<u32>(s.x));
            v = vec4<f32>(s.xyz, 0.0);
        }
    }
    sums[li] = v;
    workgroupBarrier();
    for (var stride = 128u; stride > 0u; stride = stride >> 1u) {
        if (li < stride) {
            sums[li] = sums[li] + sums[li + stride];
        }
        workgroupBarrier();
    }
    if (li == 0u) {
        partial[wid.y * nwg.x + wid.x] = sums[0];
    }
}
