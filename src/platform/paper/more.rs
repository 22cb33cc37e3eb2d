//! Table 2 (overdraw), Fig. 10 (timings), the claims of Sec. 5.2 and EGSR 2006's comparison at
//! equal memory.

use super::claim::{Claim, Rule};
use super::measure::{Ctx, exact};
use super::section::{Section, Table, geomean, num, opt};
use crate::math::Method;
use crate::scene::{Scene, SceneKind};

/// Table 2: overdraw with and without face subdivision on the statue and the plant.
pub(super) fn table2(ctx: &mut Ctx) -> Result<Section, String> {
    let mut table = Table::new(&[
        "scene",
        "triangles",
        "objects",
        "SSM (k 1)",
        "SSM* (k 3)",
        "paper SSM",
        "paper SSM*",
    ]);
    let paper = [
        (SceneKind::Statue, 1.16, 1.25),
        (SceneKind::Plant, 1.67, 2.48),
    ];
    let mut ours = Vec::new();
    for (kind, p1, p3) in paper {
        let a = ctx
            .measure(kind, None, exact(Method::Ssm, 1, 1024))?
            .record
            .overdraw;
        let b = ctx
            .measure(kind, None, exact(Method::Ssm, 3, 1024))?
            .record
            .overdraw;
        let s = Scene::build(kind, 0);
        table.row(vec![
            kind.name().into(),
            s.triangle_count().to_string(),
            s.objects.len().to_string(),
            num(a),
            num(b),
            num(p1),
            num(p3),
        ]);
        ours.push((a, b));
    }
    let sizes: &[usize] = if ctx.quick {
        &[1_000_000]
    } else {
        &[1_000_000, 4_000_000]
    };
    // SSM*'s overdraw of the statue and of the plant at the largest size.
    let mut largest = (f64::NAN, f64::NAN);
    for &size in sizes {
        for (kind, _, _) in paper {
            let detail = Scene::detail_for(kind, size).ok_or("no scale table")?;
            let s = Scene::build(kind, detail);
            let a = ctx.overdraw(&s, &exact(Method::Ssm, 1, 1024))?;
            let b = ctx.overdraw(&s, &exact(Method::Ssm, 3, 1024))?;
            match kind {
                SceneKind::Statue => largest.0 = b,
                _ => largest.1 = b,
            }
            table.row(vec![
                format!("{} (detail {detail})", kind.name()),
                s.triangle_count().to_string(),
                s.objects.len().to_string(),
                num(a),
                num(b),
                String::new(),
                String::new(),
            ]);
        }
    }
    let claims = vec![
        Claim::new("table2", "Face subdivision raises the statue's overdraw (SSM* over SSM)", Rule::AtLeast, 1.25 / 1.16, ours[0].1 / ours[0].0)
            .why("Face subdivision renders more of the statue's clusters more than once, as in the paper; our statue at detail 0 has only 23 clusters, so its overdraw is far above St. Matthew's (at 1M triangles, in the table, it is below).", "Our statue's clusters are small against the subdivisions, so hardly any is rendered twice."),
        Claim::new("table2", "Face subdivision raises the plant's overdraw (SSM* over SSM)", Rule::AtLeast, 2.48 / 1.67, ours[1].1 / ours[1].0)
            .why("The plant's large objects span more of the subdivisions, as the power plant's did.", "Our plant's objects are fewer and more regular than the power plant's 1200."),
        Claim::new("table2", "The plant's overdraw is above the statue's (SSM*, plant over statue)", Rule::AtLeast, 2.48 / 1.25, ours[1].1 / ours[0].1)
            .why("Irregular, large objects overdraw more, as the paper explains.", "Our statue at detail 0 has 23 large clusters against the plant's 331 objects, so it overdraws more; the 1M-triangle rows of the table compare them at a finer clustering."),
        Claim::new("table2", &format!("The same at about {}M triangles, nearer the paper's models (SSM*, plant over statue)", sizes[sizes.len() - 1] / 1_000_000), Rule::AtLeast, 2.48 / 1.25, largest.1 / largest.0)
            .why("Finely clustered, the statue overdraws less than the plant by the paper's factor.", "Finely clustered, the statue overdraws less than the plant, as in the paper, but by less than its factor: our plant's objects are fewer and more regular than the power plant's 1200, so few span several subdivisions."),
    ];
    Ok(Section {
        id: "table2".into(),
        title: "Table 2: overdraw factors".into(),
        paper: "Object renderings over objects: 1.16 (SSM) and 1.25 (SSM*, with face subdivision) on St. Matthew (1 object of 372M triangles, clustered), 1.67 and 2.48 on the power plant (1200 objects).".into(),
        ours: format!("Our procedural stand-ins (`statue`: one displaced mesh in clusters; `plant`: towers, pipes and tanks), at their default camera and light, SSM k = 1 and k = 3 exact, 1K atlas; and the scale scenes of `ssm bench --scale` at about 1M{} triangles (plan fitted to the bounds).", if ctx.quick { " (4M left out in --quick)" } else { " and 4M" }),
        table,
        images: Vec::new(),
        claims,
    })
}

/// Fig. 10: shadow pass, image pass and frame of TSM, SSM and SSM* at 1K and 4K.
pub(super) fn fig10(ctx: &mut Ctx) -> Result<Section, String> {
    let mut table = Table::new(&[
        "scene",
        "atlas",
        "method",
        "shadow ms",
        "image ms",
        "frame ms",
        "overdraw",
    ]);
    let mut frame = std::collections::HashMap::new();
    for kind in [SceneKind::Statue, SceneKind::Plant] {
        for atlas in [1024, 4096] {
            for (name, m, k) in [
                ("TSM", Method::Tsm, 1),
                ("SSM", Method::Ssm, 1),
                ("SSM*", Method::Ssm, 3),
            ] {
                let r = ctx.measure(kind, None, exact(m, k, atlas))?.record;
                table.row(vec![
                    kind.name().into(),
                    atlas.to_string(),
                    name.into(),
                    opt(r.shadow_ms),
                    opt(r.main_ms),
                    num(r.frame_ms),
                    num(r.overdraw),
                ]);
                frame.insert((kind, atlas, name), r);
            }
        }
    }
    let f = |k, a, n: &str| frame[&(k, a, n)].frame_ms;
    let sh = |k, a, n: &str| frame[&(k, a, n)].shadow_ms.unwrap_or(f64::NAN);
    let (st, pl) = (SceneKind::Statue, SceneKind::Plant);
    let claims = vec![
        Claim::new("fig10", "Where overdraw is low the frame costs about twice a warping method's (statue 1K, SSM* over TSM)", Rule::AtMost, 2.0, f(st, 1024, "SSM*") / f(st, 1024, "TSM"))
            .why("SSM's frame costs no more than about twice TSM's on the statue.", "On lavapipe the image pass runs on the CPU, where SSM's selection and its subdivisions' draws cost more than on a GPU."),
        Claim::new("fig10", "The same at 4K (statue, SSM* over TSM)", Rule::AtMost, 2.0, f(st, 4096, "SSM*") / f(st, 4096, "TSM"))
            .why("At 4K too.", "At 4K the shadow pass's fill dominates on lavapipe."),
        Claim::new("fig10", "Subdivisions raise the shadow pass more on the plant than on the statue (SSM* over TSM, plant over statue, 1K)", Rule::Side, 1.0, (sh(pl, 1024, "SSM*") / sh(pl, 1024, "TSM")) / (sh(st, 1024, "SSM*") / sh(st, 1024, "TSM")))
            .why("The plant's higher overdraw shows in its shadow pass, as in the paper.", "Our plant's overdraw is not high enough for its shadow pass to grow faster than the statue's."),
    ];
    Ok(Section {
        id: "fig10".into(),
        title: "Fig. 10: timings".into(),
        paper: "Shadow map and image rendering times of TSM and SSM without and with face subdivision at 1K and 4K on the power plant and St. Matthew (GeForce 7800 GTX); the frame costs roughly twice a warping method's where overdraw is low.".into(),
        ours: format!("GPU timestamps of the shadow and image passes and the CPU frame time (median of {} frames) on lavapipe: Mesa's Vulkan on the CPU, 2 cores here, so only the ratios mean anything. {}x{} pixels, default camera and light, each method exact.", if ctx.quick { 2 } else { 5 }, ctx.size.0, ctx.size.1),
        table,
        images: Vec::new(),
        claims,
    })
}

/// The scenes the claims of Sec. 5.2 and EGSR are measured on.
/// The light-view angles of the equal-memory comparisons (EGSR 2006's and the pages').
pub(super) fn claim_angles(quick: bool) -> &'static [f64] {
    if quick {
        &[5.0, 90.0]
    } else {
        &[5.0, 45.0, 90.0]
    }
}

pub(super) fn claim_scenes(quick: bool) -> Vec<SceneKind> {
    if quick {
        vec![SceneKind::City]
    } else {
        vec![SceneKind::City, SceneKind::Plant, SceneKind::Forest]
    }
}

/// Sec. 5.2: error reduction largest at small angles; at 90 degrees frustum subdivision adds
/// little, face subdivision a lot.
pub(super) fn sec52(ctx: &mut Ctx) -> Result<Section, String> {
    let mut table = Table::new(&[
        "scene",
        "angle",
        "TSM max m",
        "LiSPSM max m",
        "SSM k 1 max m",
        "SSM k 3 max m",
        "best warp over SSM k 3",
    ]);
    let (mut gain_ratio, mut fs, mut face) = (Vec::new(), Vec::new(), Vec::new());
    for kind in claim_scenes(ctx.quick) {
        let mut gain = Vec::new();
        for angle in [5.0, 90.0] {
            let mut m = Vec::new();
            for (method, k) in [
                (Method::Tsm, 1),
                (Method::Lispsm, 1),
                (Method::Ssm, 1),
                (Method::Ssm, 3),
            ] {
                m.push(
                    ctx.measure(kind, Some(angle), exact(method, k, 1024))?
                        .record
                        .max_m,
                );
            }
            let warp = m[0].min(m[1]);
            table.row(vec![
                kind.name().into(),
                num(angle),
                num(m[0]),
                num(m[1]),
                num(m[2]),
                num(m[3]),
                num(warp / m[3]),
            ]);
            gain.push(warp / m[3]);
            if angle == 90.0 {
                fs.push(warp / m[2]);
                face.push(m[2] / m[3]);
            }
        }
        gain_ratio.push(gain[0] / gain[1]);
    }
    let claims = vec![
        Claim::new("sec52", "The reduction over warping (best of TSM and LiSPSM over SSM) is largest at small angles (5 over 90 degrees)", Rule::Side, 1.0, geomean(&gain_ratio))
            .why("SSM gains most over a single warp at 5 degrees.", "Our TSM and LiSPSM, fitted to the visible depth, lose less at 5 degrees than the paper's."),
        Claim::new("sec52", "At 90 degrees frustum subdivision alone adds little (best warp over SSM k 1)", Rule::AtMost, 1.0, geomean(&fs))
            .why("At 90 degrees SSM k = 1 is within a little of the best warp.", "Our SSM k = 1 fits each face to its receivers, which a single warp cannot."),
        Claim::new("sec52", "At 90 degrees face subdivision adds a lot (SSM k 1 over k 3)", Rule::Side, 1.0, geomean(&face))
            .why("Face subdivision lowers the max error at 90 degrees.", "Here the largest texel is not where face subdivision helps."),
    ];
    Ok(Section {
        id: "sec52".into(),
        title: "Sec. 5.2: where subdivision pays".into(),
        paper: "The error reduction is most dramatic at small angles between light and view; with the light perpendicular, frustum subdivision improves little over other warping methods, while a set of face subdivisions reduces the error quite a bit (no figure given).".into(),
        ours: "Max m (largest extent) of TSM, LiSPSM, SSM k = 1 and k = 3 (exact, 1K) at 5 and 90 degrees; ratios are geometric means over the scenes.".into(),
        table,
        images: Vec::new(),
        claims,
    })
}

/// EGSR 2006 at equal memory (1024^2): Std, Warp, FP+W, ZP4+W as uniform, LiSPSM, SSM k 1 and
/// zpw k 4.
pub(super) fn egsr(ctx: &mut Ctx) -> Result<Section, String> {
    let methods = [
        ("Std (uniform)", Method::Uniform, 1, 143.0),
        ("Warp (LiSPSM)", Method::Lispsm, 1, 143.0),
        ("FP+W (SSM k 1)", Method::Ssm, 1, 115.0),
        ("ZP4+W (zpw k 4)", Method::Zpw, 4, 107.0),
    ];
    let mut table = Table::new(&[
        "scene",
        "angle",
        "method",
        "max m",
        "p99 m",
        "frame ms",
        "frame over Std",
        "paper frame over Std",
    ]);
    let (mut lowest, mut fp, mut zp) = (Vec::new(), Vec::new(), Vec::new());
    let angles = claim_angles(ctx.quick);
    for kind in claim_scenes(ctx.quick) {
        for &angle in angles {
            let mut rs = Vec::new();
            for (name, m, k, fps) in methods {
                let r = ctx.measure(kind, Some(angle), exact(m, k, 1024))?.record;
                let std = rs
                    .first()
                    .map_or(r.frame_ms, |s: &crate::platform::bench::Record| s.frame_ms);
                table.row(vec![
                    kind.name().into(),
                    num(angle),
                    name.into(),
                    num(r.max_m),
                    num(r.p99_m),
                    num(r.frame_ms),
                    num(r.frame_ms / std),
                    num(143.0 / fps),
                ]);
                rs.push(r);
            }
            let others = rs[..3]
                .iter()
                .map(|r| r.max_m)
                .fold(f64::INFINITY, f64::min);
            lowest.push(others / rs[3].max_m);
            fp.push(rs[2].frame_ms / rs[0].frame_ms);
            zp.push(rs[3].frame_ms / rs[0].frame_ms);
        }
    }
    let claims = vec![
        Claim::new("egsr", "ZP4+W has the lowest max error of the four at equal memory (best other over zpw)", Rule::Side, 1.0, geomean(&lowest))
            .why("zpw k 4 has the lowest max m of the four, as EGSR 2006 found.", "SSM k 1 (face partitioning, fitted per face) or LiSPSM beats zpw k 4 in some of our cells."),
        Claim::new("egsr", "FP+W's frame costs 143/115 of Std's at most", Rule::AtMost, 143.0 / 115.0, geomean(&fp))
            .why("SSM k 1 costs about what FP+W cost them.", "On lavapipe SSM k 1's frame costs more over the uniform map's than FP+W's did on their GPU."),
        Claim::new("egsr", "ZP4+W's frame costs 143/107 of Std's at most", Rule::AtMost, 143.0 / 107.0, geomean(&zp))
            .why("zpw k 4 costs about what ZP4+W cost them.", "On lavapipe four maps' frame costs more over the uniform map's than on their GPU."),
    ];
    Ok(Section {
        id: "egsr".into(),
        title: "Beyond the TR: EGSR 2006 at equal memory".into(),
        paper: "Lloyd et al., \"Warping and partitioning for low error shadow maps\" (EGSR 2006): at 1024^2 texels in all, z-partitioning with 4 warped maps (ZP4+W) had the lowest error of Std, Warp, FP+W and ZP4+W; they ran at 143, 143, 115 and 107 fps (frame time 1, 1, 1.24 and 1.34 times Std's).".into(),
        ours: "Uniform, LiSPSM, SSM k = 1 (face partitioning with warping) and `zpw` k = 4, exact, one 1024^2 atlas each; max m by the texel's largest extent; frame times on lavapipe (ratios only); geometric means over the cells.".into(),
        table,
        images: Vec::new(),
        claims,
    })
}
