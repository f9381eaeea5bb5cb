//! The e-stop chain: the one node that decides what the motors get (`control/thrust`), from
//! the autonomy's request (`control/thrust_auto`), a human's (`control/thrust_manual` from the
//! OCU, `shore/thrust` from the shore console) and the e-stop states (`system/estop` from the
//! OCU, `shore/estop` from the shore console: either one engaged stops the motors).
//!
//! In order: an engaged e-stop gives zero thrust marked `EStop`; a manual command younger
//! than `command_timeout` wins over the autonomy (the OCU's override); then the autonomy's,
//! if young enough; otherwise zero (loss of commands stops the motors). With a heartbeat
//! required, no `system/heartbeat` for `heartbeat_timeout` also stops them. The choice is
//! published every `period`, so the motor driver's own timeout never has to act.

use robotx_bus::{BusError, Context, Input, Node, NodeError, Output, Setup, Trigger};
use robotx_msgs::{EStop, Stamp, ThrustCommand, ThrustSource, topic};
use std::time::Duration;

/// Timeouts and rate.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ChainParams {
    /// A command older than this is ignored, s.
    pub command_timeout_s: f64,
    /// With `Some`, no heartbeat for this long stops the motors, s.
    pub heartbeat_timeout_s: Option<f64>,
    /// How often the choice is published.
    pub period: Duration,
}

impl Default for ChainParams {
    /// Half a second for commands (five helm ticks), no heartbeat required (the shore link
    /// supplies one on the boat), 20 Hz.
    fn default() -> Self {
        Self { command_timeout_s: 0.5, heartbeat_timeout_s: None, period: Duration::from_millis(50) }
    }
}

#[derive(Clone, Copy)]
struct Ports {
    auto: Input<topic::ThrustAuto>,
    manual: Input<topic::ThrustManual>,
    estop: Input<topic::EStop>,
    shore_estop: Input<topic::ShoreEStop>,
    shore_thrust: Input<topic::ShoreThrust>,
    heartbeat: Input<topic::Heartbeat>,
    out: Output<topic::Thrust>,
}

/// The chain.
pub struct EStopChain {
    params: ChainParams,
    ports: Option<Ports>,
    auto: Option<(Stamp, ThrustCommand)>,
    manual: Option<(Stamp, ThrustCommand)>,
    estop: EStop,
    shore_estop: EStop,
    heartbeat: Option<Stamp>,
    /// Why the last command was chosen, logged when it changes.
    last_reason: &'static str,
    /// The newest scan whose age at the motors has been reported.
    last_scan: Stamp,
}

impl EStopChain {
    /// A chain with `params`.
    pub fn new(params: ChainParams) -> Self {
        Self {
            params,
            ports: None,
            auto: None,
            manual: None,
            estop: EStop::default(),
            shore_estop: EStop::default(),
            heartbeat: None,
            last_reason: "start",
            last_scan: Stamp::ZERO,
        }
    }

    /// The command for the motors at `now`, and why.
    pub fn choose(&self, now: Stamp) -> (ThrustCommand, &'static str) {
        let fresh = |c: Option<(Stamp, ThrustCommand)>| {
            c.filter(|(t, _)| now.secs_since(*t) <= self.params.command_timeout_s).map(|(_, c)| c)
        };
        if self.estop.engaged {
            return (ThrustCommand::zero(now, ThrustSource::EStop), "e-stop engaged");
        }
        if self.shore_estop.engaged {
            return (ThrustCommand::zero(now, ThrustSource::EStop), "shore e-stop engaged");
        }
        if let Some(limit) = self.params.heartbeat_timeout_s
            && self.heartbeat.is_none_or(|t| now.secs_since(t) > limit)
        {
            return (ThrustCommand::zero(now, ThrustSource::EStop), "heartbeat lost");
        }
        if let Some(m) = fresh(self.manual) {
            return (ThrustCommand { stamp: now, source: ThrustSource::Manual, ..m }.clamped(), "manual");
        }
        if let Some(a) = fresh(self.auto) {
            return (ThrustCommand { stamp: now, source: ThrustSource::Auto, ..a }.clamped(), "autonomy");
        }
        (ThrustCommand::zero(now, ThrustSource::Auto), "no command")
    }
}

impl Node for EStopChain {
    fn name(&self) -> &str {
        "estop_chain"
    }

    fn setup(&mut self, s: &mut Setup<'_>) -> Result<(), BusError> {
        self.ports = Some(Ports {
            // Autonomy's command wakes the chain: it reaches the motors as soon as it is made.
            auto: s.subscribe::<topic::ThrustAuto>(Trigger::Wake)?,
            manual: s.subscribe::<topic::ThrustManual>(Trigger::Poll)?,
            estop: s.subscribe::<topic::EStop>(Trigger::Poll)?,
            // The shore's e-stop wakes the chain: it crosses a radio link already.
            shore_estop: s.subscribe::<topic::ShoreEStop>(Trigger::Wake)?,
            shore_thrust: s.subscribe::<topic::ShoreThrust>(Trigger::Poll)?,
            heartbeat: s.subscribe::<topic::Heartbeat>(Trigger::Poll)?,
            out: s.publish::<topic::Thrust>()?,
        });
        s.period(self.params.period);
        Ok(())
    }

    fn tick(&mut self, ctx: &mut Context<'_>) -> Result<(), NodeError> {
        let Some(p) = self.ports else { return Err("e-stop chain not set up".into()) };
        let now = ctx.now();
        // Arrival time, not the sender's stamp: a sender with a wrong clock cannot keep a
        // command alive.
        let new_auto = ctx.latest(&p.auto);
        if let Some(c) = new_auto {
            self.auto = Some((now, c));
        }
        // The OCU's and the shore's manual commands: the newest counts.
        if let Some(c) = ctx.latest(&p.manual) {
            self.manual = Some((now, c));
        }
        if let Some(c) = ctx.latest(&p.shore_thrust) {
            self.manual = Some((now, c));
        }
        if let Some(e) = ctx.latest(&p.estop) {
            self.estop = e;
        }
        if let Some(e) = ctx.latest(&p.shore_estop) {
            self.shore_estop = e;
        }
        if ctx.latest(&p.heartbeat).is_some() {
            self.heartbeat = Some(now);
        }
        let (cmd, why) = self.choose(now);
        if why != self.last_reason {
            tracing::info!(from = self.last_reason, to = why, "motors' command source");
            self.last_reason = why;
        }
        ctx.publish(&p.out, &cmd);
        // Scan-to-thrust: the first time a scan's decision goes to the motors, its age.
        if let Some(a) = new_auto
            && cmd.source == ThrustSource::Auto
            && a.scan_stamp > self.last_scan
        {
            self.last_scan = a.scan_stamp;
            ctx.observe_age(a.scan_stamp);
        }
        Ok(())
    }
}
