//! Tests of the scene generators: structure, determinism, sizes, cameras, paths, names.

use std::time::Instant;

use glam::{DVec3, Vec3};

use super::*;

fn build_timed(kind: SceneKind, detail: u32) -> Scene {
    let t = Instant::now();
    let s = Scene::build(kind, detail);
    eprintln!(
        "{kind} detail {detail}: {} triangles, {} objects, {} vertices, {:.3} s",
        s.triangle_count(),
        s.objects.len(),
        s.vertices.len(),
        t.elapsed().as_secs_f64()
    );
    s
}

/// The ground height under `(x, z)`: the forest's terrain, the plane `y = 0` elsewhere.
fn ground_y(kind: SceneKind, x: f64, z: f64) -> f64 {
    match kind {
        SceneKind::Forest => f64::from(forest::ground_height(x as f32, z as f32)),
        _ => 0.0,
    }
}

/// Why a camera at `p` would be inside the scene's geometry, if it is: inside an object's box, or
/// (the forest's terrain tiles, whose boxes span their hills) less than 1 m above the terrain.
fn inside_geometry(s: &Scene, p: DVec3) -> Option<String> {
    let terrain = match s.kind {
        SceneKind::Forest => forest::TERRAIN_OBJECTS,
        _ => 0,
    };
    let above = p.y - ground_y(s.kind, p.x, p.z);
    if terrain > 0 && above < 1.0 {
        return Some(format!("{above} m above the terrain"));
    }
    s.objects
        .iter()
        .enumerate()
        .skip(terrain)
        .find(|(_, o)| o.bounds.contains(p, 1e-6))
        .map(|(k, o)| format!("inside object {k} {:?}", o.bounds))
}

#[test]
fn every_scene_builds_and_is_well_formed() {
    for kind in SceneKind::ALL {
        let s = build_timed(kind, 0);
        assert_eq!(s.kind, kind);
        assert!(s.triangle_count() > 0, "{kind}: no triangles");
        assert!(!s.objects.is_empty(), "{kind}: no objects");
        if let Err(e) = s.validate() {
            panic!("{kind}: {e}");
        }
        // The same checks spelled out, independent of `validate`.
        assert_eq!(s.indices.len() % 3, 0);
        assert!(s.indices.iter().all(|&i| (i as usize) < s.vertices.len()));
        let mut covered = vec![false; s.indices.len()];
        for o in &s.objects {
            let r = o.index_range();
            assert!(r.end <= s.indices.len(), "{kind}: object past the end");
            assert_eq!(r.start % 3, 0);
            assert_eq!(r.len() % 3, 0);
            for c in &mut covered[r.clone()] {
                assert!(!*c, "{kind}: objects overlap");
                *c = true;
            }
            let mut lo = DVec3::INFINITY;
            let mut hi = DVec3::NEG_INFINITY;
            for &i in &s.indices[r] {
                let p = Vec3::from(s.vertices[i as usize].position).as_dvec3();
                assert!(
                    o.bounds.contains(p, 0.0),
                    "{kind}: vertex outside its object"
                );
                lo = lo.min(p);
                hi = hi.max(p);
            }
            assert_eq!(
                (lo, hi),
                (o.bounds.min, o.bounds.max),
                "{kind}: loose bounds"
            );
        }
        assert!(
            covered.iter().all(|&c| c),
            "{kind}: an index is in no object"
        );
        for v in &s.vertices {
            let p = Vec3::from(v.position);
            assert!(p.is_finite() && Vec3::from(v.normal).is_finite());
            assert!((Vec3::from(v.normal).length() - 1.0).abs() < 1e-3);
            assert!(s.bounds.contains(p.as_dvec3(), 0.0));
        }
        // The bounds are those of the vertices, not larger.
        assert_eq!(vertex_bounds(&s.vertices), Some(s.bounds));
    }
}

#[test]
fn every_triangle_faces_the_way_of_its_vertex_normals() {
    for kind in SceneKind::ALL {
        let s = Scene::build(kind, 0);
        let mut bad = 0usize;
        let mut worst = 1.0f32;
        for t in s.indices.chunks_exact(3) {
            let v = |k: usize| s.vertices[t[k] as usize];
            let p = |k: usize| Vec3::from(v(k).position);
            let Some(g) = (p(1) - p(0)).cross(p(2) - p(0)).try_normalize() else {
                continue;
            };
            let n = (0..3).map(|k| Vec3::from(v(k).normal)).sum::<Vec3>();
            let c = g.dot(n.normalize_or_zero());
            worst = worst.min(c);
            if c <= 0.0 {
                bad += 1;
            }
        }
        eprintln!("{kind}: worst face/vertex normal cosine {worst}");
        assert_eq!(
            bad, 0,
            "{kind}: {bad} triangles wound against their normals"
        );
    }
}

#[test]
fn detail_zero_is_small_and_fast() {
    for kind in SceneKind::ALL {
        let t = Instant::now();
        let s = Scene::build(kind, 0);
        let secs = t.elapsed().as_secs_f64();
        assert!(
            s.triangle_count() <= 62_000,
            "{kind}: {} triangles at detail 0",
            s.triangle_count()
        );
        // Liveness only (a minute; the budget is well under 1 s, see the log line).
        assert!(secs < 60.0, "{kind}: {secs} s at detail 0");
    }
}

#[test]
fn validate_catches_broken_scenes() {
    let good = Scene::build(SceneKind::Boxes, 0);
    assert_eq!(good.validate(), Ok(()));
    type Corrupt = fn(&mut Scene);
    let broken: [(&str, Corrupt); 9] = [
        ("index out of range", |s| {
            s.indices[5] = s.vertices.len() as u32
        }),
        ("ragged index count", |s| {
            s.indices.truncate(s.indices.len() - 1)
        }),
        ("loose object bounds", |s| s.objects[3].bounds.max.y += 1.0),
        ("tight object bounds", |s| {
            s.objects[20].bounds.max.y -= 0.01
        }),
        ("overlap", |s| s.objects[1].first_index -= 3),
        ("uncovered", |s| {
            s.objects.pop();
        }),
        ("short normal", |s| s.vertices[7].normal = [0.0, 0.99, 0.0]),
        ("NaN", |s| s.vertices[2].position[1] = f32::NAN),
        ("outside bounds", |s| s.bounds.max.x -= 1.0),
    ];
    for (what, corrupt) in broken {
        let mut s = good.clone();
        corrupt(&mut s);
        assert!(s.validate().is_err(), "validate missed: {what}");
    }
}

#[test]
fn builds_are_deterministic() {
    for kind in SceneKind::ALL {
        for detail in [0, 2] {
            let a = Scene::build(kind, detail);
            let b = Scene::build(kind, detail);
            let va: &[u8] = bytemuck::cast_slice(&a.vertices);
            let vb: &[u8] = bytemuck::cast_slice(&b.vertices);
            assert!(va == vb, "{kind} {detail}: vertex bytes differ");
            assert_eq!(a.indices, b.indices, "{kind} {detail}: indices differ");
            assert_eq!(a.objects, b.objects);
            assert_eq!(a.content_hash(), b.content_hash());
            assert_eq!(a.camera, b.camera);
            assert_eq!(a.path, b.path);
        }
        let (a, b) = (Scene::build(kind, 0), Scene::build(kind, 1));
        assert_ne!(
            a.content_hash(),
            b.content_hash(),
            "{kind}: detail has no effect"
        );
        assert!(
            b.triangle_count() > a.triangle_count(),
            "{kind}: detail 1 not larger"
        );
    }
}

#[test]
fn detail_is_clamped() {
    let a = Scene::build(SceneKind::Boxes, Scene::MAX_DETAIL);
    let b = Scene::build(SceneKind::Boxes, 1000);
    assert_eq!(a.content_hash(), b.content_hash());
}

#[test]
fn plant_and_statue_reach_a_million_triangles_at_detail_10() {
    for kind in [SceneKind::Plant, SceneKind::Statue] {
        let s = build_timed(kind, 10);
        assert!(
            s.triangle_count() >= 1_000_000,
            "{kind}: only {} triangles at detail 10",
            s.triangle_count()
        );
        if let Err(e) = s.validate() {
            panic!("{kind} detail 10: {e}");
        }
    }
}

#[test]
fn the_scale_details_give_the_scale_sizes() {
    // 100k and 1M here (4M is checked by the scale benchmark's test, which builds them).
    for kind in [
        SceneKind::Plant,
        SceneKind::Statue,
        SceneKind::City,
        SceneKind::Forest,
    ] {
        for &size in &super::SCALE_SIZES[..2] {
            let detail = Scene::detail_for(kind, size).expect("a scale table");
            let s = build_timed(kind, detail);
            let ratio = s.triangle_count() as f64 / size as f64;
            assert!(
                (0.6..=1.6).contains(&ratio),
                "{kind} detail {detail}: {} triangles for {size}",
                s.triangle_count()
            );
            // Clusters small enough for per-subdivision culling (the paper's): no object
            // holds more than 2% of the scene, or 20k triangles.
            let largest = s
                .objects
                .iter()
                .map(Object::triangle_count)
                .max()
                .unwrap_or(0);
            assert!(
                largest <= (s.triangle_count() / 50).max(20_000),
                "{kind} detail {detail}: an object of {largest} triangles"
            );
        }
    }
    assert_eq!(Scene::detail_for(SceneKind::Boxes, 1_000_000), None);
}

#[test]
fn statue_clusters_are_sized_for_culling() {
    for detail in [0, 10] {
        let s = Scene::build(SceneKind::Statue, detail);
        let clusters: Vec<&Object> = s
            .objects
            .iter()
            .filter(|o| o.triangle_count() > 100)
            .collect();
        assert!(clusters.len() >= 6, "{}", clusters.len());
        for o in clusters {
            assert!(
                (2000..=8000).contains(&o.triangle_count()),
                "{}",
                o.triangle_count()
            );
        }
    }
}

#[test]
fn statue_surface_is_watertight_at_the_cube_seams() {
    // Every vertex on the border of a cube face's grid has a bit-identical twin on the
    // neighbouring face.
    use std::collections::HashMap;
    let s = Scene::build(SceneKind::Statue, 0);
    let n = statue::face_resolution(0) as usize;
    let row = n + 1;
    let first = s.vertices.len() - 6 * row * row;
    let key = |v: &Vertex| v.position.map(|c| (c + 0.0).to_bits());
    let mut count: HashMap<[u32; 3], usize> = HashMap::new();
    let mut border = Vec::new();
    for f in 0..6 {
        for j in 0..row {
            for i in 0..row {
                if i == 0 || j == 0 || i == n || j == n {
                    let v = &s.vertices[first + f * row * row + j * row + i];
                    *count.entry(key(v)).or_default() += 1;
                    border.push(*v);
                }
            }
        }
    }
    for v in &border {
        assert!(count[&key(v)] >= 2, "seam vertex without a twin: {v:?}");
    }
}

#[test]
fn default_cameras_look_down_on_the_scene() {
    for kind in SceneKind::ALL {
        let s = Scene::build(kind, 0);
        let pose = s.camera;
        let pitch = pose.pitch_deg();
        assert!((-40.0..=-5.0).contains(&pitch), "{kind}: pitch {pitch}");
        assert!(pose.near > 0.0 && pose.far > pose.near);
        let cam = s.default_camera(16.0 / 9.0, 720.0);
        assert_eq!(cam.validate(), Ok(()), "{kind}");
        // Not inside any object.
        if let Some(why) = inside_geometry(&s, pose.position) {
            panic!("{kind}: camera {why}");
        }
        // The frustum meets the scene bounds.
        let pts = crate::math::geometry::frustum::receiver_points(
            &cam,
            cam.near,
            cam.far,
            Some(&s.bounds),
        );
        assert!(!pts.is_empty(), "{kind}: the camera sees nothing");
        // The view centre ray hits the ground plane (at the height of the ground under the
        // camera) inside the scene, within the depth range.
        let f = cam.forward;
        let dist = (ground_y(kind, cam.position.x, cam.position.z) - cam.position.y) / f.y;
        let hit = cam.position + f * dist;
        assert!(
            dist > cam.near && dist < 0.5 * cam.far,
            "{kind}: ground at {dist}"
        );
        assert!(
            s.bounds.contains(DVec3::new(hit.x, 0.0, hit.z), 0.0),
            "{kind}: centre ray hits the ground outside the scene at {hit}"
        );
        // The default light falls from above.
        let light = s.default_light(&cam);
        assert!(
            light.direction.y < -0.5,
            "{kind}: light {:?}",
            light.direction
        );
        let gamma = light.view_angle(&cam).to_degrees();
        assert!((gamma - s.light_view_angle_deg).abs() < 1e-6);
        assert!((20.0..=60.0).contains(&s.light_view_angle_deg));
    }
    let city = Scene::build(SceneKind::City, 0);
    assert!(city.camera.far / city.camera.near >= 1000.0);
    let height = city.camera.position.y;
    assert!((1.8..=10.0).contains(&height), "city camera at {height} m");
}

#[test]
fn camera_paths_loop_smoothly_and_stay_finite() {
    for kind in SceneKind::ALL {
        let s = Scene::build(kind, 0);
        let path = &s.path;
        assert!(
            (4..=8).contains(&path.keys.len()),
            "{kind}: {} keys",
            path.keys.len()
        );
        assert_eq!(path.sample(0.0), path.sample(1.0), "{kind}");
        assert_eq!(path.sample(0.25), path.sample(-0.75), "{kind}");
        assert_eq!(path.sample(f64::NAN), path.sample(0.0));
        assert_eq!(path.sample(f64::INFINITY), path.sample(0.0));
        // rem_euclid rounds a tiny negative t up to 1.0.
        assert_eq!(path.sample(-1e-300), path.sample(0.0));
        let n = path.keys.len();
        for (k, key) in path.keys.iter().enumerate() {
            let p = path.sample(k as f64 / n as f64);
            assert!(
                (p.position - key.position).length() < 1e-9,
                "{kind} key {k}"
            );
        }
        let size = s.bounds.diagonal();
        let steps = 2000;
        let mut prev = path.sample(0.0);
        let mut max_above = 0.0f64;
        for i in 0..=steps {
            let t = i as f64 / steps as f64 * 1.5 - 0.25;
            let p = path.sample(t);
            let finite = p.position.is_finite()
                && p.target.is_finite()
                && p.fov_y_deg.is_finite()
                && p.near.is_finite()
                && p.far.is_finite();
            assert!(finite, "{kind}: t {t}: {p:?}");
            assert!(
                (p.target - p.position).length() > 1.0,
                "{kind}: t {t}: target on the eye"
            );
            assert!(p.near > 0.0 && p.far > p.near);
            assert_eq!(p.camera(1.5, 600.0).validate(), Ok(()), "{kind} t {t}");
            // Continuity: a small step in t moves the camera a small part of the scene.
            if i > 0 {
                let jump = (p.position - prev.position).length();
                assert!(jump < 0.02 * size, "{kind}: jump of {jump} m at t {t}");
            }
            prev = p;
            // Looking down, and not inside an object.
            assert!(p.pitch_deg() < 0.0, "{kind}: t {t}: looks up");
            if let Some(why) = inside_geometry(&s, p.position) {
                panic!("{kind}: t {t}: path at {} {why}", p.position);
            }
            if kind == SceneKind::Forest {
                // The trail is walked near the ground, where the far/near range is widest.
                let above = p.position.y - ground_y(kind, p.position.x, p.position.z);
                max_above = max_above.max(above);
            }
        }
        if kind == SceneKind::Forest {
            assert!(
                max_above < 6.0,
                "{kind}: path {max_above} m above the terrain"
            );
        }
    }
}

#[test]
fn camera_path_edge_cases() {
    let empty = CameraPath { keys: Vec::new() };
    assert_eq!(empty.sample(0.3), CameraPose::default());
    let one = CameraPath {
        keys: vec![CameraPose::default()],
    };
    assert_eq!(one.sample(0.7), CameraPose::default());
    let a = CameraPose::default();
    let b = CameraPose {
        position: DVec3::new(10.0, 5.0, 0.0),
        fov_y_deg: 40.0,
        ..a
    };
    let two = CameraPath { keys: vec![a, b] };
    let mid = two.sample(0.25);
    assert!((mid.fov_y_deg - 50.0).abs() < 1e-12);
    assert!(mid.position.is_finite());
}

#[test]
fn camera_pose_builds_the_camera() {
    let pose =
        CameraPose::from_angles(DVec3::new(1.0, 2.0, 3.0), 0.0, -30.0, 10.0, 50.0, 0.2, 90.0);
    assert!((pose.pitch_deg() + 30.0).abs() < 1e-9);
    let cam = pose.camera(2.0, 480.0);
    assert_eq!(cam.position, pose.position);
    assert!((cam.forward - pose.forward()).length() < 1e-12);
    assert!(cam.forward.z < 0.0 && cam.forward.x.abs() < 1e-12);
    assert!((cam.fov_y - 50f64.to_radians()).abs() < 1e-12);
    assert_eq!(
        (cam.aspect, cam.near, cam.far, cam.height_px),
        (2.0, 0.2, 90.0, 480.0)
    );
    let left = CameraPose::from_angles(DVec3::ZERO, 90.0, 0.0, 1.0, 60.0, 0.1, 10.0);
    assert!((left.forward() - DVec3::NEG_X).length() < 1e-12);
}

#[test]
fn scene_names_round_trip() {
    for kind in SceneKind::ALL {
        assert_eq!(kind.name().parse::<SceneKind>(), Ok(kind));
        assert_eq!(kind.to_string(), kind.name());
        let json = serde_json::to_string(&kind).unwrap_or_default();
        assert_eq!(json, format!("\"{}\"", kind.name()));
        assert_eq!(serde_json::from_str::<SceneKind>(&json).ok(), Some(kind));
    }
    assert_eq!(" City ".parse::<SceneKind>(), Ok(SceneKind::City));
    let err = "castle".parse::<SceneKind>().err().unwrap_or_default();
    assert!(err.contains("castle"), "{err}");
    for kind in SceneKind::ALL {
        assert!(err.contains(kind.name()), "{err}");
    }
}
