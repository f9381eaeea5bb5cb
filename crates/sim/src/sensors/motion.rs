//! The body's 3D pose for the sensors: the 2D physics gives x, y and yaw; waves add roll, pitch
//! and heave. A lidar 1.8 m up on a level boat has blind range bands for small buoys between its
//! beams (2 degrees apart); the boat's rocking sweeps the beams across them, so the simulator
//! must rock the boat as the water does.
//!
//! Motion is a sum of sinusoids per axis (a narrow-band sea, periods near the boat's natural
//! roll and pitch), phases seeded: `roll(t) = sum_i a_i sin(2 pi t / T_i + phi_i)`.

use crate::sensors::noise::FastRng;
use serde::Deserialize;

/// The body's pose in 3D: ENU position (z the heave of the waterline origin) and attitude.
pub type BodyPose3 = robotx_calib::Pose3;

/// The body's pose and rates at one instant: enough to move it through a sensor's sweep.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct BodyState {
    /// Pose.
    pub pose: BodyPose3,
    /// Velocity over ground, ENU, m/s.
    pub velocity: [f64; 2],
    /// Yaw rate, rad/s.
    pub yaw_rate: f64,
    /// Roll, pitch and heave rates, rad/s, rad/s, m/s.
    pub attitude_rate: [f64; 3],
}

impl BodyState {
    /// The pose `dt` seconds later at constant rates (a sweep of 0.1 s).
    pub fn advanced(&self, dt: f64) -> BodyPose3 {
        let p = &self.pose;
        BodyPose3 {
            x: p.x + self.velocity[0] * dt,
            y: p.y + self.velocity[1] * dt,
            z: p.z + self.attitude_rate[2] * dt,
            roll: p.roll + self.attitude_rate[0] * dt,
            pitch: p.pitch + self.attitude_rate[1] * dt,
            yaw: p.yaw + self.yaw_rate * dt,
        }
    }
}

/// Parameters of the wave-driven motion.
#[derive(Clone, Copy, Debug, PartialEq, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct SeaMotion {
    /// Peak roll, degrees (sum of the components' amplitudes).
    pub roll_deg: f64,
    /// Peak pitch, degrees.
    pub pitch_deg: f64,
    /// Peak heave, m.
    pub heave_m: f64,
    /// Roll period, s.
    pub roll_period_s: f64,
    /// Pitch period, s.
    pub pitch_period_s: f64,
}

impl SeaMotion {
    /// Flat water: no motion.
    pub const FLAT: SeaMotion =
        SeaMotion { roll_deg: 0.0, pitch_deg: 0.0, heave_m: 0.0, roll_period_s: 3.0, pitch_period_s: 2.5 };
    /// A light chop on a sheltered course (assumed: a 16 ft catamaran rocking 1-2 degrees).
    pub const LIGHT_CHOP: SeaMotion =
        SeaMotion { roll_deg: 2.0, pitch_deg: 1.5, heave_m: 0.04, roll_period_s: 3.0, pitch_period_s: 2.5 };

    /// Checks the numbers; `field` names them in the error.
    pub fn validate(&self, field: &str) -> Result<(), String> {
        for (name, v, lim) in
            [("roll_deg", self.roll_deg, 30.0), ("pitch_deg", self.pitch_deg, 30.0), ("heave_m", self.heave_m, 2.0)]
        {
            if !(v.is_finite() && (0.0..=lim).contains(&v)) {
                return Err(format!("{field}.{name}: {v} is outside 0..={lim}"));
            }
        }
        for (name, v) in [("roll_period_s", self.roll_period_s), ("pitch_period_s", self.pitch_period_s)] {
            if !(v.is_finite() && (0.5..=60.0).contains(&v)) {
                return Err(format!("{field}.{name}: {v} is outside 0.5..=60 s"));
            }
        }
        Ok(())
    }
}

impl Default for SeaMotion {
    fn default() -> Self {
        Self::LIGHT_CHOP
    }
}

/// Three sinusoids per axis.
const COMPONENTS: usize = 3;

/// Seeded wave-driven roll, pitch and heave.
#[derive(Clone, Debug)]
pub struct WaveMotion {
    /// Per axis (roll, pitch, heave), per component: amplitude, angular frequency, phase.
    axes: [[(f64, f64, f64); COMPONENTS]; 3],
}

impl WaveMotion {
    /// Motion of `params` with phases and period spread drawn from `seed`.
    pub fn new(params: &SeaMotion, seed: u64) -> Self {
        let mut rng = FastRng::stream(seed, 0x5EA);
        let mut axis = |peak: f64, period: f64| {
            let mut a = [(0.0, 0.0, 0.0); COMPONENTS];
            // Amplitudes 0.5, 0.3, 0.2 of the peak; periods spread +-20 % about the nominal.
            for (c, w) in a.iter_mut().zip([0.5, 0.3, 0.2]) {
                let t = period * rng.range(0.8, 1.2);
                *c = (peak * w, std::f64::consts::TAU / t, rng.range(0.0, std::f64::consts::TAU));
            }
            a
        };
        let axes = [
            axis(params.roll_deg.to_radians(), params.roll_period_s),
            axis(params.pitch_deg.to_radians(), params.pitch_period_s),
            axis(params.heave_m, 0.5 * (params.roll_period_s + params.pitch_period_s)),
        ];
        Self { axes }
    }

    /// (roll, pitch, heave) at `t_s` and their rates.
    pub fn at(&self, t_s: f64) -> ([f64; 3], [f64; 3]) {
        let (mut v, mut r) = ([0.0; 3], [0.0; 3]);
        for (k, axis) in self.axes.iter().enumerate() {
            for &(a, w, phi) in axis {
                let (s, c) = (w * t_s + phi).sin_cos();
                v[k] += a * s;
                r[k] += a * w * c;
            }
        }
        (v, r)
    }

    /// The body's 3D state from its planar truth at `t_s`.
    pub fn body_state(&self, t_s: f64, x: f64, y: f64, yaw: f64, velocity: [f64; 2], yaw_rate: f64) -> BodyState {
        let ([roll, pitch, heave], rates) = self.at(t_s);
        BodyState { pose: BodyPose3 { x, y, z: heave, roll, pitch, yaw }, velocity, yaw_rate, attitude_rate: rates }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn motion_stays_within_its_peak_and_sweeps_both_ways() {
        let m = WaveMotion::new(&SeaMotion::LIGHT_CHOP, 3);
        let (mut lo, mut hi) = (f64::MAX, f64::MIN);
        for i in 0..6000 {
            let ([roll, pitch, heave], _) = m.at(i as f64 * 0.01);
            assert!(roll.abs() <= 2.0f64.to_radians() + 1e-12 && pitch.abs() <= 1.5f64.to_radians() + 1e-12);
            assert!(heave.abs() <= 0.04 + 1e-12);
            lo = lo.min(pitch);
            hi = hi.max(pitch);
        }
        assert!(lo < -0.5f64.to_radians() && hi > 0.5f64.to_radians());
    }

    #[test]
    fn rates_are_the_derivative() {
        let m = WaveMotion::new(&SeaMotion::LIGHT_CHOP, 9);
        let (a, r) = m.at(1.0);
        let (b, _) = m.at(1.0 + 1e-6);
        for k in 0..3 {
            assert!(((b[k] - a[k]) / 1e-6 - r[k]).abs() < 1e-5);
        }
    }

    #[test]
    fn flat_water_is_still() {
        let m = WaveMotion::new(&SeaMotion::FLAT, 1);
        assert_eq!(m.at(12.3).0, [0.0; 3]);
    }
}
