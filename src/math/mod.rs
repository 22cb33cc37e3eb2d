//! Pure shadow-map math: glam only, f64 inside, no GPU, no I/O. This is where the paper lives.
//!
//! Input: a [`Camera`], a [`Light`], optional scene bounds ([`Aabb`]) and [`MethodSettings`].
//! Output: a [`ShadowPlan`] from [`build_plan`]: one [`Subdivision`] per region of the view
//! frustum, each with its `clip_from_world`, atlas rectangle, selection planes and predicted
//! maximum error.
//!
//! # Rooms
//! The math is kept in rooms by concern, each a folder whose module doc says what it holds and
//! what it may use. A room uses only the rooms below it, never one above, and the files of a
//! room use each other one way too: no circle. Types that several rooms need sink to the
//! lowest room that can hold them; the choice sits at the top. (`tests/all/rooms.rs` checks
//! the order.)
//!
//! ```text
//!   choice      the plan a frame gets: build_plan and its variants, the adaptive choice
//!     |         and its memory, the stable planner
//!   pages       texels only where pixels need them: each subdivision's rectangle a grid of
//!     |         tiles, a page of the atlas for each tile some pixel selects
//!   methods     single maps (uniform, LiSPSM, TSM), cascades and zpw, SSM (section 4),
//!     |         the snapped stable maps, virtual shadow maps' clipmap levels
//!   build       what every method builds with: the frame's context, the packer (Eq. 6),
//!     |         the fit to the visible pixels
//!   error       the error m: section 3's closed forms, m measured from the matrices, its
//!     |         maxima predicted exactly, the observer's view of the subdivisions
//!   plan        the plan's data types: what is asked (settings), what comes out (ShadowPlan)
//!     |
//!   geometry    the view and the light, light-plane polygons, the frustum, warps (glam only)
//! ```
//!
//! - [`geometry`]: [`Camera`], [`Light`], [`Aabb`]; convex polygons; the view frustum; the
//!   light basis and the 2D perspective warps every method is built from.
//! - [`plan`]: [`MethodSettings`] and the other settings; [`ShadowPlan`], its subdivisions and
//!   their [`AtlasRect`]s.
//! - [`error`]: section 3's error functions in the paper's canonical 2D setting, the error `m`
//!   measured from the matrices, and its maxima predicted on each subdivision's receiver
//!   polytope.
//! - [`build`]: the frame's context, atlas rectangles (Eq. 6), the visible pixels' samples.
//! - [`methods`]: section 4's frustum and face subdivision in 3D, with the derivations
//!   ([`methods::ssm`]), and the methods SSM is compared with.
//! - [`choice`]: [`build_plan`], the adaptive choice ([`ChoiceMemory`]), and plans that hold
//!   still while the camera moves ([`Stabilizer`], shimmer).

pub mod build;
pub mod choice;
pub mod error;
pub mod geometry;
pub mod methods;
pub mod pages;
pub mod plan;

pub use build::context::FALLBACK_SHARE;
pub use build::context::VISIBLE_MARGIN;
pub use choice::adaptive::{ChoiceMemory, HYSTERESIS, JUMP};
pub use choice::entry::{
    build_plan, build_plan_samples, build_plan_samples_next, build_plan_visible,
    build_plan_visible_next,
};
pub use choice::stable::{Stabilizer, StableParams};
pub use geometry::view::{Aabb, Camera, Light};
pub use plan::atlas::AtlasRect;
pub use plan::output::{
    Face, PlanChoice, PlanError, PredictedError, Region, ShadowPlan, Subdivision,
};
pub use plan::settings::split_pays;
pub use plan::settings::{CanonicalFrame, Fit, Layout, Method, MethodSettings, parse_name};
