// The shadow lookup of a world point, shared by the main pass and the shimmer probes
// (wgsl/probe.wgsl). Uses the including shader's `frame`, `atlas_depth` and `atlas_compare`;
// reads the map it is given (a subdivision's, or a page's: wgsl/pages.wgsl).
//
// Biases, all measured in texels of the local map, so they hold on every method however its
// texels are scaled or sheared:
// - slope-scaled: the change of the receiver's light depth across one texel footprint, from
//   the footprint's two edge vectors v_x, v_y (light-plane steps of one texel): a plane with
//   normal n changes depth by dot(n, v) / dot(n, l) along v;
// - constant: a multiple of the narrower texel width;
// - normal offset: along n, by the distance that crosses that many texel lines.

// The biased lookup point of a receiver and what its taps need.
struct Lookup {
    // The biased point (eye-relative).
    q: vec3<f32>,
    // Light-plane steps of one texel along atlas x and y.
    vx: vec3<f32>,
    vy: vec3<f32>,
    // The receiver's normal and the light direction (where it travels).
    n: vec3<f32>,
    d: vec3<f32>,
    // Light-direction distance per unit of normal offset (receiver-plane PCF).
    along_light: f32,
    // The texel-centre range of the subdivision's rectangle.
    lo: vec2<f32>,
    hi: vec2<f32>,
}

fn lookup_at(map: Map, p: vec3<f32>, n: vec3<f32>, to_light: vec3<f32>, g: TexelGradients) -> Lookup {
    let d = -to_light;
    let det = dot(d, cross(g.gx, g.gy));
    let safe_det = select(det, 1e-30, abs(det) < 1e-30);
    let vx = cross(g.gy, d) / safe_det;
    let vy = cross(d, g.gx) / safe_det;
    let ndl = max(dot(n, to_light), 0.05);
    let slope_depth = (abs(dot(n, vx)) + abs(dot(n, vy))) / ndl;
    let widths = texel_widths(g);
    let toward = frame.bias.x * min(widths.x, widths.y) + frame.bias.y * slope_depth;
    let crossing = max(abs(dot(g.gx, n)), abs(dot(g.gy, n)));
    let along_n = min(frame.bias.z / max(crossing, 1e-30), frame.bias.z * (length(vx) + length(vy)));
    let q = p + to_light * toward + n * along_n;
    // Never read outside the rectangle: the neighbours hold other warps (or other pages).
    let lo = map.rect.xy + vec2<f32>(0.5);
    let hi = max(lo, map.rect.xy + map.rect.zw - vec2<f32>(0.5));
    // Receiver-plane PCF: each tap is the point of the receiver's tangent plane that lies one
    // texel step away in the light plane, so its depth is the plane's depth there, not the
    // centre's. Exact for planar receivers however sheared the texels are.
    let along_light = -1.0 / min(dot(n, d), -0.05);
    return Lookup(q, vx, vy, n, d, along_light, lo, hi);
}

// One tap, (dx, dy) texel steps from the lookup point.
struct Tap {
    // Atlas texel coordinates, clamped to the rectangle's texel centres.
    texel: vec2<f32>,
    // Linear light depth to compare with.
    depth: f32,
    // Whether the unclamped tap lies in the rectangle.
    inside: bool,
}

fn tap(map: Map, l: Lookup, dx: i32, dy: i32) -> Tap {
    let step = l.vx * f32(dx) + l.vy * f32(dy);
    let r = l.q + step + l.d * (dot(l.n, step) * l.along_light);
    let clip = map.clip_from_rel * vec4<f32>(r, 1.0);
    let ndc = clip.xy / clip.w;
    let texel_xy = vec2<f32>(ndc.x * 0.5 + 0.5, 0.5 - 0.5 * ndc.y) * frame.atlas.x;
    let inside = all(texel_xy >= l.lo - vec2<f32>(0.5)) && all(texel_xy <= l.hi + vec2<f32>(0.5));
    return Tap(clamp(texel_xy, l.lo, l.hi), clip.z, inside);
}

// The PCF value over (2 radius + 1)^2 taps through `atlas_compare`. A tap that leaves the
// rectangle (a long sheared texel step out of a thin subdivision) would read another warp's
// texels: it is left out, but the centre is always kept.
fn pcf(map: Map, l: Lookup, radius: i32) -> f32 {
    var sum = 0.0;
    var taps = 0.0;
    for (var dy = -radius; dy <= radius; dy = dy + 1) {
        for (var dx = -radius; dx <= radius; dx = dx + 1) {
            let t = tap(map, l, dx, dy);
            if (t.inside || (dx == 0 && dy == 0)) {
                sum = sum + textureSampleCompareLevel(atlas_depth, atlas_compare, t.texel * frame.atlas.y, t.depth);
                taps = taps + 1.0;
            }
        }
    }
    return sum / taps;
}
