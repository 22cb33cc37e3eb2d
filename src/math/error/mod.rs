//! The error analysis: the perspective aliasing error `m` in the paper's canonical 2D setting
//! ([`analysis`], section 3's closed forms), measured from a plan's matrices ([`texel`]), and
//! its maxima over each subdivision predicted ([`predict`], found exactly on the receiver
//! polytope's edges by `maxima`); and the subdivisions' volumes as an observer sees them
//! ([`observer`]).
//!
//! May use: [`geometry`](super::geometry) and the plan's types ([`plan`](super::plan)): an
//! error is a figure of a plan, and the methods and the choice above read it. Within the room,
//! one way: [`texel`] < `maxima` < [`predict`]; [`analysis`] and [`observer`] use no other
//! file of the room.

pub mod analysis;
pub(crate) mod maxima;
pub mod observer;
pub mod predict;
pub mod texel;
