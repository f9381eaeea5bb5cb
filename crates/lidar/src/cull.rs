//! Step 1: cull the points that cannot be objects on the water.
//!
//! Eq. 1: `P_c = { p_i | r_min < r_i < r_max, phi_min < phi_i < phi_max, I_min < I_i }`, with
//! range and azimuth in the sensor frame, then a height gate `z_min <= z <= z_max` in the level
//! frame (sensor mount and the vehicle's roll and pitch applied), because the water's returns
//! are weak *and* at z ~ 0, and the height gate also holds when a wet surface returns strongly.
//! The gate widens by `r tan(tilt_margin)` at horizontal range `r`: an unknown tilt of the boat
//! moves far returns by metres (2 degrees at 50 m: 1.7 m), which culled far buoys whole.

use crate::config::LidarConfig;
use crate::grid::Bounds;
use crate::math::{LevelPoint, Transform};
use robotx_msgs::LidarPoint;

/// The culling thresholds, in the units the per-point test uses.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CullParams {
    /// Squared `r_min`, m^2.
    pub range_min_sq: f32,
    /// Squared `r_max`, m^2.
    pub range_max_sq: f32,
    /// `phi_min`, rad.
    pub azimuth_min: f32,
    /// `phi_max`, rad.
    pub azimuth_max: f32,
    /// True for the whole turn (no azimuth test).
    pub full_turn: bool,
    /// `I_min`.
    pub intensity_min: f32,
    /// Lowest level-frame z kept, m.
    pub z_min: f32,
    /// Highest level-frame z kept, m.
    pub z_max: f32,
    /// `tan` of the tilt margin: the gate widens by this times the horizontal range.
    pub tilt: f32,
}

impl CullParams {
    /// From the configuration.
    pub fn new(c: &LidarConfig) -> Self {
        Self {
            range_min_sq: c.range_min_m * c.range_min_m,
            range_max_sq: c.range_max_m * c.range_max_m,
            azimuth_min: c.azimuth_min_deg.to_radians(),
            azimuth_max: c.azimuth_max_deg.to_radians(),
            full_turn: c.azimuth_max_deg - c.azimuth_min_deg >= 360.0,
            intensity_min: c.intensity_min,
            z_min: c.z_min_m,
            z_max: c.z_max_m,
            tilt: c.tilt_margin_deg.to_radians().tan(),
        }
    }

    /// True when `phi` (rad, in (-pi, pi]) is inside the sector; a sector with
    /// `phi_min > phi_max` wraps through pi.
    #[inline]
    pub fn in_sector(&self, phi: f32) -> bool {
        if self.full_turn {
            true
        } else if self.azimuth_min <= self.azimuth_max {
            self.azimuth_min < phi && phi < self.azimuth_max
        } else {
            phi > self.azimuth_min || phi < self.azimuth_max
        }
    }
}

/// Appends to `out` the points of `scan` that pass eq. 1 and the height gate, in the level
/// frame (`level_from_sensor`). Non-finite points are dropped. Returns how many were kept.
pub fn cull(scan: &[LidarPoint], p: &CullParams, level_from_sensor: &Transform, out: &mut Vec<LevelPoint>) -> usize {
    let before = out.len();
    out.resize(before + scan.len(), LevelPoint::default());
    let mut bounds = Bounds::EMPTY;
    let n = cull_into(scan, p, level_from_sensor, &mut out[before..], &mut bounds);
    out.truncate(before + n);
    n
}

/// [`cull`] into the front of `out` (at least `scan.len()` long; the rest is scratch, so a
/// caller keeps one buffer at full size and nothing is cleared per scan). Every point is
/// written and the count advanced only for the kept ones: no branch on the data, which is
/// water or not at random. `bounds` grows to hold the kept points.
pub fn cull_into(
    scan: &[LidarPoint],
    p: &CullParams,
    level_from_sensor: &Transform,
    out: &mut [LevelPoint],
    bounds: &mut Bounds,
) -> usize {
    let mut n = 0;
    for q in scan {
        let r2 = q.x * q.x + q.y * q.y + q.z * q.z;
        // Written so that NaN fails every comparison and is dropped.
        let mut keep = r2 > p.range_min_sq && r2 < p.range_max_sq && q.intensity > p.intensity_min;
        if !p.full_turn {
            keep &= p.in_sector(q.y.atan2(q.x));
        }
        let l = level_from_sensor.apply([q.x, q.y, q.z]);
        let slack = p.tilt * (q.x * q.x + q.y * q.y).sqrt();
        keep &= l[2] >= p.z_min - slack && l[2] <= p.z_max + slack && l[0].is_finite() && l[1].is_finite();
        let Some(slot) = out.get_mut(n) else { break };
        *slot = LevelPoint { p: l, intensity: q.intensity, time: q.time };
        bounds.include(l, keep);
        n += usize::from(keep);
    }
    n
}

#[cfg(test)]
mod tests {
    use super::*;
    use robotx_msgs::Mount;

    fn pt(x: f32, y: f32, z: f32, intensity: f32) -> LidarPoint {
        LidarPoint { x, y, z, intensity, ..Default::default() }
    }

    #[test]
    fn weak_returns_at_the_water_go_and_a_buoy_stays() {
        // Attitude known (no tilt margin): the gate is exactly z_min..z_max.
        let c = LidarConfig { tilt_margin_deg: 0.0, ..Default::default() };
        let mount = Mount { z: 1.8, ..Default::default() };
        let t = Transform::level_from_sensor(&mount, 0.0, 0.0);
        let scan = [
            pt(10.0, 0.0, -1.8, 5.0),   // water, weak, z = 0
            pt(12.0, 3.0, -1.78, 11.9), // water, weak
            pt(20.0, 0.0, -1.79, 80.0), // strong but at the water: the height gate
            pt(20.0, 1.0, -1.0, 90.0),  // buoy, 0.8 m up
            pt(1.0, 0.0, -1.0, 90.0),   // the boat itself (range)
            pt(150.0, 0.0, 0.0, 90.0),  // too far
            pt(20.0, 0.0, 5.0, 90.0),   // 6.8 m up: too high
            pt(f32::NAN, 0.0, 0.0, 90.0),
        ];
        let mut out = Vec::new();
        assert_eq!(cull(&scan, &CullParams::new(&c), &t, &mut out), 1);
        assert!((out[0].p[2] - 0.8).abs() < 1e-6 && out[0].p[0] == 20.0);
    }

    #[test]
    fn roll_moves_the_water_off_zero_unless_it_is_applied() {
        // The boat rolled 3 deg: a water point 20 m to starboard is, in the sensor frame, where
        // a point 1 m up would be on a level boat. With the roll applied it is at z = 0 again.
        let c = LidarConfig { intensity_min: 0.0, tilt_margin_deg: 0.0, ..Default::default() };
        let roll = 3f64.to_radians();
        let body_from_level = robotx_calib::Rot3::from_rpy(roll, 0.0, 0.0).transpose();
        let w = body_from_level.apply([0.0, -20.0, 0.0]);
        let scan = [pt(w[0] as f32, w[1] as f32, w[2] as f32, 50.0)];
        let mut out = Vec::new();
        assert_eq!(cull(&scan, &CullParams::new(&c), &Transform::IDENTITY, &mut out), 1);
        out.clear();
        let t = Transform::level_from_sensor(&Mount::default(), roll, 0.0);
        assert_eq!(cull(&scan, &CullParams::new(&c), &t, &mut out), 0);
    }

    #[test]
    fn the_tilt_margin_keeps_a_far_buoy_on_a_pitching_boat_and_intensity_still_culls_the_water() {
        // The bow pitched down 2 degrees, unknown to the node: a buoy's return 0.3 m up at 50 m
        // reads 1.45 m lower, below z = 0; a weak water return at 30 m reads 1.05 m low.
        let mount = Mount { z: 1.8, ..Default::default() };
        let t = Transform::level_from_sensor(&mount, 0.0, 0.0);
        let down = 2f32.to_radians().tan();
        let scan = [pt(50.0, 0.0, 0.3 - 1.8 - 50.0 * down, 60.0), pt(30.0, 0.0, -1.8 - 30.0 * down, 6.0)];
        let mut out = Vec::new();
        let strict = LidarConfig { tilt_margin_deg: 0.0, ..Default::default() };
        assert_eq!(cull(&scan, &CullParams::new(&strict), &t, &mut out), 0, "without the margin the buoy goes");
        assert_eq!(cull(&scan, &CullParams::new(&LidarConfig::default()), &t, &mut out), 1);
        assert_eq!(out[0].p[0], 50.0, "the buoy stays, the weak water return does not");
    }

    #[test]
    fn the_sector_may_wrap_behind_the_sensor() {
        let c = LidarConfig { azimuth_min_deg: -60.0, azimuth_max_deg: 60.0, ..Default::default() };
        let p = CullParams::new(&c);
        assert!(p.in_sector(0.5) && !p.in_sector(1.2) && !p.in_sector(-3.0));
        let c = LidarConfig { azimuth_min_deg: 150.0, azimuth_max_deg: -150.0, ..Default::default() };
        let p = CullParams::new(&c);
        assert!(p.in_sector(3.1) && p.in_sector(-3.1) && !p.in_sector(0.0));
    }
}
