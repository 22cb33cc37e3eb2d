//! The bench's records: one per configuration of the still-frame sweep, one per run of the
//! motion bench. What the reports and plots read; they import nothing else of the bench.

use serde::Serialize;

use crate::math::Method;

/// One record of bench.json.
#[derive(Clone, Debug, Serialize)]
pub struct Record {
    /// Scene name.
    pub scene: &'static str,
    /// Method name.
    pub method: Method,
    /// Face subdivisions (ssm) or cascades; null for single-map methods.
    pub k: Option<u32>,
    /// Warp parameter; null where the method has none.
    pub xi: Option<f64>,
    /// Split scheme blend (cascades); null elsewhere.
    pub lambda: Option<f64>,
    /// TSM focus (fraction of log depth); null elsewhere.
    pub tsm_focus: Option<f64>,
    /// Whether these are the method's default settings (see `MethodConfig::default_of`).
    pub default: bool,
    /// Whether these are the method's default settings with pages switched on (`pages=1` on
    /// its defaults: SSM's paged default), for a method of rectangles; the tables take it as
    /// the default of the method's pages, a kind of its own beside its rectangles.
    #[serde(default, skip_serializing_if = "std::ops::Not::not")]
    pub default_paged: bool,
    /// SSM: one xi for every face (`MethodSettings::one_xi`: the tuned settings, as the
    /// paper's); absent where the warp is chosen per face or the method has none.
    #[serde(default, skip_serializing_if = "std::ops::Not::not")]
    pub one_xi: bool,
    /// Atlas side in texels.
    pub atlas: u32,
    /// Light-view angle, degrees.
    pub light_view_angle_deg: f64,
    /// How near and far were fitted: `visible` (depth range of the drawn pixels) or `bounds`.
    pub fit: crate::math::Fit,
    /// Near distance of the plan after fitting.
    pub near: f64,
    /// Far distance of the plan after fitting.
    pub far: f64,
    /// Measured maximum of m over the visible pixels, by the texel's largest extent (the
    /// headline measure; see `src/math/error.rs`).
    pub max_m: f64,
    /// Mean m.
    pub mean_m: f64,
    /// 95th percentile of m.
    pub p95_m: f64,
    /// 99th percentile of m.
    pub p99_m: f64,
    /// Fraction of pixels with m > 1.
    pub frac_m_gt_1: f64,
    /// Pixels that looked the map up in the measured frame (the drawn pixels, counted on the
    /// GPU): the denominator of the storage factors.
    pub pixels: u64,
    /// Storage factor from max m: `max_m^2 atlas^2 / pixels`, the atlas texels per pixel the
    /// plan would need for max m <= 1 (limit about 1; [`crate::math::error::texel::storage_factor`]).
    pub storage: f64,
    /// The same from p99 m (at most max m): the texels per pixel for 99% of the pixels at
    /// m <= 1.
    pub storage_p99: f64,
    /// The same from the paper's per-axis max m.
    pub storage_paper: f64,
    /// The first of the storage factor's two parts: atlas texels over the texels under the
    /// pixels' beams (`atlas^2 / sum of 1 / m^2` over the drawn pixels of the measurement
    /// target): texels no pixel sees (on hidden surfaces, beside the receivers, in gutters and
    /// unused atlas); below 1 where pixels share texels.
    pub storage_unseen: f64,
    /// The second: the mean over the same pixels of `(max m / m)^2`, the spread of m (1 if
    /// every pixel had the largest m). `storage_unseen x storage_spread` is `storage` where
    /// these pixels are those the GPU counted (`pixels`).
    pub storage_spread: f64,
    /// Where the largest m is: subdivision, view depth over near, texels from its rectangle's
    /// edge.
    pub max_m_at: String,
    /// Plan's predicted maximum of m (largest extent).
    pub predicted_max_m: f64,
    /// The same five statistics by the paper's per-axis measure.
    pub max_m_paper: f64,
    /// Mean of the paper's m.
    pub mean_m_paper: f64,
    /// 95th percentile of the paper's m.
    pub p95_m_paper: f64,
    /// 99th percentile of the paper's m.
    pub p99_m_paper: f64,
    /// Fraction of pixels with the paper's m > 1.
    pub frac_m_gt_1_paper: f64,
    /// Plan's predicted maximum by the paper's measure.
    pub predicted_max_m_paper: f64,
    /// Splits the plan kept of the `k` asked (0: the uniform map replaced the method).
    pub kept_k: u32,
    /// Whether the plan fell back to the uniform map.
    pub uniform_fallback: bool,
    /// Fraction of lit-facing pixels whose lit/shadowed class differs from ray casting.
    pub misclassified: f64,
    /// Fraction of the same pixels in shadow by ray casting (what a renderer drawing no
    /// shadows would misclassify).
    pub shadowed: f64,
    /// Fraction of the drawn pixels whose surface point the plan does not cover
    /// ([`crate::math::ShadowPlan::check_point`]); 0 for a sound plan.
    pub uncovered: f64,
    /// GPU shadow pass, median ms (null without timestamps).
    pub shadow_ms: Option<f64>,
    /// GPU main pass, median ms.
    pub main_ms: Option<f64>,
    /// GPU error statistics pass (compute) of the measured frame, ms.
    pub error_ms: Option<f64>,
    /// GPU sample reduction (compute, the fit to the pixels' samples), median ms, where the
    /// frames ran it.
    pub samples_ms: Option<f64>,
    /// GPU marking pass of a paged plan's pages (compute), median ms, where the frames ran it.
    pub marks_ms: Option<f64>,
    /// CPU frame time (encode, submit, wait), median ms.
    pub frame_ms: f64,
    /// Spread of the frame time: (min, max) ms.
    pub frame_ms_range: (f64, f64),
    /// Spread of the shadow pass: (min, max) ms.
    pub shadow_ms_range: Option<(f64, f64)>,
    /// CPU time of building the plan, median µs, each frame starting from the last one's
    /// choice as the demo plans (`math::ChoiceMemory`: the held alternative and one other).
    pub plan_us: f64,
    /// The same for a first frame (or changed settings): every alternative built, µs.
    pub plan_fresh_us: f64,
    /// Subdivisions in the plan.
    pub subdivisions: usize,
    /// Overdraw factor of the shadow pass.
    pub overdraw: f64,
    /// Shadow-pass draw calls of a frame.
    pub shadow_draws: u32,
    /// A paged plan's pages (absent for the plans of rectangles).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub pages: Option<PageRecord>,
}

impl Record {
    /// Whether it holds its texels in matched pages inside a method of rectangles (SSM, TSM,
    /// cascades, `zpw` with `pages` on): a kind of its own in the tables and plots ([`Kind`]),
    /// beside the method's rectangles (virtual shadow maps, always paged, are a method of their
    /// own).
    pub fn in_pages(&self) -> bool {
        self.pages.is_some() && !self.method.always_paged()
    }
}

/// A method's records of one kind in the tables and plots: its rectangles, or its pages
/// ([`Record::in_pages`]), so that a default is set against its best of the same kind.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Kind {
    /// The method.
    pub method: Method,
    /// Its pages, not its rectangles.
    pub paged: bool,
}

impl Kind {
    /// The kinds `records` hold, in the methods' order: each method's rectangles, then its
    /// pages where any were swept.
    pub fn all<'a>(records: impl IntoIterator<Item = &'a Record> + Clone) -> Vec<Kind> {
        let mut out = Vec::new();
        for method in Method::ALL {
            for paged in [false, true] {
                let kind = Kind { method, paged };
                if records.clone().into_iter().any(|r| kind.holds(r)) {
                    out.push(kind);
                }
            }
        }
        out
    }

    /// Whether `r` is of this kind.
    pub fn holds(&self, r: &Record) -> bool {
        r.method == self.method && r.in_pages() == self.paged
    }

    /// Whether `r` is this kind's default: the method's default settings, with pages switched
    /// on for its pages.
    pub fn is_default(&self, r: &Record) -> bool {
        self.holds(r)
            && if self.paged {
                r.default_paged
            } else {
                r.default
            }
    }

    /// Its name: the method's, `method, pages` for its pages.
    pub fn name(&self) -> String {
        if self.paged {
            format!("{}, pages", self.method.name())
        } else {
            self.method.name().to_string()
        }
    }
}

/// What a paged plan's pages were ([`crate::math::pages`]).
#[derive(Clone, Debug, Serialize)]
pub struct PageRecord {
    /// Tiles per side of each subdivision.
    pub grid: u32,
    /// Fixed-size pages (virtual shadow maps) or matched ones.
    pub fixed: bool,
    /// Virtual shadow maps: the page side asked for, texels (null for matched pages).
    pub page_texels: Option<u32>,
    /// Virtual shadow maps: the level scale the pool allowed (null for matched pages).
    pub vsm_scale: Option<f64>,
    /// Pages allocated.
    pub pages: usize,
    /// Coarse pages allocated (one per subdivision of a matched plan; none for VSM).
    pub coarse_pages: usize,
    /// Tiles some pixel selected.
    pub asked: usize,
    /// Tiles asked that got no page (their pixels take the fallback map).
    pub dropped: usize,
    /// Texels the pages take over the pool's (the atlas above the fallback strip).
    pub pool_use: f64,
    /// The allocation's common error (matched) or the largest page's predicted m (fixed).
    pub target_m: f64,
    /// Bytes of the page table as the GPU holds it (the plan's tiles, 16 bytes each).
    pub table_bytes: usize,
    /// CPU time of the allocation, µs (the marking frame not included), from scratch.
    pub alloc_us: f64,
    /// CPU time of the allocation held, µs: searched from the common error the same marks
    /// gave a frame before (the demo's every frame with a still camera).
    #[serde(default)]
    pub alloc_held_us: f64,
    /// Median CPU frame time with the page cache on and the camera still (every page kept
    /// from the frame before), ms.
    #[serde(default)]
    pub frame_cached_ms: f64,
    /// Fraction of the measured pixels the fallback map shadowed.
    pub fallback_share: f64,
    /// Whether the adaptive choice would draw these pages rather than the rectangles at the
    /// page and paging costs ([`crate::math::pages::pages_pay`]; the sweep draws them either way).
    pub pays: bool,
}

/// One run of the motion bench.
#[derive(Clone, Debug, Serialize)]
pub struct MotionRecord {
    /// Scene name.
    pub scene: &'static str,
    /// Method.
    pub method: Method,
    /// k asked (ssm, cascades); null elsewhere.
    pub k: Option<u32>,
    /// Warp parameter (ssm, lispsm); null elsewhere.
    pub xi: Option<f64>,
    /// Atlas side, texels.
    pub atlas: u32,
    /// The stable variant.
    pub stable: bool,
    /// The held plans' margins of a stable SSM run
    /// ([`variants`](crate::platform::bench::motion::variants)); `default` elsewhere.
    pub variant: &'static str,
    /// `camera` or `light`.
    pub path: &'static str,
    /// Light-view angle of the first frame, degrees.
    pub light_view_angle_deg: f64,
    /// Frames rendered (flips are counted over `frames - 1` transitions).
    pub frames: usize,
    /// Probes in the set.
    pub probes: usize,
    /// Mean fraction of the probes that were seen in the first frame and still are.
    pub seen_mean: f64,
    /// Mean over transitions of the flip fraction (beyond the exact visibility's).
    pub flip_mean: f64,
    /// 99th percentile over transitions of the flip fraction.
    pub flip_p99: f64,
    /// Mean over transitions of the all flips fraction, the exact visibility's included.
    pub flip_all_mean: f64,
    /// Mean over transitions of the mean absolute PCF change.
    pub pcf_delta_mean: f64,
    /// Mean over frames of the measured max m.
    pub max_m_mean: f64,
    /// Largest measured max m of any frame.
    pub max_m_worst: f64,
    /// Mean over frames of the measured max m of the pixels shaded from the plan's fitted
    /// subdivisions, those that took the fallback map left out, and in a paged plan those
    /// whose tile had no page (they take its coarse page); equal to `max_m_mean` where no plan
    /// had a fallback.
    pub max_m_fitted_mean: f64,
    /// Median CPU time of plan + frame, ms.
    pub frame_ms: f64,
    /// A frame's plan on the CPU, as the demo makes it in motion (the frame before's samples
    /// widened for the motion, the plan from the last frame's choice, and for a paged run the
    /// pages allocated from the frame before's marks), median over the measured frames, us.
    pub plan_us: f64,
    /// The same, the 90th percentile (nearest rank), us.
    pub plan_us_p90: f64,
    /// Frames whose plan was rebuilt (not held from the frame before).
    pub rebuilds: u64,
    /// What the plans were fitted to: `samples` where any frame's plan was fitted to the frame
    /// before's pixels (widened by the motion; not the stable runs, which hold their own
    /// plans), else `visible`.
    pub fit: crate::math::Fit,
    /// Frames whose plan was fitted to the samples of the frame before.
    pub sample_fitted: usize,
    /// The largest fraction of a frame's pixels that its plan leaves uncovered (no subdivision,
    /// or more than half a texel outside its rectangle; points rebuilt from the depth buffer).
    pub uncovered_worst: f64,
    /// Frames with any pixel uncovered.
    pub uncovered_frames: usize,
    /// The largest fraction of a frame's pixels that took the plan's fallback map.
    pub fallback_worst: f64,
    /// Frames with any pixel that took the fallback map.
    pub fallback_frames: usize,
    /// Frames drawn with pages (paged runs; the light path's turned light leaves a paged run
    /// without marks of its own light: drawn without pages, VSM as the uniform map).
    pub paged_frames: usize,
    /// Frames drawn at the path's first camera before the path, unmeasured (paged runs: their
    /// marks and level scale settle, [`super::motion::PAGING_WARMUP`]).
    pub warmup_frames: usize,
    /// Paged runs: the largest share of a frame's drawn pixels whose tile had no page (they
    /// take their subdivision's coarse page; 0 for other runs).
    pub off_pages_worst: f64,
    /// The mean over frames of the fraction of the probes in the view whose texel (the world
    /// width of the texel that shadows it, [`crate::math::pages::cache::texel_width_at`])
    /// changed by more than [`super::motion::TEXEL_CHANGE`] times from the frame before: a
    /// virtual shadow map's level changes, a paged plan's page resolutions, a warp moving.
    pub texel_change_mean: f64,
    /// Paged runs: the mean pages a frame draws.
    pub pages_mean: Option<f64>,
    /// Paged runs: the mean over frames of the share of a frame's pages that the frame before
    /// drew with the same content (the same map into its own texels, the same sides,
    /// [`crate::math::pages::cache`]): what a page cache would not draw again.
    pub pages_kept_mean: Option<f64>,
    /// Paged runs: the mean pages a frame's shadow pass drew (with the page cache, variants
    /// `cached` and `pages cached`, those its atlas did not hold; else every page).
    pub pages_drawn_mean: Option<f64>,
}

/// One method on one scene at one size.
#[derive(Clone, Debug, Serialize)]
pub struct ScaleRecord {
    /// Scene name.
    pub scene: String,
    /// Its detail level (`None` for a glTF file).
    pub detail: Option<u32>,
    /// Triangles in the scene.
    pub triangles: usize,
    /// Objects (clusters) in the scene.
    pub objects: usize,
    /// Method.
    pub method: Method,
    /// Subdivisions asked (faces x k for SSM).
    pub k: u32,
    /// Subdivisions of the plan.
    pub subdivisions: usize,
    /// GPU shadow pass, median ms (null without timestamps).
    pub shadow_ms: Option<f64>,
    /// GPU main pass, median ms.
    pub main_ms: Option<f64>,
    /// CPU frame time (encode, submit and wait for the GPU), median ms.
    pub frame_ms: f64,
    /// Its smallest and largest.
    pub frame_ms_range: (f64, f64),
    /// Plan building, median microseconds.
    pub plan_us: f64,
    /// GPU memory held: the scene's buffers plus the renderer's (atlas, targets, uniforms).
    pub gpu_bytes: u64,
    /// The scene's part of it.
    pub scene_bytes: u64,
    /// Object renderings into the atlas over distinct objects drawn (the paper's Table 2).
    pub overdraw: f64,
    /// Caster renderings culled: over the subdivisions, the objects not drawn into each.
    pub culled: u64,
    /// Shadow-pass draw calls (runs of adjacent objects are one).
    pub shadow_draws: u32,
    /// CPU culling of the frame (casters per subdivision, objects in view), median
    /// microseconds: part of the frame time, timed alone.
    pub cull_us: f64,
    /// GPU buffers and textures created during the timed frames (0 in steady state).
    pub created_in_frames: u64,
}

/// The `k` and `xi` a record carries: each where the method has that parameter, null
/// elsewhere (never a made-up number).
pub fn method_params(settings: &crate::math::MethodSettings) -> (Option<u32>, Option<f64>) {
    match settings.method {
        Method::Ssm | Method::Zpw => (Some(settings.k), Some(settings.xi)),
        Method::Cascades => (Some(settings.k), None),
        Method::Lispsm => (None, Some(settings.xi)),
        Method::Uniform | Method::Tsm | Method::Vsm => (None, None),
    }
}

/// A method's label: its name, with k where it has one.
pub fn scale_label(method: Method, k: u32) -> String {
    match method {
        Method::Ssm | Method::Cascades | Method::Zpw => format!("{} k{k}", method.name()),
        _ => method.name().to_string(),
    }
}
