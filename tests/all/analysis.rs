//! The analytic identities of section 3.

use ssm::math::error::analysis::*;

const ALPHAS: [f64; 6] = [1.0001, 2.0, 10.0, 100.0, 1e4, 1e6];

fn close(a: f64, b: f64, rel: f64) -> bool {
    (a - b).abs() <= rel * a.abs().max(b.abs()).max(1e-300)
}

#[test]
fn g_at_n_opt_has_max_one_over_sqrt_alpha() {
    for alpha in ALPHAS {
        let n = n_opt(alpha);
        // Dense scan of [1, alpha], log-spaced.
        let max = (0..=4000)
            .map(|i| alpha.powf(f64::from(i) / 4000.0))
            .map(|z| g(n, alpha, z))
            .fold(0.0, f64::max);
        assert!(
            close(max, 1.0 / alpha.sqrt(), 1e-9),
            "alpha {alpha}: max g {max}"
        );
        assert!(close(g0(alpha), 1.0 / alpha.sqrt(), 1e-15));
        // No other n does better (n_opt is the minimiser of max_z g).
        for f in [0.5, 0.9, 1.1, 2.0] {
            let other = 1.0 + (n - 1.0) * f;
            assert!(g_max(other, alpha) >= g_max(n, alpha) * (1.0 - 1e-12));
        }
    }
}

#[test]
fn eq4_and_its_inverse_round_trip() {
    for alpha in ALPHAS {
        for i in -20..=20 {
            let xi = f64::from(i) / 20.0;
            let n = n_of_xi(xi, alpha);
            let back = xi_of_n(n, alpha);
            assert!(
                (back - xi).abs() < 1e-9,
                "alpha {alpha} xi {xi}: n {n} -> xi {back}"
            );
        }
        for n in [1.0, 1.5, n_opt(alpha), 3.0 * n_opt(alpha), 1e9] {
            let xi = xi_of_n(n, alpha);
            assert!((-1.0..=1.0).contains(&xi));
            assert!(close(n_of_xi(xi, alpha), n, 1e-6), "alpha {alpha} n {n}");
        }
    }
}

#[test]
fn xi_minus_one_zero_one_are_uniform_lispsm_psm() {
    for alpha in ALPHAS {
        assert!(n_of_xi(-1.0, alpha).is_infinite(), "uniform");
        assert!(close(n_of_xi(0.0, alpha), n_opt(alpha), 1e-14), "lispsm");
        assert!(close(n_of_xi(1.0, alpha), 1.0, 1e-14), "psm");
        // And the maxima are where Sec. 3.2 says: 1 on the near plane (uniform), g0 (LiSPSM),
        // 1 on the far plane (PSM).
        assert!(close(g(f64::INFINITY, alpha, 1.0), 1.0, 1e-14));
        assert!(close(g(1.0, alpha, alpha), 1.0, 1e-14));
        assert!(close(g_max_of_xi(0.0, alpha), g0(alpha), 1e-14));
    }
}

#[test]
fn g_max_of_xi_matches_g_at_n_of_xi() {
    for alpha in ALPHAS {
        for i in -19..=20 {
            let xi = f64::from(i) / 20.0;
            let n = n_of_xi(xi, alpha);
            assert!(
                close(g_max(n, alpha), g_max_of_xi(xi, alpha), 1e-9),
                "alpha {alpha} xi {xi}"
            );
        }
    }
}

/// Eq. 3 typed out again here, so that Eq. 5 and Eq. 7 are checked against the definition and
/// not against each other (`m_max_z_k` is built on `m_max_z`).
fn g_eq3(n: f64, alpha: f64, z: f64) -> f64 {
    if n.is_infinite() {
        1.0 / z
    } else {
        (z - 1.0 + n).powi(2) / (z * n * (n + alpha - 1.0))
    }
}

#[test]
fn eq5_and_eq7_are_k_times_the_scanned_maximum_of_eq3_on_each_subdivision() {
    // m_z(z) = (r_p / r_s) (alpha - 1) / (2 tan theta) g(z) on one subdivision of far/near
    // ratio alpha^(1/k); each of the k gets 1/k of the map, so k times its maximum. The scan
    // includes both ends, where the maximum of the convex g lies, so it is exact up to rounding.
    let (ratio, two_tan) = (0.7, 1.2);
    for alpha in ALPHAS {
        for xi in [-1.0, -0.5, 0.0, 0.3, 1.0] {
            for k in [1_u32, 2, 3, 8] {
                let alpha_k = alpha.powf(1.0 / f64::from(k));
                let n = n_of_xi(xi, alpha_k);
                let scanned = (0..=2000)
                    .map(|i| alpha_k.powf(f64::from(i) / 2000.0))
                    .map(|z| g_eq3(n, alpha_k, z))
                    .fold(0.0, f64::max);
                let want = f64::from(k) * ratio * (alpha_k - 1.0) / two_tan * scanned;
                let got = m_max_z_k(xi, alpha, k, ratio, two_tan);
                assert!(
                    close(got, want, 1e-9),
                    "alpha {alpha} xi {xi} k {k}: Eq. 7 {got}, scanned {want}"
                );
                if k == 1 {
                    let eq5 = m_max_z(xi, alpha, ratio, two_tan);
                    assert!(
                        close(eq5, want, 1e-9),
                        "alpha {alpha} xi {xi}: Eq. 5 {eq5}, scanned {want}"
                    );
                }
            }
        }
    }
}

#[test]
fn eq7_tends_to_the_log_limit_from_above() {
    for alpha in [10.0, 100.0, 1e4, 1e6] {
        for xi in [-1.0, 0.0, 0.5] {
            let limit = m_max_z_log_limit(alpha, 1.0, 1.0);
            let mut prev = f64::INFINITY;
            for k in [1, 2, 4, 8, 64, 1024, 1 << 20] {
                let m = m_max_z_k(xi, alpha, k, 1.0, 1.0);
                assert!(m >= limit * (1.0 - 1e-9), "below the limit at k {k}");
                assert!(m <= prev * (1.0 + 1e-12), "not decreasing at k {k}");
                prev = m;
            }
            assert!(
                close(prev, limit, 1e-3),
                "alpha {alpha} xi {xi}: {prev} vs {limit}"
            );
        }
    }
}

#[test]
fn eq9_is_eq8_at_the_near_plane_and_its_maximum() {
    for alpha in ALPHAS {
        for xi in [-1.0, -0.5, 0.0, 0.5, 1.0] {
            let n = n_of_xi(xi, alpha);
            let at_near = m_x(n, alpha, 1.0, 1.0);
            assert!(
                close(at_near, m_max_x(xi, alpha, 1.0), 1e-9),
                "alpha {alpha} xi {xi}"
            );
            for i in 0..=100 {
                let z = alpha.powf(f64::from(i) / 100.0);
                assert!(m_x(n, alpha, z, 1.0) <= at_near * (1.0 + 1e-12));
            }
        }
        // Eq. 9's optimum is the PSM end (the text of Sec. 4.1 says xi = -1; Eq. 9 says 1).
        assert!(close(m_max_x(1.0, alpha, 1.0), 1.0, 1e-12));
        assert!(close(m_max_x(-1.0, alpha, 1.0), alpha, 1e-12));
    }
}

#[test]
fn analysis_refuses_bad_input() {
    assert!(Analysis::new(1.0, 0.0, 1).is_err());
    assert!(Analysis::new(f64::NAN, 0.0, 1).is_err());
    assert!(Analysis::new(f64::INFINITY, 0.0, 1).is_err());
    assert!(Analysis::new(10.0, 1.5, 1).is_err());
    assert!(Analysis::new(10.0, f64::NAN, 1).is_err());
    assert!(Analysis::new(10.0, 0.0, 0).is_err());
    assert!(Analysis::new(10.0, 0.0, -3).is_err());
    let a = Analysis::new(10.0, -1.0, 2).expect("valid");
    assert!(a.n.is_none(), "n is infinite at xi = -1");
}
