//! The per-frame uniforms, each built by one constructor: the eye-relative frame of the camera
//! (see `wgsl/common.wgsl`), the frame uniform and the per-subdivision uniforms.

use glam::{DMat4, DVec3};

use super::gpu::{self, FrameUniform, MAX_SUBDIVISIONS, ShadowDrawUniform, SubdivisionUniform};
use super::settings::RenderSettings;
use crate::math::plan::pages::{MAX_GRID, TABLE_COLUMNS};
use crate::math::{Camera, ShadowPlan, Subdivision};

/// The frame and subdivision uniform buffers, read by the main pass, the atlas view and the
/// shimmer probes.
pub(crate) struct FrameBuffers {
    pub frame: wgpu::Buffer,
    pub subs: wgpu::Buffer,
    /// A paged plan's page table (`wgsl/pages.wgsl`): [`PAGE_TABLE_SIZE`], rgba32float.
    pub page_table: wgpu::Texture,
    pub page_view: wgpu::TextureView,
}

/// The page table texture's width and height: [`TABLE_COLUMNS`] blocks of
/// [`MAX_GRID`] tiles square across, as many rows of blocks as the subdivisions need.
pub(crate) const PAGE_TABLE_SIZE: (u32, u32) = (
    MAX_GRID * TABLE_COLUMNS,
    MAX_GRID * (MAX_SUBDIVISIONS as u32).div_ceil(TABLE_COLUMNS),
);

impl FrameBuffers {
    pub(crate) fn new(device: &wgpu::Device) -> Self {
        let buffer = |label, size| {
            let usage = wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST;
            super::resources::buffer(device, label, size, usage)
        };
        let frame_size = std::mem::size_of::<FrameUniform>() as u64;
        let subs_size = (std::mem::size_of::<SubdivisionUniform>() * MAX_SUBDIVISIONS) as u64;
        let page_table = device.create_texture(&wgpu::TextureDescriptor {
            label: Some("page table"),
            size: wgpu::Extent3d {
                width: PAGE_TABLE_SIZE.0,
                height: PAGE_TABLE_SIZE.1,
                depth_or_array_layers: 1,
            },
            mip_level_count: 1,
            sample_count: 1,
            dimension: wgpu::TextureDimension::D2,
            format: wgpu::TextureFormat::Rgba32Float,
            usage: wgpu::TextureUsages::TEXTURE_BINDING | wgpu::TextureUsages::COPY_DST,
            view_formats: &[],
        });
        let page_view = page_table.create_view(&wgpu::TextureViewDescriptor::default());
        Self {
            frame: buffer("frame uniform", frame_size),
            subs: buffer("subdivision uniforms", subs_size),
            page_table,
            page_view,
        }
    }

    /// Writes `plan`'s page table (nothing where it is not paged: the shaders do not read it).
    pub(crate) fn write_pages(&self, queue: &wgpu::Queue, plan: &ShadowPlan, count: usize) {
        let Some(pages) = &plan.pages else {
            return;
        };
        let g = pages.grid.min(MAX_GRID) as usize;
        let n = count.min(MAX_SUBDIVISIONS);
        let cols = TABLE_COLUMNS as usize;
        let (width, rows) = (g * cols, g * n.div_ceil(cols));
        if g == 0 || rows == 0 {
            return;
        }
        let mut texels = vec![[0f32; 4]; width * rows];
        for (at, &k) in pages.table.iter().enumerate().take(n * g * g) {
            if let Some(p) = pages.pages.get(k as usize) {
                let (i, b, a) = (at / (g * g), (at / g) % g, at % g);
                let (x, y) = (a + (i % cols) * g, b + (i / cols) * g);
                // The rectangle (sides below 2^15) and 2^15 times the cells (below 32).
                let (r, c) = (p.rect, p.span.map(|c| c.min(31) << 15));
                texels[y * width + x] = [
                    (r.x | c[0]) as f32,
                    (r.y | c[1]) as f32,
                    (r.w | c[2]) as f32,
                    (r.h | c[3]) as f32,
                ];
            }
        }
        queue.write_texture(
            wgpu::TexelCopyTextureInfo {
                texture: &self.page_table,
                mip_level: 0,
                origin: wgpu::Origin3d::ZERO,
                aspect: wgpu::TextureAspect::All,
            },
            bytemuck::cast_slice(&texels),
            wgpu::TexelCopyBufferLayout {
                offset: 0,
                bytes_per_row: Some(16 * width as u32),
                rows_per_image: Some(rows as u32),
            },
            wgpu::Extent3d {
                width: width as u32,
                height: rows as u32,
                depth_or_array_layers: 1,
            },
        );
    }

    /// The bind group the main pass and the atlas view share the shape of: frame uniform,
    /// subdivision uniforms, the atlas and a sampler of it.
    pub(crate) fn bind_group(
        &self,
        device: &wgpu::Device,
        label: &str,
        layout: &wgpu::BindGroupLayout,
        atlas: &wgpu::TextureView,
        sampler: &wgpu::Sampler,
        with_pages: bool,
    ) -> wgpu::BindGroup {
        let pages = wgpu::BindGroupEntry {
            binding: 4,
            resource: wgpu::BindingResource::TextureView(&self.page_view),
        };
        let entries = [
            wgpu::BindGroupEntry {
                binding: 0,
                resource: self.frame.as_entire_binding(),
            },
            wgpu::BindGroupEntry {
                binding: 1,
                resource: self.subs.as_entire_binding(),
            },
            wgpu::BindGroupEntry {
                binding: 2,
                resource: wgpu::BindingResource::TextureView(atlas),
            },
            wgpu::BindGroupEntry {
                binding: 3,
                resource: wgpu::BindingResource::Sampler(sampler),
            },
            pages,
        ];
        device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some(label),
            layout,
            entries: if with_pages { &entries } else { &entries[..4] },
        })
    }

    /// Bytes of GPU memory held.
    pub(crate) fn gpu_bytes(&self) -> u64 {
        let (w, h) = PAGE_TABLE_SIZE;
        self.frame.size() + self.subs.size() + u64::from(w) * u64::from(h) * 16
    }
}

/// The camera of a frame as the GPU sees it: fitted to the target's size, in eye-relative space
/// (world translated by the eye).
pub(crate) struct EyeFrame {
    /// The camera, its aspect and pixel height those of the target.
    pub cam: Camera,
    /// The eye the shaders subtract: the f32 position, in f64, so that the f64 translations
    /// use exactly that value.
    pub origin: DVec3,
    /// Camera clip from eye-relative space.
    pub clip_from_rel: DMat4,
    /// The target's size in pixels.
    pub size: (u32, u32),
}

impl EyeFrame {
    pub(crate) fn new(camera: &Camera, size: (u32, u32)) -> Self {
        let mut cam = *camera;
        cam.aspect = f64::from(size.0) / f64::from(size.1);
        cam.height_px = f64::from(size.1);
        let origin = cam.position.as_vec3().as_dvec3();
        let world_from_rel = DMat4::from_translation(origin);
        let clip_from_rel = cam.clip_from_view() * cam.view_from_world() * world_from_rel;
        Self {
            cam,
            origin,
            clip_from_rel,
            size,
        }
    }
}

impl FrameUniform {
    /// The frame uniform of `plan`'s first `count` subdivisions seen from `eye`.
    pub(crate) fn new(
        eye: &EyeFrame,
        plan: &ShadowPlan,
        settings: &RenderSettings,
        atlas_size: u32,
        count: usize,
    ) -> Self {
        let (e, cam) = (eye.origin, &eye.cam);
        let v3 = |v: DVec3, w: f32| [v.x as f32, v.y as f32, v.z as f32, w];
        Self {
            clip_from_rel: gpu::mat4_f32(&eye.clip_from_rel),
            camera_pos: v3(e, (2.0 * cam.tan_half_fov_y() / cam.height_px) as f32),
            camera_fwd: v3(cam.forward, settings.ambient),
            light_dir: v3(plan.light_dir, 0.0),
            bias: [
                settings.bias_constant,
                settings.bias_slope,
                settings.bias_normal,
                0.0,
            ],
            atlas: [
                atlas_size as f32,
                1.0 / atlas_size as f32,
                eye.size.0 as f32,
                eye.size.1 as f32,
            ],
            // y: the fallback subdivision's index + 1 (0: none), where it is drawn.
            counts: [
                count as u32,
                plan.fallback
                    .filter(|&f| f < count)
                    .map_or(0, |f| f as u32 + 1),
                plan.pages.as_ref().map_or(0, |p| p.grid),
                0,
            ],
        }
    }
}

/// The subdivision uniforms (all [`MAX_SUBDIVISIONS`], unused ones zero) of `subs`,
/// eye-relative to `origin`.
pub(crate) fn subdivision_uniforms(subs: &[Subdivision], origin: DVec3) -> Vec<SubdivisionUniform> {
    use bytemuck::Zeroable;
    let world_from_rel = DMat4::from_translation(origin);
    let mut data = vec![SubdivisionUniform::zeroed(); MAX_SUBDIVISIONS];
    for (i, s) in subs.iter().take(MAX_SUBDIVISIONS).enumerate() {
        // n . (p_rel + eye) + d = n . p_rel + (d + n . eye); the unused planes' 1e30 is
        // clamped so that f32 sums stay finite.
        let planes = s.planes.map(|p| {
            let d = (p.w + p.truncate().dot(origin)).clamp(-1e30, 1e30);
            [p.x as f32, p.y as f32, p.z as f32, d as f32]
        });
        let clip_from_rel = gpu::mat4_f32(&(s.clip_from_world * world_from_rel));
        data[i] = SubdivisionUniform {
            clip_from_rel,
            planes,
            rect: [
                s.rect.x as f32,
                s.rect.y as f32,
                s.rect.w as f32,
                s.rect.h as f32,
            ],
            color: gpu::palette(i),
            group: [group_end(subs, i) as u32, 0, 0, 0],
            depth: [0.0, 1.0, 0.0, 0.0],
        };
    }
    data
}

/// The shadow pass's per-draw uniforms of `draws` (a plan's [`ShadowPlan::draws`]: its
/// subdivisions, or a paged plan's pages), eye-relative to `origin`.
pub(crate) fn draw_uniforms(
    draws: &[Subdivision],
    origin: DVec3,
    atlas_size: u32,
) -> Vec<ShadowDrawUniform> {
    let world_from_rel = DMat4::from_translation(origin);
    draws
        .iter()
        .map(|s| ShadowDrawUniform {
            clip_from_rel: gpu::mat4_f32(&(s.clip_from_world * world_from_rel)),
            origin: [origin.x as f32, origin.y as f32, origin.z as f32, 0.0],
            rect: ndc_rect(&s.rect, atlas_size),
        })
        .collect()
}

/// Rectangle `r` of an atlas of side `atlas_size` in its normalised device coordinates: left,
/// right, bottom, top (texel `t` is at `x = 2 t_x / R - 1`, `y = 1 - 2 t_y / R`).
pub(crate) fn ndc_rect(r: &crate::math::plan::atlas::AtlasRect, atlas_size: u32) -> [f32; 4] {
    let n = |t: u32| 2.0 * f64::from(t) / f64::from(atlas_size.max(1));
    [
        (n(r.x) - 1.0) as f32,
        (n(r.x + r.w) - 1.0) as f32,
        (1.0 - n(r.y + r.h)) as f32,
        (1.0 - n(r.y)) as f32,
    ]
}

/// One past the last subdivision of the run starting at `i` that shares its first two
/// selection planes (see `select_subdivision` in `wgsl/common.wgsl`).
pub(crate) fn group_end(subs: &[crate::math::Subdivision], i: usize) -> usize {
    let shared = |s: &crate::math::Subdivision| s.planes[..2] == subs[i].planes[..2];
    subs[i + 1..]
        .iter()
        .position(|s| !shared(s))
        .map_or(subs.len(), |n| i + 1 + n)
}

/// The depth range (the atlas's linear light depth, clamped to [0, 1]) of the boxes of the
/// objects drawn into each subdivision: its clip `z` is affine in the world (not divided by
/// `w`), so over a box it spans centre +- the half extents times `|grad z|`. `[0, 1]` where
/// nothing is drawn.
pub(crate) fn caster_depths(
    subs: &[Subdivision],
    casters: &[Vec<usize>],
    objects: &[crate::scene::Object],
) -> Vec<[f32; 2]> {
    subs.iter()
        .zip(casters)
        .map(|(s, list)| {
            let row = s.clip_from_world.row(2);
            let (n, d) = (row.truncate(), row.w);
            let (lo, hi) = list.iter().filter_map(|&j| objects.get(j)).fold(
                (f64::INFINITY, f64::NEG_INFINITY),
                |(lo, hi), o| {
                    let c = 0.5 * (o.bounds.min + o.bounds.max);
                    let r = (0.5 * (o.bounds.max - o.bounds.min)).dot(n.abs());
                    let z = n.dot(c) + d;
                    (lo.min(z - r), hi.max(z + r))
                },
            );
            if lo <= hi {
                [lo.clamp(0.0, 1.0) as f32, hi.clamp(0.0, 1.0) as f32]
            } else {
                [0.0, 1.0]
            }
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::{caster_depths, group_end};
    use crate::math::{Camera, Light, Method, MethodSettings, build_plan};
    use glam::DVec3;

    #[test]
    fn groups_are_the_face_runs_of_ssm_and_single_otherwise() {
        let cam = Camera::look_at(DVec3::ZERO, DVec3::NEG_Z, DVec3::Y);
        let light = Light::from_view_angle(&cam, 0.1, 0.3);
        let plan = |method, k| {
            let s = MethodSettings {
                method,
                k,
                ..Default::default()
            };
            build_plan(&cam, &light, None, &s)
                .expect("plan")
                .subdivisions
        };
        let ssm = plan(Method::Ssm, 3);
        assert_eq!(ssm.len(), 12, "four faces of three");
        let starts: Vec<usize> = (0..ssm.len()).step_by(3).collect();
        for &i in &starts {
            assert_eq!(group_end(&ssm, i), i + 3, "face starting at {i}");
        }
        let cascades = plan(Method::Cascades, 4);
        for i in 0..cascades.len() {
            assert_eq!(group_end(&cascades, i), i + 1);
        }
        let uniform = plan(Method::Uniform, 1);
        assert_eq!(group_end(&uniform, 0), 1);
    }

    #[test]
    fn caster_depths_bound_every_corner_of_the_drawn_boxes() {
        use crate::math::Aabb;
        use crate::scene::Object;
        let cam = Camera::look_at(DVec3::new(0.0, 5.0, 20.0), DVec3::ZERO, DVec3::Y);
        let light = Light::from_view_angle(&cam, 0.5, 0.3);
        let bounds = Aabb::new(DVec3::splat(-30.0), DVec3::new(30.0, 10.0, 30.0));
        let s = MethodSettings {
            method: Method::Ssm,
            k: 2,
            adaptive: false,
            ..Default::default()
        };
        let subs = build_plan(&cam, &light, Some(&bounds), &s)
            .expect("plan")
            .subdivisions;
        let boxes: Vec<Object> = (0..6)
            .map(|i| {
                let c = DVec3::new(f64::from(i) * 4.0 - 10.0, 1.0, -f64::from(i) * 3.0);
                Object {
                    first_index: 3 * i,
                    index_count: 3,
                    bounds: Aabb::new(c - DVec3::splat(1.0), c + DVec3::splat(1.5)),
                    masked: false,
                }
            })
            .collect();
        let casters: Vec<Vec<usize>> = subs.iter().map(|_| (0..6).collect()).collect();
        let depths = caster_depths(&subs, &casters, &boxes);
        for (sub, d) in subs.iter().zip(&depths) {
            let zs: Vec<f64> = boxes
                .iter()
                .flat_map(|o| o.bounds.corners())
                .map(|p| (sub.clip_from_world * p.extend(1.0)).z.clamp(0.0, 1.0))
                .collect();
            let (lo, hi) = zs
                .iter()
                .fold((1.0f64, 0.0f64), |(a, b), z| (a.min(*z), b.max(*z)));
            // The extremes of an affine function over a box are at its corners: exact.
            assert!((f64::from(d[0]) - lo).abs() < 1e-6, "{d:?} {lo}");
            assert!((f64::from(d[1]) - hi).abs() < 1e-6, "{d:?} {hi}");
        }
        // Nothing drawn: the whole range.
        let none = caster_depths(&subs[..1], &[Vec::new()], &boxes);
        assert_eq!(none, vec![[0.0, 1.0]]);
    }
}
