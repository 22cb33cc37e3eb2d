//! Shadow clusters: the scene's objects cut into runs of a few triangles, for the paged shadow
//! pass drawn batched (`crate::render`), which culls them to its pages one by one.
//!
//! A paged plan has thousands of pages of a few hundred texels each, and an object culled to a
//! page is drawn into it whole: on the forest at 5 degrees SSM's paged default drew 3.2M
//! triangles a frame for a scene of 48k (the ground's objects of thousands of triangles cross
//! every page). Cut into clusters of 16 triangles, whose bounds are their own, its pages take
//! 0.40M (a CPU count on the quick sweep's plan; the city's 0.32M fall to 0.15M, its objects
//! are small already), in 0.8k instanced draws instead of 0.2k: lavapipe's shadow pass about
//! halves on the forest, 10% to 25% less on the city. The generators and the importer emit
//! triangles in spatial order (rows of a grid, rings of a lathe), so a run of them is compact.

use super::{Object, Scene};

/// The fewest triangles a cluster holds at most: larger scenes' clusters are a whole number of
/// these.
pub const CLUSTER_UNIT: u32 = 16;

/// About the most clusters a scene is cut into: a larger scene's clusters are larger (a whole
/// number of [`CLUSTER_UNIT`]s), so that culling them costs about as much as this many.
pub const MOST_CLUSTERS: u32 = 4096;

/// The most triangles a cluster of `scene` holds: [`CLUSTER_UNIT`], or for a scene of more
/// than [`MOST_CLUSTERS`] of them, its triangles over that, rounded up to a whole unit.
pub fn cluster_triangles(scene: &Scene) -> u32 {
    let tris = u32::try_from(scene.indices.len() / 3).unwrap_or(u32::MAX);
    tris.div_ceil(MOST_CLUSTERS)
        .div_ceil(CLUSTER_UNIT)
        .max(1)
        .saturating_mul(CLUSTER_UNIT)
}

/// `scene`'s objects cut into consecutive runs of at most [`cluster_triangles`] triangles, in
/// order, each with the exact bounds of its own vertices and its object's masking.
pub fn shadow_clusters(scene: &Scene) -> Vec<Object> {
    let step = 3 * cluster_triangles(scene) as usize;
    let mut out = Vec::with_capacity(scene.objects.len());
    for o in &scene.objects {
        let range = o.index_range();
        for start in range.clone().step_by(step) {
            let end = (start + step).min(range.end);
            let Some(indices) = scene.indices.get(start..end) else {
                continue;
            };
            if let Some(bounds) = super::types::vertex_bounds_of(&scene.vertices, indices) {
                out.push(Object {
                    first_index: start as u32,
                    index_count: (end - start) as u32,
                    bounds,
                    masked: o.masked,
                });
            }
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scene::SceneKind;

    /// The clusters cover every object's triangles once, in order, each run within its
    /// object, at most the cluster size; each cluster's box holds its vertices and touches
    /// them on all six sides (its own bounds, not its object's).
    #[test]
    fn clusters_cut_each_object_into_runs_with_their_own_bounds() {
        for kind in [SceneKind::City, SceneKind::Forest] {
            let scene = Scene::build(kind, 0);
            let c = cluster_triangles(&scene);
            assert_eq!(
                c, CLUSTER_UNIT,
                "{kind:?}: a small scene's clusters are one unit"
            );
            let clusters = shadow_clusters(&scene);
            assert!(clusters.len() > scene.objects.len(), "{kind:?}: cut");
            let mut next = 0;
            let mut tighter = 0;
            for k in &clusters {
                assert_eq!(k.first_index, next, "{kind:?}: in order, no gap");
                assert!(k.index_count > 0 && k.index_count <= 3 * c);
                next = k.first_index + k.index_count;
                let o = scene
                    .objects
                    .iter()
                    .find(|o| o.index_range().contains(&(k.first_index as usize)))
                    .expect("in an object");
                assert!(next as usize <= o.index_range().end, "within its object");
                assert_eq!(k.masked, o.masked);
                let pts: Vec<glam::DVec3> = scene.indices[k.index_range()]
                    .iter()
                    .map(|&i| glam::Vec3::from(scene.vertices[i as usize].position).as_dvec3())
                    .collect();
                for axis in 0..3 {
                    let lo = pts.iter().map(|p| p[axis]).fold(f64::INFINITY, f64::min);
                    let hi = pts
                        .iter()
                        .map(|p| p[axis])
                        .fold(f64::NEG_INFINITY, f64::max);
                    assert_eq!((k.bounds.min[axis], k.bounds.max[axis]), (lo, hi));
                }
                if k.bounds.diagonal() < o.bounds.diagonal() * 0.5 {
                    tighter += 1;
                }
            }
            assert_eq!(
                next as usize,
                scene.indices.len(),
                "{kind:?}: every triangle"
            );
            assert!(
                tighter > 0,
                "{kind:?}: some clusters far smaller than their objects"
            );
        }
    }

    #[test]
    fn a_large_scene_has_larger_clusters_a_whole_number_of_units() {
        let mut scene = Scene::build(SceneKind::Boxes, 0);
        let tris = MOST_CLUSTERS as usize * CLUSTER_UNIT as usize * 5 / 2;
        scene.indices = vec![0; 3 * tris];
        let c = cluster_triangles(&scene);
        assert_eq!(c % CLUSTER_UNIT, 0);
        assert_eq!(
            c,
            3 * CLUSTER_UNIT,
            "2.5 units a cluster at the most clusters, rounded up"
        );
        assert!(tris.div_ceil(c as usize) <= MOST_CLUSTERS as usize);
    }
}
