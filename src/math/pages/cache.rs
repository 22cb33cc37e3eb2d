//! What a page cache would keep from one frame to the next, and where a point's resolution
//! changes: the two measures of shimmer and reuse that pages add (issue 31, point 6).
//!
//! # A page's content
//! A page holds the depths of the casters over its tile, rasterised by its matrix `M`
//! (`clip_from_world`, the page factor applied) into its rectangle `e` of the pool. Rebuilt in
//! the page's own texels, `t_local = t - e.xy` with `t = ((x / w + 1) R / 2, (1 - y / w) R / 2)`:
//!
//! ```text
//!   X = (R / 2) (x + w) - e.x w,   Y = (R / 2) (w - y) - e.y w,   Z = z,   W = w
//! ```
//!
//! (rows of `M`; `R` the atlas side). Two pages of a static scene hold the same texels exactly
//! when these four rows agree and their sides agree, wherever the pool placed them: such a
//! page need not be drawn again if its texels were kept. (No common factor may be divided
//! out: the shadow pass writes `Z` itself as the depth, not `Z / W`.) [`PageKey`] is that map,
//! each row rounded to 2^-24 of its largest entry, with that entry's scale (its f64 rounded
//! to 24 significant bits): f64 round-off of the same map is far below that, and a map that
//! differs by less is the same page for every purpose here. (A key of each row's entries over
//! its largest alone would not see a row scaled as a whole: a level twice as coarse whose
//! offset scales with it, which a first version took for the same page.)
//!
//! # A point's resolution
//! The texel width at a world point `p` is that of the map that shadows it (its subdivision's,
//! or in a paged plan its tile's page, [`ShadowPlan::map_at`]): `1 / sqrt(|det J|)`, `J` the
//! Jacobian of the map's texel coordinates over the light plane's `(u, v)` at `p`, by central
//! differences ([`texel_width_at`]). A virtual shadow map's level change doubles or halves it;
//! a camera-relative warp moves it a little every frame.

use std::collections::HashSet;

use glam::{DMat4, DVec3};

use crate::math::plan::output::ShadowPlan;

/// A page's content as a map of world points to its own texels (see the module docs): each
/// row's entries in steps of 2^-24 of its largest, then each row's largest entry's scale.
pub type PageKey = ([i64; 20], (u32, u32));

/// Quantisation of a [`PageKey`]'s entries: 2^-24 of each row's largest.
const STEPS: f64 = (1u64 << 24) as f64;

/// The key of a map `m` (clip from world) drawn into rectangle `rect` of an atlas of side `r`.
pub fn page_key(m: DMat4, rect: &crate::math::plan::atlas::AtlasRect, r: u32) -> PageKey {
    let half = f64::from(r) / 2.0;
    let (x, y, z, w) = (m.row(0), m.row(1), m.row(2), m.row(3));
    let rows = [
        (x + w) * half - w * f64::from(rect.x),
        (w - y) * half - w * f64::from(rect.y),
        z,
        w,
    ];
    let mut key = [0i64; 20];
    for (k, row) in rows.iter().enumerate() {
        let largest = row.abs().max_element();
        let step = largest.max(1e-300) / STEPS;
        for (c, v) in row.to_array().iter().enumerate() {
            key[4 * k + c] = (v / step).round() as i64;
        }
        // 24 of the 53 significant bits, rounded.
        key[16 + k] = (largest.to_bits() as i64 + (1 << 28)) >> 29;
    }
    (key, (rect.w, rect.h))
}

/// The keys of `plan`'s pages (none for a plan without pages; the fallback map is not a page).
pub fn page_keys(plan: &ShadowPlan) -> HashSet<PageKey> {
    let Some(pages) = &plan.pages else {
        return HashSet::new();
    };
    pages
        .pages
        .iter()
        .filter_map(|page| {
            let s = plan.subdivisions.get(page.sub as usize)?;
            let m = pages.page_clip(page, &s.rect, s.clip_from_world, plan.atlas_size);
            Some(page_key(m, &page.rect, plan.atlas_size))
        })
        .collect()
}

/// Of `now`'s pages, how many a cache holding `before`'s would keep.
pub fn kept(before: &HashSet<PageKey>, now: &HashSet<PageKey>) -> usize {
    now.intersection(before).count()
}

/// The world width of the texel that shadows `p` (see the module docs); `None` where no map
/// does or the map is degenerate there.
pub fn texel_width_at(plan: &ShadowPlan, p: DVec3) -> Option<f64> {
    let i = plan.select(p)?;
    let (m, _) = plan.map_at(i, p);
    let r = f64::from(plan.atlas_size);
    let texel = |q: DVec3| {
        let c = m * q.extend(1.0);
        (c.w > 0.0)
            .then(|| glam::DVec2::new((c.x / c.w + 1.0) * r / 2.0, (1.0 - c.y / c.w) * r / 2.0))
    };
    let u = plan.light_from_world.row(0).truncate().normalize_or_zero();
    let v = plan.light_from_world.row(1).truncate().normalize_or_zero();
    let h = 1e-4 * (p.length() + 1.0);
    let du = (texel(p + u * h)? - texel(p - u * h)?) / (2.0 * h);
    let dv = (texel(p + v * h)? - texel(p - v * h)?) / (2.0 * h);
    let det = (du.x * dv.y - du.y * dv.x).abs();
    (det.is_finite() && det > 0.0).then(|| 1.0 / det.sqrt())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::math::plan::atlas::AtlasRect;
    use glam::DVec4;

    fn rect(x: u32, y: u32, w: u32, h: u32) -> AtlasRect {
        AtlasRect { x, y, w, h }
    }

    /// The same map placed elsewhere in the pool is the same page (moved by the page factor's
    /// translation, checked on a point's texel); a map one hundredth of a texel over, a side
    /// one texel longer, the map scaled as a whole (its depth is written unscaled by `W`) or
    /// its texel rows scaled with their offsets (a level twice as coarse) is another page.
    #[test]
    fn a_page_is_its_map_to_its_own_texels_wherever_the_pool_puts_it() {
        let r = 1024u32;
        let m = DMat4::from_cols(
            DVec4::new(0.01, 0.0, 0.002, 0.0),
            DVec4::new(0.0, 0.0, 0.0, 0.0),
            DVec4::new(0.0, 0.013, 0.001, 0.0),
            DVec4::new(-0.3, 0.2, 0.5, 1.0),
        );
        let a = rect(64, 128, 32, 32);
        // The same texels at pool position (300, 40): shift by (236, -88) texels, i.e. clip x
        // by +2 * 236 / R and clip y by +2 * 88 / R (y down in texels).
        let shift = DMat4::from_cols(
            DVec4::X,
            DVec4::Y,
            DVec4::Z,
            DVec4::new(2.0 * 236.0 / 1024.0, 2.0 * 88.0 / 1024.0, 0.0, 1.0),
        );
        let b = rect(300, 40, 32, 32);
        assert_eq!(page_key(m, &a, r), page_key(shift * m, &b, r));
        assert_ne!(page_key(m, &a, r), page_key(m * 3.0, &a, r));
        let local = |m: DMat4| {
            // The map whose texel rows in its own texels are `m`'s local rows times two.
            let half = f64::from(r) / 2.0;
            let (x, y, w) = (m.row(0), m.row(1), m.row(3));
            let lx = ((x + w) * half - w * f64::from(a.x)) * 2.0;
            let ly = ((w - y) * half - w * f64::from(a.y)) * 2.0;
            let x2 = (lx + w * f64::from(a.x)) / half - w;
            let y2 = w - (ly + w * f64::from(a.y)) / half;
            DMat4::from_cols(x2, y2, m.row(2), w).transpose()
        };
        assert_eq!(page_key(local(m), &a, r).1, page_key(m, &a, r).1);
        assert_ne!(page_key(local(m), &a, r), page_key(m, &a, r));
        let same_rows = |k: PageKey| k.0[..16].to_vec();
        assert_eq!(
            same_rows(page_key(local(m), &a, r)),
            same_rows(page_key(m, &a, r)),
            "each row's entries over its largest alone are the same: only its scale tells"
        );
        let nudge = DMat4::from_cols(
            DVec4::X,
            DVec4::Y,
            DVec4::Z,
            DVec4::new(0.02 / 1024.0, 0.0, 0.0, 1.0),
        );
        assert_ne!(page_key(m, &a, r), page_key(nudge * m, &a, r));
        assert_ne!(page_key(m, &a, r), page_key(m, &rect(64, 128, 33, 32), r));
    }
}
