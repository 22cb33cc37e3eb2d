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
mod forest;
#[cfg(not(target_arch = "wasm32"))]
pub mod gltf_check;
#[cfg(not(target_arch = "wasm32"))]
pub mod gltf_import;
pub mod mesh;
mod plant;
#[cfg(not(target_arch = "wasm32"))]
pub mod raycast;
pub mod rng;
mod statue;

mod types;

pub use mesh::{Caps, MeshBuilder};
pub use types::{
    CameraPath, CameraPose, Object, Scene, SceneKind, Vertex, vertex_bounds, vertex_bounds_of,
};

impl Scene {
    /// Builds a scene. `detail` 0 is the small default used in screenshot tests (at most about
    /// 60k triangles, built in milliseconds); larger values scale the tessellation and object
    /// counts up, to over a million triangles at 10 for `plant` and `statue`. Clamped to
    /// `0..=10`.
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
