//! What every method builds with: the frame's `Context` (the validated
//! inputs and what is derived from them once: the light basis, the fitted camera, the receiver
//! volume, what the prediction samples) and the draft a method makes of each subdivision; the
//! atlas packer ([`layout`], Eq. 6); and the fit to the visible pixels ([`samples`]).
//!
//! May use: [`geometry`](super::geometry), the plan's types ([`plan`](super::plan)) and the
//! error analysis ([`error`](super::error)): the context holds the prediction's frame. The
//! methods above build on it, the choice on top changes its settings between candidates; it
//! never calls them (a module that defines the context and calls the methods that use it would
//! be a circle). Within the room, one way: [`layout`] and [`samples`] < `context`.

pub(crate) mod context;
pub mod layout;
pub mod samples;
