//! The shadow-map methods, each turning the frame's context into drafts of subdivisions and
//! their rectangles: the single maps ([`single`]: uniform, LiSPSM, TSM), the cascades and
//! `zpw` ([`cascades`]), SSM itself ([`ssm`], section 4, with the derivations), and the
//! standard stable maps of uniform and cascades ([`snapped`]), and virtual shadow maps'
//! clipmap levels ([`vsm`]).
//!
//! May use every room below it: [`geometry`](super::geometry), the plan's types
//! ([`plan`](super::plan)), the error analysis ([`error`](super::error)) and the build base
//! ([`build`](super::build)). The choice above calls them; a method never chooses. Within the
//! room, one way: [`single`] < [`cascades`] < [`snapped`]; [`ssm`] uses no other method.

pub mod cascades;
pub mod single;
pub mod snapped;
pub mod ssm;
pub mod vsm;
