//! What a frame drew and what it left out, for the panel, `ssm render --json` and the
//! benchmarks.

use serde::Serialize;

use super::culling::Culled;
use super::gpu_scene::GpuScene;
use super::settings::{Pcf, RenderSettings};
use crate::math::{AtlasRect, ShadowPlan};

/// Figures of one frame.
#[derive(Clone, Debug, Default, Serialize)]
pub struct FrameStats {
    /// Subdivisions drawn into the atlas (those with at least one caster).
    pub subdivisions_drawn: usize,
    /// Atlas rectangles of all subdivisions.
    pub rects: Vec<AtlasRect>,
    /// Casters drawn into each subdivision.
    pub objects_per_subdivision: Vec<u32>,
    /// Distinct objects drawn into the atlas.
    pub shadow_objects: u32,
    /// Object renderings into the atlas / distinct objects drawn (the paper's overdraw factor).
    pub overdraw: f64,
    /// Objects drawn in the main pass (after frustum culling).
    pub main_objects: u32,
    /// Atlas side actually used (after clamping to the device).
    pub atlas_size: u32,
    /// Draw calls of the shadow and the main pass (runs of adjacent objects are one draw,
    /// [`super::culling::draw_ranges`]).
    pub draws: (u32, u32),
    /// What the frame left out.
    pub left_out: LeftOut,
    /// Pages not drawn because the atlas already held them (cached pages,
    /// [`super::RenderSettings::cache_pages`]).
    pub pages_kept: usize,
}

/// What a frame left out, and where the work it saved went.
#[derive(Clone, Debug, Default, Serialize)]
pub struct LeftOut {
    /// Subdivisions the plan left out for holding no receivers ([`crate::math::PlanChoice::empty`]).
    pub empty_subdivisions: u32,
    /// The share of the atlas those would have had, had every subdivision the same (`empty /
    /// (empty + built)`): the layout gave it to the subdivisions that remain.
    pub texels_handed: f64,
    /// Splits the adaptive plan did not make because they do not lower the predicted maximum
    /// (`k` asked minus `k` kept; the uniform fallback counts as all of them).
    pub splits_not_kept: u32,
    /// Per subdivision, the scene's objects not drawn into its rectangle (their light-plane
    /// footprint misses its region, or they lie beyond its receivers).
    pub casters_culled: Vec<u32>,
    /// All of them together, and the objects the camera does not see (not drawn in the main
    /// pass).
    pub culled: (u64, u32),
    /// Shader features compiled out of this frame's main pipeline (pipeline constants and
    /// entry points), and passes not run.
    pub features_off: Vec<&'static str>,
}

impl FrameStats {
    /// The figures of a frame that drew `subs` of `plan` with the casters and objects of
    /// `culled`, ran `ran` and made `draws` draw calls (shadow, main).
    #[allow(clippy::too_many_arguments)]
    pub(super) fn new(
        plan: &ShadowPlan,
        subs: &[crate::math::Subdivision],
        culled: &Culled,
        (scene, casters): (&GpuScene, usize),
        settings: &RenderSettings,
        ran: Ran,
        atlas_size: u32,
        draws: (u32, u32),
    ) -> Self {
        Self {
            draws,
            left_out: left_out(plan, culled, (casters, scene.objects.len()), settings, ran),
            subdivisions_drawn: culled.casters.iter().filter(|l| !l.is_empty()).count(),
            rects: subs.iter().map(|s| s.rect).collect(),
            objects_per_subdivision: culled.casters.iter().map(|l| l.len() as u32).collect(),
            shadow_objects: culled.shadow_objects(),
            overdraw: culled.overdraw(),
            main_objects: culled.visible.len() as u32,
            pages_kept: 0,
            atlas_size,
        }
    }
}

/// Which passes a frame ran.
#[derive(Clone, Copy, Debug)]
pub(super) struct Ran {
    /// The main pass (not the atlas view).
    pub main: bool,
    /// The error measurement.
    pub measure: bool,
    /// The visible depth range.
    pub fit_depth: bool,
    /// The shimmer probes.
    pub probing: bool,
}

/// What a frame that ran `ran` left out of `plan` and of the `objects` (see [`LeftOut`]).
fn left_out(
    plan: &ShadowPlan,
    culled: &Culled,
    (casters, objects): (usize, usize),
    settings: &RenderSettings,
    ran: Ran,
) -> LeftOut {
    let empty = plan.choice.empty;
    let built = plan.subdivisions.len() as u32;
    let casters_culled: Vec<u32> = culled
        .casters
        .iter()
        .map(|l| casters.saturating_sub(l.len()) as u32)
        .collect();
    let mut features_off = Vec::new();
    let main = ran.main;
    if main && !settings.shadows {
        features_off.push("shadow lookup");
    }
    if main && settings.shadows && settings.pcf == Pcf::Off {
        features_off.push("pcf");
    }
    if !ran.measure {
        features_off.push("error measurement");
    }
    if !ran.fit_depth {
        features_off.push("visible depth range");
    }
    if !ran.probing {
        features_off.push("shimmer probes");
    }
    if !main {
        features_off.push("main pass (atlas view)");
    }
    LeftOut {
        empty_subdivisions: empty,
        texels_handed: if empty + built > 0 {
            f64::from(empty) / f64::from(empty + built)
        } else {
            0.0
        },
        splits_not_kept: plan.choice.asked_k.saturating_sub(plan.choice.kept_k),
        culled: (
            casters_culled.iter().map(|&c| u64::from(c)).sum(),
            (objects - culled.visible.len()) as u32,
        ),
        casters_culled,
        features_off,
    }
}
