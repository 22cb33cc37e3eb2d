//! Headless rendering (tests, `ssm render`, `ssm bench`): a device without a window, an
//! off-screen target and PNG readback. On CI machines this is Mesa's lavapipe.

use std::time::Instant;

use image::RgbaImage;

use crate::math::{Camera, ShadowPlan};
use crate::render::device_errors::DeviceErrors;
use crate::render::error::ErrorStats;
use crate::render::{FrameStats, GpuScene, PassTimes, RenderSettings, Renderer};

/// A headless GPU: adapter, device and queue.
pub struct Gpu {
    /// The adapter's name (e.g. "llvmpipe (LLVM 15.0.6, 256 bits)").
    pub adapter_name: String,
    /// The adapter's backend.
    pub backend: String,
    /// The device.
    pub device: wgpu::Device,
    /// Its queue.
    pub queue: wgpu::Queue,
    /// The errors wgpu reported outside any error scope, recorded instead of panicking.
    pub errors: DeviceErrors,
}

/// Format of the off-screen colour target.
pub const COLOR_FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::Rgba8UnormSrgb;

impl Gpu {
    /// Finds an adapter (Vulkan, else GL; `WGPU_BACKEND` selects) and opens a device with the
    /// adapter's own limits (so large atlases are allowed where the hardware allows them).
    ///
    /// Vulkan is asked alone first (lavapipe in CI, the adapter the references were blessed
    /// on), GL only where there is no Vulkan adapter: asked together, a GL adapter could be
    /// picked where both exist, and initialising GL's EGL probes the window systems for
    /// nothing. (The "XDG_RUNTIME_DIR is invalid" line that headless commands used to print
    /// came from Mesa's Vulkan device-select layer; `main` turns it off without a session.)
    pub fn new() -> Result<Self, String> {
        Self::with_limits(None)
    }

    /// [`Gpu::new`] asking `limits` of the device instead of all the adapter has (a test of a
    /// smaller device).
    pub fn with_limits(limits: Option<wgpu::Limits>) -> Result<Self, String> {
        let adapter = if std::env::var_os("WGPU_BACKEND").is_some() {
            request_adapter(None)
        } else {
            request_adapter(Some(wgpu::Backends::VULKAN))
                .or_else(|_| request_adapter(Some(wgpu::Backends::GL)))
        }
        .map_err(|e| {
            format!(
                "no GPU adapter found ({}); on Debian install mesa-vulkan-drivers",
                crate::render::device_errors::one_line(&e)
            )
        })?;
        let info = adapter.get_info();
        let features = adapter.features() & Renderer::wanted_features();
        let (device, queue) = pollster::block_on(adapter.request_device(&wgpu::DeviceDescriptor {
            label: Some("ssm headless device"),
            required_features: features,
            required_limits: limits.unwrap_or_else(|| adapter.limits()),
            ..Default::default()
        }))
        .map_err(|e| {
            format!(
                "could not open the GPU device: {}",
                crate::render::device_errors::one_line(&e.to_string())
            )
        })?;
        let errors = DeviceErrors::watch(&device, |_| {});
        Ok(Self {
            adapter_name: info.name,
            backend: format!("{:?}", info.backend),
            device,
            queue,
            errors,
        })
    }

    /// What this adapter cannot do, as one line for stderr (`note: ...`), or `None`:
    /// `off` are the features turned off ([`crate::app::App::degraded`] or the renderer's
    /// notes).
    pub fn note_line(&self, off: &[String]) -> Option<String> {
        (!off.is_empty()).then(|| {
            format!(
                "note: on {} ({}): {}",
                self.adapter_name,
                self.backend,
                off.join("; ")
            )
        })
    }

    /// `Err` with the GPU errors recorded so far (the first in full, then how many more), or
    /// `Ok`: what a command returns after its work, so an error is one line and exit code 1,
    /// not a panic.
    pub fn check_errors(&self) -> Result<(), String> {
        let lines = self.errors.take();
        match lines.first() {
            None => Ok(()),
            Some(first) if lines.len() == 1 => Err(first.clone()),
            Some(first) => Err(format!("{first} (and {} more)", lines.len() - 1)),
        }
    }
}

/// An adapter of `backends` (or of `WGPU_BACKEND`'s choice when `None`).
fn request_adapter(backends: Option<wgpu::Backends>) -> Result<wgpu::Adapter, String> {
    let mut desc = wgpu::InstanceDescriptor::new_without_display_handle_from_env();
    if let Some(b) = backends {
        desc.backends = b;
    }
    let instance = wgpu::Instance::new(desc);
    pollster::block_on(instance.request_adapter(&wgpu::RequestAdapterOptions {
        power_preference: wgpu::PowerPreference::HighPerformance,
        force_fallback_adapter: false,
        compatible_surface: None,
        ..Default::default()
    }))
    .map_err(|e| e.to_string())
}

/// An off-screen colour target and its readback buffer.
pub struct Target {
    texture: wgpu::Texture,
    view: wgpu::TextureView,
    readback: wgpu::Buffer,
    /// Width and height in pixels.
    pub size: (u32, u32),
    padded_row: u32,
}

impl Target {
    /// A `width` x `height` target.
    pub fn new(device: &wgpu::Device, width: u32, height: u32) -> Self {
        let (texture, view) = crate::render::texture_2d(
            device,
            "off-screen colour",
            (width, height),
            COLOR_FORMAT,
            wgpu::TextureUsages::RENDER_ATTACHMENT | wgpu::TextureUsages::COPY_SRC,
        );
        let padded_row = (width * 4).div_ceil(256) * 256;
        let readback = device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("off-screen readback"),
            size: u64::from(padded_row) * u64::from(height),
            usage: wgpu::BufferUsages::MAP_READ | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        });
        Self {
            texture,
            view,
            readback,
            size: (width, height),
            padded_row,
        }
    }

    /// The view to render into.
    pub fn view(&self) -> &wgpu::TextureView {
        &self.view
    }

    /// Copies the target to the CPU (blocking).
    pub fn read(&self, gpu: &Gpu) -> Result<RgbaImage, String> {
        let (w, h) = self.size;
        let pixels = read_texture(gpu, &self.texture, &self.readback, self.padded_row, 4)?;
        RgbaImage::from_raw(w, h, pixels).ok_or_else(|| "readback size mismatch".to_string())
    }
}

/// One rendered frame: the image and its figures.
pub struct Frame {
    /// The picture.
    pub image: RgbaImage,
    /// Culling and layout figures.
    pub stats: FrameStats,
    /// GPU pass times, where the adapter has timestamps.
    pub pass_times: Option<PassTimes>,
    /// CPU wall time of encoding, submitting and waiting for the frame (without readback), ms.
    pub frame_ms: f64,
    /// Error statistics, when `settings.measure` was on and the device can measure.
    pub error: Option<ErrorStats>,
    /// The visible depth range, when `settings.depth_range` was on and the device has compute
    /// shaders (`None` too when no pixel was drawn).
    pub visible_depth: Option<(f64, f64)>,
    /// The bounds of the visible pixels of each subdivision and the pieces they make, when
    /// `settings.sample_bounds` was on and the device can reduce them.
    pub samples: Option<crate::render::sample_bounds::SampleRead>,
}

/// Renders one frame and reads it back.
#[allow(clippy::too_many_arguments)]
pub fn render_frame(
    gpu: &Gpu,
    renderer: &mut Renderer,
    target: &Target,
    scene: &GpuScene,
    plan: &ShadowPlan,
    camera: &Camera,
    settings: &RenderSettings,
) -> Result<Frame, String> {
    let start = Instant::now();
    let stats = renderer.render(
        &gpu.device,
        &gpu.queue,
        target.view(),
        target.size,
        scene,
        plan,
        camera,
        settings,
    )?;
    gpu.device
        .poll(wgpu::PollType::wait_indefinitely())
        .map_err(|e| format!("GPU poll failed: {e}"))?;
    let frame_ms = start.elapsed().as_secs_f64() * 1e3;
    let pass_times = renderer.read_pass_times(&gpu.device);
    let error = if settings.measure {
        renderer.read_error_stats(&gpu.device)
    } else {
        None
    };
    let visible_depth = if settings.depth_range {
        renderer.read_visible_depth(&gpu.device)
    } else {
        None
    };
    let samples = if settings.sample_bounds {
        renderer.read_samples(&gpu.device)
    } else {
        None
    };
    let image = target.read(gpu)?;
    Ok(Frame {
        image,
        stats,
        pass_times,
        frame_ms,
        error,
        visible_depth,
        samples,
    })
}

/// `plan` with its pages allocated ([`crate::math::pages`]): drawn once with the marking pass
/// (the sample reduction, with the marks in the plan's page grid) and paged from what its
/// pixels need (fixed-size pages for virtual shadow maps, matched ones otherwise). A plan
/// that is not to be paged ([`ShadowPlan::page_grid`] 0) comes back as it is.
pub fn with_pages(
    gpu: &Gpu,
    renderer: &mut Renderer,
    target: &Target,
    scene: &GpuScene,
    plan: ShadowPlan,
    camera: &Camera,
) -> Result<ShadowPlan, String> {
    let grid = plan.page_grid();
    if grid == 0 {
        return Ok(plan);
    }
    let unpaged = ShadowPlan {
        pages: None,
        ..plan
    };
    let rs = RenderSettings {
        sample_bounds: true,
        mark_pages: grid,
        ..Default::default()
    };
    let f = render_frame(gpu, renderer, target, scene, &unpaged, camera, &rs)?;
    let needs = f
        .samples
        .and_then(|s| s.needs)
        .map(|(_, n)| n)
        .ok_or("the device cannot mark pages (no compute shaders)")?;
    let fixed = unpaged.settings.method.always_paged();
    Ok(unpaged.with_pages(&needs, fixed))
}

/// One pixel of the measurement target (`wgsl/main.wgsl`, `fs_measure`).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct MeasuredPixel {
    /// Whether geometry was drawn there.
    pub drawn: bool,
    /// m by the texel's largest extent (the headline measure; 0 without subdivisions).
    pub m: f32,
    /// The image-space footprint: texel size in pixels.
    pub m_image: f32,
    /// m by the paper's per-axis measure.
    pub m_paper: f32,
    /// Shadow visibility in [0, 1] (1: lit).
    pub visibility: f32,
    /// The subdivision it was shaded with (its index in the plan).
    pub subdivision: u32,
}

impl MeasuredPixel {
    /// Decodes the target's texel: `(m, m_image, m_paper, 1 + visibility + 4 i)` with `i` the
    /// subdivision, all 0 where nothing was drawn.
    pub fn decode(t: [f32; 4]) -> Self {
        let packed = (t[3] - 1.0).max(0.0);
        let subdivision = (packed / 4.0).floor();
        Self {
            drawn: t[3] > 0.5,
            m: t[0],
            m_image: t[1],
            m_paper: t[2],
            visibility: (packed - 4.0 * subdivision).clamp(0.0, 1.0),
            subdivision: subdivision as u32,
        }
    }
}

/// Reads the per-pixel measurement target of the last measured frame, row by row.
pub fn read_measure_image(
    gpu: &Gpu,
    renderer: &Renderer,
) -> Result<(u32, u32, Vec<MeasuredPixel>), String> {
    let tex = renderer
        .measure_texture()
        .ok_or("no measured frame yet (RenderSettings::measure)")?;
    let (w, h) = (tex.width(), tex.height());
    let row = (w * 16).div_ceil(256) * 256;
    let buf = gpu.device.create_buffer(&wgpu::BufferDescriptor {
        label: Some("measure readback"),
        size: u64::from(row) * u64::from(h),
        usage: wgpu::BufferUsages::MAP_READ | wgpu::BufferUsages::COPY_DST,
        mapped_at_creation: false,
    });
    let bytes = read_texture(gpu, tex, &buf, row, 16)?;
    let raw: Vec<[f32; 4]> = bytemuck::pod_collect_to_vec(&bytes);
    Ok((w, h, raw.into_iter().map(MeasuredPixel::decode).collect()))
}

/// Reads the shadow atlas of the last frame, row by row (`[0, 1]`).
pub fn read_atlas_image(gpu: &Gpu, renderer: &Renderer) -> Result<(u32, u32, Vec<f32>), String> {
    read_depth32(gpu, renderer.atlas_texture())
}

/// Reads the main pass's depth buffer of the last frame, row by row (`[0, 1]`, 1 where
/// nothing was drawn).
pub fn read_depth_image(gpu: &Gpu, renderer: &Renderer) -> Result<(u32, u32, Vec<f32>), String> {
    read_depth32(gpu, renderer.depth_texture())
}

/// A `Depth32Float` texture of the last frame, row by row.
fn read_depth32(gpu: &Gpu, tex: Option<&wgpu::Texture>) -> Result<(u32, u32, Vec<f32>), String> {
    let tex = tex.ok_or("no frame rendered yet")?;
    let (w, h) = (tex.width(), tex.height());
    let row = (w * 4).div_ceil(256) * 256;
    let buf = gpu.device.create_buffer(&wgpu::BufferDescriptor {
        label: Some("depth readback"),
        size: u64::from(row) * u64::from(h),
        usage: wgpu::BufferUsages::MAP_READ | wgpu::BufferUsages::COPY_DST,
        mapped_at_creation: false,
    });
    let bytes = read_texture(gpu, tex, &buf, row, 4)?;
    Ok((w, h, bytemuck::pod_collect_to_vec(&bytes)))
}

/// Each drawn pixel's surface point rebuilt in f64 from a `w x h` depth image of `cam` (the
/// pixel's centre, D3D-style depth `d = f (z - n) / (z (f - n))`), row by row.
pub fn depth_points(cam: &Camera, size: (u32, u32), depth: &[f32]) -> Vec<glam::DVec3> {
    depth_points_at(cam, size, depth)
        .into_iter()
        .map(|(_, p)| p)
        .collect()
}

/// [`depth_points`] with each point's pixel index (`y w + x`).
pub fn depth_points_at(
    cam: &Camera,
    (w, h): (u32, u32),
    depth: &[f32],
) -> Vec<(usize, glam::DVec3)> {
    let (n, f) = (cam.near, cam.far);
    let mut pts = Vec::new();
    for y in 0..h {
        for x in 0..w {
            let k = (y * w + x) as usize;
            let Some(&d) = depth.get(k) else {
                continue;
            };
            let d = f64::from(d);
            if d >= 1.0 {
                continue;
            }
            let z = n * f / (f * (1.0 - d) + d * n);
            let nx = 2.0 * (f64::from(x) + 0.5) / f64::from(w) - 1.0;
            let ny = 1.0 - 2.0 * (f64::from(y) + 0.5) / f64::from(h);
            let on_near = cam.point_at(nx, ny, n);
            pts.push((k, cam.position + (on_near - cam.position) * (z / n)));
        }
    }
    pts
}

/// Copies a whole 2D texture of `bytes_per_pixel` into `buffer` (rows padded to `padded_row`
/// bytes) and reads it back without the padding (blocking).
fn read_texture(
    gpu: &Gpu,
    texture: &wgpu::Texture,
    buffer: &wgpu::Buffer,
    padded_row: u32,
    bytes_per_pixel: u32,
) -> Result<Vec<u8>, String> {
    let (w, h) = (texture.width(), texture.height());
    let mut encoder = gpu
        .device
        .create_command_encoder(&wgpu::CommandEncoderDescriptor {
            label: Some("readback"),
        });
    encoder.copy_texture_to_buffer(
        wgpu::TexelCopyTextureInfo {
            texture,
            mip_level: 0,
            origin: wgpu::Origin3d::ZERO,
            aspect: wgpu::TextureAspect::All,
        },
        wgpu::TexelCopyBufferInfo {
            buffer,
            layout: wgpu::TexelCopyBufferLayout {
                offset: 0,
                bytes_per_row: Some(padded_row),
                rows_per_image: Some(h),
            },
        },
        wgpu::Extent3d {
            width: w,
            height: h,
            depth_or_array_layers: 1,
        },
    );
    gpu.queue.submit([encoder.finish()]);
    read_rows(gpu, buffer, h, padded_row, w * bytes_per_pixel)
}

/// Maps a readback buffer (blocking) and returns `rows` rows of `row_bytes` each, dropping the
/// padding of `padded_row` bytes per row.
fn read_rows(
    gpu: &Gpu,
    buf: &wgpu::Buffer,
    rows: u32,
    padded_row: u32,
    row_bytes: u32,
) -> Result<Vec<u8>, String> {
    let slice = buf.slice(..);
    let (tx, rx) = std::sync::mpsc::channel();
    slice.map_async(wgpu::MapMode::Read, move |r| {
        let _ = tx.send(r);
    });
    gpu.device
        .poll(wgpu::PollType::wait_indefinitely())
        .map_err(|e| format!("GPU poll failed: {e}"))?;
    rx.recv()
        .map_err(|e| e.to_string())?
        .map_err(|e| format!("readback failed: {e}"))?;
    let mut out = Vec::with_capacity((rows * row_bytes) as usize);
    {
        let data = slice.get_mapped_range().map_err(|e| e.to_string())?;
        for row in 0..rows as usize {
            let start = row * padded_row as usize;
            out.extend_from_slice(&data[start..start + row_bytes as usize]);
        }
    }
    buf.unmap();
    Ok(out)
}
