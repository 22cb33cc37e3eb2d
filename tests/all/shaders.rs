//! Validates with naga exactly the WGSL the renderer loads, and checks that the structs shared
//! with Rust have the same layout on both sides.

use std::mem::{offset_of, size_of};

use ssm::render::gpu::{FrameUniform, MAX_SUBDIVISIONS, ShadowDrawUniform, SubdivisionUniform};
use ssm::render::shaders;

fn parse(name: &str, src: &str) -> (naga::Module, naga::valid::ModuleInfo) {
    let module = naga::front::wgsl::parse_str(src)
        .unwrap_or_else(|e| panic!("{name}: {}", e.emit_to_string(src)));
    let info = naga::valid::Validator::new(
        naga::valid::ValidationFlags::all(),
        // The batched page draws' clip distances (asked of the device where it has them); every
        // other shader validates without.
        if name == "shadow_pages" {
            naga::valid::Capabilities::default() | naga::valid::Capabilities::CLIP_DISTANCES
        } else {
            naga::valid::Capabilities::default()
        },
    )
    .validate(&module)
    .unwrap_or_else(|e| panic!("{name}: {}", e.emit_to_string(src)));
    (module, info)
}

#[test]
fn every_shader_the_renderer_loads_validates() {
    let all = shaders::all();
    assert!(
        !all.is_empty(),
        "no shaders found: the validation must not pass vacuously"
    );
    for (name, src) in &all {
        let (module, _) = parse(name, src);
        assert!(!module.entry_points.is_empty(), "{name}: no entry points");
    }
}

#[test]
fn every_wgsl_file_is_loaded_by_the_renderer() {
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("wgsl");
    let sources: Vec<String> = shaders::all().into_iter().map(|(_, s)| s).collect();
    let mut files = 0;
    for entry in std::fs::read_dir(&dir).expect("wgsl/") {
        let path = entry.expect("entry").path();
        if path.extension().and_then(|e| e.to_str()) != Some("wgsl") {
            continue;
        }
        files += 1;
        let text = std::fs::read_to_string(&path).expect("read");
        assert!(
            sources.iter().any(|s| s.contains(&text)),
            "{} is not used by the renderer",
            path.display()
        );
    }
    assert!(
        files >= 3,
        "expected the shadow, main and atlas shaders in wgsl/, found {files}"
    );
}

/// Size and member offsets of a WGSL struct as naga lays it out.
fn layout(module: &naga::Module, name: &str) -> (u32, Vec<(String, u32)>) {
    let mut layouter = naga::proc::Layouter::default();
    layouter.update(module.to_ctx()).expect("layout");
    for (handle, ty) in module.types.iter() {
        if ty.name.as_deref() == Some(name)
            && let naga::TypeInner::Struct { members, .. } = &ty.inner
        {
            let size = layouter[handle].size;
            let offsets = members
                .iter()
                .map(|m| (m.name.clone().unwrap_or_default(), m.offset))
                .collect();
            return (size, offsets);
        }
    }
    panic!("struct {name} not found");
}

#[test]
fn frame_and_subdivision_structs_match_rust() {
    let src = shaders::main_pass();
    let (module, _) = parse("main", &src);
    let (size, members) = layout(&module, "Frame");
    assert_eq!(size as usize, size_of::<FrameUniform>(), "Frame size");
    let rust = [
        ("clip_from_rel", offset_of!(FrameUniform, clip_from_rel)),
        ("camera_pos", offset_of!(FrameUniform, camera_pos)),
        ("camera_fwd", offset_of!(FrameUniform, camera_fwd)),
        ("light_dir", offset_of!(FrameUniform, light_dir)),
        ("bias", offset_of!(FrameUniform, bias)),
        ("atlas", offset_of!(FrameUniform, atlas)),
        ("counts", offset_of!(FrameUniform, counts)),
    ];
    assert_eq!(members.len(), rust.len());
    for ((wn, wo), (rn, ro)) in members.iter().zip(rust) {
        assert_eq!((wn.as_str(), *wo as usize), (rn, ro), "Frame member");
    }

    let (size, members) = layout(&module, "Subdivision");
    assert_eq!(
        size as usize,
        size_of::<SubdivisionUniform>(),
        "Subdivision size"
    );
    let rust = [
        (
            "clip_from_rel",
            offset_of!(SubdivisionUniform, clip_from_rel),
        ),
        ("planes", offset_of!(SubdivisionUniform, planes)),
        ("rect", offset_of!(SubdivisionUniform, rect)),
        ("color", offset_of!(SubdivisionUniform, color)),
        ("group", offset_of!(SubdivisionUniform, group)),
        ("depth", offset_of!(SubdivisionUniform, depth)),
    ];
    // As many members on both sides: a zip alone would pass one the other side lacks.
    assert_eq!(
        members.len(),
        rust.len(),
        "Subdivision members: {members:?}"
    );
    for ((wn, wo), (rn, ro)) in members.iter().zip(rust) {
        assert_eq!((wn.as_str(), *wo as usize), (rn, ro), "Subdivision member");
    }
    assert!(src.contains(&format!(
        "const MAX_SUBDIVISIONS: u32 = {MAX_SUBDIVISIONS}u;"
    )));

    let src = shaders::shadow();
    let (module, _) = parse("shadow", &src);
    let (size, _) = layout(&module, "ShadowDraw");
    assert_eq!(
        size as usize,
        size_of::<ShadowDrawUniform>(),
        "ShadowDraw size"
    );
    // The batched page draws read the same buffer as storage, a draw every 256 bytes.
    let src = shaders::shadow_pages();
    let (module, _) = parse("shadow_pages", &src);
    let (size, members) = layout(&module, "PageDraw");
    assert_eq!(size, 256, "PageDraw: the uniform buffer's stride");
    let rust = [
        (
            "clip_from_rel",
            offset_of!(ShadowDrawUniform, clip_from_rel),
        ),
        ("origin", offset_of!(ShadowDrawUniform, origin)),
        ("rect", offset_of!(ShadowDrawUniform, rect)),
    ];
    for ((wn, wo), (rn, ro)) in members.iter().zip(rust) {
        assert_eq!((wn.as_str(), *wo as usize), (rn, ro), "PageDraw member");
    }
}

#[test]
fn the_probe_uniform_matches_rust() {
    use ssm::render::shimmer::ProbeFrameUniform;
    let src = shaders::probe();
    let (module, _) = parse("probe", &src);
    let (size, members) = layout(&module, "ProbeFrame");
    assert_eq!(
        size as usize,
        size_of::<ProbeFrameUniform>(),
        "ProbeFrame size"
    );
    let rust = [
        (
            "rel_from_clip",
            offset_of!(ProbeFrameUniform, rel_from_clip),
        ),
        ("counts", offset_of!(ProbeFrameUniform, counts)),
        ("depth", offset_of!(ProbeFrameUniform, depth)),
    ];
    assert_eq!(members.len(), rust.len());
    for ((wn, wo), (rn, ro)) in members.iter().zip(rust) {
        assert_eq!((wn.as_str(), *wo as usize), (rn, ro), "ProbeFrame member");
    }
    // The overlay's uniform is written as four u32.
    let (overlay, _) = parse("shimmer_view", &shaders::shimmer_view());
    assert_eq!(layout(&overlay, "Overlay").0, 16, "Overlay size");
    // The main pass and the probes share one lookup.
    assert!(shaders::main_pass().contains(shaders::LOOKUP));
    assert!(src.contains(shaders::LOOKUP));
}

/// The value of a WGSL module-scope `const`, as naga evaluated it.
fn constant(module: &naga::Module, name: &str) -> f64 {
    let c = module
        .constants
        .iter()
        .find(|(_, c)| c.name.as_deref() == Some(name))
        .map(|(_, c)| c)
        .unwrap_or_else(|| panic!("const {name} not found"));
    match module.global_expressions[c.init] {
        naga::Expression::Literal(naga::Literal::U32(v)) => f64::from(v),
        naga::Expression::Literal(naga::Literal::I32(v)) => f64::from(v),
        naga::Expression::Literal(naga::Literal::F32(v)) => f64::from(v),
        ref e => panic!("const {name} is not a literal: {e:?}"),
    }
}

/// The workgroup size of entry point `name`.
fn workgroup(module: &naga::Module, name: &str) -> [u32; 3] {
    module
        .entry_points
        .iter()
        .find(|e| e.name == name)
        .unwrap_or_else(|| panic!("entry point {name} not found"))
        .workgroup_size
}

#[test]
fn the_constants_and_workgroup_sizes_rust_relies_on_match_the_wgsl() {
    use ssm::render::{depth_range, error, sample_bounds, shimmer};
    let (main, _) = parse("main", &shaders::main_pass());
    assert_eq!(constant(&main, "MAX_SUBDIVISIONS"), MAX_SUBDIVISIONS as f64);
    assert_eq!(
        constant(&main, "FALLBACK_TEXELS"),
        ssm::math::plan::output::FALLBACK_TEXELS
    );
    let (sb, _) = parse("sample_bounds", &shaders::sample_bounds());
    assert_eq!(constant(&sb, "WORDS"), sample_bounds::WORDS as f64);
    assert_eq!(constant(&sb, "TILE"), f64::from(sample_bounds::TILE));
    assert_eq!(
        workgroup(&sb, "cs_sample_bounds"),
        [sample_bounds::WORKGROUP, sample_bounds::WORKGROUP, 1]
    );
    let (err, _) = parse("error", &shaders::error_stats());
    assert_eq!(constant(&err, "BINS"), error::BINS as f64);
    assert_eq!(constant(&err, "PER_DECADE"), error::PER_DECADE);
    assert_eq!(constant(&err, "LOG_MIN"), error::LOG_MIN);
    assert_eq!(constant(&err, "SUBDIVISIONS"), MAX_SUBDIVISIONS as f64);
    assert_eq!(
        workgroup(&err, "cs_error"),
        [error::WORKGROUP, error::WORKGROUP, 1]
    );
    let (dr, _) = parse("depth_range", &shaders::depth_range());
    let entry = dr.entry_points[0].name.clone();
    assert_eq!(
        workgroup(&dr, &entry),
        [depth_range::WORKGROUP, depth_range::WORKGROUP, 1]
    );
    let (probe, _) = parse("probe", &shaders::probe());
    assert_eq!(
        workgroup(&probe, "cs_probe"),
        [shimmer::PROBE_WORKGROUP, 1, 1]
    );
    assert_eq!(
        workgroup(&probe, "cs_capture"),
        [shimmer::CAPTURE_WORKGROUP, shimmer::CAPTURE_WORKGROUP, 1]
    );
}

/// The error view's colour ramp on the GPU (`heat` in `wgsl/main.wgsl`, run by a compute entry
/// point added to the main pass's module) against the one Rust function the legends draw
/// (`ssm::ui::heat_color`), at 32 points of its log scale.
#[test]
fn the_heat_ramp_of_the_legends_is_the_shaders() {
    let Some(gpu) = crate::common::gpu_or_skip("heat_ramp") else {
        return;
    };
    const N: u32 = 32;
    let src = format!(
        "{}\n@group(0) @binding(7) var<storage, read_write> out_heat: array<vec4<f32>>;\n\
         @compute @workgroup_size(1)\nfn cs_heat(@builtin(global_invocation_id) g: vec3<u32>) {{\n\
         let t = f32(g.x) / {}.0;\n    out_heat[g.x] = vec4<f32>(heat(pow(10.0, t)), 0.0);\n}}\n",
        shaders::main_pass(),
        N - 1
    );
    let device = &gpu.device;
    let module = device.create_shader_module(wgpu::ShaderModuleDescriptor {
        label: Some("heat ramp"),
        source: wgpu::ShaderSource::Wgsl(src.into()),
    });
    let pipeline = device.create_compute_pipeline(&wgpu::ComputePipelineDescriptor {
        label: Some("heat ramp"),
        layout: None,
        module: &module,
        entry_point: Some("cs_heat"),
        compilation_options: Default::default(),
        cache: None,
    });
    let bytes = u64::from(N) * 16;
    let buf = |usage| {
        device.create_buffer(&wgpu::BufferDescriptor {
            label: None,
            size: bytes,
            usage,
            mapped_at_creation: false,
        })
    };
    let out = buf(wgpu::BufferUsages::STORAGE | wgpu::BufferUsages::COPY_SRC);
    let read = buf(wgpu::BufferUsages::MAP_READ | wgpu::BufferUsages::COPY_DST);
    let bg = device.create_bind_group(&wgpu::BindGroupDescriptor {
        label: None,
        layout: &pipeline.get_bind_group_layout(0),
        entries: &[wgpu::BindGroupEntry {
            binding: 7,
            resource: out.as_entire_binding(),
        }],
    });
    let mut enc = device.create_command_encoder(&Default::default());
    {
        let mut pass = enc.begin_compute_pass(&Default::default());
        pass.set_pipeline(&pipeline);
        pass.set_bind_group(0, &bg, &[]);
        pass.dispatch_workgroups(N, 1, 1);
    }
    enc.copy_buffer_to_buffer(&out, 0, &read, 0, bytes);
    gpu.queue.submit([enc.finish()]);
    read.slice(..).map_async(wgpu::MapMode::Read, |_| {});
    device
        .poll(wgpu::PollType::wait_indefinitely())
        .expect("poll");
    let data = read.slice(..).get_mapped_range().expect("mapped");
    let gpu_ramp: Vec<[f32; 4]> = bytemuck::pod_collect_to_vec(&data);
    for (i, c) in gpu_ramp.iter().enumerate() {
        let t = i as f32 / (N - 1) as f32;
        let cpu = ssm::ui::heat_color(t);
        for (k, v) in [cpu.r(), cpu.g(), cpu.b()].into_iter().enumerate() {
            let want = (c[k].clamp(0.0, 1.0) * 255.0) as i32;
            assert!(
                (i32::from(v) - want).abs() <= 1,
                "t = {t}: channel {k}: legend {v}, shader {want} ({c:?})"
            );
        }
    }
}
