//! The boat's gate: what the verified shore commands ask of the motors.
//!
//! - **E-stop.** An authentic `EStop` is obeyed even when it is stale, replayed or out of
//!   sequence (stopping is never the unsafe choice, and an e-stop that reaches the boat late
//!   is still an operator's); a forged one is refused like any other. Only an accepted
//!   `Release` lifts the shore's e-stop.
//! - **Mode.** `Manual` takes the boat: only the shore's thrust counts, and when no accepted
//!   command has come for `link_timeout_s` the thrust is zero (the link is lost). `Auto`
//!   hands it back to the autonomy; a lost link in auto mode only marks the link lost.

use crate::auth::{Refusal, Verifier};
use crate::command::CommandKind;
use crate::key::Key;

/// Who drives.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum ShoreMode {
    /// The autonomy.
    #[default]
    Auto,
    /// The shore console.
    Manual,
}

/// What the gate asks of the e-stop chain now.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct GateOutput {
    /// The shore's e-stop is engaged.
    pub estop: bool,
    /// The mode.
    pub mode: ShoreMode,
    /// In manual mode, the thrust (port, starboard): the newest while the link is alive, zero
    /// once it is lost. `None` in auto mode.
    pub manual: Option<(f32, f32)>,
    /// An accepted command came within `link_timeout_s`.
    pub link_alive: bool,
}

/// The gate.
pub struct ShoreGate {
    verifier: Verifier,
    link_timeout_s: f64,
    mode: ShoreMode,
    estop: bool,
    last_ns: Option<i64>,
    thrust: (f32, f32),
    obeyed_late_estops: u64,
}

impl ShoreGate {
    /// A gate over `verifier` (holding `keys`); `link_timeout_s` is the manual mode's limit.
    pub fn new(keys: Vec<Key>, params: crate::VerifierParams, link_timeout_s: f64) -> Self {
        Self {
            verifier: Verifier::new(keys, params),
            link_timeout_s,
            mode: ShoreMode::Auto,
            estop: false,
            last_ns: None,
            thrust: (0.0, 0.0),
            obeyed_late_estops: 0,
        }
    }

    /// The verifier's counts.
    pub fn verifier(&self) -> &Verifier {
        &self.verifier
    }

    /// Authentic e-stops obeyed though refused as stale, replayed or out of sequence.
    pub fn obeyed_late_estops(&self) -> u64 {
        self.obeyed_late_estops
    }

    /// Takes one command received at the boat's time `now_ns`.
    pub fn receive(&mut self, bytes: &[u8], now_ns: i64) -> Result<CommandKind, Refusal> {
        match self.verifier.verify(bytes, now_ns) {
            Ok(c) => {
                self.last_ns = Some(now_ns);
                match c.kind {
                    CommandKind::Heartbeat => {}
                    CommandKind::EStop => self.estop = true,
                    CommandKind::Release => self.estop = false,
                    CommandKind::Auto => self.mode = ShoreMode::Auto,
                    CommandKind::Manual => {
                        // Taking the boat starts from stopped, not from an old stick.
                        if self.mode != ShoreMode::Manual {
                            self.thrust = (0.0, 0.0);
                        }
                        self.mode = ShoreMode::Manual;
                    }
                    CommandKind::Thrust => self.thrust = (c.left, c.right),
                }
                Ok(c.kind)
            }
            Err(
                r
                @ (Refusal::Replayed(_) | Refusal::OldSequence { .. } | Refusal::Stale { .. } | Refusal::Ahead { .. }),
            ) => {
                if self.verifier.authentic(bytes).is_ok_and(|c| c.kind == CommandKind::EStop) {
                    self.estop = true;
                    self.obeyed_late_estops += 1;
                    tracing::warn!(refusal = %r, "an authentic shore e-stop obeyed though refused");
                }
                Err(r)
            }
            Err(r) => Err(r),
        }
    }

    /// What the motors get from the shore at `now_ns`.
    pub fn output(&self, now_ns: i64) -> GateOutput {
        let link_alive = self.last_ns.is_some_and(|t| (now_ns - t) as f64 * 1e-9 < self.link_timeout_s);
        let manual = match self.mode {
            ShoreMode::Auto => None,
            ShoreMode::Manual if link_alive && !self.estop => Some(self.thrust),
            ShoreMode::Manual => Some((0.0, 0.0)),
        };
        GateOutput { estop: self.estop, mode: self.mode, manual, link_alive }
    }
}
