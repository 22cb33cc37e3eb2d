//! glTF 2.0 scenes (`.glb`, or `.gltf` with embedded or external buffers), read with the `gltf`
//! crate into the same [`Scene`] the procedural generators build.
//!
//! What is taken: the default scene (else the first), every node's mesh with the node's world
//! transform (once per instance of `EXT_mesh_gpu_instancing`, the instance's transform after the
//! node's) (negative scale flips the winding, so front faces stay front faces), triangle primitives
//! (strips and fans are turned into lists; points and lines are left out), positions, normals
//! (computed per face where a primitive has none) and the base colour (the material's factor times
//! `COLOR_0`), the base colour texture and alpha mask (`gltf_material`). Every primitive instance
//! is an [`Object`](crate::scene::Object), split into runs of at most [`MAX_OBJECT_TRIANGLES`] so
//! that culling per subdivision has something to cull. A ground plane is added under the model (a
//! shadow needs a receiver) and a camera looks at it from above and in front; the camera path
//! orbits it.
//!
//! Every way a file can be wrong ends in an `Err` with a message that names the file's part
//! (not a panic): not glTF at all, failed validation, a buffer missing or shorter than declared,
//! an external buffer in the browser, a required extension (Draco, ...), quantized or non-float
//! positions, indices out of range, NaN or infinite positions, nothing to draw, an index of the
//! document that points past its array, and anything that makes the `gltf` crate panic.

use glam::{DMat3, DMat4, DVec3, Vec3};

use super::gltf_material::{Look, Looks};
pub use super::gltf_uri::BufferSource;
use super::gltf_uri::read_uri;
use super::material::Surface;
use super::mesh::MeshBuilder;
use super::types::{CameraPath, CameraPose, Scene, SceneKind};

/// The most triangles one object gets before a primitive is split into several.
pub const MAX_OBJECT_TRIANGLES: usize = 4096;

/// Reads a glTF file from disk (native).
#[cfg(not(target_arch = "wasm32"))]
pub fn load_file(path: &std::path::Path) -> Result<Scene, String> {
    let bytes = std::fs::read(path).map_err(|e| format!("cannot read {}: {e}", path.display()))?;
    let dir = path.parent().unwrap_or(std::path::Path::new("."));
    load(&bytes, BufferSource::Directory(dir)).map_err(|e| format!("{}: {e}", path.display()))
}

/// Reads a glTF document from its bytes (`.glb` or `.gltf`). Every index in the document is
/// checked first ([`super::gltf_check`]), and every call into the `gltf` crate is guarded: a
/// panic there is an `Err` like any other.
pub fn load(bytes: &[u8], external: BufferSource) -> Result<Scene, String> {
    super::gltf_check::guarded(|| load_unguarded(bytes, &external))
}

fn load_unguarded(bytes: &[u8], external: &BufferSource) -> Result<Scene, String> {
    // Our checks of the JSON come before the crate reads a thing: its reading (serde's types)
    // and its validation would answer a bad index with their own words, or a panic.
    let root = super::gltf_check::document_json(bytes)?;
    // Required extensions first: a Draco file, say, also fails validation, but this says why.
    if let Some(ext) = root
        .get("extensionsRequired")
        .and_then(serde_json::Value::as_array)
        .into_iter()
        .flatten()
        .filter_map(serde_json::Value::as_str)
        .find(|e| !SUPPORTED_EXTENSIONS.contains(e))
    {
        return Err(format!(
            "the file requires the extension {ext}, which this importer does not support"
        ));
    }
    super::gltf_check::check_indices(&root)?;
    let raw = gltf::Gltf::from_slice_without_validation(bytes)
        .map_err(|e| format!("not a valid glTF file: {e}"))?;
    // The crate's validation refuses required extensions it does not know; the ones read
    // here are checked off first.
    let mut json = raw.document.into_json();
    json.extensions_required
        .retain(|e| !SUPPORTED_EXTENSIONS.contains(&e.as_str()));
    let gltf = gltf::Gltf {
        document: gltf::Document::from_json(json)
            .map_err(|e| format!("not a valid glTF file: {e}"))?,
        blob: raw.blob,
    };
    let buffers = resolve_buffers(&gltf, external)?;
    let scene = gltf
        .document
        .default_scene()
        .or_else(|| gltf.document.scenes().next())
        .ok_or("the file has no scene")?;
    let mut import = Import {
        document: &gltf.document,
        buffers: &buffers,
        mesh: MeshBuilder::new(),
        skipped: Vec::new(),
        looks: Looks::new(&buffers, external),
    };
    for node in scene.nodes() {
        import.visit(&node, DMat4::IDENTITY, &mut vec![node.index()])?;
    }
    if import.mesh.triangle_count() == 0 {
        return Err(match import.skipped.first() {
            Some(why) => format!("nothing to draw: {why}"),
            None => "nothing to draw: the scene has no triangle meshes".into(),
        });
    }
    let mut scene = stage(import.mesh);
    scene.notes = std::mem::take(&mut import.looks.notes);
    scene.materials = import.looks.finish();
    scene
        .validate()
        .map_err(|e| format!("internal error: the imported scene is inconsistent: {e}"))?;
    Ok(scene)
}

/// The data of every buffer, checked against its declared length.
fn resolve_buffers(gltf: &gltf::Gltf, external: &BufferSource) -> Result<Vec<Vec<u8>>, String> {
    gltf.document
        .buffers()
        .map(|b| {
            let data = match b.source() {
                gltf::buffer::Source::Bin => gltf.blob.clone().ok_or_else(|| {
                    format!("buffer {} refers to a GLB chunk that is missing", b.index())
                })?,
                gltf::buffer::Source::Uri(uri) => read_uri(uri, external)
                    .map_err(|e| format!("buffer {} ({}): {e}", b.index(), short(uri)))?,
            };
            if data.len() < b.length() {
                return Err(format!(
                    "buffer {} holds {} bytes but declares {}",
                    b.index(),
                    data.len(),
                    b.length()
                ));
            }
            Ok(data)
        })
        .collect()
}

fn short(uri: &str) -> String {
    if uri.len() > 40 {
        format!(
            "{}...",
            &uri[..uri.char_indices().nth(37).map_or(uri.len(), |c| c.0)]
        )
    } else {
        uri.to_string()
    }
}

/// The extensions read (a file may require them).
const SUPPORTED_EXTENSIONS: [&str; 1] = ["EXT_mesh_gpu_instancing"];

/// The instance transforms of a node's `EXT_mesh_gpu_instancing` (translation, rotation, scale
/// accessors, each optional, all of one count), or `None` where the node has none.
fn instances(
    node: &gltf::Node,
    document: &gltf::Document,
    buffers: &[Vec<u8>],
) -> Result<Option<Vec<DMat4>>, String> {
    let Some(ext) = node.extension_value("EXT_mesh_gpu_instancing") else {
        return Ok(None);
    };
    let at = |name: &str| -> Option<usize> {
        ext.get("attributes")?
            .get(name)?
            .as_u64()
            .map(|i| i as usize)
    };
    let read =
        |name: &str, dims: gltf::accessor::Dimensions| -> Result<Option<Vec<Vec<f32>>>, String> {
            let Some(i) = at(name) else {
                return Ok(None);
            };
            let acc = document
                .accessors()
                .nth(i)
                .ok_or_else(|| format!("instancing {name} = {i} does not exist"))?;
            if acc.data_type() != gltf::accessor::DataType::F32 || acc.dimensions() != dims {
                return Err(format!("instancing {name} must be float {dims:?}"));
            }
            let get = |b: gltf::Buffer| buffers.get(b.index()).map(|d| &d[..]);
            let values: Vec<Vec<f32>> = match dims {
                gltf::accessor::Dimensions::Vec3 => gltf::accessor::Iter::<[f32; 3]>::new(acc, get)
                    .ok_or_else(|| format!("instancing {name} could not be read"))?
                    .map(|v| v.to_vec())
                    .collect(),
                _ => gltf::accessor::Iter::<[f32; 4]>::new(acc, get)
                    .ok_or_else(|| format!("instancing {name} could not be read"))?
                    .map(|v| v.to_vec())
                    .collect(),
            };
            Ok(Some(values))
        };
    use gltf::accessor::Dimensions::{Vec3 as V3, Vec4 as V4};
    let (t, r, s) = (
        read("TRANSLATION", V3)?,
        read("ROTATION", V4)?,
        read("SCALE", V3)?,
    );
    let counts: Vec<usize> = [&t, &r, &s]
        .iter()
        .filter_map(|a| a.as_ref().map(Vec::len))
        .collect();
    let Some(&n) = counts.first() else {
        return Ok(None);
    };
    if counts.iter().any(|&c| c != n) {
        return Err(format!(
            "instancing attributes of different counts {counts:?}"
        ));
    }
    let v3 = |a: &Option<Vec<Vec<f32>>>, i: usize, or: f64| {
        a.as_ref().map_or(DVec3::splat(or), |v| {
            DVec3::new(f64::from(v[i][0]), f64::from(v[i][1]), f64::from(v[i][2]))
        })
    };
    let matrices = (0..n)
        .map(|i| {
            let q = r.as_ref().map_or(glam::DQuat::IDENTITY, |v| {
                glam::DQuat::from_xyzw(
                    f64::from(v[i][0]),
                    f64::from(v[i][1]),
                    f64::from(v[i][2]),
                    f64::from(v[i][3]),
                )
                .normalize()
            });
            DMat4::from_scale_rotation_translation(v3(&s, i, 1.0), q, v3(&t, i, 0.0))
        })
        .collect();
    Ok(Some(matrices))
}

/// Depth of node hierarchy accepted (a pathological file ends here; a cycle is refused as one).
const MAX_DEPTH: usize = 256;

/// One import under way: the document, its buffers and what has been built.
struct Import<'a> {
    document: &'a gltf::Document,
    buffers: &'a [Vec<u8>],
    mesh: MeshBuilder,
    /// Primitives left out (nothing to draw in them), one line each.
    skipped: Vec<String>,
    looks: Looks<'a>,
}

impl Import<'_> {
    fn visit(
        &mut self,
        node: &gltf::Node,
        parent: DMat4,
        path: &mut Vec<usize>,
    ) -> Result<(), String> {
        if path.len() > MAX_DEPTH {
            return Err(format!("node hierarchy deeper than {MAX_DEPTH}"));
        }
        let local = DMat4::from_cols_array_2d(&node.transform().matrix().map(|c| c.map(f64::from)));
        let world = parent * local;
        if !world.is_finite() {
            return Err(format!("node {} has a non-finite transform", node.index()));
        }
        if let Some(m) = node.mesh() {
            self.mesh_instances(node, &m, world)?;
        }
        for child in node.children() {
            if path.contains(&child.index()) {
                return Err(format!(
                    "node {} is its own ancestor (a cycle in the node hierarchy)",
                    child.index()
                ));
            }
            path.push(child.index());
            self.visit(&child, world, path)?;
            path.pop();
        }
        Ok(())
    }

    /// A node's mesh at the node's transform, or once per instance of
    /// `EXT_mesh_gpu_instancing` (each instance's transform after the node's).
    fn mesh_instances(
        &mut self,
        node: &gltf::Node,
        m: &gltf::Mesh,
        world: DMat4,
    ) -> Result<(), String> {
        let placements = match instances(node, self.document, self.buffers)? {
            Some(list) => list.into_iter().map(|i| world * i).collect(),
            None => vec![world],
        };
        for placed in placements {
            if !placed.is_finite() {
                return Err(format!(
                    "node {} has a non-finite instance transform",
                    node.index()
                ));
            }
            for p in m.primitives() {
                let what = |why: &str| format!("mesh {} primitive {}: {why}", m.index(), p.index());
                let look = self.looks.look(&p.material());
                match primitive(&p, &placed, self.buffers, look, &mut self.mesh) {
                    Ok(Outcome::Drawn) => {}
                    Ok(Outcome::Skipped(why)) => {
                        self.skipped.push(what(&format!("skipped: {why}")))
                    }
                    Err(why) => return Err(what(&why)),
                }
            }
        }
        Ok(())
    }
}

/// What became of a primitive that is not broken.
enum Outcome {
    /// Its triangles are in the mesh.
    Drawn,
    /// Nothing to draw in it (points, lines, no positions, no triangles), and why.
    Skipped(String),
}

fn float_vec3(a: &gltf::Accessor) -> bool {
    a.data_type() == gltf::accessor::DataType::F32
        && a.dimensions() == gltf::accessor::Dimensions::Vec3
        && !a.normalized()
        && a.count() > 0
}

fn primitive(
    p: &gltf::Primitive,
    world: &DMat4,
    buffers: &[Vec<u8>],
    look: Look,
    mesh: &mut MeshBuilder,
) -> Result<Outcome, String> {
    use gltf::mesh::Mode;
    let mode = p.mode();
    if !matches!(
        mode,
        Mode::Triangles | Mode::TriangleStrip | Mode::TriangleFan
    ) {
        return Ok(Outcome::Skipped(format!("{mode:?} are not triangles")));
    }
    let Some(pos_acc) = p.get(&gltf::Semantic::Positions) else {
        return Ok(Outcome::Skipped("no positions".into()));
    };
    if !float_vec3(&pos_acc) {
        return Err(format!(
            "positions are {:?} {:?}{}; only float vec3 positions are supported (no mesh quantization)",
            pos_acc.data_type(),
            pos_acc.dimensions(),
            if pos_acc.normalized() {
                " normalized"
            } else {
                ""
            }
        ));
    }
    let Attributes {
        positions,
        normals,
        colors,
        indices,
    } = read_attributes(p, &pos_acc, buffers)?;
    let triangles = triangle_list(mode, &indices);
    if triangles.is_empty() {
        return Ok(Outcome::Skipped("no triangles".into()));
    }
    let base = p.material().pbr_metallic_roughness().base_color_factor();
    let paint = Paint {
        base: Vec3::new(base[0], base[1], base[2]),
        colors,
        uvs: look
            .tex_coord
            .and_then(|set| read_uvs(p, set, positions.len(), buffers)),
        material: look.material,
    };
    mesh.masked = look.masked;
    let added = add_triangles(
        world,
        &positions,
        normals.as_deref(),
        &paint,
        &triangles,
        mesh,
    );
    mesh.masked = false;
    added?;
    Ok(Outcome::Drawn)
}

/// A primitive's colour and surface per vertex.
struct Paint {
    /// The material's base colour factor.
    base: Vec3,
    /// `COLOR_0`, where the primitive has it.
    colors: Option<Vec<[f32; 3]>>,
    /// The base colour texture's coordinates, where it has them.
    uvs: Option<Vec<[f32; 2]>>,
    /// The material table's index (0: the default, no surface needed).
    material: u32,
}

impl Paint {
    fn color(&self, i: usize) -> Vec3 {
        match &self.colors {
            Some(c) => self.base * Vec3::from(c[i]),
            None => self.base,
        }
    }

    fn surface(&self, i: usize) -> Option<Surface> {
        (self.material != 0).then(|| Surface {
            uv: self.uvs.as_ref().map_or([0.0; 2], |u| u[i]),
            material: self.material,
        })
    }
}

/// Texture coordinate set `set` where it has one finite value per vertex (normalized integer
/// coordinates too).
fn read_uvs(
    p: &gltf::Primitive,
    set: u32,
    count: usize,
    buffers: &[Vec<u8>],
) -> Option<Vec<[f32; 2]>> {
    let reader = p.reader(|b| buffers.get(b.index()).map(|d| &d[..]));
    let uvs: Vec<[f32; 2]> = p
        .get(&gltf::Semantic::TexCoords(set))
        .filter(|a| a.count() == count)
        .and_then(|_| reader.read_tex_coords(set))?
        .into_f32()
        .collect();
    (uvs.len() == count && uvs.iter().flatten().all(|x| x.is_finite())).then_some(uvs)
}

/// A primitive's vertex attributes, read and checked against each other.
struct Attributes {
    positions: Vec<[f32; 3]>,
    normals: Option<Vec<[f32; 3]>>,
    colors: Option<Vec<[f32; 3]>>,
    indices: Vec<u32>,
}

/// Reads a primitive's positions (float vec3, finite), normals and colours where they match
/// the positions, and indices (in range; the positions in order where there are none).
fn read_attributes(
    p: &gltf::Primitive,
    pos_acc: &gltf::Accessor,
    buffers: &[Vec<u8>],
) -> Result<Attributes, String> {
    let reader = p.reader(|b| buffers.get(b.index()).map(|d| &d[..]));
    let positions: Vec<[f32; 3]> = reader
        .read_positions()
        .ok_or("positions could not be read from their buffer (an accessor past its view?)")?
        .collect();
    if positions.len() != pos_acc.count() {
        return Err("positions could not be read in full".into());
    }
    if let Some(k) = positions
        .iter()
        .position(|q| !q.iter().all(|x| x.is_finite()))
    {
        return Err(format!("position {k} is NaN or infinite"));
    }
    let normals: Option<Vec<[f32; 3]>> = match p.get(&gltf::Semantic::Normals) {
        Some(acc) if float_vec3(&acc) && acc.count() == positions.len() => {
            reader.read_normals().map(|n| n.collect())
        }
        _ => None,
    };
    let colors: Option<Vec<[f32; 3]>> = p
        .get(&gltf::Semantic::Colors(0))
        .filter(|a| a.count() == positions.len())
        .and_then(|_| reader.read_colors(0))
        .map(|c| c.into_rgb_f32().collect());
    let indices: Vec<u32> = match p.indices() {
        Some(acc) if acc.count() == 0 => Vec::new(),
        Some(_) => reader
            .read_indices()
            .ok_or("indices could not be read from their buffer")?
            .into_u32()
            .collect(),
        None => (0..positions.len() as u32).collect(),
    };
    if let Some(&i) = indices.iter().find(|&&i| i as usize >= positions.len()) {
        return Err(format!(
            "index {i} is out of range ({} vertices)",
            positions.len()
        ));
    }
    Ok(Attributes {
        positions,
        normals,
        colors,
        indices,
    })
}

/// Adds the triangles to `mesh` in objects of at most [`MAX_OBJECT_TRIANGLES`]: positions by
/// the world matrix, normals by its inverse transpose, degenerate triangles left out.
fn add_triangles(
    world: &DMat4,
    positions: &[[f32; 3]],
    normals: Option<&[[f32; 3]]>,
    paint: &Paint,
    triangles: &[[u32; 3]],
    mesh: &mut MeshBuilder,
) -> Result<(), String> {
    // Positions by the world matrix, normals by its inverse transpose; a mirroring transform
    // turns counter-clockwise triangles clockwise, so flip them back.
    let normal_matrix = DMat3::from_mat4(*world).inverse().transpose();
    let flip = DMat3::from_mat4(*world).determinant() < 0.0;
    let to_world = |q: [f32; 3]| {
        world
            .transform_point3(DVec3::from(q.map(f64::from)))
            .as_vec3()
    };
    let world_pos: Vec<Vec3> = positions.iter().map(|q| to_world(*q)).collect();
    if world_pos.iter().any(|q| !q.is_finite()) {
        return Err("a position is not finite after the node transform".into());
    }
    for chunk in triangles.chunks(MAX_OBJECT_TRIANGLES) {
        for t in chunk {
            let t = if flip { [t[0], t[2], t[1]] } else { *t };
            let [a, b, c] = t.map(|i| i as usize);
            let face = (world_pos[b] - world_pos[a]).cross(world_pos[c] - world_pos[a]);
            if !face.is_finite() || face.length_squared() <= 0.0 {
                continue; // degenerate: no area, no normal
            }
            let ids = [a, b, c].map(|i| {
                let n = match normals {
                    Some(n) => {
                        let w = (normal_matrix * DVec3::from(n[i].map(f64::from))).as_vec3();
                        if w.is_finite() && w.length_squared() > 0.0 {
                            w
                        } else {
                            face
                        }
                    }
                    None => face,
                };
                match paint.surface(i) {
                    Some(s) => mesh.vertex_with(world_pos[i], n, paint.color(i), s),
                    None => mesh.vertex(world_pos[i], n, paint.color(i)),
                }
            });
            mesh.triangle(ids[0], ids[1], ids[2]);
        }
        mesh.finish_object();
    }
    Ok(())
}

/// Triangle strips and fans as lists; a list as it is (a trailing partial triangle dropped).
fn triangle_list(mode: gltf::mesh::Mode, idx: &[u32]) -> Vec<[u32; 3]> {
    use gltf::mesh::Mode;
    match mode {
        Mode::TriangleStrip => (2..idx.len())
            .map(|i| {
                if i % 2 == 0 {
                    [idx[i - 2], idx[i - 1], idx[i]]
                } else {
                    [idx[i - 1], idx[i - 2], idx[i]]
                }
            })
            .collect(),
        Mode::TriangleFan => (2..idx.len())
            .map(|i| [idx[0], idx[i - 1], idx[i]])
            .collect(),
        _ => idx.chunks_exact(3).map(|t| [t[0], t[1], t[2]]).collect(),
    }
}

/// Adds the ground under the model and a camera, light and path that frame it.
fn stage(mut mesh: MeshBuilder) -> Scene {
    let Some(bounds) = super::vertex_bounds(&mesh.vertices) else {
        return Scene::assemble(
            SceneKind::Gltf,
            mesh,
            CameraPose::default(),
            CameraPath::default(),
            45.0,
            60.0,
        );
    };
    let center = 0.5 * (bounds.min + bounds.max);
    let radius = (0.5 * (bounds.max - bounds.min).length()).max(1e-3);
    // The ground: a square three radii around the model, a hair below its lowest point.
    let y = (bounds.min.y - 1e-3 * radius) as f32;
    let r = (3.0 * radius) as f32;
    let (cx, cz) = (center.x as f32, center.z as f32);
    let corners = [
        Vec3::new(cx - r, y, cz - r),
        Vec3::new(cx - r, y, cz + r),
        Vec3::new(cx + r, y, cz + r),
        Vec3::new(cx + r, y, cz - r),
    ];
    mesh.quad_facing(corners, Vec3::Y, Vec3::new(0.62, 0.62, 0.6));
    mesh.finish_object();

    let pose = |yaw: f64| {
        let (s, c) = yaw.to_radians().sin_cos();
        let dir = DVec3::new(s, 0.45, c).normalize();
        CameraPose {
            position: center + dir * (2.4 * radius),
            target: center,
            fov_y_deg: 50.0,
            near: 0.02 * radius,
            far: 12.0 * radius,
        }
    };
    let camera = pose(20.0);
    let path = CameraPath {
        keys: (0..6).map(|i| pose(20.0 + 60.0 * f64::from(i))).collect(),
    };
    Scene::assemble(SceneKind::Gltf, mesh, camera, path, 45.0, 60.0)
}
