//! Culling on the CPU, before any pass is encoded: which casters each subdivision draws (its
//! light-space region against each caster's light-plane footprint, see
//! [`ShadowPlan::may_cast_into`]) and which objects the camera sees (their boxes against the
//! view frustum's planes). Pure: no GPU, so it is tested on its own.

use glam::{DVec2, DVec3};

use crate::math::geometry::frustum;
use crate::math::plan::output::CasterFootprint;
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
        Self::with_casters(plan, subdivisions, (objects, objects), camera)
    }

    /// [`Self::new`] with the casters culled from `casters` (the scene's clusters, for a paged
    /// frame that pulls them, [`crate::scene::clusters`]) and the visible objects from
    /// `objects`.
    pub fn with_casters(
        plan: &ShadowPlan,
        subdivisions: usize,
        (casters, objects): (&[Object], &[Object]),
        camera: &Camera,
    ) -> Self {
        // Each caster's footprint is projected once, then tested against the subdivisions
        // whose regions' boxes its box overlaps.
        let footprints: Vec<_> = casters
            .iter()
            .map(|o| plan.caster_footprint(&o.bounds))
            .collect();
        Self {
            casters: casters_of(plan, subdivisions, &footprints),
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

/// For each of the first `n` subdivisions of `plan`, the casters whose `footprints` may cast
/// into it ([`ShadowPlan::may_cast_footprint_into`]), ascending: the pairs that test passes,
/// but tested only where the footprint's box and the region's box overlap (two convex polygons
/// whose boxes are apart do not overlap; the exact test, which tries the polygons' edge
/// normals only, can pass a degenerate pair, a zero-area region beside a point footprint, that
/// the boxes rightly keep apart). A paged plan has thousands of small regions
/// (4k pages x 636 casters on the forest took 35 to 47 ms a frame tested pair by pair): the
/// casters' boxes are binned in a grid over the regions' boxes (about one cell per region,
/// at most 64 x 64), and each region takes the casters of the cells its box covers. A box
/// that is not finite is tested against everything.
fn casters_of(plan: &ShadowPlan, n: usize, footprints: &[CasterFootprint]) -> Vec<Vec<usize>> {
    let exact = |i: usize, j: usize| plan.may_cast_footprint_into(i, &footprints[j]);
    if n * footprints.len() <= 4096 {
        return (0..n)
            .map(|i| (0..footprints.len()).filter(|&j| exact(i, j)).collect())
            .collect();
    }
    let regions: Vec<Option<Box2>> = (0..n)
        .map(|i| Box2::of(&plan.subdivisions[i].ls_region))
        .collect();
    let casters: Vec<Option<Box2>> = footprints.iter().map(|f| Box2::of(&f.hull)).collect();
    let grid = Grid::over(regions.iter().flatten(), n);
    // Cell lists of casters, and the casters whose box is not finite (in every list).
    // The cells' lists in one buffer (cell c's in `list[start[c]..start[c + 1]]`): counted,
    // then filled, without a vector per cell each frame.
    let mut start = vec![0u32; grid.cells() + 1];
    for b in casters.iter().flatten() {
        grid.for_cells(b, |c| start[c + 1] += 1);
    }
    for c in 1..start.len() {
        start[c] += start[c - 1];
    }
    let mut fill = start.clone();
    let mut list = vec![0u32; start[grid.cells()] as usize];
    let mut everywhere = Vec::new();
    for (j, b) in casters.iter().enumerate() {
        match b {
            Some(b) => grid.for_cells(b, |c| {
                list[fill[c] as usize] = j as u32;
                fill[c] += 1;
            }),
            None => everywhere.push(j as u32),
        }
    }
    let cell = |c: usize| &list[start[c] as usize..start[c + 1] as usize];
    let mut seen = vec![usize::MAX; footprints.len()];
    (0..n)
        .map(|i| {
            let mut out: Vec<usize> = match &regions[i] {
                None => (0..footprints.len()).filter(|&j| exact(i, j)).collect(),
                Some(r) => {
                    let mut out = Vec::new();
                    let mut take = |j: u32| {
                        let j = j as usize;
                        if seen[j] != i {
                            seen[j] = i;
                            if casters[j].is_none_or(|b| b.overlaps(r)) && exact(i, j) {
                                out.push(j);
                            }
                        }
                    };
                    grid.for_cells(r, |c| cell(c).iter().for_each(|&j| take(j)));
                    everywhere.iter().for_each(|&j| take(j));
                    out
                }
            };
            out.sort_unstable();
            out
        })
        .collect()
}

/// An axis-aligned box of the light plane.
#[derive(Clone, Copy, Debug)]
struct Box2 {
    lo: DVec2,
    hi: DVec2,
}

impl Box2 {
    /// The box of `points`; `None` where there are none or one is not finite.
    fn of(points: &[DVec2]) -> Option<Box2> {
        let first = *points.first()?;
        let b = points.iter().fold(
            Box2 {
                lo: first,
                hi: first,
            },
            |b, p| Box2 {
                lo: b.lo.min(*p),
                hi: b.hi.max(*p),
            },
        );
        (b.lo.is_finite() && b.hi.is_finite()).then_some(b)
    }

    fn overlaps(&self, o: &Box2) -> bool {
        self.lo.x <= o.hi.x && o.lo.x <= self.hi.x && self.lo.y <= o.hi.y && o.lo.y <= self.hi.y
    }
}

/// A uniform grid of cells over a box of the light plane.
struct Grid {
    lo: DVec2,
    /// Cells per unit along each axis.
    scale: DVec2,
    side: [usize; 2],
}

impl Grid {
    /// About one cell per box (at most 64 per side) over the box of `boxes`.
    fn over<'a>(boxes: impl Iterator<Item = &'a Box2>, count: usize) -> Grid {
        let all = boxes.fold(None, |acc: Option<Box2>, b| {
            Some(acc.map_or(*b, |a| Box2 {
                lo: a.lo.min(b.lo),
                hi: a.hi.max(b.hi),
            }))
        });
        let side = ((count as f64).sqrt().ceil() as usize).clamp(1, 64);
        let (lo, extent) = all.map_or((DVec2::ZERO, DVec2::ZERO), |a| (a.lo, a.hi - a.lo));
        // A flat extent is one cell along that axis.
        let scale = DVec2::new(
            if extent.x > 0.0 {
                side as f64 / extent.x
            } else {
                0.0
            },
            if extent.y > 0.0 {
                side as f64 / extent.y
            } else {
                0.0
            },
        );
        Grid {
            lo,
            scale,
            side: [
                if extent.x > 0.0 { side } else { 1 },
                if extent.y > 0.0 { side } else { 1 },
            ],
        }
    }

    fn cells(&self) -> usize {
        self.side[0] * self.side[1]
    }

    /// Calls `f` with each cell `b` covers (clamped to the grid: the grid holds every region,
    /// so a caster's part outside it overlaps none).
    fn for_cells(&self, b: &Box2, mut f: impl FnMut(usize)) {
        let cell = |v: f64, axis: usize| {
            let s = (v - self.lo[axis]) * self.scale[axis];
            (s.floor().max(0.0) as usize).min(self.side[axis] - 1)
        };
        let (x0, x1) = (cell(b.lo.x, 0), cell(b.hi.x, 0));
        let (y0, y1) = (cell(b.lo.y, 1), cell(b.hi.y, 1));
        for y in y0..=y1 {
            for x in x0..=x1 {
                f(y * self.side[0] + x);
            }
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

    /// A camera looking down a street of receivers 130 long, and a light from above.
    fn street() -> (Camera, Light, Aabb) {
        let cam = Camera::look_at(
            DVec3::new(0.0, 5.0, 0.0),
            DVec3::new(0.0, 0.0, -20.0),
            DVec3::Y,
        );
        let light = Light {
            direction: DVec3::new(0.3, -1.0, -0.2).normalize(),
        };
        let bounds = Aabb::new(DVec3::new(-60.0, 0.0, -120.0), DVec3::new(60.0, 10.0, 10.0));
        (cam, light, bounds)
    }

    /// The binned culling against the pair-by-pair test it stands for: the same casters for
    /// every region, on a plan of 3000 small regions (pages of a subdivision, some sliver-thin,
    /// some empty or not finite) and 400 casters of every size, one as large as the scene, and four
    /// footprints that are not finite.
    #[test]
    fn binned_culling_finds_the_casters_testing_every_pair_finds() {
        let (cam, light, bounds) = street();
        let mut plan =
            build_plan(&cam, &light, Some(&bounds), &MethodSettings::default()).expect("plan");
        let mut seed = 11u64;
        let mut rnd = move || {
            seed = seed
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            (seed >> 11) as f64 / (1u64 << 53) as f64
        };
        // The regions: small quads over the receivers' light-plane box.
        let ls: Vec<DVec2> = plan
            .subdivisions
            .iter()
            .flat_map(|s| s.ls_region.clone())
            .collect();
        let (lo, hi) = ls
            .iter()
            .fold((ls[0], ls[0]), |(a, b), p| (a.min(*p), b.max(*p)));
        let template = plan.subdivisions[0].clone();
        plan.subdivisions = (0..3000)
            .map(|k| {
                let c = lo + (hi - lo) * DVec2::new(rnd(), rnd());
                let d = (hi - lo) * DVec2::new(rnd(), rnd()) * if k % 7 == 0 { 0.2 } else { 0.02 };
                let d = if k % 11 == 0 {
                    DVec2::new(d.x, 1e-9)
                } else {
                    d
                };
                let region = match k % 97 {
                    0 => Vec::new(),
                    1 => vec![DVec2::NAN, c, c + d],
                    _ => vec![c, c + DVec2::new(d.x, 0.0), c + d, c + DVec2::new(0.0, d.y)],
                };
                crate::math::plan::output::Subdivision {
                    ls_region: region,
                    ..template.clone()
                }
            })
            .collect();
        let objects: Vec<Object> = (0..400)
            .map(|k| {
                // One as large as the scene, one unbounded (its footprint not finite).
                let size = if k == 0 {
                    200.0
                } else {
                    0.5 + 8.0 * rnd() * rnd()
                };
                let c = DVec3::new(-60.0 + 120.0 * rnd(), 10.0 * rnd(), -120.0 + 130.0 * rnd());
                let lo = c - DVec3::splat(size / 2.0);
                object(lo, c + DVec3::splat(size / 2.0))
            })
            .collect();
        let mut footprints: Vec<_> = objects
            .iter()
            .map(|o| plan.caster_footprint(&o.bounds))
            .collect();
        // Footprints that are not finite, over the middle of the regions' box.
        let (m, inf) = ((lo + hi) / 2.0, f64::INFINITY);
        for hull in [
            vec![DVec2::new(-inf, m.y), DVec2::new(inf, m.y), m + DVec2::Y],
            vec![m, m + DVec2::X, DVec2::new(m.x, inf)],
            vec![m, m + DVec2::X, DVec2::splat(inf)],
            vec![m, m + DVec2::X, DVec2::new(m.x, f64::NAN)],
        ] {
            footprints.push(CasterFootprint { hull, w_lo: 0.0 });
        }
        let n = plan.subdivisions.len();
        let binned = casters_of(&plan, n, &footprints);
        let mut pairs = 0;
        for (i, got) in binned.iter().enumerate() {
            let want: Vec<usize> = (0..footprints.len())
                .filter(|&j| plan.may_cast_footprint_into(i, &footprints[j]))
                .collect();
            assert_eq!(
                got, &want,
                "region {i}: {:?}",
                plan.subdivisions[i].ls_region
            );
            pairs += want.len();
        }
        // The unbounded caster (an edge of its footprint not a number) passes the exact test
        // somewhere: the binning must not drop it.
        // Three of the footprints that are not finite pass the exact test somewhere: the
        // binning must not drop them.
        let cast = |j: usize| binned.iter().filter(|l| l.contains(&j)).count();
        assert!(
            (400..403).all(|j| cast(j) > 0),
            "{:?}",
            (400..404).map(cast).collect::<Vec<_>>()
        );
        // Enough pairs on both sides for the comparison to mean something.
        assert!(
            pairs > 3000 && pairs < n * objects.len() / 4,
            "{pairs} pairs"
        );
    }

    #[test]
    fn casters_are_drawn_where_they_can_shadow_and_overdraw_counts_repeats() {
        let (cam, light, bounds) = street();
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
