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
//! shaders apply the same factor (`page_map` in `wgsl/lookup.wgsl`).
//!
//! # What a tile needs
//! The marking pass (`wgsl/sample_bounds.wgsl`) records for each tile the largest
//! `(n_x, n_y)` over its pixels, where `n_x`, `n_y` are the pixel's per-axis errors in the
//! subdivision's own rectangle (texel width over pixel width along atlas x and y), each scaled
//! by the texel's largest extent over the larger width (1 for rectangular texels, more for
//! sheared ones), so that scaling both sides by the same factor bounds the headline `m`. A
//! page of `(w, h)` texels then gives the tile's pixels at most
//! `max(n_x r.w / (G w), n_y r.h / (G h))`. [`alloc`] chooses the sides.
//!
//! May use the rooms below: geometry, the plan's types, the build base (the texel cut of a
//! region). The choice and the renderer call it.

pub mod alloc;

use glam::DVec2;

use crate::math::plan::output::{ShadowPlan, Subdivision};
pub use crate::math::plan::pages::{
    DEFAULT_GRID, MAX_GRID, MAX_PAGES, Page, PageNeeds, Pages, page_from_virtual, tile_of,
};

impl ShadowPlan {
    /// What the shadow pass draws: each subdivision's rectangle, or in a paged plan each page
    /// (its tile's part of the subdivision's receiver region, its own matrix and rectangle)
    /// and every subdivision that is not paged (the fallback map).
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
                let (a, b) = (f64::from(page.tile[0]), f64::from(page.tile[1]));
                let r = &s.rect;
                let step = DVec2::new(f64::from(r.w), f64::from(r.h)) / g;
                let corner = DVec2::new(f64::from(r.x), f64::from(r.y));
                // One texel of the subdivision around the tile: a caster over a texel the page
                // holds is drawn.
                let lo = corner + DVec2::new(a, b) * step - DVec2::ONE;
                let hi = corner + DVec2::new(a + 1.0, b + 1.0) * step + DVec2::ONE;
                let region = crate::math::build::samples::cut_to_texels(
                    s,
                    self.atlas_size,
                    uv,
                    (lo, hi),
                    &s.ls_region,
                );
                let factor = page_from_virtual(
                    r,
                    pages.grid,
                    (page.tile[0], page.tile[1]),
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
        if let Some(f) = self.fallback.and_then(|f| self.subdivisions.get(f)) {
            out.push(f.clone());
        }
        out
    }
}
