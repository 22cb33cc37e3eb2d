//! The predicted maxima without sampling (`src/math/maxima.rs`: the error's maximum over a
//! subdivision's receiver polytope, on its edges) against the sampled prediction it replaced,
//! three times as dense in each direction (`error::sampled_maxima`), on the coverage property
//! tests' random frames: a second method, not the same formulas.

use crate::coverage::case_from_seed;
use ssm::math::build_plan;
use ssm::math::error::sampled_maxima;

/// How far below a sample the maximum may be: the sampled rays are extended by the rounding
/// tolerance of their clips (`1e-9` of the scene's scale), so where near is small a sample can
/// lie a little nearer the eye than any receiver.
const BELOW: f64 = 5e-3;
/// How far above the densest samples: sampling misses the peak between its points (and never
/// finds a value above the true maximum); the edges' maximum is within 0.1% of the true one.
const ABOVE: f64 = 0.02;

#[test]
fn the_maximum_on_the_edges_is_at_least_every_sample_and_close_to_the_densest() {
    let (mut below, mut above, mut n) = (0.0f64, 0.0f64, 0);
    let mut worst = (String::new(), String::new());
    let mut paper = (f64::INFINITY, 0.0f64);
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
        let reference = sampled_maxima(&plan, &case.camera, case.bounds.as_ref(), 3);
        for (s, r) in plan.subdivisions.iter().zip(&reference) {
            if r.m_max <= 0.0 {
                continue;
            }
            n += 1;
            if !s.predicted.analytic && r.m_max_paper > 0.0 {
                let q = s.predicted.m_max_paper / r.m_max_paper;
                paper.0 = paper.0.min(q);
                paper.1 = paper.1.max(q);
            }
            let ratio = s.predicted.m_max / r.m_max;
            let what = format!(
                "seed {seed}, {:?} {}: {} against {}",
                case.settings.method,
                s.region.label(),
                s.predicted.m_max,
                r.m_max
            );
            if 1.0 - ratio > below {
                below = 1.0 - ratio;
                worst.0 = what.clone();
            }
            if ratio - 1.0 > above {
                above = ratio - 1.0;
                worst.1 = what;
            }
        }
    }
    eprintln!(
        "{n} subdivisions; most below {below:.2e} ({}), most above {above:.2e} ({})",
        worst.0, worst.1
    );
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
