//! Task status and reports.

use crate::fixed::{FixedStr, FixedVec};
use crate::geo::{GeoOrigin, Point2, Region};
use crate::perception::{Colour, Shape};
use crate::time::Stamp;
use iceoryx2_bb_derive_macros::ZeroCopySend;
use iceoryx2_bb_elementary_traits::zero_copy_send::ZeroCopySend;
use schemars::JsonSchema;
use serde::{Deserialize, Serialize};

/// The five RobotX 2014 tasks.
#[derive(
    Clone, Copy, Debug, Default, PartialEq, Eq, Hash, PartialOrd, Ord, ZeroCopySend, Serialize, Deserialize, JsonSchema,
)]
#[repr(C)]
pub enum TaskId {
    /// Between tasks.
    #[default]
    None,
    /// Task 1: navigate two buoy gates.
    Navigation,
    /// Task 2: locate the pinger and the colour of the closest buoy.
    Acoustic,
    /// Task 3: identify the placard and dock.
    Docking,
    /// Task 4: report the light-buoy sequence.
    LightBuoy,
    /// Task 5: obstacle field through coloured gates.
    Obstacles,
}

/// Progress of a task.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, ZeroCopySend, Serialize, Deserialize, JsonSchema)]
#[repr(C)]
pub enum TaskState {
    /// Not started.
    #[default]
    Pending,
    /// Under way.
    Active,
    /// Finished and reported.
    Done,
    /// Given up (timeout or error), see `detail`.
    Failed,
    /// Skipped by plan or operator.
    Skipped,
}

/// A task's state, on `mission/status`, whenever it changes and at 1 Hz. A status of
/// `TaskId::None` is the mission's own: `Active` while it runs, `Done` once every task of its
/// plan has ended (the simulator may stop the run then).
#[derive(Clone, Copy, Debug, Default, PartialEq, ZeroCopySend, Serialize, Deserialize, JsonSchema)]
#[repr(C)]
pub struct TaskStatus {
    /// Time, ns.
    pub stamp: Stamp,
    /// The task.
    pub task: TaskId,
    /// Its state.
    pub state: TaskState,
    /// Progress 0..1.
    pub progress: f32,
    /// What it is doing or why it stopped.
    pub detail: FixedStr<96>,
}

/// A task report to the judges, on `mission/report`. Fields a task does not use stay default.
#[derive(Clone, Copy, Debug, Default, PartialEq, ZeroCopySend, Serialize, Deserialize, JsonSchema)]
#[repr(C)]
pub struct TaskReport {
    /// Time, ns.
    pub stamp: Stamp,
    /// The task.
    pub task: TaskId,
    /// Position (pinger), ENU m.
    pub position: Point2,
    /// Latitude of `position`, degrees.
    pub lat_deg: f64,
    /// Longitude of `position`, degrees.
    pub lon_deg: f64,
    /// Colour (closest buoy to the pinger).
    pub colour: Colour,
    /// Placard symbol (docking).
    pub shape: Shape,
    /// Bay index docked in (docking), 0-based; -1 when none.
    pub bay: i32,
    /// Light sequence.
    pub sequence: [Colour; 3],
    /// Confidence 0..1 (0 = a guess).
    pub confidence: f32,
    /// Free text for the judges.
    pub text: FixedStr<64>,
}

/// One task as the judges announce it.
#[derive(Clone, Copy, Debug, Default, PartialEq, ZeroCopySend, Serialize, Deserialize, JsonSchema)]
#[repr(C)]
pub struct TaskBrief {
    /// The task.
    pub task: TaskId,
    /// Where it is: a region of the judges' map, tens of metres across (never an object's
    /// position).
    pub area: Region,
    /// Its time limit from the moment it is entered (its status turns `Active`), s.
    pub time_limit_s: f64,
}

/// The course announcement, on `mission/briefing`: what a team is told on the day, and no more.
/// The judges (the simulator, or the RoboCommand link) publish it at the start and again every
/// second, as a retained message would be.
#[derive(Clone, Copy, Debug, Default, PartialEq, ZeroCopySend, Serialize, Deserialize, JsonSchema)]
#[repr(C)]
pub struct Briefing {
    /// Time, ns.
    pub stamp: Stamp,
    /// The course's name.
    pub course: FixedStr<32>,
    /// The geodetic origin of the local ENU frame.
    pub origin: GeoOrigin,
    /// The course boundary, counter-clockwise, ENU m.
    pub boundary: FixedVec<Point2, 16>,
    /// The whole run's time, s.
    pub run_time_s: f64,
    /// The tasks, in the judges' numbering (navigation first).
    pub tasks: FixedVec<TaskBrief, 5>,
    /// Task 1: the colour of the gate buoys to leave to port.
    pub gate_left: Colour,
    /// Task 1: the colour to leave to starboard.
    pub gate_right: Colour,
    /// Task 2: the pinger's frequency, Hz.
    pub pinger_hz: f64,
    /// Task 3: the symbol of the bay to dock in.
    pub dock_symbol: Shape,
    /// Task 3: how long the hull must stay inside the bay to count as docked, s.
    pub dock_dwell_s: f64,
    /// Task 5: the colour of the gate to enter the field by.
    pub entry_colour: Colour,
    /// Task 5: the colour of the gate to leave by.
    pub exit_colour: Colour,
    /// Task 5: the region holding the entry gates.
    pub entry_area: Region,
    /// Task 5: the region holding the exit gates.
    pub exit_area: Region,
}

impl Briefing {
    /// The announcement of `task`, if it is on the course.
    pub fn task(&self, task: TaskId) -> Option<&TaskBrief> {
        self.tasks.iter().find(|t| t.task == task)
    }

    /// The boundary's corners as pairs.
    pub fn boundary_m(&self) -> Vec<[f64; 2]> {
        self.boundary.iter().map(|p| [p.x, p.y]).collect()
    }
}

/// Where the light buoy is, for the light-sequence detector to watch, on
/// `mission/light_target`: the mission finds the buoy among the tracks and says so.
#[derive(Clone, Copy, Debug, Default, PartialEq, ZeroCopySend, Serialize, Deserialize, JsonSchema)]
#[repr(C)]
pub struct LightTarget {
    /// Time, ns.
    pub stamp: Stamp,
    /// False: nothing to watch (the detector idles).
    pub valid: bool,
    /// The buoy's position, ENU m.
    pub position: Point2,
    /// The track it comes from.
    pub track_id: u32,
}
