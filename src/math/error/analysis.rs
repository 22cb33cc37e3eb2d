//! Section 3 of the paper: the error distribution function of a perspective warp and its
//! reparameterisation by `xi`, in the paper's canonical 2D setting.
//!
//! Canonical setting (paper, Fig. 3): the light is perpendicular to the view direction, the view
//! frustum's near plane is at depth 1 and its far plane at `alpha` (= far / near). A warp is a
//! perspective projection whose centre of projection `c` lies `n` units in front of the near plane
//! (at depth `1 - n`), with its near and far planes on the camera's. `n = 1` is the perspective
//! shadow map (PSM) end, `n = infinity` the uniform (orthographic) shadow map.
//!
//! All functions here are free of the resolution factor `r_p / r_s` and of `2 tan(theta)`
//! except where a parameter says otherwise; they are exact closed forms, f64 throughout.
//!
//! Two places where the paper's text and its equations disagree, resolved by the equations:
//! - Below Eq. 4 the text says the maximum of `g` is taken "with z = alpha for xi <= 0 and z = 1 for
//!   xi > 0". It is the other way round: for `n >= n_opt` (`xi <= 0`) the maximum is on the near
//!   plane, `z = 1`, and for `xi > 0` on the far plane. At the ends the text names, `g` takes the
//!   *smaller* of its two end values, not Eq. 5 (for `xi = -0.5`, `alpha = 100`: 0.018 against
//!   Eq. 5's 0.55); Eq. 5 is `g` at the ends named here (tested below).
//! - Section 4.1 says the x error is optimal "when xi = -1 ... as in PSMs". Eq. 9 gives `alpha` at
//!   `xi = -1` (uniform) and `1` at `xi = 1` (PSM): the optimum is at `xi = 1`. We follow Eq. 9.

/// Error distribution function `g(z)` of a warp with parameter `n` (Eq. 3):
/// `g = (z - 1 + n)^2 / (z n (n + alpha - 1))`.
///
/// `n = infinity` (uniform) is taken as its limit: `(z - 1 + n)^2 / (n (n + alpha - 1)) -> 1`, so
/// `g -> 1 / z`.
pub fn g(n: f64, alpha: f64, z: f64) -> f64 {
    if n.is_infinite() {
        return 1.0 / z;
    }
    let zp = z - 1.0 + n;
    zp * zp / (z * n * (n + alpha - 1.0))
}

/// `max_z g` over the frustum `z in [1, alpha]`.
///
/// `(z + n - 1)^2 / z` is convex for `z > 0`, so the maximum is on the near or the far plane.
pub fn g_max(n: f64, alpha: f64) -> f64 {
    g(n, alpha, 1.0).max(g(n, alpha, alpha))
}

/// `g0 = min_n max_z g = 1 / sqrt(alpha)`: the best any single perspective warp can do (Sec. 3.1).
pub fn g0(alpha: f64) -> f64 {
    1.0 / alpha.sqrt()
}

/// `n_opt = 1 + sqrt(alpha)`: the LiSPSM optimum, where `max_z g = g0` (Sec. 3.1).
pub fn n_opt(alpha: f64) -> f64 {
    1.0 + alpha.sqrt()
}

/// `n(xi)`, Eq. 4. `xi = -1` gives `n = infinity` (uniform), `xi = 0` gives `n_opt` (LiSPSM),
/// `xi = 1` gives `n = 1` (PSM).
pub fn n_of_xi(xi: f64, alpha: f64) -> f64 {
    let sa = alpha.sqrt();
    if xi <= 0.0 {
        if xi <= -1.0 {
            return f64::INFINITY;
        }
        (sa + 1.0 - xi * (alpha - 1.0)) / (xi + 1.0)
    } else {
        (sa + 1.0) / (xi * sa + 1.0)
    }
}

/// The inverse of Eq. 4 (Sec. 3.2): `xi(n)`, with `xi(infinity) = -1`.
pub fn xi_of_n(n: f64, alpha: f64) -> f64 {
    if n.is_infinite() {
        return -1.0;
    }
    let sa = alpha.sqrt();
    if n >= n_opt(alpha) {
        (sa - n + 1.0) / (n + alpha - 1.0)
    } else {
        (sa - n + 1.0) / (n * sa)
    }
}

/// `max_z g` as a function of `xi`: `(1 + |xi| (sqrt(alpha) - 1)) / sqrt(alpha)` (Eq. 5 without
/// the resolution and frustum factors).
pub fn g_max_of_xi(xi: f64, alpha: f64) -> f64 {
    let sa = alpha.sqrt();
    (1.0 + xi.abs() * (sa - 1.0)) / sa
}

/// Maximum z error over the whole frustum, Eq. 5:
/// `m_max = (r_p / r_s) (alpha - 1) / (2 tan theta) (1 + |xi| (sqrt(alpha) - 1)) / sqrt(alpha)`.
///
/// `resolution_ratio` is `r_p / r_s`, `two_tan_theta` is `2 tan(theta)`.
pub fn m_max_z(xi: f64, alpha: f64, resolution_ratio: f64, two_tan_theta: f64) -> f64 {
    resolution_ratio * (alpha - 1.0) / two_tan_theta * g_max_of_xi(xi, alpha)
}

/// Maximum z error with `k` self-similar face subdivisions, Eq. 7: each subdivision has far/near
/// ratio `alpha^(1/k)` and gets `1/k` of the shadow map (Eq. 6), so
/// `m_max = k (r_p / r_s) (alpha^(1/k) - 1) / (2 tan theta) g_max(xi, alpha^(1/k))`.
/// With `k = 1` this is Eq. 5.
pub fn m_max_z_k(xi: f64, alpha: f64, k: u32, resolution_ratio: f64, two_tan_theta: f64) -> f64 {
    let kf = f64::from(k.max(1));
    let alpha_k = alpha.powf(1.0 / kf);
    kf * m_max_z(xi, alpha_k, resolution_ratio, two_tan_theta)
}

/// The limit of Eq. 7 as `k -> infinity` (with the resolution factors equal to 1): since
/// `k (alpha^(1/k) - 1) -> ln(alpha)` and `g_max(xi, alpha^(1/k)) -> 1`, it is
/// `(r_p / r_s) ln(alpha) / (2 tan theta)`: the logarithmic parameterisation of Sec. 3.1.
pub fn m_max_z_log_limit(alpha: f64, resolution_ratio: f64, two_tan_theta: f64) -> f64 {
    resolution_ratio * alpha.ln() / two_tan_theta
}

/// The x error at depth `z` for a warp with parameter `n`, Eq. 8:
/// `m_x = (r_p / r_t) alpha (n + z - 1) / (z (n + alpha - 1))`.
pub fn m_x(n: f64, alpha: f64, z: f64, resolution_ratio: f64) -> f64 {
    if n.is_infinite() {
        return resolution_ratio * alpha / z;
    }
    resolution_ratio * alpha * (n + z - 1.0) / (z * (n + alpha - 1.0))
}

/// Maximum x error, Eq. 9 (on the near plane, `z = 1`):
/// `(r_p / r_t) alpha (1 - xi (sqrt(alpha) - 1)) / sqrt(alpha)` for `xi <= 0`,
/// `(r_p / r_t) alpha / (sqrt(alpha) (1 + xi (sqrt(alpha) - 1)))` for `xi > 0`.
pub fn m_max_x(xi: f64, alpha: f64, resolution_ratio: f64) -> f64 {
    let sa = alpha.sqrt();
    let shape = if xi <= 0.0 {
        (1.0 - xi * (sa - 1.0)) / sa
    } else {
        1.0 / (sa * (1.0 + xi * (sa - 1.0)))
    };
    resolution_ratio * alpha * shape
}

/// The record `ssm analyze` prints: the section 3 quantities for one face subdivision of a
/// frustum with far/near ratio `alpha` split `k` times, with unit resolution factors and
/// `2 tan(theta) = 1`.
#[derive(Clone, Debug, serde::Serialize)]
pub struct Analysis {
    /// Far/near ratio of the whole frustum.
    pub alpha: f64,
    /// Warp parameter.
    pub xi: f64,
    /// Number of face subdivisions.
    pub k: u32,
    /// Eq. 4 for one face subdivision (`alpha^(1/k)`); `None` (JSON null) when infinite.
    pub n: Option<f64>,
    /// `1 + sqrt(alpha^(1/k))`.
    pub n_opt: f64,
    /// `1 / sqrt(alpha^(1/k))`.
    pub g0: f64,
    /// Eq. 7 for all `k` subdivisions together.
    pub m_max_z: f64,
    /// Eq. 9 for one face subdivision.
    pub m_max_x: f64,
    /// The `k -> infinity` limit of `m_max_z`: `ln(alpha)`.
    pub log_limit: f64,
}

/// Why a set of analysis parameters was refused.
#[derive(Clone, Debug, PartialEq)]
pub enum AnalysisError {
    /// `alpha` must be a finite number greater than 1.
    Alpha(f64),
    /// `xi` must be a finite number in `[-1, 1]`.
    Xi(f64),
    /// `k` must be at least 1.
    K(i64),
}

impl std::fmt::Display for AnalysisError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Self::Alpha(a) => write!(f, "--alpha must be a finite number > 1 (got {a})"),
            Self::Xi(x) => write!(f, "--xi must be a finite number in [-1, 1] (got {x})"),
            Self::K(k) => write!(f, "--k must be an integer >= 1 (got {k})"),
        }
    }
}

impl std::error::Error for AnalysisError {}

impl Analysis {
    /// Evaluates the section 3 quantities, refusing parameters outside their domain.
    pub fn new(alpha: f64, xi: f64, k: i64) -> Result<Self, AnalysisError> {
        if !(alpha.is_finite() && alpha > 1.0) {
            return Err(AnalysisError::Alpha(alpha));
        }
        if !(xi.is_finite() && (-1.0..=1.0).contains(&xi)) {
            return Err(AnalysisError::Xi(xi));
        }
        let k = u32::try_from(k)
            .ok()
            .filter(|&k| k >= 1)
            .ok_or(AnalysisError::K(k))?;
        let alpha_k = alpha.powf(1.0 / f64::from(k));
        let n = n_of_xi(xi, alpha_k);
        Ok(Self {
            alpha,
            xi,
            k,
            n: n.is_finite().then_some(n),
            n_opt: n_opt(alpha_k),
            g0: g0(alpha_k),
            m_max_z: m_max_z_k(xi, alpha, k, 1.0, 1.0),
            m_max_x: m_max_x(xi, alpha_k, 1.0),
            log_limit: m_max_z_log_limit(alpha, 1.0, 1.0),
        })
    }
}

#[cfg(test)]
mod tests {

    #[test]
    fn eq5_is_g_at_the_near_plane_for_xi_below_0_and_not_at_the_ends_the_text_names() {
        for alpha in [10.0, 100.0, 1000.0] {
            for xi in [-0.9, -0.5, -0.1, 0.1, 0.5, 0.9] {
                let n = n_of_xi(xi, alpha);
                let (ours, text) = if xi <= 0.0 {
                    (1.0, alpha)
                } else {
                    (alpha, 1.0)
                };
                let eq5 = g_max_of_xi(xi, alpha);
                assert!(
                    (g(n, alpha, ours) - eq5).abs() <= 1e-12 * eq5,
                    "{xi} {alpha}"
                );
                assert!(g(n, alpha, text) < eq5 * (1.0 - 1e-3), "{xi} {alpha}");
            }
        }
    }

    use super::*;

    #[test]
    fn g_is_one_at_the_ends_for_psm_and_uniform() {
        let alpha = 50.0;
        // n = 1 (PSM): g = 1 on the far plane.
        assert!((g(1.0, alpha, alpha) - 1.0).abs() < 1e-12);
        // n = infinity (uniform): g = 1 on the near plane.
        assert!((g(f64::INFINITY, alpha, 1.0) - 1.0).abs() < 1e-12);
        assert!((g(1e12, alpha, 1.0) - 1.0).abs() < 1e-9);
    }
}
