//! The judge: scores the five tasks from what the simulator feeds it each step (the boat's true
//! pose, debounced contacts) and what the boat reports. Pure logic, no physics. The rules, after
//! the RobotX rules and VRX's scoring plugins, are written out in `crates/sim/README.md`
//! ("Judge rules"); in short:
//!
//! - Every task's clock starts at time 0 (the run's start) unless the boat enters the task: its
//!   status turning `Active` ([`Judge::status`], only the change counts, not the 1 Hz repeats)
//!   or [`Judge::start_task`] restarts it; events (steps, contacts, reports) outside
//!   `[start, start + time_limit]` are ignored.
//! - Every contact attributed to a task costs [`JudgeConfig::contact_penalty`]; no task scores
//!   below 0.
//! - Navigation: +10 per gate passed in order and direction (red to starboard), +1 for all.
//! - Acoustic: the last report's horizontal error: 20 points up to 3 m, linear to 0 at 10 m; +10
//!   for the colour of the buoy closest to the pinger.
//! - Docking: the hull footprint inside a bay's inner zone for the dwell (10 s): +15, +5 more in
//!   the target's bay.
//! - Light buoy: +10 when the first report's sequence is the one shown.
//! - Obstacles: +10 in through the gate of the entry colour, +10 out through the exit colour's.

use robotx_msgs::{TaskId, TaskReport, TaskState};

use crate::catalogue::{Catalogue, CatalogueError};
use crate::course::{ColourGate, Course};
use robotx_msgs::Pose2;

mod geom;
mod scorecard;
mod tasks;
pub mod view;

use geom::{GateLine, WorldRect};
pub use scorecard::{Scorecard, TaskScore, task_key};
use tasks::{Acoustic, Docking, Light, Navigation, Obstacles};
pub use tasks::{
    DOCK_ANY_POINTS, DOCK_RIGHT_POINTS, GATE_POINTS, LIGHT_POINTS, NAVIGATION_BONUS, OBSTACLE_GATE_POINTS,
    PINGER_COLOUR_POINTS, PINGER_FULL_M, PINGER_POINTS, PINGER_ZERO_M,
};
pub use view::{JudgeView, Judged, JudgedHandle};

/// Why a judge could not be set up.
#[derive(Debug, thiserror::Error)]
pub enum JudgeError {
    /// The embedded catalogue is invalid.
    #[error(transparent)]
    Catalogue(#[from] CatalogueError),
    /// The docking task's dock is not a catalogue kind with bays.
    #[error("docking task's dock kind `{0}` has no bays in the catalogue")]
    NoBays(String),
}

/// How the judge measures.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct JudgeConfig {
    /// The hull footprint, length and beam, m: a rectangle centred on the boat's pose (the
    /// WAM-V's bounding box, 5.0 x 2.49 m).
    pub hull_size_m: [f64; 2],
    /// Points taken per contact.
    pub contact_penalty: f64,
    /// How long the footprint must stay in one bay's inner zone to dock, s.
    pub dock_dwell_s: f64,
    /// The inner zone is the bay (depth x clear width) less this margin on every side, m.
    pub dock_margin_m: f64,
}

impl Default for JudgeConfig {
    fn default() -> Self {
        JudgeConfig { hull_size_m: [5.0, 2.49], contact_penalty: 3.0, dock_dwell_s: 10.0, dock_margin_m: 0.2 }
    }
}

/// A contact between the boat and an object, already debounced: each event is one contact.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ContactEvent {
    /// When, s.
    pub time_s: f64,
    /// The object, an index into [`Course::placed`] (for the notes).
    pub object: usize,
    /// The task it counts against; `None` (or `TaskId::None`): no task, not scored.
    pub in_task: Option<TaskId>,
    /// Where on the hull and how the boat was moving, for the note (what a team needs to
    /// tell a late turn from a stern swinging into a buoy).
    pub how: Option<ContactHow>,
}

/// The boat at a contact: the object's centre in the boat's frame and the boat's motion.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ContactHow {
    /// The object's centre ahead of the boat's centre, m (negative: astern).
    pub ahead_m: f64,
    /// The object's centre to port of the centre line, m (negative: starboard).
    pub port_m: f64,
    /// Speed ahead through the body frame, m/s.
    pub surge_m_s: f64,
    /// Yaw rate, counter-clockwise, rad/s.
    pub yaw_rate: f64,
}

impl ContactHow {
    /// The object at `object` (ENU m) from the boat at `boat` moving at `surge_m_s` and
    /// turning at `yaw_rate`.
    pub fn new(boat: Pose2, object: [f64; 2], surge_m_s: f64, yaw_rate: f64) -> Self {
        let (dx, dy) = (object[0] - boat.x, object[1] - boat.y);
        let (s, c) = boat.yaw.sin_cos();
        ContactHow { ahead_m: c * dx + s * dy, port_m: -s * dx + c * dy, surge_m_s, yaw_rate }
    }
}

/// Within this of the boat's centre, fore or aft, a contact is amidships, m: the middle half
/// of the WAM-V's 4.9 m hull.
pub const AMIDSHIPS_M: f64 = 1.2;

impl std::fmt::Display for ContactHow {
    /// `stern, port side, 0.69 m/s ahead, turning to starboard at 18 deg/s`; bow and stern lie
    /// beyond [`AMIDSHIPS_M`], and under 3 deg/s the boat is steady.
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let part = match self.ahead_m {
            a if a > AMIDSHIPS_M => "bow",
            a if a < -AMIDSHIPS_M => "stern",
            _ => "amidships",
        };
        let side = if self.port_m >= 0.0 { "port" } else { "starboard" };
        let rate = self.yaw_rate.to_degrees();
        write!(f, "{part}, {side} side, {:.2} m/s ahead, ", self.surge_m_s)?;
        if rate.abs() < 3.0 {
            write!(f, "steady")
        } else {
            let way = if rate > 0.0 { "port" } else { "starboard" };
            write!(f, "turning to {way} at {:.0} deg/s", rate.abs())
        }
    }
}

/// Scores one run of a course. Feed it every step with [`Judge::observe`] and every report with
/// [`Judge::report`]; read the result with [`Judge::scorecard`] at any time.
#[derive(Clone, Debug)]
pub struct Judge {
    config: JudgeConfig,
    last: Option<[f64; 2]>,
    navigation: Navigation,
    acoustic: Acoustic,
    docking: Docking,
    light: Light,
    obstacles: Obstacles,
    /// The last state each task's status said, by `TaskId` index.
    states: [Option<TaskState>; 6],
}

impl Judge {
    /// A judge for `course`, with the embedded catalogue (for default colours and the dock's bays).
    pub fn new(course: &Course, config: JudgeConfig) -> Result<Self, JudgeError> {
        Self::with_catalogue(course, &Catalogue::robotx()?, config)
    }

    /// A judge for `course` with its objects' kinds from `catalogue`.
    pub fn with_catalogue(course: &Course, catalogue: &Catalogue, config: JudgeConfig) -> Result<Self, JudgeError> {
        let t = &course.tasks;
        let nav_gates =
            t.navigation.gates.iter().map(|g| GateLine::new(g.red.position_m, g.green.position_m)).collect();
        let closest = t.acoustic.closest_buoy().and_then(|i| t.acoustic.buoys.get(i)).map(|b| b.colour_in(catalogue));
        let dock = &t.docking.dock;
        let bays = catalogue
            .get(&dock.kind)
            .and_then(|k| k.dock.as_ref())
            .map(|d| &d.bays)
            .ok_or_else(|| JudgeError::NoBays(dock.kind.clone()))?;
        let (s, c) = dock.yaw_rad.sin_cos();
        let m = config.dock_margin_m;
        let zones = bays
            .iter()
            .map(|b| {
                let [bx, by] = b.centre_m;
                WorldRect {
                    centre: [dock.position_m[0] + c * bx - s * by, dock.position_m[1] + s * bx + c * by],
                    half: [b.depth_m / 2.0 - m, b.clear_width_m / 2.0 - m],
                    yaw: dock.yaw_rad,
                }
            })
            .collect();
        let colour_gates = |gates: &[ColourGate]| -> Vec<_> {
            gates
                .iter()
                .map(|g| (GateLine::new(g.right.position_m, g.left.position_m), g.left.colour_in(catalogue)))
                .collect()
        };
        let o = &t.obstacles;
        Ok(Judge {
            config,
            last: None,
            navigation: Navigation::new(t.navigation.time_limit_s, nav_gates),
            acoustic: Acoustic::new(t.acoustic.time_limit_s, t.acoustic.pinger.position_m, closest),
            docking: Docking::new(t.docking.time_limit_s, zones, t.docking.target_bay(), config.dock_dwell_s),
            light: Light::new(t.light_buoy.time_limit_s, t.light_buoy.sequence.clone()),
            obstacles: Obstacles::new(
                o.time_limit_s,
                (o.entry_colour, colour_gates(&o.entry_gates)),
                (o.exit_colour, colour_gates(&o.exit_gates)),
            ),
            states: [None; 6],
        })
    }

    /// A task status at `time_s`: the change to `Active` enters the task and starts its clock
    /// ([`Judge::start_task`]); a repeat of the same state changes nothing, so the status sent
    /// every second never restarts a window.
    pub fn status(&mut self, task: TaskId, state: TaskState, time_s: f64) {
        let k = task as usize;
        let Some(last) = self.states.get_mut(k) else { return };
        let was = last.replace(state);
        if state == TaskState::Active && was != Some(TaskState::Active) {
            self.start_task(task, time_s);
        }
    }

    /// Starts (or restarts) `task`'s clock at `time_s`: its window becomes `[time_s, time_s +
    /// time_limit]`. Events already scored stay scored. `TaskId::None` and a non-finite time
    /// are ignored.
    pub fn start_task(&mut self, task: TaskId, time_s: f64) {
        if let Some(b) = self.base_mut(task)
            && time_s.is_finite()
        {
            b.window.start_s = time_s;
            b.notes.push(format!("started at {time_s:.2} s"));
        }
    }

    /// One simulator step at `time_s`: the boat's true pose and the contacts since the last step.
    /// Gate crossings use the step from the previous pose to this one; a non-finite pose or time
    /// is skipped.
    pub fn observe(&mut self, time_s: f64, boat: Pose2, contacts: &[ContactEvent]) {
        for c in contacts {
            if let Some(b) = c.in_task.and_then(|t| self.base_mut(t)) {
                b.contact(c.time_s, c.object, c.how);
            }
        }
        if !(time_s.is_finite() && boat.x.is_finite() && boat.y.is_finite() && boat.yaw.is_finite()) {
            return;
        }
        let p = [boat.x, boat.y];
        if let Some(from) = self.last {
            self.navigation.step(time_s, from, p);
            self.obstacles.step(time_s, from, p);
        }
        self.docking.step(time_s, &WorldRect::footprint(boat, self.config.hull_size_m));
        self.last = Some(p);
    }

    /// A report to the judges at `time_s`, routed by `report.task`: the acoustic task keeps the
    /// last one in its window, the light buoy the first; docking reports are noted only.
    pub fn report(&mut self, time_s: f64, report: &TaskReport) {
        match report.task {
            TaskId::Acoustic => self.acoustic.report(time_s, report),
            TaskId::Docking => self.docking.report(time_s, report),
            TaskId::LightBuoy => self.light.report(time_s, report),
            TaskId::Navigation | TaskId::Obstacles | TaskId::None => {}
        }
    }

    /// The scores so far, the five tasks in order.
    pub fn scorecard(&self) -> Scorecard {
        let p = self.config.contact_penalty;
        Scorecard::new(vec![
            self.navigation.score(p),
            self.acoustic.score(p),
            self.docking.score(p),
            self.light.score(p),
            self.obstacles.score(p),
        ])
    }

    fn base_mut(&mut self, task: TaskId) -> Option<&mut tasks::Base> {
        match task {
            TaskId::Navigation => Some(&mut self.navigation.base),
            TaskId::Acoustic => Some(&mut self.acoustic.base),
            TaskId::Docking => Some(&mut self.docking.base),
            TaskId::LightBuoy => Some(&mut self.light.base),
            TaskId::Obstacles => Some(&mut self.obstacles.base),
            TaskId::None => None,
        }
    }
}

#[cfg(test)]
mod tests;
