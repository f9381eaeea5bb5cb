//! The sensor models' parameters (`data/sensors/robotx.toml`, embedded): rates, noise, clutter,
//! the sea's motion. Where each sensor sits is calibration, not this file: `data/calib`.
//! Loaded by [`robotx_config::Config`]: every section and key is optional (defaults are the
//! RobotX/VRX values), unknown keys are refused. Each sensor model checks its own ranges; a
//! refusal names the field and its line.

use crate::sensors::camera::CameraParams;
use crate::sensors::gnss::GnssParams;
use crate::sensors::hydrophone::HydrophoneParams;
use crate::sensors::lidar::LidarParams;
use crate::sensors::motion::SeaMotion;
use robotx_config::{Checks, Config};
use serde::Deserialize;

/// The embedded sensor file.
pub const SENSORS_TOML: &str = include_str!("../../../../data/sensors/robotx.toml");

/// Why a sensor file was refused.
pub type SensorConfigError = robotx_config::ConfigError;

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

impl Config for SensorConfig {
    const NAME: &'static str = "sensor config";

    /// Each model's own check, its message `field.path: reason`.
    fn check(&self, c: &mut Checks) {
        c.message(self.motion.validate("motion"));
        c.message(self.lidar.validate("lidar"));
        c.message(self.camera.validate("camera"));
        c.message(self.gnss.validate("gnss"));
        c.message(self.hydrophones.validate("hydrophones"));
    }
}

impl SensorConfig {
    /// The embedded defaults (`data/sensors/robotx.toml`).
    pub fn robotx() -> Result<Self, SensorConfigError> {
        Self::from_toml_named("data/sensors/robotx.toml", SENSORS_TOML)
    }

    /// Checks every value ([`Config::validate`], callable without the trait in scope).
    pub fn validate(&self) -> Result<(), SensorConfigError> {
        Config::validate(self)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn embedded_file_is_valid_and_partial_files_take_defaults() {
        let c = SensorConfig::robotx().unwrap();
        // The file holds the defaults, and the surface echo, which is an option (left out: none).
        let mut d = SensorConfig::default();
        assert!(d.hydrophones.multipath.is_none() && c.hydrophones.multipath.is_some());
        d.hydrophones.multipath = c.hydrophones.multipath;
        assert_eq!(c, d);
        assert_eq!(c.lidar.columns, 1875);
        let p = SensorConfig::from_toml_str("[lidar]\nrate_hz = 20.0\n").unwrap();
        assert_eq!((p.lidar.rate_hz, p.lidar.beams, p.gnss.rate_hz), (20.0, 16, 20.0));
    }

    #[test]
    fn bad_values_and_unknown_keys_are_refused_by_line_and_field() {
        for (text, line, field) in [
            ("[lidar]\nrate_hz = 0.0\n", 2, "lidar.rate_hz"),
            ("[lidar]\nbeams = 16\nrate = 10.0\n", 3, "lidar.rate"),
            ("[motion]\n\nroll_deg = 90.0\n", 3, "motion.roll_deg"),
            ("[enabled]\nradar = true\n", 2, "enabled.radar"),
        ] {
            robotx_config::refusal::<SensorConfig>(text, line, field).unwrap();
        }
    }
}
