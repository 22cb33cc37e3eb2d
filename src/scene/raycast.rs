//! Exact shadows by ray casting on the CPU (native only): the alias-free reference the shadow
//! maps are checked against. A BVH (obvhs) over all the scene's triangles answers primary rays
//! (which surface does a pixel see) and shadow rays (is that point lit).

use std::time::Duration;

use glam::{DVec3, Vec3A};
use obvhs::bvh2::Bvh2;
use obvhs::ray::{Ray, RayHit};
use obvhs::triangle::Triangle;

use super::types::Scene;

/// A BVH over a scene's triangles.
pub struct Raycaster {
    tris: Vec<Triangle>,
    bvh: Bvh2,
}

/// A primary-ray hit.
#[derive(Clone, Copy, Debug)]
pub struct Hit {
    /// World position.
    pub position: DVec3,
    /// Geometric normal, facing the ray origin.
    pub normal: DVec3,
}

impl Raycaster {
    /// Builds the BVH.
    pub fn new(scene: &Scene) -> Self {
        let v = |i: u32| Vec3A::from(scene.vertices[i as usize].position);
        let tris: Vec<Triangle> = scene
            .indices
            .chunks_exact(3)
            .map(|t| Triangle {
                v0: v(t[0]),
                v1: v(t[1]),
                v2: v(t[2]),
            })
            .collect();
        let bvh = obvhs::bvh2::builder::build_bvh2_from_tris(
            &tris,
            obvhs::BvhBuildParams::medium_build(),
            &mut Duration::default(),
        );
        Self { tris, bvh }
    }

    fn closest(&self, origin: DVec3, dir: DVec3, max: f32) -> Option<(f32, usize)> {
        let ray = Ray::new(origin.as_vec3a(), dir.as_vec3a(), 0.0, max);
        let mut hit = RayHit::none();
        let tris = &self.tris;
        let bvh = &self.bvh;
        if bvh.ray_traverse(ray, &mut hit, |r, id| {
            tris[bvh.primitive_indices[id] as usize].intersect(r)
        }) {
            Some((
                hit.t,
                bvh.primitive_indices[hit.primitive_id as usize] as usize,
            ))
        } else {
            None
        }
    }

    /// The surface seen along a ray.
    pub fn primary(&self, origin: DVec3, dir: DVec3) -> Option<Hit> {
        let (t, i) = self.closest(origin, dir, f32::INFINITY)?;
        let tri = &self.tris[i];
        let n = (tri.v1 - tri.v0)
            .cross(tri.v2 - tri.v0)
            .as_dvec3()
            .normalize_or_zero();
        let n = if n.dot(dir) > 0.0 { -n } else { n };
        Some(Hit {
            position: origin + dir * f64::from(t),
            normal: n,
        })
    }

    /// Whether `p` (on a surface with normal `n`) is shadowed from a directional light
    /// travelling along `light_dir`. The ray starts a small offset off the surface.
    pub fn shadowed(&self, p: DVec3, n: DVec3, light_dir: DVec3, scale: f64) -> bool {
        let to_light = -light_dir.normalize();
        let origin = p + n * (1e-4 * scale) + to_light * (1e-4 * scale);
        self.closest(origin, to_light, f32::INFINITY).is_some()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scene::SceneKind;

    #[test]
    fn a_point_under_a_box_is_shadowed_and_one_beside_it_is_lit() {
        let scene = Scene::build(SceneKind::Boxes, 0);
        let rc = Raycaster::new(&scene);
        let down = DVec3::NEG_Y;
        // Straight down onto the top of some object: the ground below it is in its shadow.
        let o = scene
            .objects
            .iter()
            .find(|o| o.bounds.min.y > -0.01 && o.bounds.max.y > 1.0)
            .expect("a box");
        // Off the centre: the top quad's diagonal runs through it, and a ray exactly along a
        // shared edge may miss both triangles (Moller-Trumbore is not watertight).
        let c = o.bounds.min + (o.bounds.max - o.bounds.min) * DVec3::new(0.37, 0.5, 0.61);
        let hit = rc
            .primary(DVec3::new(c.x, 100.0, c.z), down)
            .expect("hits the box top");
        assert!((hit.position.y - o.bounds.max.y).abs() < 1e-3);
        assert!(rc.shadowed(DVec3::new(c.x, 0.0, c.z), DVec3::Y, down, 1.0));
        // From inside a box, straight up.
        assert!(rc.closest(c, DVec3::Y, f32::INFINITY).is_some());
        // Far outside the scene: nothing above.
        assert!(!rc.shadowed(DVec3::new(1e4, 0.0, 1e4), DVec3::Y, down, 1.0));
    }
}
