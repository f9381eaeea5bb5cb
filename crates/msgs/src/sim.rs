//! Simulator ground truth: what the simulator knows and sensors only estimate. Tests compare
//! perception and navigation against these; nothing on the boat may subscribe to them.

use crate::fixed::{FixedStr, FixedVec};
use crate::geo::Point2;
use crate::perception::Colour;
use crate::time::Stamp;
use iceoryx2_bb_derive_macros::ZeroCopySend;
use iceoryx2_bb_elementary_traits::zero_copy_send::ZeroCopySend;
use schemars::JsonSchema;
use serde::{Deserialize, Serialize};

/// Most objects in one truth list.
pub const MAX_TRUTH_OBJECTS: usize = 128;

/// One course object as the simulator has it.
#[derive(Clone, Copy, Debug, Default, PartialEq, ZeroCopySend, Serialize, Deserialize, JsonSchema)]
#[repr(C)]
pub struct TruthObject {
    /// Index in the course's object list (stable for the run).
    pub id: u32,
    /// Catalogue kind, e.g. `marker_buoy`.
    pub kind: FixedStr<24>,
    /// Colour.
    pub colour: Colour,
    /// Position, ENU m.
    pub position: Point2,
    /// Yaw, rad.
    pub yaw: f64,
}

/// Every course object, on `sim/objects`.
#[derive(Clone, Copy, Debug, Default, PartialEq, ZeroCopySend, Serialize, Deserialize, JsonSchema)]
#[repr(C)]
pub struct TruthObjects {
    /// Time, ns.
    pub stamp: Stamp,
    /// The objects.
    pub objects: FixedVec<TruthObject, MAX_TRUTH_OBJECTS>,
}

/// A hull contact with a course object (debounced), on `sim/contacts`.
#[derive(Clone, Copy, Debug, Default, PartialEq, ZeroCopySend, Serialize, Deserialize, JsonSchema)]
#[repr(C)]
pub struct SimContact {
    /// Time of first touch, ns.
    pub stamp: Stamp,
    /// Index in the course's object list.
    pub object: u32,
    /// Catalogue kind.
    pub kind: FixedStr<24>,
    /// The object's position at the contact, ENU m.
    pub position: Point2,
}

/// Most objects in one [`LidarHits`].
pub const MAX_LIDAR_HIT_OBJECTS: usize = 64;

/// How many points of one lidar scan fell on one object.
#[derive(Clone, Copy, Debug, Default, PartialEq, ZeroCopySend, Serialize, Deserialize, JsonSchema)]
#[repr(C)]
pub struct ObjectLidarHits {
    /// Index in the course's object list.
    pub object: u32,
    /// Points on it.
    pub points: u32,
    /// Bit `r` set when ring `r` hit it.
    pub rings: u32,
}

/// The ground truth of one simulated lidar scan: which objects its beams hit, on `sim/lidar_hits`
/// (same `seq` and `stamp` as the scan on `sensors/lidar`). Water and shore points are counted.
#[derive(Clone, Copy, Debug, Default, PartialEq, ZeroCopySend, Serialize, Deserialize, JsonSchema)]
#[repr(C)]
pub struct LidarHits {
    /// The scan's first-firing time, ns.
    pub stamp: Stamp,
    /// The scan's `seq`.
    pub seq: u64,
    /// Points off the water.
    pub water_points: u32,
    /// Points off the shore.
    pub shore_points: u32,
    /// Objects hit, by index.
    pub objects: FixedVec<ObjectLidarHits, MAX_LIDAR_HIT_OBJECTS>,
}

/// Most tasks in one [`SimScore`].
pub const MAX_SCORE_TASKS: usize = 8;

/// One task's line of the judge's scorecard.
#[derive(Clone, Copy, Debug, Default, PartialEq, ZeroCopySend, Serialize, Deserialize, JsonSchema)]
#[repr(C)]
pub struct TaskScoreLine {
    /// The task.
    pub task: crate::mission::TaskId,
    /// Points, >= 0.
    pub score: f64,
    /// The most it can score.
    pub max: f64,
    /// Contacts counted against it.
    pub contacts: u32,
    /// Why it scored what it did, one note a line, in event order (cut at capacity, the cut
    /// marked with a last line `...`).
    pub notes: FixedStr<1000>,
}

/// The judge's scorecard now, on `sim/score`: whenever it changes, and every second.
#[derive(Clone, Copy, Debug, Default, PartialEq, ZeroCopySend, Serialize, Deserialize, JsonSchema)]
#[repr(C)]
pub struct SimScore {
    /// Simulated time of the card, ns.
    pub stamp: Stamp,
    /// The tasks, in task order.
    pub tasks: FixedVec<TaskScoreLine, MAX_SCORE_TASKS>,
    /// Sum of the scores.
    pub total: f64,
    /// Sum of the maxima.
    pub max_total: f64,
}
