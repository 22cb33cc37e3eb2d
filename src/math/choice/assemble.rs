//! A method's drafts made subdivisions: laid out (the rows above the fallback's strip,
//! cascades packed as SSM's rectangles are), assembled into their `clip_from_world`, and
//! predicted.

use glam::{DMat3, DMat4, DVec3, DVec4};

use crate::math::build::context::{Context, Draft};
use crate::math::error::predict;
use crate::math::methods::{cascades, single, snapped, ssm, vsm};
use crate::math::plan::atlas::AtlasRect;
use crate::math::plan::output::{PredictedError, Subdivision};
use crate::math::plan::settings::Method;

/// The rectangles laid out over the whole atlas moved into the rows above the fallback's
/// strip (rows scaled by `(R - c) / R`, rounded down: rectangles disjoint before are disjoint
/// after, as the map of rows is monotone). Where a rectangle would lose its last row the
/// rectangles are left as they are, and the plan gets no fallback ([`with_fallback`] finds
/// the strip taken).
pub(super) fn squeezed(ctx: &Context, rects: Vec<AtlasRect>) -> Vec<AtlasRect> {
    let (r, c) = (u64::from(ctx.settings.atlas_size), u64::from(ctx.reserved));
    if c == 0 {
        return rects;
    }
    let row = |y: u32| (u64::from(y) * (r - c) / r) as u32;
    let out: Vec<AtlasRect> = rects
        .iter()
        .map(|a| {
            let (y0, y1) = (row(a.y), row(a.y + a.h));
            AtlasRect {
                y: y0,
                h: y1 - y0,
                ..*a
            }
        })
        .collect();
    if out.iter().any(|a| a.h == 0) {
        rects
    } else {
        out
    }
}

/// The largest of one predicted figure over the subdivisions (0 when there are none).
pub(super) fn max_of(subs: &[Subdivision], f: impl Fn(&PredictedError) -> f64) -> f64 {
    subs.iter().map(|s| f(&s.predicted)).fold(0.0, f64::max)
}

pub(super) fn max_m(subs: &[Subdivision]) -> f64 {
    max_of(subs, |p| p.m_max)
}

/// The subdivisions of `ctx.settings` as they are: drafts, layout, predicted errors.
pub(super) fn build_method(ctx: &Context) -> Vec<Subdivision> {
    let settings = &ctx.settings;
    if settings.stable && matches!(settings.method, Method::Uniform | Method::Cascades) {
        let (drafts, rects) = snapped::snapped_maps(ctx);
        return assemble_all(ctx, drafts, rects);
    }
    let (drafts, rects) = match settings.method {
        Method::Uniform | Method::Lispsm | Method::Tsm => {
            let r = settings.atlas_size;
            (
                vec![single::build(ctx)],
                vec![AtlasRect {
                    x: 0,
                    y: 0,
                    w: r,
                    h: r,
                }],
            )
        }
        Method::Cascades | Method::Zpw => {
            let (drafts, rects) = cascades::build(ctx, true);
            let rects = squeezed(ctx, rects);
            let s = &ctx.settings;
            let (drafts, on_grid) = if s.method == Method::Zpw && s.adaptive && s.predict {
                unwarped_where_better(ctx, drafts, &rects)
            } else {
                (drafts, None)
            };
            return packed_cascades(ctx, drafts, rects, on_grid);
        }
        Method::Ssm => ssm::build(ctx),
        // Virtual rectangles: never squeezed, never packed (the pages are).
        Method::Vsm => {
            let (drafts, rects, _) = vsm::build(ctx);
            return assemble_all(ctx, drafts, rects);
        }
    };
    assemble_all(ctx, drafts, squeezed(ctx, rects))
}

fn assemble_all(ctx: &Context, drafts: Vec<Draft>, rects: Vec<AtlasRect>) -> Vec<Subdivision> {
    let mut subdivisions = assembled(ctx, drafts, rects);
    predict_all(ctx, &mut subdivisions);
    subdivisions
}

/// The drafts in their rectangles, not predicted (see [`assemble`]).
pub(super) fn assembled(
    ctx: &Context,
    drafts: Vec<Draft>,
    rects: Vec<AtlasRect>,
) -> Vec<Subdivision> {
    drafts
        .into_iter()
        .zip(rects)
        .map(|(draft, rect)| assemble(ctx, draft, rect))
        .collect()
}

/// The predicted maxima of assembled subdivisions (see [`predict::predict`]).
pub(super) fn predict_all(ctx: &Context, subdivisions: &mut [Subdivision]) {
    if ctx.settings.predict {
        predict::predict(
            &ctx.prediction,
            &ctx.basis,
            &ctx.fitted,
            ctx.settings.atlas_size,
            subdivisions,
        );
    } else {
        for s in subdivisions.iter_mut() {
            // The closed form where there is one (SSM), else nothing predicted.
            s.predicted.m_max = s.predicted.m_max_paper;
        }
    }
}

/// `zpw`'s uniform fallback per slab: each slab keeps its LiSPSM warp unless its orthographic
/// map is predicted lower on the same grid cell (the slabs of both builds are the same, in the
/// same order: emptiness does not depend on the warp). Also returns the kept slabs assembled
/// on the grid, predicted (`None` where nothing was compared).
fn unwarped_where_better(
    ctx: &Context,
    warped: Vec<Draft>,
    grid: &[AtlasRect],
) -> (Vec<Draft>, Option<Vec<Subdivision>>) {
    if warped.iter().all(|d| d.n.is_none()) {
        return (warped, None);
    }
    let plain = cascades::unwarped(ctx, &warped);
    let with = assemble_all(ctx, warped.clone(), grid.to_vec());
    let without = assemble_all(ctx, plain.clone(), grid.to_vec());
    let (drafts, on_grid) = warped
        .into_iter()
        .zip(plain)
        .zip(with.into_iter().zip(without))
        .map(|((w, p), (sw, sp))| {
            if sp.predicted.m_max < sw.predicted.m_max {
                (p, sp)
            } else {
                (w, sw)
            }
        })
        .unzip();
    (drafts, Some(on_grid))
}

/// Cascades in equal grid cells, or packed at the smallest common error as SSM's rectangles
/// are ([`crate::math::build::layout::pack`]), whichever predicts the lower maximum. A cascade is an
/// orthographic map (texels unsheared), so its demand at unit resolution along each atlas
/// axis is its predicted error there times the cell's side.
fn packed_cascades(
    ctx: &Context,
    drafts: Vec<Draft>,
    grid: Vec<AtlasRect>,
    on_grid: Option<Vec<Subdivision>>,
) -> Vec<Subdivision> {
    if !ctx.settings.predict {
        // The packing reads the predicted errors.
        return assemble_all(ctx, drafts, grid);
    }
    let on_grid = on_grid.unwrap_or_else(|| assemble_all(ctx, drafts.clone(), grid));
    let demands: Vec<(f64, f64)> = on_grid
        .iter()
        .map(|s| {
            (
                s.predicted.m_x * f64::from(s.rect.w),
                s.predicted.m_y * f64::from(s.rect.h),
            )
        })
        .collect();
    let Some(placed) = ctx.pack(&demands) else {
        return on_grid;
    };
    let (rects, turned): (Vec<AtlasRect>, Vec<bool>) = placed.into_iter().unzip();
    let placed: Vec<(AtlasRect, bool)> = squeezed(ctx, rects).into_iter().zip(turned).collect();
    // The per-axis maxima on the packed rectangle are the grid cell's rescaled, exactly: a
    // texel's width along an atlas axis is inversely proportional to the rectangle's side
    // along it, at every point (`unit_error` is that figure at unit resolution, as SSM's).
    let (rects, drafts): (Vec<AtlasRect>, Vec<Draft>) = placed
        .into_iter()
        .zip(drafts)
        .zip(&demands)
        .map(|(((rect, transposed), d), unit)| {
            let unit_error = Some(*unit);
            (
                rect,
                Draft {
                    transposed,
                    unit_error,
                    ..d
                },
            )
        })
        .unzip();
    let packed = assemble_all(ctx, drafts, rects);
    if max_m(&packed) < max_m(&on_grid) {
        packed
    } else {
        on_grid
    }
}

/// Turns a draft into a subdivision: atlas-rect transform and the depth row.
pub(super) fn assemble(ctx: &Context, draft: Draft, rect: AtlasRect) -> Subdivision {
    let r = f64::from(ctx.settings.atlas_size);
    // Unit square (a, s) -> atlas NDC: x = 2 (x0 + a w) / R - 1, y = 1 - 2 (y0 + s h) / R.
    // Turned: x = 2 (x0 + s w) / R - 1, y = 1 - 2 (y0 + a h) / R.
    let (a_col, s_col) = if draft.transposed {
        (
            DVec3::new(0.0, -2.0 * f64::from(rect.h) / r, 0.0),
            DVec3::new(2.0 * f64::from(rect.w) / r, 0.0, 0.0),
        )
    } else {
        (
            DVec3::new(2.0 * f64::from(rect.w) / r, 0.0, 0.0),
            DVec3::new(0.0, -2.0 * f64::from(rect.h) / r, 0.0),
        )
    };
    let to_ndc = DMat3::from_cols(
        a_col,
        s_col,
        DVec3::new(
            2.0 * f64::from(rect.x) / r - 1.0,
            1.0 - 2.0 * f64::from(rect.y) / r,
            1.0,
        ),
    );
    let h = to_ndc * draft.h;
    // Linear light depth, *not* divided by W (see `Subdivision::clip_from_world`).
    let depth_span = (ctx.w_max - ctx.w_min).max(1e-9 * ctx.fitted.far);
    let kappa = 1.0 / depth_span;
    // Rows of the light-space matrix (u, v, w, 1) -> clip.
    let rows = [
        DVec4::new(h.x_axis.x, h.y_axis.x, 0.0, h.z_axis.x),
        DVec4::new(h.x_axis.y, h.y_axis.y, 0.0, h.z_axis.y),
        DVec4::new(0.0, 0.0, kappa, -kappa * ctx.w_min),
        DVec4::new(h.x_axis.z, h.y_axis.z, 0.0, h.z_axis.z),
    ];
    let clip_from_light = DMat4::from_cols(rows[0], rows[1], rows[2], rows[3]).transpose();
    let unit = draft.unit_error;
    Subdivision {
        region: draft.region,
        clip_from_world: clip_from_light * ctx.basis.light_from_world(),
        rect,
        transposed: draft.transposed,
        planes: draft.planes,
        ls_region: draft.ls_region,
        alpha: draft.alpha,
        n: draft.n,
        predicted: match unit {
            Some((et, es)) => {
                let (ex, ey) = if draft.transposed { (es, et) } else { (et, es) };
                let m_x = ex / f64::from(rect.w);
                let m_y = ey / f64::from(rect.h);
                PredictedError {
                    m_x,
                    m_y,
                    m_max_paper: m_x.max(m_y),
                    m_max: m_x.max(m_y),
                    analytic: true,
                }
            }
            None => PredictedError {
                m_x: 0.0,
                m_y: 0.0,
                m_max_paper: 0.0,
                m_max: 0.0,
                analytic: false,
            },
        },
    }
}
