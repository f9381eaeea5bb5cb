//! The inner loop: PID on heading and speed, and the differential-thrust mixer.
//!
//! - **Heading**: the error `e = wrap(psi_d - psi)` gives a yaw moment
//!   `N = kp e + ki int(e) - kd r`, the derivative on the measured yaw rate `r` (no kick when
//!   the desired heading jumps).
//! - **Speed**: the error in speed along the heading gives a surge force
//!   `X = X_ff(v_d) + kp e + ki int(e)`, with the feed-forward the hull's steady drag
//!   `X_ff(v) = x_u v + x_uu v |v|`.
//! - **Anti-windup**: each integral is clamped to `i_limit` of output, and stops growing while
//!   the output saturates in the error's direction.
//! - **Mixer**: the thrusters sit `arm_m` either side of the centre line, so left and right
//!   forces `F_l = X/2 - N/(2a)`, `F_r = X/2 + N/(2a)`. Each thruster gives `forward_n` at
//!   command +1 and `reverse_n` at -1 (linear between, as the simulator's curve). The mixer
//!   keeps the difference (the yaw) and moves the common part into the feasible range: yaw
//!   has priority, so a turn is never lost to speed; but the common part is never raised to
//!   make room for a turn (the asymmetric thrusters would push a turning boat on). Opposed thrust of equal force turns the
//!   boat in place (the paper's fig. 13).

use robotx_msgs::wrap_pi;

/// A PID's gains and limits.
#[derive(Clone, Copy, Debug, PartialEq, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PidGains {
    /// Proportional gain.
    pub kp: f64,
    /// Integral gain, per second.
    pub ki: f64,
    /// Derivative gain (on the measurement's rate).
    pub kd: f64,
    /// Largest magnitude of the integral term, in output units.
    pub i_limit: f64,
    /// Largest magnitude of the output.
    pub out_limit: f64,
}

/// A PID with clamped, conditional integration.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Pid {
    /// Gains.
    pub gains: PidGains,
    integral: f64,
}

impl Pid {
    /// A PID at rest.
    pub fn new(gains: PidGains) -> Self {
        Self { gains, integral: 0.0 }
    }

    /// Forgets the integral.
    pub fn reset(&mut self) {
        self.integral = 0.0;
    }

    /// The integral term now.
    pub fn integral(&self) -> f64 {
        self.integral
    }

    /// One step: error `e`, measured rate `rate` (for the derivative), feed-forward `ff`, over
    /// `dt` s. Non-finite inputs count as 0.
    pub fn step(&mut self, e: f64, rate: f64, ff: f64, dt: f64) -> f64 {
        let g = self.gains;
        let f = |x: f64| if x.is_finite() { x } else { 0.0 };
        let (e, rate, ff, dt) = (f(e), f(rate), f(ff), f(dt).clamp(0.0, 1.0));
        let unsat = ff + g.kp * e + self.integral - g.kd * rate;
        // Integrate unless the output is already saturated in the direction the error pushes.
        let saturated = (unsat >= g.out_limit && e > 0.0) || (unsat <= -g.out_limit && e < 0.0);
        if !saturated {
            self.integral = (self.integral + g.ki * e * dt).clamp(-g.i_limit, g.i_limit);
        }
        (ff + g.kp * e + self.integral - g.kd * rate).clamp(-g.out_limit, g.out_limit)
    }
}

/// The thrusters and hull the inner loop drives.
#[derive(Clone, Copy, Debug, PartialEq, serde::Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct Plant {
    /// Each thruster's force at command +1, N.
    pub forward_n: f64,
    /// Each thruster's force magnitude at command -1, N.
    pub reverse_n: f64,
    /// Lateral distance of each thruster from the centre line, m.
    pub arm_m: f64,
    /// Linear surge drag, N per m/s (feed-forward).
    pub x_u: f64,
    /// Quadratic surge drag, N per (m/s)^2 (feed-forward).
    pub x_uu: f64,
}

impl Default for Plant {
    /// The WAM-V of `data/vehicles/wamv.toml`.
    fn default() -> Self {
        Self { forward_n: 250.0, reverse_n: 100.0, arm_m: 1.027, x_u: 100.0, x_uu: 150.0 }
    }
}

impl Plant {
    /// Steady-state surge force at speed `v`, N.
    pub fn drag(&self, v: f64) -> f64 {
        self.x_u * v + self.x_uu * v * v.abs()
    }

    /// The command giving force `f` (clamped to the thruster's range).
    pub fn command(&self, f: f64) -> f32 {
        let c = if f >= 0.0 { f / self.forward_n } else { f / self.reverse_n };
        if c.is_finite() { c.clamp(-1.0, 1.0) as f32 } else { 0.0 }
    }

    /// Left and right commands for surge force `x` (N) and yaw moment `n` (N m, positive
    /// counter-clockwise: the right thruster pushes harder), yaw first.
    pub fn mix(&self, x: f64, n: f64) -> (f32, f32) {
        let (lo, hi) = (-self.reverse_n, self.forward_n);
        let (x, n) = (if x.is_finite() { x } else { 0.0 }, if n.is_finite() { n } else { 0.0 });
        // The difference F_r - F_l, at most the range of one thruster.
        let mut diff = (n / self.arm_m.max(1e-3)).clamp(-(hi - lo), hi - lo);
        // The common part C = (F_l + F_r) / 2 must keep both in [lo, hi]. Above the middle of
        // the range, C gives way to the turn (yaw first); below it, moving C up would push the
        // boat on while it means to turn slowly or in place, so the turn takes what C leaves.
        let (want, middle) = ((0.5 * x).clamp(lo, hi), 0.5 * (lo + hi));
        if want < middle {
            let room = 2.0 * (want - lo).min(hi - want);
            diff = diff.clamp(-room, room);
        }
        let (c_lo, c_hi) = (lo + 0.5 * diff.abs(), hi - 0.5 * diff.abs());
        let c = want.clamp(c_lo, c_hi);
        (self.command(c - 0.5 * diff), self.command(c + 0.5 * diff))
    }
}

/// Controller parameters.
#[derive(Clone, Copy, Debug, PartialEq, serde::Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct ControlParams {
    /// Heading loop: rad in, N m out.
    pub heading: PidGains,
    /// Speed loop: m/s in, N out.
    pub speed: PidGains,
    /// The plant.
    pub plant: Plant,
}

impl Default for ControlParams {
    /// Tuned on the simulator's WAM-V: the yaw is damping-bound (800 N m s), so `kp` 400
    /// closes the heading loop in about 2 s, and the speed loop rides on the drag feed-forward.
    fn default() -> Self {
        Self {
            heading: PidGains { kp: 800.0, ki: 10.0, kd: 200.0, i_limit: 40.0, out_limit: 500.0 },
            speed: PidGains { kp: 300.0, ki: 60.0, kd: 0.0, i_limit: 100.0, out_limit: 600.0 },
            plant: Plant::default(),
        }
    }
}

/// Heading and speed loops and the mixer.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Controller {
    /// Parameters.
    pub params: ControlParams,
    heading: Pid,
    speed: Pid,
}

impl Controller {
    /// A controller at rest.
    pub fn new(params: ControlParams) -> Self {
        Self { params, heading: Pid::new(params.heading), speed: Pid::new(params.speed) }
    }

    /// Forgets both integrals (after a stop or a mode change).
    pub fn reset(&mut self) {
        self.heading.reset();
        self.speed.reset();
    }

    /// Thrust commands to reach heading `psi_d` and speed `v_d` from yaw `psi`, yaw rate `r`
    /// and speed along the heading `v`, `dt` s after the last call.
    pub fn track(&mut self, psi_d: f64, v_d: f64, psi: f64, r: f64, v: f64, dt: f64) -> (f32, f32) {
        let n = self.heading.step(wrap_pi(psi_d - psi), r, 0.0, dt);
        let ff = self.params.plant.drag(v_d);
        let x = self.speed.step(v_d - v, 0.0, ff, dt);
        self.params.plant.mix(x, n)
    }

    /// Holding heading `psi_d` with a surge force `x` (N) chosen by the caller (the docking
    /// hold's position loop), `dt` s after the last call.
    pub fn hold(&mut self, psi_d: f64, x: f64, psi: f64, r: f64, dt: f64) -> (f32, f32) {
        self.speed.reset();
        let n = self.heading.step(wrap_pi(psi_d - psi), r, 0.0, dt);
        self.params.plant.mix(x, n)
    }

    /// Turning in place (observation mode, fig. 13): opposed thrust of equal force towards
    /// `psi_d` while the error exceeds `tolerance`, none within it. Returns the commands and
    /// whether the heading is held.
    pub fn turn_in_place(&mut self, psi_d: f64, tolerance: f64, psi: f64, r: f64, dt: f64) -> ((f32, f32), bool) {
        let e = wrap_pi(psi_d - psi);
        self.speed.reset();
        if e.abs() <= tolerance {
            self.heading.reset();
            return (self.params.plant.mix(0.0, 0.0), true);
        }
        // At most the moment both thrusters give at equal force: the weaker (reverse) one's.
        let p = self.params.plant;
        let most = 2.0 * p.arm_m * p.forward_n.min(p.reverse_n);
        let n = self.heading.step(e, r, 0.0, dt).clamp(-most, most);
        (p.mix(0.0, n), false)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_mixer_keeps_yaw_first_and_turns_in_place_with_equal_force() {
        let p = Plant::default();
        // Straight: both the same.
        let (l, r) = p.mix(200.0, 0.0);
        assert_eq!(l, r);
        assert!((l - 0.4).abs() < 1e-6);
        // Full ahead and a turn: the turn survives, the speed gives way.
        let (l, r) = p.mix(1000.0, 100.0);
        assert!(r == 1.0 && l < 1.0, "{l} {r}");
        let diff = r as f64 * 250.0 - l as f64 * 250.0;
        assert!((diff - 100.0 / 1.027).abs() < 1e-3, "{diff}");
        // In place: equal and opposite forces, -100 N and +100 N.
        let (l, r) = p.mix(0.0, 2.0 * 1.027 * 100.0);
        assert!((l + 1.0).abs() < 1e-6 && (r - 0.4).abs() < 1e-6, "{l} {r}");
        // More than that: still in place, not a push forward from the stronger direction.
        assert_eq!(p.mix(0.0, 1e6), (-1.0, 0.4));
        assert_eq!(p.mix(f64::NAN, f64::INFINITY), p.mix(0.0, 0.0));
    }

    #[test]
    fn the_integral_stops_growing_while_saturated() {
        let mut pid = Pid::new(PidGains { kp: 1.0, ki: 1.0, kd: 0.0, i_limit: 10.0, out_limit: 2.0 });
        for _ in 0..100 {
            assert_eq!(pid.step(5.0, 0.0, 0.0, 0.1), 2.0);
        }
        assert_eq!(pid.integral(), 0.0, "saturated from the start: no wind-up");
        for _ in 0..1000 {
            pid.step(0.5, 0.0, 0.0, 0.1);
        }
        assert!(pid.integral() <= 10.0);
        assert!(pid.step(f64::NAN, 0.0, 0.0, 0.1).is_finite());
    }
}
