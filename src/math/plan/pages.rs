//! The pages of a paged plan as the plan holds them ([`crate::math::pages`] allocates them):
//! which tile of which subdivision has which rectangle of the atlas, how a point finds its
//! page, and the page transform (the derivation is in [`crate::math::pages`]).

use glam::{DMat4, DVec2, DVec4};
use serde::Serialize;

use super::atlas::AtlasRect;

/// Most tiles per side of a paged subdivision (UE5's virtual shadow maps have 128 pages per
/// side of a level).
pub const MAX_GRID: u32 = 128;

/// The page table texture holds the subdivisions' `G x G` blocks in this many columns (and
/// `MAX_SUBDIVISIONS / TABLE_COLUMNS` rows of blocks): tile `(a, b)` of subdivision `i` at
/// texel `(a + (i % 8) G, b + (i / 8) G)` (`page_map` in `wgsl/pages.wgsl`).
pub const TABLE_COLUMNS: u32 = 8;

/// Most pages a plan allocates (the shadow pass's per-draw uniforms hold this many, a coarse
/// page per subdivision and the fallback map).
pub const MAX_PAGES: usize = 4095;

/// The tiles per side of SSM's and the other packed methods' subdivisions when paged.
pub const DEFAULT_GRID: u32 = 16;

/// A paged plan's coarse pages: each subdivision's whole rectangle at `1 / COARSE` of its
/// resolution per axis (or coarser, [`COARSE_SHARE`]), which the pixels whose tile got no page
/// take before the fallback map (pixels new on screen since the marking frame).
pub const COARSE: u32 = 8;

/// The coarse pages take at most `1 / COARSE_SHARE` of the pool (their scale doubles until
/// they do).
pub const COARSE_SHARE: u64 = 32;

/// Cells per side of a tile: the marking pass records which columns and rows of a tile's
/// `CELLS x CELLS` cells its pixels lie in, and a matched page holds only the span of cells
/// they cover ([`Page::span`]), not the whole tile.
pub const CELLS: u32 = 32;
// The cells' masks are `u32`s, and the allocation keeps a span's cells as `u8`s.
const _: () = assert!(CELLS <= 32);

/// The span of a whole tile: cells `0..=CELLS - 1` along both axes.
pub const WHOLE: [u32; 4] = [0, 0, CELLS - 1, CELLS - 1];

/// What the marking pass found for a plan: for each subdivision and tile (row-major, tile
/// `(a, b)` of subdivision `i` at `(i G + b) G + a`), the largest per-axis need `(n_x, n_y)`
/// of its pixels (see the module docs), `[0, 0]` where no pixel selected it, and the cells
/// its pixels lie in.
#[derive(Clone, Debug, PartialEq)]
pub struct PageNeeds {
    /// Tiles per side.
    pub grid: u32,
    /// One per tile of every subdivision.
    pub need: Vec<[f32; 2]>,
    /// Per tile (indexed as `need`), the cells its pixels lie in (within `MARK_TEXELS` of
    /// the shaders, as the tiles they mark): bit `c` of the first word set where some pixel
    /// lies in column `c` of the tile's [`CELLS`], bit `r` of the second in row `r`. Empty:
    /// every tile whole (marks without cells, dilated or coarsened ones).
    pub cells: Vec<[u32; 2]>,
}

impl PageNeeds {
    /// The need of tile `(a, b)` of subdivision `i`, `None` where no pixel selected it.
    pub fn at(&self, i: usize, a: u32, b: u32) -> Option<DVec2> {
        let g = self.grid as usize;
        let n = *self.need.get((i * g + b as usize) * g + a as usize)?;
        let v = DVec2::new(f64::from(n[0]), f64::from(n[1]));
        (v.x > 0.0 && v.y > 0.0 && v.is_finite()).then_some(v)
    }

    /// The span of cells (`[x_lo, y_lo, x_hi, y_hi]`, inclusive) that tile `at` (indexed as
    /// `need`) covers: the smallest holding every column and row its pixels lie in, the
    /// whole tile where no cells were recorded.
    pub fn span(&self, at: usize) -> [u32; 4] {
        let [cols, rows] = self.cells.get(at).copied().unwrap_or([0, 0]);
        if cols == 0 || rows == 0 {
            return WHOLE;
        }
        let lo = |m: u32| m.trailing_zeros();
        let hi = |m: u32| 31 - m.leading_zeros();
        [lo(cols), lo(rows), hi(cols), hi(rows)]
    }

    /// The tiles some pixel selected.
    pub fn marked(&self) -> usize {
        self.need
            .iter()
            .filter(|n| n[0] > 0.0 && n[1] > 0.0)
            .count()
    }

    /// The needs with every unmarked tile next to a marked one (of the same subdivision, eight
    /// neighbours) given the largest need of its marked neighbours: for a camera that moved
    /// since the marking frame, whose pixels cross into the tiles around the marked ones.
    pub fn dilated(&self) -> PageNeeds {
        let g = self.grid as usize;
        let per = g * g;
        let subs = self.need.len() / per.max(1);
        let mut need = self.need.clone();
        let marked = |n: [f32; 2]| n[0] > 0.0 && n[1] > 0.0;
        // The largest of the 3 x 3 tiles around each, unmarked tiles counting as none: a row's
        // three first, then three rows' (separable, as a 3 x 3 maximum is), which an unmarked
        // tile takes (its own counts as none).
        let of = |n: [f32; 2]| if marked(n) { n } else { [0.0; 2] };
        let max = |a: [f32; 2], b: [f32; 2]| [a[0].max(b[0]), a[1].max(b[1])];
        let mut rows = vec![[0f32; 2]; per];
        for i in 0..subs {
            let tiles = &self.need[i * per..(i + 1) * per];
            for (at, row) in rows.iter_mut().enumerate() {
                let a = at % g;
                let mut v = of(tiles[at]);
                if a > 0 {
                    v = max(v, of(tiles[at - 1]));
                }
                if a + 1 < g {
                    v = max(v, of(tiles[at + 1]));
                }
                *row = v;
            }
            for (at, out) in need[i * per..(i + 1) * per].iter_mut().enumerate() {
                if marked(tiles[at]) {
                    continue;
                }
                let mut v = rows[at];
                if at >= g {
                    v = max(v, rows[at - g]);
                }
                if at + g < per {
                    v = max(v, rows[at + g]);
                }
                *out = v;
            }
        }
        // A moving camera's pixels cross the marked cells: every tile whole.
        PageNeeds {
            grid: self.grid,
            need,
            cells: Vec::new(),
        }
    }

    /// The same needs in a grid half as fine (each tile the largest of the 2 x 2 it covers);
    /// `None` where the grid is odd.
    pub fn coarsened(&self) -> Option<PageNeeds> {
        let g = self.grid as usize;
        if g < 2 || !g.is_multiple_of(2) {
            return None;
        }
        let h = g / 2;
        let subs = self.need.len() / (g * g);
        let mut need = vec![[0f32; 2]; subs * h * h];
        for i in 0..subs {
            for b in 0..g {
                for a in 0..g {
                    let n = self.need[(i * g + b) * g + a];
                    let c = &mut need[(i * h + b / 2) * h + a / 2];
                    c[0] = c[0].max(n[0]);
                    c[1] = c[1].max(n[1]);
                }
            }
        }
        Some(PageNeeds {
            grid: self.grid / 2,
            need,
            cells: Vec::new(),
        })
    }
}

/// One page: a tile of a subdivision given its own atlas rectangle.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Page {
    /// The subdivision.
    pub sub: u32,
    /// The tile, `(a, b)`: column and row in the subdivision's grid.
    pub tile: [u32; 2],
    /// The part of the tile the page holds: its cells `[x_lo, y_lo, x_hi, y_hi]` (inclusive,
    /// of [`CELLS`] per side; [`WHOLE`] for the whole tile), the span its pixels cover.
    pub span: [u32; 4],
    /// Its rectangle of the atlas.
    pub rect: AtlasRect,
    /// The largest `m` its pixels get, predicted from the need that allocated it.
    pub predicted_m: f64,
}

/// The pages of a plan (see the module docs).
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Pages {
    /// Tiles per side of every paged subdivision.
    pub grid: u32,
    /// The pages allocated.
    pub pages: Vec<Page>,
    /// Per tile of every subdivision (indexed as [`PageNeeds::need`]), its page's index in
    /// `pages`, `u32::MAX` for none.
    #[serde(skip)]
    pub table: Vec<u32>,
    /// The common error the allocation reached: every page's `predicted_m` is at most this.
    pub target_m: f64,
    /// Atlas texels the pages may take (the atlas less the fallback map's strip).
    pub pool_texels: u64,
    /// Atlas texels the pages take (the coarse pages included).
    pub used_texels: u64,
    /// Tiles that asked for a page.
    pub asked: usize,
    /// Tiles that asked and got none (their pixels take the coarse page, or the fallback map).
    pub dropped: usize,
    /// Per subdivision, its coarse page (none for the fallback map; fixed-size pages of more
    /// than one size have none, their tiles without a page take the fallback map).
    pub coarse: Vec<Option<AtlasRect>>,
    /// How many times coarser per axis the coarse pages are than their rectangles
    /// ([`COARSE`] or a multiple; 0 without coarse pages).
    pub coarse_scale: u32,
}

impl Pages {
    /// The page of tile `(a, b)` of subdivision `i`.
    pub fn page(&self, i: usize, a: u32, b: u32) -> Option<&Page> {
        let g = self.grid as usize;
        let k = *self.table.get((i * g + b as usize) * g + a as usize)?;
        self.pages.get(k as usize)
    }

    /// Subdivision `i`'s coarse page.
    pub fn coarse_of(&self, i: usize) -> Option<&AtlasRect> {
        self.coarse.get(i)?.as_ref()
    }

    /// The share of the pool the pages take (the coarse pages included).
    pub fn pool_use(&self) -> f64 {
        self.used_texels as f64 / self.pool_texels.max(1) as f64
    }

    /// Bytes of the page table as the GPU holds it (four f32 per tile).
    pub fn table_bytes(&self) -> usize {
        self.table.len() * 16
    }
}

/// The tile of atlas texel `t` in rectangle `r` of a `grid x grid` subdivision, `None`
/// outside the rectangle (beyond `tol` texels; points within are clamped to the edge tile).
pub fn tile_of(r: &AtlasRect, grid: u32, t: DVec2, tol: f64) -> Option<(u32, u32)> {
    let lo = DVec2::new(f64::from(r.x), f64::from(r.y));
    let wh = DVec2::new(f64::from(r.w.max(1)), f64::from(r.h.max(1)));
    let uv = (t - lo) / wh;
    let slack = DVec2::splat(tol) / wh;
    if !(uv.cmpge(-slack).all() && uv.cmple(DVec2::ONE + slack).all()) {
        return None;
    }
    let g = f64::from(grid);
    let a = (uv.x * g).floor().clamp(0.0, g - 1.0) as u32;
    let b = (uv.y * g).floor().clamp(0.0, g - 1.0) as u32;
    Some((a, b))
}

/// The cells `span` of a tile as its corner (in tiles, from the tile's own) and its size (a
/// fraction of the tile per axis).
pub fn span_box(span: [u32; 4]) -> (DVec2, DVec2) {
    let c = f64::from(CELLS);
    let lo = DVec2::new(f64::from(span[0]), f64::from(span[1]));
    let hi = DVec2::new(f64::from(span[2]), f64::from(span[3])) + 1.0;
    (lo / c, (hi - lo).max(DVec2::ONE) / c)
}

/// The left factor that takes subdivision rectangle `r`'s clip space to page `e`'s, for the
/// cells `span` of tile `(a, b)` of `grid` (see the module docs): `clip_from_world' = factor *
/// clip_from_world`.
pub fn page_from_virtual(
    r: &AtlasRect,
    grid: u32,
    (a, b): (u32, u32),
    span: [u32; 4],
    e: &AtlasRect,
    atlas: u32,
) -> DMat4 {
    let g = f64::from(grid);
    let rw = DVec2::new(f64::from(r.w.max(1)), f64::from(r.h.max(1)));
    let ew = DVec2::new(f64::from(e.w), f64::from(e.h));
    let (corner, size) = span_box(span);
    // The span's texels `r.xy + (a, b, + corner) r.wh / G`, `size r.wh / G` of them, onto
    // the page's.
    let k = g * ew / (rw * size);
    let o = DVec2::new(f64::from(e.x), f64::from(e.y))
        - k * DVec2::new(f64::from(r.x), f64::from(r.y))
        - (DVec2::new(f64::from(a), f64::from(b)) + corner) * ew / size;
    let big_r = f64::from(atlas);
    let ax = k.x + 2.0 * o.x / big_r - 1.0;
    let ay = 1.0 - k.y - 2.0 * o.y / big_r;
    DMat4::from_cols(
        DVec4::new(k.x, 0.0, 0.0, 0.0),
        DVec4::new(0.0, k.y, 0.0, 0.0),
        DVec4::new(0.0, 0.0, 1.0, 0.0),
        DVec4::new(ax, ay, 0.0, 1.0),
    )
}

impl Pages {
    /// The page of atlas texel `t` of subdivision `i`, whose rectangle is `rect` (within
    /// [`crate::math::plan::output::FALLBACK_TEXELS`] of it).
    /// A point of the tile outside the page's span takes none (as the main pass, which then
    /// tries the neighbours' and the coarse page, `page_map` in `wgsl/pages.wgsl`).
    pub fn page_at_texel(&self, i: usize, rect: &AtlasRect, t: DVec2) -> Option<&Page> {
        let (a, b) = tile_of(
            rect,
            self.grid,
            t,
            crate::math::plan::output::FALLBACK_TEXELS,
        )?;
        let page = self.page(i, a, b)?;
        let wh = DVec2::new(f64::from(rect.w.max(1)), f64::from(rect.h.max(1)));
        let uv = (t - DVec2::new(f64::from(rect.x), f64::from(rect.y))) / wh * f64::from(self.grid)
            - DVec2::new(f64::from(a), f64::from(b));
        in_span(page.span, uv).then_some(page)
    }

    /// `page`'s `clip_from_world`, from its subdivision's (whose rectangle is `rect`).
    pub fn page_clip(
        &self,
        page: &Page,
        rect: &AtlasRect,
        clip_from_world: DMat4,
        atlas: u32,
    ) -> DMat4 {
        page_from_virtual(
            rect,
            self.grid,
            (page.tile[0], page.tile[1]),
            page.span,
            &page.rect,
            atlas,
        ) * clip_from_world
    }
}

/// How far outside its span's cells a point of the tile may lie and still be the page's, in
/// cells (`SPAN_SLACK` in `wgsl/pages.wgsl`): rounding only, the marking's reach of
/// `MARK_TEXELS` is in the span already.
pub const SPAN_SLACK: f64 = 1e-3;

/// Whether tile-local point `uv` (in tiles from the tile's corner, clamped to the tile) lies
/// in the cells `span`, within [`SPAN_SLACK`].
pub fn in_span(span: [u32; 4], uv: DVec2) -> bool {
    let c = uv.clamp(DVec2::ZERO, DVec2::ONE) * f64::from(CELLS);
    let lo = DVec2::new(f64::from(span[0]), f64::from(span[1]));
    let hi = DVec2::new(f64::from(span[2]), f64::from(span[3])) + 1.0;
    c.cmpge(lo - SPAN_SLACK).all() && c.cmple(hi + SPAN_SLACK).all()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn rect(x: u32, y: u32, w: u32, h: u32) -> AtlasRect {
        AtlasRect { x, y, w, h }
    }

    /// The atlas texel (x right, y down) of clip point `c` in an atlas of side `big`.
    fn texel(c: DVec4, big: f64) -> DVec2 {
        DVec2::new((c.x / c.w + 1.0) * 0.5 * big, (1.0 - c.y / c.w) * 0.5 * big)
    }

    /// The factor takes the tile's corners in the subdivision's rectangle to the page's
    /// corners: checked on the texel coordinates (x right, y down), not on the formula.
    #[test]
    fn the_page_factor_takes_the_tile_onto_the_page() {
        let atlas = 1024;
        let (r, e) = (rect(100, 40, 300, 180), rect(600, 700, 37, 11));
        let (g, a, b) = (16, 5u32, 9u32);
        let f = page_from_virtual(&r, g, (a, b), WHOLE, &e, atlas);
        let big = f64::from(atlas);
        // Texel t of the subdivision as a clip point with w = 2 (any w > 0).
        let clip = |t: DVec2| {
            let w = 2.0;
            DVec4::new(
                (2.0 * t.x / big - 1.0) * w,
                (1.0 - 2.0 * t.y / big) * w,
                0.3,
                w,
            )
        };
        let texel = |c: DVec4| texel(c, big);
        let step = DVec2::new(f64::from(r.w), f64::from(r.h)) / f64::from(g);
        let corner = DVec2::new(f64::from(r.x), f64::from(r.y))
            + DVec2::new(f64::from(a), f64::from(b)) * step;
        for (du, dv) in [(0.0, 0.0), (1.0, 0.0), (0.0, 1.0), (1.0, 1.0), (0.25, 0.75)] {
            let t = corner + DVec2::new(du, dv) * step;
            let c = f * clip(t);
            let want = DVec2::new(
                f64::from(e.x) + du * f64::from(e.w),
                f64::from(e.y) + dv * f64::from(e.h),
            );
            assert!(
                (texel(c) - want).length() < 1e-9,
                "{du} {dv}: {} against {want}",
                texel(c)
            );
            assert_eq!(c.z, 0.3, "depth untouched");
        }
    }

    /// With a span, the factor takes the span's corners (cells of the tile) onto the page's
    /// corners: checked on texel coordinates, as above; and a point of the tile is the page's
    /// only within its span.
    #[test]
    fn the_page_factor_takes_the_span_of_cells_onto_the_page() {
        let atlas = 2048;
        let (r, e) = (rect(64, 500, 512, 256), rect(1000, 20, 9, 23));
        let (g, a, b) = (8, 3u32, 6u32);
        let span = [2, 5, 9, 15];
        let f = page_from_virtual(&r, g, (a, b), span, &e, atlas);
        let big = f64::from(atlas);
        let clip = |t: DVec2| DVec4::new(2.0 * t.x / big - 1.0, 1.0 - 2.0 * t.y / big, 0.5, 1.0);
        // The tile is 64 x 32 texels, a cell 2 x 1: the span's cells 2..=9 by 5..=15 are the
        // texels 4..20 by 5..16 of the tile.
        let tile = DVec2::new(64.0 + 3.0 * 64.0, 500.0 + 6.0 * 32.0);
        let (lo, hi) = (tile + DVec2::new(4.0, 5.0), tile + DVec2::new(20.0, 16.0));
        let corners = [
            (lo, 0.0, 0.0),
            (DVec2::new(hi.x, lo.y), 1.0, 0.0),
            (hi, 1.0, 1.0),
        ];
        for (t, du, dv) in corners {
            let want = DVec2::new(
                f64::from(e.x) + du * f64::from(e.w),
                f64::from(e.y) + dv * f64::from(e.h),
            );
            let got = texel(f * clip(t), big);
            assert!((got - want).length() < 1e-9, "{t}: {got} against {want}");
        }
        let c = f64::from(CELLS);
        assert!(in_span(span, DVec2::new(2.0, 5.0) / c));
        assert!(in_span(span, DVec2::new(10.0, 16.0) / c));
        assert!(!in_span(span, DVec2::new(1.9, 8.0) / c));
        assert!(!in_span(span, DVec2::new(5.0, 4.9) / c));
        assert!(!in_span(span, DVec2::new(10.1, 8.0) / c));
        assert!(in_span(WHOLE, DVec2::new(-0.2, 1.3)), "clamped to the tile");
    }

    /// The dilation's reference: each unmarked tile the largest need of its marked neighbours
    /// (of the same subdivision, eight around it), tile by tile.
    fn dilated_by_neighbours(needs: &PageNeeds) -> Vec<[f32; 2]> {
        let g = needs.grid as i64;
        let subs = needs.need.len() as i64 / (g * g).max(1);
        let marked = |n: [f32; 2]| n[0] > 0.0 && n[1] > 0.0;
        let mut out = needs.need.clone();
        for i in 0..subs {
            for b in 0..g {
                for a in 0..g {
                    let at = ((i * g + b) * g + a) as usize;
                    if marked(needs.need[at]) {
                        continue;
                    }
                    let mut best = [0f32; 2];
                    for (x, y) in (-1..=1).flat_map(|y| (-1..=1).map(move |x| (a + x, b + y))) {
                        if (x, y) == (a, b) || x < 0 || y < 0 || x >= g || y >= g {
                            continue;
                        }
                        let n = needs.need[((i * g + y) * g + x) as usize];
                        if marked(n) {
                            best = [best[0].max(n[0]), best[1].max(n[1])];
                        }
                    }
                    out[at] = best;
                }
            }
        }
        out
    }

    /// The dilation (a separable 3 x 3 maximum) gives what each tile's eight neighbours give
    /// it one by one, on random needs with tiles half marked (one need zero, which counts as
    /// unmarked) and several subdivisions, at grids from 1 to 16.
    #[test]
    fn dilated_needs_are_the_largest_of_the_marked_neighbours() {
        let mut state = 0x2545_f491_4f6c_dd1du64;
        let mut next = || {
            state ^= state << 13;
            state ^= state >> 7;
            state ^= state << 17;
            (state >> 40) as f32 / (1u64 << 24) as f32
        };
        for grid in [1u32, 2, 3, 5, 16] {
            let n = 3 * (grid * grid) as usize;
            let need = (0..n)
                .map(|_| match (next() * 4.0) as u32 {
                    0 => [next() + 0.01, next() + 0.01],
                    1 => [next() + 0.01, 0.0],
                    _ => [0.0, 0.0],
                })
                .collect();
            let needs = PageNeeds {
                grid,
                need,
                cells: Vec::new(),
            };
            assert_eq!(
                needs.dilated().need,
                dilated_by_neighbours(&needs),
                "grid {grid}"
            );
        }
    }

    #[test]
    fn a_tiles_span_is_the_box_of_its_marked_columns_and_rows() {
        let needs = PageNeeds {
            grid: 1,
            need: vec![[1.0, 1.0]; 3],
            cells: vec![[(1 << 3) | (1 << 7), 1 << 31], [0, 4], [u32::MAX, u32::MAX]],
        };
        assert_eq!(needs.span(0), [3, 31, 7, 31]);
        assert_eq!(needs.span(1), WHOLE, "no cells recorded: the whole tile");
        assert_eq!(needs.span(2), WHOLE);
        assert_eq!(needs.span(3), WHOLE, "beyond the cells");
        let whole = PageNeeds {
            cells: Vec::new(),
            ..needs.clone()
        };
        assert_eq!(whole.span(0), WHOLE);
        assert!(
            needs.dilated().cells.is_empty(),
            "a moving camera's marks: whole tiles"
        );
    }

    #[test]
    fn tiles_are_found_by_their_texels_and_nothing_outside() {
        let r = AtlasRect {
            x: 10,
            y: 20,
            w: 160,
            h: 80,
        };
        assert_eq!(tile_of(&r, 16, DVec2::new(10.0, 20.0), 0.5), Some((0, 0)));
        assert_eq!(
            tile_of(&r, 16, DVec2::new(169.99, 99.99), 0.5),
            Some((15, 15))
        );
        assert_eq!(tile_of(&r, 16, DVec2::new(25.0, 30.0), 0.5), Some((1, 2)));
        assert_eq!(tile_of(&r, 16, DVec2::new(170.4, 50.0), 0.5), Some((15, 6)));
        assert_eq!(tile_of(&r, 16, DVec2::new(171.0, 50.0), 0.5), None);
        assert_eq!(tile_of(&r, 16, DVec2::new(50.0, 19.0), 0.5), None);
    }
}
