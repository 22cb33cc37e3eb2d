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

/// The most subdivisions a plan may have for a fallback to be added (the renderer draws 32).
pub const MAX_FALLBACK_AT: usize = 31;

/// Whether `subs` leave no room for the fallback map the context keeps a strip for (a plan
/// fitted to an earlier frame's pixels for a moving camera needs it to be drawn): SSM at k 8
/// with four lit faces makes 32 subdivisions.
fn no_room(ctx: &Context, subs: &[Subdivision]) -> bool {
    ctx.reserved > 0 && subs.len() > MAX_FALLBACK_AT
}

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
    // The splits that pay, searched with the setting's warp on every face, with the faces'
    // warps weakened as they pay on the plan of one split, and with every lit face's weakened;
    // each search builds every `k` with its warps, so a split is kept only where it pays with
    // them (and a plan capped at the `k` kept is the same plan). The lowest is kept.
    let first = candidate(ctx, MethodSettings { k: 1, ..asked }, [None; 4]);
    let unsheared_first = unwarped_faces(&first);
    let (first_weak, mut weakened) = weaken(ctx, first.clone(), 1, &unsheared_first);
    let (mut best, mut kept_k, mut why) = search_k(ctx, first, [None; 4]);
    // The weakened searches: the faces as they paid at one split, and every lit face (what
    // pays at one split need not at eight).
    let all = if weakens(&asked) {
        lit_faces(&first_weak, &unsheared_first)
    } else {
        Vec::new()
    };
    let mut sets = vec![std::mem::take(&mut weakened)];
    if sets[0] != all {
        sets.push(all);
    }
    for set in sets.into_iter().filter(|s| !s.is_empty()) {
        let warps = face_warps(asked.xi, &[], &set);
        let first_weak = candidate(ctx, MethodSettings { k: 1, ..asked }, warps);
        let (b, k, w) = search_k(ctx, first_weak, warps);
        if !b.is_empty() && (best.is_empty() || max_m(&b) < max_m(&best)) {
            (best, kept_k, why, weakened) = (b, k, w, set);
        }
    }
    choice.kept_k = kept_k;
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
        [None; 4],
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
    if !choice.uniform_fallback {
        choice.weakened = weakened
            .into_iter()
            .filter(|f| !choice.unsheared.contains(f))
            .collect();
    }
    if !choice.weakened.is_empty() {
        why.push(weakened_why(&asked, &choice.weakened));
    }
    choice.why = why.join("; ");
    (best, choice)
}

/// The splits that pay from the plan of one split `first`, each `k` built with the per-face
/// `warps`: the plan, its `k` and why it stopped.
fn search_k(
    ctx: &mut Context,
    first: Vec<Subdivision>,
    warps: [Option<f64>; 4],
) -> (Vec<Subdivision>, u32, Vec<String>) {
    let asked = ctx.settings;
    let (mut best, mut kept_k, mut why) = (first, 1, Vec::new());
    for k in 2..=splits_asked(&asked) {
        let next = candidate(ctx, MethodSettings { k, ..asked }, warps);
        if no_room(ctx, &next) {
            why.push(format!(
                "k = {k} would leave no room for the fallback map ({} subdivisions)",
                next.len()
            ));
            break;
        }
        let (was, now) = (max_m(&best), max_m(&next));
        let added = next.len().saturating_sub(best.len()).max(1);
        if next.is_empty()
            || !crate::math::plan::settings::split_pays(was, now, added, asked.draw_cost)
        {
            why.push(format!(
                "k = {k} would change the predicted max m {was:.4} to {now:.4}"
            ));
            break;
        }
        best = next;
        kept_k = k;
    }
    (best, kept_k, why)
}

/// Whether the adaptive choice may weaken `settings`' warp per face ([`weaken`]).
fn weakens(settings: &MethodSettings) -> bool {
    settings.method == Method::Ssm && !settings.one_xi && settings.xi > -1.0
}

/// The SSM faces of `subs`, in plan order, but those `unsheared`.
fn lit_faces(subs: &[Subdivision], unsheared: &[Face]) -> Vec<Face> {
    let mut faces: Vec<Face> = Vec::new();
    for s in subs {
        if let Region::Face { face, .. } = s.region
            && !unsheared.contains(&face)
            && !faces.contains(&face)
        {
            faces.push(face);
        }
    }
    faces
}

/// The warp of a face the choice weakened ([`PlanChoice::weakened`]): halfway from the
/// setting's `xi` to no warp along the depth (`xi = -1`), `(xi - 1) / 2`: -0.5 for the paper's
/// 0.
pub fn weakened_xi(xi: f64) -> f64 {
    0.5 * (xi - 1.0)
}

/// The per-face warps (`Context::face_xi`) of faces `unsheared` without a warp and faces
/// `weakened` at [`weakened_xi`], the others at the setting's.
fn face_warps(xi: f64, unsheared: &[Face], weakened: &[Face]) -> [Option<f64>; 4] {
    std::array::from_fn(|j| {
        let f = Face::ALL[j];
        if unsheared.contains(&f) {
            Some(-1.0)
        } else if weakened.contains(&f) {
            Some(weakened_xi(xi))
        } else {
            None
        }
    })
}

fn weakened_why(asked: &MethodSettings, faces: &[Face]) -> String {
    let names: Vec<&str> = faces.iter().map(|f| f.name()).collect();
    format!(
        "faces {} at xi {} (a weaker warp predicted lower)",
        names.join(", "),
        weakened_xi(asked.xi)
    )
}

/// SSM's warp chosen per face (the paper's xi is one for all, and its best differs from face to
/// face and from view to view: the quick sweep's best SSM plans were at xi -0.5 in 5 of 6
/// cells, at 0 in the sixth): the plan `subs` with `k` splits and the faces `unsheared`
/// unwarped, rebuilt with every other face at [`weakened_xi`], then each face's warp turned
/// back (or on) alone, a change kept where it lowers the predicted maximum (1 + faces builds;
/// a plan already at `xi <= -1`, or not SSM, as it is). Returns the plan and its weakened faces.
fn weaken(
    ctx: &mut Context,
    subs: Vec<Subdivision>,
    k: u32,
    unsheared: &[Face],
) -> (Vec<Subdivision>, Vec<Face>) {
    let asked = ctx.settings;
    if !weakens(&asked) || subs.is_empty() || k == 0 {
        return (subs, Vec::new());
    }
    let faces = lit_faces(&subs, unsheared);
    let (mut best, mut kept) = (subs, Vec::new());
    let mut tries = vec![faces.clone()];
    tries.extend(faces.iter().map(|f| vec![*f]));
    for (n, t) in tries.iter().enumerate() {
        // The first try weakens every face; each later one turns one face's warp over.
        let set: Vec<Face> = if n == 0 {
            t.clone()
        } else {
            let f = t[0];
            let mut set: Vec<Face> = kept.iter().copied().filter(|g| *g != f).collect();
            if !kept.contains(&f) {
                set.push(f);
            }
            set
        };
        if n > 0 && set.is_empty() && kept.is_empty() {
            continue;
        }
        ctx.settings = MethodSettings { k, ..asked };
        ctx.face_xi = face_warps(asked.xi, unsheared, &set);
        let other = build_method(ctx);
        ctx.face_xi = [None; 4];
        ctx.settings = asked;
        if !other.is_empty() && max_m(&other) < max_m(&best) {
            best = other;
            kept = set;
        }
    }
    kept.sort_by_key(|f| Face::ALL.iter().position(|g| g == f));
    (best, kept)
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
    let held = alternative(ctx, held_at, Some((&last.unsheared, &last.weakened)));
    let m_held = max_m(&held);
    let jumped = m_held.is_nan() || m_held > previous.max_m * (1.0 + JUMP);
    if held.is_empty() || jumped || no_room(ctx, &held) {
        return None;
    }
    let needed = m_held * (1.0 - HYSTERESIS);
    let mut weakened_tried = Vec::new();
    let (tried, pruned) = if probe == held_at && asked.method == Method::Ssm {
        let visit = previous.turn / order.len() as u32;
        let (subs, w) = retried(ctx, held_at, last, &held, visit);
        weakened_tried = w;
        (subs, false)
    } else if probe == held_at {
        // The other methods have nothing to retry: the held alternative built again is itself.
        (held.clone(), false)
    } else if probe > 0 && asked.method == Method::Ssm {
        // Another `k` with the held plan's warps.
        weakened_tried = last.weakened.clone();
        probed_ssm(ctx, probe, needed, &last.weakened)
    } else {
        (alternative(ctx, probe, None), false)
    };
    let m_tried = max_m(&tried);
    let switch = !pruned && !tried.is_empty() && m_tried < needed && !no_room(ctx, &tried);
    let (best, at, weakened) = if switch {
        (tried, probe, weakened_tried)
    } else {
        (held, held_at, last.weakened.clone())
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
    choice.weakened = if at == 0 { Vec::new() } else { weakened };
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
fn probed_ssm(
    ctx: &mut Context,
    k: u32,
    needed: f64,
    weakened: &[Face],
) -> (Vec<Subdivision>, bool) {
    let asked = ctx.settings;
    ctx.settings = MethodSettings { k, ..asked };
    ctx.face_xi = face_warps(asked.xi, &[], weakened);
    let (drafts, rects) = ssm::build(ctx);
    let mut subs = assembled(ctx, drafts, squeezed(ctx, rects));
    let bound = max_of(&subs, |p| p.m_max_paper);
    let pruned = !subs.is_empty() && bound >= needed;
    if !pruned {
        predict_all(ctx, &mut subs);
        subs = unshear(ctx, subs);
    }
    ctx.settings = asked;
    ctx.face_xi = [None; 4];
    (subs, pruned)
}

/// SSM's held `k` with its unwarping or its weakening tried again, in one build at most, and
/// the weakened faces of what it built. On every other visit of the held alternative's turn
/// (`visit` odd) the weakening: every face at [`weakened_xi`] where the held plan weakened
/// none, else none. Otherwise the unwarping: the faces the held plan's own predictions find
/// sheared beyond [`SHEAR_LIMIT`] unwarped too, or, where there are none, every face warped;
/// the held plan itself where it warps every face and none is sheared (or the frame is not the
/// altitude frame, where no face is unwarped).
fn retried(
    ctx: &mut Context,
    k: u32,
    last: &PlanChoice,
    held: &[Subdivision],
    visit: u32,
) -> (Vec<Subdivision>, Vec<Face>) {
    let asked = ctx.settings;
    let (unsheared, weakened) = (&last.unsheared, &last.weakened);
    if asked.xi <= -1.0 {
        return (held.to_vec(), weakened.clone());
    }
    if visit % 2 == 1 && !asked.one_xi {
        let set: Vec<Face> = if weakened.is_empty() {
            lit_faces(held, unsheared)
        } else {
            Vec::new()
        };
        return (alternative(ctx, k, Some((unsheared, &set))), set);
    }
    if asked.frame != crate::math::plan::settings::CanonicalFrame::Altitude {
        return (held.to_vec(), weakened.clone());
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
    let kept: Vec<Face> = weakened
        .iter()
        .copied()
        .filter(|f| !faces.contains(f))
        .collect();
    if faces.len() > unsheared.len() {
        (alternative(ctx, k, Some((&faces, &kept))), kept)
    } else if !unsheared.is_empty() {
        (alternative(ctx, k, Some((&[], weakened))), weakened.clone())
    } else {
        (held.to_vec(), weakened.clone())
    }
}

/// Alternative `at` of the adaptive choice (0: the uniform map, else the method with `at`
/// splits): with the faces `warps.0` unwarped and `warps.1` weakened as given, or, with
/// `None`, unwarped where that pays.
fn alternative(ctx: &mut Context, at: u32, warps: Option<(&[Face], &[Face])>) -> Vec<Subdivision> {
    let asked = ctx.settings;
    let settings = match at {
        0 => MethodSettings {
            method: Method::Uniform,
            stable: false,
            ..asked
        },
        k => MethodSettings { k, ..asked },
    };
    let subs = match warps {
        Some((unsheared, weakened)) if settings.method == Method::Ssm => {
            ctx.settings = settings;
            ctx.face_xi = face_warps(asked.xi, unsheared, weakened);
            let subs = build_method(ctx);
            ctx.face_xi = [None; 4];
            subs
        }
        _ => candidate(ctx, settings, [None; 4]),
    };
    ctx.settings = asked;
    subs
}

/// One candidate of the adaptive choice: `settings` built in `ctx` with the per-face `warps`
/// (`Context::face_xi`), its sheared faces unwarped where that pays. Leaves `ctx.settings` as
/// it found them and `ctx.face_xi` cleared.
fn candidate(
    ctx: &mut Context,
    settings: MethodSettings,
    warps: [Option<f64>; 4],
) -> Vec<Subdivision> {
    let before = ctx.settings;
    ctx.settings = settings;
    ctx.face_xi = warps;
    let subs = build_method(ctx);
    let subs = unshear(ctx, subs);
    ctx.face_xi = [None; 4];
    ctx.settings = before;
    subs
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

#[cfg(test)]
mod tests {
    use crate::math::plan::settings::split_pays;

    /// A split pays where the same drop by resolution would cost more texels' fill than its
    /// subdivisions' draws: four subdivisions at 0.006 need the maximum 1 / sqrt(1.024) =
    /// 0.98821 of before, one needs 1 / sqrt(1.006) = 0.99701; at no cost any drop pays, and
    /// none where the maximum does not fall.
    #[test]
    fn a_split_pays_where_resolution_would_cost_more() {
        assert!(split_pays(1.0, 0.9882, 4, 0.006));
        assert!(!split_pays(1.0, 0.9883, 4, 0.006));
        assert!(split_pays(1.0, 0.9970, 1, 0.006));
        assert!(!split_pays(1.0, 0.9971, 1, 0.006));
        assert!(split_pays(1.0, 0.999_999, 4, 0.0));
        assert!(!split_pays(1.0, 1.0, 4, 0.0));
        assert!(!split_pays(1.0, f64::NAN, 4, 0.0));
    }
}
