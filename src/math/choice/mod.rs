//! The top room: the plan a frame gets. The entry points ([`build_plan`](entry::build_plan)
//! and its variants) make the frame's context, the adaptive choice calls the methods on it and
//! keeps the alternative that predicts least, and the stable planner holds plans still while
//! the camera moves.
//!
//! May use every room below it (geometry, the plan's types, the error analysis, the build
//! base, the methods); nothing below uses it. Within the room, one way:
//! `assemble` (a method's drafts laid out, assembled and predicted) < [`adaptive`] (the choice
//! between alternatives, and its memory from frame to frame) < [`entry`] < [`stable`].

pub mod adaptive;
mod assemble;
pub mod entry;
pub mod stable;
