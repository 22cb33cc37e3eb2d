//! The demo's camera: orbit and fly state driven by plain input (the shell turns its events
//! into a [`RigInput`]), and the camera of each [`CameraMode`].

use glam::DVec3;

use crate::math::Camera;
use crate::scene::Scene;
use crate::ui::{CameraMode, RigInput};

/// Orbit and fly camera state.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CameraRig {
    /// Orbit: the point orbited.
    pub target: DVec3,
    /// Orbit: distance from it.
    pub distance: f64,
    /// Fly: the eye.
    pub position: DVec3,
    /// View direction's turn about the vertical, radians (0 toward -z).
    pub yaw: f64,
    /// View direction's angle above the horizontal, radians.
    pub pitch: f64,
    /// Whether input has moved the rig from the scene's camera (until then orbit and fly give
    /// the scene's camera exactly, not its round trip through yaw, pitch and distance, so the
    /// demo's first frame and `ssm render`'s are the same).
    pub moved: bool,
}

impl CameraRig {
    /// The rig at the scene's default camera.
    pub fn from_scene(scene: &Scene) -> Self {
        let p = scene.camera.position;
        let d = scene.camera.target - p;
        let distance = d.length().max(1e-3);
        let dir = d / distance;
        Self {
            target: scene.camera.target,
            distance,
            position: p,
            yaw: dir.x.atan2(-dir.z),
            pitch: dir.y.clamp(-1.0, 1.0).asin(),
            moved: false,
        }
    }

    /// The unit view direction.
    pub fn forward(&self) -> DVec3 {
        DVec3::new(
            self.yaw.sin() * self.pitch.cos(),
            self.pitch.sin(),
            -self.yaw.cos() * self.pitch.cos(),
        )
    }

    /// Applies one frame of input in `mode`; `scale` is the scene's size (fly speed).
    pub fn apply(&mut self, mode: CameraMode, input: &RigInput, scale: f64) {
        let still = RigInput {
            dt: input.dt,
            ..RigInput::default()
        };
        if *input == still {
            return; // nothing moves
        }
        self.moved = true;
        self.yaw += input.drag.0 * 0.005;
        self.pitch = (self.pitch - input.drag.1 * 0.005).clamp(-1.5, 1.5);
        match mode {
            CameraMode::Orbit => {
                self.distance = (self.distance * (1.0 - input.scroll * 0.002)).clamp(0.5, 5000.0);
            }
            CameraMode::Fly => {
                let speed = 0.05 * scale * input.dt;
                let f = self.forward();
                let r = f.cross(DVec3::Y).normalize_or_zero();
                let (ahead, right, up) = input.motion;
                let m = f * ahead + r * right + DVec3::Y * up;
                self.position += m * speed + f * input.scroll * 0.01;
            }
            CameraMode::Path => {}
        }
    }

    /// The camera of `mode` for an image of `aspect` and `height_px`: the scene's path at
    /// `path_t`, or the rig's orbit or fly eye with the scene's field of view and depth range.
    pub fn camera(
        &self,
        mode: CameraMode,
        scene: &Scene,
        path_t: f64,
        aspect: f64,
        height_px: f64,
    ) -> Camera {
        let pose = &scene.camera;
        let (eye, target) = match mode {
            CameraMode::Path => return scene.path.sample(path_t).camera(aspect, height_px),
            _ if !self.moved => return pose.camera(aspect, height_px),
            CameraMode::Orbit => (self.target - self.forward() * self.distance, self.target),
            CameraMode::Fly => (self.position, self.position + self.forward()),
        };
        let mut c = Camera::look_at(eye, target, DVec3::Y);
        c.fov_y = pose.fov_y_deg.to_radians();
        c.near = pose.near;
        c.far = pose.far;
        c.aspect = aspect;
        c.height_px = height_px;
        c
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scene::SceneKind;

    #[test]
    fn the_orbit_camera_starts_at_the_scene_camera_and_zooms_toward_its_target() {
        let scene = Scene::build(SceneKind::Boxes, 0);
        let mut rig = CameraRig::from_scene(&scene);
        let c = rig.camera(CameraMode::Orbit, &scene, 0.0, 1.5, 300.0);
        assert!((c.position - scene.camera.position).length() < 1e-9);
        let before = (c.position - scene.camera.target).length();
        rig.apply(
            CameraMode::Orbit,
            &RigInput {
                scroll: 100.0,
                ..Default::default()
            },
            scene.bounds.diagonal(),
        );
        let c = rig.camera(CameraMode::Orbit, &scene, 0.0, 1.5, 300.0);
        assert!((c.position - scene.camera.target).length() < before * 0.9);
        assert!(c.validate().is_ok());
    }

    #[test]
    fn flying_forward_moves_along_the_view() {
        let scene = Scene::build(SceneKind::City, 0);
        let mut rig = CameraRig::from_scene(&scene);
        let f = rig.forward();
        let p = rig.position;
        rig.apply(
            CameraMode::Fly,
            &RigInput {
                dt: 0.1,
                motion: (1.0, 0.0, 0.0),
                ..Default::default()
            },
            scene.bounds.diagonal(),
        );
        let moved = rig.position - p;
        assert!(moved.length() > 0.0 && moved.normalize().dot(f) > 0.999);
    }
}
