//! The demo's pages ([`crate::math::pages`]), one frame late as the sample fit is: each frame
//! draws the plan marked in an earlier frame with the pages its pixels asked for, and has this
//! frame's plan marked for a later one ([`crate::render::Renderer::mark_next`]). Virtual shadow
//! maps' level scale follows the pool: coarser where pages were refused, finer where the pool
//! has room.

use super::App;
use crate::math::{Camera, Light, Method, MethodSettings, ShadowPlan, build_plan_visible};

/// What the pages keep from frame to frame.
#[derive(Clone, Debug)]
pub(super) struct Paging {
    /// Virtual shadow maps' level scale ([`MethodSettings::vsm_scale`]).
    pub(super) vsm_scale: f64,
}

impl Default for Paging {
    fn default() -> Self {
        Self { vsm_scale: 1.0 }
    }
}

/// Whether `method`'s plans are paged.
pub(super) fn paged(method: &MethodSettings) -> bool {
    method.pages || method.method.always_paged()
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

impl App {
    /// The plan to draw for `plan` (this frame's): where the settings page it, the plan marked
    /// in an earlier frame with its pages, and `plan` marked for a later frame; until marks
    /// arrive (and where the device cannot mark: no compute shaders, or the fit to the samples
    /// off) the plan as it is, or for virtual shadow maps, whose levels are virtual until
    /// paged, the uniform map of the same atlas, with a message.
    pub(super) fn paged_plan(
        &mut self,
        plan: ShadowPlan,
        method: &MethodSettings,
        (camera, light, visible): (&Camera, &Light, Option<(f64, f64)>),
    ) -> ShadowPlan {
        self.renderer.mark_next(None);
        if !paged(method) {
            return plan;
        }
        let can = self.settings.render.sample_bounds
            && self.renderer.can_fit_samples()
            && plan.fallback.is_some();
        let stand_in = |plan: ShadowPlan| {
            if !method.method.always_paged() {
                return plan;
            }
            let uniform = MethodSettings {
                method: Method::Uniform,
                ..*method
            };
            build_plan_visible(camera, light, Some(&self.scene.bounds), visible, &uniform)
                .unwrap_or(plan)
        };
        if !can {
            self.frame_messages.push(
                "pages need the fit to the samples (compute shaders, the samples fit on): drawn \
                 without pages"
                    .into(),
            );
            return stand_in(plan);
        }
        self.renderer.mark_next(Some(plan.clone()));
        #[cfg(not(target_arch = "wasm32"))]
        let read = self.readback.samples.as_ref();
        #[cfg(target_arch = "wasm32")]
        let read = self.renderer.last_samples();
        let marked = read
            .and_then(|r| r.needs.as_ref().map(|n| (n, r.camera != *camera)))
            .filter(|((marked, _), _)| same_but_scale(&marked.settings, method))
            .map(|((m, n), moved)| (m.clone(), n.clone(), moved));
        match marked {
            Some((marked, needs, moved)) => {
                // The camera moved since the marking frame: its pixels cross into the tiles
                // around the marked ones.
                let needs = if moved { needs.dilated() } else { needs };
                let paged = marked.with_pages(&needs, method.method.always_paged());
                if let Some(p) = &paged.pages {
                    self.paging.vsm_scale =
                        next_scale(self.paging.vsm_scale, p.pool_use(), p.asked, p.pages.len());
                }
                paged
            }
            None => stand_in(plan),
        }
    }
}

/// Whether a plan marked with `a` may be paged for settings `b`: the same but for the level
/// scale, which follows the pool.
fn same_but_scale(a: &MethodSettings, b: &MethodSettings) -> bool {
    MethodSettings {
        vsm_scale: b.vsm_scale,
        ..*a
    } == *b
}

#[cfg(test)]
mod tests {
    use super::*;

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
