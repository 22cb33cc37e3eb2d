// Smallest and largest depth-buffer value of the visible pixels (cleared pixels, depth 1, are
// sky), for fitting the shadow plan's near and far planes to what is seen (sample distribution
// shadow maps). Depths are in [0, 1], where the bits of an f32 order as the u32 they read as, so
// u32 atomics do the reduction: first within a workgroup, then one global atomic each.

@group(0) @binding(0) var depth: texture_depth_2d;
// [0]: smallest bits (cleared to 0xffffffff), [1]: largest bits (cleared to 0).
@group(0) @binding(1) var<storage, read_write> range: array<atomic<u32>, 2>;

var<workgroup> lo: atomic<u32>;
var<workgroup> hi: atomic<u32>;

@compute @workgroup_size(8, 8)
fn cs_depth_range(
    @builtin(global_invocation_id) gid: vec3<u32>,
    @builtin(local_invocation_index) li: u32,
) {
    if li == 0u {
        atomicStore(&lo, 0xffffffffu);
        atomicStore(&hi, 0u);
    }
    workgroupBarrier();
    let size = textureDimensions(depth);
    if gid.x < size.x && gid.y < size.y {
        let d = textureLoad(depth, vec2<i32>(gid.xy), 0);
        if d < 1.0 {
            let bits = bitcast<u32>(max(d, 0.0));
            atomicMin(&lo, bits);
            atomicMax(&hi, bits);
        }
    }
    workgroupBarrier();
    if li == 0u {
        let l = atomicLoad(&lo);
        if l != 0xffffffffu {
            atomicMin(&range[0], l);
            atomicMax(&range[1], atomicLoad(&hi));
        }
    }
}
