//! The predicted maxima without sampling (`src/math/maxima.rs`: the error's maximum over a
//! subdivision's receiver polytope, on its edges) against the sampled prediction it replaced
//! (`error::predict::sampled_maxima`, three times as dense in each direction; for plans fitted to
//! pixels, whose regions are widened for culling once predicted, the sampled prediction of
//! the same build, `plan::build_plan_sampled`), on the coverage property tests' random
//! frames: a second method, not the same formulas. Also the adaptive choice made on each, and
//! the choice carried between frames (`ChoiceMemory`).

use crate::coverage::{Case, case_from_seed};
use ssm::math::build::samples::{Samples, boxes_from_points};
use ssm::math::build_plan_samples;
use ssm::math::choice::entry::build_plan_sampled;
use ssm::math::error::predict::sampled_maxima;
use ssm::math::{
    Camera, ChoiceMemory, HYSTERESIS, Light, Method, MethodSettings, build_plan,
    build_plan_visible_next,
};

/// How far below a sample of the reference the maximum may be, in the comparison of the two
/// methods: the sampled rays are extended by the rounding tolerance of their clips (`1e-9` of
/// the scene's scale), so where near is small a sample can lie a little nearer the eye than
/// any receiver. Not the "never below" check: that is [`AT_RECEIVERS`]'s, at receivers.
const BELOW: f64 = 5e-3;
/// How far below the m measured at a receiver (a frustum point in the bounds, or a pixel the
/// plan was fitted to) the edges' maximum may be: rounding only, both f64 from the same
/// matrices by different formulas (the most seen on these frames: 4.4e-11).
const AT_RECEIVERS: f64 = 1e-9;
/// How far above the densest samples: sampling misses the peak between its points (and never
/// finds a value above the true maximum); the edges' maximum is within 0.1% of the true one.
const ABOVE: f64 = 0.02;

/// The largest excess of the m measured at `points` over the predicted maximum of the
/// subdivision each selects (relative), and how many points were measured.
fn excess_at(plan: &ssm::math::ShadowPlan, cam: &Camera, points: &[glam::DVec3]) -> (f64, usize) {
    let mut worst = f64::NEG_INFINITY;
    for p in points {
        let i = plan.select(*p).expect("a subdivision");
        let s = &plan.subdivisions[i];
        let m = ssm::math::error::texel::m_full_at(s, plan.atlas_size, cam, *p);
        worst = worst.max(m / s.predicted.m_max - 1.0);
    }
    (worst, points.len())
}

/// What the comparison of the edges' maxima gathered over the frames: the m measured at the
/// receivers against the edges' maximum, and the edges' maxima against the reference's.
struct Edges {
    below: f64,
    above: f64,
    /// Subdivisions compared with the reference.
    n: usize,
    /// The largest excess of a receiver's m over the edges' maximum (relative).
    excess: f64,
    measured: usize,
    planned: usize,
    /// Fitted plans without the reference's same plan.
    unmatched: usize,
    worst_excess: String,
    /// The subdivisions most below and most above the reference.
    worst: (String, String),
    /// The least and the largest per-axis maximum against the samples'.
    paper: (f64, f64),
    fitted: usize,
}

impl Default for Edges {
    fn default() -> Self {
        Edges {
            below: 0.0,
            above: 0.0,
            n: 0,
            excess: f64::NEG_INFINITY,
            measured: 0,
            planned: 0,
            unmatched: 0,
            worst_excess: String::new(),
            worst: (String::new(), String::new()),
            paper: (f64::INFINITY, 0.0),
            fitted: 0,
        }
    }
}

impl Edges {
    /// Counts `plan` planned and measures the m at its receivers `points`; `what` names the
    /// frame where its excess is the largest yet.
    fn receivers(
        &mut self,
        plan: &ssm::math::ShadowPlan,
        cam: &Camera,
        points: &[glam::DVec3],
        what: impl FnOnce() -> String,
    ) {
        self.planned += 1;
        let (e, k) = excess_at(plan, cam, points);
        self.measured += k;
        if e > self.excess {
            self.excess = e;
            self.worst_excess = what();
        }
    }

    /// A frame fitted to pixels (regions cut to the pieces' hulls, the fallback map for
    /// some), as the demo's plans are: the plan fitted to the pixels of `case` (sampled in
    /// `plan`, the frame's plan), at least the m at every pixel it was fitted to, and the
    /// reference's prediction of the same plan. `None` where no plan was fitted or the
    /// reference has no same plan.
    fn fitted(
        &mut self,
        seed: u64,
        case: &Case,
        plan: &ssm::math::ShadowPlan,
    ) -> Option<(ssm::math::ShadowPlan, Vec<ssm::math::PredictedError>)> {
        let mut rng = crate::common::Rng(seed ^ 0x5A5A);
        let pixels = crate::coverage::pixels_of(case, &mut rng);
        let cam = &case.camera;
        let boxes = boxes_from_points(plan, cam.position, cam.forward, &pixels);
        let samples = Samples::from_boxes(plan, &boxes);
        let bounds = case.bounds.as_ref();
        let fallback = seed % 4 == 1;
        let fit = (&samples, fallback);
        let p = build_plan_samples(cam, &case.light, bounds, &samples, &case.settings, fallback)
            .ok()?;
        // At least the m at every pixel it was fitted to, whatever the reference does.
        self.receivers(&p, cam, &pixels, || {
            format!("seed {seed} (fitted), {:?}", case.settings.method)
        });
        let Ok(old) = build_plan_sampled(cam, &case.light, bounds, Some(fit), &case.settings)
        else {
            self.unmatched += 1;
            return None;
        };
        // A fitted plan's regions are widened for culling once predicted: the reference
        // is the sampled prediction of the same plan as it was built, where the sampled
        // prediction chose the same plan.
        if p.choice != old.choice || p.subdivisions.len() != old.subdivisions.len() {
            self.unmatched += 1;
            return None;
        }
        self.fitted += 1;
        let reference = old.subdivisions.iter().map(|s| s.predicted).collect();
        Some((p, reference))
    }

    /// At least the m at every receiver of `plan`: the frustum's sample points in the
    /// bounds, and the bounds' points in the frustum.
    fn unfitted(&mut self, seed: u64, case: &Case, plan: &ssm::math::ShadowPlan) {
        let cam = &case.camera;
        let mut rng = crate::common::Rng(seed ^ 0xA7);
        let mut points: Vec<glam::DVec3> = crate::common::frustum_points(cam, 300, &mut rng)
            .into_iter()
            .filter(|p| case.bounds.is_none_or(|b| b.contains(*p, 0.0)))
            .collect();
        if let Some(b) = &case.bounds {
            points.extend(crate::common::bounds_points(cam, b, 64, &mut rng));
        }
        if !plan.subdivisions.is_empty() {
            self.receivers(plan, cam, &points, || {
                format!("seed {seed}, {:?}", case.settings.method)
            });
        }
    }

    /// The edges' maxima of `plan` against the reference's prediction of each subdivision.
    fn compare(
        &mut self,
        seed: u64,
        case: &Case,
        plan: &ssm::math::ShadowPlan,
        reference: &[ssm::math::PredictedError],
    ) {
        for (s, r) in plan.subdivisions.iter().zip(reference) {
            if r.m_max <= 0.0 {
                continue;
            }
            self.n += 1;
            if !s.predicted.analytic && r.m_max_paper > 0.0 {
                let q = s.predicted.m_max_paper / r.m_max_paper;
                self.paper.0 = self.paper.0.min(q);
                self.paper.1 = self.paper.1.max(q);
            }
            let ratio = s.predicted.m_max / r.m_max;
            let what = format!(
                "seed {seed}, {:?} {}: {} against {}",
                case.settings.method,
                s.region.label(),
                s.predicted.m_max,
                r.m_max
            );
            if 1.0 - ratio > self.below {
                self.below = 1.0 - ratio;
                self.worst.0 = what.clone();
            }
            if ratio - 1.0 > self.above {
                self.above = ratio - 1.0;
                self.worst.1 = what;
            }
        }
    }

    /// Reports what was gathered and checks it.
    fn check(&self) {
        let Edges {
            below,
            above,
            n,
            excess,
            measured,
            planned,
            unmatched,
            ref worst_excess,
            ref worst,
            paper,
            fitted,
        } = *self;
        eprintln!(
            "{n} subdivisions ({fitted} plans fitted to pixels); most below {below:.2e} ({}), most above {above:.2e} ({})",
            worst.0, worst.1
        );
        eprintln!(
            "{measured} receivers of {planned} plans: the measured m at most {excess:.2e} above the edges' maximum ({worst_excess}); {unmatched} fitted plans without the reference's same plan"
        );
        assert!(
            planned >= 250 && measured >= 50_000,
            "{measured} receivers of {planned} plans"
        );
        assert!(
            excess <= AT_RECEIVERS,
            "a receiver's m {excess:.2e} above the edges' maximum: {worst_excess}"
        );
        // The comparison with the reference leaves out only the few fitted plans whose sampled
        // prediction chose another plan.
        assert!(
            unmatched * 10 <= planned,
            "{unmatched} of {planned} plans unmatched"
        );
        assert!(fitted >= 50, "only {fitted} plans fitted to pixels");
        // The per-axis figure of the maps without its closed form, at the edges' maxima (see
        // `src/math/maxima.rs`): not a bound, but as close to the samples.
        eprintln!(
            "per-axis against the samples: {:.4} to {:.4}",
            paper.0, paper.1
        );
        assert!(
            paper.0 >= 1.0 - ABOVE && paper.1 <= 1.0 + ABOVE,
            "per-axis maxima {paper:?} of the samples'"
        );
        assert!(n > 500, "only {n} subdivisions compared");
        assert!(
            below <= BELOW,
            "below the samples by {below:.2e}: {}",
            worst.0
        );
        assert!(
            above <= ABOVE,
            "above the densest samples by {above:.2e}: {}",
            worst.1
        );
    }
}

/// Every frame's edges' maxima are at least the m measured at each of its receivers (every
/// frame: none is left out for a choice that differs from the reference's), and close to the
/// densest samples of the same plan (where the reference built the same plan).
#[test]
fn the_maximum_on_the_edges_is_at_least_every_receivers_m_and_close_to_the_densest_samples() {
    let mut edges = Edges::default();
    for seed in 0..300u64 {
        let mut case = case_from_seed(seed.wrapping_mul(0x9E37_79B9_7F4A_7C15));
        case.settings.stable = false;
        let Ok(plan) = build_plan(
            &case.camera,
            &case.light,
            case.bounds.as_ref(),
            &case.settings,
        ) else {
            continue;
        };
        // Half the frames fitted to pixels, as the demo's plans are.
        let (plan, reference) = if seed % 2 == 1 {
            let Some(fitted) = edges.fitted(seed, &case, &plan) else {
                continue;
            };
            fitted
        } else {
            edges.unfitted(seed, &case, &plan);
            let reference = sampled_maxima(&plan, &case.camera, case.bounds.as_ref(), 3);
            (plan, reference)
        };
        edges.compare(seed, &case, &plan, &reference);
    }
    edges.check();
}

/// The tests' measure of a plan's true maximum: its subdivisions sampled three times as
/// densely as the old prediction did, the largest of them.
fn dense_max(plan: &ssm::math::ShadowPlan, case: &crate::coverage::Case) -> f64 {
    sampled_maxima(plan, &case.camera, case.bounds.as_ref(), 3)
        .iter()
        .map(|p| p.m_max)
        .fold(0.0, f64::max)
}

/// The adaptive choice made on the edges' maxima is the one made on the sampled maxima (the
/// prediction it replaced), or a plan as good: within 2% by the dense samples of both plans.
#[test]
fn the_adaptive_choice_is_the_sampled_predictions_or_as_good() {
    let (mut same, mut close, mut compared) = (0, 0, 0);
    let mut worst = (0.0f64, String::new());
    for seed in 0..200u64 {
        let mut case = case_from_seed(seed.wrapping_mul(0xD1B5_4A32_D192_ED03));
        case.settings.stable = false;
        case.settings.adaptive = true;
        let (cam, light, bounds) = (&case.camera, &case.light, case.bounds.as_ref());
        let (Ok(new), Ok(old)) = (
            build_plan(cam, &light.clone(), bounds, &case.settings),
            ssm::math::choice::entry::build_plan_sampled(cam, light, bounds, None, &case.settings),
        ) else {
            continue;
        };
        compared += 1;
        let (a, b) = (&new.choice, &old.choice);
        if a.kept_k == b.kept_k
            && a.uniform_fallback == b.uniform_fallback
            && a.unsheared == b.unsheared
            && new.subdivisions.len() == old.subdivisions.len()
        {
            same += 1;
            continue;
        }
        let (m_new, m_old) = (dense_max(&new, &case), dense_max(&old, &case));
        let ratio = m_new / m_old;
        if ratio > worst.0 {
            worst = (
                ratio,
                format!(
                    "seed {seed} {:?}: k {} / {}, uniform {} / {}, max m {m_new} against {m_old}",
                    case.settings.method,
                    a.kept_k,
                    b.kept_k,
                    a.uniform_fallback,
                    b.uniform_fallback
                ),
            );
        }
        if ratio <= 1.02 {
            close += 1;
        }
    }
    eprintln!(
        "{compared} frames: {same} the same choice, {close} another within 2%; worst {:.4} ({})",
        worst.0, worst.1
    );
    assert!(compared >= 150, "only {compared} frames planned");
    assert_eq!(same + close, compared, "worst: {}", worst.1);
}

/// What a run of frames did with and without the choice carried between them.
#[derive(Default)]
struct Flips {
    fresh: usize,
    held: usize,
    frames: usize,
    /// Frames whose held plan is predicted more than [`HYSTERESIS`] above the fresh one's.
    above: usize,
    worst: f64,
}

type Key = (u32, bool, Vec<ssm::math::Face>);

fn key(p: &ssm::math::ShadowPlan) -> Key {
    (
        p.choice.kept_k,
        p.choice.uniform_fallback,
        p.choice.unsheared.clone(),
    )
}

impl Flips {
    /// Plans each of `frames` afresh and from the last frame's choice.
    fn run(
        &mut self,
        frames: impl Iterator<Item = (Camera, Light)>,
        bounds: Option<&ssm::math::Aabb>,
        settings: &ssm::math::MethodSettings,
    ) {
        let mut memory = ChoiceMemory::default();
        let (mut last, mut last_held): (Option<Key>, Option<Key>) = (None, None);
        for (cam, light) in frames {
            let (Ok(fresh), Ok(held)) = (
                build_plan(&cam, &light, bounds, settings),
                build_plan_visible_next(&cam, &light, bounds, None, settings, &mut memory),
            ) else {
                continue;
            };
            let (k, kh) = (key(&fresh), key(&held));
            self.fresh += usize::from(last.as_ref().is_some_and(|l| *l != k));
            self.held += usize::from(last_held.as_ref().is_some_and(|l| *l != kh));
            (last, last_held) = (Some(k), Some(kh));
            if fresh.predicted_max_m > 0.0 {
                self.frames += 1;
                let ratio = held.predicted_max_m / fresh.predicted_max_m;
                self.above += usize::from(ratio > 1.0 + HYSTERESIS + 1e-9);
                self.worst = self.worst.max(ratio);
            }
        }
    }
}

/// The choice carried between frames (`ChoiceMemory`) on cameras turning 0.3 degrees a frame
/// from the property tests' random frames, where many choices sit near a tie: it flips far
/// less often than a fresh choice each frame, and its plan is predicted within
/// [`HYSTERESIS`] of the fresh one's but in the few frames it takes to find a better one.
#[test]
fn the_choice_held_between_frames_flips_less_and_stays_near_the_fresh_one() {
    let mut flips = Flips::default();
    for seed in 0..100u64 {
        let mut case = case_from_seed(seed.wrapping_mul(0x2545_F491_4F6C_DD1D));
        case.settings.stable = false;
        case.settings.adaptive = true;
        let frames = (0..60).map(|f| {
            let turn = glam::DQuat::from_axis_angle(case.camera.up, (0.3 * f as f64).to_radians());
            let mut cam = case.camera;
            cam.forward = turn * cam.forward;
            cam.up = turn * cam.up;
            (cam, case.light)
        });
        flips.run(frames, case.bounds.as_ref(), &case.settings);
    }
    eprintln!(
        "{} frames: {} flips fresh, {} held; {} frames above the fresh plan by more than {HYSTERESIS} (worst {:.3}x)",
        flips.frames, flips.fresh, flips.held, flips.above, flips.worst
    );
    assert!(flips.fresh >= 50, "too few flips to test: {}", flips.fresh);
    assert!(
        flips.held * 2 <= flips.fresh,
        "{} held against {} fresh",
        flips.held,
        flips.fresh
    );
    assert!(
        flips.above * 20 <= flips.frames,
        "{} of {} frames above",
        flips.above,
        flips.frames
    );
}

/// On the bench's own camera paths (city and forest, light 5, 45 and 90 degrees off the view,
/// every adaptive method at its default) the choices rarely change at all; the held one flips
/// no more often than the fresh one and is predicted within [`HYSTERESIS`] of it in all but
/// a frame in a hundred (the frame or two a better alternative takes to be tried), and never
/// 10% above it.
#[test]
fn on_the_scenes_paths_the_held_choice_flips_no_more_and_lags_a_frame_at_most() {
    use ssm::scene::{Scene, SceneKind};
    let mut flips = Flips::default();
    for kind in [SceneKind::City, SceneKind::Forest] {
        let scene = Scene::build(kind, 0);
        let azimuth = scene.light_azimuth_deg.to_radians();
        for angle in [5.0f64, 45.0, 90.0] {
            for method in [
                Method::Ssm,
                Method::Cascades,
                Method::Zpw,
                Method::Lispsm,
                Method::Tsm,
            ] {
                let settings = MethodSettings::default_for(method);
                let frames = (0..120).map(|f| {
                    let cam = scene.path.sample(f as f64 / 240.0).camera(4.0 / 3.0, 720.0);
                    let light = Light::from_view_angle(&cam, angle.to_radians(), azimuth);
                    (cam, light)
                });
                flips.run(frames, Some(&scene.bounds), &settings);
            }
        }
    }
    eprintln!(
        "{} frames: {} flips fresh, {} held, {} above (worst {:.4}x)",
        flips.frames, flips.fresh, flips.held, flips.above, flips.worst
    );
    assert!(flips.frames >= 3000, "{} frames", flips.frames);
    assert!(
        flips.held <= flips.fresh,
        "{} held against {} fresh",
        flips.held,
        flips.fresh
    );
    assert!(
        flips.above * 100 <= flips.frames,
        "{} frames above",
        flips.above
    );
    assert!(flips.worst <= 1.1, "worst {}", flips.worst);
}

/// A probe of SSM left unpredicted (its closed-form per-axis maximum already at least what
/// would replace the held plan, `choice.why` says "at least") could not have replaced it: the
/// same `k` built and predicted on its own (every face warped, as the probe was) is predicted
/// at least that high too, to the packings' 1% (the probe's starts from the last frame's, the
/// plan alone's afresh; the least seen is 1.030 of what they needed, over 276 pruned probes:
/// the bound was 5% until 2026-12-24, room for a wrong pruning to hide in).
/// On the property tests' random frames, turning 4 degrees a frame, with the method SSM.
#[test]
fn an_ssm_probe_left_unpredicted_could_not_have_replaced_the_held_plan() {
    let (mut pruned, mut probes, mut least) = (0, 0, f64::INFINITY);
    for seed in 0..60u64 {
        let mut case = case_from_seed(seed.wrapping_mul(0x9E37_79B9_7F4A_7C15));
        case.settings.stable = false;
        case.settings.adaptive = true;
        case.settings.method = Method::Ssm;
        case.settings.k = 3;
        // One xi for every face: the probe and the plan built alone then have the same warps
        // (with the warp per face, a probe takes the held plan's weakened faces).
        case.settings.one_xi = true;
        let mut memory = ChoiceMemory::default();
        for f in 0..16 {
            // Turning fast, so that other alternatives become better while one is held.
            let turn = glam::DQuat::from_axis_angle(case.camera.up, (4.0 * f as f64).to_radians());
            let mut cam = case.camera;
            cam.forward = turn * cam.forward;
            cam.up = turn * cam.up;
            let b = case.bounds.as_ref();
            let Ok(held) =
                build_plan_visible_next(&cam, &case.light, b, None, &case.settings, &mut memory)
            else {
                continue;
            };
            let Some(k) = held
                .choice
                .probed
                .filter(|k| *k > 0 && *k != held.choice.kept_k)
            else {
                continue;
            };
            probes += 1;
            if !held.choice.why.contains("at least") {
                continue;
            }
            pruned += 1;
            let alone = MethodSettings {
                k,
                adaptive: false,
                ..case.settings
            };
            let needed = held.predicted_max_m * (1.0 - HYSTERESIS);
            let p = build_plan(&cam, &case.light, b, &alone).expect("the probe's plan");
            least = least.min(p.predicted_max_m / needed);
            assert!(
                p.predicted_max_m >= 0.99 * needed,
                "seed {seed} frame {f}: k = {k} predicted {} below {needed} ({})",
                p.predicted_max_m,
                held.choice.why
            );
        }
    }
    eprintln!(
        "{pruned} of {probes} SSM probes of another k left unpredicted; alone, predicted at least {least:.4} of what they needed"
    );
    assert!(pruned >= 20, "{pruned} of {probes}");
}
