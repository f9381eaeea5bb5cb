//! Thrust to motor commands: a [`ThrustCommand`]'s left and right, -1..1, become `!G` values
//! of the controller's two channels, -1000..1000.
//!
//! In order: NaN becomes 0 and each side is clamped to -1..1; the side is scaled by
//! `max_command` and rounded; negated if its motor is inverted; a magnitude below `deadband`
//! becomes 0; then it goes to the left motor's channel or the other. [`Slew`] then limits how
//! fast a command's magnitude may rise, never how fast it falls.

use super::config::RoboteqConfig;
use super::protocol::{Channel, MAX_GO};
use robotx_msgs::ThrustCommand;

/// The fixed part of the mapping, from a [`RoboteqConfig`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ThrustMapping {
    /// The port motor's channel.
    pub left: Channel,
    /// Thrust 1 maps to this, 1..=1000.
    pub max_command: i16,
    /// Negate the port motor's command.
    pub invert_left: bool,
    /// Negate the starboard motor's command.
    pub invert_right: bool,
    /// Magnitudes below this are 0.
    pub deadband: i16,
}

impl ThrustMapping {
    /// The mapping of `cfg` (a config that passed its check; out-of-range values are clamped).
    pub fn new(cfg: &RoboteqConfig) -> Self {
        Self {
            left: if cfg.left_channel == 2 { Channel::Two } else { Channel::One },
            max_command: cfg.max_command.clamp(1, MAX_GO as u16) as i16,
            invert_left: cfg.invert_left,
            invert_right: cfg.invert_right,
            deadband: cfg.deadband.min(MAX_GO as u16) as i16,
        }
    }

    /// The starboard motor's channel.
    pub fn right(&self) -> Channel {
        match self.left {
            Channel::One => Channel::Two,
            Channel::Two => Channel::One,
        }
    }

    /// The commands of channels 1 and 2 (index 0 and 1) for `t`.
    pub fn map(&self, t: &ThrustCommand) -> [i16; 2] {
        let t = t.clamped();
        let side = |v: f32, invert: bool| {
            let n = (v * f32::from(self.max_command)).round() as i16;
            let n = if invert { -n } else { n };
            if n.abs() < self.deadband { 0 } else { n.clamp(-MAX_GO, MAX_GO) }
        };
        let mut out = [0; 2];
        out[self.left.index()] = side(t.left, self.invert_left);
        out[self.right().index()] = side(t.right, self.invert_right);
        out
    }
}

/// A rise limit on each channel's command: the magnitude grows by at most `per_s` a second;
/// a fall toward zero is immediate, and a reversal drops to zero at once before it rises the
/// other way. `per_s` 0 is no limit.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Slew {
    per_s: f64,
    /// Sub-unit progress kept between steps, per channel, so a slow limit still moves.
    carry: [f64; 2],
}

impl Slew {
    /// A limit of `per_s` command units per second (0: none).
    pub fn new(per_s: u32) -> Self {
        Self { per_s: f64::from(per_s), carry: [0.0; 2] }
    }

    /// The commands `dt_s` seconds after `current`, on the way to `target`.
    pub fn step(&mut self, current: [i16; 2], target: [i16; 2], dt_s: f64) -> [i16; 2] {
        if self.per_s <= 0.0 {
            return target;
        }
        let mut out = [0; 2];
        for k in 0..2 {
            let (cur, tgt) = (current[k], target[k]);
            // A reversal: down to zero at once.
            let cur = if i32::from(cur.signum()) * i32::from(tgt.signum()) < 0 { 0 } else { cur };
            if tgt.abs() <= cur.abs() {
                out[k] = tgt;
                self.carry[k] = 0.0;
                continue;
            }
            let allowed = self.per_s * dt_s.max(0.0) + self.carry[k];
            let whole = allowed.floor().min(f64::from(MAX_GO) * 2.0);
            self.carry[k] = (allowed - whole).min(1.0);
            let rise = (whole as i32).min(i32::from(tgt.abs() - cur.abs()));
            let mag = i32::from(cur.abs()) + rise;
            out[k] = (mag * i32::from(tgt.signum())) as i16;
            if out[k] == tgt {
                self.carry[k] = 0.0;
            }
        }
        out
    }

    /// Forgets the carried progress (after a stop or a reconnect).
    pub fn reset(&mut self) {
        self.carry = [0.0; 2];
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use robotx_msgs::{Stamp, ThrustSource};

    fn thrust(l: f32, r: f32) -> ThrustCommand {
        ThrustCommand { left: l, right: r, ..ThrustCommand::zero(Stamp::ZERO, ThrustSource::Auto) }
    }

    #[test]
    fn thrust_maps_to_channels_with_limits_inversion_and_deadband() {
        let m = ThrustMapping::new(&RoboteqConfig::default());
        assert_eq!(m.map(&thrust(0.5, -0.25)), [500, -250]);
        assert_eq!(m.map(&thrust(2.0, f32::NAN)), [1000, 0]);
        assert_eq!(m.map(&thrust(f32::NEG_INFINITY, 1e-4)), [-1000, 0]);
        let m = ThrustMapping::new(&RoboteqConfig {
            left_channel: 2,
            max_command: 600,
            invert_right: true,
            deadband: 30,
            ..RoboteqConfig::default()
        });
        // Right on channel 1, negated; left on channel 2; 600 at full; |n| < 30 is 0.
        assert_eq!(m.map(&thrust(1.0, 0.5)), [-300, 600]);
        assert_eq!(m.map(&thrust(0.04, -0.05)), [30, 0]);
        assert_eq!(m.map(&thrust(-1.5, -1.5)), [600, -600]);
    }

    #[test]
    fn slew_limits_rises_only() {
        let mut s = Slew::new(1000);
        // 1000/s over 0.1 s: 100 a step.
        assert_eq!(s.step([0, 0], [500, -500], 0.1), [100, -100]);
        assert_eq!(s.step([100, -100], [500, -500], 0.1), [200, -200]);
        // Falls are immediate, reversals drop to zero first.
        assert_eq!(s.step([200, -200], [50, 300], 0.1), [50, 100]);
        assert_eq!(s.step([50, 100], [0, 100], 0.1), [0, 100]);
        // Slow limits carry their fractions.
        let mut s = Slew::new(5);
        let mut cur = [0, 0];
        for _ in 0..10 {
            cur = s.step(cur, [1000, 0], 0.1);
        }
        assert_eq!(cur, [5, 0]);
        assert_eq!(Slew::new(0).step([0, 0], [1000, -1000], 0.0), [1000, -1000]);
    }
}
