//! At scale (issue 13), what a unit test can check without timing anything: a frame in steady
//! state creates no GPU buffer or texture; the figures of what a frame left out are filled and
//! consistent; the scene's GPU memory is linear in its size; a scene too large for the device
//! is refused with a message, not a panic. (Times and growth are `ssm bench --scale`'s.)

use ssm::app::{App, RigInput};
use ssm::platform::headless::Target;
use ssm::render::{GpuScene, resources};
use ssm::scene::{Scene, SceneKind};
use ssm::ui::{AppSettings, CameraMode};

const SIZE: (u32, u32) = (160, 120);

#[test]
fn a_frame_in_steady_state_creates_no_gpu_buffer_or_texture() {
    let Some(gpu) = crate::common::gpu_or_skip("steady_state_allocations") else {
        return;
    };
    let target = Target::new(&gpu.device, SIZE.0, SIZE.1);
    // Everything on: measurement, the visible depth range, a playing path (live shimmer).
    let mut settings = AppSettings {
        camera: CameraMode::Path,
        playing: true,
        scene: SceneKind::City,
        ..AppSettings::default()
    };
    settings.render.measure = true;
    let mut app = crate::common::app(&gpu, settings);
    let frame = |app: &mut App| {
        app.advance(&RigInput {
            dt: 1.0 / 60.0,
            ..Default::default()
        });
        app.frame(&gpu.device, &gpu.queue, target.view(), SIZE)
            .expect("a frame");
    };
    for _ in 0..3 {
        frame(&mut app);
    }
    let (before, bytes) = (resources::created(), app.gpu_bytes());
    for _ in 0..10 {
        frame(&mut app);
    }
    assert_eq!(
        resources::created(),
        before,
        "buffers or textures created in steady state"
    );
    assert_eq!(app.gpu_bytes(), bytes, "GPU memory changed in steady state");
    // A new atlas size allocates (the count can fail): the atlas texture is made anew.
    app.settings.method.atlas_size = 1024;
    frame(&mut app);
    assert!(resources::created() > before);
}

#[test]
fn each_frame_says_what_it_left_out() {
    let Some(gpu) = crate::common::gpu_or_skip("left_out") else {
        return;
    };
    let target = Target::new(&gpu.device, SIZE.0, SIZE.1);
    let mut settings = AppSettings {
        scene: SceneKind::City,
        ..AppSettings::default()
    };
    settings.method.k = 3;
    let mut app = crate::common::app(&gpu, settings);
    let plan = app
        .frame(&gpu.device, &gpu.queue, target.view(), SIZE)
        .expect("a frame");
    let stats = app.stats.clone().expect("stats");
    let l = &stats.left_out;
    let objects = app.scene.objects.len() as u32;
    assert_eq!(l.casters_culled.len(), plan.subdivisions.len());
    for (culled, drawn) in l.casters_culled.iter().zip(&stats.objects_per_subdivision) {
        assert_eq!(culled + drawn, objects, "culled and drawn are all objects");
    }
    // A 1.5 km street: most subdivisions see a small part of it (the farthest sees most).
    let total: u64 = l.casters_culled.iter().map(|&c| u64::from(c)).sum();
    let renderings_possible = u64::from(objects) * plan.subdivisions.len() as u64;
    assert!(total > renderings_possible / 2, "{l:?}");
    assert_eq!(l.culled.0, total);
    assert_eq!(l.culled.1 + stats.main_objects, objects);
    assert!(l.features_off.contains(&"error measurement"), "{l:?}");
    assert!(!app.figures.left_out.is_empty());
    // Runs of adjacent objects are drawn together: fewer draws than renderings.
    let renderings: u32 = stats.objects_per_subdivision.iter().sum();
    assert!(
        stats.draws.0 >= 1 && stats.draws.0 < renderings,
        "{stats:?}"
    );
    // The atlas view compiles the main pass out.
    app.settings.render.view = ssm::render::ViewMode::Atlas;
    app.frame(&gpu.device, &gpu.queue, target.view(), SIZE)
        .expect("an atlas frame");
    let l = app.stats.clone().expect("stats").left_out;
    assert!(l.features_off.contains(&"main pass (atlas view)"), "{l:?}");
}

#[test]
fn scene_memory_is_linear_in_its_size_and_a_scene_too_large_is_refused() {
    let Some(gpu) = crate::common::gpu_or_skip("scene_memory") else {
        return;
    };
    for (kind, detail) in [(SceneKind::Statue, 0), (SceneKind::Statue, 3)] {
        let scene = Scene::build(kind, detail);
        let g = GpuScene::new(&gpu.device, &gpu.queue, &scene).expect("fits");
        // 36 bytes a vertex (position, normal, colour as f32), 4 an index.
        let expected = 36 * scene.vertices.len() as u64 + 4 * scene.indices.len() as u64;
        assert_eq!(g.gpu_bytes(), expected, "{kind} {detail}");
    }
    // A device that allows smaller buffers than the scene needs: refused in one line.
    let small = crate::common::gpu_with_limits(wgpu::Limits {
        max_buffer_size: 1 << 16,
        ..wgpu::Limits::downlevel_defaults()
    });
    let Some(small) = small else {
        crate::common::skip(
            "a_scene_too_large_is_refused",
            "a device with lowered limits did not open",
        );
        return;
    };
    let scene = Scene::build(SceneKind::Statue, 0);
    let err = GpuScene::new(&small.device, &small.queue, &scene)
        .err()
        .expect("a scene over the buffer limit is refused");
    assert_eq!(err.lines().count(), 1, "{err}");
    assert!(err.contains("lower the detail"), "{err}");
}
