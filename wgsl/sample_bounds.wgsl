// The bounds of the visible pixels per subdivision (compute), for plans fitted to the pixels
// they serve (src/math/samples.rs, src/render/sample_bounds.rs). Each pixel's surface point is
// rebuilt from the depth buffer, bracketed by the depth value's rounding (2 ulps either way),
// and counted in every subdivision whose selection planes hold it within a tolerance (the main
// pass selects on interpolated positions, so a pixel on a seam counts on both sides). Per
// subdivision: the range of the texel coordinates in its own warp, of the light depth and of
// the view depth, and the count. Each thread runs over a TILE x TILE block of pixels, keeping
// the bounds of the subdivision its pixels select in registers; reduced within the workgroup
// by atomics (once per run of pixels of one subdivision), then one global atomic per word.

@group(0) @binding(0) var<uniform> frame: Frame;
@group(0) @binding(1) var<uniform> subdivisions: array<Subdivision, MAX_SUBDIVISIONS>;
@group(0) @binding(2) var depth: texture_depth_2d;

struct SampleFrame {
    // Eye-relative position from camera clip space.
    rel_from_clip: mat4x4<f32>,
    // xyz: the eye in eye-relative space (the f32 rounding of its position); w: unused.
    eye: vec4<f32>,
    // x: near, y: far, z: relative selection tolerance, w: tiles per side to mark the pages
    // the pixels need in (cs_mark).
    params: vec4<f32>,
}
@group(0) @binding(3) var<uniform> sample_frame: SampleFrame;

// WORDS per subdivision: 0, 1 texel x min, max; 2, 3 texel y; 4, 5 light depth (eye-relative);
// 6, 7 view depth; 8 pixels; 9 unused. Bounds as order-preserving keys (see `key`): the minima
// cleared to 0xffffffff, the maxima and the count to 0. Must match src/render/sample_bounds.rs.
const WORDS: u32 = 10u;
@group(0) @binding(4) var<storage, read_write> bounds: array<atomic<u32>, 320>;

var<workgroup> local: array<atomic<u32>, 320>;

// The marking pass of pages (src/math/pages, `cs_mark`: a dispatch of its own, whose `frame`
// and `subdivisions` are those of the plan to mark, which may be another than the plan drawn:
// the demo marks the plan it will draw next). Per subdivision and tile, TILE_WORDS (4) words:
// the largest needs n_x, n_y of the pixels selecting it (positive f32 bits order as the floats
// do), then the masks of the columns and of the rows of its CELLS x CELLS cells they lie in;
// cleared to 0. Tile (a, b) of subdivision i at TILE_WORDS ((i G + b) G + a). Must match
// src/render/sample_bounds.rs.
@group(0) @binding(5) var<storage, read_write> marks: array<atomic<u32>>;

// Where eye-relative p, of view depth z, lies in subdivision i's rectangle (uv in [0, 1]^2
// over it) and the need of its pixel: the per-axis errors m_x, m_y of i's own rectangle, each
// times the texel's largest extent over its larger width (so that a page scaled alike on both
// axes bounds the headline m, src/math/pages/mod.rs); n 0 where p is not marked (behind the
// warp, outside the rectangle beyond its slack, or a need that is not finite).
struct Need {
    uv: vec2<f32>,
    n: vec2<f32>,
}

fn need_at(i: u32, p: vec3<f32>, z: f32) -> Need {
    let none = Need(vec2<f32>(0.0), vec2<f32>(0.0));
    let sub = subdivisions[i];
    let c = sub.clip_from_rel * vec4<f32>(p, 1.0);
    if c.w <= 0.0 {
        return none;
    }
    let t = vec2<f32>(c.x / c.w * 0.5 + 0.5, 0.5 - 0.5 * c.y / c.w) * frame.atlas.x;
    let wh = max(sub.rect.zw, vec2<f32>(1.0));
    let uv = (t - sub.rect.xy) / wh;
    let slack = vec2<f32>(FALLBACK_TEXELS) / wh;
    if any(uv < -slack) || any(uv > vec2<f32>(1.0) + slack) {
        return none;
    }
    let grads = texel_gradients(sub.clip_from_rel, p, frame.atlas.x);
    let widths = texel_widths(grads);
    let shear = texel_extent(grads) / max(max(widths.x, widths.y), 1e-30);
    let pixel = max(z * frame.camera_pos.w, 1e-30);
    let n = widths / pixel * shear;
    if !(n.x > 0.0 && n.y > 0.0 && n.x < 1e30 && n.y < 1e30) {
        return none;
    }
    return Need(uv, n);
}

// Marks the tiles of subdivision i that hold the marked ones of `a` and `b` (the two ends of a
// pixel's depth interval, or one twice) with their larger need: every tile within MARK_TEXELS
// (common.wgsl) of either point (the main pass interpolates the point that this pass rebuilds
// from the depth buffer, and takes a neighbour's page only within that distance). One pass of
// atomics for both ends, which lie a rounding apart: the box of both ends' tiles, each at the
// larger of the two needs (where the ends lie tiles apart, far from the eye, the box also
// takes the tiles at its other corners).
fn mark(i: u32, a: Need, b: Need, g: u32) {
    let ok_a = a.n.x > 0.0;
    let ok_b = b.n.x > 0.0;
    if !ok_a && !ok_b {
        return;
    }
    let gf = f32(g);
    let wh = max(subdivisions[i].rect.zw, vec2<f32>(1.0));
    let reach = vec2<f32>(MARK_TEXELS) / wh * gf;
    let uv_lo = min(select(b.uv, a.uv, ok_a), select(a.uv, b.uv, ok_b));
    let uv_hi = max(select(b.uv, a.uv, ok_a), select(a.uv, b.uv, ok_b));
    let n = max(select(vec2<f32>(0.0), a.n, ok_a), select(vec2<f32>(0.0), b.n, ok_b));
    // The box in tiles, and each tile's cells it covers.
    let box_lo = uv_lo * gf - reach;
    let box_hi = uv_hi * gf + reach;
    let lo = vec2<u32>(clamp(floor(box_lo), vec2<f32>(0.0), vec2<f32>(gf - 1.0)));
    let hi = vec2<u32>(clamp(floor(box_hi), vec2<f32>(0.0), vec2<f32>(gf - 1.0)));
    for (var y = lo.y; y <= hi.y; y = y + 1u) {
        let rows = cell_bits(box_lo.y - f32(y), box_hi.y - f32(y));
        for (var x = lo.x; x <= hi.x; x = x + 1u) {
            let at = TILE_WORDS * ((i * g + y) * g + x);
            if at + 3u < arrayLength(&marks) {
                atomicMax(&marks[at], bitcast<u32>(n.x));
                atomicMax(&marks[at + 1u], bitcast<u32>(n.y));
                atomicOr(&marks[at + 2u], cell_bits(box_lo.x - f32(x), box_hi.x - f32(x)));
                atomicOr(&marks[at + 3u], rows);
            }
        }
    }
}

// Words per tile of the marks: the need's two and the cells' columns and rows (TILE_WORDS in
// src/render/sample_bounds.rs).
const TILE_WORDS: u32 = 4u;

// The cells of a tile (CELLS of them, common.wgsl) that the range [a, b] (in tiles from the
// tile's corner) covers, as bits: cells floor(a CELLS) to floor(b CELLS), clamped to the tile.
fn cell_bits(a: f32, b: f32) -> u32 {
    let top = f32(CELLS) - 1.0;
    let lo = u32(clamp(floor(a * f32(CELLS)), 0.0, top));
    let hi = u32(clamp(floor(b * f32(CELLS)), 0.0, top));
    // Bits lo..=hi (for hi = 31, 2 << 31 wraps to 0 and 0 - 1 to every bit).
    return ((2u << hi) - 1u) & ~((1u << lo) - 1u);
}

// An f32 as a u32 that orders as the floats do (negative ones too).
fn key(f: f32) -> u32 {
    let b = bitcast<u32>(f);
    if (b & 0x80000000u) != 0u {
        return ~b;
    }
    return b | 0x80000000u;
}

// View depth of a [0, 1] depth value, as 1 - d to keep the far end's digits.
fn view_depth(d: f32) -> f32 {
    let n = sample_frame.params.x;
    let f = sample_frame.params.y;
    return n * f / (f * (1.0 - d) + d * n);
}

// The two ends of pixel px's depth interval (eye-relative points and their view depths): the
// ray through its centre, at the depth buffer's value d 2 ulps either way ([0, 1] floats order
// as their bits), within [0, 1].
struct PixelEnds {
    p_a: vec3<f32>,
    z_a: f32,
    p_b: vec3<f32>,
    z_b: f32,
}

fn pixel_ends(px: vec2<u32>, size: vec2<u32>, d: f32) -> PixelEnds {
    let ndc = vec2<f32>(
        (f32(px.x) + 0.5) / f32(size.x) * 2.0 - 1.0,
        1.0 - (f32(px.y) + 0.5) / f32(size.y) * 2.0,
    );
    // The ray through the pixel's centre, as the point of view depth 1 on it.
    let h = sample_frame.rel_from_clip * vec4<f32>(ndc, 0.0, 1.0);
    let eye = sample_frame.eye.xyz;
    let dir = (h.xyz / h.w - eye) / sample_frame.params.x;
    let bits = bitcast<u32>(max(d, 0.0));
    let z_a = view_depth(bitcast<f32>(select(0u, bits - 2u, bits >= 2u)));
    let z_b = view_depth(min(bitcast<f32>(bits + 2u), 1.0));
    return PixelEnds(eye + dir * z_a, z_a, eye + dir * z_b, z_b);
}

// A thread's running bounds of one subdivision over the pixels of its tile: pixels next to
// each other mostly select the same subdivision, so the workgroup's atomics are taken once per
// run of pixels, not once per pixel.
struct Run {
    sub: u32,
    lo: vec4<f32>,
    hi: vec4<f32>,
    pixels: u32,
}

fn empty_run() -> Run {
    return Run(0xffffffffu, vec4<f32>(3.0e38), vec4<f32>(-3.0e38), 0u);
}

// The texel coordinates, light depth and view depth of eye-relative p in subdivision i, as
// (tx, ty, w, z). p is in i's region (within the tolerance), where the warp's W > 0.
fn point_bounds(i: u32, p: vec3<f32>, z: f32) -> vec4<f32> {
    let c = subdivisions[i].clip_from_rel * vec4<f32>(p, 1.0);
    let r = frame.atlas.x;
    let tx = (c.x / c.w * 0.5 + 0.5) * r;
    let ty = (0.5 - 0.5 * c.y / c.w) * r;
    return vec4<f32>(tx, ty, dot(frame.light_dir.xyz, p), z);
}

fn flush(run: Run) {
    if run.pixels == 0u {
        return;
    }
    let base = run.sub * WORDS;
    atomicMin(&local[base + 0u], key(run.lo.x));
    atomicMax(&local[base + 1u], key(run.hi.x));
    atomicMin(&local[base + 2u], key(run.lo.y));
    atomicMax(&local[base + 3u], key(run.hi.y));
    atomicMin(&local[base + 4u], key(run.lo.z));
    atomicMax(&local[base + 5u], key(run.hi.z));
    atomicMin(&local[base + 6u], key(run.lo.w));
    atomicMax(&local[base + 7u], key(run.hi.w));
    atomicAdd(&local[base + 8u], run.pixels);
}

// Adds the pixel (its two bracketing points) to subdivision i's run, flushing the run of
// another subdivision first.
fn add(run: ptr<function, Run>, i: u32, p_a: vec3<f32>, z_a: f32, p_b: vec3<f32>, z_b: f32) {
    if i != (*run).sub {
        flush(*run);
        *run = empty_run();
        (*run).sub = i;
    }
    let a = point_bounds(i, p_a, z_a);
    let b = point_bounds(i, p_b, z_b);
    (*run).lo = min((*run).lo, min(a, b));
    (*run).hi = max((*run).hi, max(a, b));
    (*run).pixels = (*run).pixels + 1u;
}

// Pixels per thread along each axis: a workgroup covers (8 TILE) x (8 TILE) pixels
// (`TILE` in src/render/sample_bounds.rs).
const TILE: u32 = 4u;

@compute @workgroup_size(8, 8)
fn cs_sample_bounds(
    @builtin(global_invocation_id) gid: vec3<u32>,
    @builtin(local_invocation_index) li: u32,
) {
    for (var k = li; k < 320u; k = k + 64u) {
        let word = k % WORDS;
        let is_min = word < 8u && word % 2u == 0u;
        atomicStore(&local[k], select(0u, 0xffffffffu, is_min));
    }
    workgroupBarrier();
    let size = textureDimensions(depth);
    let count = min(frame.counts.x, MAX_SUBDIVISIONS);
    var run = empty_run();
    for (var t = 0u; t < TILE * TILE; t = t + 1u) {
        let px = gid.xy * TILE + vec2<u32>(t % TILE, t / TILE);
        if px.x >= size.x || px.y >= size.y {
            continue;
        }
        let d = textureLoad(depth, vec2<i32>(px), 0);
        if d >= 1.0 {
            continue;
        }
        let e = pixel_ends(px, size, d);
        let p_a = e.p_a;
        let z_a = e.z_a;
        let p_b = e.p_b;
        let z_b = e.z_b;
        let tol = sample_frame.params.z * length(p_b - sample_frame.eye.xyz);
        // Every subdivision, a group at a time (groups that cannot hold the pixel skipped).
        var i = 0u;
        loop {
            if i >= count {
                break;
            }
            let end = clamp(subdivisions[i].group.x, i + 1u, count);
            // The group's shared planes bound each member's score from above: where both ends
            // lie farther than tol outside them, no member holds the pixel.
            let shared_a = shared_score(i, p_a);
            let shared_b = shared_score(i, p_b);
            if max(shared_a, shared_b) >= -tol {
                for (var j = i; j < end; j = j + 1u) {
                    let score_a = min(shared_a, split_score(j, p_a));
                    let score_b = min(shared_b, split_score(j, p_b));
                    if max(score_a, score_b) >= -tol {
                        add(&run, j, p_a, z_a, p_b, z_b);
                    }
                }
            }
            i = end;
        }
        // A pixel that takes the fallback counts in it too (its planes hold nothing): the
        // fallback's piece brings back the pixels no fitted region held.
        let fallback = frame.counts.y;
        if fallback > 0u && fallback <= count && select_subdivision(p_b, count) + 1u == fallback {
            add(&run, fallback - 1u, p_a, z_a, p_b, z_b);
        }
    }
    flush(run);
    workgroupBarrier();
    for (var k = li; k < 320u; k = k + 64u) {
        let sub = k / WORDS;
        let word = k % WORDS;
        if sub >= count || atomicLoad(&local[sub * WORDS + 8u]) == 0u || word == 9u {
            continue;
        }
        let v = atomicLoad(&local[k]);
        if word == 8u {
            atomicAdd(&bounds[k], v);
        } else if word % 2u == 0u {
            atomicMin(&bounds[k], v);
        } else {
            atomicMax(&bounds[k], v);
        }
    }
}

// The marking pass (see `marks`): one thread per pixel, its surface point rebuilt from the
// depth buffer as `cs_sample_bounds` does (both bracketing points marked).
@compute @workgroup_size(8, 8)
fn cs_mark(@builtin(global_invocation_id) gid: vec3<u32>) {
    let size = textureDimensions(depth);
    let g = u32(sample_frame.params.w);
    let count = min(frame.counts.x, MAX_SUBDIVISIONS);
    if gid.x >= size.x || gid.y >= size.y || g == 0u || count == 0u {
        return;
    }
    let d = textureLoad(depth, vec2<i32>(gid.xy), 0);
    if d >= 1.0 {
        return;
    }
    let e = pixel_ends(gid.xy, size, d);
    let p_a = e.p_a;
    let z_a = e.z_a;
    let p_b = e.p_b;
    let z_b = e.z_b;
    // The pixel marks in every subdivision the sample reduction counts it in (within
    // SELECT_TOLERANCE of its planes), each end of its depth interval: the main pass
    // interpolates the point, and on a seam (where faces, splits or levels meet) it may select
    // any of them.
    let fallback = frame.counts.y;
    let tol = sample_frame.params.z * length(p_b - sample_frame.eye.xyz);
    // Whether some region holds each end (its planes' choice is then marked here, or is the
    // fallback, which is not marked).
    var held_a = false;
    var held_b = false;
    var i = 0u;
    loop {
        if i >= count {
            break;
        }
        let end = clamp(subdivisions[i].group.x, i + 1u, count);
        let shared_a = shared_score(i, p_a);
        let shared_b = shared_score(i, p_b);
        if max(shared_a, shared_b) >= -tol {
            for (var j = i; j < end; j = j + 1u) {
                let score_a = min(shared_a, split_score(j, p_a));
                let score_b = min(shared_b, split_score(j, p_b));
                held_a = held_a || score_a >= 0.0;
                held_b = held_b || score_b >= 0.0;
                if j + 1u != fallback && max(score_a, score_b) >= -tol {
                    mark(j, need_at(j, p_a, z_a), need_at(j, p_b, z_b), g);
                }
            }
        }
        i = end;
    }
    // And where an end that no region holds selects (a point a rounding outside every region
    // takes the nearest), unless marked above.
    if !held_a {
        let s_a = select_subdivision(p_a, count);
        let marked = max(selection_score(s_a, p_a), selection_score(s_a, p_b)) >= -tol;
        if s_a + 1u != fallback && !marked {
            let a = need_at(s_a, p_a, z_a);
            mark(s_a, a, a, g);
        }
    }
    if !held_b {
        let s_b = select_subdivision(p_b, count);
        let marked = max(selection_score(s_b, p_a), selection_score(s_b, p_b)) >= -tol;
        if s_b + 1u != fallback && !marked {
            let b = need_at(s_b, p_b, z_b);
            mark(s_b, b, b, g);
        }
    }
}
