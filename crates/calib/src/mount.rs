//! Where a sensor sits on the body.

use crate::rotation::{Iso3, Rot3};
use serde::Deserialize;

/// A sensor's pose on the body frame (x forward, y port, z up from the waterline at the hull
/// centre): metres and degrees, as people write them. Attitude as in [`crate::rotation`]:
/// positive pitch tips the sensor's x axis down.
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

    /// Checks the numbers: a sensor within 20 m of the hull centre, angles within a turn.
    pub fn validate(&self, field: &str) -> Result<(), String> {
        for (name, v, lim) in [
            ("x_m", self.x_m, 20.0),
            ("y_m", self.y_m, 20.0),
            ("z_m", self.z_m, 20.0),
            ("roll_deg", self.roll_deg, 360.0),
            ("pitch_deg", self.pitch_deg, 360.0),
            ("yaw_deg", self.yaw_deg, 360.0),
        ] {
            if !(v.is_finite() && v.abs() <= lim) {
                return Err(format!("{field}.{name}: {v} is outside +-{lim}"));
            }
        }
        Ok(())
    }
}
