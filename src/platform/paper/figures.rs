//! Fig. 1 (TSM 1K and 4K against SSM 1K at a small angle) and Fig. 3 and 8 (the algorithm's
//! steps, as the teaching pages draw them).

use super::claim::{Claim, Rule};
use super::measure::{Ctx, Measured, exact};
use super::section::{Section, Table, num};
use crate::math::{Method, MethodSettings, build_plan};
use crate::platform::args::{MethodArgs, RenderArgs, ViewArg};
use crate::render::RenderSettings;
use crate::scene::{Scene, SceneKind};

/// The light-view angle of Fig. 1, degrees.
const FIG1_ANGLE: f64 = 5.0;

/// One row of a method's figures: max m, p99 m, the paper's max m, misclassified.
pub(super) fn error_row(label: &str, m: &Measured) -> Vec<String> {
    let r = &m.record;
    vec![
        label.to_string(),
        r.atlas.to_string(),
        r.subdivisions.to_string(),
        num(r.max_m),
        num(r.p99_m),
        num(r.max_m_paper),
        num(100.0 * r.misclassified),
    ]
}

/// The header of [`error_row`].
pub(super) const ERROR_HEADER: [&str; 7] = [
    "method",
    "atlas",
    "subdivisions",
    "max m",
    "p99 m",
    "max m (paper's per-axis)",
    "misclassified %",
];

/// Fig. 1: TSM 1K, TSM 4K and SSM 1K on the city at 5 degrees.
pub(super) fn fig1(ctx: &mut Ctx) -> Result<Section, String> {
    let at = Some(FIG1_ANGLE);
    let runs = [
        ("TSM 1K", exact(Method::Tsm, 1, 1024)),
        ("TSM 4K", exact(Method::Tsm, 1, 4096)),
        ("SSM 1K", exact(Method::Ssm, 3, 1024)),
    ];
    let mut table = Table::new(&ERROR_HEADER);
    let mut shots = Vec::new();
    for (label, s) in runs {
        let m = ctx.measure(SceneKind::City, at, s)?;
        table.row(error_row(label, &m));
        shots.push((format!("{label}: max m {}", num(m.record.max_m)), m));
    }
    let images: Vec<_> = shots.iter().map(|(l, m)| (l.clone(), &m.image)).collect();
    super::write::side_by_side(&ctx.out.join("fig1.png"), &images)?;
    let mut files = vec!["fig1.png".to_string()];
    files.extend(fig1_compare(ctx)?);
    let (tsm4, ssm) = (&shots[1].1.record, &shots[2].1.record);
    let claims = vec![
        Claim::new("fig1", "SSM at 1K has a lower max m than TSM at 4K (TSM 4K over SSM 1K)", Rule::Side, 1.0, tsm4.max_m / ssm.max_m)
            .why("As in the paper, the 1K subdivided map's largest texel is smaller than the 4K TSM's.", "TSM's texels at 4K are 16 times as many; here they are spent well enough to match SSM's at 1K."),
        Claim::new("fig1", "SSM at 1K misclassifies fewer pixels than TSM at 4K (TSM 4K over SSM 1K)", Rule::Side, 1.0, tsm4.misclassified / ssm.misclassified.max(1e-9))
            .why("Fewer pixels differ from the ray-cast shadows with SSM at 1K.", "Misclassification is set by the texels at shadow edges, which a lower max m does not always shrink."),
    ];
    Ok(Section {
        id: "fig1".into(),
        title: "Fig. 1: TSM 1K, TSM 4K and SSM 1K at a small angle".into(),
        paper: "At a small angle between the light and the view, a 4K x 4K trapezoidal shadow map (TSM) does not match the quality of a 1K x 1K subdivided shadow map (no figure is given, only the images).".into(),
        ours: format!("The city scene (a long street, our large far/near case) at {FIG1_ANGLE} degrees between the light and the view, TSM (focus 0.7) at 1K and 4K, SSM with k = 3 face subdivisions at 1K, each exactly as asked (no fallback); max m and p99 m by the texel's largest extent, the paper's per-axis max m beside it, and the pixels whose shadow differs from exact ray casting. Below the three, the compare view (`ssm render --compare tsm --atlas-b 4096`) of the same camera: SSM 1K on the left half, TSM 4K at its defaults on the right, each labelled with its measured max m, in the final and the error view."),
        table,
        images: files,
        claims,
    })
}

/// The teaching page `view` of the city at 45 degrees with SSM k 3, rendered by `ssm render`.
fn page(ctx: &Ctx, view: &str, file: &str) -> Result<(), String> {
    crate::platform::render_cmd::run(&render_args(ctx, view, file, 45.0)?).map(|_| ())
}

/// Fig. 1 in the compare view (`ssm render --compare tsm --atlas-b 4096`): SSM 1K exact on
/// the left half, TSM 4K at its defaults on the right, in the final and the error view, fitted
/// to the visible depth as the table's frames are.
fn fig1_compare(ctx: &Ctx) -> Result<Vec<String>, String> {
    let mut files = Vec::new();
    for (view, file) in [
        ("final", "fig1_compare.png"),
        ("error", "fig1_compare_error.png"),
    ] {
        let mut args = render_args(ctx, view, file, FIG1_ANGLE)?;
        // Fitted as the table's frames are (to the visible depth).
        args.fit = crate::math::Fit::Visible;
        args.compare = Some(Method::Tsm);
        args.atlas_b = Some(4096);
        crate::platform::render_cmd::run(&args)?;
        files.push(file.to_string());
    }
    Ok(files)
}

/// `ssm render`'s arguments for `view` of the city at `angle` degrees with SSM k 3 exact at
/// 1K, fitted to the samples, into `file`.
fn render_args(ctx: &Ctx, view: &str, file: &str, angle: f64) -> Result<RenderArgs, String> {
    let method = MethodArgs {
        method: Method::Ssm,
        xi: 0.0,
        k: 3,
        lambda: 0.7,
        tsm_focus: 0.7,
        atlas: 1024,
        gutter: 2,
        layout: crate::math::Layout::Packed,
        exact: true,
        frame: crate::math::CanonicalFrame::Altitude,
        stable: false,
        one_xi: true,
        draw_cost: crate::math::plan::settings::DRAW_COST,
        page_cost: crate::math::plan::settings::PAGE_COST,
        paging_cost: crate::math::plan::settings::PAGING_COST,
        pages: false,
        page_texels: crate::math::plan::settings::PAGE_TEXELS,
        page_grid: crate::math::plan::pages::DEFAULT_GRID,
    };
    let rs = RenderSettings::default();
    Ok(RenderArgs {
        method,
        scene: SceneKind::City,
        gltf: None,
        detail: 0,
        view: view.parse::<ViewArg>()?,
        subdivision: None,
        width: ctx.size.0,
        height: ctx.size.1,
        light_view_angle_deg: Some(angle),
        light_azimuth_deg: None,
        path_t: None,
        pcf: rs.pcf,
        bias_constant: rs.bias_constant,
        bias_slope: rs.bias_slope,
        bias_normal: rs.bias_normal,
        out: ctx.out.join(file),
        json: false,
        fit: crate::math::Fit::Samples,
        compare: None,
        atlas_b: None,
    })
}

/// The faces of the city's SSM plan at 45 degrees and its subdivisions' predicted max m, by
/// the paper's per-axis measure and by the texel's largest extent.
fn city_plan(ctx: &Ctx, settings: &MethodSettings) -> Result<(usize, Vec<(f64, f64)>), String> {
    let scene = Scene::build(SceneKind::City, 0);
    let (w, h) = ctx.size;
    let cam = scene
        .camera
        .camera(f64::from(w) / f64::from(h), f64::from(h));
    let light = crate::math::Light::from_view_angle(
        &cam,
        45f64.to_radians(),
        scene.light_azimuth_deg.to_radians(),
    );
    let plan =
        build_plan(&cam, &light, Some(&scene.bounds), settings).map_err(|e| e.to_string())?;
    let mut faces: Vec<String> = plan
        .subdivisions
        .iter()
        .map(|s| s.region.label())
        .map(|l| l.split('.').next().unwrap_or("").to_string())
        .collect();
    faces.sort();
    faces.dedup();
    let m = plan
        .subdivisions
        .iter()
        .map(|s| (s.predicted.m_max_paper, s.predicted.m_max))
        .collect();
    Ok((faces.len(), m))
}

/// Fig. 3 and 8: the light's view, canonical space, shadow-map space and the atlas.
pub(super) fn steps(ctx: &mut Ctx) -> Result<Section, String> {
    let pages = [
        (
            "light",
            "steps_light.png",
            "a) the frustum's faces and splits seen from the light",
        ),
        (
            "canonical",
            "steps_canonical.png",
            "b) one subdivision in canonical space with its warp",
        ),
        (
            "warped",
            "steps_warped.png",
            "shadow-map space: the rectangle's even grid over its receivers",
        ),
        (
            "atlas",
            "steps_atlas.png",
            "c) the atlas, rectangles sized by their maximum error",
        ),
    ];
    let mut table = Table::new(&["step", "image"]);
    for (view, file, what) in pages {
        page(ctx, view, file)?;
        table.row(vec![what.to_string(), file.to_string()]);
    }
    let (faces, m) = city_plan(ctx, &exact(Method::Ssm, 3, 1024))?;
    let spread = |f: &dyn Fn(&(f64, f64)) -> f64| {
        let (lo, hi) = m
            .iter()
            .map(f)
            .fold((f64::INFINITY, 0.0f64), |(a, b), x| (a.min(x), b.max(x)));
        hi / lo
    };
    let (paper, extent) = (spread(&|x| x.0), spread(&|x| x.1));
    table.row(vec![
        "faces the light sees (frustum subdivisions)".into(),
        faces.to_string(),
    ]);
    table.row(vec!["subdivisions".into(), m.len().to_string()]);
    table.row(vec![
        "largest over smallest predicted max m, paper's per-axis measure".into(),
        num(paper),
    ]);
    table.row(vec![
        "the same by the texel's largest extent (ours)".into(),
        num(extent),
    ]);
    let claims = vec![
        Claim::new("steps", "A frustum in general position needs at most 4 frustum subdivisions (faces)", Rule::AtMost, 4.0, faces as f64)
            .why("Our plan has no more faces than the paper's four.", "Our plan uses more faces than the paper's four."),
        Claim::new("steps", "Texels shared by maximum error (Eq. 6) give every subdivision the same max error (largest over smallest, the paper's per-axis measure)", Rule::AtMost, 1.0, paper)
            .why("The packed rectangles give the subdivisions equal predicted maxima in the paper's measure, which sizes them. By the texel's largest extent they are not equal (the second row): a face nearly along the light (here the bottom) has sheared texels, whose longest step the per-axis measure does not see; our adaptive default unwarps or leaves out such a face, this exact plan keeps it.", "The predicted maxima are not equal in the paper's measure either; a rectangle's least size or whole texels make the difference."),
    ];
    Ok(Section {
        id: "steps".into(),
        title: "Fig. 3 and 8: the algorithm's steps".into(),
        paper: "Fig. 3 shows the warp in canonical space (near plane at 1, far at alpha); Fig. 8 the frustum and face subdivisions seen from the light (up to 5 faces, 4 used), each subdivision in canonical space with its warp, and the layout in one shadow map by maximum error.".into(),
        ours: "The teaching window's pages, drawn headless by `ssm render --view light|canonical|warped|atlas` (the city at 45 degrees, SSM k = 3 exact, 1K atlas, fitted to the samples).".into(),
        table,
        images: pages.iter().map(|p| p.1.to_string()).collect(),
        claims,
    })
}
