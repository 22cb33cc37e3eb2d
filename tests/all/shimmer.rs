//! The shimmer measure on cases with a known answer, and the standard stable map's snapping
//! (lavapipe in CI).

use glam::{DMat4, DVec3, DVec4};
use ssm::math::{Camera, Light, Method, MethodSettings, ShadowPlan, Stabilizer, build_plan};
use ssm::platform::bench::motion::probes_of;
use ssm::platform::headless::{COLOR_FORMAT, Gpu, Target, render_frame};
use ssm::render::shimmer::{Probe, ShimmerCounts};
use ssm::render::{GpuScene, RenderSettings, Renderer};
use ssm::scene::raycast::Raycaster;
use ssm::scene::{Scene, SceneKind};

const SIZE: (u32, u32) = (192, 144);

struct Rig {
    gpu: Gpu,
    renderer: Renderer,
    target: Target,
    scene: Scene,
    gpu_scene: GpuScene,
    camera: Camera,
    light: Light,
    probes: Vec<Probe>,
}

fn rig(test: &str) -> Option<Rig> {
    let gpu = crate::common::gpu_or_skip(test)?;
    let renderer = Renderer::new(&gpu.device, &gpu.queue, COLOR_FORMAT);
    let target = Target::new(&gpu.device, SIZE.0, SIZE.1);
    let scene = Scene::build(SceneKind::Boxes, 0);
    let gpu_scene = GpuScene::new(&gpu.device, &gpu.queue, &scene).expect("scene fits");
    let camera = scene
        .camera
        .camera(f64::from(SIZE.0) / f64::from(SIZE.1), f64::from(SIZE.1));
    let light = Light::from_view_angle(&camera, 40f64.to_radians(), 0.7);
    let rc = Raycaster::new(&scene);
    let probes = probes_of(&rc, &camera, SIZE, &light, scene.bounds.diagonal() * 1e-3);
    Some(Rig {
        gpu,
        renderer,
        target,
        scene,
        gpu_scene,
        camera,
        light,
        probes,
    })
}

impl Rig {
    /// Renders one frame with `plan` from `camera` and returns its counts against the previous.
    fn frame(&mut self, plan: &ShadowPlan, camera: &Camera) -> ShimmerCounts {
        let rs = RenderSettings::default();
        render_frame(
            &self.gpu,
            &mut self.renderer,
            &self.target,
            &self.gpu_scene,
            plan,
            camera,
            &rs,
        )
        .expect("frame");
        self.renderer
            .read_shimmer(&self.gpu.device)
            .expect("shimmer counts")
    }

    fn attach(&mut self) {
        let pcf = RenderSettings::default().pcf;
        self.renderer
            .set_probes(&self.gpu.device, Some(&self.probes), pcf);
    }

    fn plan(&self, method: Method) -> ShadowPlan {
        let s = MethodSettings {
            method,
            k: 3,
            atlas_size: 512,
            ..Default::default()
        };
        build_plan(&self.camera, &self.light, Some(&self.scene.bounds), &s).expect("plan")
    }
}

#[test]
fn a_still_camera_flips_nothing() {
    let Some(mut r) = rig("a_still_camera_flips_nothing") else {
        return;
    };
    assert!(r.probes.len() > 5000, "{} probes", r.probes.len());
    // Some probes are shadowed and some lit (by ray casting), so a flip could be seen.
    let lit = r.probes.iter().filter(|p| p.lit).count();
    let shadowed = r.probes.len() - lit;
    assert!(
        lit >= 100 && shadowed >= 100,
        "{lit} lit, {shadowed} shadowed"
    );
    r.attach();
    for method in [Method::Uniform, Method::Ssm] {
        let plan = r.plan(method);
        let cam = r.camera;
        let first = r.frame(&plan, &cam);
        for _ in 0..3 {
            let c = r.frame(&plan, &cam);
            assert!(
                c.seen_both as usize > r.probes.len() * 9 / 10,
                "{method:?}: {c:?} of {}",
                r.probes.len()
            );
            assert_eq!(c.flips, 0, "{method:?}: {c:?}");
            assert_eq!(c.pcf_delta_sum, 0.0, "{method:?}: {c:?}");
        }
        // And the GPU saw them: most probes are seen in the first frame.
        assert!(
            first.seen as usize > r.probes.len() * 9 / 10,
            "{method:?}: {first:?}"
        );
    }
}

/// `plan` with its one map moved by `texels` along the atlas x axis: clip x gains
/// `2 texels / atlas` times clip w, so x / w moves by exactly that in NDC.
fn shifted(plan: &ShadowPlan, texels: f64) -> ShadowPlan {
    let mut out = plan.clone();
    let ndc = 2.0 * texels / f64::from(plan.atlas_size);
    let shift = DMat4::from_cols(DVec4::X, DVec4::Y, DVec4::Z, DVec4::new(ndc, 0.0, 0.0, 1.0));
    for s in &mut out.subdivisions {
        s.clip_from_world = shift * s.clip_from_world;
    }
    out
}

#[test]
fn a_half_texel_shift_of_the_uniform_map_flips_the_probes_on_its_edges() {
    let Some(mut r) = rig("half_texel_shift") else {
        return;
    };
    r.attach();
    let plan = r.plan(Method::Uniform);
    let cam = r.camera;
    let lit = r.probes.iter().filter(|p| p.lit).count();
    assert!(
        lit > 100 && lit + 100 < r.probes.len(),
        "edges exist: {lit}"
    );
    r.frame(&plan, &cam);
    let half = r.frame(&shifted(&plan, 0.5), &cam);
    let back = r.frame(&plan, &cam);
    let none = r.frame(&shifted(&plan, 0.0), &cam);
    let n = f64::from(half.seen_both);
    // Probes near shadow edges flip, the rest (most) do not.
    assert!(half.flips > 0, "{half:?}");
    assert!(f64::from(half.flips) < 0.05 * n, "{half:?}");
    assert!(half.pcf_delta_sum > 0.0, "{half:?}");
    // Shifting back flips the same probes back.
    assert_eq!(back.flips, half.flips, "{back:?} vs {half:?}");
    assert_eq!(none.flips, 0, "{none:?}");
}

#[test]
fn snapping_stops_the_uniform_map_shimmering_along_a_pure_translation() {
    let Some(mut r) = rig("snapping_uniform_translation") else {
        return;
    };
    r.attach();
    let light = r.light;
    let base = r.camera;
    let side = base.right();
    let mut rates = Vec::new();
    for stable in [false, true] {
        let settings = MethodSettings {
            method: Method::Uniform,
            atlas_size: 512,
            stable,
            ..Default::default()
        };
        let mut stab = Stabilizer::default();
        if let Some(p) = r.renderer.probes_mut() {
            p.restart();
        }
        let (mut flips, mut seen) = (0u64, 0u64);
        for f in 0..16 {
            let cam = Camera {
                position: base.position
                    + side * (0.037 * f64::from(f))
                    + DVec3::Y * 0.011 * f64::from(f),
                ..base
            };
            let plan = stab
                .plan(&cam, &light, Some(&r.scene.bounds), None, &settings)
                .expect("plan");
            let c = r.frame(&plan, &cam);
            flips += u64::from(c.flips);
            seen += u64::from(c.seen_both);
        }
        assert!(seen > 10_000, "{seen}");
        rates.push(flips as f64 / seen as f64);
    }
    assert!(rates[0] > 1e-4, "the refitted map shimmers: {rates:?}");
    assert_eq!(rates[1], 0.0, "the snapped map does not: {rates:?}");
}

#[test]
fn live_probes_count_what_the_shimmer_view_marks() {
    let Some(mut r) = rig("live_probes") else {
        return;
    };
    let rs = RenderSettings {
        view: ssm::render::ViewMode::Shimmer,
        ..Default::default()
    };
    let light = r.light;
    let settings = MethodSettings {
        method: Method::Uniform,
        atlas_size: 512,
        ..Default::default()
    };
    let frame = |r: &mut Rig, cam: &Camera| {
        let plan = build_plan(cam, &light, Some(&r.scene.bounds), &settings).expect("plan");
        let f = render_frame(
            &r.gpu,
            &mut r.renderer,
            &r.target,
            &r.gpu_scene,
            &plan,
            cam,
            &rs,
        )
        .expect("frame");
        let counts = r.renderer.read_shimmer(&r.gpu.device).expect("live counts");
        let magenta = f
            .image
            .pixels()
            .filter(|p| p.0 == [255, 0, 255, 255])
            .count();
        (counts, magenta)
    };
    let cam = r.camera;
    frame(&mut r, &cam);
    let (still, marked) = frame(&mut r, &cam);
    let pixels = (SIZE.0 * SIZE.1) as usize;
    assert!(still.seen_both as usize > pixels / 2, "{still:?}");
    assert_eq!((still.flips, marked), (0, 0), "a still frame: {still:?}");
    let mut moved = 0;
    for f in 1..6 {
        let cam = Camera {
            position: r.camera.position + r.camera.right() * (0.05 * f64::from(f)),
            ..r.camera
        };
        let (c, marked) = frame(&mut r, &cam);
        assert_eq!(
            c.flips as usize, marked,
            "every flip marks its pixel: {c:?}"
        );
        assert!(c.seen_both as usize > pixels / 2, "{c:?}");
        moved += marked;
    }
    assert!(moved > 0, "a refitted map moving with the camera shimmers");
}
