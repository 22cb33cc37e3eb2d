//! The renderer's plain settings: what the main pass shows, the PCF kernel, biases and which
//! optional passes run. Edited by the UI, parsed from the command line and the URL.

use serde::Serialize;

/// What the main pass shows.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, serde::Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum ViewMode {
    /// The lit, shadowed image.
    Final,
    /// Each subdivision tinted its own colour.
    Subdivisions,
    /// A checkerboard of shadow-map texels projected onto the scene.
    Texels,
    /// The perspective aliasing error m as a heat map (green m <= 1, red m >= 10, log scale).
    Error,
    /// The depth atlas with each subdivision's rectangle outlined.
    Atlas,
    /// The final image with the pixels whose shadow changed since the previous frame marked
    /// (live probes of [`shimmer`](crate::render::shimmer); needs compute shaders).
    Shimmer,
}

impl ViewMode {
    /// Every view, in menu order.
    pub const ALL: [ViewMode; 6] = [
        ViewMode::Final,
        ViewMode::Subdivisions,
        ViewMode::Texels,
        ViewMode::Error,
        ViewMode::Atlas,
        ViewMode::Shimmer,
    ];

    /// Lower-case name (command line, URL).
    pub fn name(self) -> &'static str {
        match self {
            ViewMode::Final => "final",
            ViewMode::Subdivisions => "subdivisions",
            ViewMode::Texels => "texels",
            ViewMode::Error => "error",
            ViewMode::Atlas => "atlas",
            ViewMode::Shimmer => "shimmer",
        }
    }

    pub(crate) fn shader_index(self) -> u32 {
        match self {
            ViewMode::Final | ViewMode::Atlas | ViewMode::Shimmer => 0,
            ViewMode::Subdivisions => 1,
            ViewMode::Texels => 2,
            ViewMode::Error => 3,
        }
    }
}

impl std::str::FromStr for ViewMode {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        crate::math::parse_name(s, &ViewMode::ALL, ViewMode::name, "view")
    }
}

/// Percentage-closer filtering kernel.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, serde::Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Pcf {
    /// One (bilinear) comparison.
    Off,
    /// 3x3 comparisons.
    X3,
    /// 5x5 comparisons.
    X5,
}

impl Pcf {
    /// Every kernel, in menu order.
    pub const ALL: [Pcf; 3] = [Pcf::Off, Pcf::X3, Pcf::X5];

    /// The name used on the command line and in URLs.
    pub fn name(self) -> &'static str {
        match self {
            Pcf::Off => "off",
            Pcf::X3 => "3x3",
            Pcf::X5 => "5x5",
        }
    }

    pub(crate) fn radius(self) -> i32 {
        match self {
            Pcf::Off => 0,
            Pcf::X3 => 1,
            Pcf::X5 => 2,
        }
    }
}

impl std::str::FromStr for Pcf {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        crate::math::parse_name(s, &Pcf::ALL, Pcf::name, "pcf")
    }
}

/// Plain render settings (edited by the UI, parsed from the command line).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, serde::Deserialize)]
pub struct RenderSettings {
    /// What to show.
    pub view: ViewMode,
    /// PCF kernel.
    pub pcf: Pcf,
    /// Constant bias toward the light, in texels of the local shadow map.
    pub bias_constant: f32,
    /// Slope-scaled bias toward the light (times tan of the light incidence angle), in texels.
    pub bias_slope: f32,
    /// Normal-offset bias along the surface normal, in texels.
    pub bias_normal: f32,
    /// Ambient light in [0, 1].
    pub ambient: f32,
    /// Whether shadows are looked up at all (off: the shader skips the lookup entirely).
    pub shadows: bool,
    /// Whether to measure the error m per pixel and reduce it on the GPU (off: no extra
    /// target, no compute pass).
    pub measure: bool,
    /// Whether to reduce the depth buffer to the visible depth range (for
    /// [`crate::math::build_plan_visible`]; off: no compute pass). Needs compute shaders.
    pub depth_range: bool,
    /// Whether to measure shimmer live
    /// ([`Shimmer::live`](crate::render::shimmer::Shimmer::live): this frame's map against the
    /// previous frame's pixels), as the shimmer view always does. Needs compute shaders.
    #[serde(default)]
    pub shimmer: bool,
    /// Whether to reduce the depth buffer to the bounds of the visible pixels per
    /// subdivision (for [`crate::math::build_plan_samples`]; off: no compute pass). Needs
    /// compute shaders.
    #[serde(default)]
    pub sample_bounds: bool,
    /// With `sample_bounds`: also mark, in a grid of this many tiles per side of each
    /// subdivision's rectangle, what the pixels selecting each tile need (the pages'
    /// marking pass, [`crate::math::pages`]); 0: no marking.
    #[serde(default)]
    pub mark_pages: u32,
    /// Whether a paged plan's pages are drawn only where the atlas does not already hold them
    /// from an earlier frame ([`super::page_cache`], as virtual shadow maps cache their pages);
    /// off: every page drawn every frame.
    #[serde(default)]
    pub cache_pages: bool,
}

impl Default for RenderSettings {
    fn default() -> Self {
        Self {
            view: ViewMode::Final,
            pcf: Pcf::X3,
            bias_constant: 1.0,
            bias_slope: 1.0,
            bias_normal: 1.0,
            ambient: 0.25,
            shadows: true,
            measure: false,
            depth_range: false,
            shimmer: false,
            sample_bounds: false,
            mark_pages: 0,
            cache_pages: false,
        }
    }
}

impl RenderSettings {
    /// Checks that the numbers are finite and in range.
    pub fn validate(&self) -> Result<(), String> {
        let biases = [self.bias_constant, self.bias_slope, self.bias_normal];
        if biases
            .iter()
            .any(|b| !b.is_finite() || *b < 0.0 || *b > 100.0)
        {
            return Err("biases must be finite numbers in [0, 100] texels".into());
        }
        if !(self.ambient.is_finite() && (0.0..=1.0).contains(&self.ambient)) {
            return Err("ambient must be in [0, 1]".into());
        }
        Ok(())
    }
}
