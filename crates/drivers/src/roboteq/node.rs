//! `roboteq`: the bus node in front of the driver's IO thread.
//!
//! It subscribes `control/thrust`, the e-stop chain's output and the only thrust the motors
//! obey, and hands the newest command to the driver on arrival and every period; when
//! `control/thrust` has been silent longer than the timeout (on the run's clock) it hands
//! zero instead. It publishes each telemetry message of the driver on `drivers/motors`,
//! stamped with the run's clock. It talks to the IO thread only through the driver's
//! channels, so a slow or lost port never blocks a tick.
//!
//! `system/estop` engaged (the OCU's button, its lost heartbeat, the shore console) sends the
//! controller `!EX` as well as zero thrust, so the controller itself refuses to move until
//! the e-stop is released (`!MG` on the release).

use super::driver::{RoboteqDriver, RoboteqHandle};
use robotx_bus::{BusError, Context, Input, Node, NodeError, Output, Setup, Trigger};
use robotx_msgs::{Stamp, ThrustCommand, ThrustSource, topic};
use std::time::Duration;

/// The node's period: how often the command is handed on and telemetry published.
pub const PERIOD: Duration = Duration::from_millis(50);

/// The node's counters.
#[derive(Debug, Default, Clone, Copy, PartialEq, Eq)]
pub struct RoboteqNodeCounts {
    /// Thrust commands received on `control/thrust`.
    pub thrust_in: u64,
    /// Commands handed to the driver (thrust or zero).
    pub handed: u64,
    /// Commands the driver did not take (it stopped or is far behind).
    pub refused: u64,
    /// Ticks on which `control/thrust` was silent past the timeout, so zero was handed.
    pub silent_ticks: u64,
    /// Telemetry messages published.
    pub telemetry: u64,
    /// `!EX` sent on an engaged `system/estop`.
    pub emergency_stops: u64,
    /// `!MG` sent on its release.
    pub releases: u64,
}

#[derive(Clone, Copy)]
struct Ports {
    thrust: Input<topic::Thrust>,
    estop: Input<topic::EStop>,
    motors: Output<topic::Motors>,
}

/// The node (`roboteq`, the writer of `drivers/motors`).
pub struct RoboteqNode {
    driver: RoboteqDriver,
    timeout_s: f64,
    ports: Option<Ports>,
    last: Option<(Stamp, ThrustCommand)>,
    /// Whether the last tick was silent, for logging the change.
    silent: bool,
    /// The last `system/estop` state acted on (`None` before the first).
    engaged: Option<bool>,
    counts: RoboteqNodeCounts,
}

impl RoboteqNode {
    /// The node over a running driver; `control/thrust` silent for longer than
    /// `timeout` means zero (the driver's `command_timeout_s` is the usual value).
    pub fn new(driver: RoboteqDriver, timeout: Duration) -> Self {
        Self {
            driver,
            timeout_s: timeout.as_secs_f64(),
            ports: None,
            last: None,
            silent: true,
            engaged: None,
            counts: RoboteqNodeCounts::default(),
        }
    }

    /// A handle to the driver, for the explicit emergency stop and its release.
    pub fn handle(&self) -> RoboteqHandle {
        self.driver.handle()
    }

    /// The counters now.
    pub fn counts(&self) -> RoboteqNodeCounts {
        self.counts
    }
}

impl Node for RoboteqNode {
    fn name(&self) -> &str {
        "roboteq"
    }

    fn setup(&mut self, s: &mut Setup<'_>) -> Result<(), BusError> {
        self.ports = Some(Ports {
            // A command reaches the motors as soon as the e-stop chain makes it.
            thrust: s.subscribe::<topic::Thrust>(Trigger::Wake)?,
            // A press must reach the controller now, not at the next period.
            estop: s.subscribe::<topic::EStop>(Trigger::Wake)?,
            motors: s.publish::<topic::Motors>()?,
        });
        s.period(PERIOD);
        Ok(())
    }

    fn tick(&mut self, ctx: &mut Context<'_>) -> Result<(), NodeError> {
        let Some(p) = self.ports else { return Err("roboteq not set up".into()) };
        let now = ctx.now();
        let mut newest = None;
        self.counts.thrust_in += ctx.read(&p.thrust, |m| newest = Some(*m)) as u64;
        // Arrival time on the run's clock, not the sender's stamp.
        if let Some(c) = newest {
            self.last = Some((now, c));
        }
        if let Some(e) = ctx.latest(&p.estop)
            && self.engaged != Some(e.engaged)
        {
            let sent = if e.engaged {
                tracing::warn!(reason = %e.reason, "e-stop engaged: !EX to the controller");
                self.counts.emergency_stops += 1;
                self.driver.handle().emergency_stop()
            } else {
                tracing::info!("e-stop released: !MG to the controller");
                self.counts.releases += 1;
                self.driver.handle().release_emergency_stop()
            };
            if sent {
                self.engaged = Some(e.engaged);
            }
        }
        let engaged = self.engaged == Some(true);
        let fresh = self.last.filter(|(t, _)| now.secs_since(*t) <= self.timeout_s).map(|(_, c)| c);
        let silent = fresh.is_none();
        if silent != self.silent {
            if silent {
                tracing::warn!(timeout_s = self.timeout_s, "control/thrust silent: the motors get zero");
            } else {
                tracing::info!("control/thrust heard: the motors follow it");
            }
            self.silent = silent;
        }
        let cmd = match fresh {
            _ if engaged => ThrustCommand::zero(now, ThrustSource::EStop),
            Some(c) => c.clamped(),
            None => {
                self.counts.silent_ticks += 1;
                ThrustCommand::zero(now, ThrustSource::EStop)
            }
        };
        if self.driver.command(cmd) {
            self.counts.handed += 1;
        } else {
            self.counts.refused += 1;
        }
        while let Ok(mut t) = self.driver.telemetry().try_recv() {
            t.stamp = now;
            ctx.publish(&p.motors, &t);
            self.counts.telemetry += 1;
        }
        Ok(())
    }
}
