//! Deterministic procedural test scenes, built on the CPU: vertex and index buffers split into
//! [`Object`]s (the unit of per-subdivision culling), a default camera and light, and a looping
//! camera path.
//!
//! World space is right-handed, y up, in metres; the ground is the plane `y = 0`. Vertex data is
//! f32 (it goes to the GPU as is); bounds and cameras are f64. Every generator draws its random
//! numbers from its own seeded [`rng::Rng`], so the same [`SceneKind`] and detail always give
//! bit-identical buffers.
//!
//! - [`SceneKind::Boxes`]: the teaching scene, boxes on a 60 m square.
//! - [`SceneKind::City`]: a 1.5 km street between buildings (far/near of 3000).
//! - [`SceneKind::Plant`]: an industrial site with objects of very different sizes.
//! - [`SceneKind::Statue`]: one big displaced mesh cut into clusters.
//! - [`SceneKind::Forest`]: thin trees on uneven terrain.

mod boxes;
mod city;
pub mod clusters;
mod forest;
pub mod gltf_check;
pub mod gltf_import;
mod gltf_material;
mod gltf_uri;
pub mod material;
pub mod mesh;
mod plant;
#[cfg(not(target_arch = "wasm32"))]
pub mod raycast;
pub mod rng;
mod statue;
pub mod visible;

mod types;
pub mod wall;

pub use material::{Material, Materials, Surface};
pub use mesh::{Caps, MeshBuilder};
pub use types::{
    CameraPath, CameraPose, Object, PATH_T_PER_FRAME, Scene, SceneKind, Vertex, vertex_bounds,
    vertex_bounds_of,
};

/// The sizes the scale benchmark measures (`ssm bench --scale`), in triangles.
pub const SCALE_SIZES: [usize; 3] = [100_000, 1_000_000, 4_000_000];

impl Scene {
    /// The detail at which `kind` has about `triangles` triangles (within a factor 1.6, tested
    /// for the [`SCALE_SIZES`]; measured, the generators' growth is not a formula), or `None`
    /// for a scene without a scale table (boxes, glTF).
    pub fn detail_for(kind: SceneKind, triangles: usize) -> Option<u32> {
        // (detail, triangles) measured at the scale sizes and a few between.
        let table: &[(u32, usize)] = match kind {
            SceneKind::Plant => &[(0, 37_008), (1, 97_336), (10, 1_139_930), (25, 3_978_955)],
            SceneKind::Statue => &[(0, 27_692), (2, 115_292), (10, 1_065_692), (21, 3_939_992)],
            SceneKind::City => &[(0, 17_492), (11, 159_098), (16, 977_348), (34, 4_110_131)],
            SceneKind::Forest => &[(0, 48_204), (1, 94_976), (10, 983_664), (35, 4_135_540)],
            SceneKind::Boxes | SceneKind::Gltf => return None,
        };
        // The listed size nearest on a log scale.
        table
            .iter()
            .min_by(|a, b| {
                let d = |n: usize| ((n as f64) / (triangles.max(1) as f64)).ln().abs();
                d(a.1).total_cmp(&d(b.1))
            })
            .map(|&(detail, _)| detail)
    }

    /// Builds a scene. `detail` 0 is the small default used in screenshot tests (at most about
    /// 60k triangles, built in milliseconds); larger values scale the tessellation and object
    /// counts up: about a million triangles at 10 for `plant`, `statue` and `forest` (16 for
    /// `city`) and four million at 21 to 35 ([`Scene::detail_for`]). Clamped to
    /// `0..=`[`Scene::MAX_DETAIL`].
    pub fn build(kind: SceneKind, detail: u32) -> Scene {
        let detail = detail.min(Self::MAX_DETAIL);
        match kind {
            SceneKind::Boxes => boxes::build(detail),
            SceneKind::City => city::build(detail),
            SceneKind::Plant => plant::build(detail),
            SceneKind::Statue => statue::build(detail),
            SceneKind::Forest => forest::build(detail),
            // Read from a file with `gltf_import`; built here it is the teaching scene.
            SceneKind::Gltf => boxes::build(detail),
        }
    }
}

#[cfg(test)]
mod tests;
