//! The mission on the bus. In: `mission/briefing`, the navigation, `tracking/features`,
//! `tracking/gates`, `acoustic/pinger`, `perception/placards`, `perception/light_sequence`,
//! `perception/dock`, `helm/decision`. Out: `helm/command` every tick, `mission/status`,
//! `mission/report`, `mission/light_target`. It never reads a `sim/*` topic: the judges'
//! announcement and the stack's own perception are all it knows.

use crate::mission::{Mission, MissionOutput};
use crate::plan::MissionPlan;
use crate::world::World;
use robotx_bus::{BusError, Context, Input, Node, NodeError, Output, Setup, Trigger};
use robotx_msgs::{HelmCommand, HelmGoal, Stamp, topic};
use robotx_nav::{NavPorts, NavSource};
use std::time::Duration;

#[derive(Clone, Copy)]
struct Ports {
    briefing: Input<topic::Briefing>,
    nav: NavPorts,
    tracks: Input<topic::Tracks>,
    gates: Input<topic::Gates>,
    pinger: Input<topic::Pinger>,
    placards: Input<topic::Placards>,
    light: Input<topic::LightSequence>,
    dock: Input<topic::Dock>,
    decision: Input<topic::HelmDecision>,
    command: Output<topic::HelmCommand>,
    status: Output<topic::TaskStatus>,
    report: Output<topic::TaskReport>,
    light_target: Output<topic::LightTarget>,
}

/// A line for the operator, with the run time it happened at.
pub type Event = (Stamp, String);

/// The mission node.
pub struct MissionNode {
    mission: Mission,
    world: World,
    period: Duration,
    ports: Option<Ports>,
    seq: u32,
    key: Option<u64>,
    events: Vec<Event>,
}

impl MissionNode {
    /// A node running `plan`, ticking every `period`.
    pub fn new(plan: MissionPlan, period: Duration) -> Self {
        Self {
            mission: Mission::new(plan),
            world: World::new(NavSource::new()),
            period,
            ports: None,
            seq: 0,
            key: None,
            events: Vec::new(),
        }
    }

    /// The mission.
    pub fn mission(&self) -> &Mission {
        &self.mission
    }

    /// Operator lines since the last call.
    pub fn take_events(&mut self) -> Vec<Event> {
        std::mem::take(&mut self.events)
    }
}

impl Node for MissionNode {
    fn name(&self) -> &str {
        "mission"
    }

    fn setup(&mut self, s: &mut Setup<'_>) -> Result<(), BusError> {
        self.ports = Some(Ports {
            briefing: s.subscribe::<topic::Briefing>(Trigger::Poll)?,
            nav: NavPorts::setup(s)?,
            tracks: s.subscribe::<topic::Tracks>(Trigger::Poll)?,
            gates: s.subscribe::<topic::Gates>(Trigger::Poll)?,
            pinger: s.subscribe::<topic::Pinger>(Trigger::Poll)?,
            placards: s.subscribe::<topic::Placards>(Trigger::Poll)?,
            light: s.subscribe::<topic::LightSequence>(Trigger::Poll)?,
            dock: s.subscribe::<topic::Dock>(Trigger::Poll)?,
            decision: s.subscribe::<topic::HelmDecision>(Trigger::Poll)?,
            command: s.publish::<topic::HelmCommand>()?,
            status: s.publish::<topic::TaskStatus>()?,
            report: s.publish::<topic::TaskReport>()?,
            light_target: s.publish::<topic::LightTarget>()?,
        });
        s.period(self.period);
        Ok(())
    }

    fn tick(&mut self, ctx: &mut Context<'_>) -> Result<(), NodeError> {
        let Some(p) = self.ports else { return Err("mission node not set up".into()) };
        let now = ctx.now();
        let w = &mut self.world;
        w.now = now;
        if let Some(b) = ctx.latest(&p.briefing) {
            w.briefing = Some(b);
        }
        p.nav.read(ctx, &mut w.nav);
        w.pose = w.nav.pose();
        if let Some(t) = ctx.latest(&p.tracks) {
            w.on_tracks(&t);
        }
        if let Some(g) = ctx.latest(&p.gates) {
            w.on_gates(&g);
        }
        if let Some(e) = ctx.latest(&p.pinger) {
            w.pinger = Some(e);
        }
        ctx.read(&p.dock, |d| w.on_dock(d));
        ctx.read(&p.placards, |d| w.on_placards(d));
        ctx.read(&p.light, |l| w.on_light(l));
        if let Some(d) = ctx.latest(&p.decision) {
            w.decision = Some(d);
        }
        let reached = match (self.key, w.decision) {
            (Some(k), Some(d)) if d.seq == self.seq && d.goal_reached => Some(k),
            _ => None,
        };
        let mut out = MissionOutput::default();
        self.mission.tick(now, &self.world, reached, &mut out);
        let cmd = match out.helm {
            Some(o) => {
                if self.key != Some(o.key) {
                    self.key = Some(o.key);
                    self.seq = self.seq.wrapping_add(1).max(1);
                }
                HelmCommand { stamp: now, seq: self.seq, ..o.cmd }
            }
            None => {
                if self.key.is_some() {
                    self.key = None;
                    self.seq = self.seq.wrapping_add(1).max(1);
                }
                HelmCommand { stamp: now, seq: self.seq, goal: HelmGoal::Idle, avoid: true, ..Default::default() }
            }
        };
        if self.world.briefing.is_some() {
            ctx.publish(&p.command, &cmd);
        }
        for s in &out.statuses {
            ctx.publish(&p.status, s);
        }
        for r in &out.reports {
            ctx.publish(&p.report, r);
        }
        if let Some(t) = &out.light_target {
            ctx.publish(&p.light_target, t);
        }
        self.events.extend(out.events.into_iter().map(|e| (now, e)));
        Ok(())
    }
}
