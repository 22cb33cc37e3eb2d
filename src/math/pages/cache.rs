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
//! each row's linear part (its x, y, z entries) rounded to 2^-24 of its largest, its offset
//! (the w entry) to 2^-24 of itself, with both scales (their f64s rounded to 24 significant
//! bits). A point `p` then moves by at most about `2^-24 (|L| |p| + |o|)` texels between two maps
//! of one key: 2^-24 of the texel coordinates themselves, 0.01 of a texel where they reach 1.5e5
//! (1 cm texels at 1.5 km), where rounding the linear part against a large offset would allow
//! tens of texels (a slowly turning light's pages kept while their content moved: the first
//! version's step, found by review). f64 round-off of one map is far below either. (A key of
//! each row over its largest alone would not see a row scaled as a whole: a level twice as
//! coarse whose offset scales with it, which a first version took for the same page.)
//!
//! # A point's resolution
//! The texel width at a world point `p` is that of the map that shadows it (its subdivision's,
//! or in a paged plan its tile's page, [`ShadowPlan::map_at`]): `1 / sqrt(|det J|)`, `J` the
//! Jacobian of the map's texel coordinates over the light plane's `(u, v)` at `p`, by central
//! differences ([`texel_width_at`]). A virtual shadow map's level change doubles or halves it;
//! a camera-relative warp moves it a little every frame.

use std::collections::HashSet;

use glam::{DMat4, DVec3, DVec4};

use crate::math::plan::output::ShadowPlan;

/// A page's content as a map of world points to its own texels (see the module docs): each
/// row's linear part in steps of 2^-24 of its largest entry and its offset in steps of 2^-24
/// of itself, then each row's two scales.
pub type PageKey = ([i64; 24], (u32, u32));

/// Quantisation of a [`PageKey`]'s entries: 2^-24 of each row's largest.
const STEPS: f64 = (1u64 << 24) as f64;

/// The rows of a map `m` (clip from world) drawn into rectangle `rect` of an atlas of side `r`
/// in the page's own texels: `X, Y, Z, W` (see the module docs).
pub fn page_rows(m: DMat4, rect: &crate::math::plan::atlas::AtlasRect, r: u32) -> [DVec4; 4] {
    let half = f64::from(r) / 2.0;
    let (x, y, z, w) = (m.row(0), m.row(1), m.row(2), m.row(3));
    [
        (x + w) * half - w * f64::from(rect.x),
        (w - y) * half - w * f64::from(rect.y),
        z,
        w,
    ]
}

/// Whether two pages' rows ([`page_rows`]) hold the same texels for every purpose here: each
/// row's linear part within `2^-18` of its largest entry and its offset within `2^-18` of
/// itself (and of one unit). A point on the page moves by at most about `2^-17` of its texel
/// coordinates' size (0.04 of a texel where they reach 1e4, as in the scenes here; 0.6 where
/// they reach 1.5e5, 1 cm texels 1.5 km away, where this tolerance is too loose and should be
/// taken in texels) and a depth by about `2^-17`. A tolerance, not a key: SSM's plan refitted
/// every frame to the same pixels of a still camera differs a little from frame to frame (the
/// GPU's reductions; measured: at `2^-23` the cache kept 426 to 886 of 984 pages a frame, at
/// `2^-18` 970 to 984).
pub fn same_rows(a: &[DVec4; 4], b: &[DVec4; 4]) -> bool {
    const TOL: f64 = 1.0 / (1u64 << 18) as f64;
    a.iter().zip(b).all(|(a, b)| {
        let linear = a
            .truncate()
            .abs()
            .max_element()
            .max(b.truncate().abs().max_element());
        let offset = a.w.abs().max(b.w.abs());
        (a.truncate() - b.truncate()).abs().max_element() <= TOL * linear
            && (a.w - b.w).abs() <= TOL * (offset + 1.0)
    })
}

/// The key of a map `m` (clip from world) drawn into rectangle `rect` of an atlas of side `r`.
pub fn page_key(m: DMat4, rect: &crate::math::plan::atlas::AtlasRect, r: u32) -> PageKey {
    let rows = page_rows(m, rect, r);
    let mut key = [0i64; 24];
    for (k, row) in rows.iter().enumerate() {
        quantise(row, k, &mut key);
    }
    (key, (rect.w, rect.h))
}

/// Row `k` of a key: its linear part in steps of 2^-24 of its largest entry, its offset in
/// steps of 2^-24 of itself, and those two scales (24 of their 53 significant bits, rounded).
fn quantise(row: &DVec4, k: usize, key: &mut [i64; 24]) {
    let linear = row.truncate().abs().max_element();
    let offset = row.w.abs();
    let (step, step_w) = (linear.max(1e-300) / STEPS, offset.max(1e-300) / STEPS);
    // Rounded half away from zero, as `f64::round` but for the last bit where `v + 0.5` rounds
    // (a key is only compared with keys made the same way), without libm's call (`as`
    // saturates and takes NaN to 0, as `round() as i64` does).
    let round = |v: f64| (v + 0.5f64.copysign(v)) as i64;
    key[4 * k] = round(row.x / step);
    key[4 * k + 1] = round(row.y / step);
    key[4 * k + 2] = round(row.z / step);
    key[4 * k + 3] = round(row.w / step_w);
    let bits = |v: f64| (v.to_bits() as i64 + (1 << 28)) >> 29;
    key[16 + 2 * k] = bits(linear);
    key[17 + 2 * k] = bits(offset);
}

/// The keys of one subdivision's tiles' pages, of `side` texels, without a matrix product per
/// tile. With the page factor of [`crate::math::plan::pages::page_from_virtual`] (page
/// `e = (0, 0, side)`, `k = G side / r.wh`), tile `(a, b)`'s rows in its own texels are
///
/// ```text
///   X = X0 - a side_x W,   X0 = (R / 2) k_x (x + w) - k_x r.x w
///   Y = Y0 - b side_y W,   Y0 = (R / 2) k_y (w - y) - k_y r.y w
/// ```
///
/// and `Z`, `W` its subdivision's: those two rows are quantised once.
pub struct TileKeys {
    x0: DVec4,
    y0: DVec4,
    w: DVec4,
    side: (u32, u32),
    zw: [i64; 24],
}

impl TileKeys {
    /// The keys of the tiles of a subdivision of map `m` and rectangle `r` in a grid of `grid`
    /// tiles, pages of `side`, atlas side `atlas`.
    pub fn new(
        m: DMat4,
        r: &crate::math::plan::atlas::AtlasRect,
        grid: u32,
        side: (u32, u32),
        atlas: u32,
    ) -> Self {
        let half = f64::from(atlas) / 2.0;
        let g = f64::from(grid);
        let kx = g * f64::from(side.0) / f64::from(r.w.max(1));
        let ky = g * f64::from(side.1) / f64::from(r.h.max(1));
        let (x, y, z, w) = (m.row(0), m.row(1), m.row(2), m.row(3));
        let mut zw = [0i64; 24];
        quantise(&z, 2, &mut zw);
        quantise(&w, 3, &mut zw);
        Self {
            x0: (x + w) * (half * kx) - w * (kx * f64::from(r.x)),
            y0: (w - y) * (half * ky) - w * (ky * f64::from(r.y)),
            w,
            side,
            zw,
        }
    }

    /// A 64-bit hash of tile `(a, b)`'s key (what the allocation keeps slots by: two pages
    /// whose hashes collide at most share a slot's claim, which the renderer's cache, comparing
    /// whole keys, redraws).
    pub fn hash(&self, tile: (u32, u32)) -> u64 {
        use std::hash::{Hash, Hasher};
        let mut h = rustc_hash::FxHasher::default();
        self.key(tile).hash(&mut h);
        h.finish()
    }

    /// Tile `(a, b)`'s page key (equal to [`page_key`] of its page's map up to the last
    /// step's rounding).
    pub fn key(&self, (a, b): (u32, u32)) -> PageKey {
        let mut key = self.zw;
        quantise(
            &(self.x0 - self.w * (f64::from(a) * f64::from(self.side.0))),
            0,
            &mut key,
        );
        quantise(
            &(self.y0 - self.w * (f64::from(b) * f64::from(self.side.1))),
            1,
            &mut key,
        );
        (key, self.side)
    }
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

    /// A tile's key without a matrix product ([`TileKeys`]) is the key of its page's map
    /// ([`page_key`] of the page factor times the map), each entry within one step of the
    /// last rounding, the rows' scales equal; another tile's is another key.
    #[test]
    fn a_tiles_key_is_its_pages_key() {
        use crate::math::plan::pages::page_from_virtual;
        let r = 1024u32;
        let m = DMat4::from_cols(
            DVec4::new(0.0021, 0.0003, 0.0005, 0.0),
            DVec4::new(0.0001, 0.0, 0.0007, 0.0),
            DVec4::new(-0.0004, 0.0023, 0.0001, 0.0),
            DVec4::new(-0.31, 0.27, 0.45, 1.0),
        );
        let virt = rect(96, 40, 2048, 1024);
        let side = (32, 32);
        let home = rect(0, 0, 32, 32);
        let keys = TileKeys::new(m, &virt, 64, side, r);
        for (a, b) in [(0, 0), (3, 7), (63, 63), (40, 2)] {
            let want = page_key(
                page_from_virtual(&virt, 64, (a, b), crate::math::plan::pages::WHOLE, &home, r) * m,
                &home,
                r,
            );
            let got = keys.key((a, b));
            assert_eq!(got.1, want.1);
            for (g, w) in got.0.iter().zip(&want.0) {
                assert!(
                    (g - w).abs() <= 1,
                    "tile {a},{b}: {:?} against {:?}",
                    got.0,
                    want.0
                );
            }
            assert_ne!(keys.key((a, b)), keys.key((a + 1, b)));
        }
    }

    /// Far from the origin (texel coordinates of 1.5e5: 1 cm texels 1.5 km away) a map that
    /// moves a point there by a tenth of a texel is another page, and one that moves it by a
    /// thousandth is the same (the first version's step, 2^-24 of a row's largest entry, the
    /// offset, let maps that moved such a point by about 13 texels share a key).
    #[test]
    fn far_from_the_origin_a_tenth_of_a_texel_is_another_page() {
        let r = 1024u32;
        let a = rect(0, 0, 32, 32);
        // Local texel rows X = 100 x - 1.5e5 (a point at x = 1500 lies at texel 0), Y = 100 z.
        let local = |ax: f64| {
            let half = f64::from(r) / 2.0;
            let w = DVec4::new(0.0, 0.0, 0.0, 1.0);
            let lx = DVec4::new(ax, 0.0, 0.0, -1.5e5);
            let ly = DVec4::new(0.0, 0.0, 100.0, 0.0);
            let x = lx / half - w;
            let y = w - ly / half;
            DMat4::from_cols(x, y, DVec4::new(0.0, 0.001, 0.0, 0.5), w).transpose()
        };
        let base = page_key(local(100.0), &a, r);
        assert_ne!(base, page_key(local(100.0 + 0.1 / 1500.0), &a, r));
        assert_eq!(base, page_key(local(100.0 + 0.001 / 1500.0), &a, r));
    }
}
