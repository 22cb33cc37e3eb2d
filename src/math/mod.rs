//! Pure shadow-map math: glam only, f64 inside, no GPU, no I/O. This is where the paper lives.
//!
//! Input: a [`Camera`], a [`Light`], optional scene bounds ([`Aabb`]) and [`MethodSettings`].
//! Output: a [`ShadowPlan`] from [`build_plan`]: one [`Subdivision`] per region of the view
//! frustum, each with its `clip_from_world`, atlas rectangle, selection planes and predicted
//! maximum error.
//!
//! - [`analysis`]: section 3, the error functions in the paper's canonical 2D setting.
//! - [`warp`]: the light basis and the 2D perspective warps every method is built from.
//! - [`ssm`]: section 4, frustum and face subdivision in 3D, with the derivations.
//! - [`single`], [`cascades`]: the methods SSM is compared with.
//! - [`layout`]: atlas rectangles (Eq. 6).
//! - [`error`]: the error `m` measured from the matrices, and its predicted maxima.
//! - `maxima`, `polytope`: those maxima found exactly, on the edges of each subdivision's
//!   receiver polytope.
//! - [`stable`]: plans that hold still while the camera moves (shimmer).

pub mod build;
pub mod choice;
pub mod error;
pub mod geometry;
pub mod methods;
pub mod plan;

pub use build::context::FALLBACK_SHARE;
pub use build::context::VISIBLE_MARGIN;
pub use choice::adaptive::{ChoiceMemory, HYSTERESIS, JUMP, MIN_SPLIT_GAIN};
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
pub use plan::settings::{CanonicalFrame, Fit, Layout, Method, MethodSettings, parse_name};
