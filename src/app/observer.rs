//! The observer view's state: the camera frozen when it was turned on (the plan is built for
//! it, as if the viewer stood still), and an orbit camera around it that the input moves.

use glam::DVec3;

use super::rig::CameraRig;
use crate::math::Camera;
use crate::ui::{CameraMode, RigInput};

/// The observer camera's vertical field of view, degrees.
const OBSERVER_FOV_DEG: f64 = 50.0;

/// The frozen camera and the observer's orbit.
#[derive(Clone, Copy, Debug)]
pub struct Observer {
    /// The camera as it was when the observer view was turned on.
    pub frozen: Camera,
    /// The visible depth range measured for it then, where there was one.
    pub visible: Option<(f64, f64)>,
    /// The orbit around the frozen frustum.
    pub rig: CameraRig,
}

impl Observer {
    /// Freezes `camera`: the orbit looks at the middle of its frustum (cut at `reach`, the
    /// scene's size, where the far plane lies beyond it) from its right, above and behind, far
    /// enough to see all of it.
    pub fn new(camera: &Camera, visible: Option<(f64, f64)>, reach: f64) -> Self {
        let far = camera.far.min(camera.near + reach.max(1e-3));
        let centre = camera.position + camera.forward * (0.5 * (camera.near + far));
        let right = camera.forward.cross(DVec3::Y).normalize_or(DVec3::X);
        let from = (-0.6 * camera.forward + right + 0.8 * DVec3::Y).normalize();
        let forward = -from;
        // Far enough that the sphere around the cut frustum fits the observer's field of view
        // (its half angle, 25 degrees).
        let radius = camera
            .corners_at(camera.near)
            .into_iter()
            .chain(camera.corners_at(far))
            .chain([camera.position])
            .map(|p| p.distance(centre))
            .fold(1e-3, f64::max);
        Self {
            frozen: *camera,
            visible,
            rig: CameraRig {
                target: centre,
                distance: radius / (0.5 * OBSERVER_FOV_DEG.to_radians()).sin(),
                position: centre + from,
                yaw: forward.x.atan2(-forward.z),
                pitch: forward.y.clamp(-1.0, 1.0).asin(),
                moved: true,
            },
        }
    }

    /// One frame of input: the orbit turns and zooms (the frozen camera stays).
    pub fn apply(&mut self, input: &RigInput, scale: f64) {
        self.rig.apply(CameraMode::Orbit, input, scale);
        self.rig.moved = true;
    }

    /// The frozen camera for an image of `size` pixels.
    pub fn frozen_camera(&self, size: (u32, u32)) -> Camera {
        let mut c = self.frozen;
        c.aspect = f64::from(size.0) / f64::from(size.1.max(1));
        c.height_px = f64::from(size.1.max(1));
        c
    }

    /// The observer's camera for an image of `size` pixels: near and far span the frozen
    /// frustum and the scene (`reach`) around the orbit's target.
    pub fn camera(&self, size: (u32, u32), reach: f64) -> Camera {
        let r = &self.rig;
        let eye = r.target - r.forward() * r.distance;
        let mut c = Camera::look_at(eye, r.target, DVec3::Y);
        c.fov_y = OBSERVER_FOV_DEG.to_radians();
        c.near = 0.01 * r.distance;
        c.far = 4.0 * r.distance + 2.0 * reach;
        c.aspect = f64::from(size.0) / f64::from(size.1.max(1));
        c.height_px = f64::from(size.1.max(1));
        c
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_observer_sees_the_frozen_frustum_and_orbits_without_moving_it() {
        let mut cam = Camera::look_at(DVec3::new(0.0, 2.0, 10.0), DVec3::ZERO, DVec3::Y);
        (cam.near, cam.far) = (0.1, 1000.0);
        let mut o = Observer::new(&cam, None, 60.0);
        let view = o.camera((640, 480), 60.0);
        view.validate().expect("a valid camera");
        // The frozen frustum's middle (cut at the scene's reach) is straight ahead.
        let mid = cam.position + cam.forward * 30.05;
        let to_mid = (mid - view.position).normalize();
        assert!(to_mid.dot(view.forward) > 0.999);
        // The frozen eye and the far corners of the cut frustum lie in the observer's frustum.
        for p in std::iter::once(cam.position).chain(cam.corners_at(60.0)) {
            let v = view.view_from_world().transform_point3(p);
            let d = -v.z;
            assert!(d > view.near && d < view.far, "{p}");
            let t = view.tan_half_fov_y();
            assert!(
                v.x.abs() < d * t * view.aspect,
                "{p} left or right of the view"
            );
            assert!(v.y.abs() < d * t, "{p} above or below the view");
        }
        o.apply(
            &RigInput {
                drag: (200.0, 0.0),
                ..Default::default()
            },
            60.0,
        );
        assert!(o.camera((640, 480), 60.0).position.distance(view.position) > 1.0);
        assert_eq!(o.frozen_camera((640, 480)).position, cam.position);
    }
}
