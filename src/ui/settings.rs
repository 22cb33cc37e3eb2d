//! The demo's settings as plain data, and their round trip through the URL fragment, so a view
//! can be shared. A bad value in the URL is ignored with a message, never a panic.

use crate::math::{Fit, Layout, Method, MethodSettings};
use crate::render::{Pcf, RenderSettings, ViewMode};
use crate::scene::{Scene, SceneKind};

/// How the camera moves.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum CameraMode {
    /// Drag to orbit around the scene's focus, scroll to zoom.
    Orbit,
    /// Drag to look, W/A/S/D (and Q/E) to move.
    Fly,
    /// Follow the scene's camera path.
    Path,
}

impl CameraMode {
    /// Every mode, in menu order.
    pub const ALL: [CameraMode; 3] = [CameraMode::Orbit, CameraMode::Fly, CameraMode::Path];

    /// Lower-case name (URL).
    pub fn name(self) -> &'static str {
        match self {
            CameraMode::Orbit => "orbit",
            CameraMode::Fly => "fly",
            CameraMode::Path => "path",
        }
    }
}

/// Everything the control panel edits.
#[derive(Clone, Debug, PartialEq)]
pub struct AppSettings {
    /// Which procedural scene.
    pub scene: SceneKind,
    /// Its detail level, 0..=[`Scene::MAX_DETAIL`] (the panel's slider reaches about 1M
    /// triangles).
    pub detail: u32,
    /// The shadow method and its parameters.
    pub method: MethodSettings,
    /// View, PCF, biases.
    pub render: RenderSettings,
    /// Light direction as the angle from the view direction, degrees in [0, 180].
    pub light_view_angle_deg: f64,
    /// Light turn around the view direction, degrees.
    pub light_azimuth_deg: f64,
    /// Whether the light is fixed in the world (azimuth/elevation) instead of to the view.
    pub light_in_world: bool,
    /// World azimuth of the light (where it comes from), degrees, 0 = from +z, 90 = from +x.
    pub light_world_azimuth_deg: f64,
    /// World elevation of the light above the horizon, degrees.
    pub light_world_elevation_deg: f64,
    /// Camera mode.
    pub camera: CameraMode,
    /// Whether the camera path plays (in path mode).
    pub playing: bool,
    /// Position on the camera path, [0, 1).
    pub path_t: f64,
    /// Whether the atlas debug window is open.
    pub atlas_window: bool,
    /// Whether the teaching window (light's view, canonical space, error curves) is open.
    pub teach_window: bool,
    /// Its page.
    pub teach_page: super::teach_data::Page,
    /// The observer view: the camera (and so the plan) frozen where it is, the scene seen from
    /// an orbit camera around it, with the frustum, each subdivision's volume, the warps'
    /// frusta and the light drawn over it.
    pub observer: bool,
    /// The compare view: this method beside the settings' own on the same camera and light,
    /// at its default settings ([`MethodSettings::default_for`]); `None`: one method.
    pub compare: Option<Method>,
    /// The compared method's atlas side (`None`: the same as the settings' own).
    pub compare_atlas: Option<u32>,
}

impl Default for AppSettings {
    fn default() -> Self {
        Self {
            scene: SceneKind::Boxes,
            detail: 0,
            // SSM at its default, as `ssm bench` runs it (up to k 8, the warp per face).
            method: MethodSettings::default_for(crate::math::Method::Ssm),
            // Every plan fitted to the pixels drawn (a frame late; the visible depth range
            // until samples are read, and where the device cannot reduce them).
            render: RenderSettings {
                depth_range: true,
                sample_bounds: true,
                cache_pages: true,
                ..Default::default()
            },
            light_view_angle_deg: 45.0,
            light_azimuth_deg: 60.0,
            light_in_world: false,
            light_world_azimuth_deg: 30.0,
            light_world_elevation_deg: 45.0,
            camera: CameraMode::Orbit,
            playing: false,
            path_t: 0.0,
            atlas_window: true,
            teach_window: false,
            teach_page: super::teach_data::Page::LightView,
            observer: false,
            compare: None,
            compare_atlas: None,
        }
    }
}

fn parse_f64(key: &str, value: &str, lo: f64, hi: f64) -> Result<f64, String> {
    match value.parse::<f64>() {
        Ok(v) if v.is_finite() && (lo..=hi).contains(&v) => Ok(v),
        _ => Err(format!(
            "ignored {key}={value}: expected a number in [{lo}, {hi}]"
        )),
    }
}

/// Applies `key=value` where it is a method setting: whether it was one.
fn apply_method(m: &mut MethodSettings, key: &str, value: &str) -> Result<bool, String> {
    match key {
        "method" => {
            m.method = value
                .parse::<Method>()
                .map_err(|e| format!("ignored method: {e}"))?
        }
        "xi" => m.xi = parse_f64(key, value, -1.0, 1.0)?,
        "k" => m.k = parse_u32(key, value, 1, MethodSettings::MAX_K)?,
        "lambda" => m.lambda = parse_f64(key, value, 0.0, 1.0)?,
        "focus" => m.tsm_focus = parse_f64(key, value, 0.01, 0.99)?,
        "layout" => {
            m.packed_layout = value
                .parse::<Layout>()
                .map_err(|e| format!("ignored layout: {e}"))?
                == Layout::Packed
        }
        "adaptive" => m.adaptive = parse_u32(key, value, 0, 1)? == 1,
        "stable" => m.stable = parse_u32(key, value, 0, 1)? == 1,
        "pages" => m.pages = parse_u32(key, value, 0, 1)? == 1,
        "onexi" => m.one_xi = parse_u32(key, value, 0, 1)? == 1,
        "drawcost" => m.draw_cost = parse_f64(key, value, 0.0, 1.0)?,
        "pagecost" => m.page_cost = parse_f64(key, value, 0.0, 1.0)?,
        "pagingcost" => m.paging_cost = parse_f64(key, value, 0.0, 100.0)?,
        // The paper's SSM (k up to 3, one xi 0): one entry for a preset.
        "paper" => {
            if parse_u32(key, value, 0, 1)? == 1 {
                let p = MethodSettings::paper_ssm();
                (m.method, m.k, m.xi, m.one_xi) = (p.method, p.k, p.xi, p.one_xi);
            }
        }
        "pagetexels" => m.page_texels = parse_u32(key, value, 4, 512)?,
        "pagegrid" => m.page_grid = parse_u32(key, value, 1, crate::math::plan::pages::MAX_GRID)?,
        "frame" => {
            m.frame = value
                .parse()
                .map_err(|e: String| format!("ignored frame: {e}"))?
        }
        "atlas" => {
            m.atlas_size = parse_u32(
                key,
                value,
                MethodSettings::MIN_ATLAS,
                MethodSettings::MAX_ATLAS,
            )?
        }
        _ => return Ok(false),
    }
    Ok(true)
}

fn parse_u32(key: &str, value: &str, lo: u32, hi: u32) -> Result<u32, String> {
    match value.parse::<u32>() {
        Ok(v) if (lo..=hi).contains(&v) => Ok(v),
        _ => Err(format!(
            "ignored {key}={value}: expected an integer in {lo}..={hi}"
        )),
    }
}

impl AppSettings {
    /// The light for `camera`: relative to the view (angle from the view direction and turn
    /// around it) or fixed in the world (azimuth and elevation).
    pub fn light(&self, camera: &crate::math::Camera) -> crate::math::Light {
        if self.light_in_world {
            let (az, el) = (
                self.light_world_azimuth_deg.to_radians(),
                self.light_world_elevation_deg.to_radians(),
            );
            let from = glam::DVec3::new(el.cos() * az.sin(), el.sin(), el.cos() * az.cos());
            crate::math::Light { direction: -from }
        } else {
            crate::math::Light::from_view_angle(
                camera,
                self.light_view_angle_deg.to_radians(),
                self.light_azimuth_deg.to_radians(),
            )
        }
    }

    /// Applies `key=value&...` (a URL fragment or query, with or without the leading `#`/`?`).
    /// Returns one message per ignored entry; the valid ones are applied.
    pub fn apply_fragment(&mut self, fragment: &str) -> Vec<String> {
        let mut messages = Vec::new();
        let text = fragment.trim_start_matches(['#', '?']);
        for pair in text.split('&').filter(|p| !p.is_empty()) {
            let (key, value) = pair.split_once('=').unwrap_or((pair, ""));
            if let Err(e) = self.apply(key, value) {
                messages.push(e);
            }
        }
        messages
    }

    fn apply(&mut self, key: &str, value: &str) -> Result<(), String> {
        if apply_method(&mut self.method, key, value)? {
            return Ok(());
        }
        let r = &mut self.render;
        match key {
            "scene" => {
                self.scene = value
                    .parse()
                    .map_err(|e: String| format!("ignored scene: {e}"))?
            }
            "detail" => self.detail = parse_u32(key, value, 0, Scene::MAX_DETAIL)?,
            "view" => {
                r.view = value
                    .parse::<ViewMode>()
                    .map_err(|e| format!("ignored view: {e}"))?
            }
            "pcf" => {
                r.pcf = value
                    .parse::<Pcf>()
                    .map_err(|e| format!("ignored pcf: {e}"))?
            }
            "bias" => r.bias_constant = parse_f64(key, value, 0.0, 100.0)? as f32,
            "slope" => r.bias_slope = parse_f64(key, value, 0.0, 100.0)? as f32,
            "normal" => r.bias_normal = parse_f64(key, value, 0.0, 100.0)? as f32,
            "angle" => self.light_view_angle_deg = parse_f64(key, value, 0.0, 180.0)?,
            "azimuth" => self.light_azimuth_deg = parse_f64(key, value, -360.0, 360.0)?,
            "light" => {
                self.light_in_world = match value {
                    "world" => true,
                    "view" => false,
                    _ => return Err(format!("ignored light={value}: expected view or world")),
                }
            }
            "waz" => self.light_world_azimuth_deg = parse_f64(key, value, -360.0, 360.0)?,
            "wel" => self.light_world_elevation_deg = parse_f64(key, value, 0.0, 90.0)?,
            "camera" => {
                self.camera = CameraMode::ALL
                    .into_iter()
                    .find(|c| c.name() == value)
                    .ok_or_else(|| format!("ignored camera={value}: expected orbit, fly or path"))?
            }
            "t" => self.path_t = parse_f64(key, value, 0.0, 1.0)?,
            "play" => self.playing = value == "1",
            "atlaswin" => self.atlas_window = value != "0",
            "teach" => self.teach_window = value == "1",
            // `teachpage` is the older spelling, kept for links made before.
            "page" | "teachpage" => {
                self.teach_page = super::teach_data::Page::ALL
                    .into_iter()
                    .find(|p| p.name() == value)
                    .ok_or_else(|| {
                        format!(
                            "ignored {key}={value}: expected light, canonical, warped or curves"
                        )
                    })?
            }
            "compare" => {
                self.compare = match value {
                    "" | "none" => None,
                    v => Some(
                        v.parse::<Method>()
                            .map_err(|e| format!("ignored compare: {e}"))
                            .and_then(|m| {
                                if m.always_paged() {
                                    Err(format!(
                                        "ignored compare={v}: the compared half is not paged"
                                    ))
                                } else {
                                    Ok(m)
                                }
                            })?,
                    ),
                }
            }
            "atlasb" => {
                self.compare_atlas = Some(parse_u32(
                    key,
                    value,
                    MethodSettings::MIN_ATLAS,
                    MethodSettings::MAX_ATLAS,
                )?)
            }
            "shadows" => self.render.shadows = value != "0",
            "observer" => self.observer = value == "1",
            // Off by default: the measured pipeline and the compute pass take seconds to compile
            // on software WebGPU, which would delay the first frame.
            "measure" => self.render.measure = value == "1",
            "cache" => self.render.cache_pages = parse_u32(key, value, 0, 1)? == 1,
            "fit" => {
                let fit = value
                    .parse::<Fit>()
                    .map_err(|e| format!("ignored fit: {e}"))?;
                (self.render.depth_range, self.render.sample_bounds) = fit.reductions();
            }
            _ => return Err(format!("ignored unknown setting '{key}'")),
        }
        Ok(())
    }

    /// The settings as a URL fragment (without `#`).
    pub fn to_fragment(&self) -> String {
        let m = &self.method;
        let r = &self.render;
        let pcf = r.pcf.name();
        // A scene loaded from a file cannot be named in a URL: leave the scene out.
        let scene = match self.scene {
            SceneKind::Gltf => String::new(),
            k => format!("scene={}&", k.name()),
        };
        // The pages' and costs' entries only where they are not the defaults (older links stay
        // as they were).
        use crate::math::plan::settings::{DRAW_COST, PAGE_COST, PAGE_TEXELS, PAGING_COST};
        let unless = |key: &str, value: String, default: String| {
            if value == default {
                String::new()
            } else {
                format!("&{key}={value}")
            }
        };
        let pages = [
            unless("onexi", u8::from(m.one_xi).to_string(), "0".into()),
            unless("pagecost", m.page_cost.to_string(), PAGE_COST.to_string()),
            unless(
                "pagingcost",
                m.paging_cost.to_string(),
                PAGING_COST.to_string(),
            ),
            unless("drawcost", m.draw_cost.to_string(), DRAW_COST.to_string()),
            unless("pages", u8::from(m.pages).to_string(), "0".into()),
            unless(
                "cache",
                u8::from(self.render.cache_pages).to_string(),
                "1".into(),
            ),
            unless(
                "pagetexels",
                m.page_texels.to_string(),
                PAGE_TEXELS.to_string(),
            ),
            unless(
                "pagegrid",
                m.page_grid.to_string(),
                crate::math::plan::pages::DEFAULT_GRID.to_string(),
            ),
        ]
        .concat();
        // The compare view's entries only where it is on (older links stay as they were).
        let compare = match (self.compare, self.compare_atlas) {
            (None, _) => String::new(),
            (Some(c), None) => format!("&compare={}", c.name()),
            (Some(c), Some(a)) => format!("&compare={}&atlasb={a}", c.name()),
        };
        format!(
            "{scene}detail={}&method={}&xi={}&k={}&lambda={}&focus={}&atlas={}&view={}&pcf={pcf}&bias={}&slope={}&normal={}&angle={}&azimuth={}&camera={}&t={:.3}&play={}&atlaswin={}&shadows={}&light={}&waz={}&wel={}&measure={}&layout={}&fit={}&teach={}&page={}&adaptive={}&frame={}&stable={}&observer={}{pages}{compare}",
            self.detail,
            m.method.name(),
            m.xi,
            m.k,
            m.lambda,
            m.tsm_focus,
            m.atlas_size,
            r.view.name(),
            r.bias_constant,
            r.bias_slope,
            r.bias_normal,
            self.light_view_angle_deg,
            self.light_azimuth_deg,
            self.camera.name(),
            self.path_t,
            u8::from(self.playing),
            u8::from(self.atlas_window),
            u8::from(self.render.shadows),
            if self.light_in_world { "world" } else { "view" },
            self.light_world_azimuth_deg,
            self.light_world_elevation_deg,
            u8::from(self.render.measure),
            Layout::of(m.packed_layout).name(),
            Fit::of(r.depth_range, r.sample_bounds).name(),
            u8::from(self.teach_window),
            self.teach_page.name(),
            u8::from(m.adaptive),
            m.frame.name(),
            u8::from(m.stable),
            u8::from(self.observer),
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn fragment_round_trips() {
        let mut s = AppSettings {
            scene: SceneKind::City,
            camera: CameraMode::Path,
            ..Default::default()
        };
        s.method.method = Method::Cascades;
        s.method.k = 4;
        s.render.view = ViewMode::Atlas;
        s.render.pcf = Pcf::X5;
        s.light_view_angle_deg = 12.5;
        s.light_in_world = true;
        s.light_world_elevation_deg = 20.0;
        s.render.measure = true;
        s.method.packed_layout = false;
        s.method.adaptive = false;
        s.method.frame = crate::math::CanonicalFrame::Median;
        s.render.depth_range = false;
        s.render.sample_bounds = false;
        s.teach_window = true;
        s.teach_page = crate::ui::teach_data::Page::Curves;
        s.observer = true;
        s.compare = Some(Method::Tsm);
        s.compare_atlas = Some(4096);
        s.method.pages = true;
        s.method.page_texels = 64;
        s.method.page_grid = 8;
        s.method.draw_cost = 0.02;
        s.method.page_cost = 0.5;
        s.method.paging_cost = 0.25;
        s.render.cache_pages = false;
        let mut t = AppSettings::default();
        let msgs = t.apply_fragment(&format!("#{}", s.to_fragment()));
        assert!(msgs.is_empty(), "{msgs:?}");
        assert_eq!(t, s);
    }

    /// `paper=1` sets the paper's SSM (k up to 3, one xi 0 on every face) over whatever
    /// method was asked, leaving the other settings; a later entry overrides it; `paper=0`
    /// changes nothing and `paper=2` is refused with a line.
    #[test]
    fn the_paper_preset_sets_the_papers_ssm() {
        let mut s = AppSettings::default();
        let msgs = s.apply_fragment("method=cascades&k=6&xi=0.5&atlas=2048&pages=1&paper=1");
        assert!(msgs.is_empty(), "{msgs:?}");
        let m = &s.method;
        assert_eq!((m.method, m.k, m.xi, m.one_xi), (Method::Ssm, 3, 0.0, true));
        assert_eq!((m.atlas_size, m.pages), (2048, true), "the rest kept");
        let mut later = AppSettings::default();
        assert!(later.apply_fragment("paper=1&k=5").is_empty());
        assert_eq!((later.method.k, later.method.one_xi), (5, true));
        let mut off = AppSettings::default();
        assert!(off.apply_fragment("method=tsm&paper=0").is_empty());
        assert_eq!(off.method.method, Method::Tsm);
        let mut bad = AppSettings::default();
        let msgs = bad.apply_fragment("paper=2");
        assert_eq!(msgs.len(), 1, "{msgs:?}");
        assert_eq!(bad, AppSettings::default());
    }

    /// The draw cost out of its range or not a number: a one-line message each, the setting
    /// kept.
    #[test]
    fn a_draw_cost_out_of_range_is_ignored_with_a_line() {
        let mut s = AppSettings::default();
        let msgs = s.apply_fragment("drawcost=2&drawcost=NaN&drawcost=-0.1");
        assert_eq!(msgs.len(), 3, "{msgs:?}");
        assert!(
            msgs.iter()
                .all(|m| m.contains("drawcost") && !m.contains('\n')),
            "{msgs:?}"
        );
        assert_eq!(s.method.draw_cost, crate::math::plan::settings::DRAW_COST);
        assert!(s.apply_fragment("drawcost=0").is_empty());
        assert_eq!(s.method.draw_cost, 0.0);
        // The paging cost likewise, in [0, 100].
        let msgs = s.apply_fragment("pagingcost=101&pagingcost=inf&pagingcost=-1");
        assert_eq!(msgs.len(), 3, "{msgs:?}");
        assert!(
            msgs.iter()
                .all(|m| m.contains("pagingcost") && !m.contains('\n'))
        );
        assert_eq!(
            s.method.paging_cost,
            crate::math::plan::settings::PAGING_COST
        );
    }

    #[test]
    fn the_teaching_page_is_in_the_url() {
        use crate::ui::teach_data::Page;
        let mut s = AppSettings::default();
        assert!(s.apply_fragment("teach=1&page=curves").is_empty());
        assert!(s.teach_window);
        assert_eq!(s.teach_page, Page::Curves);
        assert!(
            s.to_fragment().contains("&page=curves&"),
            "{}",
            s.to_fragment()
        );
        // The older spelling still opens a page.
        assert!(s.apply_fragment("teachpage=warped").is_empty());
        assert_eq!(s.teach_page, Page::Warped);
        let msgs = s.apply_fragment("page=nope");
        assert_eq!(msgs.len(), 1, "{msgs:?}");
        assert!(msgs[0].contains("page=nope"), "{msgs:?}");
        assert_eq!(s.teach_page, Page::Warped, "kept");
    }

    #[test]
    fn the_compare_view_is_in_the_url_only_where_it_is_on() {
        let mut s = AppSettings::default();
        assert!(!s.to_fragment().contains("compare"), "{}", s.to_fragment());
        assert!(s.apply_fragment("compare=cascades").is_empty());
        assert_eq!(s.compare, Some(Method::Cascades));
        assert_eq!(s.compare_atlas, None);
        assert!(s.to_fragment().ends_with("&compare=cascades"));
        assert!(s.apply_fragment("compare=none").is_empty());
        assert_eq!(s.compare, None);
        let msgs = s.apply_fragment("compare=ssmx&atlasb=3&atlasb=NaN");
        assert_eq!(msgs.len(), 3, "{msgs:?}");
        assert_eq!((s.compare, s.compare_atlas), (None, None), "kept");
    }

    #[test]
    fn world_light_from_azimuth_and_elevation() {
        let cam =
            crate::math::Camera::look_at(glam::DVec3::ZERO, glam::DVec3::NEG_Z, glam::DVec3::Y);
        let mut s = AppSettings::default();
        let msgs = s.apply_fragment("light=world&waz=90&wel=90");
        assert!(msgs.is_empty(), "{msgs:?}");
        let d = s.light(&cam).direction;
        assert!((d - glam::DVec3::NEG_Y).length() < 1e-9, "{d}");
        s.light_world_elevation_deg = 0.0;
        // From +x (azimuth 90) at the horizon: travelling along -x.
        assert!((s.light(&cam).direction - glam::DVec3::NEG_X).length() < 1e-9);
        // Relative to the view: 0 degrees is along the view direction.
        s.light_in_world = false;
        s.light_view_angle_deg = 0.0;
        assert!((s.light(&cam).direction - cam.forward).length() < 1e-9);
        assert!(!s.apply_fragment("light=sideways").is_empty());
    }

    #[test]
    fn a_loaded_scene_is_left_out_of_the_url() {
        let s = AppSettings {
            scene: SceneKind::Gltf,
            ..Default::default()
        };
        let f = s.to_fragment();
        assert!(!f.contains("scene="), "{f}");
        let mut t = AppSettings::default();
        assert!(t.apply_fragment(&f).is_empty());
        assert_eq!(t.scene, AppSettings::default().scene);
        assert!(
            !AppSettings::default()
                .apply_fragment("scene=gltf")
                .is_empty()
        );
    }

    #[test]
    fn bad_values_are_ignored_with_a_message() {
        let mut s = AppSettings::default();
        let before = s.clone();
        let msgs = s.apply_fragment(
            "scene=nope&xi=NaN&k=99&atlas=1000000&angle=-5&view=x&pcf=7x7&bogus=1&layout=x&method=ssm&k=3",
        );
        assert_eq!(msgs.len(), 9, "{msgs:?}");
        assert_eq!(s.method.k, 3, "valid entries still apply");
        assert_eq!(s.scene, before.scene);
        assert_eq!(s.method.xi, before.method.xi);
        assert_eq!(s.method.atlas_size, before.method.atlas_size);
        // Garbage never panics.
        for junk in [
            "",
            "#",
            "&&&",
            "=",
            "k=",
            "k",
            "%%%",
            "angle=1e999",
            "t=inf",
        ] {
            let _ = AppSettings::default().apply_fragment(junk);
        }
    }
}
