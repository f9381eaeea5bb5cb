//! Navigation: GPS fixes, heading, and the fused navigation state.

use crate::geo::{GeoOrigin, Pose2};
use crate::time::Stamp;
use iceoryx2_bb_derive_macros::ZeroCopySend;
use iceoryx2_bb_elementary_traits::zero_copy_send::ZeroCopySend;
use schemars::JsonSchema;
use serde::{Deserialize, Serialize};

/// GPS fix quality, as in the GGA sentence's quality field.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, ZeroCopySend, Serialize, Deserialize, JsonSchema)]
#[repr(C)]
pub enum FixQuality {
    /// No fix: position fields are meaningless.
    #[default]
    NoFix,
    /// Autonomous GPS.
    Gps,
    /// Differential (SBAS/DGPS).
    Dgps,
    /// RTK fixed.
    RtkFixed,
    /// RTK float.
    RtkFloat,
    /// Dead reckoning / estimated.
    Estimated,
    /// Simulated receiver.
    Simulated,
}

/// A GPS position fix. Published by the GPS driver and the simulator on `nav/fix`. The last
/// three fields read as 0/false from recordings made before they existed.
#[derive(Clone, Copy, Debug, Default, PartialEq, ZeroCopySend, Serialize, Deserialize, JsonSchema)]
#[repr(C)]
pub struct GpsFix {
    /// Time of the fix (receiver time mapped to the runtime clock), ns.
    pub stamp: Stamp,
    /// Latitude, degrees north (WGS84).
    pub lat_deg: f64,
    /// Longitude, degrees east (WGS84).
    pub lon_deg: f64,
    /// Height above the ellipsoid, m.
    pub alt_m: f64,
    /// Fix quality.
    pub quality: FixQuality,
    /// Satellites used.
    pub satellites: u8,
    /// Horizontal dilution of precision (dimensionless; 0 when unknown).
    pub hdop: f32,
    /// Horizontal 1-sigma position error, m (0 when unknown).
    pub sigma_h_m: f32,
    /// True when the speed and course below are valid.
    pub velocity_valid: bool,
    /// Speed over ground, m/s.
    pub sog_mps: f32,
    /// Course over ground as ENU yaw, rad.
    pub cog_rad: f32,
    /// From the fix's UTC time of position to the receipt of its sentence's last byte, on the
    /// driver's clock, s (0 when unknown). Says how old the position already was on arrival.
    #[serde(default)]
    pub receive_latency_s: f32,
    /// The receiver repeated a fix time it had already sent, or the fix time was older than the
    /// driver's threshold when it arrived: the position is not new information.
    #[serde(default)]
    pub stale: bool,
    /// The position moved farther since the previous fix than the reported (or plausible)
    /// speed allows, plus a margin: a multipath jump or a receiver reset.
    #[serde(default)]
    pub jump: bool,
}

/// A heading measurement (dual-antenna GPS compass, magnetic compass, or IMU), on `nav/heading`.
/// The last two fields read as 0/false from recordings made before they existed.
#[derive(Clone, Copy, Debug, Default, PartialEq, ZeroCopySend, Serialize, Deserialize, JsonSchema)]
#[repr(C)]
pub struct Heading {
    /// Time of measurement, ns.
    pub stamp: Stamp,
    /// ENU yaw (from East, counter-clockwise), rad, true (not magnetic).
    pub yaw: f64,
    /// Yaw rate, rad/s, counter-clockwise positive (0 with `rate_valid` false when unknown).
    pub yaw_rate: f32,
    /// True when `yaw_rate` was measured.
    pub rate_valid: bool,
    /// 1-sigma heading error, rad.
    pub sigma: f32,
    /// From the measurement's time to the receipt of its sentence's last byte, s (0 when
    /// unknown: NMEA heading sentences carry no time).
    #[serde(default)]
    pub receive_latency_s: f32,
    /// Not a new measurement: repeated, or extrapolated by the compass from an old one.
    #[serde(default)]
    pub stale: bool,
}

/// The vehicle's fused navigation state in the local ENU frame, on `nav/state`.
#[derive(Clone, Copy, Debug, Default, PartialEq, ZeroCopySend, Serialize, Deserialize, JsonSchema)]
#[repr(C)]
pub struct NavState {
    /// Time the state refers to, ns.
    pub stamp: Stamp,
    /// Geodetic origin of the ENU frame.
    pub origin: GeoOrigin,
    /// Pose of the body frame (origin at the hull centre, x forward, y port) in ENU.
    pub pose: Pose2,
    /// Velocity east, m/s.
    pub vx: f64,
    /// Velocity north, m/s.
    pub vy: f64,
    /// Yaw rate, rad/s.
    pub yaw_rate: f64,
    /// True once both position and heading have been received and are fresh.
    pub valid: bool,
    /// Age of the newest position measurement at `stamp`, s.
    pub position_age_s: f32,
}

impl NavState {
    /// Speed over ground, m/s.
    pub fn speed(&self) -> f64 {
        self.vx.hypot(self.vy)
    }

    /// Surge and sway (body-frame velocity), m/s.
    pub fn body_velocity(&self) -> (f64, f64) {
        let (s, c) = self.pose.yaw.sin_cos();
        (c * self.vx + s * self.vy, -s * self.vx + c * self.vy)
    }
}
