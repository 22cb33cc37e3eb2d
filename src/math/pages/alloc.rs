//! Page allocation: which tiles get a page, and how large.
//!
//! - **Matched** (pages inside SSM and the other packed methods): tile `t` of a subdivision
//!   whose rectangle is `r`, with need `(n_x, n_y)` (see the room's docs), gets
//!   `w = ceil(n_x r.w / (G T))` by `h = ceil(n_y r.h / (G T))` texels, so that none of its
//!   pixels gets more than the common error `T`. The pool decides `T`, as Eq. 6 decides the
//!   rectangles' common error: the smallest `T` whose pages all pack into the pool, to 0.1%,
//!   bracketed upward from the ideal bound below and bisected on `log T` (packing is monotone
//!   in `T` up to the shelves' rounding; the last packing that fitted is kept). Without rounding the pages' area is
//!   `sum n_x n_y r.w r.h / (G T)^2`, so `T = sqrt(sum n_x n_y r.w r.h / (G^2 pool))` is the
//!   bound no packing can beat ([`ideal_target`]).
//! - **Fixed** (virtual shadow maps): every tile a pixel selects gets a page of the tile's own
//!   size (`r.w / G`, the level's resolution: the level a pixel selects sets its texel size);
//!   where the pool holds fewer, the tiles whose pixels need the most keep theirs, the rest
//!   take their level's coarse page, and [`super::Pages::dropped`] says how many.
//!
//! - **Coarse**: every subdivision but the fallback also gets its whole rectangle at
//!   `1 / COARSE` of its resolution per axis, packed with the pages (their area comes off the
//!   pool first: at most `1 / COARSE_SHARE` of it, the scale doubling until they fit; fixed-size
//!   pages' in whole rows at the pool's bottom, [`coarse_strip`]). A pixel whose tile got no
//!   page (new on screen since the marking frame) takes it, at `COARSE` times the unpaged
//!   plan's error (a virtual shadow map's level: `COARSE` times its texel), before the fallback
//!   map (a map of the whole receiver volume in a strip of the atlas, far coarser near the
//!   eye).
//!
//! Pages are packed in shelves (tallest first, placed left to right, a new shelf where a row
//! is full): for many small rectangles of few distinct heights it wastes little, and it is
//! deterministic. Matched pages are ordered by counting them per height at each common error
//! tried ([`Shelves`]: their heights are integers up to the pool's; equal heights in the
//! tiles' order), [`shelf_pack`] sorts by height, then width.

use glam::DVec2;

use rustc_hash::FxHashMap as HashMap;

use super::cache::TileKeys;
use super::{COARSE, COARSE_SHARE, Page, PageMemory, PageNeeds, Pages};
use crate::math::plan::atlas::AtlasRect;
use crate::math::plan::output::ShadowPlan;

/// One tile asking for a page.
#[derive(Clone, Copy, Debug)]
struct Ask {
    sub: u32,
    tile: [u32; 2],
    /// The cells of the tile its page holds ([`crate::math::plan::pages::WHOLE`] for fixed
    /// pages), as `u8`s (cells are fewer than 256) to keep the asks small.
    span: [u8; 4],
    /// Its need, `(n_x, n_y)`.
    need: DVec2,
    /// Its subdivision's texels over the span, `r.wh / G` times the span's share of the tile
    /// (its page's sides at error 1 are `need step`).
    step: DVec2,
}

/// The pool's rectangle: the atlas rows above the fallback map's strip (all of it without a
/// fallback).
pub fn pool(plan: &ShadowPlan) -> AtlasRect {
    let r = plan.atlas_size;
    let h = plan
        .fallback
        .and_then(|f| plan.subdivisions.get(f))
        .map_or(r, |f| f.rect.y.saturating_sub(plan.settings.gutter));
    AtlasRect {
        x: 0,
        y: 0,
        w: r,
        h,
    }
}

/// The tiles that ask for a page (`marked` of them, [`PageNeeds::marked`]), each for the span
/// of cells its pixels cover where `spans` (matched pages), else for the whole tile.
fn asks(plan: &ShadowPlan, needs: &PageNeeds, marked: usize, spans: bool) -> Vec<Ask> {
    let g = needs.grid;
    let per = (g * g) as usize;
    let mut out = Vec::with_capacity(marked);
    for (i, s) in plan.subdivisions.iter().enumerate() {
        let Some(tiles) = needs.need.get(i * per..(i + 1) * per) else {
            break;
        };
        if plan.fallback == Some(i) {
            continue;
        }
        let step = DVec2::new(f64::from(s.rect.w), f64::from(s.rect.h)) / f64::from(g);
        for (t, n) in tiles.iter().enumerate() {
            // As `PageNeeds::at`: marked, and finite.
            if n[0] > 0.0 && n[1] > 0.0 && n[0].is_finite() && n[1].is_finite() {
                let (span, step) = if spans && !needs.cells.is_empty() {
                    let span = needs.span(i * per + t);
                    (span, step * crate::math::plan::pages::span_box(span).1)
                } else {
                    (crate::math::plan::pages::WHOLE, step)
                };
                out.push(Ask {
                    sub: i as u32,
                    tile: [t as u32 % g, t as u32 / g],
                    span: span.map(|c| c as u8),
                    need: DVec2::new(f64::from(n[0]), f64::from(n[1])),
                    step,
                });
            }
        }
    }
    // The neediest first where more ask than the shadow pass draws.
    if out.len() > super::MAX_PAGES {
        out.sort_unstable_by_key(|a| std::cmp::Reverse(a.need.max_element().to_bits()));
        out.truncate(super::MAX_PAGES);
    }
    out
}

/// Packs rectangles of the given sides into `pool` in shelves; `None` when they do not all
/// fit. The rectangles come back in the order given.
pub fn shelf_pack(sides: &[(u32, u32)], pool: &AtlasRect) -> Option<Vec<AtlasRect>> {
    let mut order: Vec<usize> = (0..sides.len()).collect();
    order.sort_by_key(|&k| (std::cmp::Reverse(sides[k].1), std::cmp::Reverse(sides[k].0)));
    shelf_pack_in(sides, order, pool)
}

/// [`shelf_pack`] taking the rectangles in `order` (every index once, heights non-increasing
/// along it), without sorting them.
fn shelf_pack_in(
    sides: &[(u32, u32)],
    order: impl IntoIterator<Item = usize>,
    pool: &AtlasRect,
) -> Option<Vec<AtlasRect>> {
    let mut out = vec![AtlasRect::default(); sides.len()];
    shelve(pool, order.into_iter().map(|k| (k, sides[k])), |k, r| {
        out[k] = r
    })
    .then_some(out)
}

/// Shelves in `pool` of the rectangles `items` (index and sides, tallest first), placed left to
/// right, a new shelf where a row is full, `put` told each one's place; `false` where one is
/// larger than the pool or they run out of it.
fn shelve(
    pool: &AtlasRect,
    items: impl IntoIterator<Item = (usize, (u32, u32))>,
    mut put: impl FnMut(usize, AtlasRect),
) -> bool {
    let (mut x, mut y, mut shelf) = (0u32, 0u32, 0u32);
    for (k, (w, h)) in items {
        if w > pool.w || h > pool.h {
            return false;
        }
        if x + w > pool.w {
            y += shelf;
            x = 0;
            shelf = 0;
        }
        if shelf == 0 {
            shelf = h;
        }
        if y + h > pool.h {
            return false;
        }
        put(
            k,
            AtlasRect {
                x: pool.x + x,
                y: pool.y + y,
                w,
                h,
            },
        );
        x += w;
    }
    true
}

/// The coarse pages' sides (see the module docs), by subdivision (`None` for the fallback map
/// and empty rectangles), and their scale.
fn coarse_sides(plan: &ShadowPlan, pool: &AtlasRect) -> (Vec<Option<(u32, u32)>>, u32) {
    let mut scale = COARSE;
    loop {
        let sides: Vec<Option<(u32, u32)>> = plan
            .subdivisions
            .iter()
            .enumerate()
            .map(|(i, s)| {
                (plan.fallback != Some(i) && s.rect.area() > 0)
                    .then(|| (s.rect.w.div_ceil(scale), s.rect.h.div_ceil(scale)))
            })
            .collect();
        if texels(&sides) * COARSE_SHARE <= pool.area() || scale >= 1 << 12 {
            return (sides, scale);
        }
        scale *= 2;
    }
}

/// The common error below which no packing of `asks` and the coarse pages' `coarse` fits
/// `pool` (see the module docs): pages of exactly the area their pixels need, no rounding, no
/// waste.
fn ideal_target(asks: &[Ask], coarse: &[Option<(u32, u32)>], pool: &AtlasRect) -> f64 {
    let area: f64 = asks
        .iter()
        .map(|a| a.need.x * a.need.y * a.step.x * a.step.y)
        .sum();
    (area / pool.area().saturating_sub(texels(coarse)).max(1) as f64).sqrt()
}

/// The texels of the coarse pages of sides `sides`.
fn texels(sides: &[Option<(u32, u32)>]) -> u64 {
    sides
        .iter()
        .flatten()
        .map(|(w, h)| u64::from(*w) * u64::from(*h))
        .sum()
}

/// Matched pages and the coarse pages packed together in shelves at a common error, with the
/// buffers kept from one try of the search to the next. A page's sides at error `t` are
/// `ceil(n step / t)` (clamped to the pool), integers of at most the pool's height: each try
/// orders the rectangles tallest first by counting them per height (no comparison sort; equal
/// heights in the order given, the coarse pages after the pages) and tests the shelves on the
/// sides so ordered; only the answer is placed.
struct Shelves {
    /// Each page's `n step`, its sides at error 1.
    size: Vec<DVec2>,
    /// The coarse pages' sides (flattened, fixed).
    coarse: Vec<(u32, u32)>,
    pool: AtlasRect,
    /// This try's sides: the pages', then the coarse pages'.
    sides: Vec<(u32, u32)>,
    /// Per height from the tallest, the first place in `order`.
    start: Vec<u32>,
    /// The rectangles tallest first, and their sides in that order.
    order: Vec<(u32, (u32, u32))>,
    /// This try's places (the pages', then the coarse pages'), and the last that fitted's.
    placed: Vec<AtlasRect>,
    fitted: Vec<AtlasRect>,
}

impl Shelves {
    fn new(asks: &[Ask], coarse: &[Option<(u32, u32)>], pool: AtlasRect) -> Shelves {
        let coarse: Vec<(u32, u32)> = coarse.iter().flatten().copied().collect();
        let n = asks.len() + coarse.len();
        Shelves {
            size: asks.iter().map(|a| a.need * a.step).collect(),
            coarse,
            pool,
            sides: Vec::with_capacity(n),
            start: Vec::new(),
            order: vec![(0, (0, 0)); n],
            placed: Vec::with_capacity(n),
            fitted: Vec::with_capacity(n),
        }
    }

    /// Sets `sides` and `order` for error `t`; `false` where one rectangle exceeds the pool.
    fn ordered(&mut self, t: f64) -> bool {
        let (pw, ph) = (self.pool.w, self.pool.h);
        let inv = 1.0 / t;
        // `ceil` clamped to [1, side], without libm's call: `as` saturates (and takes NaN to 0).
        let side = |v: f64, most: u32| {
            let i = v as u32;
            i.saturating_add(u32::from(f64::from(i) < v))
                .clamp(1, most.max(1))
        };
        // Counting sort on `pool.h - h` (tallest first), stable.
        let top = ph as usize;
        self.start.clear();
        self.start.resize(top + 2, 0);
        self.sides.clear();
        for s in &self.size {
            let (w, h) = (side(s.x * inv, pw), side(s.y * inv, ph));
            self.sides.push((w, h));
            self.start[top + 1 - h.min(ph) as usize] += 1;
        }
        for &(w, h) in &self.coarse {
            if w > pw || h > ph {
                return false;
            }
            self.sides.push((w, h));
            self.start[top + 1 - h as usize] += 1;
        }
        // A pool without room fits nothing (pages' sides were clamped to at least 1).
        if (pw == 0 || ph == 0) && !self.sides.is_empty() {
            return false;
        }
        for b in 1..self.start.len() {
            self.start[b] += self.start[b - 1];
        }
        for (k, &(w, h)) in self.sides.iter().enumerate() {
            let at = &mut self.start[top - h as usize];
            self.order[*at as usize] = (k as u32, (w, h));
            *at += 1;
        }
        true
    }

    /// Whether everything packs at error `t`; where it does, its places are kept as the last
    /// that fitted (so the answer of a search is not packed again).
    fn fits(&mut self, t: f64) -> bool {
        if !self.ordered(t) {
            return false;
        }
        let items = self.order.iter().map(|&(k, s)| (k as usize, s));
        self.placed.resize(self.sides.len(), AtlasRect::default());
        let placed = &mut self.placed;
        let fitted = shelve(&self.pool, items, |k, r| placed[k] = r);
        if fitted {
            std::mem::swap(&mut self.placed, &mut self.fitted);
        }
        fitted
    }

    /// The pages' rectangles and the coarse pages' (flattened) of the last error that fitted.
    fn last_fitted(&mut self) -> (Vec<AtlasRect>, Vec<AtlasRect>) {
        let mut rects = std::mem::take(&mut self.fitted);
        let coarse = rects.split_off(self.size.len().min(rects.len()));
        (rects, coarse)
    }
}

/// Matched pages for `plan` from `needs` (see the module docs), and this allocation's ideal
/// bound; where more tiles ask than [`super::MAX_PAGES`], the grid is coarsened (2 x 2 tiles
/// one) until they do not. Searched from the last frame's common error and ideal bound `from`
/// (the bound unknown: NaN; `None`: from this bound). The shelves' waste over the ideal bound,
/// the common error over it, changes little from frame to frame where the marks change (a
/// moving camera's), so the search starts at the bound times the last frame's ratio (where the
/// bound did not change, at the last common error itself): on the plan benchmark's moving
/// cases 2.8 to 5.0 packings an allocation, 3.8 to 8.3 from the last common error.
///
/// Unless `hopeless` says, of the ideal bound and the draws the pages would take (the pages and
/// the coarse pages), that they cannot pay: then `Err` of those two, nothing packed. The bound
/// is below every common error a packing can reach, so a test of the error that is monotone
/// (as [`super::pages_pay`]'s) and fails at the bound fails at the packing's error too.
fn matched_from(
    plan: &ShadowPlan,
    needs: &PageNeeds,
    from: Option<(f64, f64)>,
    hopeless: impl Fn(f64, usize) -> bool,
) -> Result<(Pages, f64), (f64, usize)> {
    let mut coarse;
    let mut needs = needs;
    let mut asked = needs.marked();
    while asked > super::MAX_PAGES {
        match needs.coarsened() {
            Some(c) => coarse = c,
            None => break,
        }
        needs = &coarse;
        asked = needs.marked();
    }
    let p = pool(plan);
    let asks = asks(plan, needs, asked, true);
    let (coarse, scale) = coarse_sides(plan, &p);
    let worst = asks
        .iter()
        .map(|a| (a.need * a.step).max_element())
        .fold(0.0, f64::max);
    // Largest T: every page one texel. Smallest: the ideal bound.
    let hi = worst.max(1e-12);
    let lo = ideal_target(&asks, &coarse, &p).clamp(1e-12, hi);
    let draws = asks.len() + coarse.iter().flatten().count();
    if hopeless(lo, draws) {
        return Err((lo, draws));
    }
    let mut shelves = Shelves::new(&asks, &coarse, p);
    let start = match from {
        Some((t, ideal)) if t.is_finite() && t > 0.0 => {
            let moved = ideal != lo && ideal > 0.0 && ideal.is_finite();
            (if moved { lo * (t / ideal) } else { t }, TOL)
        }
        _ => (lo, 1.25),
    };
    // The last packing that fitted is the answer's (`smallest_fitting` keeps the last fit).
    let best = smallest_fitting(lo, hi, start, |t| shelves.fits(t).then_some(()))
        .map(|(t, ())| (t, shelves.last_fitted()));
    let (target, rects, placed) = match best {
        Some((t, (rects, placed))) => (t, rects, Some(placed)),
        None => (f64::INFINITY, Vec::new(), None),
    };
    // The coarse pages' rectangles by subdivision.
    let coarse: Vec<Option<AtlasRect>> = placed.map_or_else(Vec::new, |placed| {
        let mut placed = placed.into_iter();
        coarse
            .iter()
            .map(|c| c.and_then(|_| placed.next()))
            .collect()
    });
    let g = needs.grid;
    let pages: Vec<Page> = asks
        .iter()
        .zip(&rects)
        .map(|(a, r)| Page {
            sub: a.sub,
            tile: a.tile,
            span: a.span.map(u32::from),
            rect: *r,
            predicted_m: (a.need.x * a.step.x / f64::from(r.w))
                .max(a.need.y * a.step.y / f64::from(r.h)),
        })
        .collect();
    let scale = if coarse.iter().any(Option::is_some) {
        scale
    } else {
        0
    };
    let mut out = finish(plan, g, pages, target, p, asked);
    out.used_texels += coarse.iter().flatten().map(AtlasRect::area).sum::<u64>();
    out.coarse = coarse;
    out.coarse_scale = scale;
    Ok((out, lo))
}

/// The allocation's precision: the common error is found to 0.1%.
const TOL: f64 = 1.0 + 1e-3;

/// The smallest common error in `[lo, hi]` at which `pack` fits, to 0.1%, and its packing;
/// `None` where nothing fits at `hi`. Tried from `start` (the ideal bound `lo`, or where the
/// last frame's allocation puts the error, [`matched_from`]) in steps of `step` whose
/// logarithm grows fourfold a try (down where `start` fits, up where it does not) until the
/// answer is bracketed, then bisected on `log T`: from the last frame's at a step of 0.1%, two
/// packings where the pages did not change; from the ideal bound at 1.25 (shelves waste a
/// little over it). (Packing is monotone in `T` up to the shelves' rounding; the last packing
/// that fitted is kept.)
fn smallest_fitting<R>(
    lo: f64,
    hi: f64,
    (start, step): (f64, f64),
    mut pack: impl FnMut(f64) -> Option<R>,
) -> Option<(f64, R)> {
    let start = start.clamp(lo, hi);
    let (mut lo, mut hi) = (lo, hi);
    let mut step = step.max(TOL);
    let mut best;
    match pack(start) {
        Some(r) => {
            best = Some((start, r));
            hi = start;
            // Down until one does not fit (or the bound is reached).
            let mut t = start;
            while t > lo {
                let next = (t / step).max(lo);
                match pack(next) {
                    Some(r) => {
                        best = Some((next, r));
                        hi = next;
                        t = next;
                        step = step.powi(4);
                    }
                    None => {
                        lo = next;
                        break;
                    }
                }
            }
        }
        None => {
            if start >= hi {
                return None;
            }
            lo = start;
            loop {
                let next = (lo * step).min(hi);
                match pack(next) {
                    Some(r) => {
                        best = Some((next, r));
                        hi = next;
                        break;
                    }
                    None if next >= hi => return None,
                    None => {
                        lo = next;
                        step = step.powi(4);
                    }
                }
            }
        }
    }
    while hi / lo > TOL {
        let mid = (lo * hi).sqrt();
        match pack(mid) {
            Some(r) => {
                hi = mid;
                best = Some((mid, r));
            }
            None => lo = mid,
        }
    }
    best
}

/// Fixed pages for `plan` (virtual shadow maps): each asked tile a page of its own size, the
/// neediest first where the pool holds fewer (see the module docs). Where every page has one
/// size (a virtual shadow map's levels do) the pool is a grid of slots, and a page whose
/// content the frame before held (`slots`, by [`page_key`]) keeps its slot, so that a page
/// cache need not draw it again (by its key's 64-bit hash, [`TileKeys::hash`]); `slots`
/// becomes this frame's.
pub fn fixed(plan: &ShadowPlan, needs: &PageNeeds, slots: &mut HashMap<u64, AtlasRect>) -> Pages {
    let p = pool(plan);
    let asked = needs.marked();
    let mut asks = asks(plan, needs, asked, false);
    // Neediest first where not all get a page (positive floats order as their bits: one
    // integer sort); where all do, the order only decides which free slot a new page takes.
    let neediest = |asks: &mut Vec<Ask>| {
        asks.sort_unstable_by_key(|a| std::cmp::Reverse(a.need.max_element().to_bits()));
    };
    let g = needs.grid;
    let side = |a: &Ask| {
        (
            a.step.x.round().max(1.0) as u32,
            a.step.y.round().max(1.0) as u32,
        )
    };
    let first = asks.first().map(side);
    let (rects, coarse, scale) = match first {
        Some(first) if asks.iter().all(|a| side(a) == first) => {
            let (coarse, scale, slot_pool) = coarse_strip(plan, &p, first.1);
            let capacity = (slot_pool.w / first.0) as usize * (slot_pool.h / first.1) as usize;
            if asks.len() > capacity {
                neediest(&mut asks);
            }
            let rects = slotted(plan, (&asks, first), &slot_pool, g, slots);
            (rects, coarse, scale)
        }
        _ => {
            slots.clear();
            neediest(&mut asks);
            let sides: Vec<(u32, u32)> = asks.iter().map(side).collect();
            (most_that_pack(&sides, &p), Vec::new(), 0)
        }
    };
    let mut pages = Vec::new();
    let mut target: f64 = 0.0;
    for (a, r) in asks.iter().zip(&rects) {
        let m = (a.need.x * a.step.x / f64::from(r.w)).max(a.need.y * a.step.y / f64::from(r.h));
        target = target.max(m);
        pages.push(Page {
            sub: a.sub,
            tile: a.tile,
            span: a.span.map(u32::from),
            rect: *r,
            predicted_m: m,
        });
    }
    let mut out = finish(plan, g, pages, target, p, asked);
    out.used_texels += coarse.iter().flatten().map(AtlasRect::area).sum::<u64>();
    out.coarse = coarse;
    out.coarse_scale = scale;
    out
}

/// Fixed-size pages' coarse pages (as matched pages', [`coarse_sides`]: each level's whole
/// virtual map at `1 / COARSE` of its resolution or coarser) in whole rows of `row` texels at
/// the bottom of `pool`, so that the slots above keep their places while the coarse pages keep
/// their sides: their rectangles by subdivision, their scale (0: none), and the pool left to
/// the slots. A virtual shadow map's tile without a page (new on screen since the marking
/// frame, or refused by a full pool) takes its level's coarse page, as the practitioners'
/// maps fall back to a coarser mip or level, before the fallback map.
fn coarse_strip(
    plan: &ShadowPlan,
    pool: &AtlasRect,
    row: u32,
) -> (Vec<Option<AtlasRect>>, u32, AtlasRect) {
    let (sides, scale) = coarse_sides(plan, pool);
    let flat: Vec<(u32, u32)> = sides.iter().flatten().copied().collect();
    let none = (vec![None; sides.len()], 0, *pool);
    if flat.is_empty() || row == 0 {
        return none;
    }
    let mut h = row;
    while h < pool.h {
        let strip = AtlasRect {
            x: pool.x,
            y: pool.y + pool.h - h,
            w: pool.w,
            h,
        };
        if let Some(rects) = shelf_pack(&flat, &strip) {
            let mut placed = rects.into_iter();
            let coarse = sides
                .iter()
                .map(|s| s.and_then(|_| placed.next()))
                .collect();
            let left = AtlasRect {
                h: pool.h - h,
                ..*pool
            };
            return (coarse, scale, left);
        }
        h += row;
    }
    none
}

/// The most of `sides`, in order, that pack into `pool` (bisection on the count), packed.
fn most_that_pack(sides: &[(u32, u32)], pool: &AtlasRect) -> Vec<AtlasRect> {
    let (mut lo, mut hi) = (0, sides.len());
    if shelf_pack(sides, pool).is_some() {
        lo = hi;
    }
    while hi - lo > 1 {
        let mid = (lo + hi) / 2;
        if shelf_pack(&sides[..mid], pool).is_some() {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    shelf_pack(&sides[..lo], pool).unwrap_or_default()
}

/// `asks` (neediest first), every page of sides `side`, in the pool's grid of slots: as many as
/// there are slots, each kept in the slot `slots` had for its content where that slot is
/// free, the rest in the free slots in order; `slots` becomes this frame's.
fn slotted(
    plan: &ShadowPlan,
    (asks, side): (&[Ask], (u32, u32)),
    pool: &AtlasRect,
    grid: u32,
    slots: &mut HashMap<u64, AtlasRect>,
) -> Vec<AtlasRect> {
    let (cols, rows) = (pool.w / side.0, pool.h / side.1);
    let n = asks.len().min((cols * rows) as usize);
    let slot = |k: u32| AtlasRect {
        x: pool.x + (k % cols) * side.0,
        y: pool.y + (k / cols) * side.1,
        w: side.0,
        h: side.1,
    };
    let at = |r: &AtlasRect| {
        let (dx, dy) = (r.x.checked_sub(pool.x)?, r.y.checked_sub(pool.y)?);
        let fits = (r.w, r.h) == side && dx % side.0 == 0 && dy % side.1 == 0;
        (fits && dx / side.0 < cols && dy / side.1 < rows)
            .then_some((dy / side.1) * cols + dx / side.0)
    };
    let home = AtlasRect {
        x: 0,
        y: 0,
        w: side.0,
        h: side.1,
    };
    let by_sub: Vec<TileKeys> = plan
        .subdivisions
        .iter()
        .map(|s| TileKeys::new(s.clip_from_world, &s.rect, grid, side, plan.atlas_size))
        .collect();
    let keys: Vec<Option<u64>> = asks[..n]
        .iter()
        .map(|a| Some(by_sub.get(a.sub as usize)?.hash((a.tile[0], a.tile[1]))))
        .collect();
    let mut taken = vec![false; (cols * rows) as usize];
    let mut out: Vec<Option<AtlasRect>> = keys
        .iter()
        .map(|k| {
            let r = slots.get(k.as_ref()?)?;
            let i = at(r)? as usize;
            (!std::mem::replace(&mut taken[i], true)).then_some(*r)
        })
        .collect();
    let mut free = (0..cols * rows).filter(|&k| !taken[k as usize]);
    for r in out.iter_mut().filter(|r| r.is_none()) {
        *r = free.next().map(slot);
    }
    let out: Vec<AtlasRect> = out.into_iter().map(|r| r.unwrap_or(home)).collect();
    slots.clear();
    slots.extend(keys.iter().zip(&out).filter_map(|(k, r)| Some(((*k)?, *r))));
    out
}

fn finish(
    plan: &ShadowPlan,
    grid: u32,
    pages: Vec<Page>,
    target_m: f64,
    pool: AtlasRect,
    asked: usize,
) -> Pages {
    let g = grid as usize;
    let mut table = vec![u32::MAX; plan.subdivisions.len() * g * g];
    for (k, page) in pages.iter().enumerate() {
        let at = (page.sub as usize * g + page.tile[1] as usize) * g + page.tile[0] as usize;
        if let Some(slot) = table.get_mut(at) {
            *slot = k as u32;
        }
    }
    let used_texels = pages.iter().map(|p| p.rect.area()).sum();
    Pages {
        grid,
        dropped: asked.saturating_sub(pages.len()),
        pages,
        table,
        target_m,
        pool_texels: pool.area(),
        used_texels,
        asked,
        coarse: Vec::new(),
        coarse_scale: 0,
    }
}

impl ShadowPlan {
    /// This plan with pages allocated from `needs` (matched, or fixed with `fixed`), found by
    /// the marking pass for this plan's subdivisions.
    pub fn with_pages(self, needs: &PageNeeds, fixed_size: bool) -> ShadowPlan {
        self.with_pages_from(needs, fixed_size, &mut PageMemory::default())
    }

    /// [`Self::with_pages`] from what the frame before left in `memory` (matched pages searched
    /// from its common error, `matched_from`; fixed-size pages kept in its slots, [`fixed`]), and
    /// `memory` updated.
    pub fn with_pages_from(
        mut self,
        needs: &PageNeeds,
        fixed_size: bool,
        memory: &mut PageMemory,
    ) -> ShadowPlan {
        let pages = if fixed_size {
            fixed(&self, needs, &mut memory.slots)
        } else {
            match self.matched_unless(needs, memory, |_, _| false) {
                Ok(p) => p,
                Err(_) => unreachable!("nothing is hopeless"),
            }
        };
        self.pages = Some(pages);
        self
    }

    /// Matched pages for this plan from `needs`, searched from what the frame before left in
    /// `memory` (updated), as [`Self::with_pages_from`] allocates them; unless `hopeless` says
    /// of their ideal bound and draws that they cannot pay: then those two and `memory` as it
    /// was ([`matched_from`]).
    pub(super) fn matched_unless(
        &self,
        needs: &PageNeeds,
        memory: &mut PageMemory,
        hopeless: impl Fn(f64, usize) -> bool,
    ) -> Result<Pages, (f64, usize)> {
        let (p, ideal) = matched_from(self, needs, memory.matched, hopeless)?;
        memory.matched = Some((p.target_m, ideal)).filter(|(t, _)| t.is_finite());
        Ok(p)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Matched pages for `plan` from `needs`, searched from the common error `from` a frame
    /// before reached (its bound unknown), or from the ideal bound.
    fn matched(plan: &ShadowPlan, needs: &PageNeeds, from: Option<f64>) -> Pages {
        let from = from.map(|t| (t, f64::NAN));
        match matched_from(plan, needs, from, |_, _| false) {
            Ok((pages, _)) => pages,
            Err(_) => unreachable!("nothing is hopeless"),
        }
    }

    /// Needs on a grid of 8 for every subdivision of `plan`: a tile unmarked with probability
    /// `empty`, else `need(a, b)` of two uniform numbers in [0, 1) (a fixed generator from
    /// `seed`).
    fn random_needs(
        plan: &ShadowPlan,
        mut seed: u64,
        empty: f32,
        need: impl Fn(f32, f32) -> [f32; 2],
    ) -> PageNeeds {
        let g = 8u32;
        let mut next = || {
            seed = seed
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            (seed >> 40) as f32 / (1u64 << 24) as f32
        };
        let need = (0..plan.subdivisions.len() * (g * g) as usize)
            .map(|_| {
                let (m, a, b) = (next(), next(), next());
                if m < empty { [0.0, 0.0] } else { need(a, b) }
            })
            .collect();
        PageNeeds {
            grid: g,
            need,
            cells: Vec::new(),
        }
    }

    /// The search for the common error against a packing that fits from a known threshold:
    /// found to 0.1% (above it, never below), from any start in the bracket and at either
    /// step; `None` where the bracket's top does not fit; the top itself where the bracket is
    /// one point; two packings from a start that is the answer.
    #[test]
    fn the_smallest_fitting_error_is_found_to_a_tenth_of_a_percent() {
        for threshold in [1.0001, 1.3, 3.7, 42.0, 99.9] {
            for start in [
                (1.0, 1.25),
                (1.0, TOL),
                (threshold, TOL),
                (60.0, TOL),
                (100.0, 1.25),
            ] {
                let pack = |t: f64| (t >= threshold).then_some(t);
                let (t, r) = smallest_fitting(1.0, 100.0, start, pack).expect("fits below 100");
                assert_eq!(t, r);
                assert!(
                    t >= threshold && t <= threshold * TOL,
                    "{threshold} {start:?}: {t}"
                );
            }
        }
        let none = |t: f64| (t >= 60.0).then_some(());
        assert!(smallest_fitting(1.0, 50.0, (1.0, 1.25), none).is_none());
        assert!(smallest_fitting(1.0, 50.0, (50.0, TOL), none).is_none());
        assert_eq!(
            smallest_fitting(5.0, 5.0, (1.0, 1.25), |t: f64| (t >= 5.0).then_some(())).map(|r| r.0),
            Some(5.0)
        );
        let tries = std::cell::Cell::new(0);
        let counted = |t: f64| {
            tries.set(tries.get() + 1);
            (t >= 3.7).then_some(())
        };
        smallest_fitting(1.0, 100.0, (3.7, TOL), counted);
        assert_eq!(tries.get(), 2);
    }

    /// Pages of a span of cells: with every tile's pixels in a quarter of its cells (half of
    /// each axis), the pages' texels at the common error are the spans', so the common error
    /// falls by about 2 (the area a quarter; the shelves' rounding keeps it within 1.8 to
    /// 2.2), each page's predicted `m` is its need over its texels per span (`n r.wh share /
    /// (G w)`, computed here from the span), and fixed-size pages ignore the cells.
    #[test]
    fn a_page_of_a_span_of_cells_takes_the_spans_texels() {
        let plan = super::super::test_plan();
        let whole = random_needs(&plan, 5, 0.3, |a, b| [1.0 + 3.0 * a, 1.0 + 3.0 * b]);
        // Columns 8..=23 and rows 0..=15: half of each axis.
        let cells = vec![[0x00ff_ff00, 0x0000_ffff]; whole.need.len()];
        let half = PageNeeds {
            cells,
            ..whole.clone()
        };
        let (a, b) = (matched(&plan, &whole, None), matched(&plan, &half, None));
        let ratio = a.target_m / b.target_m;
        assert!(
            (1.8..=2.2).contains(&ratio),
            "common error {} against {}",
            a.target_m,
            b.target_m
        );
        let g = f64::from(half.grid);
        for p in &b.pages {
            assert_eq!(p.span, [8, 0, 23, 15]);
            let r = plan.subdivisions[p.sub as usize].rect;
            let n = half
                .at(p.sub as usize, p.tile[0], p.tile[1])
                .expect("marked");
            let m_x = n.x * f64::from(r.w) * 0.5 / (g * f64::from(p.rect.w));
            let m_y = n.y * f64::from(r.h) * 0.5 / (g * f64::from(p.rect.h));
            assert!((p.predicted_m - m_x.max(m_y)).abs() <= 1e-12 * p.predicted_m);
            assert!(p.predicted_m <= b.target_m * (1.0 + 1e-12));
        }
        let mut slots = HashMap::default();
        let fixed_pages = fixed(&plan, &half, &mut slots);
        assert!(
            fixed_pages
                .pages
                .iter()
                .all(|p| p.span == crate::math::plan::pages::WHOLE)
        );
    }

    /// A held frame's allocation (searched from the common error the frame before reached,
    /// or from a stale one) reaches the same common error as one from scratch, to the search's
    /// 0.1%, and packs within the pool: the start only saves packings.
    #[test]
    fn an_allocation_from_the_last_frames_error_matches_one_from_scratch() {
        let plan = super::super::test_plan();
        let needs = random_needs(&plan, 11, 0.4, |a, b| [0.5 + 4.0 * a, 0.5 + 4.0 * b]);
        let fresh = matched(&plan, &needs, None);
        assert!(fresh.target_m.is_finite() && !fresh.pages.is_empty());
        for from in [
            fresh.target_m,
            fresh.target_m * 1.07,
            fresh.target_m / 3.0,
            1e9,
        ] {
            let held = matched(&plan, &needs, Some(from));
            let ratio = held.target_m / fresh.target_m;
            assert!((1.0 / TOL..=TOL).contains(&ratio), "from {from}: {ratio}");
            assert_eq!(held.pages.len(), fresh.pages.len());
            assert!(held.used_texels <= held.pool_texels, "from {from}");
        }
        // From the frame before's error and bound, where the needs changed (as a moving
        // camera's do): started at this bound times the last waste, the same error.
        let (_, ideal) = matched_from(&plan, &needs, None, |_, _| false).expect("packed");
        assert!(ideal > 0.0 && ideal <= fresh.target_m, "{ideal}");
        let moved = random_needs(&plan, 12, 0.4, |a, b| [0.6 + 4.0 * a, 0.4 + 4.4 * b]);
        let fresh_moved = matched(&plan, &moved, None);
        for last in [
            (fresh.target_m, ideal),
            (fresh.target_m * 1.5, ideal),
            (fresh.target_m, ideal * 0.2),
            (1e9, f64::NAN),
        ] {
            let (held, _) = matched_from(&plan, &moved, Some(last), |_, _| false).expect("packed");
            let ratio = held.target_m / fresh_moved.target_m;
            assert!((1.0 / TOL..=TOL).contains(&ratio), "from {last:?}: {ratio}");
            assert!(held.used_texels <= held.pool_texels, "from {last:?}");
        }
    }

    /// The matched allocation's shelves (a counting sort by height per try) against the same
    /// shelves built from a comparison sort: at the common error found, the pages' and the
    /// coarse pages' rectangles are those of the pages' sides `ceil(n step / t)` and the coarse
    /// pages' stably sorted tallest first and shelved, all apart and inside the pool; no page
    /// above the common error.
    #[test]
    fn matched_pages_are_shelves_of_their_sides_sorted_by_height() {
        let plan = super::super::test_plan();
        let needs = random_needs(&plan, 5, 0.3, |a, b| [0.2 + 6.0 * a * a, 0.2 + 6.0 * b]);
        let got = matched(&plan, &needs, None);
        let t = got.target_m;
        assert!(
            t.is_finite() && got.pages.len() > 100,
            "{} pages",
            got.pages.len()
        );
        let p = pool(&plan);
        let mut sides: Vec<(u32, u32)> = asks(&plan, &needs, needs.marked(), true)
            .iter()
            .map(|a| {
                // As the allocation divides (by the reciprocal: at a `ceil` boundary a quotient
                // may differ in its last bit).
                let s = (a.need * a.step * (1.0 / t)).ceil();
                (
                    (s.x.max(1.0) as u32).min(p.w),
                    (s.y.max(1.0) as u32).min(p.h),
                )
            })
            .collect();
        let n = sides.len();
        assert_eq!(n, got.pages.len());
        sides.extend(coarse_sides(&plan, &p).0.iter().flatten());
        let mut order: Vec<usize> = (0..sides.len()).collect();
        order.sort_by_key(|&k| std::cmp::Reverse(sides[k].1));
        let want = shelf_pack_in(&sides, order, &p).expect("fits at the common error");
        let have: Vec<AtlasRect> = got
            .pages
            .iter()
            .map(|q| q.rect)
            .chain(got.coarse.iter().flatten().copied())
            .collect();
        assert_eq!(have, want);
        for (k, r) in have.iter().enumerate() {
            assert!(r.x + r.w <= p.x + p.w && r.y + r.h <= p.y + p.h, "{r:?}");
            assert!(have[k + 1..].iter().all(|q| !r.overlaps(q)), "{r:?}");
        }
        assert!(got.pages.iter().all(|q| q.predicted_m <= t * (1.0 + 1e-12)));
    }

    /// Shelves: every rectangle inside the pool, none overlapping, its sides kept; too much
    /// area is refused.
    #[test]
    fn shelf_packing_keeps_the_rectangles_apart_and_inside() {
        let pool = AtlasRect {
            x: 0,
            y: 0,
            w: 256,
            h: 200,
        };
        let mut seed = 7u64;
        let mut next = |n: u32| {
            seed = seed
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            1 + ((seed >> 33) as u32 % n)
        };
        let sides: Vec<(u32, u32)> = (0..300).map(|_| (next(20), next(12))).collect();
        let rects = shelf_pack(&sides, &pool).expect("fits");
        for (k, r) in rects.iter().enumerate() {
            assert_eq!((r.w, r.h), sides[k]);
            assert!(r.x + r.w <= pool.w && r.y + r.h <= pool.h, "{r:?}");
            for q in &rects[k + 1..] {
                assert!(!r.overlaps(q), "{r:?} {q:?}");
            }
        }
        let too_many: Vec<(u32, u32)> = (0..1000).map(|_| (16, 16)).collect();
        assert!(shelf_pack(&too_many, &pool).is_none());
        assert!(shelf_pack(&[(257, 1)], &pool).is_none());
    }
}
