//! `shore_link`: the bus node between the stack and the RoboCommand link.
//!
//! It publishes the briefing from the judges' course (on arrival and every second, as the
//! retained course would be), forwards each `mission/report` as a task report, and keeps the
//! vehicle's state for the link's heartbeat from `nav/state`, `system/estop`, `control/thrust`
//! and `mission/status`. It only ever talks to the MQTT thread through the link's channels,
//! and its time is the executor's (`ctx.now()`): the briefing's stamp is the run's clock.

use crate::link::{LinkEvent, LinkHandle};
use crate::proto;
use crate::status::VehicleStatus;
use robotx_bus::{BusError, Context, Input, Node, NodeError, Output, Setup, Trigger};
use robotx_msgs::{Briefing, Stamp, topic};
use std::time::Duration;

/// How often the briefing is published again.
const BRIEFING_EVERY: Duration = Duration::from_secs(1);
/// The node's period: how soon a course, a command or a state change is handled.
const PERIOD: Duration = Duration::from_millis(100);

/// The node's counters.
#[derive(Debug, Default, Clone, Copy, PartialEq, Eq)]
pub struct ShoreLinkCounts {
    /// Briefings published.
    pub briefings: u64,
    /// Task reports forwarded.
    pub reports: u64,
    /// Task reports that did not convert (logged).
    pub reports_refused: u64,
}

struct Ports {
    nav: Input<topic::NavState>,
    estop: Input<topic::EStop>,
    thrust: Input<topic::Thrust>,
    status: Input<topic::TaskStatus>,
    report: Input<topic::TaskReport>,
    briefing: Output<topic::Briefing>,
}

/// The shore link node (`shore_link`, the writer of `mission/briefing`).
pub struct ShoreLinkNode {
    link: LinkHandle,
    vehicle: String,
    status: VehicleStatus,
    briefing: Option<Briefing>,
    last_briefing: Option<Stamp>,
    ports: Option<Ports>,
    counts: ShoreLinkCounts,
    /// Run starts and task commands the node saw (for the operator; the mission does not take
    /// commands yet).
    pub commands: Vec<LinkEvent>,
}

impl ShoreLinkNode {
    /// The node for `vehicle` (its id in the report topic) of kind `vehicle_type`, over a
    /// running link.
    pub fn new(link: LinkHandle, vehicle: impl Into<String>, vehicle_type: proto::VehicleType) -> Self {
        Self {
            link,
            vehicle: vehicle.into(),
            status: VehicleStatus::new(vehicle_type),
            briefing: None,
            last_briefing: None,
            ports: None,
            counts: ShoreLinkCounts::default(),
            commands: Vec::new(),
        }
    }

    /// Starts with the course already announced: `robotx run` builds the stack from the
    /// briefing, so it takes the course event off the link before this node exists.
    pub fn with_briefing(mut self, b: Briefing) -> Self {
        self.briefing = Some(b);
        self
    }

    /// The counters now.
    pub fn counts(&self) -> ShoreLinkCounts {
        self.counts
    }
}

impl Node for ShoreLinkNode {
    fn name(&self) -> &str {
        "shore_link"
    }

    fn setup(&mut self, s: &mut Setup<'_>) -> Result<(), BusError> {
        self.ports = Some(Ports {
            nav: s.subscribe::<topic::NavState>(Trigger::Poll)?,
            estop: s.subscribe::<topic::EStop>(Trigger::Poll)?,
            thrust: s.subscribe::<topic::Thrust>(Trigger::Poll)?,
            status: s.subscribe::<topic::TaskStatus>(Trigger::Poll)?,
            report: s.subscribe::<topic::TaskReport>(Trigger::Wake)?,
            briefing: s.publish::<topic::Briefing>()?,
        });
        s.period(PERIOD);
        Ok(())
    }

    fn tick(&mut self, ctx: &mut Context<'_>) -> Result<(), NodeError> {
        let Some(p) = &self.ports else { return Err("shore_link not set up".into()) };
        let now = ctx.now();
        for ev in self.link.events().try_iter() {
            match ev {
                LinkEvent::Course { briefing, .. } => {
                    self.briefing = Some(*briefing);
                    self.last_briefing = None;
                }
                other => self.commands.push(other),
            }
        }
        if let Some(b) = &mut self.briefing
            && self.last_briefing.is_none_or(|t| now.secs_since(t) >= BRIEFING_EVERY.as_secs_f64())
        {
            b.stamp = now;
            ctx.publish(&p.briefing, b);
            self.last_briefing = Some(now);
            self.counts.briefings += 1;
        }
        if let Some(n) = ctx.latest(&p.nav) {
            self.status.nav = Some(n);
        }
        if let Some(e) = ctx.latest(&p.estop) {
            self.status.estop_engaged = e.engaged;
        }
        if let Some(t) = ctx.latest(&p.thrust) {
            self.status.thrust_source = Some(t.source);
        }
        let status = &mut self.status;
        ctx.read(&p.status, |s| status.on_task_status(s));
        let mut reports = Vec::new();
        ctx.read(&p.report, |r| reports.push(*r));
        for r in reports {
            match self.link.report_task(&self.vehicle, &r) {
                Ok(_) => self.counts.reports += 1,
                Err(e) => {
                    self.counts.reports_refused += 1;
                    tracing::warn!(vehicle = self.vehicle, task = ?r.task, error = %e, "task report not forwarded");
                }
            }
        }
        self.link.set_status(&self.vehicle, self.status);
        Ok(())
    }
}
