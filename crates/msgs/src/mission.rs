//! Task status and reports.

use crate::fixed::FixedStr;
use crate::geo::Point2;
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

/// A task's state, on `mission/status`, whenever it changes and at 1 Hz.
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
