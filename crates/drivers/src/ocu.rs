//! The operator control unit (OCU): the handheld radio the safety operator holds, on a
//! serial radio link (a transparent 900 MHz modem: bytes in, bytes out).
//!
//! The link's sentences are NMEA-style ASCII with a checksum, so a terminal can read them and a
//! corrupted byte is caught:
//!
//! ```text
//! OCU -> boat, 10 Hz:  $RXOCU,<seq>,<estop 0|1>,<mode M|A>,<left>,<right>*hh
//! OCU -> boat:         $RXREL,<seq>*hh          the operator's release (twist and confirm)
//! boat -> OCU, 2 Hz:   $RXBOT,<seq>,<state K|M|A>,<engaged 0|1>*hh
//! ```
//!
//! `left`/`right` are the sticks, -1000..1000. `hh` is the XOR of the bytes between `$` and `*`.
//!
//! [`OcuNode`] is the writer of `system/estop` and `control/thrust_manual`. The e-stop is
//! engaged at start, when the OCU's button is pressed, and when no valid `RXOCU` has arrived for
//! `heartbeat_timeout_s` (1 s); it is released only by an `RXREL` while the OCU is heard and its
//! button is up. In manual mode the sticks go out as the manual command, which the e-stop chain
//! prefers to the autonomy's; an engaged e-stop beats both, so a press is obeyed in manual mode
//! too. The motor driver sends `!EX` on an engaged `system/estop`.

use crossbeam_channel::{Receiver, Sender};
use robotx_bus::{BusError, Context, Node, NodeError, Output, Setup};
use robotx_msgs::{EStop, EStopSource, FixedStr, Stamp, ThrustCommand, ThrustSource, VehicleState, topic};
use serde::Deserialize;
use std::io::{Read, Write};
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::thread::JoinHandle;
use std::time::Duration;
use thiserror::Error;

/// One sentence from the OCU.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum OcuMsg {
    /// The 10 Hz state: heartbeat, button, mode, sticks (-1..1).
    State {
        /// Counter.
        seq: u32,
        /// The e-stop button is pressed.
        estop: bool,
        /// Manual (sticks drive) or autonomy.
        manual: bool,
        /// Port stick, -1..1.
        left: f32,
        /// Starboard stick, -1..1.
        right: f32,
    },
    /// The operator's release.
    Release {
        /// Counter.
        seq: u32,
    },
}

/// Why a line from the OCU was refused.
#[derive(Clone, Debug, PartialEq, Eq, Error)]
pub enum OcuError {
    /// No `$` or no `*hh`.
    #[error("not a sentence")]
    NotASentence,
    /// The checksum does not match.
    #[error("checksum {got:02X}, computed {computed:02X}")]
    Checksum {
        /// In the line.
        got: u8,
        /// Over the line.
        computed: u8,
    },
    /// A sentence this link does not use.
    #[error("unknown sentence {0}")]
    Unknown(String),
    /// A field missing or out of range.
    #[error("bad field {0}")]
    Field(&'static str),
}

/// XOR of the bytes between `$` and `*`.
fn checksum(body: &[u8]) -> u8 {
    body.iter().fold(0, |a, b| a ^ b)
}

/// Parses one line (without its line ending).
pub fn parse(line: &str) -> Result<OcuMsg, OcuError> {
    let line = line.trim_end_matches(['\r', '\n']);
    let rest = line.strip_prefix('$').ok_or(OcuError::NotASentence)?;
    let (body, hh) = rest.rsplit_once('*').ok_or(OcuError::NotASentence)?;
    let got = (hh.len() == 2).then(|| u8::from_str_radix(hh, 16).ok()).flatten().ok_or(OcuError::NotASentence)?;
    let computed = checksum(body.as_bytes());
    if got != computed {
        return Err(OcuError::Checksum { got, computed });
    }
    let mut f = body.split(',');
    let kind = f.next().unwrap_or_default();
    let seq = |s: Option<&str>| s.and_then(|s| s.parse::<u32>().ok()).ok_or(OcuError::Field("seq"));
    let stick = |s: Option<&str>, name| {
        s.and_then(|s| s.parse::<i32>().ok())
            .filter(|v| (-1000..=1000).contains(v))
            .map(|v| v as f32 / 1000.0)
            .ok_or(OcuError::Field(name))
    };
    let msg = match kind {
        "RXOCU" => {
            let seq = seq(f.next())?;
            let estop = match f.next() {
                Some("0") => false,
                Some("1") => true,
                _ => return Err(OcuError::Field("estop")),
            };
            let manual = match f.next() {
                Some("M") => true,
                Some("A") => false,
                _ => return Err(OcuError::Field("mode")),
            };
            let left = stick(f.next(), "left")?;
            let right = stick(f.next(), "right")?;
            OcuMsg::State { seq, estop, manual, left, right }
        }
        "RXREL" => OcuMsg::Release { seq: seq(f.next())? },
        other => return Err(OcuError::Unknown(other.chars().take(8).collect())),
    };
    if f.next().is_some() {
        return Err(OcuError::Field("trailing"));
    }
    Ok(msg)
}

/// A sentence with its checksum and line ending.
pub fn sentence(body: &str) -> String {
    format!("${body}*{:02X}\r\n", checksum(body.as_bytes()))
}

/// The OCU's part of the boat file.
#[derive(Clone, Debug, PartialEq, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct OcuConfig {
    /// The radio modem's serial port.
    pub port: String,
    /// Its baud rate.
    pub baud: u32,
    /// Silence that engages the e-stop, s.
    pub heartbeat_timeout_s: f64,
}

impl Default for OcuConfig {
    fn default() -> Self {
        Self { port: "/dev/ttyUSB1".into(), baud: 57_600, heartbeat_timeout_s: 1.0 }
    }
}

/// The link's counters, readable from any thread.
#[derive(Debug, Default)]
pub struct OcuStats {
    /// Sentences parsed.
    pub sentences: AtomicU64,
    /// Lines refused (checksum, unknown, bad field, too long).
    pub refused: AtomicU64,
    /// Times the port was (re)opened.
    pub opens: AtomicU64,
}

/// The IO thread on the radio's serial port: lines in, status lines out; reopened when it
/// goes away (a modem unplugged).
pub struct OcuLink {
    stop: Arc<AtomicBool>,
    thread: Option<JoinHandle<()>>,
    stats: Arc<OcuStats>,
}

/// The node's side of the link.
pub struct OcuChannels {
    /// Sentences from the OCU.
    pub rx: Receiver<OcuMsg>,
    /// Status lines for the OCU.
    pub tx: Sender<String>,
}

/// Longest line taken: NMEA's 82 characters and some slack.
const MAX_LINE: usize = 100;

impl OcuLink {
    /// Starts the thread on `cfg.port`. The port need not exist yet: it is retried every
    /// half second.
    pub fn start(cfg: &OcuConfig) -> std::io::Result<(Self, OcuChannels)> {
        let (in_tx, in_rx) = crossbeam_channel::bounded(64);
        let (out_tx, out_rx) = crossbeam_channel::bounded::<String>(16);
        let stop = Arc::new(AtomicBool::new(false));
        let stats = Arc::new(OcuStats::default());
        let (s, st, port, baud) = (stop.clone(), stats.clone(), cfg.port.clone(), cfg.baud);
        let thread = std::thread::Builder::new()
            .name("ocu-link".into())
            .spawn(move || run_link(&port, baud, &in_tx, &out_rx, &s, &st))?;
        Ok((Self { stop, thread: Some(thread), stats }, OcuChannels { rx: in_rx, tx: out_tx }))
    }

    /// The counters.
    pub fn stats(&self) -> &Arc<OcuStats> {
        &self.stats
    }
}

impl Drop for OcuLink {
    fn drop(&mut self) {
        self.stop.store(true, Ordering::Relaxed);
        if let Some(t) = self.thread.take() {
            let _ = t.join();
        }
    }
}

fn run_link(port: &str, baud: u32, tx: &Sender<OcuMsg>, out: &Receiver<String>, stop: &AtomicBool, stats: &OcuStats) {
    let mut was_open = false;
    while !stop.load(Ordering::Relaxed) {
        let mut p = match serialport::new(port, baud).timeout(Duration::from_millis(20)).open() {
            Ok(p) => p,
            Err(e) => {
                if was_open {
                    tracing::warn!(port, error = %e, "OCU radio port gone; retrying");
                    was_open = false;
                }
                std::thread::sleep(Duration::from_millis(500));
                continue;
            }
        };
        stats.opens.fetch_add(1, Ordering::Relaxed);
        tracing::info!(port, baud, "OCU radio port open");
        was_open = true;
        let mut line = Vec::with_capacity(MAX_LINE);
        let mut buf = [0u8; 256];
        'open: while !stop.load(Ordering::Relaxed) {
            while let Ok(s) = out.try_recv() {
                if let Err(e) = p.write_all(s.as_bytes()) {
                    tracing::warn!(error = %e, "OCU radio write failed");
                    break 'open;
                }
            }
            match p.read(&mut buf) {
                Ok(0) => std::thread::sleep(Duration::from_millis(5)),
                Ok(n) => {
                    for &b in &buf[..n] {
                        if b == b'\n' || b == b'\r' {
                            if !line.is_empty() {
                                take_line(&line, tx, stats);
                                line.clear();
                            }
                        } else if line.len() < MAX_LINE {
                            line.push(b);
                        } else {
                            // Too long: counted once at its end, and the rest skipped.
                            line.push(0);
                        }
                    }
                }
                Err(e) if e.kind() == std::io::ErrorKind::TimedOut => {}
                Err(e) => {
                    tracing::warn!(error = %e, "OCU radio read failed");
                    break 'open;
                }
            }
        }
        std::thread::sleep(Duration::from_millis(100));
    }
}

fn take_line(line: &[u8], tx: &Sender<OcuMsg>, stats: &OcuStats) {
    let r = std::str::from_utf8(line).map_err(|_| OcuError::NotASentence).and_then(parse);
    match r {
        Ok(m) => {
            stats.sentences.fetch_add(1, Ordering::Relaxed);
            if tx.try_send(m).is_err() {
                // The node is behind or gone; the next state line supersedes this one.
                stats.refused.fetch_add(1, Ordering::Relaxed);
            }
        }
        Err(e) => {
            let n = stats.refused.fetch_add(1, Ordering::Relaxed);
            if n < 10 || n.is_power_of_two() {
                tracing::warn!(error = %e, refused = n + 1, "OCU line refused");
            }
        }
    }
}

/// The e-stop logic, fed sentences and time: pure, so tests and the node share it.
#[derive(Clone, Debug)]
pub struct OcuState {
    timeout_s: f64,
    /// When the last valid state line was taken, and what it said.
    last: Option<(Stamp, OcuMsg)>,
    engaged: bool,
    source: EStopSource,
    reason: &'static str,
    /// Releases refused (button down, or OCU not heard).
    pub releases_refused: u64,
}

impl OcuState {
    /// Engaged: the motors stay off until the operator releases.
    pub fn new(heartbeat_timeout_s: f64) -> Self {
        Self {
            timeout_s: heartbeat_timeout_s,
            last: None,
            engaged: true,
            source: EStopSource::Ocu,
            reason: "waiting for the OCU's release",
            releases_refused: 0,
        }
    }

    /// Takes a sentence that arrived at `now`.
    pub fn take(&mut self, now: Stamp, m: OcuMsg) {
        match m {
            OcuMsg::State { estop, .. } => {
                self.last = Some((now, m));
                if estop {
                    self.engage(EStopSource::Ocu, "OCU e-stop pressed");
                }
            }
            OcuMsg::Release { .. } => {
                let heard = self.heard(now);
                let up = matches!(self.last, Some((_, OcuMsg::State { estop: false, .. })));
                if self.engaged && heard && up {
                    tracing::info!(was = self.reason, "e-stop released by the OCU");
                    self.engaged = false;
                    self.source = EStopSource::None;
                    self.reason = "released";
                } else if self.engaged {
                    self.releases_refused += 1;
                    tracing::warn!(heard, button_up = up, "OCU release refused");
                }
            }
        }
    }

    /// Checks the heartbeat at `now`.
    pub fn check(&mut self, now: Stamp) {
        if self.last.is_some() && !self.heard(now) {
            self.engage(EStopSource::Watchdog, "OCU heartbeat lost");
        }
    }

    fn heard(&self, now: Stamp) -> bool {
        self.last.is_some_and(|(t, _)| now.secs_since(t) <= self.timeout_s)
    }

    fn engage(&mut self, source: EStopSource, reason: &'static str) {
        if !self.engaged || self.reason != reason {
            tracing::warn!(reason, "e-stop engaged");
        }
        self.engaged = true;
        self.source = source;
        self.reason = reason;
    }

    /// The e-stop state at `now`.
    pub fn estop(&self, now: Stamp) -> EStop {
        EStop { stamp: now, engaged: self.engaged, source: self.source, reason: FixedStr::truncated(self.reason) }
    }

    /// The manual command the sticks give, when the OCU is heard, in manual mode.
    pub fn manual(&self, now: Stamp) -> Option<ThrustCommand> {
        match self.last {
            Some((t, OcuMsg::State { manual: true, left, right, .. })) if now.secs_since(t) <= self.timeout_s => {
                Some(ThrustCommand { stamp: now, left, right, source: ThrustSource::Manual, scan_stamp: Stamp::ZERO })
            }
            _ => None,
        }
    }

    /// The state the OCU's display shows.
    pub fn vehicle_state(&self, now: Stamp) -> VehicleState {
        if self.engaged {
            VehicleState::Killed
        } else if self.manual(now).is_some() {
            VehicleState::Manual
        } else {
            VehicleState::Auto
        }
    }
}

/// `ocu`: the writer of `system/estop` and `control/thrust_manual`.
pub struct OcuNode {
    ch: OcuChannels,
    state: OcuState,
    ports: Option<(Output<topic::EStop>, Output<topic::ThrustManual>)>,
    last_sent: Option<(Stamp, bool)>,
    status_seq: u32,
    last_status: Option<Stamp>,
    /// The link, when the node owns it (its thread stops when the node goes).
    link: Option<OcuLink>,
}

/// How often the node looks at the link: the heartbeat's loss is seen within this of the 1 s.
const PERIOD: Duration = Duration::from_millis(20);
/// `system/estop` is published on every change and at this period.
const ESTOP_EVERY_S: f64 = 0.5;

impl OcuNode {
    /// The node over a link's channels.
    pub fn new(ch: OcuChannels, heartbeat_timeout_s: f64) -> Self {
        Self {
            ch,
            state: OcuState::new(heartbeat_timeout_s),
            ports: None,
            last_sent: None,
            status_seq: 0,
            last_status: None,
            link: None,
        }
    }

    /// The node keeping `link` alive for as long as it runs.
    pub fn owning(mut self, link: OcuLink) -> Self {
        self.link = Some(link);
        self
    }

    /// The e-stop logic's state.
    pub fn state(&self) -> &OcuState {
        &self.state
    }
}

impl Node for OcuNode {
    fn name(&self) -> &str {
        "ocu"
    }

    fn setup(&mut self, s: &mut Setup<'_>) -> Result<(), BusError> {
        self.ports = Some((s.publish::<topic::EStop>()?, s.publish::<topic::ThrustManual>()?));
        s.period(PERIOD);
        Ok(())
    }

    fn tick(&mut self, ctx: &mut Context<'_>) -> Result<(), NodeError> {
        let Some((estop_out, manual_out)) = self.ports else { return Err("OCU node not set up".into()) };
        let now = ctx.now();
        // Arrival time: an OCU with a wrong clock cannot keep itself alive.
        let mut fresh_state = false;
        while let Ok(m) = self.ch.rx.try_recv() {
            fresh_state |= matches!(m, OcuMsg::State { .. });
            self.state.take(now, m);
        }
        self.state.check(now);
        let e = self.state.estop(now);
        let due = self.last_sent.is_none_or(|(t, engaged)| engaged != e.engaged || now.secs_since(t) >= ESTOP_EVERY_S);
        if due {
            ctx.publish(&estop_out, &e);
            self.last_sent = Some((now, e.engaged));
        }
        if fresh_state && let Some(c) = self.state.manual(now) {
            ctx.publish(&manual_out, &c);
        }
        if self.last_status.is_none_or(|t| now.secs_since(t) >= 0.5) {
            self.last_status = Some(now);
            self.status_seq = self.status_seq.wrapping_add(1);
            let st = match self.state.vehicle_state(now) {
                VehicleState::Killed => 'K',
                VehicleState::Manual => 'M',
                VehicleState::Auto => 'A',
            };
            let line = sentence(&format!("RXBOT,{},{st},{}", self.status_seq, u8::from(e.engaged)));
            // A full queue means the radio is gone; the next status supersedes this one.
            let _ = self.ch.tx.try_send(line);
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sentences_parse_and_corruption_is_refused() {
        let s = sentence("RXOCU,12,0,M,-250,1000");
        assert_eq!(parse(&s).unwrap(), OcuMsg::State { seq: 12, estop: false, manual: true, left: -0.25, right: 1.0 });
        assert_eq!(parse(&sentence("RXREL,3")).unwrap(), OcuMsg::Release { seq: 3 });
        let bad = s.replacen("-250", "-251", 1);
        assert!(matches!(parse(&bad), Err(OcuError::Checksum { .. })));
        for body in [
            "RXOCU,1,2,M,0,0",
            "RXOCU,1,0,X,0,0",
            "RXOCU,1,0,M,1001,0",
            "RXOCU,1,0,M,0",
            "RXOCU,1,0,M,0,0,9",
            "RXFOO,1",
        ] {
            assert!(parse(&sentence(body)).is_err(), "{body}");
        }
        assert_eq!(parse("RXOCU,1,0,M,0,0*00"), Err(OcuError::NotASentence));
        assert_eq!(parse("$RXOCU,1,0,M,0,0"), Err(OcuError::NotASentence));
    }

    #[test]
    fn release_needs_the_button_up_and_the_ocu_heard() {
        let t = Stamp::from_secs_f64;
        let st = |estop| OcuMsg::State { seq: 0, estop, manual: false, left: 0.0, right: 0.0 };
        let mut s = OcuState::new(1.0);
        assert!(s.estop(t(0.0)).engaged, "engaged at start");
        s.take(t(0.1), OcuMsg::Release { seq: 1 });
        assert!(s.estop(t(0.1)).engaged, "no OCU heard yet");
        s.take(t(0.2), st(true));
        s.take(t(0.3), OcuMsg::Release { seq: 2 });
        assert!(s.estop(t(0.3)).engaged, "button down");
        s.take(t(0.4), st(false));
        assert!(s.estop(t(0.4)).engaged, "the button up is not a release");
        s.take(t(0.5), OcuMsg::Release { seq: 3 });
        assert!(!s.estop(t(0.5)).engaged);
        assert_eq!(s.releases_refused, 2);
        s.check(t(1.4));
        assert!(!s.estop(t(1.4)).engaged, "heard 1.0 s ago");
        s.check(t(1.41));
        assert_eq!(s.estop(t(1.41)).source, EStopSource::Watchdog);
        s.take(t(1.5), st(false));
        s.check(t(1.6));
        assert!(s.estop(t(1.6)).engaged, "heard again, still engaged until released");
    }
}
