//! A rigid body's pose in the world: ENU position and roll, pitch, yaw. The simulator moves its
//! sensors with it and perception projects through it; one type, so both agree on the order of
//! the rotations.

use crate::rotation::{Iso3, Rot3};

/// ENU position (m; `z` up from the mean waterline) and attitude (rad): `R = Rz(yaw) Ry(pitch)
/// Rx(roll)`, positive pitch bow down.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Pose3 {
    /// East, m.
    pub x: f64,
    /// North, m.
    pub y: f64,
    /// Up (heave), m.
    pub z: f64,
    /// Roll, rad.
    pub roll: f64,
    /// Pitch, rad (positive: bow down).
    pub pitch: f64,
    /// Yaw, ENU, rad.
    pub yaw: f64,
}

impl Pose3 {
    /// The body frame in the world frame.
    pub fn world_from_body(&self) -> Iso3 {
        Iso3 { rotation: Rot3::from_rpy(self.roll, self.pitch, self.yaw), translation: [self.x, self.y, self.z] }
    }
}
