//! Beyond the TR: texels only where pixels need them. The TR's related work sets adaptive
//! shadow maps aside ("a hierarchy of small shadow maps to allocate resolution where it is
//! required [...] but performance can be slow"); this section places their descendants at the
//! TR's memory: pages inside SSM's own subdivisions (matched to the pixels' need) and virtual
//! shadow maps (clipmap levels of fixed pages, each over its depth slab's receivers), against
//! the paper's SSM.

use super::claim::{Claim, Rule};
use super::measure::Ctx;
use super::more::{claim_angles, claim_scenes};
use super::section::{Section, Table, geomean, num};
use crate::math::{Fit, Method, MethodSettings};
use crate::platform::bench::Record;

/// The rows of one cell: the paper's SSM as the TR fits it, SSM's default of rectangles and
/// paged (both fitted to the pixels, as pages must be), and virtual shadow maps.
fn configs() -> [(&'static str, MethodSettings, Fit); 4] {
    let atlas = 1024;
    let ssm = MethodSettings {
        atlas_size: atlas,
        ..MethodSettings::default_for(Method::Ssm)
    };
    [
        (
            "paper's SSM (k 3, one xi), visible depth",
            MethodSettings {
                atlas_size: atlas,
                ..MethodSettings::paper_ssm()
            },
            Fit::Visible,
        ),
        ("SSM default, rectangles", ssm, Fit::Samples),
        (
            "SSM default, pages",
            MethodSettings { pages: true, ..ssm },
            Fit::Samples,
        ),
        (
            "vsm (pages of 32)",
            MethodSettings {
                atlas_size: atlas,
                ..MethodSettings::default_for(Method::Vsm)
            },
            Fit::Samples,
        ),
    ]
}

/// One row of the table.
fn row(kind: &str, angle: f64, name: &str, r: &Record, paper: &Record) -> Vec<String> {
    let p = r.pages.as_ref();
    vec![
        kind.into(),
        num(angle),
        name.into(),
        num(r.max_m),
        num(r.storage),
        num(r.storage_unseen),
        num(r.storage_spread),
        num(r.frame_ms / paper.frame_ms),
        r.shadow_draws.to_string(),
        p.map_or("-".into(), |p| p.pages.to_string()),
        p.map_or("-".into(), |p| num(p.pool_use)),
        p.map_or("-".into(), |p| num(p.fallback_share)),
    ]
}

/// The section: each cell's four rows, and claims on max error and frame time against the
/// paper's SSM (geometric means over the cells).
pub(super) fn pages(ctx: &mut Ctx) -> Result<Section, String> {
    let mut table = Table::new(&[
        "scene",
        "angle",
        "method",
        "max m",
        "S",
        "unseen",
        "spread",
        "frame over paper's SSM",
        "shadow draws",
        "pages",
        "pool use",
        "fallback share",
    ]);
    let (mut paged, mut vsm, mut cost, mut rects) =
        (Vec::new(), Vec::new(), Vec::new(), Vec::new());
    let angles = claim_angles(ctx.quick);
    for kind in claim_scenes(ctx.quick) {
        for &angle in angles {
            let mut rs = Vec::new();
            for (_, settings, fit) in configs() {
                rs.push(ctx.measure_fit(kind, Some(angle), settings, fit)?.record);
            }
            for ((name, _, _), r) in configs().iter().zip(&rs) {
                table.row(row(kind.name(), angle, name, r, &rs[0]));
            }
            rects.push(rs[0].max_m / rs[1].max_m);
            paged.push(rs[0].max_m / rs[2].max_m);
            vsm.push(rs[0].max_m / rs[3].max_m);
            cost.push(rs[2].frame_ms / rs[0].frame_ms);
        }
    }
    let claims = vec![
        Claim::new("pages", "Pages inside SSM's subdivisions lower max error below the paper's SSM at equal memory (paper's SSM over SSM's paged default)", Rule::Side, 1.0, geomean(&paged))
            .why("Texels only where pixels need them, inside SSM's warped subdivisions, lower the largest error at the same atlas.", "SSM's paged default does not lower max m below the paper's SSM in our cells."),
        Claim::new("pages", "Virtual shadow maps lower max error below the paper's SSM at equal memory (paper's SSM over vsm)", Rule::Side, 1.0, geomean(&vsm))
            .why("Clipmap levels of fixed pages, only where pixels look, beat the TR's rectangles at the same atlas.", "The paper's SSM keeps a lower max m than virtual shadow maps in our cells."),
        Claim::new("pages", "SSM's default of rectangles (k <= 8, a warp per face) lowers max error below the paper's SSM (paper's SSM over it)", Rule::Side, 1.0, geomean(&rects))
            .why("Searching more splits and weaker warps per face, and fitting to the pixels, pays.", "The paper's k <= 3 with one xi is as good as our default in our cells."),
        Claim::new("pages", "Allocating resolution where it is required is slow (paged SSM's frame over the paper's SSM's)", Rule::Side, 1.0, geomean(&cost))
            .why("Paged frames cost more than the paper's SSM's: the marking pass and a draw per page (lavapipe pays per draw on the CPU).", "Paged frames cost no more than the paper's SSM's here."),
    ];
    Ok(Section {
        id: "pages".into(),
        title: "Beyond the TR: pages and virtual shadow maps at equal memory".into(),
        paper: "Sec. 2 sets adaptive shadow maps aside: they \"use a hierarchy of small shadow maps to allocate resolution where it is required\" (Fernando et al. 2001; on the GPU Lefohn et al. 2005), \"but performance can be slow\"; Sec. 6: SSM reduces the maximum aliasing by 10 or more at about twice the frame of other warping algorithms. The TR measures no paged method.".into(),
        ours: "On one 1024^2 atlas each: the paper's SSM (k <= 3, xi 0 on every face) fitted to the visible depth as the TR's plans are; SSM's default (k <= 8, a warp per face) as rectangles and with pages (each subdivision's rectangle a 16 x 16 grid of tiles, a page for each tile some pixel selects, holding only the span of its 32 x 32 cells they cover and sized to the need they mark, the pool's budget deciding the common error), both fitted to the pixels (pages need a plan fitted to pixels, with its fallback map); virtual shadow maps (clipmap levels twice the texel of the one before, pages of 32 texels, the level scale the finest whose pages fit the pool). S = max m^2 x atlas texels / pixels (physical limit about 1) = unseen x spread; frame time on lavapipe over the paper's SSM's, which varies by tens of percent between runs; geometric means over the cells.".into(),
        table,
        images: Vec::new(),
        claims,
    })
}
