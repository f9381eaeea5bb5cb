//! Step 5: the world (local ENU) frame, eq. 2 `f = T_l^w mu`, and the course boundary.
//!
//! `T_l^w` is the sensor mount, then the vehicle's roll and pitch (both already applied by
//! [`crate::cull`], which leaves points in the level frame), then yaw and position:
//! `f = (x, y) + Rz(yaw) (mu_x, mu_y)`, with `z` unchanged (height above the water). The
//! vehicle moves during a 0.1 s sweep, so the pose is taken at the cluster's own mean firing
//! time, extrapolated from the navigation state with its velocity and yaw rate.

use crate::math::Point3;
use robotx_msgs::{NavState, Stamp};

/// The vehicle's pose and motion at a time.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct VehiclePose {
    /// The time this pose refers to.
    pub stamp: Stamp,
    /// East, m.
    pub x: f64,
    /// North, m.
    pub y: f64,
    /// ENU yaw, rad.
    pub yaw: f64,
    /// Roll, rad (right-handed about the bow: positive lifts port).
    pub roll: f64,
    /// Pitch, rad (positive: nose down).
    pub pitch: f64,
    /// Velocity east, north, m/s.
    pub velocity: [f64; 2],
    /// Yaw rate, rad/s.
    pub yaw_rate: f64,
}

impl VehiclePose {
    /// From the fused navigation state (which carries no roll or pitch: level).
    pub fn from_nav(nav: &NavState) -> Self {
        Self::from_nav_pose(robotx_nav::NavPose::from_state(nav))
    }

    /// From perception's navigation pose (level).
    pub fn from_nav_pose(p: robotx_nav::NavPose) -> Self {
        Self {
            stamp: p.stamp,
            x: p.x,
            y: p.y,
            yaw: p.yaw,
            velocity: p.velocity,
            yaw_rate: p.yaw_rate,
            ..Default::default()
        }
    }

    /// The pose at `t`, extrapolated at constant velocity and yaw rate (roll, pitch held).
    pub fn at(&self, t: Stamp) -> Self {
        let nav = robotx_nav::NavPose {
            stamp: self.stamp,
            x: self.x,
            y: self.y,
            yaw: self.yaw,
            velocity: self.velocity,
            yaw_rate: self.yaw_rate,
        };
        Self { roll: self.roll, pitch: self.pitch, ..Self::from_nav_pose(nav.at(t)) }
    }

    /// Eq. 2 for a level-frame point: ENU (east, north), m.
    pub fn to_world(&self, p: Point3) -> [f64; 2] {
        let (s, c) = self.yaw.sin_cos();
        let (px, py) = (p[0] as f64, p[1] as f64);
        [self.x + c * px - s * py, self.y + s * px + c * py]
    }

    /// The ENU axis-aligned extent of a level-frame box of size `d` (x, y, z), m.
    pub fn extent_to_world(&self, d: [f32; 3]) -> [f32; 3] {
        let (s, c) = self.yaw.sin_cos();
        let (s, c) = (s.abs() as f32, c.abs() as f32);
        [c * d[0] + s * d[1], s * d[0] + c * d[1], d[2]]
    }
}

/// True when `p` is inside the polygon `poly` (even-odd rule; either orientation; an empty
/// polygon contains everything, so "no boundary" rejects nothing).
pub fn inside_polygon(poly: &[[f64; 2]], p: [f64; 2]) -> bool {
    if poly.is_empty() {
        return true;
    }
    let mut inside = false;
    let mut j = poly.len() - 1;
    for i in 0..poly.len() {
        let (a, b) = (poly[i], poly[j]);
        // The edge crosses the horizontal line through p, to the right of p.
        if (a[1] > p[1]) != (b[1] > p[1]) && p[0] < a[0] + (p[1] - a[1]) * (b[0] - a[0]) / (b[1] - a[1]) {
            inside = !inside;
        }
        j = i;
    }
    inside
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::FRAC_PI_2;

    #[test]
    fn points_in_and_out_of_a_concave_polygon() {
        // An L: the notch at the top right is outside.
        let l = [[0.0, 0.0], [10.0, 0.0], [10.0, 5.0], [5.0, 5.0], [5.0, 10.0], [0.0, 10.0]];
        assert!(inside_polygon(&l, [2.0, 2.0]));
        assert!(inside_polygon(&l, [2.0, 8.0]));
        assert!(inside_polygon(&l, [8.0, 2.0]));
        assert!(!inside_polygon(&l, [8.0, 8.0]));
        assert!(!inside_polygon(&l, [-1.0, 2.0]));
        assert!(!inside_polygon(&l, [2.0, 11.0]));
        // Clockwise the same.
        let mut cw = l;
        cw.reverse();
        assert!(inside_polygon(&cw, [2.0, 8.0]) && !inside_polygon(&cw, [8.0, 8.0]));
        assert!(inside_polygon(&[], [1e9, 1e9]));
    }

    #[test]
    fn eq2_turns_and_moves_and_extrapolates() {
        let pose = VehiclePose { x: 100.0, y: -50.0, yaw: FRAC_PI_2, velocity: [2.0, 0.0], ..Default::default() };
        // Facing north: 10 m ahead and 1 m to port is (99, -40).
        let w = pose.to_world([10.0, 1.0, 0.5]);
        assert!((w[0] - 99.0).abs() < 1e-9 && (w[1] + 40.0).abs() < 1e-9, "{w:?}");
        let later = pose.at(Stamp(500_000_000));
        assert!((later.x - 101.0).abs() < 1e-12 && later.y == -50.0);
        let e = pose.extent_to_world([2.0, 1.0, 0.5]);
        assert!((e[0] - 1.0).abs() < 1e-6 && (e[1] - 2.0).abs() < 1e-6 && e[2] == 0.5);
    }
}
