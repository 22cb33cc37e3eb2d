// The page of a paged plan's tile (src/math/pages): shared by the main pass. Uses the
// including shader's `frame`, `subdivisions` and `page_table`: per subdivision i a block of
// G x G texels, TABLE_COLUMNS blocks across (TABLE_COLUMNS in src/math/plan/pages.rs), texel
// (a + (i % 8) G, b + (i / 8) G) the page of tile (a, b) as (x, y, w, h) in atlas texels plus
// 32768 times the cells it holds (x_lo, y_lo, x_hi, y_hi) (integers below 2^20, exact in
// f32; src/render/uniforms.rs writes them), 0 where the tile has none.
//
// A subdivision's texel t lies in tile floor(G (t - r.xy) / r.wh) of its rectangle r, and its
// page e, holding the tile's cells from corner c (in tiles) over a share f of it, holds it at
// t' = k t + o, k = G e.wh / (f r.wh), o = e.xy - k r.xy - ((a, b) + c) e.wh / f: a left
// factor on clip rows x and y (src/math/pages/mod.rs has the derivation, the same in f64).

// A table entry's atlas rectangle.
fn entry_rect(e: vec4<f32>) -> vec4<f32> {
    return vec4<f32>(vec4<u32>(e) & vec4<u32>(0x7fffu));
}

// A table entry's cells (x_lo, y_lo, x_hi, y_hi).
fn entry_span(e: vec4<f32>) -> vec4<f32> {
    return vec4<f32>(vec4<u32>(e) >> vec4<u32>(15u));
}

// Whether entry e is a page that holds tile-local point f (in tiles from the tile's corner;
// clamped to the tile): within its span of cells.
fn covers(e: vec4<f32>, f: vec2<f32>) -> bool {
    if e.z <= 0.0 {
        return false;
    }
    let s = entry_span(e);
    let c = clamp(f, vec2<f32>(0.0), vec2<f32>(1.0)) * f32(CELLS);
    return all(c >= s.xy - vec2<f32>(SPAN_SLACK)) && all(c <= s.zw + vec2<f32>(1.0 + SPAN_SLACK));
}

// The map that shadows p when subdivision i selects it: i's own where the plan is not paged
// (or i is the fallback), else its tile's page, or where the tile has none (nor a neighbour
// within MARK_TEXELS) i's coarse page, or without one the fallback map.
fn page_map(i: u32, p: vec3<f32>) -> Map {
    let g = frame.counts.z;
    let fallback = frame.counts.y;
    if g == 0u || i + 1u == fallback {
        return subdivision_map(i);
    }
    let sub = subdivisions[i];
    let c = sub.clip_from_rel * vec4<f32>(p, 1.0);
    let t = vec2<f32>(c.x / c.w * 0.5 + 0.5, 0.5 - 0.5 * c.y / c.w) * frame.atlas.x;
    let gf = f32(g);
    let wh = max(sub.rect.zw, vec2<f32>(1.0));
    let uv = (t - sub.rect.xy) / wh * gf;
    var tile = clamp(floor(uv), vec2<f32>(0.0), vec2<f32>(gf - 1.0));
    let block = vec2<u32>(i % 8u, i / 8u) * g;
    var e = textureLoad(page_table, vec2<i32>(block + vec2<u32>(tile)), 0);
    if !covers(e, uv - tile) {
        // A point a rounding away from a marked neighbour (the marking pass rebuilt its
        // pixel from the depth buffer, this pass interpolates it): the neighbour's page, if
        // the point lies within MARK_TEXELS of its tile and in its cells.
        e = vec4<f32>(0.0);
        let f = uv - tile;
        let step = vec2<f32>(select(1.0, -1.0, f.x < 0.5), select(1.0, -1.0, f.y < 0.5));
        var tries = array<vec2<f32>, 3>(vec2<f32>(step.x, 0.0), vec2<f32>(0.0, step.y), step);
        for (var n = 0; n < 3; n = n + 1) {
            let other = tile + tries[n];
            if any(other < vec2<f32>(0.0)) || any(other > vec2<f32>(gf - 1.0)) {
                continue;
            }
            let o = textureLoad(page_table, vec2<i32>(block + vec2<u32>(other)), 0);
            // The point's distance from the neighbour tile, in the rectangle's texels.
            let away = max(max(other - uv, uv - (other + 1.0)), vec2<f32>(0.0)) * wh / gf;
            if covers(o, uv - other) && all(away <= vec2<f32>(MARK_TEXELS)) {
                tile = other;
                e = o;
                break;
            }
        }
    }
    var per_side = gf;
    // The page's rectangle, and the part of the tile it holds: corner (in tiles) and share.
    var rect = vec4<f32>(0.0);
    var corner = vec2<f32>(0.0);
    var share = vec2<f32>(1.0);
    if e.z > 0.0 {
        rect = entry_rect(e);
        let s = entry_span(e);
        corner = s.xy / f32(CELLS);
        share = max(s.zw + 1.0 - s.xy, vec2<f32>(1.0)) / f32(CELLS);
    } else if sub.group.w != 0u {
        // No page for the tile: the subdivision's coarse page, its whole rectangle at a
        // fraction of the resolution (a grid of one tile).
        rect = vec4<f32>(
            f32(sub.group.y & 0xffffu),
            f32(sub.group.y >> 16u),
            f32(sub.group.z & 0xffffu),
            f32(sub.group.z >> 16u),
        );
        tile = vec2<f32>(0.0);
        per_side = 1.0;
    }
    if rect.z <= 0.0 {
        if fallback > 0u && fallback <= frame.counts.x {
            return subdivision_map(fallback - 1u);
        }
        return subdivision_map(i);
    }
    let k = per_side * rect.zw / (wh * share);
    let o = rect.xy - k * sub.rect.xy - (tile + corner) * rect.zw / share;
    let r = frame.atlas.x;
    let ax = k.x + 2.0 * o.x / r - 1.0;
    let ay = 1.0 - k.y - 2.0 * o.y / r;
    var m = sub.clip_from_rel;
    for (var col = 0; col < 4; col = col + 1) {
        let cw = m[col].w;
        m[col].x = k.x * m[col].x + ax * cw;
        m[col].y = k.y * m[col].y + ay * cw;
    }
    let parity = (u32(tile.x) + u32(tile.y)) % 2u;
    return Map(m, rect, i, 1u + parity);
}
