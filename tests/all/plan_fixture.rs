//! Plans, bit for bit, against a fixture: a behaviour-neutral change must leave every plan
//! exactly as it was. Written before `src/math` was split into rooms (issue 32), which left
//! every plan as it was; written anew when SSM's adaptive choice began to choose the warp per
//! face (issue 31, 63 of the 960 plans changed: SSM plans where a weaker warp pays).
//!
//! Each case is one of the coverage tests' random frames ([`case_from_seed`]) planned five
//! ways: from the bounds, fitted to a visible depth range, fitted to samples of its own pixels,
//! three frames of the adaptive choice remembered from frame to frame (the camera moving), and
//! the stable mode's held plan. A plan is hashed as its JSON (serde_json writes every `f64` as
//! the shortest string that reads back to the same bits, so equal JSON is equal bits); an error
//! is hashed as its message. The fixture holds one hash per case and way, and a summary of each
//! plan (method, subdivisions, first predicted error) so that a failure says what changed.
//!
//! Write it anew only on purpose, on the commit before a behaviour-neutral change:
//! `SSM_WRITE_PLAN_FIXTURE=1 cargo test --test all plan_fixture::` (refused under CI).

use crate::common::{Rng, frustum_points};
use crate::coverage::{Case, case_from_seed};

use glam::{DQuat, DVec3};
use ssm::math::build::samples::{Samples, boxes_from_points};
use ssm::math::{
    ChoiceMemory, PlanError, ShadowPlan, Stabilizer, StableParams, build_plan, build_plan_samples,
    build_plan_visible, build_plan_visible_next,
};

const FIXTURE: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/tests/fixtures/plans.json");
const CASES: u64 = 120;

/// FNV-1a, 64 bits: a fixed hash (std's `DefaultHasher` may change between releases).
fn fnv1a(bytes: &[u8]) -> u64 {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for &b in bytes {
        h ^= u64::from(b);
        h = h.wrapping_mul(0x0000_0100_0000_01b3);
    }
    h
}

fn digest(r: &Result<ShadowPlan, PlanError>) -> (String, String) {
    match r {
        Ok(plan) => {
            let json = serde_json::to_string(plan).expect("a plan serialises");
            let first = plan.subdivisions.first().map_or(0.0, |s| s.predicted.m_max);
            let summary = format!(
                "{} k {} subs {} m0 {first:e}",
                plan.settings.method.name(),
                plan.settings.k,
                plan.subdivisions.len()
            );
            (format!("{:016x}", fnv1a(json.as_bytes())), summary)
        }
        Err(e) => (
            format!("{:016x}", fnv1a(e.0.as_bytes())),
            format!("error: {e}"),
        ),
    }
}

/// The "pixels" of a case for the sample fit: the coverage tests' `pixels_of` as it was when
/// the fixture was written (kept here, so that a change there does not change these plans'
/// inputs): points of the receiver volume, all of it or those in a random box of it.
fn pixels_as_written(case: &Case, rng: &mut Rng) -> Vec<DVec3> {
    let cam = &case.camera;
    let all: Vec<DVec3> = frustum_points(cam, 800, rng)
        .into_iter()
        .filter(|p| case.bounds.is_none_or(|b| b.contains(*p, 0.0)))
        .collect();
    if rng.next_u64().is_multiple_of(4) || all.is_empty() {
        return all;
    }
    let c = all[(rng.next_u64() % all.len() as u64) as usize];
    let half = DVec3::splat((c - cam.position).length() * rng.range(0.01, 0.5));
    all.into_iter()
        .filter(|p| (*p - c).abs().cmple(half).all())
        .collect()
}

/// The camera of `case` moved a little (frame `i` of a short path).
fn moved(case: &Case, i: u32, rng: &mut Rng) -> ssm::math::Camera {
    let mut cam = case.camera;
    let step = 0.02 * f64::from(i) * (cam.near + 0.01 * cam.far.min(1e3));
    cam.position += rng.unit_vector() * step;
    let turn = DQuat::from_axis_angle(rng.unit_vector(), (0.5 * f64::from(i)).to_radians());
    let c = ssm::math::Camera::look_at(
        cam.position,
        cam.position + turn * cam.forward,
        turn * cam.up,
    );
    cam.forward = c.forward;
    cam.up = c.up;
    cam
}

/// Every plan of one case, labelled.
fn plans_of(seed: u64) -> Vec<(String, Result<ShadowPlan, PlanError>)> {
    let case = case_from_seed(seed);
    let (cam, light, bounds) = (&case.camera, &case.light, case.bounds.as_ref());
    let mut settings = case.settings;
    settings.stable = false;
    let mut out = Vec::new();
    let first = build_plan(cam, light, bounds, &settings);
    out.push((format!("{seed} bounds"), first.clone()));
    let mut rng = Rng(seed ^ 0x0F1C);
    let (n, f) = (cam.near, cam.far);
    let visible = (
        n + rng.unit() * (f - n) * 0.3,
        n + (0.5 + 0.5 * rng.unit()) * (f - n),
    );
    out.push((
        format!("{seed} visible"),
        build_plan_visible(cam, light, bounds, Some(visible), &settings),
    ));
    if let Ok(first) = &first {
        let pixels = pixels_as_written(&case, &mut rng);
        let boxes = boxes_from_points(first, cam.position, cam.forward, &pixels);
        let samples = Samples::from_boxes(first, &boxes);
        out.push((
            format!("{seed} samples"),
            build_plan_samples(
                cam,
                light,
                bounds,
                &samples,
                &settings,
                seed.is_multiple_of(2),
            ),
        ));
    }
    let mut memory = ChoiceMemory::default();
    for i in 0..3 {
        let c = moved(&case, i, &mut rng);
        out.push((
            format!("{seed} next {i}"),
            build_plan_visible_next(&c, light, bounds, None, &settings, &mut memory),
        ));
    }
    let mut stable = settings;
    stable.stable = true;
    let mut stabilizer = Stabilizer::new(StableParams::default());
    for i in 0..2 {
        let c = moved(&case, i, &mut rng);
        out.push((
            format!("{seed} stable {i}"),
            stabilizer.plan(&c, light, bounds, None, &stable),
        ));
    }
    out
}

fn all_digests() -> Vec<(String, String, String)> {
    (0..CASES)
        .flat_map(plans_of)
        .map(|(label, r)| {
            let (hash, summary) = digest(&r);
            (label, hash, summary)
        })
        .collect()
}

#[test]
fn every_plan_is_bit_identical_to_the_fixture() {
    let now = all_digests();
    assert!(now.len() >= 600, "only {} plans", now.len());
    let planned = now.iter().filter(|d| !d.2.starts_with("error")).count();
    assert!(
        planned >= 500,
        "only {planned} of {} plans built",
        now.len()
    );
    if std::env::var_os("SSM_WRITE_PLAN_FIXTURE").is_some() {
        assert!(
            std::env::var_os("CI").is_none(),
            "SSM_WRITE_PLAN_FIXTURE is refused under CI: the fixture is written on purpose"
        );
        let rows: Vec<_> = now.iter().map(|(l, h, s)| [l, h, s]).collect();
        let json = serde_json::to_string_pretty(&rows).expect("json");
        std::fs::create_dir_all(std::path::Path::new(FIXTURE).parent().expect("dir"))
            .expect("fixtures dir");
        std::fs::write(FIXTURE, json + "\n").expect("write the fixture");
        eprintln!("wrote {} plan digests to {FIXTURE}", now.len());
        return;
    }
    let text = std::fs::read_to_string(FIXTURE).unwrap_or_else(|e| {
        panic!(
            "{FIXTURE}: {e}; write it on purpose with SSM_WRITE_PLAN_FIXTURE=1 cargo test --test all plan_fixture::"
        )
    });
    let fixture: Vec<[String; 3]> = serde_json::from_str(&text).expect("the fixture parses");
    assert_eq!(fixture.len(), now.len(), "number of plans");
    let changed: Vec<String> = fixture
        .iter()
        .zip(&now)
        .filter(|(f, n)| f[0] != n.0 || f[1] != n.1)
        .map(|(f, n)| format!("{}: was {} ({}), now {} ({})", f[0], f[1], f[2], n.1, n.2))
        .collect();
    assert!(
        changed.is_empty(),
        "{} of {} plans changed:\n{}",
        changed.len(),
        now.len(),
        changed[..changed.len().min(20)].join("\n")
    );
}
