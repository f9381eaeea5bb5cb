//! Navigation: the one node that turns `nav/fix` and `nav/heading` into `nav/state`
//! ([`NavNode`]), and what every other node uses to read it ([`NavPorts`], [`NavSource`]).
//!
//! A fix's position carries white noise (a V102: a third of a metre each fix) that would move
//! every world-frame detection by that much from frame to frame, so fixes go through
//! [`FixSmoother`], over [`POSE_TAU_S`]: long, so that a buoy placed by the lidar a few seconds
//! ago is still where the helm thinks, seen from the boat. The pose is level (no roll or pitch).
//! One smoother for the whole stack means the lidar, the camera, the hydrophones and the helm
//! all place things with the same pose.

mod node;

pub use node::{FIX_STALE_S, HEADING_STALE_S, NavNode, NavStats};
use robotx_bus::{BusError, Context, Input, Setup, Trigger};
use robotx_msgs::{NavState, Stamp, topic, wrap_pi};

/// The vehicle's pose and motion at a time.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct NavPose {
    /// The time this pose refers to.
    pub stamp: Stamp,
    /// East, m.
    pub x: f64,
    /// North, m.
    pub y: f64,
    /// ENU yaw, rad.
    pub yaw: f64,
    /// Velocity east, north, m/s.
    pub velocity: [f64; 2],
    /// Yaw rate, rad/s.
    pub yaw_rate: f64,
}

impl NavPose {
    /// From a navigation filter's state (which carries no roll or pitch: level).
    pub fn from_state(nav: &NavState) -> Self {
        Self {
            stamp: nav.stamp,
            x: nav.pose.x,
            y: nav.pose.y,
            yaw: nav.pose.yaw,
            velocity: [nav.vx, nav.vy],
            yaw_rate: nav.yaw_rate,
        }
    }

    /// The pose at `t`, extrapolated at constant velocity and yaw rate.
    pub fn at(&self, t: Stamp) -> Self {
        let dt = (t.0 - self.stamp.0) as f64 * 1e-9;
        Self {
            stamp: t,
            x: self.x + self.velocity[0] * dt,
            y: self.y + self.velocity[1] * dt,
            yaw: wrap_pi(self.yaw + self.yaw_rate * dt),
            ..*self
        }
    }
}

/// A constant-velocity smoother of GPS positions: predict with the fix's own velocity (over
/// ground, accurate to centimetres a second), then move a fraction `alpha = 1 - exp(-dt / tau)`
/// of the way to the new fix. White noise of `s` per fix is cut to about `s sqrt(alpha / 2)`
/// while slow errors are followed within `tau`; real motion is followed at once, on the velocity.
/// A fix without a velocity is predicted at rest and followed within [`BLIND_TAU_S`] at most.
///
/// A fix more than [`JUMP_M`] from the prediction is a jump (multipath, a bad fix): it is left
/// out and the position is carried on the velocity alone, for up to [`JUMP_ACCEPT_S`]; fixes
/// that stay that far off for longer are believed (the boat really is there) and the smoother
/// restarts at them.
#[derive(Clone, Copy, Debug, Default)]
pub struct FixSmoother {
    tau_s: f64,
    state: Option<(Stamp, [f64; 2])>,
    /// Since when fixes have been jumps.
    jumping_since: Option<Stamp>,
    jumps: u64,
}

/// A fix this far from the prediction is a jump, m (the V102's wander is under 2 m).
pub const JUMP_M: f64 = 5.0;
/// Jumps that last this long are believed, s.
pub const JUMP_ACCEPT_S: f64 = 10.0;
/// The smoothing time of the pose every node uses, s. Long, because what the helm needs is a
/// pose consistent over the seconds between a buoy's last lidar sighting and the hull passing
/// it, not one that follows the GPS's wander: a buoy tracked in world coordinates moves, seen
/// from the boat, by however much the pose's error changes meanwhile. With 2 s the pose followed
/// the V102's wander (0.5 m, correlated over 30 s) and tracks within 7 m of the boat were off
/// relative to it by up to 0.7 m (p99) on campaign course 130, where the bow then touched a
/// buoy; with 20 s, 0.3 m (a trace, `docs/experiments/track-offsets.py`). Asserted by the tests
/// below with the simulator's error model: over any 3 s the pose's own error changes by under
/// 0.2 m, against over 0.4 m with 2 s (0.47-0.53 on their seeds). The velocity over ground
/// keeps the pose on real motion meanwhile.
pub const POSE_TAU_S: f64 = 20.0;
/// The most a fix without a velocity is smoothed over, s: predicted at rest, a moving boat's
/// pose would lag by the speed times `tau`.
pub const BLIND_TAU_S: f64 = 1.0;

impl FixSmoother {
    /// A smoother with time constant `tau_s` (> 0).
    pub fn new(tau_s: f64) -> Self {
        Self { tau_s, ..Self::default() }
    }

    /// Fixes left out as jumps so far.
    pub fn jumps(&self) -> u64 {
        self.jumps
    }

    /// Takes the fix at `stamp`, position `z` (ENU m), velocity `v` (m/s, `None` when the fix has
    /// none); returns the smoothed position. A fix older than the last, or a gap over `5 tau`,
    /// restarts it at the fix.
    pub fn update(&mut self, stamp: Stamp, z: [f64; 2], v: Option<[f64; 2]>) -> [f64; 2] {
        let (v, tau_s) = match v {
            Some(v) => (v, self.tau_s),
            None => ([0.0; 2], self.tau_s.min(BLIND_TAU_S)),
        };
        let p = match self.state {
            Some((t, p)) if stamp.0 == t.0 => p,
            Some((t, p)) if stamp.0 > t.0 && stamp.secs_since(t) < 5.0 * tau_s => {
                let dt = stamp.secs_since(t);
                let q = [p[0] + v[0] * dt, p[1] + v[1] * dt];
                let off = (z[0] - q[0]).hypot(z[1] - q[1]);
                let since = if off > JUMP_M { *self.jumping_since.get_or_insert(stamp) } else { stamp };
                if off <= JUMP_M {
                    self.jumping_since = None;
                }
                if off > JUMP_M && stamp.secs_since(since) < JUMP_ACCEPT_S {
                    self.jumps += 1;
                    q
                } else if off > JUMP_M {
                    self.jumping_since = None;
                    z
                } else {
                    let alpha = 1.0 - (-dt / tau_s).exp();
                    [q[0] + alpha * (z[0] - q[0]), q[1] + alpha * (z[1] - q[1])]
                }
            }
            _ => z,
        };
        self.state = Some((stamp, p));
        p
    }
}

/// The newest `nav/state`, and the pose it gives.
#[derive(Clone, Copy, Debug, Default)]
pub struct NavSource {
    nav: Option<NavState>,
}

impl NavSource {
    /// A source with nothing yet.
    pub fn new() -> Self {
        Self::default()
    }

    /// Takes a `nav/state`.
    pub fn on_state(&mut self, n: NavState) {
        self.nav = Some(n);
    }

    /// The pose of the newest state, if it is valid (an invalid one, stale or without a
    /// heading, gives none: better no detection than one placed with a pose from before).
    pub fn pose(&self) -> Option<NavPose> {
        self.nav.filter(|n| n.valid).map(|n| NavPose::from_state(&n))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_smoother_cuts_white_noise_and_follows_motion() {
        // 2 m/s east, fixes at 20 Hz with +-0.35 m of alternating (worst-case white) error.
        let mut s = FixSmoother::new(2.0);
        let mut worst: f64 = 0.0;
        for k in 0..400 {
            let t = k as f64 * 0.05;
            let e = if k % 2 == 0 { 0.35 } else { -0.35 };
            let p = s.update(Stamp::from_secs_f64(t), [2.0 * t + e, e], Some([2.0, 0.0]));
            if k > 200 {
                worst = worst.max((p[0] - 2.0 * t).abs()).max(p[1].abs());
            }
        }
        assert!(worst < 0.02, "{worst}");
        // A fix after a long gap is taken as it is.
        let p = s.update(Stamp::from_secs_f64(100.0), [5.0, 5.0], Some([0.0, 0.0]));
        assert_eq!(p, [5.0, 5.0]);
    }

    #[test]
    fn a_jump_is_ridden_out_on_the_velocity_and_a_lasting_one_believed() {
        let mut s = FixSmoother::new(2.0);
        let at = |k: u32| Stamp::from_secs_f64(f64::from(k) * 0.05);
        // 1 m/s east; from 10 s on the fixes jump 30 m north for 5 s.
        let mut worst: f64 = 0.0;
        for k in 0..600 {
            let t = f64::from(k) * 0.05;
            let jump = if (10.0..15.0).contains(&t) { 30.0 } else { 0.0 };
            let p = s.update(at(k), [t, jump], Some([1.0, 0.0]));
            worst = worst.max((p[0] - t).abs()).max(p[1].abs());
        }
        assert!(worst < 0.05, "{worst}");
        assert_eq!(s.jumps(), 100);
        // Now a move that lasts: after JUMP_ACCEPT_S it is where the fixes say.
        let mut last = [0.0; 2];
        for k in 600..1000 {
            last = s.update(at(k), [f64::from(k) * 0.05, 50.0], Some([1.0, 0.0]));
        }
        assert!((last[1] - 50.0).abs() < 0.5, "{last:?}");
    }

    /// The V102's error as the simulator makes it: a Gauss-Markov wander (0.48 m, 30 s) and
    /// white noise (0.36 m) per axis, on a boat at 1.5 m/s turning slowly; the pose's error
    /// changes over any 3 s (a buoy's last sighting to the hull passing it) by the figure returned.
    fn worst_change_over_3_s(tau_s: f64, seed: u64) -> f64 {
        use rand::{Rng, SeedableRng};
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
        let mut normal = move || {
            let (u, v): (f64, f64) = (rng.random_range(1e-12..1.0), rng.random());
            (-2.0 * u.ln()).sqrt() * (std::f64::consts::TAU * v).cos()
        };
        let (dt, a) = (0.05, (-0.05f64 / 30.0).exp());
        let (mut wander, mut s) = ([0.0f64; 2], FixSmoother::new(tau_s));
        let mut errs = Vec::new();
        for k in 0..6000 {
            let t = k as f64 * dt;
            let (sn, cs) = (0.01 * t).sin_cos();
            let truth = [150.0 * sn, 150.0 * (1.0 - cs)];
            let v = [1.5 * cs + 0.05 * normal(), 1.5 * sn + 0.05 * normal()];
            for w in &mut wander {
                *w = a * *w + (1.0 - a * a).sqrt() * 0.48 * normal();
            }
            let z = [truth[0] + wander[0] + 0.36 * normal(), truth[1] + wander[1] + 0.36 * normal()];
            let p = s.update(Stamp::from_secs_f64(t), z, Some(v));
            errs.push([p[0] - truth[0], p[1] - truth[1]]);
        }
        errs.windows(61).skip(2000).map(|w| (w[60][0] - w[0][0]).hypot(w[60][1] - w[0][1])).fold(0.0, f64::max)
    }

    #[test]
    fn the_pose_holds_still_against_the_gps_wander_over_seconds() {
        for seed in [11, 12, 13] {
            let (long, short) = (worst_change_over_3_s(POSE_TAU_S, seed), worst_change_over_3_s(2.0, seed));
            assert!(long < 0.2, "seed {seed}: {long:.3} m with {POSE_TAU_S} s");
            assert!(short > 2.5 * long, "seed {seed}: 2 s gives {short:.3} m, {POSE_TAU_S} s {long:.3} m");
            assert!(short > 0.4, "seed {seed}: 2 s gives {short:.3} m, the doc says about 0.5");
        }
    }

    #[test]
    fn a_fix_without_velocity_is_followed_within_a_second() {
        let mut s = FixSmoother::new(POSE_TAU_S);
        let mut last = [0.0; 2];
        for k in 0..400 {
            let t = f64::from(k) * 0.05;
            last = s.update(Stamp::from_secs_f64(t), [2.0 * t, 0.0], None);
        }
        let lag = 2.0 * 399.0 * 0.05 - last[0];
        assert!((1.5..2.5).contains(&lag), "lag {lag:.2} m at 2 m/s");
    }

    #[test]
    fn only_a_valid_state_gives_a_pose() {
        let mut n = NavSource::new();
        assert!(n.pose().is_none());
        let mut s = NavState { valid: false, ..Default::default() };
        s.pose.x = 7.0;
        n.on_state(s);
        assert!(n.pose().is_none(), "a stale state is no pose");
        n.on_state(NavState { valid: true, ..s });
        assert_eq!(n.pose().unwrap().x, 7.0);
        let extrapolated = NavPose { velocity: [1.0, 0.0], ..Default::default() }.at(Stamp::from_secs_f64(2.0));
        assert!((extrapolated.x - 2.0).abs() < 1e-12);
    }
}

/// A node's subscription to `nav/state`, polled: the node reads the newest into its
/// [`NavSource`] before it uses the pose.
#[derive(Clone, Copy, Debug)]
pub struct NavPorts {
    state: Input<topic::NavState>,
}

impl NavPorts {
    /// Subscribes to `nav/state`.
    pub fn setup(s: &mut Setup<'_>) -> Result<Self, BusError> {
        Ok(Self { state: s.subscribe::<topic::NavState>(Trigger::Poll)? })
    }

    /// The newest state into `nav`.
    pub fn read(&self, ctx: &mut Context<'_>, nav: &mut NavSource) {
        if let Some(n) = ctx.latest(&self.state) {
            nav.on_state(n);
        }
    }
}
