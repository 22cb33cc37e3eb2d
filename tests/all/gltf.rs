//! The glTF importer against files this test writes itself: a box as .glb and as embedded
//! .gltf, transforms (mirroring included), strips and fans, and broken files of every kind,
//! which must give a clear error and never a panic. Then a box rendered headless with shadows.

use crate::common::gltf_files::{bytes_of, card_glb, cube, cube_document, cube_glb, embedded, glb};
use crate::common::gpu_or_skip;
use glam::{DVec3, Vec3};
use serde_json::{Value, json};
use ssm::math::{Method, MethodSettings, build_plan};
use ssm::platform::headless::{Target, render_frame};
use ssm::render::{GpuScene, RenderSettings, Renderer};
use ssm::scene::gltf_import::{BufferSource, load, load_file};
use ssm::scene::{Scene, SceneKind};

/// Every triangle's winding agrees with its vertex normals, which point away from `centre`.
fn faces_outward(s: &Scene, model_triangles: usize, centre: DVec3) {
    for t in s.indices.chunks_exact(3).take(model_triangles) {
        let p = [t[0], t[1], t[2]].map(|i| Vec3::from(s.vertices[i as usize].position));
        let n = Vec3::from(s.vertices[t[0] as usize].normal);
        let face = (p[1] - p[0]).cross(p[2] - p[0]);
        assert!(face.dot(n) > 0.0, "winding against the normal: {p:?} {n}");
        let mid = (p[0] + p[1] + p[2]) / 3.0;
        assert!(
            n.dot(mid - centre.as_vec3()) > 0.0,
            "normal {n} points inwards at {mid}"
        );
    }
}

#[test]
fn a_glb_box_with_a_transform_loads_with_ground_camera_and_objects() {
    let bytes =
        cube_glb(json!({"mesh": 0, "translation": [0.0, 1.0, 0.0], "scale": [2.0, 2.0, 2.0]}));
    let s = load(&bytes, BufferSource::None).expect("loads");
    assert_eq!(s.kind, SceneKind::Gltf);
    s.validate().expect("a valid scene");
    // 12 cube triangles and the ground's 2, as two objects.
    assert_eq!(s.triangle_count(), 14);
    assert_eq!(s.objects.len(), 2);
    let cube_box = s.objects[0].bounds;
    assert!(
        (cube_box.min - DVec3::new(-1.0, 0.0, -1.0)).length() < 1e-6,
        "{cube_box:?}"
    );
    assert!(
        (cube_box.max - DVec3::new(1.0, 2.0, 1.0)).length() < 1e-6,
        "{cube_box:?}"
    );
    // The ground lies just under the cube and reaches well beyond it.
    let ground = s.objects[1].bounds;
    assert!(ground.max.y <= 0.0 && ground.max.y > -0.01, "{ground:?}");
    assert!(ground.max.x > 4.0 && ground.min.z < -4.0);
    // The base colour factor.
    let c = s.vertices[0].color;
    assert!((c[0] - 0.8).abs() < 1e-6 && (c[1] - 0.2).abs() < 1e-6);
    faces_outward(&s, 12, DVec3::new(0.0, 1.0, 0.0));
    // The camera frames it.
    let cam = s.default_camera(4.0 / 3.0, 480.0);
    assert_eq!(cam.validate(), Ok(()));
    let seen =
        ssm::math::geometry::frustum::receiver_points(&cam, cam.near, cam.far, Some(&cube_box));
    assert!(!seen.is_empty(), "the camera does not see the model");
    // Whole: every corner of the model's box is in front of the camera, within near and far,
    // and inside the field of view (its view-space x and y within depth times the tangents).
    let (up, right) = (cam.up.normalize(), cam.right());
    for i in 0..8 {
        let c = DVec3::new(
            if i & 1 == 0 {
                cube_box.min.x
            } else {
                cube_box.max.x
            },
            if i & 2 == 0 {
                cube_box.min.y
            } else {
                cube_box.max.y
            },
            if i & 4 == 0 {
                cube_box.min.z
            } else {
                cube_box.max.z
            },
        );
        let z = cam.view_depth(c);
        let d = c - cam.position;
        let (x, y) = (d.dot(right) / z, d.dot(up) / z);
        assert!(z > cam.near && z < cam.far, "corner {c}: depth {z}");
        assert!(
            x.abs() <= cam.tan_half_fov_x() && y.abs() <= cam.tan_half_fov_y(),
            "corner {c} outside the view ({x}, {y})"
        );
    }
    assert!(s.path.keys.len() >= 4);
}

#[test]
fn an_embedded_gltf_without_normals_or_indices_gets_flat_normals() {
    let (pos, _, idx) = cube();
    // Unindexed: the 36 corners in triangle order, positions only.
    let flat: Vec<[f32; 3]> = idx.iter().map(|&i| pos[i as usize]).collect();
    let bin = bytes_of(&flat);
    let doc = json!({
        "asset": {"version": "2.0"},
        "scenes": [{"nodes": [0]}],
        "nodes": [{"mesh": 0}],
        "meshes": [{"primitives": [{"attributes": {"POSITION": 0}}]}],
        "buffers": [{"byteLength": bin.len()}],
        "bufferViews": [{"buffer": 0, "byteLength": bin.len()}],
        "accessors": [{"bufferView": 0, "componentType": 5126, "count": flat.len(), "type": "VEC3",
                       "min": [-0.5, -0.5, -0.5], "max": [0.5, 0.5, 0.5]}]
    });
    let s = load(&embedded(&doc, &bin), BufferSource::None).expect("loads");
    s.validate().expect("valid");
    assert_eq!(s.triangle_count(), 14);
    faces_outward(&s, 12, DVec3::ZERO);
    // Flat: each triangle's three normals are equal.
    for t in s.indices.chunks_exact(3).take(12) {
        let n = [t[0], t[1], t[2]].map(|i| Vec3::from(s.vertices[i as usize].normal));
        assert!(n[0].distance(n[1]) < 1e-6 && n[0].distance(n[2]) < 1e-6);
    }
    // No material: white.
    assert_eq!(s.vertices[0].color, [1.0, 1.0, 1.0]);
}

#[test]
fn a_mirroring_node_keeps_front_faces_outward() {
    for scale in [[-1.0, 1.0, 1.0], [1.0, -2.0, 1.0], [-1.0, -1.0, -1.0]] {
        let bytes = cube_glb(json!({"mesh": 0, "scale": scale}));
        let s = load(&bytes, BufferSource::None).expect("loads");
        faces_outward(&s, 12, DVec3::ZERO);
    }
    // Nested transforms multiply: parent translation, child rotation about y by 90 degrees.
    let (mut doc, bin) = cube_document(
        json!({}),
        json!({"translation": [5.0, 0.0, 0.0], "children": [1]}),
    );
    doc["nodes"]
        .as_array_mut()
        .expect("nodes")
        .push(json!({"mesh": 0, "rotation": [0.0, std::f32::consts::FRAC_1_SQRT_2, 0.0, std::f32::consts::FRAC_1_SQRT_2]}));
    let s = load(&glb(&doc, &bin), BufferSource::None).expect("loads");
    let b = s.objects[0].bounds;
    assert!(
        (0.5 * (b.min + b.max) - DVec3::new(5.0, 0.0, 0.0)).length() < 1e-5,
        "{b:?}"
    );
}

#[test]
fn strips_and_fans_become_triangles_and_points_are_left_out() {
    let quad: [[f32; 3]; 4] = [
        [0.0, 0.0, 0.0],
        [1.0, 0.0, 0.0],
        [1.0, 0.0, -1.0],
        [0.0, 0.0, -1.0],
    ];
    let bin = bytes_of(&quad);
    let doc = |mode: u32| {
        json!({
            "asset": {"version": "2.0"},
            "scenes": [{"nodes": [0]}],
            "nodes": [{"mesh": 0}],
            "meshes": [{"primitives": [{"attributes": {"POSITION": 0}, "mode": mode}]}],
            "buffers": [{"byteLength": bin.len()}],
            "bufferViews": [{"buffer": 0, "byteLength": bin.len()}],
            "accessors": [{"bufferView": 0, "componentType": 5126, "count": 4, "type": "VEC3",
                           "min": [0.0, 0.0, -1.0], "max": [1.0, 0.0, 0.0]}]
        })
    };
    // Fan 0-1-2, 0-2-3; strip 0-1-2, 2-1-3 (a bow tie here, still two triangles).
    for mode in [5, 6] {
        let s = load(&glb(&doc(mode), &bin), BufferSource::None).expect("loads");
        assert_eq!(s.triangle_count(), 2 + 2, "mode {mode}");
        s.validate().expect("valid");
    }
    // Points only: nothing to draw, said so.
    let e = load(&glb(&doc(0), &bin), BufferSource::None).expect_err("points");
    assert!(e.contains("nothing to draw"), "{e}");
}

#[test]
fn external_buffers_load_from_the_directory_and_not_from_bytes() {
    let dir = std::env::temp_dir().join(format!("ssm-gltf-test-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("dir");
    let (doc, bin) = cube_document(json!({"uri": "cube%20data.bin"}), json!({"mesh": 0}));
    std::fs::write(dir.join("cube data.bin"), &bin).expect("bin");
    let path = dir.join("cube.gltf");
    std::fs::write(&path, serde_json::to_vec(&doc).expect("json")).expect("gltf");
    let s = load_file(&path).expect("loads with its .bin");
    assert_eq!(s.triangle_count(), 14);
    let bytes = std::fs::read(&path).expect("read");
    let e = load(&bytes, BufferSource::None).expect_err("no directory");
    assert!(e.contains("external file"), "{e}");
    std::fs::remove_file(dir.join("cube data.bin")).expect("rm");
    let e = load_file(&path).expect_err("missing .bin");
    assert!(e.contains("cannot read"), "{e}");
    // A URI that climbs out of the directory is refused.
    let (doc, _) = cube_document(json!({"uri": "../secret.bin"}), json!({"mesh": 0}));
    std::fs::write(&path, serde_json::to_vec(&doc).expect("json")).expect("gltf");
    let e = load_file(&path).expect_err("outside");
    assert!(e.contains("outside"), "{e}");
    let e = load_file(&dir.join("nope.glb")).expect_err("no file");
    assert!(e.contains("cannot read"), "{e}");
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn broken_files_give_clear_errors() {
    let good = cube_glb(json!({"mesh": 0}));
    let (doc, bin) = cube_document(json!({}), json!({"mesh": 0}));
    let edit = |f: &dyn Fn(&mut Value)| {
        let mut d = doc.clone();
        f(&mut d);
        glb(&d, &bin)
    };
    let mut nan_bin = bin.clone();
    nan_bin[..4].copy_from_slice(&f32::NAN.to_le_bytes());
    let mut bad_index = bin.clone();
    let idx_off = bin.len() - 72;
    bad_index[idx_off..idx_off + 2].copy_from_slice(&999u16.to_le_bytes());
    let cases: Vec<(&str, Vec<u8>, &str)> = vec![
        ("empty", Vec::new(), "not a valid glTF"),
        ("text", b"hello, world".to_vec(), "not a valid glTF"),
        (
            "truncated glb",
            good[..good.len() / 2].to_vec(),
            "not a valid glTF",
        ),
        (
            "bin shorter than declared",
            {
                let mut d = doc.clone();
                d["buffers"][0]["byteLength"] = json!(bin.len() + 64);
                d["bufferViews"][2]["byteLength"] = json!(72 + 64);
                glb(&d, &bin)
            },
            "declares",
        ),
        ("NaN position", glb(&doc, &nan_bin), "NaN"),
        (
            "a cycle of nodes",
            edit(&|d| {
                d["nodes"] = json!([{"mesh": 0, "children": [1]}, {"children": [0]}]);
            }),
            "cycle",
        ),
        ("index out of range", glb(&doc, &bad_index), "out of range"),
        (
            "required extension",
            edit(&|d| {
                d["extensionsRequired"] = json!(["KHR_draco_mesh_compression"]);
                d["extensionsUsed"] = json!(["KHR_draco_mesh_compression"]);
            }),
            "KHR_draco_mesh_compression",
        ),
        (
            "accessor past its view",
            edit(&|d| d["accessors"][0]["count"] = json!(1000)),
            "could not be read",
        ),
        (
            "quantized positions",
            edit(&|d| {
                d["accessors"][0]["componentType"] = json!(5122);
                d["accessors"][0]["count"] = json!(24);
            }),
            "float vec3",
        ),
        (
            "no scenes",
            edit(&|d| {
                d.as_object_mut().expect("obj").remove("scene");
                d["scenes"] = json!([]);
            }),
            "no scene",
        ),
        (
            "mesh without positions",
            edit(&|d| {
                d["meshes"][0]["primitives"][0]["attributes"] = json!({"NORMAL": 1});
            }),
            "POSITION",
        ),
        (
            "overflowing transform",
            edit(&|d| {
                d["nodes"][0]["matrix"] = json!([
                    1e308, 0, 0, 0, 0, 1e308, 0, 0, 0, 0, 1e308, 0, 1e308, 0, 0, 1
                ])
            }),
            "non-finite",
        ),
        (
            "bad base64",
            {
                let mut e: Value = serde_json::from_slice(&embedded(&doc, &bin)).expect("json");
                e["buffers"][0]["uri"] = json!("data:application/octet-stream;base64,@@@@");
                serde_json::to_vec(&e).expect("json")
            },
            "base64",
        ),
    ];
    for (name, bytes, expect) in cases {
        match load(&bytes, BufferSource::None) {
            Ok(_) => panic!("{name}: loaded"),
            Err(e) => assert!(
                e.contains(expect),
                "{name}: the message should say '{expect}': {e}"
            ),
        }
    }
}

/// The cube with every kind of index the format has: cameras, skins, animations, morph targets,
/// a sparse accessor, textures with samplers and an image in a buffer view, every texture slot
/// of a material, child nodes. It loads (the importer reads none of the extras).
fn document_with_every_index() -> (Value, Vec<u8>) {
    let (mut d, bin) = cube_document(json!({}), json!({"mesh": 0}));
    let f32s = |count: usize, kind: &str| json!({"bufferView": 0, "componentType": 5126, "count": count, "type": kind});
    let accessors = d["accessors"].as_array_mut().expect("accessors");
    accessors.push(
        json!({"bufferView": 0, "componentType": 5126, "count": 2, "type": "SCALAR",
                          "min": [-0.5], "max": [0.5]}),
    );
    accessors.push(f32s(2, "VEC3"));
    accessors.push(f32s(1, "MAT4"));
    let mut sparse = f32s(24, "VEC3");
    sparse["sparse"] = json!({"count": 1,
        "indices": {"bufferView": 2, "componentType": 5123},
        "values": {"bufferView": 1}});
    accessors.push(sparse);
    d["bufferViews"]
        .as_array_mut()
        .expect("views")
        .push(json!({"buffer": 0, "byteOffset": 0, "byteLength": 16}));
    d["images"] = json!([{"bufferView": 3, "mimeType": "image/png"}]);
    d["samplers"] = json!([{}]);
    d["textures"] = json!([{"sampler": 0, "source": 0}]);
    let tex = json!({"index": 0});
    d["materials"][0]["pbrMetallicRoughness"]["baseColorTexture"] = tex.clone();
    d["materials"][0]["pbrMetallicRoughness"]["metallicRoughnessTexture"] = tex.clone();
    for slot in ["normalTexture", "occlusionTexture", "emissiveTexture"] {
        d["materials"][0][slot] = tex.clone();
    }
    d["meshes"][0]["primitives"][0]["targets"] = json!([{"POSITION": 6}]);
    d["cameras"] = json!([{"type": "perspective", "perspective": {"yfov": 1.0, "znear": 0.1}}]);
    d["nodes"] = json!([
        {"mesh": 0, "camera": 0, "children": [1],
         "extensions": {"EXT_mesh_gpu_instancing": {"attributes": {"TRANSLATION": 4}}}},
        {"skin": 0},
    ]);
    d["skins"] = json!([{"inverseBindMatrices": 5, "skeleton": 1, "joints": [1]}]);
    d["animations"] = json!([{
        "channels": [{"sampler": 0, "target": {"node": 1, "path": "scale"}}],
        "samplers": [{"input": 3, "output": 4}]
    }]);
    (d, bin)
}

/// The first value at a reference path (`*`: any element, `~`: any value), if present.
fn place_mut<'a>(v: &'a mut Value, path: &str) -> Option<&'a mut Value> {
    let steps: Vec<&str> = path.split('/').collect();
    place_in(v, &steps)
}

fn place_in<'a>(v: &'a mut Value, steps: &[&str]) -> Option<&'a mut Value> {
    let Some((step, rest)) = steps.split_first() else {
        return Some(v);
    };
    match *step {
        "*" => v
            .as_array_mut()?
            .iter_mut()
            .find_map(|item| place_in(item, rest)),
        "~" => v
            .as_object_mut()?
            .values_mut()
            .find_map(|item| place_in(item, rest)),
        key => place_in(v.get_mut(key)?, rest),
    }
}

#[test]
fn every_index_out_of_range_is_refused_in_one_line() {
    let (doc, bin) = document_with_every_index();
    load(&glb(&doc, &bin), BufferSource::None).expect("the full document loads");
    load(&embedded(&doc, &bin), BufferSource::None).expect("the full document loads embedded");
    let mut tried = 0;
    for (path, target) in ssm::scene::gltf_check::reference_paths() {
        for bad in [
            json!(99),
            json!(1_000_000_000_000u64),
            json!(-1),
            json!("0"),
        ] {
            let mut d = doc.clone();
            let place = place_mut(&mut d, path)
                .unwrap_or_else(|| panic!("the test document has no {path}"));
            *place = bad.clone();
            for bytes in [glb(&d, &bin), embedded(&d, &bin)] {
                let e = match load(&bytes, BufferSource::None) {
                    Ok(_) => panic!("{path} = {bad} (into {target}) loaded"),
                    Err(e) => e,
                };
                assert!(!e.contains('\n'), "{path} = {bad}: more than one line: {e}");
                // Our own line (gltf_check's, which runs before the crate reads the file),
                // naming the place: not the crate's words for it, nor a panic caught in it.
                let name = target.rsplit('/').next().unwrap_or(target);
                let ours = if bad.is_u64() {
                    e.contains(" does not exist: ") && e.contains(name)
                } else {
                    e.contains(" is not an index")
                };
                let first = path.split('/').next().unwrap_or(path);
                assert!(
                    ours && e.contains(first) && !e.contains("the glTF reader failed"),
                    "{path} = {bad}: not the check's own message naming {first} and {name}: {e}"
                );
                tried += 1;
            }
        }
    }
    assert_eq!(
        tried,
        2 * 4 * ssm::scene::gltf_check::reference_paths().count()
    );
}

/// The cube drawn three times by `EXT_mesh_gpu_instancing` (translations, and a scale on
/// the last), with extra accessors appended to the buffer; `counts` are the attributes'.
fn instanced_cube(required: bool, counts: (usize, usize)) -> Vec<u8> {
    let node = json!({"mesh": 0, "extensions": {"EXT_mesh_gpu_instancing": {"attributes": {
        "TRANSLATION": 3, "SCALE": 4}}}});
    let (mut doc, mut bin) = cube_document(json!({}), node);
    let translations: [[f32; 3]; 3] = [[-3.0, 0.0, 0.0], [0.0, 0.0, 0.0], [3.0, 0.0, 0.0]];
    let scales: [[f32; 3]; 3] = [[1.0; 3], [1.0; 3], [2.0, 2.0, 2.0]];
    let mut add = |values: &[[f32; 3]], count: usize| {
        let offset = bin.len();
        bin.extend(bytes_of(values));
        let view = doc["bufferViews"].as_array().map_or(0, Vec::len);
        doc["bufferViews"]
            .as_array_mut()
            .expect("views")
            .push(json!({"buffer": 0, "byteOffset": offset, "byteLength": 36}));
        doc["accessors"].as_array_mut().expect("accessors").push(
            json!({"bufferView": view, "componentType": 5126, "count": count, "type": "VEC3"}),
        );
    };
    add(&translations, counts.0);
    add(&scales, counts.1);
    doc["buffers"][0]["byteLength"] = json!(bin.len());
    doc["extensionsUsed"] = json!(["EXT_mesh_gpu_instancing"]);
    if required {
        doc["extensionsRequired"] = json!(["EXT_mesh_gpu_instancing"]);
    }
    glb(&doc, &bin)
}

#[test]
fn gpu_instancing_draws_the_mesh_once_per_instance() {
    for required in [false, true] {
        let s = load(&instanced_cube(required, (3, 3)), BufferSource::None).expect("loads");
        // Three cubes of 12 triangles, and the ground's 2.
        assert_eq!(s.triangle_count(), 3 * 12 + 2, "required {required}");
        // The instances' span: from -3.5 to 3 + 2 * 0.5 along x (the last scaled 2).
        let model: Vec<f32> = s
            .vertices
            .iter()
            .filter(|v| v.position[1] > -0.6)
            .map(|v| v.position[0])
            .collect();
        let (lo, hi) = model
            .iter()
            .fold((f32::INFINITY, f32::NEG_INFINITY), |(a, b), x| {
                (a.min(*x), b.max(*x))
            });
        assert!(
            (lo + 3.5).abs() < 1e-4 && (hi - 4.0).abs() < 1e-4,
            "{lo} {hi}"
        );
        s.validate().expect("valid");
    }
    // Attributes of different counts: a one-line error.
    let e = load(&instanced_cube(false, (3, 2)), BufferSource::None).expect_err("refused");
    assert!(
        e.contains("different counts") && e.lines().count() == 1,
        "{e}"
    );
}

#[test]
fn a_primitive_naming_a_missing_accessor_is_an_error_not_a_panic() {
    // The case that panicked inside gltf-json's validation (mesh.rs:151).
    let (mut doc, bin) = cube_document(json!({}), json!({"mesh": 0}));
    doc["meshes"][0]["primitives"][0]["attributes"]["POSITION"] = json!(3);
    let e = match load(&glb(&doc, &bin), BufferSource::None) {
        Ok(_) => panic!("loaded"),
        Err(e) => e,
    };
    assert_eq!(
        e,
        "meshes[0].primitives[0].attributes.POSITION = 3 does not exist: accessors has 3 entries"
    );
}

#[test]
fn no_corruption_of_a_good_file_panics() {
    let good = cube_glb(json!({"mesh": 0, "scale": [1.0, 2.0, 3.0]}));
    let mut state = 0x2545_F491_4F6C_DD1Du64;
    let mut next = || {
        state ^= state << 13;
        state ^= state >> 7;
        state ^= state << 17;
        state
    };
    let mut loaded = 0;
    for round in 0..600 {
        let mut b = good.clone();
        if round % 3 == 0 {
            b.truncate((next() as usize) % good.len());
        } else {
            for _ in 0..1 + next() % 8 {
                let i = (next() as usize) % b.len();
                b[i] = next() as u8;
            }
        }
        match load(&b, BufferSource::None) {
            Ok(s) => {
                // Whatever loads is a valid scene.
                s.validate().expect("valid");
                loaded += 1;
            }
            Err(e) => {
                // `load` turns a panic inside the gltf crate into an `Err`
                // (`gltf_check::guarded`): such an error means the checks before it missed
                // something, so it must never be one of them. Every refusal is one line.
                assert!(
                    !e.contains("the glTF reader failed on this file"),
                    "round {round}: a panic was caught: {e}"
                );
                assert_eq!(e.lines().count(), 1, "round {round}: {e}");
            }
        }
    }
    // Flipping a byte of the vertex data usually still loads; of the JSON, usually not.
    assert!(loaded > 0 && loaded < 600, "{loaded} of 600 loaded");
}

#[test]
fn a_loaded_box_renders_with_its_shadow_on_the_ground() {
    let Some(gpu) = gpu_or_skip("a_loaded_box_renders_with_its_shadow_on_the_ground") else {
        return;
    };
    let (w, h) = (256, 192);
    let mut renderer = Renderer::new(
        &gpu.device,
        &gpu.queue,
        ssm::platform::headless::COLOR_FORMAT,
    );
    let target = Target::new(&gpu.device, w, h);
    // A model of any scale is framed with near, far and biases that fit it: a 1 cm box, a
    // 1 m one and a 10 km one cast the same shadow (the same pixels, but for its edges).
    let mut masks: Vec<Vec<bool>> = Vec::new();
    for scale in [0.01, 1.0, 10_000.0] {
        let s = load(
            &cube_glb(json!({"mesh": 0, "scale": [scale, scale, scale]})),
            BufferSource::None,
        )
        .expect("loads");
        let cam = s.default_camera(f64::from(w) / f64::from(h), f64::from(h));
        let light = s.default_light(&cam);
        let settings = MethodSettings {
            method: Method::Ssm,
            k: 2,
            atlas_size: 1024,
            ..Default::default()
        };
        let plan = build_plan(&cam, &light, Some(&s.bounds), &settings).expect("plan");
        let gs = GpuScene::new(&gpu.device, &gpu.queue, &s).expect("scene fits");
        let lit = RenderSettings::default();
        let on = render_frame(&gpu, &mut renderer, &target, &gs, &plan, &cam, &lit).expect("frame");
        let off = RenderSettings {
            shadows: false,
            ..lit
        };
        let off =
            render_frame(&gpu, &mut renderer, &target, &gs, &plan, &cam, &off).expect("frame");
        let mask: Vec<bool> = on
            .image
            .pixels()
            .zip(off.image.pixels())
            .map(|(a, b)| shadow_differs(a, b))
            .collect();
        let differ = mask.iter().filter(|&&d| d).count();
        let frac = differ as f64 / f64::from(w * h);
        assert!(
            frac > 0.01,
            "scale {scale}: the shadow covers {frac} of the image"
        );
        assert!(
            frac < 0.5,
            "scale {scale}: the shadow covers {frac} of the image"
        );
        masks.push(mask);
    }
    let area = masks[1].iter().filter(|&&d| d).count();
    for (i, scale) in [(0, 0.01), (2, 10_000.0)] {
        let apart = masks[i]
            .iter()
            .zip(&masks[1])
            .filter(|(a, b)| a != b)
            .count();
        eprintln!("scale {scale}: {apart} shadow pixels differ from the 1 m box's {area}");
        assert!(
            (apart as f64) < 0.05 * area as f64,
            "scale {scale}: {apart} shadow pixels differ from the 1 m box's {area}"
        );
    }
}

#[test]
fn base_colour_textures_and_alpha_masks_are_imported_only_where_used() {
    let masked = load(&card_glb("MASK"), BufferSource::None).expect("loads");
    let m = masked
        .materials
        .as_ref()
        .expect("a textured model has materials");
    assert_eq!(
        (m.layers.len(), m.layer_size),
        (2, 16),
        "white + the card's texture"
    );
    assert_eq!(m.materials.len(), 2);
    assert_eq!(m.materials[1].layer, 1);
    assert_eq!(m.materials[1].alpha_cutoff, Some(0.5));
    assert_eq!(masked.surfaces.len(), masked.vertices.len());
    // The card is masked and reads material 1 with its texture coordinates; the ground added
    // under it is neither.
    let card = &masked.objects[0];
    assert!(card.masked);
    assert!(!masked.objects.last().expect("ground").masked);
    let card_surfaces: Vec<_> = masked.indices[card.index_range()]
        .iter()
        .map(|&i| masked.surfaces[i as usize])
        .collect();
    assert!(card_surfaces.iter().all(|s| s.material == 1));
    assert!(card_surfaces.iter().any(|s| s.uv == [1.0, 0.0]));
    let ground = masked.objects.last().expect("ground");
    assert!(
        masked.indices[ground.index_range()]
            .iter()
            .all(|&i| masked.surfaces[i as usize].material == 0)
    );
    // The texture's left half is red and opaque, its right half clear.
    let top = &m.layers[1][0];
    assert_eq!(&top[0..4], &[230, 20, 20, 255]);
    assert_eq!(top[4 * 15 + 3], 0);
    masked.validate().expect("valid");

    let opaque = load(&card_glb("OPAQUE"), BufferSource::None).expect("loads");
    assert!(opaque.objects.iter().all(|o| !o.masked));
    assert!(opaque.materials.is_some(), "textured, so it has materials");
    // Plain colours need nothing: no surfaces, no materials.
    let plain = load(&cube_glb(json!({"mesh": 0})), BufferSource::None).expect("loads");
    assert!(plain.materials.is_none() && plain.surfaces.is_empty());
    assert!(plain.notes.is_empty());
}

#[test]
fn a_texture_that_does_not_decode_is_left_out_in_one_line_and_the_model_loads() {
    for mode in ["OPAQUE", "MASK"] {
        let mut bytes = card_glb(mode);
        let at = bytes
            .windows(4)
            .position(|w| w == b"\x89PNG")
            .expect("the PNG is in the file");
        bytes[at..at + 16].fill(7);
        let s = load(&bytes, BufferSource::None).expect("the model still loads");
        assert_eq!(s.notes.len(), 1, "{:?}", s.notes);
        assert!(
            s.notes[0].starts_with("image 0 (material 0) left out"),
            "{:?}",
            s.notes
        );
        assert!(!s.notes[0].contains('\n'));
        // Opaque and untextured: nothing needed; masked: the mask stays, on the factor's alpha.
        match mode {
            "OPAQUE" => assert!(s.materials.is_none()),
            _ => {
                let m = s.materials.expect("masked");
                assert_eq!(m.materials[1].layer, 0);
                assert_eq!(m.layers.len(), 1);
            }
        }
    }
}

/// Whether a pixel with shadows on differs from it with them off (by more than 24 of 255 in
/// a channel): where a shadow falls.
fn shadow_differs(on: &image::Rgba<u8>, off: &image::Rgba<u8>) -> bool {
    on.0.iter().zip(off.0).any(|(x, y)| x.abs_diff(y) > 24)
}

/// Pixels of `image` where green dominates (the card's clear half) and where red does (its
/// opaque half).
fn green_and_red(image: &image::RgbaImage) -> (usize, usize) {
    let count = |f: fn(&image::Rgba<u8>) -> bool| image.pixels().filter(|p| f(p)).count();
    (
        count(|p| p[1] > p[0].saturating_add(50) && p[1] > p[2].saturating_add(50)),
        count(|p| p[0] > p[1].saturating_add(50) && p[0] > p[2].saturating_add(50)),
    )
}

#[test]
fn a_masked_card_casts_the_shape_of_its_texture_not_of_its_quad() {
    let Some(gpu) = gpu_or_skip("a_masked_card_casts_the_shape_of_its_texture_not_of_its_quad")
    else {
        return;
    };
    let (w, h) = (256, 192);
    let mut renderer = Renderer::new(
        &gpu.device,
        &gpu.queue,
        ssm::platform::headless::COLOR_FORMAT,
    );
    let target = Target::new(&gpu.device, w, h);
    // (shadow pixels, green pixels, red pixels) of the card drawn with `mode`.
    let mut look = |mode: &str| {
        let s = load(&card_glb(mode), BufferSource::None).expect("loads");
        let gs = GpuScene::new(&gpu.device, &gpu.queue, &s).expect("scene fits");
        assert!(gs.textured());
        let settings = MethodSettings {
            method: Method::Ssm,
            k: 2,
            atlas_size: 1024,
            ..Default::default()
        };
        let lit = RenderSettings::default();
        let off = RenderSettings {
            shadows: false,
            ..lit
        };
        let mut frame = |cam: &ssm::math::Camera, light: &ssm::math::Light, r: &RenderSettings| {
            let plan = build_plan(cam, light, Some(&s.bounds), &settings).expect("plan");
            render_frame(&gpu, &mut renderer, &target, &gs, &plan, cam, r)
                .expect("frame")
                .image
        };
        // The card's face, from the scene's camera: its colours.
        let front = s.default_camera(f64::from(w) / f64::from(h), f64::from(h));
        let (green, red) = green_and_red(&frame(&front, &s.default_light(&front), &off));
        // Its shadow, from straight above, where the card is edge-on and hides none of it and
        // the ground is parallel to the image (areas keep their ratios).
        let mut top = ssm::math::Camera::look_at(
            DVec3::new(0.0, 9.0, -1.5),
            DVec3::new(0.0, 0.0, -1.5),
            DVec3::NEG_Z,
        );
        (top.near, top.far, top.fov_y) = (0.5, 30.0, 50f64.to_radians());
        (top.aspect, top.height_px) = (f64::from(w) / f64::from(h), f64::from(h));
        let light = ssm::math::Light {
            direction: DVec3::new(0.3, -1.0, -0.9).normalize(),
        };
        let on = frame(&top, &light, &lit);
        let shadow = on
            .pixels()
            .zip(frame(&top, &light, &off).pixels())
            .filter(|(a, b)| shadow_differs(a, b))
            .count();
        (shadow, green, red)
    };
    let (opaque_shadow, opaque_green, opaque_red) = look("OPAQUE");
    let (masked_shadow, masked_green, masked_red) = look("MASK");
    // The texture is sampled: both halves show on the opaque card, only red on the masked.
    assert!(
        opaque_green > 200 && opaque_red > 200,
        "{opaque_green} {opaque_red}"
    );
    assert!(masked_red > 200, "{masked_red}");
    assert!(
        masked_green < 10,
        "the clear half is cut away: {masked_green} green pixels"
    );
    // The shadow is the opaque half's: about half the quad's.
    let ratio = masked_shadow as f64 / opaque_shadow as f64;
    eprintln!(
        "shadow ratio {ratio} ({masked_shadow} / {opaque_shadow}), colours {opaque_green} {opaque_red} {masked_green} {masked_red}"
    );
    assert!(opaque_shadow > 500, "{opaque_shadow}");
    assert!(
        (0.4..0.6).contains(&ratio),
        "masked shadow {masked_shadow} px against the quad's {opaque_shadow} px"
    );
}
