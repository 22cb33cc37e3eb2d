//! The adaptive choice: which alternative of a method (its number of splits, SSM's sheared
//! faces without their warp, the uniform map) a plan keeps, chosen afresh or starting from the
//! last frame's ([`ChoiceMemory`]).

use super::assemble::{assembled, build_method, max_m, max_of, predict_all, squeezed};
use crate::math::build::context::{Context, Previous};
use crate::math::methods::ssm;
use crate::math::plan::output::{
    Face, PlanChoice, PlanError, Region, ShadowPlan, Subdivision, splits_asked,
};
use crate::math::plan::settings::{Method, MethodSettings};

/// The adaptive choice carried from one frame to the next, for a renderer that plans every
/// frame ([`build_plan_visible_next`](crate::math::build_plan_visible_next), [`build_plan_samples_next`](crate::math::build_plan_samples_next)).
///
/// Without it every plan builds and predicts every alternative (SSM: `k = 1, 2, 3`, each with
/// and without its sheared faces' warp, and the uniform map) and keeps the best. With it, a
/// plan builds the alternative the last frame kept, as it kept it (the same `k`, the same
/// faces unwarped), and **one** other, in turn: the kept `k` with its unwarping tried again,
/// then each other alternative. It switches only where the one tried is predicted lower by
/// more than [`HYSTERESIS`], so a camera that moves a little does not make the choice flip
/// between two nearly equal plans (no popping), and a frame costs about two builds, not all of
/// them. A better alternative is found within `k + 1` frames of becoming better (`k` the most
/// splits asked); where the kept alternative's predicted
/// maximum jumps by more than [`JUMP`] from the last frame's, every alternative is built
/// again. Other settings than the last frame's start afresh.
///
/// What a frame costs beyond that: the one other is, for SSM, only built (not predicted) where
/// its closed-form per-axis maximum already rules out a switch, and for the other methods
/// nothing in the kept alternative's turn (it would be the same plan); each packing starts from
/// the error the same candidate packed at in the last frame ([`crate::math::build::layout::pack_from`]),
/// which the memory also keeps.
#[derive(Clone, Debug, Default)]
pub struct ChoiceMemory {
    last: Option<(MethodSettings, PlanChoice, f64)>,
    turn: u32,
    /// Where the last frames' packings settled, per candidate ([`crate::math::build::layout::pack_from`]).
    packs: Vec<crate::math::plan::atlas::PackScale>,
}

/// The relative drop of the predicted maximum that makes [`ChoiceMemory`] switch from the
/// held alternative to the one it tried.
pub const HYSTERESIS: f64 = 0.02;

/// The relative rise of the held alternative's predicted maximum, from one frame to the
/// next, that makes [`ChoiceMemory`] build every alternative again.
pub const JUMP: f64 = 0.1;

impl ChoiceMemory {
    /// Forgets the last choice (a new scene, a new path).
    pub fn forget(&mut self) {
        self.last = None;
        self.packs.clear();
    }

    fn previous(&self, settings: &MethodSettings) -> Option<Previous<'_>> {
        self.last
            .as_ref()
            .filter(|(s, _, _)| s == settings)
            .map(|(_, choice, max_m)| Previous {
                choice,
                max_m: *max_m,
                turn: self.turn,
                packs: &self.packs,
            })
    }

    /// The plan `build` makes from this memory's last choice for `settings`, remembered.
    pub(super) fn plan(
        &mut self,
        settings: &MethodSettings,
        build: impl FnOnce(Option<Previous>) -> Result<ShadowPlan, PlanError>,
    ) -> Result<ShadowPlan, PlanError> {
        let plan = build(self.previous(settings));
        self.turn = self.turn.wrapping_add(1);
        self.last = match &plan {
            Ok(p) if !p.subdivisions.is_empty() => {
                Some((p.settings, p.choice.clone(), p.predicted_max_m))
            }
            _ => None,
        };
        self.packs = match (&plan, &self.last) {
            (Ok(p), Some(_)) => {
                crate::math::plan::atlas::merged_pack_scales(&p.pack_scales, &self.packs)
            }
            _ => Vec::new(),
        };
        plan
    }
}

/// The smallest relative drop of the predicted maximum that justifies one more split.
pub const MIN_SPLIT_GAIN: f64 = 0.01;

/// The method with the splits that pay, or the uniform map where it predicts less (see
/// [`PlanChoice`]). Leaves `ctx` with the settings it was given.
pub(super) fn choose(
    ctx: &mut Context,
    previous: Option<Previous>,
) -> (Vec<Subdivision>, PlanChoice) {
    let asked = ctx.settings;
    let mut choice = PlanChoice::as_asked(&asked);
    let standard_stable =
        asked.stable && matches!(asked.method, Method::Uniform | Method::Cascades);
    // The adaptive choice compares predicted maxima.
    // Virtual shadow maps have no alternative to choose: their levels follow the pixels.
    if matches!(asked.method, Method::Uniform | Method::Vsm)
        || !asked.adaptive
        || !asked.predict
        || standard_stable
    {
        return (build_method(ctx), choice);
    }
    if let Some(held) = previous.and_then(|p| choose_from(ctx, &p)) {
        return held;
    }
    let mut best = candidate(ctx, MethodSettings { k: 1, ..asked });
    choice.kept_k = 1;
    let mut why = Vec::new();
    for k in 2..=splits_asked(&asked) {
        let next = candidate(ctx, MethodSettings { k, ..asked });
        let (was, now) = (max_m(&best), max_m(&next));
        if next.is_empty() || now.is_nan() || now >= was * (1.0 - MIN_SPLIT_GAIN) {
            why.push(format!(
                "k = {k} would change the predicted max m {was:.4} to {now:.4}"
            ));
            break;
        }
        best = next;
        choice.kept_k = k;
    }
    // The fallback is the uniform map as it is refitted every frame: a method's held plan
    // (`super::stable`) holds it like any other, and the snapped map is uniform's own stable
    // mode only.
    let uniform = candidate(
        ctx,
        MethodSettings {
            method: Method::Uniform,
            stable: false,
            ..asked
        },
    );
    ctx.settings = asked;
    let (m, mu) = (max_m(&best), max_m(&uniform));
    if !uniform.is_empty() && (best.is_empty() || mu < m) {
        why.push(format!(
            "uniform map: its predicted max m {mu:.4} is below the method's {m:.4}"
        ));
        best = uniform;
        choice.kept_k = 0;
        choice.uniform_fallback = true;
    }
    choice.unsheared = if asked.xi > -1.0 {
        unwarped_faces(&best)
    } else {
        Vec::new()
    };
    if !choice.unsheared.is_empty() {
        let names: Vec<&str> = choice.unsheared.iter().map(|f| f.name()).collect();
        why.push(format!(
            "faces {} without a warp along their depth (sheared texels cost more than the warp gained)",
            names.join(", ")
        ));
    }
    choice.why = why.join("; ");
    (best, choice)
}

/// The choice that starts from an earlier frame's (see [`ChoiceMemory`]): the held
/// alternative and one other; `None` where the held one holds nothing now or its maximum
/// jumped (then every alternative is built).
fn choose_from(ctx: &mut Context, previous: &Previous) -> Option<(Vec<Subdivision>, PlanChoice)> {
    let asked = ctx.settings;
    let top = splits_asked(&asked);
    let last = previous.choice;
    // Alternative 0 is the uniform map, `k` the method with `k` splits.
    let held_at = if last.uniform_fallback {
        0
    } else {
        last.kept_k.clamp(1, top)
    };
    // In turn: the held `k` with its unwarping tried again (SSM; a frame without a probe for
    // the others), then each other alternative.
    let order: Vec<u32> = std::iter::once(held_at)
        .chain((0..=top).filter(|a| *a != held_at))
        .collect();
    let probe = order[previous.turn as usize % order.len()];
    let held = alternative(ctx, held_at, Some(&last.unsheared));
    let m_held = max_m(&held);
    let jumped = m_held.is_nan() || m_held > previous.max_m * (1.0 + JUMP);
    if held.is_empty() || jumped {
        return None;
    }
    let needed = m_held * (1.0 - HYSTERESIS);
    let (tried, pruned) = if probe == held_at && asked.method == Method::Ssm {
        (retried(ctx, held_at, &last.unsheared, &held), false)
    } else if probe == held_at {
        // The other methods have nothing to retry: the held alternative built again is itself.
        (held.clone(), false)
    } else if probe > 0 && asked.method == Method::Ssm {
        probed_ssm(ctx, probe, needed)
    } else {
        (alternative(ctx, probe, None), false)
    };
    let m_tried = max_m(&tried);
    let switch = !pruned && !tried.is_empty() && m_tried < needed;
    let (best, at) = if switch {
        (tried, probe)
    } else {
        (held, held_at)
    };
    let mut choice = PlanChoice::as_asked(&asked);
    choice.kept_k = at;
    choice.uniform_fallback = at == 0;
    choice.probed = Some(probe);
    choice.unsheared = if asked.xi > -1.0 {
        unwarped_faces(&best)
    } else {
        Vec::new()
    };
    let name = |a: u32| match a {
        0 => "the uniform map".to_string(),
        k => format!("k = {k}"),
    };
    choice.why = if switch {
        format!(
            "{} replaced {}: its predicted max m {m_tried:.4} is below {m_held:.4}",
            name(probe),
            name(held_at)
        )
    } else {
        format!(
            "{} held from the last frame ({} tried: predicted max m {}{m_tried:.4} against {m_held:.4})",
            name(held_at),
            name(probe),
            if pruned { "at least " } else { "" }
        )
    };
    Some((best, choice))
}

/// SSM with `k` splits as the probe of [`choose_from`], and whether it was left unpredicted:
/// its subdivisions and layout are built, and where their closed-form maximum (the paper's
/// per-axis measure, Eq. 7-9, which the prediction of the largest extent never goes below)
/// is already at least `needed`, it cannot replace the held alternative and is not predicted
/// (nor tried with its sheared faces unwarped, which needs the prediction: such a probe's
/// unwarped faces raise its per-axis error; a fresh choice, after a jump or a settings change,
/// still tries them). Otherwise it is predicted and unsheared as [`candidate`] does.
fn probed_ssm(ctx: &mut Context, k: u32, needed: f64) -> (Vec<Subdivision>, bool) {
    let asked = ctx.settings;
    ctx.settings = MethodSettings { k, ..asked };
    ctx.face_xi = [None; 4];
    let (drafts, rects) = ssm::build(ctx);
    let mut subs = assembled(ctx, drafts, squeezed(ctx, rects));
    let bound = max_of(&subs, |p| p.m_max_paper);
    let pruned = !subs.is_empty() && bound >= needed;
    if !pruned {
        predict_all(ctx, &mut subs);
        subs = unshear(ctx, subs);
    }
    ctx.settings = asked;
    (subs, pruned)
}

/// SSM's held `k` with its unwarping tried again, in one build at most: with the faces the
/// held plan's own predictions find sheared beyond [`SHEAR_LIMIT`] unwarped too, or, where
/// there are none, with every face warped; the held plan itself where it warps every face and
/// none is sheared (or the frame is not the altitude frame, where no face is unwarped).
fn retried(
    ctx: &mut Context,
    k: u32,
    unsheared: &[Face],
    held: &[Subdivision],
) -> Vec<Subdivision> {
    let asked = ctx.settings;
    if asked.frame != crate::math::plan::settings::CanonicalFrame::Altitude || asked.xi <= -1.0 {
        return held.to_vec();
    }
    let mut faces: Vec<Face> = unsheared.to_vec();
    for s in held {
        if let Region::Face { face, .. } = s.region
            && s.predicted.m_max > SHEAR_LIMIT * s.predicted.m_max_paper
            && !faces.contains(&face)
        {
            faces.push(face);
        }
    }
    if faces.len() > unsheared.len() {
        alternative(ctx, k, Some(&faces))
    } else if !unsheared.is_empty() {
        alternative(ctx, k, Some(&[]))
    } else {
        held.to_vec()
    }
}

/// Alternative `at` of the adaptive choice (0: the uniform map, else the method with `at`
/// splits): with the faces `unsheared` unwarped as given, or, with `None`, where that pays.
fn alternative(ctx: &mut Context, at: u32, unsheared: Option<&[Face]>) -> Vec<Subdivision> {
    let asked = ctx.settings;
    let settings = match at {
        0 => MethodSettings {
            method: Method::Uniform,
            stable: false,
            ..asked
        },
        k => MethodSettings { k, ..asked },
    };
    let subs = match unsheared {
        Some(faces) if settings.method == Method::Ssm => {
            ctx.settings = settings;
            ctx.face_xi = std::array::from_fn(|j| faces.contains(&Face::ALL[j]).then_some(-1.0));
            let subs = build_method(ctx);
            ctx.face_xi = [None; 4];
            subs
        }
        _ => candidate(ctx, settings),
    };
    ctx.settings = asked;
    subs
}

/// One candidate of the adaptive choice: `settings` built in `ctx`, its sheared faces unwarped
/// where that pays.
fn candidate(ctx: &mut Context, settings: MethodSettings) -> Vec<Subdivision> {
    ctx.settings = settings;
    ctx.face_xi = [None; 4];
    let subs = build_method(ctx);
    unshear(ctx, subs)
}

/// The SSM faces, in plan order, whose subdivisions have no warp (`n` is `None`).
fn unwarped_faces(subs: &[Subdivision]) -> Vec<Face> {
    let mut faces = Vec::new();
    for s in subs.iter().filter(|s| s.n.is_none()) {
        if let Region::Face { face, .. } = s.region
            && !faces.contains(&face)
        {
            faces.push(face);
        }
    }
    faces
}

/// The ratio of the largest extent to the per-axis width above which an SSM face is tried
/// without its warp (see [`PlanChoice::unsheared`]).
pub const SHEAR_LIMIT: f64 = 1.5;

/// SSM in the altitude frame: the faces whose texels are sheared beyond [`SHEAR_LIMIT`] are
/// rebuilt with `xi = -1` (no warp along their depth, so no fan of iso-`t` lines), and the plan
/// with the lower predicted maximum is kept. Leaves `ctx.face_xi` as it found it.
fn unshear(ctx: &mut Context, subs: Vec<Subdivision>) -> Vec<Subdivision> {
    if ctx.settings.method != Method::Ssm
        || ctx.settings.frame != crate::math::plan::settings::CanonicalFrame::Altitude
        || ctx.settings.xi <= -1.0
    {
        return subs;
    }
    let before = ctx.face_xi;
    for s in &subs {
        if let Region::Face { face, .. } = s.region
            && s.predicted.m_max > SHEAR_LIMIT * s.predicted.m_max_paper
            && let Some(j) = Face::ALL.iter().position(|f| *f == face)
        {
            ctx.face_xi[j] = Some(-1.0);
        }
    }
    if ctx.face_xi == before {
        return subs;
    }
    let other = build_method(ctx);
    ctx.face_xi = before;
    if !other.is_empty() && max_m(&other) < max_m(&subs) {
        other
    } else {
        subs
    }
}
