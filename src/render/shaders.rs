//! The WGSL sources of every pass, exactly as the renderer loads them.

/// Declarations shared by the main and atlas passes.
pub const COMMON: &str = include_str!("../../wgsl/common.wgsl");

/// The shadow lookup shared by the main pass and the shimmer probes.
pub const LOOKUP: &str = include_str!("../../wgsl/lookup.wgsl");

/// A paged plan's page lookup, used by the main pass and the shimmer probes.
pub const PAGES: &str = include_str!("../../wgsl/pages.wgsl");

/// The materials of textured scenes, shared by the main and shadow passes.
pub const MATERIAL: &str = include_str!("../../wgsl/material.wgsl");

/// The shadow pass: the materials (for masked casters) + `shadow.wgsl`.
pub fn shadow() -> String {
    format!("{MATERIAL}\n{}", include_str!("../../wgsl/shadow.wgsl"))
}

/// The shadow pass of a paged plan, batched: [`shadow`] + `shadow_pages.wgsl`, with the clip
/// distances it needs enabled first (only on a device with `CLIP_DISTANCES`).
pub fn shadow_pages() -> String {
    format!(
        "enable clip_distances;\n{}\n{}",
        shadow(),
        include_str!("../../wgsl/shadow_pages.wgsl")
    )
}

/// The main pass: common declarations + the lookup + the pages + the materials + `main.wgsl`.
pub fn main_pass() -> String {
    format!(
        "{COMMON}\n{LOOKUP}\n{PAGES}\n{MATERIAL}\n{}",
        include_str!("../../wgsl/main.wgsl")
    )
}

/// The shimmer probes (compute): common declarations + the lookup + the pages + `probe.wgsl`.
pub fn probe() -> String {
    format!(
        "{COMMON}\n{LOOKUP}\n{PAGES}\n{}",
        include_str!("../../wgsl/probe.wgsl")
    )
}

/// The atlas debug view: common declarations + `atlas.wgsl`.
pub fn atlas_view() -> String {
    format!("{COMMON}\n{}", include_str!("../../wgsl/atlas.wgsl"))
}

/// The observer view's overlay: common declarations + `overlay.wgsl`.
pub fn overlay() -> String {
    format!("{COMMON}\n{}", include_str!("../../wgsl/overlay.wgsl"))
}

/// The shimmer view's overlay (self-contained).
pub fn shimmer_view() -> String {
    include_str!("../../wgsl/shimmer_view.wgsl").to_string()
}

/// The error statistics reduction (compute, self-contained).
pub fn error_stats() -> String {
    include_str!("../../wgsl/error.wgsl").to_string()
}

/// The visible depth range reduction (compute, self-contained).
pub fn depth_range() -> String {
    include_str!("../../wgsl/depth_range.wgsl").to_string()
}

/// The visible pixels' bounds per subdivision (compute): common declarations +
/// `sample_bounds.wgsl`.
pub fn sample_bounds() -> String {
    format!(
        "{COMMON}\n{}",
        include_str!("../../wgsl/sample_bounds.wgsl")
    )
}

/// Every module the renderer creates, with its name: what the validation test checks.
pub fn all() -> Vec<(&'static str, String)> {
    vec![
        ("shadow", shadow()),
        ("shadow_pages", shadow_pages()),
        ("main", main_pass()),
        ("atlas", atlas_view()),
        ("error", error_stats()),
        ("depth_range", depth_range()),
        ("sample_bounds", sample_bounds()),
        ("probe", probe()),
        ("shimmer_view", shimmer_view()),
        ("overlay", overlay()),
    ]
}
