//! The turn model: where the boat is when it has turned onto each course.
//!
//! A boat at heading `psi` and speed `u` that turns onto course `theta` at the rate `omega`
//! sweeps `D = wrap(theta - psi)` in `|D| / omega` seconds along an arc of radius
//! `R = u / omega`, and ends, relative to where it started, at
//!
//! `p(D) = sign(D) R (sin(psi + D) - sin psi, cos psi - cos(psi + D))`.
//!
//! The table holds, per course, that end point, the arc's midpoint `p(D / 2)`, the time and
//! length of the turn. It depends on the boat, not on any obstacle: it is built once a tick
//! and shared by every avoidance behavior.

use crate::domain::Domain;
use robotx_msgs::wrap_pi;

/// The turn model's parameters.
#[derive(Clone, Copy, Debug, PartialEq, serde::Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct TurnParams {
    /// Yaw rate of a hard turn, rad/s.
    pub rate: f64,
}

impl Default for TurnParams {
    /// 0.25 rad/s (14 deg/s): what the WAM-V's differential thrust gives against its yaw
    /// damping in the simulator.
    fn default() -> Self {
        Self { rate: 0.25 }
    }
}

/// Per course: the turn's end and midpoint relative to the boat (m), its time (s) and
/// length (m), and the course's unit vector.
#[derive(Clone, Debug, Default)]
pub struct TurnTable {
    /// End of the turn, relative to the boat, m.
    pub end: Vec<[f32; 2]>,
    /// Middle of the arc, relative to the boat, m.
    pub mid: Vec<[f32; 2]>,
    /// Time of the turn, s.
    pub time: Vec<f32>,
    /// Length of the arc, m.
    pub length: Vec<f32>,
    /// `(cos theta, sin theta)` of each course.
    pub dir: Vec<[f32; 2]>,
}

impl TurnTable {
    /// A table for `domain` (allocates; [`TurnTable::update`] then never does).
    pub fn new(domain: &Domain) -> Self {
        let n = domain.courses;
        let dir = (0..n).map(|i| domain.course(i).sin_cos()).map(|(s, c)| [c as f32, s as f32]).collect();
        Self { end: vec![[0.0; 2]; n], mid: vec![[0.0; 2]; n], time: vec![0.0; n], length: vec![0.0; n], dir }
    }

    /// The table for a boat at heading `yaw` moving at `speed` (negative counts as 0).
    pub fn update(&mut self, domain: &Domain, yaw: f64, speed: f64, p: &TurnParams) {
        let omega = p.rate.max(1e-3);
        let u = if speed.is_finite() { speed.max(0.0) } else { 0.0 };
        let r = u / omega;
        let (s0, c0) = yaw.sin_cos();
        let at = |d: f64| {
            let (s, c) = (yaw + d).sin_cos();
            let k = d.signum() * r;
            [(k * (s - s0)) as f32, (k * (c0 - c)) as f32]
        };
        for i in 0..domain.courses.min(self.end.len()) {
            let d = wrap_pi(domain.course(i) - yaw);
            self.end[i] = at(d);
            self.mid[i] = at(0.5 * d);
            self.time[i] = (d.abs() / omega) as f32;
            self.length[i] = (u * d.abs() / omega) as f32;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_quarter_turn_ends_a_radius_ahead_and_aside() {
        let d = Domain::default();
        let mut t = TurnTable::new(&d);
        // Heading north at 1 m/s, 0.25 rad/s: R = 4 m. A turn to the west (left) ends 4 m
        // north and 4 m west; to the east, 4 m north and 4 m east.
        t.update(&d, std::f64::consts::FRAC_PI_2, 1.0, &TurnParams::default());
        let (w, e) = (t.end[180], t.end[0]);
        assert!((w[0] + 4.0).abs() < 1e-4 && (w[1] - 4.0).abs() < 1e-4, "{w:?}");
        assert!((e[0] - 4.0).abs() < 1e-4 && (e[1] - 4.0).abs() < 1e-4, "{e:?}");
        assert!((t.time[180] - std::f32::consts::TAU).abs() < 1e-3);
        assert!((t.length[0] - std::f32::consts::TAU).abs() < 1e-3);
        // No turn: nowhere to go; stopped: turning in place.
        assert_eq!(t.end[90], [0.0, 0.0]);
        t.update(&d, 0.0, 0.0, &TurnParams::default());
        assert!(t.end.iter().all(|p| p[0].abs() < 1e-6 && p[1].abs() < 1e-6));
    }
}
