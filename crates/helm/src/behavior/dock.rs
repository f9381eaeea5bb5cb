//! Docking: into a bay along its axis, a hold at the berth, and backing out.
//!
//! A bay is 4 m of water between two fingers for a 2.49 m beam, so the last metres are flown
//! by a line-of-sight law on the bay's axis rather than by the optimisation (which would weigh
//! the fingers as obstacles). With `u` the axis (pointing into the bay), `n` its left normal,
//! the berth `B` and the boat at `p`: the along-track offset `s = (p - B) . u` (negative short
//! of the berth) and the cross-track offset `e = (p - B) . n`.
//!
//! - **Enter**: steer at a point `lookahead_m` ahead on the axis, `psi_d = psi_u - atan(e / L)`
//!   (with the crab below, within `max_entry_turn` of the axis), at a speed that falls with
//!   the distance left, `v_d = clamp(k (-s), v_min, v_enter)`.
//! - **Go round**: further than `go_around_m` off the axis as the bow reaches the mouth
//!   (`s = -(berth_depth_m + half_length_m)`), a turn within `max_entry_turn` cannot bring
//!   the hull in between the fingers: the boat backs along the axis at the entering speed,
//!   steering toward it as when backing out, to `go_around_back_m` short of there and within
//!   half `go_around_m` of the axis (at most `go_around_most_m`), and enters again.
//! - **Hold**: within `hold_m` of the berth the surge force is a PD on the along-track offset,
//!   `X = -k_p s - k_d v_u` (it backs as readily as it pushes), and the heading holds the axis.
//!   While the boat still moves ahead it steers a little toward the axis,
//!   `psi_d = psi_u - clamp(atan(e / L_h), +-max_correction)`; at rest it holds the axis itself,
//!   since a catamaran cannot push sideways and every turn swings its bow and stern across the
//!   bay (2.5 m times the sine of the turn).
//! - **Upwind**: the ground velocity across the boat's heading, low-passed over `drift_tau_s`,
//!   is the drift `w` the wind and current give. Moving, the boat crabs into it by
//!   `atan(w / |u|)` (at most `max_crab`); and the entry and the hold steer for a line offset
//!   `e_0 = -clamp(w drift_lead_s, +-max_offset_m)` from the axis, upwind, so the hold (where a
//!   catamaran at rest cannot push back across) drifts through the middle of the bay rather than
//!   from it to a finger, and backing out starts with the margin on the side it drifts to.
//! - **Back out**: astern along the axis to the given point at `v_astern`. The stern leads, so
//!   the correction toward the axis and the crab turn the other way,
//!   `psi_d = psi_u + atan(e / L) + atan(w / |u|)`; while the bow may still be between the
//!   fingers (further than `astern_straight_m` from the point) only the crab turns it, since a
//!   turn toward the axis swings the bow `2.5 sin(delta)` toward the finger the boat is nearer.
//!   The wind drifts a boat in the bay a few centimetres a second, half a metre over the 11 s
//!   the bow takes to leave; the crab (a few degrees at half a metre a second) stops that at
//!   the cost of a fixed swing.

use crate::control::Controller;
use robotx_msgs::wrap_pi;

/// Faster than this ahead, the hold steers toward the axis, m/s.
const MOVING_M_S: f64 = 0.05;

/// Parameters.
#[derive(Clone, Copy, Debug, PartialEq, serde::Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct DockParams {
    /// Entering speed, m/s.
    pub enter_speed: f64,
    /// Least entering speed short of the hold zone, m/s.
    pub min_speed: f64,
    /// Speed per metre left to the berth, 1/s.
    pub speed_gain: f64,
    /// The line-of-sight lookahead while moving, m.
    pub lookahead_m: f64,
    /// The lookahead of the hold's heading correction, m.
    pub hold_lookahead_m: f64,
    /// Largest heading correction while holding, rad.
    pub max_correction: f64,
    /// The hold takes over this close to the berth along the axis, m.
    pub hold_m: f64,
    /// Hold: surge force per metre off the berth, N/m.
    pub hold_kp: f64,
    /// Hold: surge force per m/s along the axis, N s/m.
    pub hold_kd: f64,
    /// Hold: largest surge force, N.
    pub hold_force_n: f64,
    /// Reached: within this along the axis, m.
    pub tolerance_m: f64,
    /// Reached: within this across the axis, m.
    pub cross_tolerance_m: f64,
    /// Reached: within this of the axis's heading, rad.
    pub heading_tolerance: f64,
    /// Backing speed, m/s.
    pub astern_speed: f64,
    /// Backing, the heading holds the axis until this close to the point, m.
    pub astern_straight_m: f64,
    /// The drift estimate's time constant, s.
    pub drift_tau_s: f64,
    /// The line is set upwind by the drift over this long, s: about half the hold.
    pub drift_lead_s: f64,
    /// The largest offset of the line from the axis, m: within the judge's inner zone.
    pub max_offset_m: f64,
    /// The largest crab angle into the drift, rad.
    pub max_crab: f64,
    /// Entering, the heading keeps within this of the axis, rad: the bow and stern swing
    /// `2.45 sin` of it across the bay when the hold turns back to the axis.
    pub max_entry_turn: f64,
    /// Further than this off the axis as the bow reaches the mouth, the boat goes round
    /// again, m (0: never): square to the axis the WAM-V has 0.75 m either side.
    pub go_around_m: f64,
    /// Going round, it backs to at least this far short of where the bow reaches the mouth,
    /// and on until within half `go_around_m` of the axis, m.
    pub go_around_back_m: f64,
    /// But no further than this short of it, m.
    pub go_around_most_m: f64,
    /// The berth is this far inside the bay's mouth, m (the middle of a 6 m bay).
    pub berth_depth_m: f64,
    /// Half the hull's length: the bow is this far ahead of the centre, m.
    pub half_length_m: f64,
}

impl Default for DockParams {
    /// A slow entry (0.4 m/s, the length of the bay in 15 s) that the hull's own drag stops in
    /// under half a metre, and a hold tight enough for the judge's inner zone (0.55 m either
    /// side of the WAM-V's beam).
    fn default() -> Self {
        Self {
            enter_speed: 0.4,
            min_speed: 0.12,
            speed_gain: 0.7,
            lookahead_m: 3.0,
            hold_lookahead_m: 4.0,
            max_correction: 3f64.to_radians(),
            hold_m: 0.6,
            hold_kp: 120.0,
            hold_kd: 250.0,
            hold_force_n: 120.0,
            tolerance_m: 0.25,
            cross_tolerance_m: 0.4,
            heading_tolerance: 3f64.to_radians(),
            astern_speed: 0.7,
            astern_straight_m: 6.0,
            drift_tau_s: 4.0,
            drift_lead_s: 8.0,
            max_offset_m: 0.3,
            max_crab: 10f64.to_radians(),
            max_entry_turn: 15f64.to_radians(),
            go_around_m: 0.6,
            go_around_back_m: 6.0,
            go_around_most_m: 15.0,
            berth_depth_m: 3.0,
            half_length_m: 2.45,
        }
    }
}

/// Where a docking manoeuvre stands.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum DockPhase {
    /// On the way along the axis to the berth.
    Enter,
    /// At the berth.
    Hold,
    /// Backing out.
    Astern,
    /// Off the axis at the mouth: backing along it to line up again, then entering.
    GoAround,
}

/// One tick's output of the manoeuvre.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DockStep {
    /// Left and right thrust commands.
    pub thrust: (f32, f32),
    /// The heading it steers, rad.
    pub heading: f64,
    /// The speed it asks for, m/s (negative astern).
    pub speed: f64,
    /// At the berth within the tolerances, or backed out to the point.
    pub reached: bool,
    /// What it is doing.
    pub phase: DockPhase,
}

/// The manoeuvre: a berth (or, backing out, a point to back to) and the bay's axis.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DockManoeuvre {
    /// Parameters.
    pub params: DockParams,
    /// The berth (entering) or the point to back to, ENU m.
    pub point: [f64; 2],
    /// The bay's axis, pointing into the bay, ENU yaw rad.
    pub axis: f64,
    phase: DockPhase,
    /// The drift across the heading, m/s, to the left positive.
    drift: f64,
}

impl DockManoeuvre {
    /// Entering to `berth` along `axis`.
    pub fn enter(params: DockParams, berth: [f64; 2], axis: f64) -> Self {
        Self { params, point: berth, axis, phase: DockPhase::Enter, drift: 0.0 }
    }

    /// Backing out along `axis` to `point`.
    pub fn astern(params: DockParams, point: [f64; 2], axis: f64) -> Self {
        Self { params, point, axis, phase: DockPhase::Astern, drift: 0.0 }
    }

    /// Starting from a drift estimate already made (m/s across the heading, left positive).
    pub fn with_drift(mut self, drift: f64) -> Self {
        if drift.is_finite() {
            self.drift = drift;
        }
        self
    }

    /// The phase now.
    pub fn phase(&self) -> DockPhase {
        self.phase
    }

    /// The drift estimate across the heading, m/s (to the left positive).
    pub fn drift(&self) -> f64 {
        self.drift
    }

    /// The line's offset from the axis, m (to the left positive): upwind of the drift.
    pub fn offset(&self) -> f64 {
        let k = self.params;
        (-self.drift * k.drift_lead_s).clamp(-k.max_offset_m, k.max_offset_m)
    }

    /// The crab angle that cancels the drift at `u` m/s (either way), rad: the bow turned into
    /// the drift ahead, away from it astern, `atan(w / max(|u|, 0.4))` (slower, a crab barely
    /// holds a catamaran).
    fn crab(&self, u: f64) -> f64 {
        let k = self.params;
        (self.drift / u.abs().max(0.4)).atan().clamp(-k.max_crab, k.max_crab)
    }

    /// Along-track and cross-track offsets of `p` from the point, m.
    pub fn offsets(&self, p: [f64; 2]) -> (f64, f64) {
        let (s, c) = self.axis.sin_cos();
        let d = [p[0] - self.point[0], p[1] - self.point[1]];
        (d[0] * c + d[1] * s, -d[0] * s + d[1] * c)
    }

    /// One tick with the boat at `p`, yaw `psi`, yaw rate `r` and velocity `v` (ENU m/s), `dt`
    /// s after the last.
    pub fn step(&mut self, c: &mut Controller, p: [f64; 2], psi: f64, r: f64, v: [f64; 2], dt: f64) -> DockStep {
        let k = self.params;
        let (s, e) = self.offsets(p);
        let (sn, cs) = self.axis.sin_cos();
        let v_along = v[0] * cs + v[1] * sn;
        let v_body = v[0] * psi.cos() + v[1] * psi.sin();
        let sway = -v[0] * psi.sin() + v[1] * psi.cos();
        self.drift += (dt / k.drift_tau_s).clamp(0.0, 1.0) * (sway - self.drift);
        // Steered for the line upwind of the axis; `e` stays from the axis for the tolerances.
        let e_line = e - self.offset();
        // Where the bow reaches the mouth, along the axis from the berth.
        let mouth = -(k.berth_depth_m + k.half_length_m);
        if self.phase == DockPhase::Enter
            && k.go_around_m > 0.0
            && (mouth - 0.5..mouth + 0.5).contains(&s)
            && e.abs() > k.go_around_m
        {
            tracing::info!(across_m = e, "docking: off the axis at the mouth, going round again");
            c.reset();
            self.phase = DockPhase::GoAround;
        }
        if self.phase == DockPhase::GoAround
            && s < mouth - k.go_around_back_m
            && (e.abs() <= 0.5 * k.go_around_m || s < mouth - k.go_around_most_m)
        {
            c.reset();
            self.phase = DockPhase::Enter;
        }
        match self.phase {
            DockPhase::GoAround => {
                // Stern first along the axis, steering toward it (the stern leads: the turn is
                // the other way).
                let corr = (e / k.lookahead_m).atan().clamp(-k.max_entry_turn, k.max_entry_turn);
                let heading = wrap_pi(self.axis + corr);
                let speed = -k.enter_speed;
                let thrust = c.track(heading, speed, psi, r, v_body, dt);
                DockStep { thrust, heading, speed, reached: false, phase: DockPhase::GoAround }
            }
            DockPhase::Enter if s < -k.hold_m => {
                let turn = (e_line / k.lookahead_m).atan() + self.crab(v_body);
                let heading = wrap_pi(self.axis - turn.clamp(-k.max_entry_turn, k.max_entry_turn));
                let speed = (k.speed_gain * -s).clamp(k.min_speed, k.enter_speed);
                let thrust = c.track(heading, speed, psi, r, v_body, dt);
                DockStep { thrust, heading, speed, reached: false, phase: DockPhase::Enter }
            }
            DockPhase::Enter | DockPhase::Hold => {
                if self.phase == DockPhase::Enter {
                    c.reset();
                    self.phase = DockPhase::Hold;
                }
                let corr = (e_line / k.hold_lookahead_m).atan().clamp(-k.max_correction, k.max_correction);
                let moving_ahead = v_along > MOVING_M_S;
                let heading = wrap_pi(if moving_ahead { self.axis - corr } else { self.axis });
                let x = (-k.hold_kp * s - k.hold_kd * v_along).clamp(-k.hold_force_n, k.hold_force_n);
                let thrust = c.hold(heading, x, psi, r, dt);
                let reached = s.abs() <= k.tolerance_m
                    && e.abs() <= k.cross_tolerance_m
                    && wrap_pi(self.axis - psi).abs() <= k.heading_tolerance;
                DockStep { thrust, heading, speed: v_along, reached, phase: DockPhase::Hold }
            }
            DockPhase::Astern => {
                // Backed out once the boat is at or behind the point.
                if s <= k.tolerance_m {
                    let thrust =
                        c.hold(self.axis, (-k.hold_kd * v_along).clamp(-k.hold_force_n, k.hold_force_n), psi, r, dt);
                    return DockStep {
                        thrust,
                        heading: self.axis,
                        speed: 0.0,
                        reached: true,
                        phase: DockPhase::Astern,
                    };
                }
                // While the bow may be between the fingers only the crab turns it: a turn toward
                // the axis swings the bow toward the finger the boat is nearer.
                let corr = if s > k.astern_straight_m { 0.0 } else { (e / k.lookahead_m).atan() };
                let heading = wrap_pi(self.axis + corr + self.crab(v_body));
                let thrust = c.track(heading, -k.astern_speed, psi, r, v_body, dt);
                DockStep { thrust, heading, speed: -k.astern_speed, reached: false, phase: DockPhase::Astern }
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::control::ControlParams;

    #[test]
    fn offsets_are_along_and_across_the_axis() {
        let m = DockManoeuvre::enter(DockParams::default(), [10.0, 5.0], std::f64::consts::FRAC_PI_2);
        // The axis points north: 2 m short of the berth and 0.5 m to its west (left).
        let (s, e) = m.offsets([9.5, 3.0]);
        assert!((s + 2.0).abs() < 1e-12 && (e - 0.5).abs() < 1e-12, "{s} {e}");
    }

    #[test]
    fn entering_steers_back_to_the_axis_and_slows_then_holds() {
        let mut c = Controller::new(ControlParams::default());
        let mut m = DockManoeuvre::enter(DockParams::default(), [0.0, 0.0], 0.0);
        // 6 m short, 0.5 m left of the axis: it steers right of the axis and moves ahead.
        let st = m.step(&mut c, [-6.0, 0.5], 0.0, 0.0, [0.2, 0.0], 0.1);
        assert_eq!(st.phase, DockPhase::Enter);
        assert!(st.heading < 0.0 && st.speed > 0.3, "{st:?}");
        // Nearer the berth it slows; at it the hold takes over and says reached.
        let far = st.speed;
        let st = m.step(&mut c, [-0.5, 0.0], 0.0, 0.0, [0.2, 0.0], 0.1);
        assert!(st.speed < far && st.speed >= DockParams::default().min_speed, "{st:?}");
        let st = m.step(&mut c, [0.1, 0.05], 0.0, 0.0, [0.0, 0.0], 0.1);
        assert_eq!(st.phase, DockPhase::Hold);
        assert!(st.reached);
        // Past the berth and still moving on: it backs (both thrusters astern).
        let st = m.step(&mut c, [0.5, 0.0], 0.0, 0.0, [0.2, 0.0], 0.1);
        assert!(st.thrust.0 < 0.0 && st.thrust.1 < 0.0, "{st:?}");
        assert!(!st.reached || st.thrust.0 < 0.0);
    }

    #[test]
    fn off_the_axis_at_the_mouth_it_backs_to_line_up_again_then_enters() {
        let k = DockParams::default();
        let mut c = Controller::new(ControlParams::default());
        let mut m = DockManoeuvre::enter(k, [0.0, 0.0], 0.0);
        let mouth = -(k.berth_depth_m + k.half_length_m);
        // 0.5 m off as the bow reaches the mouth: on in.
        let st = m.step(&mut c, [mouth, 0.5], 0.0, 0.0, [0.4, 0.0], 0.1);
        assert_eq!(st.phase, DockPhase::Enter);
        // 1 m off: round again, astern, the bow turned left so the stern-first track goes right.
        let mut m = DockManoeuvre::enter(k, [0.0, 0.0], 0.0);
        let st = m.step(&mut c, [mouth, 1.0], 0.0, 0.0, [0.4, 0.0], 0.1);
        assert_eq!((st.phase, st.speed), (DockPhase::GoAround, -k.enter_speed));
        assert!(st.heading > 0.0, "{st:?}");
        // Backed 6 m but still 0.5 m off: on backing; within 0.3 m: in again.
        let st = m.step(&mut c, [mouth - k.go_around_back_m - 0.1, 0.5], 0.0, 0.0, [-0.4, 0.0], 0.1);
        assert_eq!(st.phase, DockPhase::GoAround);
        let st = m.step(&mut c, [mouth - k.go_around_back_m - 0.2, 0.25], 0.0, 0.0, [-0.4, 0.0], 0.1);
        assert_eq!((st.phase, st.speed > 0.0), (DockPhase::Enter, true));
        // However far off, no further back than `go_around_most_m`.
        let mut m = DockManoeuvre::enter(k, [0.0, 0.0], 0.0);
        m.step(&mut c, [mouth, 1.5], 0.0, 0.0, [0.4, 0.0], 0.1);
        let st = m.step(&mut c, [mouth - k.go_around_most_m - 0.1, 1.5], 0.0, 0.0, [-0.4, 0.0], 0.1);
        assert_eq!(st.phase, DockPhase::Enter);
    }

    #[test]
    fn a_drift_across_the_bay_sets_the_line_upwind_and_crabs_into_it() {
        let k = DockParams::default();
        let mut c = Controller::new(ControlParams::default());
        let mut m = DockManoeuvre::enter(k, [0.0, 0.0], 0.0);
        // On the axis, 5 m short, moving in at 0.4 m/s and drifting 5 cm/s to the left.
        let mut st = m.step(&mut c, [-5.0, 0.0], 0.0, 0.0, [0.4, 0.05], 0.1);
        for _ in 0..200 {
            st = m.step(&mut c, [-5.0, 0.0], 0.0, 0.0, [0.4, 0.05], 0.1);
        }
        assert!((m.drift() - 0.05).abs() < 1e-3, "{}", m.drift());
        // The line is upwind (right) by the drift over the lead, within the largest offset.
        let want = -(0.05 * k.drift_lead_s).min(k.max_offset_m);
        assert!((m.offset() - want).abs() < 1e-3, "{} against {want}", m.offset());
        // It steers right of the axis: the line-of-sight to the line and the crab at 0.4 m/s.
        let expect = -((-want / k.lookahead_m).atan() + (0.05f64 / 0.4).atan());
        assert!((st.heading - expect).abs() < 1e-3, "{} against {expect}", st.heading);
        // Backing out with that drift, the bow turns left so the stern-first track goes right.
        let mut out = DockManoeuvre::astern(k, [-8.0, 0.0], 0.0).with_drift(m.drift());
        let st = out.step(&mut c, [3.0, 0.0], 0.0, 0.0, [0.0, 0.05], 0.1);
        assert!(st.heading > 0.0 && st.heading <= k.max_crab, "{st:?}");
        // Without a drift it backs straight along the axis.
        let mut calm = DockManoeuvre::astern(k, [-8.0, 0.0], 0.0);
        let st = calm.step(&mut c, [3.0, 0.0], 0.0, 0.0, [0.0, 0.0], 0.1);
        assert!(st.heading.abs() < 1e-9, "{st:?}");
    }

    #[test]
    fn backing_out_reverses_until_the_point() {
        let mut c = Controller::new(ControlParams::default());
        let mut m = DockManoeuvre::astern(DockParams::default(), [-8.0, 0.0], 0.0);
        let st = m.step(&mut c, [3.0, 0.0], 0.0, 0.0, [0.0, 0.0], 0.1);
        assert!(st.thrust.0 < 0.0 && st.thrust.1 < 0.0 && !st.reached, "{st:?}");
        let st = m.step(&mut c, [-8.1, 0.0], 0.0, 0.0, [-0.3, 0.0], 0.1);
        assert!(st.reached, "{st:?}");
    }
}
