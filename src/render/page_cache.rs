//! Cached pages: a paged plan's pages drawn only where the atlas does not already hold them,
//! as virtual shadow maps hold still (a page whose content and place did not change is not
//! drawn again).
//!
//! A page's texels are a function of its map into its own texels
//! ([`crate::math::pages::cache::page_rows`]: its matrix, wherever the pool puts it; its sides
//! are its rectangle's), the casters drawn into it and the scene; two maps within the f32
//! rounding the pass draws with are the same ([`crate::math::pages::cache::same_rows`]). The cache records, for each page of the
//! last frame, that content at the page's rectangle, and every rectangle the last frame drew.
//! A page of this frame whose rectangle holds the same content is kept (not drawn); every
//! other page, coarse page and the fallback map is cleared to the far depth under its scissor
//! and drawn, and each rectangle the last frame drew that this frame does not is cleared, so
//! that the atlas is what a frame drawn in full would leave: this frame's draws on the far
//! depth (a lookup's filter near a page's edge reads its neighbours' texels), up to f32
//! round-off (casters are drawn relative to the eye: a kept page holds the eye position of the
//! frame that drew it). Clearing a
//! vacated rectangle never touches a kept page: both were drawn by the last frame, whose draws
//! are disjoint (pages, coarse pages and the fallback map are packed apart). A frame drawn
//! without the cache (or not paged), the first after it and a new atlas clear the whole atlas;
//! another scene keeps no page.

use rustc_hash::{FxHashMap as HashMap, FxHashSet as HashSet};
use std::hash::{Hash, Hasher};

use crate::math::Subdivision;
use crate::math::pages::cache::{page_rows, same_rows};
use crate::math::plan::atlas::AtlasRect;

/// What one rectangle of the atlas holds: the page's map into its own texels
/// ([`page_rows`]), its casters' hash, the scene.
#[derive(Clone, Copy, Debug)]
struct Content {
    rows: [glam::DVec4; 4],
    casters: u64,
    scene: u64,
}

impl Content {
    /// The same texels ([`same_rows`]: within the f32 rounding the pass draws with).
    fn same(&self, o: &Content) -> bool {
        self.casters == o.casters && self.scene == o.scene && same_rows(&self.rows, &o.rows)
    }
}

/// The cache (see the module docs).
#[derive(Default)]
pub(super) struct PageCache {
    held: HashMap<[u32; 4], Content>,
    /// Every rectangle the last frame drew (empty: the atlas is to be cleared).
    last: Vec<AtlasRect>,
    /// The atlas the records are of (its side and its creation).
    atlas: (u32, u64),
}

/// What the shadow pass does this frame.
pub(super) struct Redraw {
    /// Whether the pass keeps the atlas (load) instead of clearing it.
    pub keep: bool,
    /// Per draw, whether it is drawn (false: kept from an earlier frame).
    pub draw: Vec<bool>,
    /// Rectangles the last frame drew and this one does not, cleared first.
    pub vacated: Vec<AtlasRect>,
}

impl Redraw {
    /// Pages kept from an earlier frame.
    pub fn kept(&self) -> usize {
        self.draw.iter().filter(|d| !**d).count()
    }
}

fn at(r: &AtlasRect) -> [u32; 4] {
    [r.x, r.y, r.w, r.h]
}

impl PageCache {
    /// This frame's redraws for `draws`, the first `pages` of them pages, with `casters` per
    /// draw, of scene `scene` into atlas `atlas` (side, creation); `on`: the cache is used.
    pub(super) fn frame(
        &mut self,
        draws: &[Subdivision],
        pages: usize,
        casters: &[Vec<usize>],
        (scene, atlas): (u64, (u32, u64)),
        on: bool,
    ) -> Redraw {
        let on = on && pages > 0;
        if !on || atlas != self.atlas {
            self.held.clear();
            self.last.clear();
        }
        self.atlas = atlas;
        let mut redraw = Redraw {
            keep: false,
            draw: vec![true; draws.len()],
            vacated: Vec::new(),
        };
        if !on {
            return redraw;
        }
        let mut contents: Vec<Content> = draws[..pages]
            .iter()
            .zip(casters.iter().map(Some).chain(std::iter::repeat(None)))
            .map(|(d, list)| {
                let mut h = rustc_hash::FxHasher::default();
                list.map_or(&[][..], |c| &c[..]).hash(&mut h);
                Content {
                    rows: page_rows(d.clip_from_world, &d.rect, atlas.0),
                    casters: h.finish(),
                    scene,
                }
            })
            .collect();
        let rects: Vec<AtlasRect> = draws.iter().map(|d| d.rect).collect();
        if !self.last.is_empty() {
            let now: HashSet<[u32; 4]> = rects.iter().map(at).collect();
            redraw.keep = true;
            redraw.vacated = self
                .last
                .iter()
                .filter(|r| !now.contains(&at(r)))
                .copied()
                .collect();
            for (k, content) in contents.iter_mut().enumerate() {
                match self.held.get(&at(&rects[k])) {
                    // Kept: the atlas holds what was drawn, so that is what is recorded (a
                    // map drifting a little each frame is drawn again once it has drifted
                    // beyond the tolerance from what the atlas holds).
                    Some(held) if held.same(content) => {
                        redraw.draw[k] = false;
                        *content = *held;
                    }
                    _ => {}
                }
            }
        }
        self.held = rects[..pages].iter().map(at).zip(contents).collect();
        self.last = rects;
        redraw
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn page(x: u32, shift: f64) -> Subdivision {
        let mut s = crate::math::pages::test_plan().subdivisions[0].clone();
        s.rect = AtlasRect {
            x,
            y: 0,
            w: 16,
            h: 16,
        };
        s.clip_from_world = glam::DMat4::from_translation(glam::DVec3::new(shift, 0.0, 0.0));
        s
    }

    /// A page is kept only where the frame before drew the same content at the same place,
    /// into the same atlas, of the same scene; without the cache, or after a frame without it,
    /// everything is drawn.
    #[test]
    fn a_page_is_kept_only_where_its_content_is_already_in_place() {
        let mut c = PageCache::default();
        let draws = vec![page(0, 0.0), page(16, 0.5), page(32, 0.0)];
        let casters = vec![vec![1, 2], vec![3], vec![]];
        let at = (7, (1024, 1));
        let first = c.frame(&draws, 2, &casters, at, true);
        assert!(
            !first.keep && first.draw == [true, true, true],
            "a first frame clears"
        );
        let held = c.frame(&draws, 2, &casters, at, true);
        assert_eq!(held.draw, [false, false, true], "the third is not a page");
        // Another map, other casters, another place, another scene, another atlas.
        let mut moved = draws.clone();
        moved[0].clip_from_world = glam::DMat4::from_translation(glam::DVec3::new(0.25, 0.0, 0.0));
        assert_eq!(
            c.frame(&moved, 2, &casters, at, true).draw,
            [true, false, true]
        );
        let other = vec![vec![1], vec![3], vec![]];
        assert_eq!(
            c.frame(&moved, 2, &other, at, true).draw,
            [true, false, true]
        );
        let mut placed = moved.clone();
        placed[1].rect.x = 48;
        placed[1].clip_from_world =
            glam::DMat4::from_translation(glam::DVec3::new(0.5 + 2.0 * 32.0 / 1024.0, 0.0, 0.0));
        let placed_frame = c.frame(&placed, 2, &other, at, true);
        assert_eq!(placed_frame.draw, [false, true, true]);
        assert_eq!(
            placed_frame.vacated.len(),
            1,
            "the page's old place is cleared"
        );
        assert_eq!(placed_frame.vacated[0].x, 16);
        assert_eq!(
            c.frame(&placed, 2, &other, (8, (1024, 1)), true).draw,
            [true, true, true]
        );
        assert_eq!(
            c.frame(&placed, 2, &other, (8, (1024, 2)), true).draw,
            [true, true, true]
        );
        let off = c.frame(&placed, 2, &other, (8, (1024, 2)), false);
        assert!(!off.keep && off.draw == [true, true, true]);
        assert_eq!(
            c.frame(&placed, 2, &other, (8, (1024, 2)), true).draw,
            [true, true, true]
        );
    }

    /// A map that differs from the drawn one in its last digits (a plan refitted to the same
    /// pixels) is the same page; one drifting that little every frame is drawn again once it
    /// has drifted beyond the tolerance from what the atlas holds, not never.
    #[test]
    fn a_map_drifting_in_its_last_digits_is_kept_until_it_has_drifted() {
        let mut c = PageCache::default();
        let at = (7, (1024, 1));
        let casters = vec![vec![1]];
        let mut d = vec![page(0, 0.5)];
        c.frame(&d, 1, &casters, at, true);
        let mut redrawn = Vec::new();
        for f in 1..=200 {
            d[0].clip_from_world = glam::DMat4::from_translation(glam::DVec3::new(
                0.5 * (1.0 + 2e-7 * f64::from(f)),
                0.0,
                0.0,
            ));
            if c.frame(&d, 1, &casters, at, true).draw[0] {
                redrawn.push(f);
            }
        }
        assert!(
            !redrawn.is_empty() && redrawn[0] > 10,
            "redrawn at {redrawn:?}"
        );
        assert!(redrawn.len() < 20, "redrawn at {redrawn:?}");
    }
}
