//! The plan benchmark's cases and loop, shared by `cargo bench -p ssm-benches` (criterion,
//! native) and the browser (`?planbench=N` in the page's URL, wasm; the browser test writes the
//! figures to its artifacts): the same plans timed on both.
//!
//! Every method at its default (adaptive, SSM up to k 8, cascades and zpw up to k 4, a 2048
//! atlas, fitted to the visible pixels) on city and forest, the light 5, 45 and 90 degrees off
//! the view. The pixels are the scene's own, ray cast on the CPU at 160 x 120 from the scene's
//! camera ([`crate::scene::visible`]; the GPU's reduction gives the same boxes,
//! `tests/all/samples.rs`), reduced to boxes against the plan fitted to the bounds, as the
//! demo's previous frame is.
//!
//! The paged cases ([`paged_cases`], native only in the criterion benchmark): SSM's paged
//! default, a held frame's plan and its page allocation from a CPU marking of the pixels.

use crate::math::build::samples::{Samples, boxes_from_points};
use crate::math::{
    Aabb, Camera, ChoiceMemory, Light, Method, MethodSettings, PlanError, ShadowPlan, build_plan,
    build_plan_samples, build_plan_samples_next,
};
use crate::scene::{Scene, SceneKind};

mod moving;
pub use moving::{MovingCase, moving_cases};

/// One benchmark case: a method at its default, a scene and a light.
pub struct Case {
    /// `method/scene angle`, as the criterion benchmark names it.
    pub name: String,
    /// The scene's camera.
    pub camera: Camera,
    /// The light, `angle` degrees off the view.
    pub light: Light,
    /// The scene's bounds.
    pub bounds: Aabb,
    /// The visible pixels as pieces.
    pub samples: Samples,
    /// The method's defaults.
    pub settings: MethodSettings,
}

impl Case {
    /// A first frame's plan: every alternative built.
    pub fn fresh(&self) -> Result<ShadowPlan, PlanError> {
        build_plan_samples(
            &self.camera,
            &self.light,
            Some(&self.bounds),
            &self.samples,
            &self.settings,
            false,
        )
    }

    /// A plan from the last frame's choice, as the demo plans every frame.
    pub fn held(&self, memory: &mut ChoiceMemory) -> Result<ShadowPlan, PlanError> {
        self.next(false, memory)
    }

    /// A plan from `memory`'s choice, keeping its fallback map where `fallback` (as a paged plan
    /// does).
    fn next(&self, fallback: bool, memory: &mut ChoiceMemory) -> Result<ShadowPlan, PlanError> {
        build_plan_samples_next(
            &self.camera,
            &self.light,
            Some(&self.bounds),
            &self.samples,
            &self.settings,
            fallback,
            memory,
        )
    }
}

impl Case {
    /// `settings` on `scene` seen by `camera`, lit by `light`, its pixels' surface points
    /// `points` reduced to boxes against the plan fitted to the bounds; `None` where that plan
    /// fails.
    fn of_pixels(
        name: String,
        scene: &Scene,
        (camera, light): (Camera, Light),
        points: &[glam::DVec3],
        settings: MethodSettings,
    ) -> Option<Case> {
        let first = build_plan(&camera, &light, Some(&scene.bounds), &settings).ok()?;
        let boxes = boxes_from_points(&first, camera.position, camera.forward, points);
        Some(Case {
            name,
            camera,
            light,
            bounds: scene.bounds,
            samples: Samples::from_boxes(&first, &boxes),
            settings,
        })
    }
}

/// Every case (see the module docs), scene by scene, light by light, method by method.
pub fn cases() -> Vec<Case> {
    let mut out = Vec::new();
    for kind in [SceneKind::City, SceneKind::Forest] {
        let scene = Scene::build(kind, 0);
        let camera = scene.camera.camera(4.0 / 3.0, 720.0);
        let points = crate::scene::visible::visible_points(&scene, &camera, (160, 120));
        for angle in [5.0f64, 45.0, 90.0] {
            let azimuth = scene.light_azimuth_deg.to_radians();
            let light = Light::from_view_angle(&camera, angle.to_radians(), azimuth);
            for method in Method::ALL {
                let name = format!("{}/{} {angle}", method.name(), kind.name());
                let settings = MethodSettings::default_for(method);
                out.extend(Case::of_pixels(
                    name,
                    &scene,
                    (camera, light),
                    &points,
                    settings,
                ));
            }
        }
    }
    out
}

/// A paged case: SSM's paged default (`pages` on; pages matched to the marks) on a scene and a
/// light, with the marks of its own plan's pixels made on the CPU
/// ([`crate::math::pages::marks::cpu_marks`], the marking pass's mirror), at the quick sweep's
/// 256 x 192 pixels. A held frame plans from the last frame's choice and allocates from the
/// last frame's common error, as the demo does with a still camera (issue 31's budget: the
/// two together within 100 us).
pub struct PagedCase {
    /// `ssm paged/scene angle`.
    pub name: String,
    /// The plan case (its samples the pixels' boxes).
    pub case: Case,
    /// The marks of the held plan's pixels.
    pub marks: crate::math::plan::pages::PageNeeds,
}

impl PagedCase {
    /// One held frame: [`Self::plan`], then [`Self::allocate`].
    pub fn held(
        &self,
        memory: &mut ChoiceMemory,
        pages: &mut crate::math::pages::PageMemory,
    ) -> Result<ShadowPlan, PlanError> {
        Ok(self.allocate(self.plan(memory)?, pages))
    }

    /// A held frame's plan, from `memory`'s choice; it keeps its fallback map, as a paged plan
    /// does.
    pub fn plan(&self, memory: &mut ChoiceMemory) -> Result<ShadowPlan, PlanError> {
        self.case.next(true, memory)
    }

    /// `plan`'s pages from the marks, searched from `pages`' common error.
    pub fn allocate(
        &self,
        plan: ShadowPlan,
        pages: &mut crate::math::pages::PageMemory,
    ) -> ShadowPlan {
        plan.with_pages_from(&self.marks, false, pages)
    }
}

/// SSM's paged default on city and forest, the light 5, 45 and 90 degrees off the view (see
/// [`PagedCase`]).
pub fn paged_cases() -> Vec<PagedCase> {
    let mut out = Vec::new();
    let size = (256, 192);
    for kind in [SceneKind::City, SceneKind::Forest] {
        let scene = Scene::build(kind, 0);
        let camera = scene.camera.camera(4.0 / 3.0, f64::from(size.1));
        let points = crate::scene::visible::visible_points(&scene, &camera, size);
        let settings = MethodSettings {
            pages: true,
            ..MethodSettings::default_for(Method::Ssm)
        };
        for angle in [5.0f64, 45.0, 90.0] {
            let azimuth = scene.light_azimuth_deg.to_radians();
            let light = Light::from_view_angle(&camera, angle.to_radians(), azimuth);
            let name = format!("ssm paged/{} {angle}", kind.name());
            let Some(case) = Case::of_pixels(name, &scene, (camera, light), &points, settings)
            else {
                continue;
            };
            // Marked for the plan its held frames build (the marks are its pixels').
            let mut paged = PagedCase {
                name: case.name.clone(),
                case,
                marks: crate::math::plan::pages::PageNeeds {
                    grid: 0,
                    need: Vec::new(),
                    cells: Vec::new(),
                },
            };
            let Ok(plan) = paged.plan(&mut ChoiceMemory::default()) else {
                continue;
            };
            paged.marks = crate::math::pages::marks::cpu_marks(&plan, &camera, &points);
            out.push(paged);
        }
    }
    out
}

/// One case's figures: the mean plan time from the last frame's choice, and of a first frame.
#[derive(Clone, Debug, serde::Serialize)]
pub struct Row {
    /// [`Case::name`].
    pub case: String,
    /// Microseconds a plan, held (the demo's every frame).
    pub held_us: f64,
    /// Microseconds a plan, fresh (a first frame).
    pub fresh_us: f64,
}

/// Each case timed by the clock `now_ms` (milliseconds): `reps` plans from the last frame's
/// choice after a first one, then `reps` first frames, the mean of each (a clock that counts in
/// coarse steps, as a browser's does, still gives a fine mean over many plans). A plan that
/// fails is no figure: the first failure is the result, `case: error`, and no row is timed
/// for it.
pub fn run(cases: &[Case], reps: usize, now_ms: &dyn Fn() -> f64) -> Result<Vec<Row>, String> {
    let reps = reps.max(1);
    cases
        .iter()
        .map(|c| {
            let failed = |e: PlanError| format!("{}: {e}", c.name);
            let mut memory = ChoiceMemory::default();
            c.held(&mut memory).map_err(failed)?;
            let t = now_ms();
            for _ in 0..reps {
                c.held(&mut memory).map_err(failed)?;
            }
            let held_us = (now_ms() - t) * 1e3 / reps as f64;
            let t = now_ms();
            for _ in 0..reps {
                c.fresh().map_err(failed)?;
            }
            let fresh_us = (now_ms() - t) * 1e3 / reps as f64;
            Ok(Row {
                case: c.name.clone(),
                held_us,
                fresh_us,
            })
        })
        .collect()
}

#[cfg(test)]
mod tests {
    /// Every method on both scenes at the three angles, each with pixels to fit to, and a row of
    /// figures for each.
    #[test]
    fn every_case_is_built_and_timed() {
        let cases = super::cases();
        assert_eq!(cases.len(), 2 * 3 * crate::math::Method::ALL.len());
        assert!(cases.iter().all(|c| !c.samples.pieces.is_empty()));
        let rows = super::run(&cases[..2], 1, &crate::app::now_ms).expect("every plan built");
        assert_eq!(rows.len(), 2);
        assert!(
            rows.iter()
                .all(|r| r.held_us.is_finite() && r.fresh_us.is_finite())
        );
        assert_eq!(rows[0].case, cases[0].name);
    }

    /// A case whose plan fails gives the benchmark no row, let alone a fast one: the run is the
    /// failure, naming the case.
    #[test]
    fn a_failing_plan_is_an_error_not_a_row() {
        let mut cases = super::cases();
        cases.truncate(2);
        cases[1].settings.atlas_size = 0;
        let err = super::run(&cases, 1, &crate::app::now_ms).expect_err("a plan failed");
        assert!(err.starts_with(&format!("{}: ", cases[1].name)), "{err}");
        assert!(err.contains("atlas size"), "{err}");
    }
}
