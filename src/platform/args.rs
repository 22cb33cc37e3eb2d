//! The command-line options of the commands that build a plan (`ssm plan`, `ssm render`): the
//! method's settings, a camera and a light, each parsed and validated into the math's types,
//! and `ssm render`'s own.

use std::path::PathBuf;

use clap::Args;
use glam::DVec3;

use crate::math::{Aabb, Camera, CanonicalFrame, Fit, Layout, Light, Method, MethodSettings};
use crate::render::{Pcf, RenderSettings, ViewMode};
use crate::scene::{Scene, SceneKind};
use crate::ui::teach::Page;
use crate::ui::{AppSettings, CameraMode};

/// Method options shared by the commands that build a plan.
#[derive(Args, Debug, Clone)]
pub struct MethodArgs {
    /// uniform, lispsm, tsm, cascades, zpw, ssm or vsm.
    #[arg(long, default_value = "ssm")]
    pub method: Method,
    /// Warp parameter in [-1, 1] (lispsm, ssm).
    #[arg(long, default_value_t = 0.0)]
    pub xi: f64,
    /// Face subdivisions (ssm) or cascades (cascades), 1..=8.
    #[arg(long, default_value_t = 1)]
    pub k: i64,
    /// Practical split scheme blend (cascades), [0, 1].
    #[arg(long, default_value_t = 0.7)]
    pub lambda: f64,
    /// TSM focus depth as a fraction of log depth, near (far/near)^f, (0, 1).
    #[arg(long, default_value_t = 0.7)]
    pub tsm_focus: f64,
    /// Atlas side in texels.
    #[arg(long, default_value_t = 2048)]
    pub atlas: i64,
    /// Texels between atlas rectangles.
    #[arg(long, default_value_t = 2)]
    pub gutter: i64,
    /// SSM atlas layout: packed (the rectangles packed at the smallest common error) or paper
    /// (a column per pair of opposite faces, as in the paper).
    #[arg(long, default_value = "packed")]
    pub layout: Layout,
    /// Exactly the k and the method asked for: no split left out for not paying, no fallback
    /// to the uniform map where it is predicted better.
    #[arg(long)]
    pub exact: bool,
    /// SSM: one xi for every face, as in the paper (otherwise the adaptive choice may give a
    /// face a weaker warp where that predicts lower).
    #[arg(long)]
    pub one_xi: bool,
    /// The shadow pass's cost of one more subdivision over its texels' (the atlas's fill),
    /// which a split's gain must pay for (`MethodSettings::draw_cost`; `ssm bench` measures
    /// it; the default is lavapipe's), [0, 1].
    #[arg(long, default_value_t = ssm_draw_cost())]
    pub draw_cost: f64,
    /// Pages: a page draw's cost over the atlas texels', which the pages' drop of the maximum
    /// must pay for to be drawn (`MethodSettings::page_cost`; the default is lavapipe's), [0, 1].
    #[arg(long, default_value_t = ssm_page_cost())]
    pub page_cost: f64,
    /// Pages: the marking pass's cost over the atlas texels', whatever the pages, added to the
    /// pages' draws (`MethodSettings::paging_cost`; the default is lavapipe's), [0, 100].
    #[arg(long, default_value_t = ssm_paging_cost())]
    pub paging_cost: f64,
    /// SSM canonical frame of each face: altitude (no shear) or median (the paper's).
    #[arg(long, default_value = "altitude")]
    pub frame: CanonicalFrame,
    /// Temporally stable plans for a moving camera (texel-snapped, fixed-size maps for uniform
    /// and cascades; held, widened plans for the others): see `ssm::math::choice::stable`.
    #[arg(long)]
    pub stable: bool,
    /// Pages inside the method's subdivisions: texels only where the pixels need them, at the
    /// resolution they need (`ssm::math::pages`). Virtual shadow maps are always paged.
    #[arg(long)]
    pub pages: bool,
    /// Virtual shadow maps: a page's side in texels.
    #[arg(long, default_value_t = crate::math::plan::settings::PAGE_TEXELS)]
    pub page_texels: u32,
    /// Pages inside the other methods: tiles per side of each subdivision's rectangle.
    #[arg(long, default_value_t = crate::math::plan::pages::DEFAULT_GRID)]
    pub page_grid: u32,
}

/// Camera and light options of `ssm plan` (a camera at the origin looking down -z).
#[derive(Args, Debug, Clone)]
pub struct ViewArgs {
    /// Method options.
    #[command(flatten)]
    pub method: MethodArgs,
    /// Camera near plane.
    #[arg(long, default_value_t = 0.1)]
    pub near: f64,
    /// Camera far plane.
    #[arg(long, default_value_t = 100.0)]
    pub far: f64,
    /// Vertical field of view, degrees.
    #[arg(long, default_value_t = 60.0)]
    pub fov_deg: f64,
    /// Image width / height.
    #[arg(long, default_value_t = 4.0 / 3.0)]
    pub aspect: f64,
    /// Image height in pixels (r_p for the predicted errors).
    #[arg(long, default_value_t = 768.0)]
    pub height_px: f64,
    /// Angle between light and view direction, degrees (0: from behind the camera, 90:
    /// perpendicular, 180: shining at the camera).
    #[arg(long, default_value_t = 45.0)]
    pub light_view_angle_deg: f64,
    /// Turn of the light around the view direction, degrees; 0 tilts it toward the camera's down.
    #[arg(long, default_value_t = 0.0)]
    pub light_azimuth_deg: f64,
    /// Scene bounds as minx,miny,minz,maxx,maxy,maxz (world units); a leading minus is a
    /// value here, not a flag (`--bounds -12,0,-12,12,30,300`).
    #[arg(long, allow_hyphen_values = true)]
    pub bounds: Option<String>,
}

impl MethodArgs {
    /// The method settings, validated.
    pub fn settings(&self) -> Result<MethodSettings, String> {
        let method = self.method;
        let k =
            u32::try_from(self.k).map_err(|_| format!("--k must be in 1..=8 (got {})", self.k))?;
        let atlas = u32::try_from(self.atlas)
            .map_err(|_| format!("--atlas must be positive (got {})", self.atlas))?;
        let gutter = u32::try_from(self.gutter)
            .map_err(|_| format!("--gutter must be >= 0 (got {})", self.gutter))?;
        let packed_layout = self.layout == Layout::Packed;
        let s = MethodSettings {
            method,
            xi: self.xi,
            k,
            lambda: self.lambda,
            tsm_focus: self.tsm_focus,
            atlas_size: atlas,
            gutter,
            packed_layout,
            adaptive: !self.exact,
            frame: self.frame,
            stable: self.stable,
            predict: true,
            pages: self.pages,
            one_xi: self.one_xi,
            draw_cost: self.draw_cost,
            page_cost: self.page_cost,
            paging_cost: self.paging_cost,
            page_texels: self.page_texels,
            page_grid: self.page_grid,
            ..MethodSettings::default()
        };
        s.validate()?;
        Ok(s)
    }
}

impl ViewArgs {
    /// A camera at the origin looking down -z, with the given frustum.
    pub fn camera(&self) -> Result<Camera, String> {
        let mut c = Camera::look_at(DVec3::ZERO, DVec3::NEG_Z, DVec3::Y);
        c.near = self.near;
        c.far = self.far;
        c.fov_y = self.fov_deg.to_radians();
        c.aspect = self.aspect;
        c.height_px = self.height_px;
        c.validate()?;
        Ok(c)
    }

    /// The light for `camera`.
    pub fn light(&self, camera: &Camera) -> Result<Light, String> {
        light_from_angles(camera, self.light_view_angle_deg, self.light_azimuth_deg)
    }

    /// The scene bounds, if given.
    pub fn bounds(&self) -> Result<Option<Aabb>, String> {
        let Some(text) = &self.bounds else {
            return Ok(None);
        };
        let v: Vec<f64> = text
            .split(',')
            .map(|x| x.trim().parse::<f64>())
            .collect::<Result<_, _>>()
            .map_err(|_| {
                format!("--bounds must be six numbers minx,miny,minz,maxx,maxy,maxz (got '{text}')")
            })?;
        if v.len() != 6 || v.iter().any(|x| !x.is_finite()) {
            return Err(format!(
                "--bounds must be six finite numbers (got '{text}')"
            ));
        }
        Ok(Some(Aabb::new(
            DVec3::new(v[0], v[1], v[2]),
            DVec3::new(v[3], v[4], v[5]),
        )))
    }
}

/// The light at `gamma_deg` from the view direction, turned by `azimuth_deg`, validated.
pub fn light_from_angles(
    camera: &Camera,
    gamma_deg: f64,
    azimuth_deg: f64,
) -> Result<Light, String> {
    if !(gamma_deg.is_finite() && (0.0..=180.0).contains(&gamma_deg)) {
        return Err(format!(
            "--light-view-angle-deg must be in [0, 180] (got {gamma_deg})"
        ));
    }
    if !azimuth_deg.is_finite() {
        return Err(format!(
            "--light-azimuth-deg must be finite (got {azimuth_deg})"
        ));
    }
    Ok(Light::from_view_angle(
        camera,
        gamma_deg.to_radians(),
        azimuth_deg.to_radians(),
    ))
}

/// Options of `ssm render`.
#[derive(Args, Debug, Clone)]
pub struct RenderArgs {
    /// Method options.
    #[command(flatten)]
    pub method: MethodArgs,
    /// boxes, city, plant, statue or forest.
    #[arg(long, default_value = "boxes")]
    pub scene: SceneKind,
    /// A glTF file (.glb, or .gltf with embedded or neighbouring buffers) instead of --scene;
    /// a ground plane, camera and light are added.
    #[arg(long)]
    pub gltf: Option<PathBuf>,
    /// Scene detail, 0..=40: about 1M triangles at 10 (city: 16), 4M at 21 to 35 (see
    /// `Scene::detail_for`).
    #[arg(long, default_value_t = 0)]
    pub detail: u32,
    /// final, subdivisions, texels, error, atlas or shimmer; or a page of the teaching window:
    /// light, canonical, warped or curves; or observer (the camera frozen, seen from outside
    /// with its frustum, the subdivisions' volumes and the warps' frusta).
    #[arg(long, default_value = "final")]
    pub view: ViewArg,
    /// The subdivision the canonical and warped pages show (its index in the plan; default 0),
    /// or the only one the observer view draws (default: all).
    #[arg(long)]
    pub subdivision: Option<usize>,
    /// Image width in pixels.
    #[arg(long, default_value_t = 512)]
    pub width: u32,
    /// Image height in pixels.
    #[arg(long, default_value_t = 384)]
    pub height: u32,
    /// Angle between light and view direction, degrees (default: the scene's).
    #[arg(long)]
    pub light_view_angle_deg: Option<f64>,
    /// Turn of the light around the view direction, degrees (default: the scene's).
    #[arg(long)]
    pub light_azimuth_deg: Option<f64>,
    /// Position on the scene's camera path in [0, 1) instead of the default camera.
    #[arg(long)]
    pub path_t: Option<f64>,
    /// off, 3x3 or 5x5.
    #[arg(long, default_value = "3x3")]
    pub pcf: Pcf,
    /// Constant bias, texels.
    #[arg(long, default_value_t = 1.0)]
    pub bias_constant: f32,
    /// Slope-scaled bias, texels.
    #[arg(long, default_value_t = 1.0)]
    pub bias_slope: f32,
    /// Normal-offset bias, texels.
    #[arg(long, default_value_t = 1.0)]
    pub bias_normal: f32,
    /// Output PNG.
    #[arg(long)]
    pub out: PathBuf,
    /// Print the frame's figures as JSON.
    #[arg(long)]
    pub json: bool,
    /// What every plan is fitted to: samples (a first frame reduces the drawn pixels per
    /// subdivision, the picture's plan is fitted to them), visible (the first frame's depth
    /// range of the drawn pixels) or bounds (the scene bounds only).
    #[arg(long, default_value = "samples")]
    pub fit: Fit,
    /// The compare view: this method (at its defaults) on the right half, the settings'
    /// method on the left, both from the same camera and light, each half labelled.
    #[arg(long)]
    pub compare: Option<Method>,
    /// The compared method's atlas side (default: --atlas).
    #[arg(long)]
    pub atlas_b: Option<u32>,
}

/// What `ssm render` draws: a view of the scene, or a page of the teaching window.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ViewArg {
    /// A view of the scene (the renderer's).
    Scene(ViewMode),
    /// A page of the teaching window (egui, drawn headless).
    Teach(Page),
    /// The observer view: the scene's camera frozen, seen from an orbit around it with the
    /// frustum, subdivision volumes, warp frusta and light drawn over the scene.
    Observer,
}

impl std::str::FromStr for ViewArg {
    type Err = String;

    fn from_str(s: &str) -> Result<Self, String> {
        if s.trim().eq_ignore_ascii_case("observer") {
            return Ok(ViewArg::Observer);
        }
        s.parse::<ViewMode>()
            .map(ViewArg::Scene)
            .or_else(|_| Page::parse(s).map(ViewArg::Teach))
            .map_err(|_| {
                format!(
                    "unknown view '{s}' (expected final, subdivisions, texels, error, atlas, \
                     shimmer, light, canonical, warped, observer or curves)"
                )
            })
    }
}

impl ViewArg {
    /// The renderer's view of the frame (the final picture under a teaching page).
    pub fn scene_view(self) -> ViewMode {
        match self {
            ViewArg::Scene(v) => v,
            ViewArg::Teach(_) | ViewArg::Observer => ViewMode::Final,
        }
    }

    /// Its name on the command line.
    pub fn name(self) -> &'static str {
        match self {
            ViewArg::Scene(v) => v.name(),
            ViewArg::Teach(p) => p.name(),
            ViewArg::Observer => "observer",
        }
    }
}

impl RenderArgs {
    /// Checks the compare view's arguments: a scene view (not a teaching page nor the
    /// observer), an atlas the math accepts.
    fn check_compare(&self) -> Result<(), String> {
        if let Some(a) = self.atlas_b {
            if self.compare.is_none() {
                return Err("--atlas-b is the compared method's atlas: give --compare too".into());
            }
            let (lo, hi) = (MethodSettings::MIN_ATLAS, MethodSettings::MAX_ATLAS);
            if !(lo..=hi).contains(&a) {
                return Err(format!("--atlas-b must be in {lo}..={hi} (got {a})"));
            }
        }
        if self.compare.is_some() && !matches!(self.view, ViewArg::Scene(_)) {
            return Err(
                "--compare draws a view of the scene, not a teaching page or the observer".into(),
            );
        }
        Ok(())
    }

    /// The demo's settings for the command line's: the scene's light and camera unless given.
    pub fn app_settings(
        &self,
        scene: &Scene,
        method: MethodSettings,
        render: RenderSettings,
    ) -> Result<AppSettings, String> {
        let light_view_angle_deg = self
            .light_view_angle_deg
            .unwrap_or(scene.light_view_angle_deg);
        let light_azimuth_deg = self.light_azimuth_deg.unwrap_or(scene.light_azimuth_deg);
        // Checked on the scene's camera: the angles' ranges do not depend on it.
        light_from_angles(
            &scene.camera.camera(1.0, 1.0),
            light_view_angle_deg,
            light_azimuth_deg,
        )?;
        self.check_compare()?;
        let (camera, path_t) = match self.path_t {
            Some(t) if !t.is_finite() => return Err(format!("--path-t must be finite (got {t})")),
            Some(t) => (CameraMode::Path, t),
            None => (CameraMode::Orbit, 0.0),
        };
        Ok(AppSettings {
            scene: self.scene,
            detail: self.detail,
            method,
            render,
            light_view_angle_deg,
            light_azimuth_deg,
            camera,
            path_t,
            atlas_window: false,
            teach_window: matches!(self.view, ViewArg::Teach(_)),
            observer: self.view == ViewArg::Observer,
            compare: self.compare,
            compare_atlas: self.atlas_b,
            ..AppSettings::default()
        })
    }
}

/// [`crate::math::plan::settings::DRAW_COST`], for clap's default.
fn ssm_draw_cost() -> f64 {
    crate::math::plan::settings::DRAW_COST
}

/// [`crate::math::plan::settings::PAGE_COST`], for clap's default.
fn ssm_page_cost() -> f64 {
    crate::math::plan::settings::PAGE_COST
}

/// [`crate::math::plan::settings::PAGING_COST`], for clap's default.
fn ssm_paging_cost() -> f64 {
    crate::math::plan::settings::PAGING_COST
}
