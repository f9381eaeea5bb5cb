//! The helm's decisions and the thrust commands.

use crate::fixed::{FixedStr, FixedVec};
use crate::time::Stamp;
use iceoryx2_bb_derive_macros::ZeroCopySend;
use iceoryx2_bb_elementary_traits::zero_copy_send::ZeroCopySend;
use schemars::JsonSchema;
use serde::{Deserialize, Serialize};

/// What the helm is doing.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, ZeroCopySend, Serialize, Deserialize, JsonSchema)]
#[repr(C)]
pub enum HelmMode {
    /// No objective: thrust zero.
    #[default]
    Idle,
    /// Multi-objective optimisation over (course, speed) (paper 5.1).
    Autonomy,
    /// Pose keeping on an observation point, bypassing the optimisation (paper 5.2).
    Observation,
    /// Every option was unsafe or an input was stale: all stop, see `reason`.
    AllStop,
    /// Inside a dock's bay: the optimisation is bypassed for a slow, straight line along the
    /// bay's axis, a hold at the berth, or backing out.
    Docking,
}

/// What the mission asks of the helm.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, ZeroCopySend, Serialize, Deserialize, JsonSchema)]
#[repr(C)]
pub enum HelmGoal {
    /// Nothing: thrust zero.
    #[default]
    Idle,
    /// Follow `waypoints` in order at `speed`.
    Waypoints,
    /// Pass through the gate `gate_id` (or between `gate_left` and `gate_right`), perpendicular
    /// to it, then hold the course `exit_m` beyond.
    GatePass,
    /// Hold position at `point`.
    StationKeep,
    /// Hold `heading` at `speed`.
    ConstantHeading,
    /// Observation mode (paper 5.2): turn in place to face `point` (or hold `heading` when
    /// `point` is not finite), within `hold_tolerance`, bypassing the optimisation.
    Observe,
    /// Enter a dock's bay and hold there: the waypoints (avoiding every obstacle outside
    /// `exempt`) to the bay's mouth, then along the bay's axis `heading` to the berth `point`,
    /// slowly, and hold it with the bow on the axis.
    Dock,
    /// Back out of a bay: astern along `heading` (the bay's axis, pointing in) to `point`.
    Undock,
}

/// The mission's order to the helm, on `helm/command`. A new `seq` restarts the behaviors (the
/// waypoint list from its first point); the same `seq` again only refreshes the order. The helm
/// goes idle, thrust zero, when no command has come for its command timeout.
#[derive(Clone, Copy, Debug, Default, PartialEq, ZeroCopySend, Serialize, Deserialize, JsonSchema)]
#[repr(C)]
pub struct HelmCommand {
    /// Time, ns.
    pub stamp: Stamp,
    /// Sequence number of the order.
    pub seq: u32,
    /// What to do.
    pub goal: HelmGoal,
    /// Waypoints, ENU m (`Waypoints`).
    pub waypoints: FixedVec<crate::geo::Point2, 32>,
    /// Cruise speed, m/s (0 = the helm's default).
    pub speed: f64,
    /// Station or observation point, ENU m.
    pub point: crate::geo::Point2,
    /// Heading to hold, ENU yaw rad (`ConstantHeading`, `Observe` without a point).
    pub heading: f64,
    /// Observation tolerance, rad (0 = the helm's default).
    pub hold_tolerance: f64,
    /// The gate's id in `tracking/gates` (0 = use `gate_left`/`gate_right` as given).
    pub gate_id: u32,
    /// The gate's buoy to leave to port, ENU m.
    pub gate_left: crate::geo::Point2,
    /// The gate's buoy to leave to starboard, ENU m.
    pub gate_right: crate::geo::Point2,
    /// Avoid the obstacle manager's obstacles (true in every normal use).
    pub avoid: bool,
    /// Obstacles whose polygon's centre lies in this region are not avoided (a dock the boat
    /// is to enter); empty: none exempt.
    pub exempt: crate::geo::Region,
    /// `GatePass`: pass the gate from the side the boat is on when the order comes, whatever
    /// the tracker's passing direction (a gate of two buoys of one colour has none).
    pub gate_any_side: bool,
}

/// One behavior's part in a decision.
#[derive(Clone, Copy, Debug, Default, PartialEq, ZeroCopySend, Serialize, Deserialize, JsonSchema)]
#[repr(C)]
pub struct BehaviorState {
    /// Instance name, e.g. `avoid_17` or `waypoint`.
    pub name: FixedStr<24>,
    /// Priority weight applied to its objective function.
    pub weight: f32,
    /// Its utility at the chosen (course, speed), 0..100.
    pub utility: f32,
}

/// The helm's output on `helm/decision`.
#[derive(Clone, Copy, Debug, Default, PartialEq, ZeroCopySend, Serialize, Deserialize, JsonSchema)]
#[repr(C)]
pub struct HelmDecision {
    /// Time, ns.
    pub stamp: Stamp,
    /// The `seq` of the command this decision serves (0 before any).
    pub seq: u32,
    /// True once that command's goal is reached: the last waypoint captured, the gate passed,
    /// the station or berth within its tolerance, the observation heading held, backed out.
    pub goal_reached: bool,
    /// Mode.
    pub mode: HelmMode,
    /// Desired ENU yaw, rad.
    pub heading: f64,
    /// Desired speed through the water, m/s.
    pub speed: f64,
    /// Weighted utility of the choice.
    pub utility: f32,
    /// Behaviors that produced an objective function this tick.
    pub behaviors: FixedVec<BehaviorState, 32>,
    /// Why (always set for `AllStop`).
    pub reason: FixedStr<96>,
}

/// Metadata of the combined objective grid on `helm/grid`; `courses * speeds` f32 utilities
/// follow, row-major `[course][speed]`, course `i` = ENU yaw `i * 2pi / courses`.
#[derive(Clone, Copy, Debug, Default, PartialEq, ZeroCopySend, Serialize, Deserialize, JsonSchema)]
#[repr(C)]
pub struct HelmGridMeta {
    /// Time, ns.
    pub stamp: Stamp,
    /// Course samples over a full turn.
    pub courses: u16,
    /// Speed samples from 0 to `speed_max`.
    pub speeds: u16,
    /// Highest speed of the grid, m/s.
    pub speed_max: f32,
    /// Index of the chosen course.
    pub best_course: u16,
    /// Index of the chosen speed.
    pub best_speed: u16,
}

/// Who issued a thrust command.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, ZeroCopySend, Serialize, Deserialize, JsonSchema)]
#[repr(C)]
pub enum ThrustSource {
    /// The autonomy stack.
    #[default]
    Auto,
    /// A human (OCU or shore console).
    Manual,
    /// The e-stop chain: always zero thrust.
    EStop,
}

/// Differential thrust for the two motors, on `control/thrust*`.
#[derive(Clone, Copy, Debug, Default, PartialEq, ZeroCopySend, Serialize, Deserialize, JsonSchema)]
#[repr(C)]
pub struct ThrustCommand {
    /// Time, ns.
    pub stamp: Stamp,
    /// Port motor, -1 (full reverse) .. 1 (full forward).
    pub left: f32,
    /// Starboard motor, -1 .. 1.
    pub right: f32,
    /// Who issued it.
    pub source: ThrustSource,
    /// The stamp of the newest lidar scan behind the command (0: none): the helm sets it from
    /// the obstacle list it used and the e-stop chain passes it on, so the age of the scan at
    /// the motors (scan-to-thrust) is measured on `system/health`.
    pub scan_stamp: Stamp,
}

impl ThrustCommand {
    /// Zero thrust from `source`.
    pub fn zero(stamp: Stamp, source: ThrustSource) -> Self {
        Self { stamp, left: 0.0, right: 0.0, source, scan_stamp: Stamp::ZERO }
    }

    /// The command with both sides clamped to -1..1 (NaN becomes 0).
    pub fn clamped(mut self) -> Self {
        let c = |v: f32| if v.is_nan() { 0.0 } else { v.clamp(-1.0, 1.0) };
        self.left = c(self.left);
        self.right = c(self.right);
        self
    }
}

/// The motor controller's state, on `drivers/motors`: what the Roboteq reports (its `?A`, `?V`
/// and `?FF` answers), what the driver last wrote to it, and the link's health. Channels are
/// the controller's: index 0 is channel 1, index 1 channel 2 (the driver's config says which
/// is the port motor).
#[derive(Clone, Copy, Debug, Default, PartialEq, ZeroCopySend, Serialize, Deserialize, JsonSchema)]
#[repr(C)]
pub struct MotorTelemetry {
    /// Time, ns.
    pub stamp: Stamp,
    /// True while the serial port is open (the controller may still be silent: see
    /// `reply_age_s`).
    pub connected: bool,
    /// True once amps, volts and fault flags have each been answered since the port was
    /// (re)opened; until then those fields hold the last values known (zero at first).
    pub valid: bool,
    /// Motor amps per channel, A (`?A`, tenths of amps on the wire).
    pub amps: [f32; 2],
    /// Main battery voltage, V (`?V`'s second field, tenths of volts on the wire).
    pub battery_v: f32,
    /// Internal (motor driver stage) voltage, V (`?V`'s first field).
    pub internal_v: f32,
    /// Fault flags (`?FF`): 1 overheat, 2 overvoltage, 4 undervoltage, 8 short circuit,
    /// 16 emergency stop, 32 sensor/setup fault, 64 MOSFET failure, 128 default configuration
    /// loaded at start-up.
    pub fault_flags: u16,
    /// The last motor command written per channel, -1000..1000.
    pub command: [i16; 2],
    /// True while the driver's own thrust commands are fresh and written at its steady rate;
    /// false once they went stale (zero written, the controller's watchdog left to act) or
    /// before the first.
    pub commanding: bool,
    /// True while an emergency stop (`!EX`) asked of the driver has not been released (`!MG`).
    pub estop_requested: bool,
    /// Seconds since the controller last answered anything (since the port opened, when it has
    /// not yet); 0 while disconnected.
    pub reply_age_s: f32,
    /// Replies that did not parse (garbage, truncated or unknown lines), since the driver
    /// started.
    pub malformed: u32,
    /// Commands the controller refused (`-`), since the driver started.
    pub rejected: u32,
    /// Times the port was lost and opened again, since the driver started.
    pub reconnects: u32,
}
