//! What the judges saw, from their topics: the last card on `sim/score`, every contact on
//! `sim/contacts` and the boat's true track on `sim/truth_nav`. A node, so a run's report gets
//! it under either executor, and on the judges' side of the line: the stack's summary
//! (`robotx::summary`) reads only the stack's topics.

use robotx_bus::{BusError, Context, Input, Node, NodeError, Setup, Trigger};
use robotx_msgs::{SimContact, SimScore, topic};
use std::sync::{Arc, Mutex, MutexGuard};
use std::time::Duration;

/// The true track is sampled this often, s.
pub const TRACK_EVERY_S: f64 = 0.5;

/// What the judges saw so far.
#[derive(Clone, Debug, Default)]
pub struct Judged {
    /// The last card.
    pub score: Option<SimScore>,
    /// Every contact, in order.
    pub contacts: Vec<SimContact>,
    /// The boat's true position every [`TRACK_EVERY_S`]: (time s, ENU m).
    pub track: Vec<(f64, [f64; 2])>,
}

/// The shared view of a [`JudgeView`]'s [`Judged`].
#[derive(Clone, Default)]
pub struct JudgedHandle(Arc<Mutex<Judged>>);

impl JudgedHandle {
    /// What was seen now (a poisoned lock still gives it).
    pub fn lock(&self) -> MutexGuard<'_, Judged> {
        self.0.lock().unwrap_or_else(|p| p.into_inner())
    }

    /// A copy of it.
    pub fn snapshot(&self) -> Judged {
        self.lock().clone()
    }
}

#[derive(Clone, Copy)]
struct Ports {
    score: Input<topic::Score>,
    contacts: Input<topic::Contacts>,
    truth: Input<topic::TruthNav>,
}

/// The node.
pub struct JudgeView {
    seen: JudgedHandle,
    ports: Option<Ports>,
}

impl JudgeView {
    /// A node and the handle to read what it sees.
    pub fn new() -> (Self, JudgedHandle) {
        let seen = JudgedHandle::default();
        (Self { seen: seen.clone(), ports: None }, seen)
    }
}

impl Node for JudgeView {
    fn name(&self) -> &str {
        "judge_view"
    }

    fn setup(&mut self, s: &mut Setup<'_>) -> Result<(), BusError> {
        // The card and contacts wake it; the truth is read at 10 Hz, within its queue depth.
        self.ports = Some(Ports {
            score: s.subscribe::<topic::Score>(Trigger::Wake)?,
            contacts: s.subscribe::<topic::Contacts>(Trigger::Wake)?,
            truth: s.subscribe::<topic::TruthNav>(Trigger::Poll)?,
        });
        s.period(Duration::from_millis(100));
        Ok(())
    }

    fn tick(&mut self, ctx: &mut Context<'_>) -> Result<(), NodeError> {
        let Some(p) = self.ports else { return Err("judge view not set up".into()) };
        let mut s = self.seen.lock();
        if let Some(m) = ctx.latest(&p.score) {
            s.score = Some(m);
        }
        ctx.read(&p.contacts, |m| s.contacts.push(*m));
        ctx.read(&p.truth, |m| {
            let t = m.stamp.secs_f64();
            if s.track.last().is_none_or(|p| t - p.0 >= TRACK_EVERY_S - 1e-3) {
                s.track.push((t, [m.pose.x, m.pose.y]));
            }
        });
        Ok(())
    }
}
