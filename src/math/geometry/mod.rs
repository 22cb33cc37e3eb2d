//! The bottom room: the view and the light as geometry, and the light plane's polygons and
//! warps. Everything above builds on it.
//!
//! May use: glam only, nothing else in `math` (a shadow plan, a method or an error figure is
//! no concern of geometry). Within the room: [`warp`] and [`frustum`] use [`view`];
//! [`polygon`], `polytope` and [`view`] use no other file.

pub mod frustum;
pub mod polygon;
pub(crate) mod polytope;
pub mod view;
pub mod warp;
