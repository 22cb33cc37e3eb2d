//! Pages: texels only where pixels need them (issue 31). A paged plan is a plan as any method
//! builds it (its subdivisions, their warps and selection planes, and the fallback map of a
//! plan fitted to an earlier frame's pixels), whose rectangles are *virtual*: each
//! subdivision's rectangle is cut into a grid of `G x G` tiles, and only the tiles that some
//! pixel selects get texels, each its own rectangle of the atlas (a page) at the resolution its
//! pixels need. The atlas is the pool: the same texel count as every other method's.
//!
//! # The page transform
//! A subdivision's `clip_from_world` maps a point to atlas texel `t` in its rectangle `r`
//! (x right, y down). Its tile is `floor(G (t - r.xy) / r.wh)`, and the page `e` of tile
//! `(a, b)` holds it at `t' = e.xy + (G (t - r.xy) / r.wh - (a, b)) e.wh`: affine in `t`,
//! `t' = k t + o` with `k = G e.wh / r.wh` and `o = e.xy - k r.xy - (a, b) e.wh`. In clip
//! space (`t_x = (x / w + 1) R / 2`, `t_y = (1 - y / w) R / 2`) that is a left factor acting on
//! the rows x and y only:
//!
//! ```text
//!   x' = k_x x + (k_x + 2 o_x / R - 1) w,     y' = k_y y + (1 - k_y - 2 o_y / R) w
//! ```
//!
//! ([`page_from_virtual`]); depth and `w` are untouched, so the page's texels are the
//! subdivision's warp at `k` times its resolution per axis, and its error is the
//! subdivision's divided by `k` (`m` of a texel is inversely proportional to its size along
//! each axis; equal `k` on both axes divides the texel's largest extent exactly by `k`). The
//! shaders apply the same factor (`page_map` in `wgsl/pages.wgsl`).
//!
//! # Spans of cells
//! A tile's pixels rarely fill it (receivers between trees and buildings, a silhouette across
//! it), and texels beside them are texels no pixel sees (bench.md's `unseen`). So each tile is
//! also cut into `CELLS x CELLS` cells, the marking pass records the columns and rows of cells
//! its pixels lie in (two bit masks, [`PageNeeds::cells`]), and a matched page holds only the
//! span of cells they cover: corner `c` (in tiles, from the tile's corner) and share `f` of the
//! tile per axis. The page `e` then holds texel `t` at
//!
//! ```text
//!   t' = e.xy + (G (t - r.xy) / r.wh - (a, b) - c) e.wh / f
//! ```
//!
//! the same form, `k = G e.wh / (f r.wh)`, `o = e.xy - k r.xy - ((a, b) + c) e.wh / f`, and its
//! sides at a common error are `f` times the whole tile's. A point of
//! the tile outside the span (new on screen since the marking) takes its coarse page, as a
//! point of a tile without a page does. Fixed-size pages (virtual shadow maps) stay whole: a
//! level's pages are its resolution's. On the quick sweep the spans hold 47% to 65% of their
//! tiles' texels (a CPU marking of the same pixels: 16 cells per side 51% to 68%, 32 cells 47%
//! to 65%), so the common error falls by about the square root of that.
//!
//! # What a tile needs
//! The marking pass (`wgsl/sample_bounds.wgsl`) records for each tile the largest
//! `(n_x, n_y)` over its pixels, where `n_x`, `n_y` are the pixel's per-axis errors in the
//! subdivision's own rectangle (texel width over pixel width along atlas x and y), each scaled
//! by the texel's largest extent over the larger width (1 for rectangular texels, more for
//! sheared ones), so that scaling both sides by the same factor bounds the headline `m`. A
//! page of `(w, h)` texels holding the share `f` of its tile then gives the tile's pixels at
//! most `max(n_x f_x r.w / (G w), n_y f_y r.h / (G h))` (`f = 1` for a whole tile). [`alloc`]
//! chooses the sides.
//!
//! May use the rooms below: geometry, the plan's types, the error analysis (the CPU marking,
//! [`marks`]), the build base (the texel cut of a region). The choice and the renderer call it.

pub mod alloc;
pub mod cache;
pub mod marks;

use glam::DVec2;

use crate::math::plan::output::{ShadowPlan, Subdivision};
pub use crate::math::plan::pages::{
    CELLS, COARSE, COARSE_SHARE, DEFAULT_GRID, MAX_GRID, MAX_PAGES, Page, PageNeeds, Pages, WHOLE,
    page_from_virtual, tile_of,
};
use crate::math::plan::settings::MethodSettings;

impl ShadowPlan {
    /// What the shadow pass draws: each subdivision's rectangle, or in a paged plan each page
    /// (its tile's part of the subdivision's receiver region, its own matrix and rectangle),
    /// then each coarse page (the whole region) and every subdivision that is not paged (the
    /// fallback map).
    pub fn draws(&self) -> Vec<Subdivision> {
        let Some(pages) = &self.pages else {
            return self.subdivisions.clone();
        };
        let uv = (
            self.light_from_world.row(0).truncate(),
            self.light_from_world.row(1).truncate(),
        );
        let mut out: Vec<Subdivision> = pages
            .pages
            .iter()
            .filter_map(|page| {
                let s = self.subdivisions.get(page.sub as usize)?;
                let g = f64::from(pages.grid);
                let tile = DVec2::new(f64::from(page.tile[0]), f64::from(page.tile[1]));
                let r = &s.rect;
                let step = DVec2::new(f64::from(r.w), f64::from(r.h)) / g;
                let corner = DVec2::new(f64::from(r.x), f64::from(r.y));
                // One texel of the subdivision around the page's cells: a caster over a texel
                // the page holds is drawn, also where the texel lies outside the subdivision's
                // region (a fitted region's edge, which the lookup's offsets and PCF reach past):
                // the light-plane preimage of the texel box, cut from a box three times the
                // region's (the box's sides are half-planes of the light plane, see
                // `cut_to_texels`).
                let (at, size) = crate::math::plan::pages::span_box(page.span);
                let lo = corner + (tile + at) * step - DVec2::ONE;
                let hi = corner + (tile + at + size) * step + DVec2::ONE;
                let region = crate::math::build::samples::cut_to_texels(
                    s,
                    self.atlas_size,
                    uv,
                    (lo, hi),
                    &around(&s.ls_region),
                );
                let factor = page_from_virtual(
                    r,
                    pages.grid,
                    (page.tile[0], page.tile[1]),
                    page.span,
                    &page.rect,
                    self.atlas_size,
                );
                Some(Subdivision {
                    clip_from_world: factor * s.clip_from_world,
                    rect: page.rect,
                    ls_region: if region.len() >= 3 {
                        region
                    } else {
                        s.ls_region.clone()
                    },
                    ..s.clone()
                })
            })
            .collect();
        // The coarse pages: each subdivision's whole region into its coarse rectangle.
        for (i, s) in self.subdivisions.iter().enumerate() {
            if let Some(c) = pages.coarse_of(i) {
                let factor = page_from_virtual(
                    &s.rect,
                    1,
                    (0, 0),
                    crate::math::plan::pages::WHOLE,
                    c,
                    self.atlas_size,
                );
                out.push(Subdivision {
                    clip_from_world: factor * s.clip_from_world,
                    rect: *c,
                    ..s.clone()
                });
            }
        }
        if let Some(f) = self.fallback.and_then(|f| self.subdivisions.get(f)) {
            out.push(f.clone());
        }
        out
    }
}

/// The level scale after a frame whose pages took `pool_use` of the pool, `asked` tiles
/// asking and `allocated` getting one: the pages' area goes as `1 / s^2` (a level's texels
/// are `s` pixel footprints wide), so where tiles were refused the scale grows by the square
/// root of asked over allocated (and 5% more), and below 60% of the pool it shrinks toward
/// 70% use by the square root of the use over 0.7, by at most 10% a frame (room kept for a
/// moving camera's pages, which grow the frame after, and for the pages a level's edge adds:
/// a step too far refuses tiles, whose pixels take the fallback map).
pub fn next_scale(scale: f64, pool_use: f64, asked: usize, allocated: usize) -> f64 {
    let s = if asked > allocated {
        scale * (asked as f64 / allocated.max(1) as f64).sqrt() * 1.05
    } else if pool_use < 0.6 {
        scale * (pool_use.max(1e-3) / 0.7).sqrt().max(0.9)
    } else {
        scale
    };
    s.clamp(1.0 / 16.0, 16.0)
}

/// Whether marks of a plan built with settings `a` serve a plan of settings `b`: the same but
/// for virtual shadow maps' level scale, which follows the pool ([`next_scale`]).
pub fn marks_serve(a: &MethodSettings, b: &MethodSettings) -> bool {
    MethodSettings {
        vsm_scale: b.vsm_scale,
        ..*a
    } == *b
}

/// Whether marks of `marked` still serve `plan` for the same camera and scene: the same
/// settings but for the level scale ([`marks_serve`]), light and subdivisions, each
/// subdivision's rectangle the same and its map within the page cache's tolerance
/// ([`cache::same_rows`]: SSM's plan refitted every frame to a still camera's pixels differs
/// in its last digits). Then the marking pass would find the same tiles at the same needs, up
/// to that drift, and a still view need not run it again.
pub fn marks_still_serve(marked: &ShadowPlan, plan: &ShadowPlan) -> bool {
    marks_serve(&marked.settings, &plan.settings)
        && marked.light_dir == plan.light_dir
        && marked.atlas_size == plan.atlas_size
        && marked.fallback == plan.fallback
        && marked.subdivisions.len() == plan.subdivisions.len()
        && marked
            .subdivisions
            .iter()
            .zip(&plan.subdivisions)
            .all(|(a, b)| {
                let rows =
                    |s: &Subdivision| cache::page_rows(s.clip_from_world, &s.rect, plan.atlas_size);
                a.rect == b.rect && cache::same_rows(&rows(a), &rows(b))
            })
}

/// Whether `paged`'s pages pay for their draws against its rectangles: the rectangles'
/// predicted maximum `was` (`predicted_max_m`) lowered to the pages' common error `T` by more
/// than the same drop by resolution would cost (the derivation of
/// [`split_pays`](crate::math::plan::settings::split_pays), with `n` the draws pages add, pages
/// and coarse pages less the subdivisions they replace, at [`MethodSettings::page_cost`] each,
/// and the marking pass's fixed [`MethodSettings::paging_cost`]). A plan without pages
/// has nothing to pay; fixed-size pages (virtual shadow maps, which have no rectangles to
/// draw instead) always do.
pub fn pages_pay(paged: &ShadowPlan) -> bool {
    let Some(pages) = &paged.pages else {
        return false;
    };
    if paged.settings.method.always_paged() {
        return true;
    }
    let draws = pages.pages.len() + pages.coarse.iter().flatten().count();
    pays_at(paged, pages.target_m, draws)
}

/// Whether pages of common error `target` taking `draws` draws (pages and coarse pages) pay
/// for themselves against `plan`'s rectangles ([`pages_pay`]); monotone in `target`.
fn pays_at(plan: &ShadowPlan, target: f64, draws: usize) -> bool {
    let replaced = plan.subdivisions.len() - usize::from(plan.fallback.is_some());
    let s = &plan.settings;
    crate::math::plan::settings::drop_pays(
        plan.predicted_max_m,
        target,
        draws.saturating_sub(replaced) as f64 * s.page_cost + s.paging_cost,
    )
}

/// What paging carries from one frame to the next, as [`crate::math::ChoiceMemory`] carries
/// the adaptive choice: virtual shadow maps' level scale ([`next_scale`]), the common error
/// the last matched pages reached (the next allocation's search starts there: two packings
/// where the marks did not change, [`ShadowPlan::with_pages_from`]) and where the last fixed-size pages
/// lay (a page of the same content keeps its slot, [`alloc::fixed`]: what a page cache needs).
#[derive(Clone, Debug)]
pub struct PageMemory {
    /// The level scale for the next frame ([`MethodSettings::vsm_scale`]).
    pub vsm_scale: f64,
    /// The last matched allocation's common error and ideal bound (the next starts where
    /// the one over the other puts its own bound, [`ShadowPlan::with_pages_from`]).
    pub matched: Option<(f64, f64)>,
    /// The last fixed-size pages' slots, by their content's hash ([`cache::TileKeys::hash`]).
    pub slots: rustc_hash::FxHashMap<u64, crate::math::plan::atlas::AtlasRect>,
}

impl Default for PageMemory {
    fn default() -> Self {
        Self {
            vsm_scale: 1.0,
            matched: None,
            slots: Default::default(),
        }
    }
}

/// `marked` (a plan marked in an earlier frame) paged from its marks `needs`, as a renderer
/// that plans every frame pages it, `memory` carried from the frame before and updated.
/// `moved`: the camera moved since the marking frame, so its pixels cross into the tiles
/// around the marked ones (the needs dilated, [`PageNeeds::dilated`]). With `adaptive` on,
/// where the pages do not pay ([`pages_pay`]) the rectangles are drawn (the plan keeps its
/// fallback map, and its choice says why).
pub fn paged_from_marks(
    marked: &ShadowPlan,
    needs: &PageNeeds,
    moved: bool,
    memory: &mut PageMemory,
) -> ShadowPlan {
    let dilated;
    let needs = if moved {
        dilated = needs.dilated();
        &dilated
    } else {
        needs
    };
    let fixed = marked.settings.method.always_paged();
    let paged = if marked.settings.adaptive && !fixed {
        // Pages that cannot pay at the pool's ideal bound, below any common error a packing
        // reaches, are not packed (a moving camera's whole tiles mostly do not pay; their
        // packings were 60% of its frame's allocation).
        let cannot = |lo: f64, draws: usize| !pays_at(marked, lo, draws);
        match marked.matched_unless(needs, memory, cannot) {
            Ok(pages) => {
                let mut paged = marked.clone();
                paged.pages = Some(pages);
                paged
            }
            Err((lo, n)) => {
                let bound = format!("at least {lo:.4} (the pool's bound)");
                return rectangles(marked.clone(), &bound, n);
            }
        }
    } else {
        marked.clone().with_pages_from(needs, fixed, memory)
    };
    if let Some(p) = &paged.pages {
        memory.vsm_scale = next_scale(memory.vsm_scale, p.pool_use(), p.asked, p.pages.len());
    }
    if paged.settings.adaptive && !fixed && paged.pages.is_some() && !pages_pay(&paged) {
        let (t, n) = paged.pages.as_ref().map_or((f64::NAN, 0), |p| {
            (
                p.target_m,
                p.pages.len() + p.coarse.iter().flatten().count(),
            )
        });
        // The marked plan as it was: only its pages were set.
        let mut rects = paged;
        rects.pages.clone_from(&marked.pages);
        return rectangles(rects, &format!("{t:.4}"), n);
    }
    paged
}

/// The marked plan `rects` drawn with its rectangles where its pages, of common error `t` (as
/// said) in `n` pages, do not pay: its choice says why.
fn rectangles(mut rects: ShadowPlan, t: &str, n: usize) -> ShadowPlan {
    let note = format!(
        "pages do not pay: their common error {t} against the rectangles' {:.4} for {n} pages",
        rects.predicted_max_m
    );
    rects.choice.why = if rects.choice.why.is_empty() {
        note
    } else {
        format!("{}; {note}", rects.choice.why)
    };
    rects
}

/// The box around `region`'s box three times its size (the region where it has no extent).
fn around(region: &[DVec2]) -> Vec<DVec2> {
    let Some(first) = region.first() else {
        return Vec::new();
    };
    let (lo, hi) = region
        .iter()
        .fold((*first, *first), |(lo, hi), p| (lo.min(*p), hi.max(*p)));
    let e = hi - lo;
    if !(e.x > 0.0 && e.y > 0.0 && e.is_finite()) {
        return region.to_vec();
    }
    let (lo, hi) = (lo - e, hi + e);
    vec![lo, DVec2::new(hi.x, lo.y), hi, DVec2::new(lo.x, hi.y)]
}

/// The unit tests' plan: the default settings, a camera at the origin looking down -z, the
/// light 0.7 rad off the view, no scene bounds.
#[cfg(test)]
pub(crate) fn test_plan() -> ShadowPlan {
    let cam = crate::math::Camera::look_at(glam::DVec3::ZERO, glam::DVec3::NEG_Z, glam::DVec3::Y);
    let light = crate::math::Light::from_view_angle(&cam, 0.7, 0.0);
    crate::math::build_plan(&cam, &light, None, &MethodSettings::default()).expect("plan")
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Every texel a page holds is inside the light-plane region its casters are culled to,
    /// also where it lies outside its subdivision's region (a border tile's texels beyond the
    /// region, which the lookup's offsets and PCF reach): each texel centre of the page (a grid
    /// of them) is taken back to the light plane by solving the page's projective map for it
    /// (two linear equations, not the culling's half-planes). Seen failing with the regions cut
    /// to the subdivision's region, as they were (the first page's corner texel outside it).
    #[test]
    fn a_pages_culling_region_holds_every_texel_it_holds() {
        let plan = test_plan();
        let g = 8u32;
        let per = (g * g) as usize;
        let needs = PageNeeds {
            grid: g,
            need: vec![[0.5, 0.5]; plan.subdivisions.len() * per],
            cells: Vec::new(),
        };
        let paged = plan.with_pages(&needs, false);
        let pages = paged.pages.as_ref().expect("pages");
        assert!(pages.pages.len() > 20, "{} pages", pages.pages.len());
        let (u, v) = (
            paged.light_from_world.row(0).truncate(),
            paged.light_from_world.row(1).truncate(),
        );
        let r = f64::from(paged.atlas_size);
        let draws = paged.draws();
        let mut outside_own = 0;
        for (page, d) in pages.pages.iter().zip(&draws) {
            let own = &paged.subdivisions[page.sub as usize].ls_region;
            let m = d.clip_from_world;
            // Clip row k at light-plane point q (light depth does not enter x, y, w).
            let row = |k: usize| {
                let w = m.row(k);
                (DVec2::new(w.truncate().dot(u), w.truncate().dot(v)), w.w)
            };
            let ((ax, ox), (ay, oy), (aw, ow)) = (row(0), row(1), row(3));
            let e = &page.rect;
            for i in 0..=4 {
                for j in 0..=4 {
                    let t = DVec2::new(
                        f64::from(e.x) + 0.5 + f64::from(e.w - 1) * f64::from(i) / 4.0,
                        f64::from(e.y) + 0.5 + f64::from(e.h - 1) * f64::from(j) / 4.0,
                    );
                    let (nx, ny) = (2.0 * t.x / r - 1.0, 1.0 - 2.0 * t.y / r);
                    // (ax - nx aw) . q = nx ow - ox, (ay - ny aw) . q = ny ow - oy.
                    let (a, b) = (ax - nx * aw, ay - ny * aw);
                    let (ca, cb) = (nx * ow - ox, ny * ow - oy);
                    let det = a.x * b.y - a.y * b.x;
                    assert!(det.abs() > 1e-12, "singular at {t}");
                    let q = DVec2::new(ca * b.y - cb * a.y, a.x * cb - b.x * ca) / det;
                    let scale = d.ls_region.iter().map(|p| p.length()).fold(1.0, f64::max);
                    assert!(
                        crate::math::geometry::polygon::contains(&d.ls_region, q, 1e-9 * scale),
                        "page {page:?}: texel {t} at {q} outside its culling region"
                    );
                    if !crate::math::geometry::polygon::contains(own, q, 1e-9 * scale) {
                        outside_own += 1;
                    }
                }
            }
        }
        assert!(
            outside_own > 0,
            "some texels lie outside their subdivision's region"
        );
    }

    /// Marks still serve the same plan, a plan drifted within the cache's tolerance, not one
    /// moved by a texel's thousandth (far from the origin: the rows' offsets), another light or
    /// another rectangle.
    #[test]
    fn marks_still_serve_the_same_plan_drifted_in_its_last_digits_only() {
        let plan = test_plan();
        assert!(marks_still_serve(&plan, &plan));
        let shifted = |by: f64| {
            let mut p = plan.clone();
            for s in &mut p.subdivisions {
                s.clip_from_world.w_axis.x += by * s.clip_from_world.w_axis.x.abs().max(1.0);
            }
            p
        };
        assert!(marks_still_serve(&plan, &shifted(1e-9)));
        assert!(!marks_still_serve(&plan, &shifted(1e-3)));
        let mut turned = plan.clone();
        turned.light_dir = (turned.light_dir + glam::DVec3::new(1e-6, 0.0, 0.0)).normalize();
        assert!(!marks_still_serve(&plan, &turned));
        let mut moved = plan.clone();
        moved.subdivisions[0].rect.x += 1;
        assert!(!marks_still_serve(&plan, &moved));
    }

    /// A plan without pages has none to pay for.
    #[test]
    fn a_plan_without_pages_pays_for_none() {
        assert!(!pages_pay(&test_plan()));
    }

    /// Pages pay where their common error `T` is at most `was / sqrt(1 + n page_cost +
    /// paging_cost)` of the rectangles' predicted maximum, `n` the draws they add: on either
    /// side of that bound, by 0.1%, with and without the marking pass's fixed cost.
    #[test]
    fn pages_pay_where_their_drop_beats_their_draws_and_the_marking_pass() {
        let plan = test_plan();
        let g = 4usize;
        let need = vec![[1.0f32, 1.0]; plan.subdivisions.len() * g * g];
        let mut paged = plan.with_pages(
            &PageNeeds {
                grid: 4,
                need,
                cells: Vec::new(),
            },
            false,
        );
        let p = paged.pages.as_ref().expect("pages");
        let t = p.target_m;
        // Draws the pages add: pages and coarse pages, less the subdivisions they replace.
        let n = (p.pages.len() + p.coarse.iter().flatten().count()) as f64
            - (paged.subdivisions.len() - usize::from(paged.fallback.is_some())) as f64;
        assert!(t.is_finite() && n > 10.0, "T {t}, n {n}");
        for (page_cost, paging_cost) in [(0.003, 0.0), (0.003, 1.5), (0.0, 4.0)] {
            paged.settings.page_cost = page_cost;
            paged.settings.paging_cost = paging_cost;
            let bound = t * (1.0 + n * page_cost + paging_cost).sqrt();
            paged.predicted_max_m = bound * 1.001;
            assert!(
                pages_pay(&paged),
                "{page_cost} {paging_cost}: at 1.001 x the bound"
            );
            paged.predicted_max_m = bound * 0.999;
            assert!(
                !pages_pay(&paged),
                "{page_cost} {paging_cost}: at 0.999 x the bound"
            );
        }
    }

    /// Pages that cannot pay at the pool's ideal bound are not packed, and what is drawn is
    /// what the full allocation would decide: over rectangles' maxima from below the bound to
    /// above the pages' common error, a plan is drawn with pages exactly where its fully
    /// packed pages pay; below the bound without packing (its choice says the bound), between
    /// the bound and the common error after packing.
    #[test]
    fn pages_left_unpacked_are_those_that_would_not_pay() {
        let mut plan = test_plan();
        plan.settings.adaptive = true;
        plan.settings.page_cost = 0.003;
        plan.settings.paging_cost = 1.5;
        let g = 4usize;
        let needs = PageNeeds {
            grid: 4,
            need: (0..plan.subdivisions.len() * g * g)
                .map(|i| [0.5 + (i % 7) as f32, 0.5 + (i % 5) as f32])
                .collect(),
            cells: Vec::new(),
        };
        let full = plan.clone().with_pages(&needs, false);
        let t = full.pages.as_ref().expect("pages").target_m;
        let (mut early, mut late, mut paid) = (0, 0, 0);
        for step in 0..120 {
            // The rectangles' maximum from 0.8 to 2.6 times the pages' common error.
            let was = t * 0.8 * 1.01f64.powi(step);
            let (mut p, mut f) = (plan.clone(), full.clone());
            (p.predicted_max_m, f.predicted_max_m) = (was, was);
            let pays = pages_pay(&f);
            let got = paged_from_marks(&p, &needs, false, &mut PageMemory::default());
            assert_eq!(
                got.pages.is_some(),
                pays,
                "was {was}, T {t}: {}",
                got.choice.why
            );
            match (pays, got.choice.why.contains("the pool's bound")) {
                (true, _) => paid += 1,
                (false, true) => early += 1,
                (false, false) => {
                    assert!(
                        got.choice.why.contains("pages do not pay"),
                        "{}",
                        got.choice.why
                    );
                    late += 1
                }
            }
        }
        assert!(
            paid > 0 && early > 0 && late > 0,
            "{paid} paid, {early} early, {late} late"
        );
    }

    #[test]
    fn the_level_scale_coarsens_on_refusal_and_refines_with_room() {
        // Four times the tiles the pool held: twice the texel size (a quarter of the area).
        assert!((next_scale(1.0, 1.0, 400, 100) - 2.1).abs() < 1e-12);
        // A quarter of the pool used: toward 70%, by at most 10% a frame; 58% used: by
        // sqrt(0.58 / 0.7) = 0.91 (above the 10% step's 0.9).
        assert!((next_scale(1.0, 0.25, 50, 50) - 0.9).abs() < 1e-12);
        assert!((next_scale(1.0, 0.58, 50, 50) - (0.58f64 / 0.7).sqrt()).abs() < 1e-12);
        assert_eq!(next_scale(1.0, 0.65, 50, 50), 1.0);
        assert_eq!(next_scale(16.0, 1.0, 500, 5), 16.0);
    }
}
