//! What the still-frame sweep runs: every method's configurations, tuned with the same effort
//! (see `MethodConfig::tuned`), the scenes, angles and atlases, and small helpers of the
//! figures.

use crate::math::{Fit, Method, MethodSettings};
use crate::scene::SceneKind;

pub(super) fn parse_list<T: std::str::FromStr>(
    flag: &str,
    text: &Option<String>,
) -> Result<Option<Vec<T>>, String> {
    let Some(text) = text else {
        return Ok(None);
    };
    text.split(',')
        .map(|x| {
            x.trim()
                .parse::<T>()
                .map_err(|_| format!("--{flag}: cannot parse '{x}'"))
        })
        .collect::<Result<Vec<T>, String>>()
        .map(Some)
}

/// One method configuration of the sweep: a method with one value of each of its parameters
/// (the others at their defaults), and whether it is the method's default setting.
#[derive(Clone, Copy, Debug)]
pub(super) struct MethodConfig {
    pub(super) method: Method,
    pub(super) k: u32,
    pub(super) xi: f64,
    pub(super) lambda: f64,
    pub(super) tsm_focus: f64,
    /// Pages inside the method's subdivisions (virtual shadow maps are always paged).
    pub(super) pages: bool,
    /// Virtual shadow maps' page side, texels.
    pub(super) page_texels: u32,
    /// Pages inside the other methods: tiles per side.
    pub(super) page_grid: u32,
    /// SSM: one xi for every face (the tuned configurations, as the paper's), not the
    /// default's warp chosen per face.
    pub(super) one_xi: bool,
    pub(super) default: bool,
}

impl MethodConfig {
    /// The default settings of each method, as a user gets them: LiSPSM xi 0 (Wimmer's
    /// n_opt), TSM focus 0.7 (of log depth), cascades up to k 4 with lambda 0.7, zpw the same
    /// slabs with xi 0 in each, SSM up to k 8 with xi 0 or weaker per face. Every method
    /// leaves out splits that do not pay and falls back to the uniform map where that is
    /// predicted better (`MethodSettings::adaptive`).
    pub(super) fn default_of(method: Method) -> Self {
        let d = MethodSettings::default_for(method);
        Self {
            method,
            k: d.k,
            xi: 0.0,
            lambda: d.lambda,
            tsm_focus: d.tsm_focus,
            pages: d.pages,
            page_texels: d.page_texels,
            page_grid: d.page_grid,
            one_xi: d.one_xi,
            default: true,
        }
    }

    /// Whether these are its method's default settings with pages switched on (the paged
    /// default of a method of rectangles: SSM's with `pages=1`).
    pub(super) fn default_paged(&self) -> bool {
        let d = Self::default_of(self.method);
        self.pages
            && !d.pages
            && !self.method.always_paged()
            && self.same_settings(&Self { pages: true, ..d })
    }

    /// Whether `self` and `other` ask for the same settings (whether either is a default
    /// aside).
    fn same_settings(&self, other: &Self) -> bool {
        self.method == other.method
            && self.k == other.k
            && self.xi == other.xi
            && self.lambda == other.lambda
            && self.tsm_focus == other.tsm_focus
            && self.pages == other.pages
            && self.page_texels == other.page_texels
            && self.page_grid == other.page_grid
            && self.one_xi == other.one_xi
    }

    /// Whether its plans are paged (they need the pixels: fitted to the samples only).
    pub(super) fn paged(&self) -> bool {
        self.pages || self.method.always_paged()
    }

    /// Its settings at `atlas`.
    pub(super) fn settings(&self, atlas: u32) -> MethodSettings {
        MethodSettings {
            method: self.method,
            k: self.k,
            xi: self.xi,
            lambda: self.lambda,
            tsm_focus: self.tsm_focus,
            atlas_size: atlas,
            pages: self.pages,
            page_texels: self.page_texels,
            page_grid: self.page_grid,
            one_xi: self.one_xi,
            ..Default::default()
        }
    }

    /// The settings a fair sweep tries for each method: each method's parameters over a range
    /// of comparable size (uniform has none). `quick`: the defaults and a few more.
    pub(super) fn tuned(quick: bool) -> Vec<Self> {
        let mut out: Vec<Self> = Method::ALL.iter().map(|&m| Self::default_of(m)).collect();
        // The tuned settings: SSM with one xi for every face, as the paper's.
        let other = |m: Method| Self {
            default: false,
            one_xi: m == Method::Ssm,
            ..Self::default_of(m)
        };
        let push = |out: &mut Vec<Self>, c: Self| {
            if !out.iter().any(|a| a.same_settings(&c)) {
                out.push(c);
            }
        };
        let (xis, focuses, cascade_k, ssm_k): (&[f64], &[f64], &[u32], &[u32]) = if quick {
            (&[0.5], &[0.6], &[8], &[1])
        } else {
            (
                &[-0.5, -0.25, 0.0, 0.25, 0.5],
                &[0.5, 0.6, 0.65, 0.75, 0.8],
                &[2, 3, 4, 6, 8],
                &[1, 2, 3, 4, 8],
            )
        };
        for &xi in xis {
            push(
                &mut out,
                Self {
                    xi,
                    ..other(Method::Lispsm)
                },
            );
        }
        for &tsm_focus in focuses {
            push(
                &mut out,
                Self {
                    tsm_focus,
                    ..other(Method::Tsm)
                },
            );
        }
        let lambdas: &[f64] = if quick { &[0.9] } else { &[0.5, 0.75, 0.95] };
        for &k in cascade_k {
            for &lambda in lambdas {
                push(
                    &mut out,
                    Self {
                        k,
                        lambda,
                        ..other(Method::Cascades)
                    },
                );
            }
        }
        // zpw: the cascades' k and lambda, each with the warp's xi (k 2..8 x lambda x xi).
        let zpw_xi: &[f64] = if quick { &[0.0] } else { &[-0.5, 0.0, 0.5] };
        for &k in cascade_k {
            for &lambda in lambdas {
                for &xi in zpw_xi {
                    push(
                        &mut out,
                        Self {
                            k,
                            lambda,
                            xi,
                            ..other(Method::Zpw)
                        },
                    );
                }
            }
        }
        // SSM: the quick sweep holds the paper's (k 3, xi 0) and the best candidates of the
        // full one (k 8, xi 0 and -0.5), so that it shows whether the default loses to them.
        let ssm_pairs: Vec<(u32, f64)> = if quick {
            vec![(1, 0.0), (3, 0.0), (8, 0.0), (8, -0.5)]
        } else {
            let xis = [-0.5, 0.0, 0.5];
            ssm_k.iter().flat_map(|&k| xis.map(|xi| (k, xi))).collect()
        };
        for (k, xi) in ssm_pairs {
            push(
                &mut out,
                Self {
                    k,
                    xi,
                    ..other(Method::Ssm)
                },
            );
        }
        paged_configs(quick, &mut out, &push);
        out
    }
}

/// The paged configurations, tuned with the same effort: virtual shadow maps' page side
/// (its level scale is the pool's to decide, searched per frame); pages inside SSM at its
/// settings, and inside cascades and zpw at theirs (the others' single maps gain least).
fn paged_configs(
    quick: bool,
    out: &mut Vec<MethodConfig>,
    push: &dyn Fn(&mut Vec<MethodConfig>, MethodConfig),
) {
    let other = |m: Method| MethodConfig {
        default: false,
        ..MethodConfig::default_of(m)
    };
    let sides: &[u32] = if quick { &[16, 64] } else { &[8, 16, 64] };
    for &page_texels in sides {
        push(
            out,
            MethodConfig {
                page_texels,
                ..other(Method::Vsm)
            },
        );
    }
    // SSM's pages: the paper's k at a grid of 8 (few pages, few draw calls), the default
    // (k 8, the warp per face) at 16, and the k and xi of the best plans of rectangles at 16;
    // (k, xi, grid, one xi for every face).
    let ssm: &[(u32, f64, u32, bool)] = if quick {
        &[(3, 0.0, 8, true), (8, 0.0, 16, false), (8, -0.5, 16, true)]
    } else {
        &[
            (1, 0.0, 16, true),
            (3, -0.5, 16, true),
            (3, 0.0, 8, true),
            (3, 0.0, 16, true),
            (3, 0.0, 32, true),
            (3, 0.5, 16, true),
            (8, 0.0, 8, false),
            (8, 0.0, 16, false),
            (8, -0.5, 16, true),
        ]
    };
    for &(k, xi, page_grid, one_xi) in ssm {
        push(
            out,
            MethodConfig {
                k,
                xi,
                pages: true,
                page_grid,
                one_xi,
                ..other(Method::Ssm)
            },
        );
    }
    let warped: &[Method] = if quick {
        &[]
    } else {
        &[Method::Cascades, Method::Zpw, Method::Tsm]
    };
    for &m in warped {
        push(
            out,
            MethodConfig {
                pages: true,
                ..other(m)
            },
        );
    }
}

pub(super) fn median(v: &mut [f64]) -> f64 {
    v.sort_by(f64::total_cmp);
    if v.is_empty() { 0.0 } else { v[v.len() / 2] }
}

pub(super) fn range(v: &[f64]) -> (f64, f64) {
    v.iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), x| {
            (a.min(*x), b.max(*x))
        })
}

/// What a sweep runs, and how each configuration is timed.
pub(in crate::platform) struct Sweep {
    pub(super) scenes: Vec<SceneKind>,
    pub(super) methods: Vec<MethodConfig>,
    pub(super) atlases: Vec<u32>,
    pub(super) angles: Vec<f64>,
    pub(super) size: (u32, u32),
    pub(super) warmup: usize,
    pub(super) frames: usize,
    /// What every configuration is fitted to, each in turn; the first is the default's.
    pub(super) fits: Vec<Fit>,
}

impl Sweep {
    /// A sweep of nothing, timed as given: what [`super::measure_one`] needs of it for one
    /// configuration at a time (`ssm paper`).
    pub(in crate::platform) fn timing(size: (u32, u32), warmup: usize, frames: usize) -> Self {
        Self {
            scenes: Vec::new(),
            methods: Vec::new(),
            atlases: Vec::new(),
            angles: Vec::new(),
            size,
            warmup,
            frames,
            fits: vec![Fit::Visible],
        }
    }
}

pub(super) fn sweep(quick: bool) -> Sweep {
    let methods = MethodConfig::tuned(quick);
    if quick {
        return Sweep {
            scenes: vec![SceneKind::City, SceneKind::Forest],
            methods,
            atlases: vec![1024],
            angles: vec![5.0, 45.0, 90.0],
            size: (256, 192),
            warmup: 1,
            frames: 3,
            fits: vec![Fit::Samples, Fit::Visible],
        };
    }
    Sweep {
        scenes: SceneKind::ALL.to_vec(),
        methods,
        atlases: vec![512, 1024, 2048, 4096],
        angles: vec![0.0, 5.0, 15.0, 45.0, 90.0, 135.0, 180.0],
        size: (512, 384),
        warmup: 2,
        frames: 5,
        fits: vec![Fit::Samples, Fit::Visible],
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The paged default of each method of rectangles swept with pages: one each, its
    /// defaults with pages switched on (SSM's in the quick sweep; the full one pages cascades,
    /// zpw and TSM too), never a default of rectangles nor virtual shadow maps.
    #[test]
    fn each_paged_method_has_one_paged_default() {
        for (quick, methods) in [
            (true, vec![Method::Ssm]),
            (
                false,
                vec![Method::Tsm, Method::Cascades, Method::Zpw, Method::Ssm],
            ),
        ] {
            let configs = MethodConfig::tuned(quick);
            let mut paged: Vec<Method> = configs
                .iter()
                .filter(|c| c.default_paged())
                .map(|c| c.method)
                .collect();
            paged.sort_by_key(|m| Method::ALL.iter().position(|x| x == m));
            let mut want = methods.clone();
            want.sort_by_key(|m| Method::ALL.iter().position(|x| x == m));
            assert_eq!(paged, want, "quick {quick}");
            for c in configs.iter().filter(|c| c.default_paged()) {
                let d = MethodConfig::default_of(c.method);
                assert!(c.pages && !c.default && c.page_grid == d.page_grid && c.k == d.k);
                assert!(c.same_settings(&MethodConfig { pages: true, ..d }));
            }
        }
    }
}
