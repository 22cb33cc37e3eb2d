//! The paged cases in motion: SSM's paged default along the scene's camera path, a frame's CPU
//! work as the demo does it while the camera moves (`src/app/paging.rs`), replayed from inputs
//! made once on the CPU.
//!
//! Frame `f` of the demo plans from the pixels of frame `f - 1` (their pieces, widened for the
//! motion) and draws the plan frame `f - 1` made, paged from that frame's marks (dilated: the
//! camera moved since). So a replayed frame takes the frame before's samples, widens them
//! ([`crate::math::build::samples::for_camera_ahead`]), plans from the last frame's choice, and
//! pages the frame before's plan from its marks ([`crate::math::pages::paged_from_marks`]).
//! The inputs are made by running the path once from its first frame: each frame's pixels are
//! ray cast at the quick sweep's 256 x 192, reduced to boxes against the plan of their own frame
//! and marked for it on the CPU ([`crate::math::pages::marks::cpu_marks`]), as the GPU's
//! reduction and marking pass do. A replay runs the frames forward and back again, so that
//! each frame follows a neighbour (no jump back to the path's start for the choice to see).

use crate::math::build::samples::{Samples, boxes_from_points, for_camera_ahead};
use crate::math::pages::PageMemory;
use crate::math::plan::pages::PageNeeds;
use crate::math::{
    Aabb, Camera, ChoiceMemory, Light, Method, MethodSettings, PlanError, ShadowPlan,
    build_plan_samples_next,
};
use crate::scene::{PATH_T_PER_FRAME, Scene, SceneKind};

/// One frame's inputs (see the module docs).
struct Frame {
    camera: Camera,
    /// The frame before's camera and the pieces of its pixels (against its own plan).
    before: Camera,
    samples: Samples,
    /// The frame before's plan and its marks: what this frame pages and draws.
    marked: ShadowPlan,
    marks: PageNeeds,
    /// This frame's pixels marked against the frame before's plan: what they need of the plan
    /// drawn (which the marks of the frame before must hold for them to get their pages).
    #[cfg(test)]
    now: PageNeeds,
}

/// SSM's paged default along a scene's camera path, with the light at an angle to the view.
pub struct MovingCase {
    /// `ssm paged/scene angle`.
    pub name: String,
    light: Light,
    bounds: Aabb,
    settings: MethodSettings,
    frames: Vec<Frame>,
}

impl MovingCase {
    /// How many frames a replay visits before it repeats (forward, then back).
    pub fn cycle(&self) -> usize {
        cycle_of(self.frames.len())
    }

    /// Replayed frame `at` (any number: the replay's frames forward, then back, repeated): the
    /// plan it makes ([`Self::plan_at`]) and the frame before's plan paged ([`Self::pages_at`]).
    pub fn frame(
        &self,
        at: usize,
        memory: &mut ChoiceMemory,
        pages: &mut PageMemory,
    ) -> Result<(ShadowPlan, ShadowPlan), PlanError> {
        Ok((self.plan_at(at, memory)?, self.pages_at(at, pages)))
    }

    /// Replayed frame `at`'s plan, from `memory`'s choice (updated).
    pub fn plan_at(&self, at: usize, memory: &mut ChoiceMemory) -> Result<ShadowPlan, PlanError> {
        self.plan(self.replayed(at), memory)
    }

    /// Replayed frame `at`'s drawn plan: the frame before's, paged from its marks, searched from
    /// `pages`' common error (updated).
    pub fn pages_at(&self, at: usize, pages: &mut PageMemory) -> ShadowPlan {
        let f = self.replayed(at);
        crate::math::pages::paged_from_marks(&f.marked, &f.marks, true, pages)
    }

    fn replayed(&self, at: usize) -> &Frame {
        &self.frames[replay_index(at, self.frames.len())]
    }

    /// A frame's plan from the frame before's samples, widened for the motion.
    fn plan(&self, f: &Frame, memory: &mut ChoiceMemory) -> Result<ShadowPlan, PlanError> {
        let widened = for_camera_ahead(&f.samples, &f.before, &f.camera)
            .map_or_else(|| f.samples.clone(), |(s, _)| s);
        self.planned(&f.camera, &widened, memory)
    }

    /// The plan from `camera` fitted to `samples`, from `memory`'s choice, keeping its fallback
    /// map as a paged plan does.
    fn planned(
        &self,
        camera: &Camera,
        samples: &Samples,
        memory: &mut ChoiceMemory,
    ) -> Result<ShadowPlan, PlanError> {
        build_plan_samples_next(
            camera,
            &self.light,
            Some(&self.bounds),
            samples,
            &self.settings,
            true,
            memory,
        )
    }
}

/// The frames a replay of `n` frames visits before it repeats: `0..n` forward, then back to 1.
fn cycle_of(n: usize) -> usize {
    (2 * n).saturating_sub(2).max(1)
}

/// The frame a replay of `n` frames visits at step `at`.
fn replay_index(at: usize, n: usize) -> usize {
    let i = at % cycle_of(n);
    if i < n { i } else { 2 * n - 2 - i }
}

/// SSM's paged default on city and forest, the light 5, 45 and 90 degrees off the view, along
/// `frames + 1` frames of each scene's camera path (the first only makes the second's inputs).
pub fn moving_cases(frames: usize) -> Vec<MovingCase> {
    let size = (256, 192);
    let settings = MethodSettings {
        pages: true,
        ..MethodSettings::default_for(Method::Ssm)
    };
    let mut out = Vec::new();
    for kind in [SceneKind::City, SceneKind::Forest] {
        let scene = Scene::build(kind, 0);
        let cameras: Vec<Camera> = (0..=frames)
            .map(|f| {
                let pose = scene.path.sample(f as f64 * PATH_T_PER_FRAME);
                pose.camera(4.0 / 3.0, f64::from(size.1))
            })
            .collect();
        let points: Vec<Vec<glam::DVec3>> = cameras
            .iter()
            .map(|c| crate::scene::visible::visible_points(&scene, c, size))
            .collect();
        for angle in [5.0f64, 45.0, 90.0] {
            let azimuth = scene.light_azimuth_deg.to_radians();
            let light = Light::from_view_angle(&cameras[0], angle.to_radians(), azimuth);
            let name = format!("ssm paged/{} {angle}", kind.name());
            let case = MovingCase {
                name,
                light,
                bounds: scene.bounds,
                settings,
                frames: Vec::new(),
            };
            out.extend(case.made(&scene, &cameras, &points));
        }
    }
    out
}

impl MovingCase {
    /// This case with its frames made along `cameras` of `scene` from their pixels' surface
    /// points (see the module docs); `None` where a plan fails.
    fn made(
        mut self,
        scene: &Scene,
        cameras: &[Camera],
        points: &[Vec<glam::DVec3>],
    ) -> Option<MovingCase> {
        // The first frame's plan fitted to its own pixels, as `PagedCase` plans.
        let first = super::Case::of_pixels(
            self.name.clone(),
            scene,
            (cameras[0], self.light),
            &points[0],
            self.settings,
        )?;
        let mut memory = ChoiceMemory::default();
        let mut plan = self
            .planned(&cameras[0], &first.samples, &mut memory)
            .ok()?;
        for f in 1..cameras.len() {
            let (before, cam) = (cameras[f - 1], cameras[f]);
            let boxes = boxes_from_points(&plan, before.position, before.forward, &points[f - 1]);
            let frame = Frame {
                camera: cam,
                before,
                samples: Samples::from_boxes(&plan, &boxes),
                marks: crate::math::pages::marks::cpu_marks(&plan, &before, &points[f - 1]),
                #[cfg(test)]
                now: crate::math::pages::marks::cpu_marks(&plan, &cam, &points[f]),
                marked: plan,
            };
            plan = self.plan(&frame, &mut memory).ok()?;
            self.frames.push(frame);
        }
        (!self.frames.is_empty()).then_some(self)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The share of the cells that the pixels marked `now` lie in that the marks `held` give no
    /// page holding them (their tile unmarked in `held`, or outside its span): those pixels take a
    /// neighbouring tile's page within half a texel, else the coarse page. Counted on the spans (a
    /// tile's cells between the lowest and highest marked column and row), each tile's by its
    /// cells.
    fn missed(held: &PageNeeds, now: &PageNeeds) -> f64 {
        let (mut out, mut all) = (0u64, 0u64);
        for at in 0..now.need.len() {
            let n = now.need[at];
            if !(n[0] > 0.0 && n[1] > 0.0) {
                continue;
            }
            let s = now.span(at);
            let cells = u64::from(s[2] - s[0] + 1) * u64::from(s[3] - s[1] + 1);
            all += cells;
            let h = held.need.get(at).copied().unwrap_or([0.0; 2]);
            if !(h[0] > 0.0 && h[1] > 0.0) {
                out += cells;
                continue;
            }
            let k = held.span(at);
            let inside = |lo: u32, hi: u32, klo: u32, khi: u32| {
                u64::from(hi.min(khi).saturating_sub(lo.max(klo)) + 1)
                    * u64::from(hi.min(khi) >= lo.max(klo))
            };
            out += cells - inside(s[0], s[2], k[0], k[2]) * inside(s[1], s[3], k[1], k[3]);
        }
        if all == 0 {
            0.0
        } else {
            out as f64 / all as f64
        }
    }

    /// A replay steps to a neighbouring frame every time (forward to the last, back to the
    /// first, and so on), visiting every frame: no jump back to the start that the choice would
    /// take for a new scene.
    #[test]
    fn a_replay_steps_between_neighbours() {
        for n in [1usize, 2, 3, 12] {
            let seen: Vec<usize> = (0..3 * cycle_of(n)).map(|at| replay_index(at, n)).collect();
            assert!(seen.iter().all(|&i| i < n), "{n}: {seen:?}");
            for w in seen.windows(2) {
                assert!(w[0].abs_diff(w[1]) == usize::from(n > 1), "{n}: {seen:?}");
            }
            for i in 0..n {
                assert!(seen.contains(&i), "{n}: frame {i} never visited: {seen:?}");
            }
        }
    }

    /// Every case is made (the plans of both scenes at every angle), each frame pages the plan
    /// its marks were made for (a need per tile of each of its subdivisions), and a replayed
    /// frame plans and pages.
    #[test]
    fn the_moving_cases_page_the_plans_they_marked() {
        let cases = moving_cases(2);
        assert_eq!(cases.len(), 2 * 3);
        for case in &cases {
            assert_eq!(case.frames.len(), 2, "{}", case.name);
            for f in &case.frames {
                let g = f.marks.grid as usize;
                assert_eq!(
                    f.marks.need.len(),
                    f.marked.subdivisions.len() * g * g,
                    "{}",
                    case.name
                );
                assert!(f.marks.marked() > 0, "{}", case.name);
            }
            let (mut memory, mut pages) = (ChoiceMemory::default(), PageMemory::default());
            let (plan, paged) = case.frame(1, &mut memory, &mut pages).expect("a frame");
            assert!(!plan.subdivisions.is_empty() && !paged.subdivisions.is_empty());
        }
    }

    /// A moving camera's marks dilated as [`crate::math::pages::paged_from_marks`] pages them
    /// (the tiles around the marked ones, every tile whole) hold the cells that the next
    /// frame's pixels lie in of the plan drawn (those pixels ray cast and marked against it, an
    /// independent construction): on the replay at most 1% of them missed a frame, 0.5% on
    /// average (0% to 0.15% over the README's 12 frames a case); the marks as they were miss 14%
    /// to 27%. Seen failing with the
    /// dilation keeping the marked tiles' spans (27% of a frame's cells missed, city 5).
    #[test]
    fn a_moving_cameras_dilated_marks_hold_the_next_frames_pixels() {
        let cases = moving_cases(6);
        assert_eq!(cases.len(), 2 * 3);
        for case in &cases {
            assert_eq!(case.frames.len(), 6, "{}", case.name);
            let n = case.frames.len() as f64;
            let (mut dilated, mut raw) = (0.0, 0.0);
            for f in &case.frames {
                let d = missed(&f.marks.dilated(), &f.now);
                assert!(d <= 0.01, "{}: {d} of the cells missed", case.name);
                dilated += d / n;
                raw += missed(&f.marks, &f.now) / n;
            }
            assert!(dilated <= 0.005, "{}: {dilated} missed", case.name);
            assert!(
                raw >= 0.05,
                "{}: the marks alone miss only {raw}",
                case.name
            );
        }
    }
}
