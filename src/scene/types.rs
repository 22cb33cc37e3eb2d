//! The scene's types: vertices, objects, camera poses and paths, the scene kinds and the scene
//! itself. A leaf of `scene`: the generators and the mesh builder use it, nothing here uses them.

use glam::DVec3;
use serde::{Deserialize, Serialize};

use super::material::{Materials, Surface};
use crate::math::{Aabb, Camera, Light};

/// One vertex as the GPU reads it (36 bytes, no padding).
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq, bytemuck::Pod, bytemuck::Zeroable)]
pub struct Vertex {
    /// World-space position, metres.
    pub position: [f32; 3],
    /// Unit normal, pointing out of the surface.
    pub normal: [f32; 3],
    /// Linear base colour, each channel in `[0, 1]`.
    pub color: [f32; 3],
}

/// A contiguous range of [`Scene::indices`] (a triangle list) with its exact bounds: the unit of
/// per-subdivision culling.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Object {
    /// First index of the range in [`Scene::indices`] (a multiple of 3).
    pub first_index: u32,
    /// Number of indices (a multiple of 3, > 0).
    pub index_count: u32,
    /// The exact box of the vertices this range references.
    pub bounds: Aabb,
    /// Its material is alpha-masked ([`super::material`]): the shadow pass tests alpha here,
    /// and only here.
    pub masked: bool,
}

impl Object {
    /// The range of [`Scene::indices`] this object covers.
    pub fn index_range(&self) -> std::ops::Range<usize> {
        let start = self.first_index as usize;
        start..start + self.index_count as usize
    }

    /// Number of triangles.
    pub fn triangle_count(&self) -> usize {
        self.index_count as usize / 3
    }
}

/// A camera placement without the image-dependent fields (aspect ratio, pixel height).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct CameraPose {
    /// Eye position, world space.
    pub position: DVec3,
    /// Point looked at, world space.
    pub target: DVec3,
    /// Vertical field of view, degrees.
    pub fov_y_deg: f64,
    /// Near plane distance (> 0).
    pub near: f64,
    /// Far plane distance (> near).
    pub far: f64,
}

impl Default for CameraPose {
    fn default() -> Self {
        Self {
            position: DVec3::new(0.0, 10.0, 20.0),
            target: DVec3::ZERO,
            fov_y_deg: 60.0,
            near: 0.1,
            far: 100.0,
        }
    }
}

impl CameraPose {
    /// A pose at `position` looking along `yaw_deg` (0 toward -z, 90 toward -x, that is turning
    /// left) and `pitch_deg` (negative looks down), with the target `focus` metres ahead.
    pub fn from_angles(
        position: DVec3,
        yaw_deg: f64,
        pitch_deg: f64,
        focus: f64,
        fov_y_deg: f64,
        near: f64,
        far: f64,
    ) -> Self {
        let (sy, cy) = yaw_deg.to_radians().sin_cos();
        let (sp, cp) = pitch_deg.to_radians().sin_cos();
        let forward = DVec3::new(-sy * cp, sp, -cy * cp);
        Self {
            position,
            target: position + focus * forward,
            fov_y_deg,
            near,
            far,
        }
    }

    /// The camera for an image of the given aspect ratio (width / height) and pixel height:
    /// [`Camera::look_at`] with y up, then this pose's field of view and depth range.
    pub fn camera(&self, aspect: f64, height_px: f64) -> Camera {
        let mut camera = Camera::look_at(self.position, self.target, DVec3::Y);
        camera.fov_y = self.fov_y_deg.to_radians();
        camera.aspect = aspect;
        camera.near = self.near;
        camera.far = self.far;
        camera.height_px = height_px;
        camera
    }

    /// Unit view direction (-z when position and target coincide).
    pub fn forward(&self) -> DVec3 {
        (self.target - self.position)
            .try_normalize()
            .unwrap_or(DVec3::NEG_Z)
    }

    /// Angle of the view direction above the horizontal, degrees (negative: looking down).
    pub fn pitch_deg(&self) -> f64 {
        self.forward().y.clamp(-1.0, 1.0).asin().to_degrees()
    }
}

/// Path parameter per frame along a [`CameraPath`] as the demo plays it: the loop in 60 s at 60
/// frames a second (the motion bench's paths and the plan benchmark's moving cases step so).
pub const PATH_T_PER_FRAME: f64 = 1.0 / 3600.0;

/// A closed loop of camera poses, sampled smoothly.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct CameraPath {
    /// The key poses, visited in order; the last one leads back to the first.
    pub keys: Vec<CameraPose>,
}

impl CameraPath {
    /// The pose at loop parameter `t`: `t` wraps into `[0, 1)` (`t.rem_euclid(1.0)`, NaN and
    /// infinities count as 0), the keys are spaced evenly, position and target follow a uniform
    /// Catmull-Rom spline through the keys and the other fields are interpolated linearly. An
    /// empty path gives [`CameraPose::default`].
    pub fn sample(&self, t: f64) -> CameraPose {
        let n = self.keys.len();
        let Some(first) = self.keys.first() else {
            return CameraPose::default();
        };
        if n == 1 {
            return *first;
        }
        let t = if t.is_finite() {
            t.rem_euclid(1.0)
        } else {
            0.0
        };
        let u = t * n as f64;
        let i = u.floor();
        let f = (u - i).clamp(0.0, 1.0);
        // `rem_euclid` can round up to exactly 1.0 for tiny negative t, hence the modulo.
        let i = (i as usize) % n;
        let key = |k: usize| &self.keys[(i + k) % n];
        let (k0, k1, k2, k3) = (key(n - 1), key(0), key(1), key(2));
        let lerp = |a: f64, b: f64| a + (b - a) * f;
        CameraPose {
            position: catmull_rom(k0.position, k1.position, k2.position, k3.position, f),
            target: catmull_rom(k0.target, k1.target, k2.target, k3.target, f),
            fov_y_deg: lerp(k1.fov_y_deg, k2.fov_y_deg),
            near: lerp(k1.near, k2.near),
            far: lerp(k1.far, k2.far),
        }
    }
}

/// Uniform Catmull-Rom segment between `p1` (f = 0) and `p2` (f = 1).
fn catmull_rom(p0: DVec3, p1: DVec3, p2: DVec3, p3: DVec3, f: f64) -> DVec3 {
    let f2 = f * f;
    let f3 = f2 * f;
    0.5 * ((2.0 * p1)
        + (p2 - p0) * f
        + (2.0 * p0 - 5.0 * p1 + 4.0 * p2 - p3) * f2
        + (3.0 * p1 - p0 - 3.0 * p2 + p3) * f3)
}

/// The procedural scenes. Parsed from their [`SceneKind::name`] (ignoring case and surrounding
/// white space).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum SceneKind {
    /// The teaching scene: boxes of varied sizes on a 60 m square.
    Boxes,
    /// A long straight street between buildings; the large far/near case.
    City,
    /// An industrial site: towers, pipes, tanks, catwalks; the high-overdraw case.
    Plant,
    /// One big, finely displaced mesh split into clusters.
    Statue,
    /// Thin trees on uneven terrain.
    Forest,
    /// A scene read from a glTF file ([`gltf_import`](crate::scene::gltf_import)); not
    /// procedural, so not in [`SceneKind::ALL`] and not parsed from a name.
    Gltf,
}

impl SceneKind {
    /// Every scene, in the order used by reports.
    pub const ALL: [SceneKind; 5] = [
        SceneKind::Boxes,
        SceneKind::City,
        SceneKind::Plant,
        SceneKind::Statue,
        SceneKind::Forest,
    ];

    /// The lower-case name used on the command line and in JSON.
    pub fn name(self) -> &'static str {
        match self {
            SceneKind::Boxes => "boxes",
            SceneKind::City => "city",
            SceneKind::Plant => "plant",
            SceneKind::Statue => "statue",
            SceneKind::Forest => "forest",
            SceneKind::Gltf => "gltf",
        }
    }
}

impl std::fmt::Display for SceneKind {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

impl std::str::FromStr for SceneKind {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        let wanted = s.trim();
        SceneKind::ALL
            .into_iter()
            .find(|k| k.name().eq_ignore_ascii_case(wanted))
            .ok_or_else(|| {
                let names: Vec<&str> = SceneKind::ALL.iter().map(|k| k.name()).collect();
                format!(
                    "unknown scene '{s}' (expected one of: {})",
                    names.join(", ")
                )
            })
    }
}

/// A built scene: one vertex and index buffer for everything, split into objects.
#[derive(Clone, Debug, PartialEq)]
pub struct Scene {
    /// Which generator built it.
    pub kind: SceneKind,
    /// All vertices.
    pub vertices: Vec<Vertex>,
    /// Triangle list into `vertices`, counter-clockwise front faces.
    pub indices: Vec<u32>,
    /// Disjoint ranges of `indices` covering all of it, in order.
    pub objects: Vec<Object>,
    /// Box of all vertices.
    pub bounds: Aabb,
    /// Default camera.
    pub camera: CameraPose,
    /// Looping camera path.
    pub path: CameraPath,
    /// Default light: angle between the light direction and the view direction, degrees
    /// (see [`Light::from_view_angle`]).
    pub light_view_angle_deg: f64,
    /// Default light: azimuth around the view direction, degrees; 0 tilts the light toward
    /// the camera's down side.
    pub light_azimuth_deg: f64,
    /// One texture coordinate and material per vertex where the scene has
    /// [`Scene::materials`], else empty.
    pub surfaces: Vec<Surface>,
    /// Textures and materials, where the scene needs them (an imported model with a base
    /// colour texture or an alpha mask); `None` otherwise.
    pub materials: Option<Materials>,
    /// What an import left out and why (textures it could not decode), one line each.
    pub notes: Vec<String>,
}

impl Scene {
    /// The largest accepted detail level; larger values are clamped to it.
    pub const MAX_DETAIL: u32 = 40;

    /// Number of triangles.
    pub fn triangle_count(&self) -> usize {
        self.indices.len() / 3
    }

    /// The default camera for an image of the given aspect ratio and pixel height.
    pub fn default_camera(&self, aspect: f64, height_px: f64) -> Camera {
        self.camera.camera(aspect, height_px)
    }

    /// The default light for `camera` (any camera, not only the default one).
    pub fn default_light(&self, camera: &Camera) -> Light {
        Light::from_view_angle(
            camera,
            self.light_view_angle_deg.to_radians(),
            self.light_azimuth_deg.to_radians(),
        )
    }

    /// A 64-bit FNV-1a hash of the vertex and index bytes and the object ranges: equal
    /// hashes for equal buffers, for checking determinism and caching.
    pub fn content_hash(&self) -> u64 {
        let mut h = Fnv1a::new();
        h.write(bytemuck::cast_slice(&self.vertices));
        h.write(bytemuck::cast_slice(&self.indices));
        h.write(bytemuck::cast_slice(&self.surfaces));
        for o in &self.objects {
            h.write(&o.first_index.to_le_bytes());
            h.write(&o.index_count.to_le_bytes());
        }
        h.finish()
    }

    /// Checks the structural invariants: index count a multiple of 3, indices in range, objects
    /// non-empty, triangle-aligned, disjoint, in order and covering every index, each object's
    /// bounds exactly those of its vertices, the scene bounds containing every vertex, finite
    /// values, unit normals (within 1e-3) and colours in `[0, 1]`.
    pub fn validate(&self) -> Result<(), String> {
        if !self.indices.len().is_multiple_of(3) {
            return Err(format!(
                "index count {} is not a multiple of 3",
                self.indices.len()
            ));
        }
        let nv = self.vertices.len();
        if let Some((k, &i)) = self
            .indices
            .iter()
            .enumerate()
            .find(|&(_, &i)| i as usize >= nv)
        {
            return Err(format!("index {k} is {i}, but there are {nv} vertices"));
        }
        for (k, v) in self.vertices.iter().enumerate() {
            let all = v.position.iter().chain(&v.normal).chain(&v.color);
            if !all.clone().all(|x| x.is_finite()) {
                return Err(format!("vertex {k} has a NaN or infinite value: {v:?}"));
            }
            let len = glam::Vec3::from(v.normal).length();
            if (len - 1.0).abs() > 1e-3 {
                return Err(format!("vertex {k} has a normal of length {len}"));
            }
            if !v.color.iter().all(|c| (0.0..=1.0).contains(c)) {
                return Err(format!("vertex {k} has a colour outside [0, 1]: {v:?}"));
            }
            if !self
                .bounds
                .contains(glam::Vec3::from(v.position).as_dvec3(), 0.0)
            {
                return Err(format!("vertex {k} lies outside the scene bounds"));
            }
        }
        self.validate_surfaces()?;
        let mut next = 0usize;
        for (k, o) in self.objects.iter().enumerate() {
            let r = o.index_range();
            if r.start != next {
                return Err(format!(
                    "object {k} starts at index {}, expected {next} (gap or overlap)",
                    r.start
                ));
            }
            if o.index_count == 0 || !o.index_count.is_multiple_of(3) {
                return Err(format!("object {k} has {} indices", o.index_count));
            }
            let Some(ids) = self.indices.get(r.clone()) else {
                return Err(format!(
                    "object {k} covers indices {r:?}, past the end ({})",
                    self.indices.len()
                ));
            };
            let exact = vertex_bounds_of(&self.vertices, ids);
            if exact != Some(o.bounds) {
                return Err(format!(
                    "object {k} has bounds {:?}, its vertices span {exact:?}",
                    o.bounds
                ));
            }
            next = r.end;
        }
        if next != self.indices.len() {
            return Err(format!(
                "objects cover indices 0..{next}, but there are {}",
                self.indices.len()
            ));
        }
        Ok(())
    }
}

impl Scene {
    /// The surfaces: none, or one per vertex, each with finite texture coordinates and a
    /// material of the table (entry 0 only, where there is no table); layers in range.
    fn validate_surfaces(&self) -> Result<(), String> {
        if !self.surfaces.is_empty() && self.surfaces.len() != self.vertices.len() {
            return Err(format!(
                "{} surfaces for {} vertices",
                self.surfaces.len(),
                self.vertices.len()
            ));
        }
        let table = self.materials.as_ref().map_or(1, |m| m.materials.len());
        if let Some(k) = self
            .surfaces
            .iter()
            .position(|s| s.material as usize >= table || !s.uv.iter().all(|x| x.is_finite()))
        {
            return Err(format!("surface {k} is not finite or names no material"));
        }
        if let Some(m) = &self.materials
            && m.materials
                .iter()
                .any(|t| t.layer as usize >= m.layers.len())
        {
            return Err("a material names a texture layer past the array".into());
        }
        Ok(())
    }
}

/// The box of all vertices; `None` when there are none.
pub fn vertex_bounds(vertices: &[Vertex]) -> Option<Aabb> {
    bounds_of(vertices.iter().map(|v| v.position))
}

/// The box of the vertices referenced by `indices`; `None` when `indices` is empty.
/// Panics if an index is out of range.
pub fn vertex_bounds_of(vertices: &[Vertex], indices: &[u32]) -> Option<Aabb> {
    bounds_of(indices.iter().map(|&i| vertices[i as usize].position))
}

fn bounds_of(points: impl Iterator<Item = [f32; 3]>) -> Option<Aabb> {
    let mut lo = glam::Vec3::splat(f32::INFINITY);
    let mut hi = glam::Vec3::splat(f32::NEG_INFINITY);
    let mut any = false;
    for p in points {
        let p = glam::Vec3::from(p);
        lo = lo.min(p);
        hi = hi.max(p);
        any = true;
    }
    any.then(|| Aabb {
        min: lo.as_dvec3(),
        max: hi.as_dvec3(),
    })
}

/// 64-bit FNV-1a.
struct Fnv1a(u64);

impl Fnv1a {
    fn new() -> Self {
        Self(0xcbf2_9ce4_8422_2325)
    }
    fn write(&mut self, bytes: &[u8]) {
        for &b in bytes {
            self.0 ^= u64::from(b);
            self.0 = self.0.wrapping_mul(0x0000_0100_0000_01b3);
        }
    }
    fn finish(&self) -> u64 {
        self.0
    }
}
