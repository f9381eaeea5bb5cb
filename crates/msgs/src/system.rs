//! System health: heartbeats, the e-stop chain, executor statistics.

use crate::fixed::FixedStr;
use crate::time::Stamp;
use iceoryx2_bb_derive_macros::ZeroCopySend;
use iceoryx2_bb_elementary_traits::zero_copy_send::ZeroCopySend;
use schemars::JsonSchema;
use serde::{Deserialize, Serialize};

/// The vehicle's control state (as the judges' heartbeat reports it).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, ZeroCopySend, Serialize, Deserialize, JsonSchema)]
#[repr(C)]
pub enum VehicleState {
    /// E-stopped: motors off.
    #[default]
    Killed,
    /// Under manual control.
    Manual,
    /// Autonomous.
    Auto,
}

/// A liveness message, on `system/heartbeat` (the shore link's and each process's).
#[derive(Clone, Copy, Debug, Default, PartialEq, ZeroCopySend, Serialize, Deserialize, JsonSchema)]
#[repr(C)]
pub struct Heartbeat {
    /// Time, ns.
    pub stamp: Stamp,
    /// Monotonic counter of the sender.
    pub seq: u64,
    /// Sender.
    pub source: FixedStr<32>,
    /// Vehicle state as the sender sees it.
    pub state: VehicleState,
}

/// Where an e-stop came from.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, ZeroCopySend, Serialize, Deserialize, JsonSchema)]
#[repr(C)]
pub enum EStopSource {
    /// Not engaged / unknown.
    #[default]
    None,
    /// A button on the boat.
    Onboard,
    /// The operator control unit's radio.
    Ocu,
    /// The shore console.
    Shore,
    /// A watchdog (lost heartbeat or commands).
    Watchdog,
    /// Software (a node detected a fault).
    Software,
}

/// E-stop state, on `system/estop`: published on every change and at 2 Hz.
#[derive(Clone, Copy, Debug, Default, PartialEq, ZeroCopySend, Serialize, Deserialize, JsonSchema)]
#[repr(C)]
pub struct EStop {
    /// Time, ns.
    pub stamp: Stamp,
    /// True = motors must be off.
    pub engaged: bool,
    /// Who engaged it.
    pub source: EStopSource,
    /// Why.
    pub reason: FixedStr<64>,
}

/// An executor's statistics for one node, on `system/health`, once a second per node.
#[derive(Clone, Copy, Debug, Default, PartialEq, ZeroCopySend, Serialize, Deserialize, JsonSchema)]
#[repr(C)]
pub struct NodeHealth {
    /// Time, ns.
    pub stamp: Stamp,
    /// Node name.
    pub node: FixedStr<32>,
    /// Ticks run.
    pub ticks: u64,
    /// Ticks that started later than the node's deadline after they were due.
    pub deadline_misses: u64,
    /// Times a watched input stayed silent past its deadline.
    pub input_timeouts: u64,
    /// Ticks that returned an error.
    pub errors: u64,
    /// Messages dropped (publish failures, full queues, decode errors).
    pub dropped: u64,
    /// Longest tick, ns.
    pub max_tick_ns: u64,
    /// Last tick's duration, ns.
    pub last_tick_ns: u64,
    /// Median tick duration over the last ticks (the executor's window), ns.
    pub tick_p50_ns: u64,
    /// 99th-percentile tick duration over the same window, ns.
    pub tick_p99_ns: u64,
    /// Ages the node reported (`Context::observe_age`: for the e-stop chain, the age of the
    /// lidar scan behind each thrust command it passed on, scan-to-thrust); 0: none.
    pub ages: u64,
    /// Median reported age over the executor's window, ns.
    pub age_p50_ns: u64,
    /// 99th-percentile reported age over the window, ns.
    pub age_p99_ns: u64,
    /// Largest reported age of the run, ns.
    pub age_max_ns: u64,
    /// Scheduling settings of the executor's config (`cpus`, `rt_priority`) the OS refused:
    /// the node runs, with the default affinity or policy.
    pub sched_refused: u64,
    /// Times the supervisor restarted the node after a panic.
    pub restarts: u64,
    /// Ticks that ran past the node's stall limit (detected while still running).
    pub stalls: u64,
}

/// What the supervisor saw happen to a node.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, ZeroCopySend, Serialize, Deserialize, JsonSchema)]
#[repr(C)]
pub enum NodeEventKind {
    /// Nothing (the default of an empty message).
    #[default]
    None,
    /// A tick panicked; the node's instance is gone.
    Panicked,
    /// A fresh instance was set up and runs again.
    Restarted,
    /// Too many restarts within the window, or no way to make a fresh instance: the node
    /// stays down and its consumers go on without it.
    GaveUp,
    /// A tick has run past the node's stall limit and is still running.
    Stalled,
    /// A stalled tick returned.
    Recovered,
}

/// A supervision event, on `system/events`: logged and published the moment it happens.
#[derive(Clone, Copy, Debug, Default, PartialEq, ZeroCopySend, Serialize, Deserialize, JsonSchema)]
#[repr(C)]
pub struct NodeEvent {
    /// Time, ns (the run's clock).
    pub stamp: Stamp,
    /// The node.
    pub node: FixedStr<32>,
    /// What happened.
    pub kind: NodeEventKind,
    /// Restarts of this node so far.
    pub restarts: u32,
    /// How long the tick had run (`Stalled`, `Recovered`), or the back-off before the restart
    /// (`Panicked`), ns.
    pub duration_ns: u64,
    /// The panic's message, or why the supervisor gave up.
    pub detail: FixedStr<96>,
}
