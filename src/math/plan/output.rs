//! The plan's output types: what every method produces ([`ShadowPlan`] and its
//! [`Subdivision`]s), how a point selects its subdivision, and what a plan kept of its settings.
//! A leaf of `math`: it uses the input types, the layout's rectangles and the geometry only.

use glam::{DMat4, DVec2, DVec3, DVec4};
use serde::Serialize;

use super::atlas::{AtlasRect, PackScale};
use super::settings::{Method, MethodSettings};
use crate::math::geometry::polygon;
use crate::math::geometry::view::Aabb;

/// A face of the view frustum's side, as seen from the camera.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Face {
    /// The face through the bottom edge of the image.
    Bottom,
    /// The face through the right edge of the image.
    Right,
    /// The face through the top edge of the image.
    Top,
    /// The face through the left edge of the image.
    Left,
}

impl Face {
    /// All four, in the order of [`Camera::corners_at`](crate::math::Camera::corners_at) edges.
    pub const ALL: [Face; 4] = [Face::Bottom, Face::Right, Face::Top, Face::Left];

    /// A short label for the atlas view.
    pub fn name(self) -> &'static str {
        match self {
            Face::Bottom => "bottom",
            Face::Right => "right",
            Face::Top => "top",
            Face::Left => "left",
        }
    }
}

/// What part of the view frustum a subdivision covers.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(tag = "kind", rename_all = "lowercase")]
pub enum Region {
    /// The whole frustum (uniform, lispsm, tsm).
    Whole,
    /// A z-partition of the frustum (cascades), 0 nearest.
    Cascade {
        /// Index, 0 nearest.
        index: u32,
    },
    /// A clipmap level of virtual shadow maps: texels `2^level` world units wide.
    Level {
        /// The level: its texel size is `2^level`.
        level: i32,
        /// Pages per side of its virtual map (every level of a plan has the same).
        grid: u32,
    },
    /// Face subdivision `split` (0 nearest the eye) of the frustum subdivision of `face`.
    Face {
        /// Which side face.
        face: Face,
        /// Face subdivision index, 0 nearest the eye.
        split: u32,
    },
    /// The fallback of a plan fitted to an earlier frame's pixels: a small uniform map of the
    /// whole receiver volume, never selected by its planes, that a point takes where the
    /// subdivision selecting it does not map it into its rectangle ([`ShadowPlan::fallback`]).
    Fallback,
}

impl Region {
    /// A short label, e.g. `top.1`.
    pub fn label(&self) -> String {
        match self {
            Region::Whole => "whole".into(),
            Region::Cascade { index } => format!("cascade.{index}"),
            Region::Level { level, .. } => format!("level.{level}"),
            Region::Face { face, split } => format!("{}.{split}", face.name()),
            Region::Fallback => "fallback".into(),
        }
    }

    /// A short label for drawing inside atlas rectangles: `T.1`, `C.0`, `W`.
    pub fn short_label(&self) -> String {
        match self {
            Region::Whole => "W".into(),
            Region::Fallback => "F".into(),
            Region::Cascade { index } => format!("C.{index}"),
            Region::Level { level, .. } => format!("L.{level}"),
            Region::Face { face, split } => {
                let initial = face
                    .name()
                    .chars()
                    .next()
                    .unwrap_or('?')
                    .to_ascii_uppercase();
                format!("{initial}.{split}")
            }
        }
    }
}

/// Errors predicted for a subdivision, `m = texel size / pixel width` (see [`crate::math::error::texel`] for
/// the two measures of the texel's size).
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize)]
pub struct PredictedError {
    /// The paper's measure along the atlas x axis (for SSM faces the paper's `t`, Eq. 8-9, or
    /// `s` when the rectangle is turned, see [`Subdivision::transposed`]).
    pub m_x: f64,
    /// The paper's measure along the atlas y axis (for SSM faces the paper's `s`, Eq. 2-7, or
    /// `t` when turned).
    pub m_y: f64,
    /// The paper's per-axis maximum, `max(m_x, m_y)`.
    pub m_max_paper: f64,
    /// The maximum of the texel's largest extent over the pixel width (the headline measure):
    /// sampled over the subdivision's region (see `error::predict::predict`), never below
    /// `m_max_paper`.
    pub m_max: f64,
    /// True when the per-axis values were not searched on the receivers' edges: SSM's closed
    /// form, or a packed cascade's, rescaled exactly from its grid cell's (a texel's width along
    /// an atlas axis is inversely proportional to its rectangle's side along it); false when
    /// they were searched (or sampled) too.
    pub analytic: bool,
}

/// One subdivision: a region of the view frustum with its own warp and atlas rectangle.
#[derive(Clone, Debug, Serialize)]
pub struct Subdivision {
    /// Which part of the frustum.
    pub region: Region,
    /// World to atlas clip space: light view, warp, then the atlas-rect transform. Clip x, y
    /// (divided by w) cover the whole atlas (`[-1, 1]`, y up, row 0 at the top); this
    /// subdivision's receivers land inside `rect`.
    ///
    /// Depth is `clip.z` itself, *not* `clip.z / clip.w`: the light depth `w` mapped linearly to
    /// `[0, 1]` from the nearest caster to the farthest receiver. A perspective warp's `W` varies
    /// quickly across the light plane (most of all in thin, sheared subdivisions), and `z / W`
    /// would make a flat receiver's stored depth vary with `W` across one texel by more than any
    /// bias in world units can cover. The shadow pass writes this linear depth itself (frag_depth),
    /// which also keeps casters in front of the near plane (they clamp to 0).
    pub clip_from_world: DMat4,
    /// The atlas rectangle, in texels.
    pub rect: AtlasRect,
    /// Whether the warp lies turned in its rectangle: the warp's `s` axis (across the
    /// iso-depth lines of an SSM face) along the atlas x axis instead of y. The SSM layout turns
    /// rectangles where that packs the atlas tighter (see [`crate::math::build::layout::pack`]).
    pub transposed: bool,
    /// Selection half-spaces `(n, d)`: a world point `p` is inside when `dot(n, p) + d >= 0` for
    /// all four. Unused entries are `(0, 0, 0, 1e30)`. Normals are unit length, so the smallest
    /// value is a distance; see [`ShadowPlan::select`].
    pub planes: [DVec4; 4],
    /// The receiver region in light-plane coordinates (a convex polygon): what casters
    /// must overlap to be drawn into this subdivision.
    pub ls_region: Vec<DVec2>,
    /// Far/near ratio of the subdivision (SSM faces: `alpha^(1/k)`), for the teaching views.
    pub alpha: f64,
    /// The warp's `n` (Eq. 4) in the subdivision's canonical units; `None` when uniform.
    pub n: Option<f64>,
    /// The predicted maximum error.
    pub predicted: PredictedError,
}

/// The plan for one frame: every subdivision, plus totals.
#[derive(Clone, Debug, Serialize)]
pub struct ShadowPlan {
    /// The settings the plan was built with.
    pub settings: MethodSettings,
    /// The world-to-light rotation shared by all subdivisions.
    pub light_from_world: DMat4,
    /// Unit light direction (where light travels).
    pub light_dir: DVec3,
    /// Angle between light and view direction, degrees.
    pub light_view_angle_deg: f64,
    /// Near distance used after fitting to the scene bounds.
    pub near: f64,
    /// Far distance used after fitting to the scene bounds.
    pub far: f64,
    /// Side of the square atlas, texels.
    pub atlas_size: u32,
    /// The subdivisions; empty when the view frustum holds no receivers.
    pub subdivisions: Vec<Subdivision>,
    /// Largest predicted error over the subdivisions, by the texel's largest extent (0 when
    /// there are none).
    pub predicted_max_m: f64,
    /// Largest predicted error by the paper's per-axis measure.
    pub predicted_max_m_paper: f64,
    /// What was built of what was asked: the splits kept and whether the uniform map replaced
    /// the method (see [`PlanChoice`]).
    pub choice: PlanChoice,
    /// Fraction of the atlas texels used by rectangles.
    pub atlas_used: f64,
    /// Light-space depth range mapped to `[0, 1]`: casters (scene bounds) to farthest receiver.
    pub ls_depth_range: (f64, f64),
    /// The index of the [`Region::Fallback`] subdivision, the last, where the plan has one:
    /// a point that the subdivision its planes select maps more than [`FALLBACK_TEXELS`]
    /// outside that subdivision's rectangle takes the fallback instead ([`ShadowPlan::select`],
    /// and the shaders' `select_subdivision`).
    pub fallback: Option<usize>,
    /// The pages of a paged plan ([`crate::math::pages`]): `None` where the rectangles hold
    /// their texels themselves (every method's plan as built; pages are allocated afterwards,
    /// from the marking pass's needs).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub pages: Option<super::pages::Pages>,
    /// The errors its packings settled at, for the next frame's ([`crate::math::ChoiceMemory`]).
    #[serde(skip)]
    pub(crate) pack_scales: Vec<PackScale>,
}

/// Texels a point may lie outside the rectangle of the subdivision that selects it before it
/// takes the plan's fallback.
pub const FALLBACK_TEXELS: f64 = 0.5;

/// Selection planes that never hold a point and never win the nearest-region rule (the
/// fallback's).
pub const NEVER_PLANE: DVec4 = DVec4::new(0.0, 0.0, 0.0, -1e30);

/// Why a plan could not be built.
#[derive(Clone, Debug, PartialEq)]
pub struct PlanError(pub String);

impl std::fmt::Display for PlanError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.0)
    }
}

impl std::error::Error for PlanError {}

/// An unused selection plane: always inside, never the smallest value.
pub const UNUSED_PLANE: DVec4 = DVec4::new(0.0, 0.0, 0.0, 1e30);

/// A caster's footprint in the light plane, see [`ShadowPlan::caster_footprint`].
#[derive(Clone, Debug)]
pub struct CasterFootprint {
    /// Convex hull of the projected box corners.
    pub hull: Vec<DVec2>,
    /// Smallest light depth of the box.
    pub w_lo: f64,
}

/// What a plan kept of the settings it was asked for.
///
/// Every method leaves out what does not pay, by its predicted maximum `m` (the texel's
/// largest extent): SSM and cascades make a split (`k` up to the `k` asked) only where it lowers
/// the predicted maximum by more than it costs to draw ([`split_pays`](crate::math::split_pays),
/// [`MethodSettings::draw_cost`](crate::math::MethodSettings::draw_cost)), and every method other than uniform is
/// replaced by the uniform map where that predicts a lower maximum (the practitioners' fallback:
/// robust LiSPSM and TSM turn uniform where their warp cannot help). So in its default setting
/// no method is predicted worse than the uniform map.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct PlanChoice {
    /// The `k` asked for (1 for the single-map methods).
    pub asked_k: u32,
    /// The `k` built (0 when the uniform map replaced the method).
    pub kept_k: u32,
    /// Whether the uniform map replaced the method.
    pub uniform_fallback: bool,
    /// SSM faces given a warp uniform along their depth (`xi = -1`): where a face lies nearly
    /// along the light, its perspective's iso-`t` lines fan out almost parallel to its iso-`s`
    /// lines and shear its texels more than the warp gains; without the warp (and in the
    /// altitude frame) the texels are rectangles.
    pub unsheared: Vec<Face>,
    /// SSM faces given a weaker warp than the setting's ([`crate::math::choice::adaptive::weakened_xi`]:
    /// halfway to none, `xi = -0.5` for the paper's 0), where that lowered the predicted
    /// maximum: the adaptive choice picks the warp per face.
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub weakened: Vec<Face>,
    /// Subdivisions the method would have made (SSM: its lit side faces times the `k` kept;
    /// cascades: the `k` kept) that hold no receivers and were left out, their texels given
    /// to the others.
    pub empty: u32,
    /// Why, in one line (empty when everything asked was kept).
    pub why: String,
    /// Which alternative this frame's choice tried beside the one it held (see
    /// [`crate::math::ChoiceMemory`]): 0 the uniform map, `k` the method with `k` splits;
    /// `None` where every alternative was built (no earlier frame to start from).
    pub probed: Option<u32>,
}

impl PlanChoice {
    pub(crate) fn as_asked(settings: &MethodSettings) -> Self {
        let k = splits_asked(settings);
        Self {
            asked_k: k,
            kept_k: k,
            uniform_fallback: false,
            unsheared: Vec::new(),
            weakened: Vec::new(),
            empty: 0,
            why: String::new(),
            probed: None,
        }
    }
}

pub(crate) fn splits_asked(settings: &MethodSettings) -> u32 {
    match settings.method {
        Method::Ssm | Method::Cascades | Method::Zpw => settings.k,
        _ => 1,
    }
}

/// The selection score of a point for a subdivision: its smallest plane value.
pub fn selection_score(s: &Subdivision, p: DVec3) -> f64 {
    s.planes
        .iter()
        .map(|pl| pl.truncate().dot(p) + pl.w)
        .fold(f64::INFINITY, f64::min)
}

/// [`ShadowPlan::select`] over a slice of subdivisions.
pub fn select(subdivisions: &[Subdivision], p: DVec3) -> Option<usize> {
    let mut best = None;
    let mut best_score = f64::NEG_INFINITY;
    for (i, s) in subdivisions.iter().enumerate() {
        let score = selection_score(s, p);
        if score >= 0.0 {
            // Inside: regions are disjoint, so no later one scores more (ties at 0 go to the
            // lowest index either way). The shader stops here too.
            return Some(i);
        }
        if score > best_score {
            best_score = score;
            best = Some(i);
        }
    }
    best
}

impl ShadowPlan {
    /// The grid to mark this plan's pages in (0: the plan is not to be paged): virtual shadow
    /// maps' pages per level side, the settings' `page_grid` for the other methods with pages
    /// on.
    pub fn page_grid(&self) -> u32 {
        if let Some(p) = &self.pages {
            return p.grid;
        }
        if self.settings.method.always_paged() {
            return self
                .subdivisions
                .iter()
                .find_map(|s| match s.region {
                    Region::Level { grid, .. } => Some(grid),
                    _ => None,
                })
                .unwrap_or(0);
        }
        if self.settings.pages {
            self.settings.page_grid
        } else {
            0
        }
    }

    /// Whether the plan's subdivisions are paged.
    pub fn paged(&self) -> bool {
        self.pages.is_some()
    }

    /// The page that holds world point `p` of subdivision `i` (not the fallback), `None` where
    /// its tile has no page or the point lies outside the page's cells (the point takes the
    /// coarse page, or without one the fallback map; the main pass first tries a neighbour's
    /// page within `MARK_TEXELS`, a rule not mirrored here) or the plan is not paged.
    pub fn page_at(&self, i: usize, p: DVec3) -> Option<&super::pages::Page> {
        let pages = self.pages.as_ref()?;
        if self.fallback == Some(i) {
            return None;
        }
        let s = self.subdivisions.get(i)?;
        let (t, _) = self.atlas_coords(i, p);
        pages.page_at_texel(i, &s.rect, t)
    }

    /// Subdivision `i`'s coarse page in a paged plan (see [`super::pages::COARSE`]).
    pub fn coarse_page(&self, i: usize) -> Option<&AtlasRect> {
        self.pages.as_ref()?.coarse_of(i)
    }

    /// The map that shadows `p` when subdivision `i` selects it: `i`'s own, or in a paged plan
    /// the page of its tile (its `clip_from_world` and rectangle), or where its tile has none
    /// the subdivision's coarse page.
    pub fn map_at(&self, i: usize, p: DVec3) -> (DMat4, AtlasRect) {
        let s = &self.subdivisions[i];
        let coarse = self.coarse_page(i).filter(|_| self.fallback != Some(i));
        match (self.page_at(i, p), &self.pages, coarse) {
            (Some(page), Some(pages), _) => (
                pages.page_clip(page, &s.rect, s.clip_from_world, self.atlas_size),
                page.rect,
            ),
            (None, Some(_), Some(c)) => (
                super::pages::page_from_virtual(
                    &s.rect,
                    1,
                    (0, 0),
                    super::pages::WHOLE,
                    c,
                    self.atlas_size,
                ) * s.clip_from_world,
                *c,
            ),
            _ => (s.clip_from_world, s.rect),
        }
    }

    /// The subdivision a world point belongs to, by the rule the fragment shader uses: the first
    /// whose smallest selection-plane value is `>= 0`, else the one where it is largest (ties:
    /// the lowest index); both are the argmax, since regions are disjoint. A point inside
    /// one region scores `>= 0` there and `<= 0` in every other, so this is that region; a point
    /// a rounding error outside every region goes to the nearest. `None` when there are no
    /// subdivisions.
    pub fn select(&self, p: DVec3) -> Option<usize> {
        let i = select(&self.subdivisions, p)?;
        match self.fallback {
            Some(f) if f != i && !self.maps_inside(i, p, FALLBACK_TEXELS) => Some(f),
            // A paged tile without a page nor a coarse page: the fallback too (the shaders'
            // `page_map`).
            Some(f)
                if f != i
                    && self.paged()
                    && self.page_at(i, p).is_none()
                    && self.coarse_page(i).is_none() =>
            {
                Some(f)
            }
            _ => Some(i),
        }
    }

    /// Whether subdivision `i` maps `p` into its rectangle, within `tol` texels.
    pub fn maps_inside(&self, i: usize, p: DVec3, tol: f64) -> bool {
        let c = self.subdivisions[i].clip_from_world * p.extend(1.0);
        if c.w.is_nan() || c.w <= 0.0 {
            return false;
        }
        let (t, _) = self.atlas_coords(i, p);
        let r = self.subdivisions[i].rect;
        t.x >= f64::from(r.x) - tol
            && t.x <= f64::from(r.x + r.w) + tol
            && t.y >= f64::from(r.y) - tol
            && t.y <= f64::from(r.y + r.h) + tol
    }

    /// Checks that the plan shadows the world point `p` (a receiver it was built for): `p`
    /// selects a subdivision, at most one subdivision holds it strictly inside (beyond
    /// `1e-9 scale` of its planes, `scale` the scene's size), and the selected one maps it into
    /// its own rectangle (within 1e-3 texels, [`FALLBACK_TEXELS`] for a plan with a fallback)
    /// with a depth in [0, 1] (within 1e-9). Returns
    /// what is wrong. Shared by the coverage tests and the benchmark's ground-truth pass.
    pub fn check_point(&self, p: DVec3, scale: f64) -> Result<(), String> {
        let Some(i) = self.select(p) else {
            return Err(format!("no subdivision for {p}"));
        };
        let tol_plane = 1e-9 * scale;
        let strictly_inside = self
            .subdivisions
            .iter()
            .filter(|s| selection_score(s, p) > tol_plane)
            .count();
        if strictly_inside > 1 {
            return Err(format!(
                "{p} is strictly inside {strictly_inside} subdivisions"
            ));
        }
        let s = &self.subdivisions[i];
        // In a paged plan, the page of the point's tile (`map_at`).
        let (clip_from_world, rect) = self.map_at(i, p);
        let clip = clip_from_world * p.extend(1.0);
        if clip.w.is_nan() || clip.w <= 0.0 {
            return Err(format!("{p}: w = {} in {}", clip.w, s.region.label()));
        }
        let r_atlas = f64::from(self.atlas_size);
        let texel = DVec2::new(
            (clip.x / clip.w + 1.0) * 0.5 * r_atlas,
            (1.0 - clip.y / clip.w) * 0.5 * r_atlas,
        );
        let depth = clip.z;
        // With a fallback a point up to FALLBACK_TEXELS outside keeps its subdivision (its
        // taps clamp to the rectangle's edge texels); beyond, it takes the fallback.
        let tol = if self.fallback.is_some() {
            FALLBACK_TEXELS
        } else {
            1e-3
        };
        let r = rect;
        let inside = texel.x >= f64::from(r.x) - tol
            && texel.x <= f64::from(r.x + r.w) + tol
            && texel.y >= f64::from(r.y) - tol
            && texel.y <= f64::from(r.y + r.h) + tol;
        if !inside {
            return Err(format!(
                "{p} selects {} but maps to texel {texel} outside {r:?}",
                s.region.label()
            ));
        }
        if !(-1e-9..=1.0 + 1e-9).contains(&depth) {
            return Err(format!("{p} in {}: depth {depth}", s.region.label()));
        }
        Ok(())
    }

    /// Whether every number in the plan is finite.
    pub fn is_finite(&self) -> bool {
        self.predicted_max_m.is_finite()
            && self.light_from_world.is_finite()
            && self.subdivisions.iter().all(|s| {
                s.clip_from_world.is_finite()
                    && s.planes.iter().all(|p| p.is_finite())
                    && s.ls_region.iter().all(|p| p.is_finite())
                    && s.predicted.m_max.is_finite()
                    && s.alpha.is_finite()
                    && s.n.is_none_or(f64::is_finite)
            })
    }

    /// Atlas texel coordinates (x right, y down) and linear depth (`clip.z`, not divided by
    /// `clip.w`) of a world point in subdivision `i`.
    pub fn atlas_coords(&self, i: usize, p: DVec3) -> (DVec2, f64) {
        let c = self.subdivisions[i].clip_from_world * p.extend(1.0);
        let (x, y) = (c.x / c.w, c.y / c.w);
        let r = f64::from(self.atlas_size);
        (DVec2::new((x + 1.0) * 0.5 * r, (1.0 - y) * 0.5 * r), c.z)
    }

    /// Whether a caster's world-space box can throw a shadow into subdivision `i`: its light-plane
    /// footprint overlaps the subdivision's receiver region and it is not entirely beyond the
    /// receivers along the light.
    pub fn may_cast_into(&self, i: usize, caster: &Aabb) -> bool {
        self.may_cast_footprint_into(i, &self.caster_footprint(caster))
    }

    /// A caster's light-plane footprint (convex hull of its projected box) and its smallest
    /// light depth: computed once per caster and frame, then tested against every subdivision.
    pub fn caster_footprint(&self, caster: &Aabb) -> CasterFootprint {
        let mut ls = Vec::with_capacity(8);
        let mut w_lo = f64::INFINITY;
        for c in caster.corners() {
            let q = self.light_from_world.transform_point3(c);
            ls.push(DVec2::new(q.x, q.y));
            w_lo = w_lo.min(q.z);
        }
        CasterFootprint {
            hull: polygon::convex_hull(&ls),
            w_lo,
        }
    }

    /// [`ShadowPlan::may_cast_into`] for a precomputed footprint.
    pub fn may_cast_footprint_into(&self, i: usize, f: &CasterFootprint) -> bool {
        f.w_lo <= self.ls_depth_range.1
            && polygon::convex_polygons_overlap(&f.hull, &self.subdivisions[i].ls_region)
    }
}
