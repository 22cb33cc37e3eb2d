//! The view and the light as geometry: a perspective camera, a directional light, and the
//! scene's bounds as a box.

use glam::{DMat4, DVec3};
use serde::{Deserialize, Serialize};

/// A perspective camera. View space is right-handed: x right, y up, looking down -z.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Camera {
    /// Eye position in world space.
    pub position: DVec3,
    /// Unit view direction in world space.
    pub forward: DVec3,
    /// Unit up vector in world space, orthogonal to `forward`.
    pub up: DVec3,
    /// Vertical field of view, radians.
    pub fov_y: f64,
    /// Width / height of the image.
    pub aspect: f64,
    /// Near plane distance (> 0).
    pub near: f64,
    /// Far plane distance (> near).
    pub far: f64,
    /// Image height in pixels: `r_p` of the paper, used for predicted errors.
    pub height_px: f64,
}

impl Camera {
    /// A camera at `position` looking at `target`, with `up` as the approximate up direction.
    /// Falls back to another up vector when `up` is parallel to the view direction.
    pub fn look_at(position: DVec3, target: DVec3, up: DVec3) -> Self {
        let forward = (target - position).try_normalize().unwrap_or(DVec3::NEG_Z);
        let right = forward
            .cross(up)
            .try_normalize()
            .unwrap_or_else(|| forward.any_orthonormal_vector());
        Self {
            position,
            forward,
            up: right.cross(forward),
            fov_y: 60f64.to_radians(),
            aspect: 4.0 / 3.0,
            near: 0.1,
            far: 100.0,
            height_px: 768.0,
        }
    }

    /// Unit right vector, `forward x up`.
    pub fn right(&self) -> DVec3 {
        self.forward.cross(self.up)
    }

    /// `tan` of half the vertical field of view.
    pub fn tan_half_fov_y(&self) -> f64 {
        (0.5 * self.fov_y).tan()
    }

    /// `tan` of half the horizontal field of view.
    pub fn tan_half_fov_x(&self) -> f64 {
        self.aspect * self.tan_half_fov_y()
    }

    /// Image width in pixels.
    pub fn width_px(&self) -> f64 {
        self.height_px * self.aspect
    }

    /// View depth of a world point: its distance along `forward` from the eye.
    pub fn view_depth(&self, ws_point: DVec3) -> f64 {
        (ws_point - self.position).dot(self.forward)
    }

    /// Width of the pixel beam at a world point: `z 2 tan(theta) / r_p` (Sec. 3.1).
    pub fn pixel_width_at(&self, ws_point: DVec3) -> f64 {
        self.view_depth(ws_point) * 2.0 * self.tan_half_fov_y() / self.height_px
    }

    /// The world point at view depth `depth` and normalised image position `(x, y)` in
    /// `[-1, 1]^2` (x right, y up).
    pub fn point_at(&self, x: f64, y: f64, depth: f64) -> DVec3 {
        self.position
            + depth
                * (self.forward
                    + x * self.tan_half_fov_x() * self.right()
                    + y * self.tan_half_fov_y() * self.up)
    }

    /// The four frustum corners at view depth `depth`, in the order bottom-left, bottom-right,
    /// top-right, top-left (counter-clockwise as seen by the camera).
    pub fn corners_at(&self, depth: f64) -> [DVec3; 4] {
        [
            self.point_at(-1.0, -1.0, depth),
            self.point_at(1.0, -1.0, depth),
            self.point_at(1.0, 1.0, depth),
            self.point_at(-1.0, 1.0, depth),
        ]
    }

    /// View matrix (right-handed, looking down -z).
    pub fn view_from_world(&self) -> DMat4 {
        glam::dcamera::rh::view::look_to_mat4(self.position, self.forward, self.up)
    }

    /// Projection with depth in `[0, 1]` and y up (the wgpu convention).
    pub fn clip_from_view(&self) -> DMat4 {
        glam::dcamera::rh::proj::directx::perspective(self.fov_y, self.aspect, self.near, self.far)
    }

    /// Checks that every field is finite and in its domain.
    pub fn validate(&self) -> Result<(), String> {
        let finite = [self.fov_y, self.aspect, self.near, self.far, self.height_px]
            .iter()
            .all(|v| v.is_finite())
            && self.position.is_finite()
            && self.forward.is_finite()
            && self.up.is_finite();
        if !finite {
            return Err("camera has a NaN or infinite value".into());
        }
        if !(self.near > 0.0 && self.far > self.near) {
            return Err(format!(
                "camera needs 0 < near < far (got near {}, far {})",
                self.near, self.far
            ));
        }
        if !(self.fov_y > 0.0 && self.fov_y < std::f64::consts::PI) {
            return Err(format!(
                "vertical fov must be in (0, 180) degrees (got {})",
                self.fov_y.to_degrees()
            ));
        }
        if !(self.aspect > 0.0 && self.height_px >= 1.0) {
            return Err("aspect must be > 0 and image height >= 1 pixel".into());
        }
        if (self.forward.length() - 1.0).abs() > 1e-9
            || (self.up.length() - 1.0).abs() > 1e-9
            || self.forward.dot(self.up).abs() > 1e-9
        {
            return Err("camera forward and up must be orthonormal".into());
        }
        Ok(())
    }
}

/// A directional light.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Light {
    /// Unit direction in which the light travels.
    pub direction: DVec3,
}

impl Light {
    /// A light whose direction makes the angle `gamma` (radians) with the camera's view
    /// direction (0: light from behind the camera, pi/2: perpendicular, pi: shining at the camera),
    /// turned by `azimuth` (radians) around the view direction; azimuth 0 tilts the light from
    /// the view direction toward the camera's down side.
    pub fn from_view_angle(camera: &Camera, gamma: f64, azimuth: f64) -> Self {
        let down = -camera.up;
        let side = camera.right();
        let tilt = down * azimuth.cos() + side * azimuth.sin();
        let direction = (camera.forward * gamma.cos() + tilt * gamma.sin()).normalize();
        Self { direction }
    }

    /// The angle between the light direction and the view direction, radians in `[0, pi]`.
    pub fn view_angle(&self, camera: &Camera) -> f64 {
        self.direction.dot(camera.forward).clamp(-1.0, 1.0).acos()
    }
}

/// An axis-aligned box in world space.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Aabb {
    /// Minimum corner.
    pub min: DVec3,
    /// Maximum corner.
    pub max: DVec3,
}

impl Aabb {
    /// The box spanning two corners.
    pub fn new(a: DVec3, b: DVec3) -> Self {
        Self {
            min: a.min(b),
            max: a.max(b),
        }
    }

    /// The eight corners.
    pub fn corners(&self) -> [DVec3; 8] {
        let (a, b) = (self.min, self.max);
        [
            DVec3::new(a.x, a.y, a.z),
            DVec3::new(b.x, a.y, a.z),
            DVec3::new(a.x, b.y, a.z),
            DVec3::new(b.x, b.y, a.z),
            DVec3::new(a.x, a.y, b.z),
            DVec3::new(b.x, a.y, b.z),
            DVec3::new(a.x, b.y, b.z),
            DVec3::new(b.x, b.y, b.z),
        ]
    }

    /// Whether the point is inside, with a tolerance.
    pub fn contains(&self, p: DVec3, eps: f64) -> bool {
        p.cmpge(self.min - DVec3::splat(eps)).all() && p.cmple(self.max + DVec3::splat(eps)).all()
    }

    /// The union of two boxes.
    pub fn union(&self, other: &Aabb) -> Aabb {
        Aabb {
            min: self.min.min(other.min),
            max: self.max.max(other.max),
        }
    }

    /// Length of the diagonal.
    pub fn diagonal(&self) -> f64 {
        (self.max - self.min).length()
    }
}
