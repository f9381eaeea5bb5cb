//! The sensor models' parameters (`data/sensors/robotx.toml`, embedded): rates, noise, clutter,
//! the sea's motion. Where each sensor sits is calibration, not this file: `data/calib`.
//! Every section and key is optional (defaults are the RobotX/VRX values); unknown keys are
//! refused.

use crate::sensors::camera::CameraParams;
use crate::sensors::gnss::GnssParams;
use crate::sensors::hydrophone::HydrophoneParams;
use crate::sensors::lidar::LidarParams;
use crate::sensors::motion::SeaMotion;
use serde::Deserialize;
use std::path::Path;

/// The embedded sensor file.
pub const SENSORS_TOML: &str = include_str!("../../../../data/sensors/robotx.toml");

/// Why a sensor file was refused.
#[derive(Debug, thiserror::Error)]
pub enum SensorConfigError {
    /// Not readable.
    #[error("cannot read sensor file {path}: {source}")]
    Io {
        /// The file.
        path: String,
        /// The cause.
        source: std::io::Error,
    },
    /// Not valid TOML or an unknown key.
    #[error("sensor file does not parse: {0}")]
    Parse(String),
    /// A value out of range (the message names the field).
    #[error("sensor file: {0}")]
    Invalid(String),
}

/// Which sensors run.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct Enabled {
    /// The lidar.
    pub lidar: bool,
    /// The camera.
    pub camera: bool,
    /// The GPS compass.
    pub gnss: bool,
    /// The hydrophones.
    pub hydrophones: bool,
}

impl Default for Enabled {
    fn default() -> Self {
        Self { lidar: true, camera: true, gnss: true, hydrophones: true }
    }
}

/// Every sensor model's parameters.
#[derive(Clone, Debug, Default, PartialEq, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct SensorConfig {
    /// Which sensors run.
    pub enabled: Enabled,
    /// The sea's rocking of the boat.
    pub motion: SeaMotion,
    /// The lidar.
    pub lidar: LidarParams,
    /// The camera.
    pub camera: CameraParams,
    /// The GPS compass.
    pub gnss: GnssParams,
    /// The hydrophone array and its front end.
    pub hydrophones: HydrophoneParams,
}

impl SensorConfig {
    /// The embedded defaults (`data/sensors/robotx.toml`).
    pub fn robotx() -> Result<Self, SensorConfigError> {
        Self::from_toml_str(SENSORS_TOML)
    }

    /// Parses and validates.
    pub fn from_toml_str(text: &str) -> Result<Self, SensorConfigError> {
        let c: SensorConfig = toml::from_str(text).map_err(|e| SensorConfigError::Parse(e.to_string()))?;
        c.validate()?;
        Ok(c)
    }

    /// Reads, parses and validates a file.
    pub fn from_file(path: &Path) -> Result<Self, SensorConfigError> {
        let text = std::fs::read_to_string(path)
            .map_err(|source| SensorConfigError::Io { path: path.display().to_string(), source })?;
        Self::from_toml_str(&text)
    }

    /// Checks every value.
    pub fn validate(&self) -> Result<(), SensorConfigError> {
        self.motion.validate("motion").map_err(SensorConfigError::Invalid)?;
        self.lidar.validate("lidar").map_err(SensorConfigError::Invalid)?;
        self.camera.validate("camera").map_err(SensorConfigError::Invalid)?;
        self.gnss.validate("gnss").map_err(SensorConfigError::Invalid)?;
        self.hydrophones.validate("hydrophones").map_err(SensorConfigError::Invalid)?;
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn embedded_file_is_valid_and_partial_files_take_defaults() {
        let c = SensorConfig::robotx().unwrap();
        assert_eq!(c.lidar.columns, 1875);
        let p = SensorConfig::from_toml_str("[lidar]\nrate_hz = 20.0\n").unwrap();
        assert_eq!((p.lidar.rate_hz, p.lidar.beams, p.gnss.rate_hz), (20.0, 16, 20.0));
        let e = SensorConfig::from_toml_str("[lidar]\nrate_hz = 0.0\n").unwrap_err().to_string();
        assert!(e.contains("lidar.rate_hz"), "{e}");
        assert!(SensorConfig::from_toml_str("[lidar]\nrate = 10.0\n").is_err());
    }
}
