//! The atlas as a plan holds it: a subdivision's rectangle, and the errors the packings of a
//! frame settled at, which the plan carries to the next frame's choice.

use serde::{Deserialize, Serialize};

use super::settings::Method;

/// A rectangle of the atlas in texels; `y` grows downwards (texture rows).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct AtlasRect {
    /// Left column.
    pub x: u32,
    /// Top row.
    pub y: u32,
    /// Width in texels (>= 1).
    pub w: u32,
    /// Height in texels (>= 1).
    pub h: u32,
}

impl AtlasRect {
    /// Whether two rectangles share any texel.
    pub fn overlaps(&self, o: &AtlasRect) -> bool {
        self.x < o.x + o.w && o.x < self.x + self.w && self.y < o.y + o.h && o.y < self.y + self.h
    }

    /// Number of texels.
    pub fn area(&self) -> u64 {
        u64::from(self.w) * u64::from(self.h)
    }
}

/// Which rectangles a packing was for (a candidate of the adaptive choice: its method, `k`,
/// per-face warp and number of rectangles), and the error it packed them at.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct PackScale {
    pub(crate) key: (Method, u32, [Option<f64>; 4], usize),
    pub(crate) m: f64,
}

/// The most [`PackScale`]s a frame hands the next.
const PACK_HINTS: usize = 32;

/// This frame's pack scales, then the older ones not packed again (at most [`PACK_HINTS`]).
pub(crate) fn merged_pack_scales(new: &[PackScale], old: &[PackScale]) -> Vec<PackScale> {
    let mut out = new.to_vec();
    for o in old {
        if out.len() < PACK_HINTS && !out.iter().any(|n| n.key == o.key) {
            out.push(*o);
        }
    }
    out
}
