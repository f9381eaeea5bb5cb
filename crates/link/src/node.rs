//! The `shore_gate` node: shore commands in (bytes, from whatever carries them), the shore's
//! e-stop (`shore/estop`) and manual thrust (`shore/thrust`) out, for the e-stop chain.
//!
//! Freshness is judged on the host's UTC clock, the one the console signs with (both keep GPS
//! or NTP time), given to the node at construction; everything else runs on the executor's
//! clock. Refusals go on `system/health` as the node's drops.

use crate::gate::{GateOutput, ShoreGate, ShoreMode};
use crossbeam_channel::Receiver;
use robotx_bus::{BusError, Context, Node, NodeError, Output, Setup};
use robotx_msgs::{EStop, EStopSource, FixedStr, Stamp, ThrustCommand, ThrustSource, topic};
use std::time::Duration;

#[derive(Clone, Copy)]
struct Ports {
    estop: Output<topic::ShoreEStop>,
    thrust: Output<topic::ShoreThrust>,
}

/// The node.
pub struct ShoreGateNode {
    gate: ShoreGate,
    commands: Receiver<Vec<u8>>,
    utc_ns: Box<dyn Fn() -> i64 + Send>,
    ports: Option<Ports>,
    last: Option<GateOutput>,
    last_estop_sent: Stamp,
    refused_reported: u64,
}

impl ShoreGateNode {
    /// The gate fed by `commands`; `utc_ns` is the host's UTC clock (ns since the epoch).
    pub fn new(gate: ShoreGate, commands: Receiver<Vec<u8>>, utc_ns: impl Fn() -> i64 + Send + 'static) -> Self {
        Self {
            gate,
            commands,
            utc_ns: Box::new(utc_ns),
            ports: None,
            last: None,
            last_estop_sent: Stamp::ZERO,
            refused_reported: 0,
        }
    }

    /// The gate (its verifier's counts).
    pub fn gate(&self) -> &ShoreGate {
        &self.gate
    }
}

impl Node for ShoreGateNode {
    fn name(&self) -> &str {
        "shore_gate"
    }

    fn setup(&mut self, s: &mut Setup<'_>) -> Result<(), BusError> {
        self.ports =
            Some(Ports { estop: s.publish::<topic::ShoreEStop>()?, thrust: s.publish::<topic::ShoreThrust>()? });
        // 50 Hz: a command waits at most 20 ms for its tick.
        s.period(Duration::from_millis(20));
        Ok(())
    }

    fn tick(&mut self, ctx: &mut Context<'_>) -> Result<(), NodeError> {
        let Some(p) = self.ports else { return Err("shore gate not set up".into()) };
        while let Ok(b) = self.commands.try_recv() {
            let _ = self.gate.receive(&b, (self.utc_ns)());
        }
        let now = ctx.now();
        let o = self.gate.output((self.utc_ns)());
        // The e-stop state on every change and at 2 Hz, like the OCU's.
        if self.last.is_none_or(|l| l.estop != o.estop) || now.secs_since(self.last_estop_sent) >= 0.5 {
            let reason = match (o.estop, o.link_alive) {
                (true, _) => "shore e-stop",
                (false, true) => "shore link up",
                (false, false) => "no shore link",
            };
            ctx.publish(
                &p.estop,
                &EStop {
                    stamp: now,
                    engaged: o.estop,
                    source: if o.estop { EStopSource::Shore } else { EStopSource::None },
                    reason: FixedStr::truncated(reason),
                },
            );
            self.last_estop_sent = now;
        }
        if let (ShoreMode::Manual, Some((left, right))) = (o.mode, o.manual) {
            let c = ThrustCommand { stamp: now, left, right, source: ThrustSource::Manual, scan_stamp: Stamp::ZERO };
            ctx.publish(&p.thrust, &c);
        }
        if self.last.is_some_and(|l| l.link_alive && !o.link_alive) {
            tracing::warn!(mode = ?o.mode, "shore link lost");
        }
        self.last = Some(o);
        let refused = self.gate.verifier().counts().refused();
        ctx.count_dropped(refused - self.refused_reported);
        self.refused_reported = refused;
        Ok(())
    }
}
