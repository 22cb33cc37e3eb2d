//! Culling on the CPU, before any pass is encoded: which casters each subdivision draws (its
//! light-space region against each caster's light-plane footprint, see
//! [`ShadowPlan::may_cast_into`]) and which objects the camera sees (their boxes against the
//! view frustum's planes). Pure: no GPU, so it is tested on its own.

use glam::DVec3;

use crate::math::geometry::frustum;
use crate::math::{Camera, ShadowPlan};
use crate::scene::Object;

/// What a frame draws.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Culled {
    /// Per subdivision, the objects drawn into its rectangle.
    pub casters: Vec<Vec<usize>>,
    /// The objects the main pass draws.
    pub visible: Vec<usize>,
}

impl Culled {
    /// Culls `objects` for the first `subdivisions` subdivisions of `plan` and for `camera`.
    pub fn new(
        plan: &ShadowPlan,
        subdivisions: usize,
        objects: &[Object],
        camera: &Camera,
    ) -> Self {
        // Each caster's footprint is projected once, then tested against every subdivision.
        let footprints: Vec<_> = objects
            .iter()
            .map(|o| plan.caster_footprint(&o.bounds))
            .collect();
        let casters = (0..subdivisions)
            .map(|i| {
                (0..footprints.len())
                    .filter(|&j| plan.may_cast_footprint_into(i, &footprints[j]))
                    .collect()
            })
            .collect();
        Self {
            casters,
            visible: in_frustum(camera, objects),
        }
    }

    /// Distinct objects drawn into the atlas.
    pub fn shadow_objects(&self) -> u32 {
        let mut drawn: Vec<usize> = self.casters.iter().flatten().copied().collect();
        drawn.sort_unstable();
        drawn.dedup();
        drawn.len() as u32
    }

    /// Object renderings into the atlas over distinct objects drawn (the paper's overdraw
    /// factor; 0 when nothing is drawn).
    pub fn overdraw(&self) -> f64 {
        let distinct = self.shadow_objects();
        let renderings: usize = self.casters.iter().map(Vec::len).sum();
        if distinct > 0 {
            renderings as f64 / f64::from(distinct)
        } else {
            0.0
        }
    }
}

/// The index ranges that draw the objects of `list` (ascending): each run of objects that lie
/// next to each other in the index buffer (a generator's clusters of one part, a glTF mesh's
/// chunks) is one draw, so the draw calls of a pass grow with the runs culling leaves, not with
/// the objects. The triangles and their order are those of one draw per object.
pub fn draw_ranges(objects: &[Object], list: &[usize]) -> Vec<std::ops::Range<u32>> {
    draw_runs(objects, list).into_iter().map(|r| r.0).collect()
}

/// [`draw_ranges`], each with whether its objects are alpha-masked ([`Object::masked`]): a run
/// is split where that changes, since masked casters are drawn with their own pipeline.
pub fn draw_runs(objects: &[Object], list: &[usize]) -> Vec<(std::ops::Range<u32>, bool)> {
    let mut runs: Vec<(std::ops::Range<u32>, bool)> = Vec::new();
    for o in list.iter().filter_map(|&j| objects.get(j)) {
        let (start, end) = (o.first_index, o.first_index + o.index_count);
        match runs.last_mut() {
            Some((last, masked)) if last.end == start && *masked == o.masked => last.end = end,
            _ => runs.push((start..end, o.masked)),
        }
    }
    runs
}

/// The objects whose boxes are not entirely outside one of the camera frustum's planes.
pub fn in_frustum(camera: &Camera, objects: &[Object]) -> Vec<usize> {
    let planes = frustum::frustum_planes(camera, camera.near, camera.far);
    objects
        .iter()
        .enumerate()
        .filter(|(_, o)| {
            planes.iter().all(|(n, d)| {
                // The box corner farthest along the plane normal.
                let b = &o.bounds;
                let p = DVec3::new(
                    if n.x >= 0.0 { b.max.x } else { b.min.x },
                    if n.y >= 0.0 { b.max.y } else { b.min.y },
                    if n.z >= 0.0 { b.max.z } else { b.min.z },
                );
                n.dot(p) + d >= 0.0
            })
        })
        .map(|(j, _)| j)
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::math::{Aabb, Light, Method, MethodSettings, build_plan};

    #[test]
    fn adjacent_objects_are_drawn_in_one_range() {
        let at = |first_index: u32, index_count: u32| Object {
            first_index,
            index_count,
            bounds: Aabb::new(DVec3::ZERO, DVec3::ONE),
            masked: false,
        };
        // 0..6, 6..9, 9..21 adjacent; 30..33 after a gap (a skipped part of the buffer).
        let objects = [at(0, 6), at(6, 3), at(9, 12), at(30, 3), at(33, 6)];
        assert_eq!(draw_ranges(&objects, &[0, 1, 2, 3, 4]), vec![0..21, 30..39]);
        // Culling object 1 splits the run; the triangles are exactly the kept objects'.
        assert_eq!(draw_ranges(&objects, &[0, 2, 4]), vec![0..6, 9..21, 33..39]);
        assert!(draw_ranges(&objects, &[]).is_empty());
        // An index past the objects is ignored, not a panic.
        assert_eq!(draw_ranges(&objects, &[3, 9]), vec![30..33]);
        // A masked object between opaque ones is a run of its own.
        let mut objects = objects;
        objects[1].masked = true;
        assert_eq!(
            draw_runs(&objects, &[0, 1, 2]),
            vec![(0..6, false), (6..9, true), (9..21, false)]
        );
    }

    fn object(min: DVec3, max: DVec3) -> Object {
        Object {
            first_index: 0,
            index_count: 3,
            bounds: Aabb::new(min, max),
            masked: false,
        }
    }

    #[test]
    fn the_camera_sees_what_is_in_front_and_not_what_is_behind() {
        let cam = Camera::look_at(DVec3::ZERO, DVec3::NEG_Z, DVec3::Y);
        let objects = [
            object(DVec3::new(-1.0, -1.0, -11.0), DVec3::new(1.0, 1.0, -9.0)),
            object(DVec3::new(-1.0, -1.0, 9.0), DVec3::new(1.0, 1.0, 11.0)),
            // Far to the side at depth 10: outside a 60 degree frustum.
            object(DVec3::new(50.0, -1.0, -11.0), DVec3::new(52.0, 1.0, -9.0)),
            // Straddling the left plane: kept.
            object(DVec3::new(-8.0, -1.0, -11.0), DVec3::new(-6.0, 1.0, -9.0)),
            // Beyond far (100).
            object(DVec3::new(-1.0, -1.0, -300.0), DVec3::new(1.0, 1.0, -200.0)),
        ];
        assert_eq!(in_frustum(&cam, &objects), vec![0, 3]);
    }

    #[test]
    fn casters_are_drawn_where_they_can_shadow_and_overdraw_counts_repeats() {
        let cam = Camera::look_at(
            DVec3::new(0.0, 5.0, 0.0),
            DVec3::new(0.0, 0.0, -20.0),
            DVec3::Y,
        );
        let light = Light {
            direction: DVec3::new(0.3, -1.0, -0.2).normalize(),
        };
        let bounds = Aabb::new(DVec3::new(-60.0, 0.0, -120.0), DVec3::new(60.0, 10.0, 10.0));
        let settings = MethodSettings {
            method: Method::Cascades,
            k: 3,
            adaptive: false,
            ..Default::default()
        };
        let plan = build_plan(&cam, &light, Some(&bounds), &settings).expect("plan");
        let n = plan.subdivisions.len();
        assert_eq!(n, 3);
        let objects = [
            // A long wall along the view: in every cascade.
            object(DVec3::new(-1.0, 0.0, -100.0), DVec3::new(1.0, 3.0, -1.0)),
            // Far behind the camera and off to the side: shadows no receiver.
            object(DVec3::new(-60.0, 0.0, 5.0), DVec3::new(-55.0, 1.0, 10.0)),
        ];
        let c = Culled::new(&plan, n, &objects, &cam);
        assert_eq!(c.casters.len(), 3);
        assert!(c.casters.iter().all(|l| l == &vec![0]), "{:?}", c.casters);
        assert_eq!(c.shadow_objects(), 1);
        assert!((c.overdraw() - 3.0).abs() < 1e-12);
        assert_eq!(Culled::default().overdraw(), 0.0);
    }
}
