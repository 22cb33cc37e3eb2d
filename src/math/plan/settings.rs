//! Inputs of a shadow plan besides the geometry: the method and its settings.

use serde::{Deserialize, Serialize};

/// Parses `s` as one of the names of `all` (a name table: an enum's every value with its
/// `name`), or says in one line which names there are: "unknown WHAT 's' (expected a, b or c)".
pub fn parse_name<T: Copy>(
    s: &str,
    all: &[T],
    name: impl Fn(T) -> &'static str,
    what: &str,
) -> Result<T, String> {
    if let Some(v) = all.iter().copied().find(|v| name(*v) == s) {
        return Ok(v);
    }
    let names: Vec<&str> = all.iter().map(|v| name(*v)).collect();
    let list = match names.split_last() {
        Some((last, rest)) if !rest.is_empty() => format!("{} or {last}", rest.join(", ")),
        _ => names.join(""),
    };
    Err(format!("unknown {what} '{s}' (expected {list})"))
}

/// What near and far are fitted to, for every method alike (see
/// [`crate::math::build_plan_visible`]).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Fit {
    /// The depth range of the pixels drawn (a frame late), within the scene bounds.
    Visible,
    /// The scene bounds only.
    Bounds,
    /// The pixels drawn: near and far and every region of the plan fitted to the visible
    /// pixels that select it ([`crate::math::build::samples`], [`crate::math::build_plan_samples`]).
    Samples,
}

impl Fit {
    /// Every fit, in the order of the name table.
    pub const ALL: [Fit; 3] = [Fit::Visible, Fit::Bounds, Fit::Samples];

    /// The name used on the command line, in URLs and in JSON.
    pub fn name(self) -> &'static str {
        match self {
            Fit::Visible => "visible",
            Fit::Bounds => "bounds",
            Fit::Samples => "samples",
        }
    }

    /// The fit the render settings ask for ([`Fit::reductions`]'s inverse).
    pub fn of(depth_range: bool, sample_bounds: bool) -> Self {
        match (depth_range, sample_bounds) {
            (_, true) => Fit::Samples,
            (true, false) => Fit::Visible,
            (false, false) => Fit::Bounds,
        }
    }

    /// Which reductions a frame runs for this fit: the visible depth range (kept for
    /// samples: it is the fallback where no samples are read yet), the sample bounds.
    pub fn reductions(self) -> (bool, bool) {
        match self {
            Fit::Bounds => (false, false),
            Fit::Visible => (true, false),
            Fit::Samples => (true, true),
        }
    }
}

impl std::str::FromStr for Fit {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        parse_name(s, &Fit::ALL, Fit::name, "fit")
    }
}

/// How SSM's rectangles are laid out in the atlas ([`MethodSettings::packed_layout`]).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Layout {
    /// Packed at the smallest common error (where that beats the paper's).
    Packed,
    /// The paper's: a column per pair of opposite faces.
    Paper,
}

impl Layout {
    /// Both, in the order of the name table.
    pub const ALL: [Layout; 2] = [Layout::Packed, Layout::Paper];

    /// The name used on the command line and in URLs.
    pub fn name(self) -> &'static str {
        match self {
            Layout::Packed => "packed",
            Layout::Paper => "paper",
        }
    }

    /// The layout of [`MethodSettings::packed_layout`].
    pub fn of(packed: bool) -> Self {
        if packed {
            Layout::Packed
        } else {
            Layout::Paper
        }
    }
}

impl std::str::FromStr for Layout {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        parse_name(s, &Layout::ALL, Layout::name, "layout")
    }
}

/// The shadow-map methods, all producing a [`crate::math::ShadowPlan`].
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Method {
    /// One orthographic map fitted to the view frustum.
    Uniform,
    /// Light-space perspective shadow map (Wimmer et al. 2004), strength set by `xi`.
    Lispsm,
    /// Trapezoidal shadow map (Martin and Tan 2004) with the 80% focus rule.
    Tsm,
    /// Cascaded shadow maps: `k` z-partitions with the practical split scheme.
    Cascades,
    /// z-partitioning with warping: the cascades' slabs, each with LiSPSM's warp for its own
    /// slab (Lloyd et al., EGSR 2006, ZP+W).
    Zpw,
    /// Subdivided shadow maps (this paper).
    Ssm,
    /// Virtual shadow maps (UE5; GPU Zen 3; Sakmary's resolution-matched VSM): clipmap levels,
    /// each twice the texel size of the one before, a level chosen per pixel from its
    /// footprint, fixed-size pages allocated where pixels need them
    /// ([`crate::math::methods::vsm`], [`crate::math::pages`]). Each level's map covers its
    /// depth slab's receivers, snapped to whole pages of a world-fixed grid, where UE5's
    /// clipmaps are squares centred on the camera, each large enough for the pixels that
    /// select it: only pages a pixel selects get texels either way.
    Vsm,
}

impl Method {
    /// Every method, in the order used by reports.
    pub const ALL: [Method; 7] = [
        Method::Uniform,
        Method::Lispsm,
        Method::Tsm,
        Method::Cascades,
        Method::Zpw,
        Method::Ssm,
        Method::Vsm,
    ];

    /// The methods whose plans are rectangles at one resolution each (every method but the
    /// paged virtual shadow maps): what the sweeps of the earlier figures compare.
    pub const RECTANGLES: [Method; 6] = [
        Method::Uniform,
        Method::Lispsm,
        Method::Tsm,
        Method::Cascades,
        Method::Zpw,
        Method::Ssm,
    ];

    /// Whether the method's plan is always paged (its rectangles are virtual).
    pub fn always_paged(self) -> bool {
        self == Method::Vsm
    }

    /// The lower-case name used on the command line and in JSON.
    pub fn name(self) -> &'static str {
        match self {
            Method::Uniform => "uniform",
            Method::Lispsm => "lispsm",
            Method::Tsm => "tsm",
            Method::Cascades => "cascades",
            Method::Zpw => "zpw",
            Method::Ssm => "ssm",
            Method::Vsm => "vsm",
        }
    }
}

impl std::str::FromStr for Method {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        parse_name(s, &Method::ALL, Method::name, "method")
    }
}

/// The canonical frame of an SSM face (see [`crate::math::methods::ssm`], "The canonical transform").
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum CanonicalFrame {
    /// The paper's: the face mapped onto the symmetric frustum `|x_c| <= z_c`, its depth axis
    /// along the face's median. A face that is not symmetric about the light is sheared, and so
    /// are its texels.
    Median,
    /// The depth axis along the face's altitude (perpendicular to its far edge), the face mapped
    /// onto `k_a z_c <= x_c <= k_b z_c`: the lateral axis keeps the light plane's right angle
    /// to the depth axis, so the skew stays out of the texel axes.
    Altitude,
}

impl CanonicalFrame {
    /// Both, in the order of the name table.
    pub const ALL: [CanonicalFrame; 2] = [CanonicalFrame::Median, CanonicalFrame::Altitude];

    /// The name used on the command line and in URLs.
    pub fn name(self) -> &'static str {
        match self {
            CanonicalFrame::Median => "median",
            CanonicalFrame::Altitude => "altitude",
        }
    }
}

impl std::str::FromStr for CanonicalFrame {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        parse_name(
            s,
            &CanonicalFrame::ALL,
            CanonicalFrame::name,
            "canonical frame",
        )
    }
}

/// Settings shared by all methods; each method reads the ones it uses.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct MethodSettings {
    /// Which method.
    pub method: Method,
    /// Warp parameter of Sec. 3.2, in `[-1, 1]` (lispsm, ssm).
    pub xi: f64,
    /// Face subdivisions per face (ssm) or cascade count (cascades), 1..=8.
    pub k: u32,
    /// Practical split scheme blend between uniform (0) and logarithmic (1) splits (cascades).
    pub lambda: f64,
    /// TSM focus point's view depth, as a fraction of log depth: `near (far / near)^tsm_focus`
    /// (see [`crate::math::methods::single`] for the default).
    pub tsm_focus: f64,
    /// Side of the square atlas in texels.
    pub atlas_size: u32,
    /// Texels left empty between atlas rectangles, so PCF never reads a neighbour.
    pub gutter: u32,
    /// SSM: pack the subdivisions' rectangles at the smallest common error (turning them where
    /// that fits better), instead of the paper's layout (a column per pair of opposite faces);
    /// the packing is only used where it beats the paper's. See [`crate::math::build::layout::pack`].
    pub packed_layout: bool,
    /// Leave out what does not pay: make a split (SSM, cascades) only where it lowers the
    /// predicted maximum, and use the uniform map where it is predicted better than the
    /// method (see [`crate::math::PlanChoice`]). Off: exactly the `k` asked, the method as is.
    pub adaptive: bool,
    /// SSM: the canonical frame of each face.
    pub frame: CanonicalFrame,
    /// Temporally stable plans for a moving camera (see [`crate::math::choice::stable`]): read by
    /// [`crate::math::Stabilizer`], which holds state from frame to frame; a plan built alone
    /// with `stable` set is the stable plan of a first frame.
    #[serde(default)]
    pub stable: bool,
    /// Sample each subdivision's predicted maximum error ([`crate::math::error::texel`]): the figures, the
    /// adaptive choice, the cascades' packing and the stable planner need it; the renderer
    /// does not. Off (a renderer that only draws): `predicted.m_max` is SSM's closed-form
    /// per-axis maximum (0 for the other methods), and the plan is built as asked (no
    /// adaptive choice, cascades on their grid). What it costs is `cargo bench -p ssm-benches`'s.
    #[serde(default = "yes")]
    pub predict: bool,
    /// SSM: one warp parameter for every face, as in the paper. Off (the default), the adaptive
    /// choice gives a face a weaker warp where that predicts lower
    /// ([`crate::math::PlanChoice::weakened`]).
    #[serde(default, skip_serializing_if = "no")]
    pub one_xi: bool,
    /// Pages inside the method's subdivisions ([`crate::math::pages`]): each rectangle a grid
    /// of tiles, a page of the atlas for each tile the pixels select, at the resolution they
    /// need (needs the pixels: plans fitted to the samples). Virtual shadow maps are always
    /// paged.
    #[serde(default, skip_serializing_if = "no")]
    pub pages: bool,
    /// Virtual shadow maps: a level's texel size over the pixel footprint where its pixels
    /// start (the level bias as a scale: pixels get `m` in `(s / 2, s]`); the pool decides it
    /// ([`crate::math::methods::vsm`]).
    #[serde(default = "one", skip_serializing_if = "is_one")]
    pub vsm_scale: f64,
    /// Virtual shadow maps: a page's side in texels.
    #[serde(default = "page_side", skip_serializing_if = "is_page_side")]
    pub page_texels: u32,
    /// Pages inside the other methods: tiles per side of each subdivision's rectangle.
    #[serde(default = "page_grid", skip_serializing_if = "is_page_grid")]
    pub page_grid: u32,
    /// The shadow pass's cost of one more subdivision, over its cost that does not grow with
    /// the subdivisions (the atlas's texels: clearing and filling them). The adaptive choice
    /// keeps a split that adds `n` subdivisions where it lowers the predicted maximum from
    /// `was` to at most `was / sqrt(1 + n draw_cost)`: where the same gain by resolution
    /// would cost more ([`split_pays`]). `ssm bench` measures
    /// it (bench.md, "Frame cost of a subdivision"); the default is lavapipe's
    /// ([`DRAW_COST`]). 0: every split that lowers the maximum at all is kept.
    #[serde(default = "draw_cost", skip_serializing_if = "is_draw_cost")]
    pub draw_cost: f64,
    /// Pages: the shadow pass's cost of one page's draw over the same texels' cost, which a
    /// paged plan's drop of the maximum must pay for: with `adaptive` on, a plan asked for
    /// pages draws them where their common error `T` is at most `was / sqrt(1 + n page_cost)`
    /// of the rectangles' predicted maximum `was`, `n` the draws pages add
    /// ([`crate::math::pages::pages_pay`]); else the rectangles. Measured by `ssm bench`
    /// (bench.md, "Frame cost of a subdivision"); the default is lavapipe's ([`PAGE_COST`]).
    #[serde(default = "page_cost", skip_serializing_if = "is_page_cost")]
    pub page_cost: f64,
    /// Pages: what paging a frame costs whatever the pages, over the same texels' cost: the
    /// marking pass over the depth buffer, which finds the pages the next frame allocates (the
    /// main pass's page lookup is left out). Added to the pages' draws in
    /// [`crate::math::pages::pages_pay`]: `T <= was / sqrt(1 + n page_cost + paging_cost)`.
    /// Measured by `ssm bench` (bench.md, "Frame cost of a subdivision": the marking pass's time
    /// over the shadow pass's fixed part); the default is lavapipe's ([`PAGING_COST`]).
    #[serde(default = "paging_cost", skip_serializing_if = "is_paging_cost")]
    pub paging_cost: f64,
}

/// The default [`MethodSettings::paging_cost`]: the median over the six cells of `ssm bench
/// --quick --scenes city,forest` (5d56d4b, lavapipe) of the paged records' median marking pass
/// time over the cell's `F` (0.91 to 1.94 by cell).
pub const PAGING_COST: f64 = 1.5;

fn paging_cost() -> f64 {
    PAGING_COST
}

fn is_paging_cost(x: &f64) -> bool {
    *x == PAGING_COST
}

/// The default [`MethodSettings::page_cost`]: measured as [`DRAW_COST`] is, the median of the
/// six cells' fits of the paged plans' shadow-pass time against their pages and coarse pages,
/// over the cost of the atlas's texels (0.0027 and 0.0034 in two runs; 0.0020 to 0.0049 by
/// cell).
pub const PAGE_COST: f64 = 0.003;

fn page_cost() -> f64 {
    PAGE_COST
}

fn is_page_cost(x: &f64) -> bool {
    *x == PAGE_COST
}

/// Whether a split that adds `added` subdivisions pays for what it costs to draw, lowering
/// the predicted maximum from `was` to `now`, at `draw_cost` per subdivision
/// ([`MethodSettings::draw_cost`], [`MethodSettings::page_cost`]).
///
/// Derivation: the storage factor goes as `m^2` times the texels, so the same drop by
/// resolution alone takes `(was / now)^2` times the atlas's texels, and the shadow pass's
/// cost that goes with the texels (`F`) grows by `((was / now)^2 - 1) F`. The split costs
/// `added d` (`d` per subdivision: its casters culled and drawn). It pays where it is the
/// cheaper: `added d <= ((was / now)^2 - 1) F`, i.e. `now <= was / sqrt(1 + added c)` with
/// `c = d / F` the draw cost. (At lavapipe's `c = 0.006` a split that adds four subdivisions,
/// one per lit face, must lower the maximum by 1.2%, one that adds a single subdivision by
/// 0.3%.)
pub fn split_pays(was: f64, now: f64, added: usize, draw_cost: f64) -> bool {
    drop_pays(was, now, added as f64 * draw_cost)
}

/// Whether lowering the predicted maximum from `was` to `now` pays for a cost of `cost` times
/// the texels' ([`split_pays`]'s derivation): `now <= was / sqrt(1 + cost)`.
pub fn drop_pays(was: f64, now: f64, cost: f64) -> bool {
    now.is_finite() && now * (1.0 + cost).sqrt() <= was && now < was
}

/// The default [`MethodSettings::draw_cost`]: measured on lavapipe (2 cores, release build)
/// by `ssm bench --quick --scenes city,forest` at e56cfad and after, the median of the six
/// cells' fits of shadow-pass time against subdivisions (0.0033, 0.0060, 0.0062 and 0.0094 in
/// four runs; -0.008 to 0.029 by cell: lavapipe's timings vary by tens of percent between
/// runs).
pub const DRAW_COST: f64 = 0.006;

fn draw_cost() -> f64 {
    DRAW_COST
}

fn is_draw_cost(x: &f64) -> bool {
    *x == DRAW_COST
}

fn yes() -> bool {
    true
}

fn no(b: &bool) -> bool {
    !*b
}

fn one() -> f64 {
    1.0
}

fn is_one(x: &f64) -> bool {
    *x == 1.0
}

/// The default page side of virtual shadow maps, texels.
pub const PAGE_TEXELS: u32 = 32;

fn page_grid() -> u32 {
    crate::math::plan::pages::DEFAULT_GRID
}

fn is_page_grid(x: &u32) -> bool {
    *x == crate::math::plan::pages::DEFAULT_GRID
}

fn page_side() -> u32 {
    PAGE_TEXELS
}

fn is_page_side(x: &u32) -> bool {
    *x == PAGE_TEXELS
}

impl Default for MethodSettings {
    fn default() -> Self {
        Self {
            method: Method::Ssm,
            xi: 0.0,
            k: 1,
            lambda: 0.7,
            tsm_focus: 0.7,
            atlas_size: 2048,
            gutter: 2,
            packed_layout: true,
            adaptive: true,
            frame: CanonicalFrame::Altitude,
            stable: false,
            predict: true,
            one_xi: false,
            pages: false,
            vsm_scale: 1.0,
            page_texels: PAGE_TEXELS,
            page_grid: crate::math::plan::pages::DEFAULT_GRID,
            draw_cost: DRAW_COST,
            page_cost: PAGE_COST,
            paging_cost: PAGING_COST,
        }
    }
}

impl MethodSettings {
    /// `method` at its default, as a user gets it (the panel, `ssm bench`'s defaults): SSM up
    /// to k 8 with its warp chosen per face (the adaptive choice keeps the splits and the
    /// weaker warps that pay), cascades and `zpw` up to k 4, the rest of [`Default`]. The
    /// paper's SSM is [`MethodSettings::paper_ssm`].
    pub fn default_for(method: Method) -> Self {
        Self {
            method,
            k: match method {
                Method::Cascades | Method::Zpw => 4,
                Method::Ssm => Self::MAX_K,
                _ => 1,
            },
            ..Default::default()
        }
    }

    /// SSM as the paper runs it: `k` up to 3, one `xi` (0) for every face; the rest of
    /// [`Default`] (the adaptive choice still leaves out splits that do not pay).
    pub fn paper_ssm() -> Self {
        Self {
            method: Method::Ssm,
            k: 3,
            xi: 0.0,
            one_xi: true,
            ..Default::default()
        }
    }

    /// The largest `k` accepted.
    pub const MAX_K: u32 = 8;
    /// The smallest atlas accepted.
    pub const MIN_ATLAS: u32 = 64;
    /// The largest atlas accepted by the math (a device may allow less).
    pub const MAX_ATLAS: u32 = 16384;

    /// Checks that every setting is finite and in its domain.
    pub fn validate(&self) -> Result<(), String> {
        if !(self.xi.is_finite() && (-1.0..=1.0).contains(&self.xi)) {
            return Err(format!("xi must be in [-1, 1] (got {})", self.xi));
        }
        if !(1..=Self::MAX_K).contains(&self.k) {
            return Err(format!("k must be in 1..={} (got {})", Self::MAX_K, self.k));
        }
        if !(self.lambda.is_finite() && (0.0..=1.0).contains(&self.lambda)) {
            return Err(format!("lambda must be in [0, 1] (got {})", self.lambda));
        }
        if !(self.tsm_focus.is_finite() && self.tsm_focus > 0.0 && self.tsm_focus < 1.0) {
            return Err(format!(
                "tsm focus must be in (0, 1) (got {})",
                self.tsm_focus
            ));
        }
        if !(Self::MIN_ATLAS..=Self::MAX_ATLAS).contains(&self.atlas_size) {
            return Err(format!(
                "atlas size must be in {}..={} texels (got {})",
                Self::MIN_ATLAS,
                Self::MAX_ATLAS,
                self.atlas_size
            ));
        }
        if !(self.vsm_scale.is_finite() && (1e-3..=1e3).contains(&self.vsm_scale)) {
            return Err(format!(
                "the vsm scale must be in [0.001, 1000] (got {})",
                self.vsm_scale
            ));
        }
        if !(self.draw_cost.is_finite() && (0.0..=1.0).contains(&self.draw_cost)) {
            return Err(format!(
                "the draw cost must be in [0, 1] (got {})",
                self.draw_cost
            ));
        }
        if !(self.page_cost.is_finite() && (0.0..=1.0).contains(&self.page_cost)) {
            return Err(format!(
                "the page cost must be in [0, 1] (got {})",
                self.page_cost
            ));
        }
        if !(self.paging_cost.is_finite() && (0.0..=100.0).contains(&self.paging_cost)) {
            return Err(format!(
                "the paging cost must be in [0, 100] (got {})",
                self.paging_cost
            ));
        }
        if !(4..=512).contains(&self.page_texels) {
            return Err(format!(
                "the page side must be in 4..=512 texels (got {})",
                self.page_texels
            ));
        }
        if !(1..=crate::math::plan::pages::MAX_GRID).contains(&self.page_grid) {
            return Err(format!(
                "the page grid must be in 1..={} tiles (got {})",
                crate::math::plan::pages::MAX_GRID,
                self.page_grid
            ));
        }
        if self.stable && !self.predict {
            return Err("stable plans need the predicted error (predict on)".into());
        }
        if self.gutter > 8 {
            return Err(format!(
                "gutter must be at most 8 texels (got {})",
                self.gutter
            ));
        }
        Ok(())
    }
}
