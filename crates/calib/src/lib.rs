//! Sensor calibration of the vehicle, read from `data/calib/*.toml`: camera intrinsics and
//! distortion, where each sensor sits on the body, the hydrophone array's element positions.
//!
//! One file serves the simulator (which renders and ray-casts through it) and perception (which
//! back-projects through it), so a calibration error shows up in simulation the way it would on
//! the water. Frames and rotations: [`rotation`]. Camera model: [`camera`].

pub mod camera;
pub mod mount;
pub mod pose;
pub mod rotation;

pub use camera::CameraCalib;
pub use mount::MountCalib;
pub use pose::Pose3;
pub use rotation::{Iso3, Rot3};

use robotx_config::{Checks, Config, Range};
use serde::Deserialize;
use std::collections::BTreeMap;

pub use robotx_config::ConfigError;

/// The WAM-V's calibration file, embedded.
pub const WAMV_TOML: &str = include_str!("../../../data/calib/wamv.toml");

/// Why a calibration could not give a sensor (a refused file is a [`ConfigError`]).
#[derive(Debug, thiserror::Error)]
pub enum CalibError {
    /// The calibration file was refused.
    #[error(transparent)]
    File(#[from] ConfigError),
    /// A sensor asked for by name is not in the file.
    #[error("calibration has no {kind} `{name}`")]
    Missing {
        /// `camera`, `lidar` or `hydrophone array`.
        kind: &'static str,
        /// The name asked for.
        name: String,
    },
}

/// Which lidar a [`LidarCalib`] describes.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum LidarKind {
    /// Velodyne VLP-16.
    Vlp16,
    /// Velodyne VLP-32C.
    Vlp32c,
    /// Velodyne HDL-32E.
    Hdl32e,
}

/// A lidar: model and mount.
#[derive(Clone, Debug, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LidarCalib {
    /// Sensor model.
    pub model: LidarKind,
    /// Mounting on the body.
    pub mount: MountCalib,
}

/// A hydrophone array: element positions in the body frame.
#[derive(Clone, Debug, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct HydrophoneArrayCalib {
    /// Element positions (body frame, m, each coordinate in [`MountCalib::OFFSET_M`]; z
    /// negative below the waterline), in channel order, [`Self::ELEMENTS`] of them, no two at
    /// one place.
    pub elements_m: Vec<[f64; 3]>,
}

impl HydrophoneArrayCalib {
    /// How many elements.
    pub const ELEMENTS: Range = Range::new(2.0, 16.0);

    /// The centroid of the elements, body frame, m.
    pub fn centre_m(&self) -> [f64; 3] {
        let n = self.elements_m.len().max(1) as f64;
        let mut c = [0.0; 3];
        for e in &self.elements_m {
            for k in 0..3 {
                c[k] += e[k] / n;
            }
        }
        c
    }
}

/// A vehicle's calibration: every camera, lidar and hydrophone array by name.
#[derive(Clone, Debug, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Calibration {
    /// Cameras by name (the name is `CameraFrameMeta::camera`).
    #[serde(default)]
    pub cameras: BTreeMap<String, CameraCalib>,
    /// Lidars by name (the name is `LidarScanMeta::frame_id`).
    #[serde(default)]
    pub lidars: BTreeMap<String, LidarCalib>,
    /// Hydrophone arrays by name.
    #[serde(default)]
    pub hydrophones: BTreeMap<String, HydrophoneArrayCalib>,
}

impl Config for Calibration {
    const NAME: &'static str = "calibration";

    fn check(&self, c: &mut Checks) {
        for (name, cam) in &self.cameras {
            c.message(cam.validate(&format!("cameras.{name}")));
        }
        for (name, l) in &self.lidars {
            c.message(l.mount.validate(&format!("lidars.{name}.mount")));
        }
        for (name, h) in &self.hydrophones {
            let field = format!("hydrophones.{name}.elements_m");
            c.range(&field, h.elements_m.len(), HydrophoneArrayCalib::ELEMENTS);
            for (i, e) in h.elements_m.iter().enumerate() {
                for (k, &v) in e.iter().enumerate() {
                    c.range(&format!("{field}[{i}][{k}]"), v, MountCalib::OFFSET_M);
                }
                for (j, f) in h.elements_m.iter().enumerate().take(i) {
                    let d = ((e[0] - f[0]).powi(2) + (e[1] - f[1]).powi(2) + (e[2] - f[2]).powi(2)).sqrt();
                    if d < 1e-4 {
                        c.refuse(&format!("{field}[{i}]"), format!("at the place of element {j}"));
                    }
                }
            }
        }
    }
}

impl Calibration {
    /// The WAM-V's calibration (`data/calib/wamv.toml`, embedded).
    pub fn wamv() -> Result<Self, ConfigError> {
        Self::from_toml_named("data/calib/wamv.toml", WAMV_TOML)
    }

    /// The camera `name`.
    pub fn camera(&self, name: &str) -> Result<&CameraCalib, CalibError> {
        self.cameras.get(name).ok_or_else(|| CalibError::Missing { kind: "camera", name: name.into() })
    }

    /// The lidar `name`.
    pub fn lidar(&self, name: &str) -> Result<&LidarCalib, CalibError> {
        self.lidars.get(name).ok_or_else(|| CalibError::Missing { kind: "lidar", name: name.into() })
    }

    /// The hydrophone array `name`.
    pub fn hydrophone_array(&self, name: &str) -> Result<&HydrophoneArrayCalib, CalibError> {
        self.hydrophones.get(name).ok_or_else(|| CalibError::Missing { kind: "hydrophone array", name: name.into() })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_embedded_calibration_is_valid_and_complete() {
        let c = Calibration::wamv().unwrap();
        let cam = c.camera("front").unwrap();
        assert_eq!((cam.width, cam.height), (1280, 720));
        assert!((cam.hfov_rad().to_degrees() - 80.0).abs() < 0.5);
        assert_eq!(c.lidar("top").unwrap().model, LidarKind::Vlp16);
        assert_eq!(c.hydrophone_array("t_array").unwrap().elements_m.len(), 4);
        assert!(matches!(c.camera("rear"), Err(CalibError::Missing { .. })));
    }

    #[test]
    fn bad_files_are_refused_by_line_and_field() {
        let line = |s: &str| robotx_config::line_of(WAMV_TOML, WAMV_TOML.find(s).unwrap());
        // (replace, with, the field refused, its line's offset from the replaced text's)
        for (from, to, field, below) in [
            ("fx = ", "fx = -", "cameras.front.fx", 0),
            ("fy = 762.72", "fy = 762.72\nfz = 1.0", "cameras.front.fz", 1),
            ("z_m = 1.8 }", "z_m = 21.8 }", "lidars.top.mount.z_m", 0),
            ("z_m = 1.8 }", "zm = 1.8 }", "lidars.top.mount.zm", 0),
            ("[0.019, 0.0, -0.6]", "[0.019, 0.0, -30.6]", "hydrophones.t_array.elements_m[3][2]", 0),
            ("[0.019, 0.0, -0.6]", "[0.0, 0.0, -0.6]", "hydrophones.t_array.elements_m[3]", 0),
        ] {
            let text = WAMV_TOML.replacen(from, to, 1);
            robotx_config::refusal::<Calibration>(&text, line(from) + below, field).unwrap();
        }
    }
}
