//! The demo's pages ([`crate::math::pages`]), one frame late as the sample fit is: each frame
//! draws the plan marked in an earlier frame with the pages its pixels asked for, and has this
//! frame's plan marked for a later one ([`crate::render::Renderer::mark_next`]). Virtual shadow
//! maps' level scale follows the pool: coarser where pages were refused, finer where the pool
//! has room.

use super::App;
use crate::math::pages::{PageMemory, marks_serve, paged_from_marks};
use crate::math::{Camera, Light, Method, MethodSettings, ShadowPlan, build_plan_visible};

/// What the pages keep from frame to frame.
#[derive(Clone, Debug, Default)]
pub(super) struct Paging {
    /// The level scale and the last common error ([`PageMemory`]).
    pub(super) memory: PageMemory,
}

/// Whether `method`'s plans are paged.
pub(super) fn paged(method: &MethodSettings) -> bool {
    method.pages || method.method.always_paged()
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
            .filter(|((marked, _), _)| marks_serve(&marked.settings, method));
        match marked {
            Some(((marked, needs), moved)) => {
                paged_from_marks(marked, needs, moved, &mut self.paging.memory)
            }
            None => stand_in(plan),
        }
    }
}
