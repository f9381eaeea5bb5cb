//! The stack's side of a run's summary, from topics: a node that reads what the stack
//! publishes (task status and reports, tracks, gates, the pinger, the dock, the perception
//! counts) into a shared [`Seen`]. What the judges saw (the card, contacts, the true track)
//! comes from their own node, `robotx_sim::JudgeView`: this one reads no `sim/*` topic.
//!
//! A node and not LockStep taps, so the same summary comes out under Realtime.

use robotx_bus::{BusError, Context, Input, Node, NodeError, Setup, Trigger};
use robotx_msgs::{DockEstimate, Gate, PingerEstimate, TaskId, TaskReport, TaskState, TaskStatus, Track, topic};
use std::sync::{Arc, Mutex, MutexGuard};
use std::time::Duration;

/// A line of the run's progress: when, and what.
#[derive(Clone, Debug, PartialEq)]
pub struct Event {
    /// Simulated time, s.
    pub time_s: f64,
    /// The task.
    pub task: TaskId,
    /// Its new state.
    pub state: TaskState,
    /// Why.
    pub detail: String,
}

/// How much each part produced.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Counts {
    /// Lidar feature lists.
    pub feature_lists: u64,
    /// Colour votes.
    pub colour_votes: u64,
    /// Placard frames with a reading.
    pub placard_reads: u64,
    /// Acoustic bearings.
    pub bearings: u64,
    /// Complete light sequences.
    pub light_sequences: u64,
}

/// What the summary node has seen so far.
#[derive(Clone, Debug, Default)]
pub struct Seen {
    /// Tasks entered and ended, in order.
    pub events: Vec<Event>,
    states: Vec<(TaskId, TaskState)>,
    /// The tracker's last tracks.
    pub tracks: Vec<Track>,
    /// Every gate the tracker found, by id (last seen).
    pub gates: Vec<Gate>,
    /// The last pinger estimate.
    pub pinger: Option<PingerEstimate>,
    /// The last valid dock fit.
    pub dock: Option<DockEstimate>,
    /// Reports sent.
    pub reports: Vec<TaskReport>,
    /// Perception counts.
    pub counts: Counts,
    /// When the mission said it was through, s.
    pub done_at: Option<f64>,
}

impl Seen {
    fn status(&mut self, s: &TaskStatus) {
        let t = s.stamp.secs_f64();
        if s.task == TaskId::None {
            if s.state == TaskState::Done && self.done_at.is_none() {
                self.done_at = Some(t);
            }
            return;
        }
        let last = self.states.iter().rev().find(|(k, _)| *k == s.task).map(|x| x.1);
        if last != Some(s.state) {
            self.states.push((s.task, s.state));
            self.events.push(Event { time_s: t, task: s.task, state: s.state, detail: s.detail.as_str().to_owned() });
        }
    }

    fn gates(&mut self, l: &robotx_msgs::GateList) {
        for g in l.gates.iter() {
            match self.gates.iter_mut().find(|k| k.id == g.id) {
                Some(k) => *k = *g,
                None => self.gates.push(*g),
            }
        }
    }
}

/// The shared view of a [`SummaryNode`]'s [`Seen`].
#[derive(Clone, Default)]
pub struct SummaryHandle(Arc<Mutex<Seen>>);

impl SummaryHandle {
    /// The summary now (a poisoned lock still gives what was seen).
    pub fn lock(&self) -> MutexGuard<'_, Seen> {
        self.0.lock().unwrap_or_else(|p| p.into_inner())
    }

    /// A copy of the summary now.
    pub fn snapshot(&self) -> Seen {
        self.lock().clone()
    }
}

#[derive(Clone, Copy)]
struct Ports {
    status: Input<topic::TaskStatus>,
    reports: Input<topic::TaskReport>,
    tracks: Input<topic::Tracks>,
    gates: Input<topic::Gates>,
    pinger: Input<topic::Pinger>,
    dock: Input<topic::Dock>,
    features: Input<topic::LidarFeatures>,
    colours: Input<topic::Colours>,
    placards: Input<topic::Placards>,
    bearings: Input<topic::Bearing>,
    light: Input<topic::LightSequence>,
}

/// The node.
pub struct SummaryNode {
    seen: SummaryHandle,
    ports: Option<Ports>,
}

impl SummaryNode {
    /// A node and the handle to read what it sees.
    pub fn new() -> (Self, SummaryHandle) {
        let seen = SummaryHandle::default();
        (Self { seen: seen.clone(), ports: None }, seen)
    }
}

impl Node for SummaryNode {
    fn name(&self) -> &str {
        "summary"
    }

    fn setup(&mut self, s: &mut Setup<'_>) -> Result<(), BusError> {
        // Events and reports wake it, so none is late; the rest is read at 10 Hz, within
        // every topic's queue depth.
        self.ports = Some(Ports {
            status: s.subscribe::<topic::TaskStatus>(Trigger::Wake)?,
            reports: s.subscribe::<topic::TaskReport>(Trigger::Wake)?,
            tracks: s.subscribe::<topic::Tracks>(Trigger::Poll)?,
            gates: s.subscribe::<topic::Gates>(Trigger::Poll)?,
            pinger: s.subscribe::<topic::Pinger>(Trigger::Poll)?,
            dock: s.subscribe::<topic::Dock>(Trigger::Poll)?,
            features: s.subscribe::<topic::LidarFeatures>(Trigger::Poll)?,
            colours: s.subscribe::<topic::Colours>(Trigger::Poll)?,
            placards: s.subscribe::<topic::Placards>(Trigger::Poll)?,
            bearings: s.subscribe::<topic::Bearing>(Trigger::Poll)?,
            light: s.subscribe::<topic::LightSequence>(Trigger::Poll)?,
        });
        s.period(Duration::from_millis(100));
        Ok(())
    }

    fn tick(&mut self, ctx: &mut Context<'_>) -> Result<(), NodeError> {
        let Some(p) = self.ports else { return Err("summary node not set up".into()) };
        let mut s = self.seen.lock();
        let s = &mut *s;
        ctx.read(&p.status, |m| s.status(m));
        ctx.read(&p.reports, |m| s.reports.push(*m));
        if let Some(m) = ctx.latest(&p.tracks) {
            s.tracks = m.tracks.as_slice().to_vec();
        }
        ctx.read(&p.gates, |m| s.gates(m));
        if let Some(m) = ctx.latest(&p.pinger) {
            s.pinger = Some(m);
        }
        ctx.read(&p.dock, |m| {
            if m.valid {
                s.dock = Some(*m);
            }
        });
        s.counts.feature_lists += ctx.read(&p.features, |_| {}) as u64;
        ctx.read(&p.colours, |m| s.counts.colour_votes += m.votes.len() as u64);
        ctx.read(&p.placards, |m| s.counts.placard_reads += u64::from(!m.detections.is_empty()));
        s.counts.bearings += ctx.read(&p.bearings, |_| {}) as u64;
        s.counts.light_sequences += ctx.read(&p.light, |_| {}) as u64;
        Ok(())
    }
}
