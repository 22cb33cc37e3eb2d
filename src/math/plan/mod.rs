//! The plan's data types: what is asked of a plan ([`settings`]: the method and its
//! settings) and what comes out ([`output`]: the [`ShadowPlan`](output::ShadowPlan) and its
//! subdivisions, with their [`atlas`] rectangles). Every room above reads or writes them, so
//! they sit just above the geometry, which they hold (a plan's light, its scene bounds).
//!
//! May use: [`geometry`](super::geometry) only. Within the room, one way: [`settings`] <
//! [`atlas`] < [`output`].

pub mod atlas;
pub mod output;
pub mod pages;
pub mod settings;
