//! The camera model and the paper's eq. 3: a world point's pixel.
//!
//! `u ~ K D(T_c^w p)`: the point goes from the world (local ENU) into the body frame with the
//! vehicle's pose, into the optical frame with the calibrated mount, then through the lens
//! distortion `D` and the intrinsics `K` of `data/calib` (the file the simulator renders with,
//! so both sides agree by construction).

use robotx_calib::{CameraCalib, Iso3, Pose3};

/// A calibrated camera.
#[derive(Clone, Debug, PartialEq)]
pub struct CameraModel {
    calib: CameraCalib,
    body_from_optical: Iso3,
}

impl CameraModel {
    /// The camera of `calib`.
    pub fn new(calib: CameraCalib) -> Self {
        Self { body_from_optical: calib.body_from_optical(), calib }
    }

    /// The calibration.
    pub fn calib(&self) -> &CameraCalib {
        &self.calib
    }

    /// The optical frame in the world, for a vehicle at `pose`.
    pub fn world_from_optical(&self, pose: &Pose3) -> Iso3 {
        pose.world_from_body().compose(&self.body_from_optical)
    }

    /// Eq. 3: the pixel of world point `p` seen from `pose`, and its depth along the optical
    /// axis (m); `None` behind the camera. The pixel may lie outside the image.
    pub fn project(&self, world_from_optical: &Iso3, p: [f64; 3]) -> Option<([f64; 2], f64)> {
        let q = world_from_optical.apply_inverse(p);
        self.calib.project_optical(q).map(|px| (px, q[2]))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use robotx_calib::Calibration;

    #[test]
    fn a_point_ahead_on_the_axis_lands_at_the_principal_point_and_turns_with_yaw() {
        let cam = CameraModel::new(Calibration::wamv().unwrap().camera("front").unwrap().clone());
        let c = cam.calib().clone();
        // The camera looks along the body's x, pitched down 15 deg from 1.5 m up at x 0.75: a
        // point on its axis 20 m out.
        let pitch = 15f64.to_radians();
        let on_axis = [0.75 + 20.0 * pitch.cos(), 0.0, 1.5 - 20.0 * pitch.sin()];
        let pose = Pose3::default();
        let (px, depth) = cam.project(&cam.world_from_optical(&pose), on_axis).unwrap();
        assert!((px[0] - c.cx).abs() < 1e-6 && (px[1] - c.cy).abs() < 1e-6, "{px:?}");
        assert!((depth - 20.0).abs() < 1e-9);
        // The boat turned 90 deg to the north and moved: the same point relative to it.
        let pose = Pose3 { x: 10.0, y: -5.0, yaw: std::f64::consts::FRAC_PI_2, ..Default::default() };
        let p = [10.0, -5.0 + on_axis[0], on_axis[2]];
        let (px, _) = cam.project(&cam.world_from_optical(&pose), p).unwrap();
        assert!((px[0] - c.cx).abs() < 1e-6 && (px[1] - c.cy).abs() < 1e-6, "{px:?}");
        // Behind the camera: none.
        assert!(cam.project(&cam.world_from_optical(&pose), [10.0, -20.0, 1.0]).is_none());
    }
}
