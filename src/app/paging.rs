//! The demo's pages ([`crate::math::pages`]), one frame late as the sample fit is: each frame
//! draws the plan marked in an earlier frame with the pages its pixels asked for, and has this
//! frame's plan marked for a later one ([`crate::render::Renderer::mark_next`]). Virtual shadow
//! maps' level scale follows the pool: coarser where pages were refused, finer where the pool
//! has room. A still view (the camera of the last marks, and a plan they still serve,
//! [`marks_still_serve`]) pages from the last marks without marking again: the marking pass
//! would find the same tiles, and it is most of what a still paged frame costs over the
//! uniform map's.

use super::App;
use crate::math::pages::{PageMemory, PageNeeds, marks_serve, marks_still_serve, paged_from_marks};
use crate::math::{Camera, Light, Method, MethodSettings, ShadowPlan, build_plan_visible};

/// What the pages keep from frame to frame.
#[derive(Clone, Debug, Default)]
pub(super) struct Paging {
    /// The level scale and the last common error ([`PageMemory`]).
    pub(super) memory: PageMemory,
    /// The last marks read: the plan marked, its needs, and the camera of the marking frame
    /// (cleared with the scene, and on a frame not paged).
    pub(super) held: Option<(ShadowPlan, PageNeeds, Camera)>,
}

/// The one line a frame that cannot page says (no compute shaders, as on WebGL2, or the fit to
/// the samples off): the plan drawn without pages, or for virtual shadow maps, which are pages,
/// the uniform map of the same atlas.
pub(super) fn pages_off(method: Method) -> &'static str {
    if method.always_paged() {
        "virtual shadow maps need pages, and pages the fit to the samples (compute shaders, the \
         samples fit on): drawn as the uniform map of the same atlas"
    } else {
        "pages need the fit to the samples (compute shaders, the samples fit on): drawn \
         without pages"
    }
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
        self.figures.pages_off = false;
        if !paged(method) {
            self.paging.held = None;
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
            self.frame_messages.push(pages_off(method.method).into());
            self.figures.pages_off = true;
            self.paging.held = None;
            return stand_in(plan);
        }
        // Fresh marks replace the held ones (moved out of the read, not copied).
        #[cfg(not(target_arch = "wasm32"))]
        let fresh =
            (self.readback.samples.as_mut()).and_then(|r| Some((r.needs.take()?, r.camera)));
        #[cfg(target_arch = "wasm32")]
        let fresh = self.renderer.take_last_marks();
        let Paging { memory, held } = &mut self.paging;
        if let Some(((marked, needs), at)) = fresh {
            *held = Some((marked, needs, at));
        }
        let held = held
            .as_ref()
            .filter(|(marked, _, _)| marks_serve(&marked.settings, method));
        // Marks of this camera that still serve this plan: this frame's would be the same.
        let still =
            held.is_some_and(|(marked, _, at)| *at == *camera && marks_still_serve(marked, &plan));
        // A still view keeps its marks; else this frame's plan is marked for a later frame.
        self.renderer.mark_next((!still).then(|| plan.clone()));
        match held {
            Some((marked, needs, at)) => paged_from_marks(marked, needs, *at != *camera, memory),
            None => stand_in(plan),
        }
    }
}
