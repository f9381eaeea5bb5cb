//! The pinhole camera with Brown-Conrady distortion (OpenCV's model and conventions).
//!
//! Optical frame: x right, y down, z along the optical axis. A point `(X, Y, Z)` projects to
//! `x' = X/Z, y' = Y/Z`, `r^2 = x'^2 + y'^2`, then
//!
//! ```text
//! x'' = x' (1 + k1 r^2 + k2 r^4 + k3 r^6) + 2 p1 x' y' + p2 (r^2 + 2 x'^2)
//! y'' = y' (1 + k1 r^2 + k2 r^4 + k3 r^6) + p1 (r^2 + 2 y'^2) + 2 p2 x' y'
//! u = fx x'' + cx,   v = fy y'' + cy
//! ```
//!
//! Pixel `(0, 0)` is the centre of the top-left pixel, as in OpenCV.

use crate::mount::MountCalib;
use crate::rotation::{Iso3, Rot3};
use robotx_config::Range;
use serde::Deserialize;

/// Sensor frame (x forward, y left, z up) to optical frame (x right, y down, z forward).
const OPTICAL_FROM_SENSOR: Rot3 = Rot3([[0.0, -1.0, 0.0], [0.0, 0.0, -1.0], [1.0, 0.0, 0.0]]);

/// One camera: intrinsics, distortion and where it sits on the body.
#[derive(Clone, Debug, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CameraCalib {
    /// Image width, px (range [`Self::SIZE_PX`]).
    pub width: u32,
    /// Image height, px (range [`Self::SIZE_PX`]).
    pub height: u32,
    /// Focal length along x, px (range [`Self::FOCAL_PX`]).
    pub fx: f64,
    /// Focal length along y, px (range [`Self::FOCAL_PX`]).
    pub fy: f64,
    /// Principal point x, px.
    pub cx: f64,
    /// Principal point y, px.
    pub cy: f64,
    /// `[k1, k2, p1, p2, k3]`, finite, the radial part monotonic out past the image corners.
    #[serde(default)]
    pub distortion: [f64; 5],
    /// Mounting on the body (the sensor frame: x along the optical axis, y left, z up).
    pub mount: MountCalib,
}

impl CameraCalib {
    /// Range of the image's width and height, px.
    pub const SIZE_PX: Range = Range::new(1.0, 16384.0);
    /// Range of a focal length, px.
    pub const FOCAL_PX: Range = Range::above(1.0);

    /// An undistorted camera of `width x height` with horizontal field of view `hfov_rad`,
    /// square pixels and the principal point at the image centre.
    pub fn ideal(width: u32, height: u32, hfov_rad: f64, mount: MountCalib) -> Self {
        let f = 0.5 * width as f64 / (0.5 * hfov_rad).tan();
        Self {
            width,
            height,
            fx: f,
            fy: f,
            cx: 0.5 * (width as f64 - 1.0),
            cy: 0.5 * (height as f64 - 1.0),
            distortion: [0.0; 5],
            mount,
        }
    }

    /// Checks the numbers; `field` prefixes the names in the error.
    pub fn validate(&self, field: &str) -> Result<(), String> {
        for (name, v) in [("width", self.width), ("height", self.height)] {
            if !Self::SIZE_PX.contains(f64::from(v)) {
                return Err(format!("{field}.{name}: {v} is outside {}", Self::SIZE_PX));
            }
        }
        for (name, v) in [("fx", self.fx), ("fy", self.fy)] {
            if !Self::FOCAL_PX.contains(v) {
                return Err(format!("{field}.{name}: {v} must be a focal length in pixels, {}", Self::FOCAL_PX));
            }
        }
        for (name, v) in [("cx", self.cx), ("cy", self.cy)] {
            if !v.is_finite() {
                return Err(format!("{field}.{name}: {v} is not finite"));
            }
        }
        if self.distortion.iter().any(|d| !d.is_finite()) {
            return Err(format!("{field}.distortion: {:?} is not finite", self.distortion));
        }
        // The radial distortion must stay monotonic out to the image corners, or a pixel has two
        // rays and undistortion is ambiguous.
        let corner =
            [(0.0, 0.0), (self.width as f64, self.height as f64), (0.0, self.height as f64), (self.width as f64, 0.0)]
                .iter()
                .map(|&(u, v)| (((u - self.cx) / self.fx).powi(2) + ((v - self.cy) / self.fy).powi(2)).sqrt())
                .fold(0.0, f64::max);
        let [k1, k2, _, _, k3] = self.distortion;
        let mut prev = 0.0;
        for i in 1..=200 {
            let r = 1.3 * corner * i as f64 / 200.0;
            let r2 = r * r;
            let rd = r * (1.0 + k1 * r2 + k2 * r2 * r2 + k3 * r2 * r2 * r2);
            if rd <= prev {
                return Err(format!(
                    "{field}.distortion: {:?} folds over inside the image (radius {r:.3})",
                    self.distortion
                ));
            }
            prev = rd;
        }
        self.mount.validate(&format!("{field}.mount"))
    }

    /// The optical frame in the body frame.
    pub fn body_from_optical(&self) -> Iso3 {
        let body_from_sensor = self.mount.body_from_sensor();
        Iso3 { rotation: body_from_sensor.rotation.mul(&OPTICAL_FROM_SENSOR.transpose()), ..body_from_sensor }
    }

    /// Horizontal field of view (undistorted), rad.
    pub fn hfov_rad(&self) -> f64 {
        ((self.cx + 0.5) / self.fx).atan() + ((self.width as f64 - 0.5 - self.cx) / self.fx).atan()
    }

    /// Applies the distortion to normalised coordinates `(x', y')`.
    #[inline]
    pub fn distort(&self, x: f64, y: f64) -> (f64, f64) {
        let [k1, k2, p1, p2, k3] = self.distortion;
        let r2 = x * x + y * y;
        let radial = 1.0 + r2 * (k1 + r2 * (k2 + r2 * k3));
        (
            x * radial + 2.0 * p1 * x * y + p2 * (r2 + 2.0 * x * x),
            y * radial + p1 * (r2 + 2.0 * y * y) + 2.0 * p2 * x * y,
        )
    }

    /// Inverts [`Self::distort`] by fixed-point iteration (OpenCV's `undistortPoints`).
    pub fn undistort(&self, xd: f64, yd: f64) -> (f64, f64) {
        let [k1, k2, p1, p2, k3] = self.distortion;
        if self.distortion.iter().all(|&d| d == 0.0) {
            return (xd, yd);
        }
        let (mut x, mut y) = (xd, yd);
        for _ in 0..30 {
            let r2 = x * x + y * y;
            let radial = 1.0 + r2 * (k1 + r2 * (k2 + r2 * k3));
            let dx = 2.0 * p1 * x * y + p2 * (r2 + 2.0 * x * x);
            let dy = p1 * (r2 + 2.0 * y * y) + 2.0 * p2 * x * y;
            let (nx, ny) = ((xd - dx) / radial, (yd - dy) / radial);
            let done = (nx - x).abs() < 1e-14 && (ny - y).abs() < 1e-14;
            (x, y) = (nx, ny);
            if done {
                break;
            }
        }
        (x, y)
    }

    /// Pixel of a point in the optical frame, or `None` behind the camera. The pixel may lie
    /// outside the image.
    #[inline]
    pub fn project_optical(&self, p: [f64; 3]) -> Option<[f64; 2]> {
        if p[2] <= 1e-9 {
            return None;
        }
        let (x, y) = self.distort(p[0] / p[2], p[1] / p[2]);
        Some([self.fx * x + self.cx, self.fy * y + self.cy])
    }

    /// Pixel of a point in the body frame.
    pub fn project_body(&self, p: [f64; 3]) -> Option<[f64; 2]> {
        self.project_optical(self.body_from_optical().apply_inverse(p))
    }

    /// The ray through pixel `(u, v)` in the optical frame, scaled to `z = 1`.
    pub fn ray_optical(&self, u: f64, v: f64) -> [f64; 3] {
        let (x, y) = self.undistort((u - self.cx) / self.fx, (v - self.cy) / self.fy);
        [x, y, 1.0]
    }

    /// True when the pixel lies inside the image.
    pub fn contains(&self, px: [f64; 2]) -> bool {
        px[0] >= -0.5 && px[1] >= -0.5 && px[0] < self.width as f64 - 0.5 && px[1] < self.height as f64 - 0.5
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn cam() -> CameraCalib {
        let mut c = CameraCalib::ideal(1280, 720, 80f64.to_radians(), MountCalib::default());
        c.distortion = [-0.05, 0.01, 0.0005, -0.0003, 0.0];
        c
    }

    #[test]
    fn ideal_camera_has_the_asked_field_of_view() {
        let c = CameraCalib::ideal(1280, 720, 80f64.to_radians(), MountCalib::default());
        assert!((c.hfov_rad().to_degrees() - 80.0).abs() < 1e-9);
        assert!((c.fx - 762.7).abs() < 0.1);
    }

    #[test]
    fn undistort_inverts_distort_over_the_image() {
        let c = cam();
        for &(u, v) in &[(0.0, 0.0), (1279.0, 719.0), (640.0, 10.0), (100.0, 600.0)] {
            let r = c.ray_optical(u, v);
            let p = c.project_optical([r[0] * 7.0, r[1] * 7.0, 7.0]).unwrap();
            assert!((p[0] - u).abs() < 1e-6 && (p[1] - v).abs() < 1e-6, "{u},{v} -> {p:?}");
        }
    }

    #[test]
    fn a_point_ahead_projects_to_the_centre_and_left_is_left() {
        let c = CameraCalib::ideal(1280, 720, 80f64.to_radians(), MountCalib::default());
        let p = c.project_body([10.0, 0.0, 0.0]).unwrap();
        assert!((p[0] - c.cx).abs() < 1e-9 && (p[1] - c.cy).abs() < 1e-9);
        let left = c.project_body([10.0, 2.0, 0.0]).unwrap();
        assert!(left[0] < c.cx);
        let up = c.project_body([10.0, 0.0, 2.0]).unwrap();
        assert!(up[1] < c.cy);
        assert!(c.project_body([-10.0, 0.0, 0.0]).is_none());
    }

    #[test]
    fn pitched_down_camera_sees_the_horizon_above_the_centre() {
        let m = MountCalib { pitch_deg: 15.0, z_m: 1.5, ..Default::default() };
        let c = CameraCalib::ideal(1280, 720, 80f64.to_radians(), m);
        let far = c.project_body([1.0e6, 0.0, 0.0]).unwrap();
        let expected = c.cy - c.fy * 15f64.to_radians().tan();
        assert!((far[1] - expected).abs() < 0.1, "{far:?} vs {expected}");
    }

    #[test]
    fn folding_distortion_is_refused() {
        let mut c = cam();
        c.distortion = [-0.9, 0.0, 0.0, 0.0, 0.0];
        assert!(c.validate("cameras.front").unwrap_err().contains("folds"));
    }
}
