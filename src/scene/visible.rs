//! The surface points a camera's pixels see, on both targets: each ray is tested against the
//! objects' boxes, and against the triangles of the boxes it enters, nearest box first, until
//! the next box begins beyond the nearest hit (Moller and Trumbore's ray-triangle test). The
//! plan benchmark's pixels ([`crate::app::plan_bench`]) in the browser as natively: the BVH
//! ray caster of the ground truth (`raycast`, obvhs) is native only (its builder reads
//! `std::time::Instant`, which wasm32-unknown-unknown does not have). Tested against it.

use glam::DVec3;

use super::types::Scene;
use crate::math::Camera;

/// The nearest hit of the ray `o + t d` (`t > 0`) on the triangle `a b c`.
fn triangle_hit(o: DVec3, d: DVec3, [a, b, c]: [DVec3; 3]) -> Option<f64> {
    let (e1, e2) = (b - a, c - a);
    let p = d.cross(e2);
    let det = e1.dot(p);
    if det.abs() <= 1e-12 * e1.length() * e2.length() * d.length() {
        return None;
    }
    let inv = 1.0 / det;
    let s = o - a;
    let u = s.dot(p) * inv;
    if !(0.0..=1.0).contains(&u) {
        return None;
    }
    let q = s.cross(e1);
    let v = d.dot(q) * inv;
    if v < 0.0 || u + v > 1.0 {
        return None;
    }
    let t = e2.dot(q) * inv;
    (t > 0.0).then_some(t)
}

/// Where the ray `o + t d` enters the box `[lo, hi]` (`t >= 0`), if it meets it.
fn box_entry(o: DVec3, inv_d: DVec3, lo: DVec3, hi: DVec3) -> Option<f64> {
    let (t0, t1) = ((lo - o) * inv_d, (hi - o) * inv_d);
    let near = t0.min(t1).max_element().max(0.0);
    let far = t0.max(t1).min_element();
    (near <= far).then_some(near)
}

/// The nearest surface point of `scene` along the ray from `o` in the direction `d`.
pub fn nearest_hit(scene: &Scene, o: DVec3, d: DVec3) -> Option<DVec3> {
    let inv_d = d.recip();
    let mut boxes: Vec<(f64, usize)> = scene
        .objects
        .iter()
        .enumerate()
        .filter_map(|(i, ob)| box_entry(o, inv_d, ob.bounds.min, ob.bounds.max).map(|t| (t, i)))
        .collect();
    boxes.sort_unstable_by(|a, b| a.0.total_cmp(&b.0));
    let vertex = |i: u32| DVec3::from(scene.vertices[i as usize].position.map(f64::from));
    let mut best = f64::INFINITY;
    for (entry, i) in boxes {
        if entry > best {
            break;
        }
        for t in scene.indices[scene.objects[i].index_range()].chunks_exact(3) {
            if let Some(hit) = triangle_hit(o, d, [vertex(t[0]), vertex(t[1]), vertex(t[2])]) {
                best = best.min(hit);
            }
        }
    }
    best.is_finite().then(|| o + d * best)
}

/// The unit directions from `cam`'s eye through the pixel centres of a `w x h` image, row by
/// row from the top.
pub fn pixel_rays(cam: &Camera, (w, h): (u32, u32)) -> impl Iterator<Item = DVec3> + '_ {
    (0..h).flat_map(move |j| {
        (0..w).map(move |i| {
            let x = 2.0 * (f64::from(i) + 0.5) / f64::from(w) - 1.0;
            let y = 1.0 - 2.0 * (f64::from(j) + 0.5) / f64::from(h);
            (cam.point_at(x, y, 1.0) - cam.position).normalize()
        })
    })
}

/// The surface points the pixel centres of a `w x h` image from `cam` see.
pub fn visible_points(scene: &Scene, cam: &Camera, size: (u32, u32)) -> Vec<DVec3> {
    pixel_rays(cam, size)
        .filter_map(|d| nearest_hit(scene, cam.position, d))
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scene::SceneKind;
    use crate::scene::raycast::Raycaster;

    /// The same pixels as the BVH ray caster's (obvhs, f32) on the city and the forest from
    /// their cameras: the same hits within a millimetre, but on a few pixels where a ray grazes
    /// an edge (f32 against f64). Every pixel casts its ray, and most of them meet the scene
    /// (its ground fills the lower half of the view), so that a loop casting no ray, or rays that
    /// miss everything on both sides alike, fails.
    #[test]
    fn the_pixels_are_the_bvh_ray_casters() {
        for kind in [SceneKind::City, SceneKind::Forest] {
            let scene = Scene::build(kind, 0);
            let rc = Raycaster::new(&scene);
            let cam = scene.camera.camera(4.0 / 3.0, 720.0);
            let size = (80, 60);
            let (mut same, mut all, mut hits) = (0, 0, 0);
            for dir in pixel_rays(&cam, size) {
                let a = nearest_hit(&scene, cam.position, dir);
                let b = rc.primary(cam.position, dir).map(|hit| hit.position);
                all += 1;
                hits += usize::from(b.is_some());
                same += usize::from(match (a, b) {
                    (Some(a), Some(b)) => (a - b).length() <= 1e-3,
                    (None, None) => true,
                    _ => false,
                });
            }
            assert_eq!(
                u32::try_from(all),
                Ok(size.0 * size.1),
                "{kind:?}: rays cast"
            );
            assert!(
                hits * 2 >= all,
                "{kind:?}: {hits} of {all} rays hit the scene"
            );
            assert!(same * 1000 >= all * 995, "{kind:?}: {same} of {all}");
            assert_eq!(visible_points(&scene, &cam, size).len(), hits, "{kind:?}");
        }
    }
}
