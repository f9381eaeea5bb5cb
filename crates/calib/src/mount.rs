//! Where a sensor sits on the body.

use crate::rotation::{Iso3, Rot3};
use robotx_config::Range;
use serde::Deserialize;

/// A sensor's pose on the body frame (x forward, y port, z up from the waterline at the hull
/// centre): metres and degrees, as people write them. Attitude as in [`crate::rotation`]:
/// positive pitch tips the sensor's x axis down. Offsets are in [`Self::OFFSET_M`], angles in
/// [`Self::ANGLE_DEG`]; a key left out is 0.
#[derive(Clone, Copy, Debug, Default, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MountCalib {
    /// Forward, m.
    #[serde(default)]
    pub x_m: f64,
    /// To port, m.
    #[serde(default)]
    pub y_m: f64,
    /// Up from the waterline, m.
    #[serde(default)]
    pub z_m: f64,
    /// Roll, degrees.
    #[serde(default)]
    pub roll_deg: f64,
    /// Pitch, degrees (positive: nose down).
    #[serde(default)]
    pub pitch_deg: f64,
    /// Yaw, degrees (positive: to port).
    #[serde(default)]
    pub yaw_deg: f64,
}

impl MountCalib {
    /// The sensor frame in the body frame.
    pub fn body_from_sensor(&self) -> Iso3 {
        Iso3 {
            rotation: Rot3::from_rpy(
                self.roll_deg.to_radians(),
                self.pitch_deg.to_radians(),
                self.yaw_deg.to_radians(),
            ),
            translation: [self.x_m, self.y_m, self.z_m],
        }
    }

    /// As the message type (SI, f32).
    pub fn to_msg(&self) -> robotx_msgs::Mount {
        robotx_msgs::Mount {
            x: self.x_m as f32,
            y: self.y_m as f32,
            z: self.z_m as f32,
            roll: self.roll_deg.to_radians() as f32,
            pitch: self.pitch_deg.to_radians() as f32,
            yaw: self.yaw_deg.to_radians() as f32,
        }
    }

    /// Each offset from the hull centre, m: a sensor is on the boat.
    pub const OFFSET_M: Range = Range::within(20.0);
    /// Each angle, degrees: within a turn.
    pub const ANGLE_DEG: Range = Range::within(360.0);

    /// Checks the numbers against [`Self::OFFSET_M`] and [`Self::ANGLE_DEG`]; `field` prefixes
    /// the names in the error.
    pub fn validate(&self, field: &str) -> Result<(), String> {
        for (name, v, r) in [
            ("x_m", self.x_m, Self::OFFSET_M),
            ("y_m", self.y_m, Self::OFFSET_M),
            ("z_m", self.z_m, Self::OFFSET_M),
            ("roll_deg", self.roll_deg, Self::ANGLE_DEG),
            ("pitch_deg", self.pitch_deg, Self::ANGLE_DEG),
            ("yaw_deg", self.yaw_deg, Self::ANGLE_DEG),
        ] {
            if !r.contains(v) {
                return Err(format!("{field}.{name}: {v} is outside {r}"));
            }
        }
        Ok(())
    }
}
