//! Step 5: the world (local ENU) frame, eq. 2 `f = T_l^w mu`, and the course boundary.
//!
//! `T_l^w` is the sensor mount, then the vehicle's roll and pitch ([`LEVEL`]: the navigation
//! pose has none; both applied by [`crate::cull`], which leaves points in the level frame), then
//! yaw and position:
//! `f = (x, y) + Rz(yaw) (mu_x, mu_y)`, with `z` unchanged (height above the water). The
//! vehicle moves during a 0.1 s sweep, so the pose is taken at the cluster's own mean firing
//! time, extrapolated from the navigation state with its velocity and yaw rate.

use crate::math::Point3;
use robotx_msgs::{Pose2, polygon_contains};
use robotx_nav::NavPose;

/// Roll and pitch the level frame is taken at, rad: the navigation pose carries neither (see
/// [`robotx_nav`]), so a scan is levelled by its mount alone.
pub const LEVEL: (f64, f64) = (0.0, 0.0);

/// Eq. 2 for a level-frame point with the vehicle at `pose`: ENU (east, north), m.
#[inline]
pub fn to_world(pose: &NavPose, p: Point3) -> [f64; 2] {
    Pose2 { x: pose.x, y: pose.y, yaw: pose.yaw }.to_world([p[0] as f64, p[1] as f64])
}

/// The ENU axis-aligned extent of a level-frame box of size `d` (x, y, z), m, turned by `yaw`:
/// `|cos| d.x + |sin| d.y` along east, `|sin| d.x + |cos| d.y` along north.
pub fn extent_to_world(yaw: f64, d: [f32; 3]) -> [f32; 3] {
    let (s, c) = yaw.sin_cos();
    let (s, c) = (s.abs() as f32, c.abs() as f32);
    [c * d[0] + s * d[1], s * d[0] + c * d[1], d[2]]
}

/// True when `p` is inside the course boundary `poly` ([`polygon_contains`]: even-odd, either
/// orientation); no boundary (an empty polygon) rejects nothing.
pub fn inside_boundary(poly: &[[f64; 2]], p: [f64; 2]) -> bool {
    poly.is_empty() || polygon_contains(poly, p)
}

#[cfg(test)]
mod tests {
    use super::*;
    use robotx_msgs::Stamp;
    use std::f64::consts::FRAC_PI_2;

    #[test]
    fn the_boundary_holds_its_inside_and_no_boundary_rejects_nothing() {
        // An L: the notch at the top right is outside (the even-odd rule is msgs' geometry's).
        let l = [[0.0, 0.0], [10.0, 0.0], [10.0, 5.0], [5.0, 5.0], [5.0, 10.0], [0.0, 10.0]];
        assert!(inside_boundary(&l, [2.0, 8.0]) && !inside_boundary(&l, [8.0, 8.0]));
        assert!(inside_boundary(&[], [1e9, 1e9]));
    }

    #[test]
    fn eq2_turns_and_moves_and_extrapolates() {
        let pose = NavPose { x: 100.0, y: -50.0, yaw: FRAC_PI_2, velocity: [2.0, 0.0], ..Default::default() };
        // Facing north: 10 m ahead and 1 m to port is (99, -40).
        let w = to_world(&pose, [10.0, 1.0, 0.5]);
        assert!((w[0] - 99.0).abs() < 1e-9 && (w[1] + 40.0).abs() < 1e-9, "{w:?}");
        let later = pose.at(Stamp(500_000_000));
        assert!((later.x - 101.0).abs() < 1e-12 && later.y == -50.0);
        let e = extent_to_world(pose.yaw, [2.0, 1.0, 0.5]);
        assert!((e[0] - 1.0).abs() < 1e-6 && (e[1] - 2.0).abs() < 1e-6 && e[2] == 0.5);
    }
}
