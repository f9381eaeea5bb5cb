//! Frames: the local ENU plane, its geodetic origin, and angle conventions.
//!
//! Every position in the stack is in a local East-North-Up frame in metres, anchored at a
//! [`GeoOrigin`]. Yaw is measured in that plane from East, counter-clockwise positive, in
//! radians wrapped to (-pi, pi]. A compass heading (degrees clockwise from North) converts with
//! [`yaw_from_compass_deg`].

use iceoryx2_bb_derive_macros::ZeroCopySend;
use iceoryx2_bb_elementary_traits::zero_copy_send::ZeroCopySend;
use schemars::JsonSchema;
use serde::{Deserialize, Serialize};

/// WGS84 semi-major axis, m.
const WGS84_A: f64 = 6_378_137.0;
/// WGS84 first eccentricity squared.
const WGS84_E2: f64 = 6.694_379_990_141_33e-3;

/// The geodetic point where the local ENU frame has its origin.
#[derive(Clone, Copy, Debug, Default, PartialEq, ZeroCopySend, Serialize, Deserialize, JsonSchema)]
#[repr(C)]
pub struct GeoOrigin {
    /// Latitude, degrees north.
    pub lat_deg: f64,
    /// Longitude, degrees east.
    pub lon_deg: f64,
    /// Height above the WGS84 ellipsoid, m.
    pub alt_m: f64,
}

impl GeoOrigin {
    /// Radii of curvature at the origin: (meridian M, prime vertical N), m.
    ///
    /// M = a(1-e^2)/(1-e^2 sin^2 phi)^(3/2), N = a/sqrt(1-e^2 sin^2 phi).
    fn radii(&self) -> (f64, f64) {
        let s = self.lat_deg.to_radians().sin();
        let w = 1.0 - WGS84_E2 * s * s;
        (WGS84_A * (1.0 - WGS84_E2) / (w * w.sqrt()), WGS84_A / w.sqrt())
    }

    /// Geodetic to local (east, north), m: the tangent-plane approximation, good to a
    /// centimetre over the few kilometres of a course.
    pub fn to_enu(&self, lat_deg: f64, lon_deg: f64) -> (f64, f64) {
        let (m, n) = self.radii();
        let east = (lon_deg - self.lon_deg).to_radians() * n * self.lat_deg.to_radians().cos();
        let north = (lat_deg - self.lat_deg).to_radians() * m;
        (east, north)
    }

    /// Local (east, north), m, to geodetic (lat, lon), degrees: the inverse of [`Self::to_enu`].
    pub fn to_geodetic(&self, east: f64, north: f64) -> (f64, f64) {
        let (m, n) = self.radii();
        let lat = self.lat_deg + (north / m).to_degrees();
        let lon = self.lon_deg + (east / (n * self.lat_deg.to_radians().cos())).to_degrees();
        (lat, lon)
    }
}

/// A planar pose in the local ENU frame.
#[derive(Clone, Copy, Debug, Default, PartialEq, ZeroCopySend, Serialize, Deserialize, JsonSchema)]
#[repr(C)]
pub struct Pose2 {
    /// East, m.
    pub x: f64,
    /// North, m.
    pub y: f64,
    /// Yaw from East, counter-clockwise, rad.
    pub yaw: f64,
}

/// A point in the local ENU plane, m.
#[derive(Clone, Copy, Debug, Default, PartialEq, ZeroCopySend, Serialize, Deserialize, JsonSchema)]
#[repr(C)]
pub struct Point2 {
    /// East, m.
    pub x: f64,
    /// North, m.
    pub y: f64,
}

/// Wraps an angle to (-pi, pi].
pub fn wrap_pi(a: f64) -> f64 {
    let t = core::f64::consts::TAU;
    let r = a.rem_euclid(t);
    if r > core::f64::consts::PI { r - t } else { r }
}

/// Compass heading (degrees clockwise from North) to ENU yaw (radians from East, CCW).
pub fn yaw_from_compass_deg(heading_deg: f64) -> f64 {
    wrap_pi((90.0 - heading_deg).to_radians())
}

/// ENU yaw (radians from East, CCW) to compass heading in [0, 360) degrees.
pub fn compass_deg_from_yaw(yaw: f64) -> f64 {
    (90.0 - yaw.to_degrees()).rem_euclid(360.0)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn enu_round_trip_and_scale() {
        // The VRX world origin (Sydney regatta centre).
        let o = GeoOrigin { lat_deg: -33.724223, lon_deg: 150.679736, alt_m: 0.0 };
        let (lat, lon) = o.to_geodetic(250.0, -120.0);
        let (e, n) = o.to_enu(lat, lon);
        assert!((e - 250.0).abs() < 1e-6 && (n + 120.0).abs() < 1e-6);
        // One arc-minute of latitude is about 1848 m at this latitude.
        let (_, n1) = o.to_enu(o.lat_deg + 1.0 / 60.0, o.lon_deg);
        assert!((n1 - 1848.0).abs() < 3.0, "{n1}");
    }

    #[test]
    fn compass_and_yaw_agree() {
        assert!((yaw_from_compass_deg(0.0) - core::f64::consts::FRAC_PI_2).abs() < 1e-12);
        assert!((yaw_from_compass_deg(90.0)).abs() < 1e-12);
        assert!((compass_deg_from_yaw(core::f64::consts::PI) - 270.0).abs() < 1e-9);
        assert!((wrap_pi(3.0 * core::f64::consts::PI) - core::f64::consts::PI).abs() < 1e-12);
    }
}
