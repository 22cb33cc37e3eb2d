// Shared declarations, prepended to every pass's shader by src/render/shaders.rs.
// The structs must match src/render/gpu.rs (a test checks the layout with naga).

const MAX_SUBDIVISIONS: u32 = 32u;

// All positions on the GPU are relative to the eye ("eye-relative" space: world translated so
// that the eye is at the origin). The matrices get very large entries for faces seen nearly
// edge-on; in f32, applying them to absolute world positions loses the low digits that hold the
// shadow-map coordinates (acne near the camera), while eye-relative positions near the camera,
// where precision matters most, are small. Matrices and planes are translated in f64 on the CPU.

// Per frame. Must match `FrameUniform` in src/render/gpu.rs.
struct Frame {
    // Camera clip from eye-relative space.
    clip_from_rel: mat4x4<f32>,
    // xyz: eye position in world space (subtracted from vertex positions); w: pixel beam width
    // per unit of view depth, 2 tan(fov_y / 2) / height.
    camera_pos: vec4<f32>,
    // xyz: view direction; w: ambient light.
    camera_fwd: vec4<f32>,
    // xyz: direction the light travels; w: unused.
    light_dir: vec4<f32>,
    // x: constant, y: slope-scaled, z: normal-offset bias, all in texels of the local shadow map.
    bias: vec4<f32>,
    // x: atlas side in texels, y: its inverse, z, w: viewport width, height in pixels.
    atlas: vec4<f32>,
    // x: number of subdivisions; y: the fallback subdivision's index + 1 (0: none); z: tiles
    // per side of a paged plan's subdivisions (0: not paged, src/math/pages); w: unused.
    counts: vec4<u32>,
}

// One subdivision of the shadow plan. Must match `SubdivisionUniform` in src/render/gpu.rs.
struct Subdivision {
    // Atlas clip from eye-relative space.
    clip_from_rel: mat4x4<f32>,
    // Selection half-spaces in eye-relative space: inside where dot(n, p) + d >= 0 for all four.
    planes: array<vec4<f32>, 4>,
    // Atlas rectangle in texels: x, y, width, height.
    rect: vec4<f32>,
    // Tint for the subdivisions view.
    color: vec4<f32>,
    // x: one past the last subdivision of this one's group, the run that shares its first two
    // planes (an SSM face's wedge); in a paged plan with a coarse page for it, y: its atlas
    // x | y << 16, z: its width | height << 16, w: 1 (else 0, 0, 0).
    group: vec4<u32>,
    // x, y: the depth range of the casters drawn into the rectangle (their boxes), which the
    // atlas view stretches to full contrast; z, w: unused.
    depth: vec4<f32>,
}

// The map a lookup reads: a subdivision's own rectangle, or in a paged plan the page of the
// point's tile (`page_map` in wgsl/pages.wgsl).
struct Map {
    // Atlas clip from eye-relative space.
    clip_from_rel: mat4x4<f32>,
    // Atlas rectangle in texels: x, y, width, height.
    rect: vec4<f32>,
    // The subdivision whose texels these are (the fallback where a page is missing).
    sub: u32,
    // 0: the subdivision's own rectangle; 1 or 2: a page, by the parity of its tile (the
    // subdivisions view tints neighbouring pages apart).
    page: u32,
}

fn subdivision_map(i: u32) -> Map {
    return Map(subdivisions[i].clip_from_rel, subdivisions[i].rect, i, 0u);
}

// The smaller of subdivision i's first two plane values at p: the planes a group shares (see
// `select_by_planes`; an SSM face's wedge).
fn shared_score(i: u32, p: vec3<f32>) -> f32 {
    let p0 = subdivisions[i].planes[0];
    let p1 = subdivisions[i].planes[1];
    return min(dot(p0.xyz, p) + p0.w, dot(p1.xyz, p) + p1.w);
}

// The smaller of its last two (an SSM split's near and far planes).
fn split_score(i: u32, p: vec3<f32>) -> f32 {
    let p2 = subdivisions[i].planes[2];
    let p3 = subdivisions[i].planes[3];
    return min(dot(p2.xyz, p) + p2.w, dot(p3.xyz, p) + p3.w);
}

// The smallest of subdivision i's four plane values at p (>= 0: inside). In a group, a
// member's is min(the group's shared score, its split score): the members share the first two
// planes bit for bit, so the loops over groups below score those once per group.
fn selection_score(i: u32, p: vec3<f32>) -> f32 {
    return min(shared_score(i, p), split_score(i, p));
}

// The subdivision a world point belongs to: the first whose smallest plane value is >= 0 (the
// point is inside it; regions are disjoint), else the largest smallest-plane value (ties:
// lowest index). The same rule as ShadowPlan::select in src/math/plan.rs.
//
// Fast path: subdivisions come in groups that share their first two planes (the k face
// subdivisions of an SSM face share its wedge; every other subdivision is a group of one). A
// group whose shared planes put the point outside holds no region containing it, so its members
// are not scored: with 16 subdivisions about 4 + k are scored instead of up to 16, which is most
// of the main pass's extra cost on a CPU rasterizer. The result is the same as scoring all.
fn select_by_planes(p: vec3<f32>, count: u32) -> u32 {
    var i = 0u;
    loop {
        if (i >= count) {
            break;
        }
        let end = clamp(subdivisions[i].group.x, i + 1u, count);
        // Inside the shared planes, a member's score is >= 0 where its split score is.
        if (shared_score(i, p) >= 0.0) {
            for (var j = i; j < end; j = j + 1u) {
                if (split_score(j, p) >= 0.0) {
                    return j;
                }
            }
        }
        i = end;
    }
    // A point a rounding error outside every region: the nearest.
    var best = 0u;
    var best_score = -3.0e38;
    for (var k = 0u; k < count; k = k + 1u) {
        let score = selection_score(k, p);
        if (score > best_score) {
            best_score = score;
            best = k;
        }
    }
    return best;
}

// Texels a point may lie outside its subdivision's rectangle before it takes the fallback
// (FALLBACK_TEXELS in src/math/output.rs).
const FALLBACK_TEXELS: f32 = 0.5;

// How far (in texels of a subdivision's rectangle) from a tile a point may lie and take that
// tile's page in a paged plan (pages.wgsl): the marking pass (sample_bounds.wgsl) marks every
// tile within it of each pixel's point rebuilt from the depth buffer.
const MARK_TEXELS: f32 = 0.5;

// Cells per side of a tile (CELLS in src/math/plan/pages.rs): the marking pass records which
// columns and rows of its tiles' cells the pixels lie in, and a page holds only that span.
const CELLS: u32 = 32u;

// How far outside its span a point of a tile may lie and take the page, in cells (SPAN_SLACK
// in src/math/plan/pages.rs): rounding only, the marking's reach is in the span already.
const SPAN_SLACK: f32 = 1e-3;

// The subdivision that shadows p: the one its selection planes give, or, in a plan with a
// fallback (fitted to an earlier frame's pixels), the fallback where that one does not map p
// into its rectangle. The same rule as ShadowPlan::select.
fn select_subdivision(p: vec3<f32>, count: u32) -> u32 {
    let i = select_by_planes(p, count);
    let fallback = frame.counts.y;
    if fallback == 0u || fallback > count || i + 1u == fallback {
        return i;
    }
    return select(fallback - 1u, i, maps_inside(i, p));
}

// Whether subdivision i maps eye-relative p into its rectangle, within FALLBACK_TEXELS.
fn maps_inside(i: u32, p: vec3<f32>) -> bool {
    let c = subdivisions[i].clip_from_rel * vec4<f32>(p, 1.0);
    let t = vec2<f32>(c.x / c.w * 0.5 + 0.5, 0.5 - 0.5 * c.y / c.w) * frame.atlas.x;
    let rect = subdivisions[i].rect;
    let lo = rect.xy - vec2<f32>(FALLBACK_TEXELS);
    let hi = rect.xy + rect.zw + vec2<f32>(FALLBACK_TEXELS);
    return c.w > 0.0 && all(t >= lo) && all(t <= hi);
}

// Gradients (world units) of the atlas texel coordinates x and y at p.
struct TexelGradients {
    gx: vec3<f32>,
    gy: vec3<f32>,
}

fn texel_gradients(m: mat4x4<f32>, p: vec3<f32>, atlas_size: f32) -> TexelGradients {
    let r0 = vec4<f32>(m[0].x, m[1].x, m[2].x, m[3].x);
    let r1 = vec4<f32>(m[0].y, m[1].y, m[2].y, m[3].y);
    let r3 = vec4<f32>(m[0].w, m[1].w, m[2].w, m[3].w);
    let h = vec4<f32>(p, 1.0);
    let w = dot(r3, h);
    let nx = dot(r0, h) / w;
    let ny = dot(r1, h) / w;
    let s = 0.5 * atlas_size / w;
    return TexelGradients((r0.xyz - nx * r3.xyz) * s, (r1.xyz - ny * r3.xyz) * s);
}

// Widths of the texel beam across atlas x and y, in world units (src/math/error.rs): the
// paper's per-axis beam widths (the texel parallelogram's heights).
fn texel_widths(g: TexelGradients) -> vec2<f32> {
    return vec2<f32>(1.0 / max(length(g.gx), 1e-30), 1.0 / max(length(g.gy), 1e-30));
}

// The texel's largest extent, in world units (src/math/error.rs, extent_from_gradients): the
// longest one-texel step, 1 / sigma_min(J) = sqrt(lambda_max(J J^T)) / |gx x gy|; the headline
// error measure. Equal to the larger width where gx and gy are perpendicular.
fn texel_extent(g: TexelGradients) -> f32 {
    let a = dot(g.gx, g.gx);
    let b = dot(g.gy, g.gy);
    let c = dot(g.gx, g.gy);
    let big = 0.5 * (a + b + sqrt((a - b) * (a - b) + 4.0 * c * c));
    return sqrt(big) / max(length(cross(g.gx, g.gy)), 1e-30);
}

// Linear to sRGB (IEC 61966-2-1), for targets that do not encode themselves.
fn srgb_encode(c: vec3<f32>) -> vec3<f32> {
    let lo = c * 12.92;
    let hi = 1.055 * pow(max(c, vec3<f32>(0.0)), vec3<f32>(1.0 / 2.4)) - 0.055;
    return select(hi, lo, c <= vec3<f32>(0.0031308));
}
