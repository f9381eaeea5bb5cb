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

use serde::Deserialize;
use std::collections::BTreeMap;
use std::path::Path;

/// The WAM-V's calibration file, embedded.
pub const WAMV_TOML: &str = include_str!("../../../data/calib/wamv.toml");

/// Why a calibration file was refused.
#[derive(Debug, thiserror::Error)]
pub enum CalibError {
    /// Not readable.
    #[error("cannot read {path}: {source}")]
    Io {
        /// The file.
        path: String,
        /// The cause.
        source: std::io::Error,
    },
    /// Not valid TOML, or a key of the wrong type or unknown.
    #[error("calibration: {0}")]
    Parse(String),
    /// A value out of range; the message names the field.
    #[error("calibration: {0}")]
    Invalid(String),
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
    /// Element positions (body frame, m; z negative below the waterline), in channel order.
    pub elements_m: Vec<[f64; 3]>,
}

impl HydrophoneArrayCalib {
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

impl Calibration {
    /// The WAM-V's calibration (`data/calib/wamv.toml`, embedded).
    pub fn wamv() -> Result<Self, CalibError> {
        Self::from_toml_str(WAMV_TOML)
    }

    /// Parses and validates a calibration.
    pub fn from_toml_str(text: &str) -> Result<Self, CalibError> {
        let c: Calibration = toml::from_str(text).map_err(|e| CalibError::Parse(e.to_string()))?;
        c.validate()?;
        Ok(c)
    }

    /// Reads, parses and validates a calibration file.
    pub fn from_file(path: &Path) -> Result<Self, CalibError> {
        let text = std::fs::read_to_string(path)
            .map_err(|source| CalibError::Io { path: path.display().to_string(), source })?;
        Self::from_toml_str(&text)
    }

    /// Checks every value.
    pub fn validate(&self) -> Result<(), CalibError> {
        for (name, c) in &self.cameras {
            c.validate(&format!("cameras.{name}")).map_err(CalibError::Invalid)?;
        }
        for (name, l) in &self.lidars {
            l.mount.validate(&format!("lidars.{name}.mount")).map_err(CalibError::Invalid)?;
        }
        for (name, h) in &self.hydrophones {
            let field = format!("hydrophones.{name}.elements_m");
            if h.elements_m.len() < 2 || h.elements_m.len() > 16 {
                return Err(CalibError::Invalid(format!("{field}: {} elements (2..=16)", h.elements_m.len())));
            }
            for (i, e) in h.elements_m.iter().enumerate() {
                if e.iter().any(|v| !v.is_finite() || v.abs() > 20.0) {
                    return Err(CalibError::Invalid(format!("{field}[{i}]: {e:?} is not within 20 m of the hull")));
                }
                for (j, f) in h.elements_m.iter().enumerate().take(i) {
                    let d = ((e[0] - f[0]).powi(2) + (e[1] - f[1]).powi(2) + (e[2] - f[2]).powi(2)).sqrt();
                    if d < 1e-4 {
                        return Err(CalibError::Invalid(format!("{field}[{i}]: at the place of element {j}")));
                    }
                }
            }
        }
        Ok(())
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
    }

    #[test]
    fn bad_files_are_refused_by_field() {
        let bad = WAMV_TOML.replace("fx = ", "fx = -");
        assert!(Calibration::from_toml_str(&bad).unwrap_err().to_string().contains("cameras.front.fx"));
        let unknown = format!("{WAMV_TOML}\n[lidars.top.extra]\nx = 1\n");
        assert!(Calibration::from_toml_str(&unknown).is_err());
        assert!(matches!(Calibration::wamv().unwrap().camera("rear"), Err(CalibError::Missing { .. })));
    }
}
