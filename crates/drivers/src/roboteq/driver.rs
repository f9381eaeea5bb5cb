//! The driver: one IO thread owns the serial port and is talked to only through channels.
//!
//! - **Open**: `^ECHOF 1` (echo off), `^RWD <watchdog_ms>` (the controller's own watchdog),
//!   then `!G 1 0` / `!G 2 0`, or the current commands when thrust is fresh. `!MG` is never
//!   sent on its own: an emergency stop is released only by [`RoboteqHandle::release_emergency_stop`].
//!   The zeros clear whatever a previous process left: the controller resumes its last
//!   commands at the next `!` command after its watchdog stopped the motors.
//! - **Motors**: each thrust command handed in ([`RoboteqHandle::command`]) is mapped
//!   ([`ThrustMapping`], then [`Slew`]) and written at once when it changes the output, and
//!   again every command period while it is fresh, which keeps the watchdog refreshed. When
//!   the newest is older than `command_timeout_s` the driver writes zero once and stops
//!   writing, so the controller's watchdog also acts if the zero is lost.
//! - **Telemetry**: every telemetry period `?A`, `?V` and `?FF` are sent and a
//!   [`MotorTelemetry`] goes out on the telemetry channel, connected or not. Replies are read
//!   by a reader thread per open port; a malformed one is counted and logged (at powers of
//!   two), never fatal. An echo arriving well after the set-up means the controller reset:
//!   the set-up is sent again.
//! - **Loss**: a write or read error, or the device path gone (checked every 250 ms), closes
//!   the port; it is reopened every `reconnect_s` with the set-up sent again, a pending
//!   emergency stop included. Each change of state is logged once.

use super::config::RoboteqConfig;
use super::mapping::{Slew, ThrustMapping};
use super::protocol::{Channel, Command, LineSplitter, ProtocolError, Reply};
use crate::velodyne::system_clock;
use crossbeam_channel::{Receiver, RecvTimeoutError, Sender, TrySendError};
use robotx_config::{Config, ConfigError};
use robotx_msgs::{MotorTelemetry, ThrustCommand};
use serialport::{SerialPort, TTYPort};
use std::io::{self, Read, Write};
use std::path::Path;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::thread::JoinHandle;
use std::time::{Duration, Instant};

/// How often the device path is checked for.
const PATH_CHECK: Duration = Duration::from_millis(250);
/// The reader's read timeout: how soon it notices it should stop.
const READ_TIMEOUT: Duration = Duration::from_millis(50);
/// Writes longer than this fail (the port is then taken as lost).
const WRITE_TIMEOUT: Duration = Duration::from_millis(200);
/// An echo later than this after the set-up means the controller reset.
const RESET_ECHO_AFTER: Duration = Duration::from_secs(1);
/// Events queued to the IO thread before [`RoboteqHandle::command`] refuses one.
const EVENT_QUEUE: usize = 4096;
/// Telemetry messages kept for a slow reader before new ones are dropped.
const TELEMETRY_QUEUE: usize = 64;

/// Why the driver could not start.
#[derive(Debug, thiserror::Error)]
pub enum DriverError {
    /// The configuration failed its check.
    #[error(transparent)]
    Config(#[from] ConfigError),
    /// The IO thread could not be started.
    #[error("starting the Roboteq IO thread: {0}")]
    Spawn(#[from] io::Error),
}

/// What reaches the IO thread.
enum Event {
    Thrust(ThrustCommand),
    EStop,
    Release,
    Line { generation: u64, line: Result<Reply, ProtocolError> },
    ReadFailed { generation: u64, error: String },
    Shutdown,
}

/// A cheap, cloneable handle to the IO thread: commands and the emergency stop.
#[derive(Clone, Debug)]
pub struct RoboteqHandle {
    tx: Sender<Event>,
}

impl std::fmt::Debug for Event {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(match self {
            Event::Thrust(_) => "Thrust",
            Event::EStop => "EStop",
            Event::Release => "Release",
            Event::Line { .. } => "Line",
            Event::ReadFailed { .. } => "ReadFailed",
            Event::Shutdown => "Shutdown",
        })
    }
}

impl RoboteqHandle {
    /// Hands a thrust command to the driver; its age counts from now. False when it was not
    /// taken (the driver stopped, or is thousands of events behind).
    pub fn command(&self, t: ThrustCommand) -> bool {
        self.tx.try_send(Event::Thrust(t)).is_ok()
    }

    /// Sends `!EX` (now, or at the next open while the port is lost). The motors stay off,
    /// whatever is commanded, until [`Self::release_emergency_stop`].
    pub fn emergency_stop(&self) -> bool {
        self.tx.send(Event::EStop).is_ok()
    }

    /// Sends `!MG`, releasing an emergency stop.
    pub fn release_emergency_stop(&self) -> bool {
        self.tx.send(Event::Release).is_ok()
    }
}

/// The running driver: its IO thread, the handle to it and the telemetry it sends. Dropping
/// it writes zero to both channels (when the port is open), closes the port and joins the
/// thread.
#[derive(Debug)]
pub struct RoboteqDriver {
    handle: RoboteqHandle,
    telemetry: Receiver<MotorTelemetry>,
    thread: Option<JoinHandle<()>>,
}

impl RoboteqDriver {
    /// Checks `cfg` and starts the IO thread. The port need not exist yet: the thread keeps
    /// trying to open it.
    pub fn spawn(cfg: RoboteqConfig) -> Result<Self, DriverError> {
        cfg.validate()?;
        let (tx, rx) = crossbeam_channel::bounded(EVENT_QUEUE);
        let (tel_tx, tel_rx) = crossbeam_channel::bounded(TELEMETRY_QUEUE);
        let io = Io::new(cfg, rx, tx.clone(), tel_tx);
        let thread = std::thread::Builder::new().name("roboteq-io".into()).spawn(move || io.run())?;
        Ok(Self { handle: RoboteqHandle { tx }, telemetry: tel_rx, thread: Some(thread) })
    }

    /// A handle for commands and the emergency stop.
    pub fn handle(&self) -> RoboteqHandle {
        self.handle.clone()
    }

    /// The telemetry, one message every telemetry period (stamped on the host's UTC clock).
    pub fn telemetry(&self) -> &Receiver<MotorTelemetry> {
        &self.telemetry
    }

    /// Hands a thrust command to the driver (see [`RoboteqHandle::command`]).
    pub fn command(&self, t: ThrustCommand) -> bool {
        self.handle.command(t)
    }
}

impl Drop for RoboteqDriver {
    fn drop(&mut self) {
        let _ = self.handle.tx.send(Event::Shutdown);
        if let Some(t) = self.thread.take() {
            let _ = t.join();
        }
    }
}

/// An open port.
struct Conn {
    port: TTYPort,
    generation: u64,
    stop: Arc<AtomicBool>,
    /// When the set-up was last written.
    setup_at: Instant,
}

/// The IO thread's state.
struct Io {
    cfg: RoboteqConfig,
    mapping: ThrustMapping,
    slew: Slew,
    rx: Receiver<Event>,
    tx: Sender<Event>,
    telemetry: Sender<MotorTelemetry>,
    conn: Option<Conn>,
    generation: u64,
    next_open: Instant,
    /// The current outage has been logged.
    outage_logged: bool,
    ever_connected: bool,
    next_path_check: Instant,
    /// The mapped command of the newest thrust.
    target: [i16; 2],
    last_thrust: Option<Instant>,
    /// Commands are fresh and written at the steady rate.
    fresh: bool,
    /// The last commands written.
    written: [i16; 2],
    last_write: Instant,
    estop: bool,
    release_pending: bool,
    tel: MotorTelemetry,
    /// Amps, volts and faults answered since the open.
    seen: [bool; 3],
    last_reply: Instant,
    next_poll: Instant,
    buf: Vec<u8>,
}

impl Io {
    fn new(cfg: RoboteqConfig, rx: Receiver<Event>, tx: Sender<Event>, telemetry: Sender<MotorTelemetry>) -> Self {
        let now = Instant::now();
        Self {
            mapping: ThrustMapping::new(&cfg),
            slew: Slew::new(cfg.slew_per_s),
            cfg,
            rx,
            tx,
            telemetry,
            conn: None,
            generation: 0,
            next_open: now,
            outage_logged: false,
            ever_connected: false,
            next_path_check: now,
            target: [0; 2],
            last_thrust: None,
            fresh: false,
            written: [0; 2],
            last_write: now,
            estop: false,
            release_pending: false,
            tel: MotorTelemetry::default(),
            seen: [false; 3],
            last_reply: now,
            next_poll: now,
            buf: Vec::with_capacity(128),
        }
    }

    fn run(mut self) {
        tracing::info!(port = self.cfg.port, "Roboteq driver started");
        loop {
            self.work(Instant::now());
            let deadline = self.next_deadline();
            match self.rx.recv_deadline(deadline) {
                Ok(Event::Shutdown) => break,
                Ok(ev) => self.handle(ev, Instant::now()),
                Err(RecvTimeoutError::Timeout) => {}
                Err(RecvTimeoutError::Disconnected) => break,
            }
        }
        if self.conn.is_some() {
            self.buf.clear();
            for ch in Channel::BOTH {
                Command::go(ch, 0).encode_into(&mut self.buf);
            }
            self.flush_buf("shutdown");
        }
        self.disconnect("driver stopped", false);
        tracing::info!(port = self.cfg.port, "Roboteq driver stopped");
    }

    /// The next time something is due.
    fn next_deadline(&self) -> Instant {
        let mut d = self.next_poll;
        match &self.conn {
            None => d = d.min(self.next_open),
            Some(_) => {
                d = d.min(self.next_path_check);
                if self.fresh {
                    d = d.min(self.last_write + self.cfg.command_period());
                }
            }
        }
        if self.fresh
            && let Some(t) = self.last_thrust
        {
            d = d.min(t + self.cfg.command_timeout());
        }
        d
    }

    /// Does what is due at `now`.
    fn work(&mut self, now: Instant) {
        if self.conn.is_none() && now >= self.next_open {
            self.open(now);
        }
        if self.conn.is_some() && now >= self.next_path_check {
            self.next_path_check = now + PATH_CHECK;
            if !port_present(Path::new(&self.cfg.port)) {
                self.disconnect("the device path vanished", true);
            }
        }
        // Stale commands: zero once, then let the controller's watchdog run out.
        if self.fresh && self.last_thrust.is_none_or(|t| now.duration_since(t) >= self.cfg.command_timeout()) {
            self.fresh = false;
            tracing::warn!(
                timeout_s = self.cfg.command_timeout_s,
                "thrust commands stale: motors zeroed, watchdog refresh stopped"
            );
            self.target = [0; 2];
            self.slew.reset();
            self.write_motors(now);
        }
        if self.fresh && now >= self.last_write + self.cfg.command_period() {
            self.write_motors(now);
        }
        if now >= self.next_poll {
            self.next_poll = (self.next_poll + self.cfg.telemetry_period()).max(now);
            self.send_telemetry(now);
            if self.conn.is_some() {
                self.buf.clear();
                for c in [Command::QueryAmps, Command::QueryVolts, Command::QueryFaults] {
                    c.encode_into(&mut self.buf);
                }
                self.flush_buf("telemetry query");
            }
        }
    }

    fn handle(&mut self, ev: Event, now: Instant) {
        match ev {
            Event::Thrust(t) => {
                self.last_thrust = Some(now);
                let target = self.mapping.map(&t);
                let changed = target != self.target;
                self.target = target;
                if !self.fresh {
                    self.fresh = true;
                    tracing::info!("thrust commands fresh: writing the motors' commands");
                    self.write_motors(now);
                } else if changed {
                    self.write_motors(now);
                }
            }
            Event::EStop => {
                if !self.estop {
                    tracing::warn!("emergency stop requested (!EX)");
                }
                self.estop = true;
                self.release_pending = false;
                self.send_command(Command::EmergencyStop);
            }
            Event::Release => {
                tracing::info!("emergency stop release requested (!MG)");
                self.estop = false;
                self.release_pending = self.conn.is_none();
                self.send_command(Command::ReleaseStop);
            }
            Event::Line { generation, line } => {
                if self.conn.as_ref().is_some_and(|c| c.generation == generation) {
                    self.last_reply = now;
                    self.on_reply(line, now);
                }
            }
            Event::ReadFailed { generation, error } => {
                if self.conn.as_ref().is_some_and(|c| c.generation == generation) {
                    self.disconnect(&format!("read failed: {error}"), true);
                }
            }
            Event::Shutdown => {}
        }
    }

    fn on_reply(&mut self, line: Result<Reply, ProtocolError>, now: Instant) {
        match line {
            Ok(Reply::Ack) => {}
            Ok(Reply::Nack) => {
                self.tel.rejected = self.tel.rejected.saturating_add(1);
                if self.tel.rejected.is_power_of_two() {
                    tracing::warn!(count = self.tel.rejected, "the Roboteq refused a command (-)");
                }
            }
            Ok(Reply::Amps([a, b])) => {
                self.tel.amps = [f32::from(a) / 10.0, f32::from(b) / 10.0];
                self.seen[0] = true;
            }
            Ok(Reply::Volts { internal_dv, battery_dv, .. }) => {
                self.tel.internal_v = f32::from(internal_dv) / 10.0;
                self.tel.battery_v = f32::from(battery_dv) / 10.0;
                self.seen[1] = true;
            }
            Ok(Reply::Faults(f)) => {
                if f != self.tel.fault_flags || !self.seen[2] {
                    if f == 0 {
                        tracing::info!("Roboteq fault flags clear");
                    } else {
                        tracing::warn!(flags = f, "Roboteq fault flags");
                    }
                }
                self.tel.fault_flags = f;
                self.seen[2] = true;
            }
            Ok(Reply::Echo(_)) => {
                if let Some(c) = &self.conn
                    && now.duration_since(c.setup_at) > RESET_ECHO_AFTER
                {
                    tracing::warn!("the Roboteq echoes again (it reset?): set-up sent again");
                    self.write_setup(now);
                }
            }
            Err(e) => {
                self.tel.malformed = self.tel.malformed.saturating_add(1);
                if self.tel.malformed.is_power_of_two() {
                    tracing::warn!(count = self.tel.malformed, error = %e, "malformed reply from the Roboteq");
                }
            }
        }
    }

    /// Writes the motors' commands, rise-limited, and records them.
    fn write_motors(&mut self, now: Instant) {
        let dt = now.duration_since(self.last_write).as_secs_f64();
        let out = self.slew.step(self.written, self.target, dt);
        self.last_write = now;
        if self.conn.is_none() {
            return;
        }
        self.buf.clear();
        for ch in Channel::BOTH {
            Command::go(ch, out[ch.index()]).encode_into(&mut self.buf);
        }
        if self.flush_buf("motor command") {
            self.written = out;
        }
    }

    fn send_command(&mut self, c: Command) {
        if self.conn.is_some() {
            self.buf.clear();
            c.encode_into(&mut self.buf);
            self.flush_buf("command");
        }
    }

    /// Echo off, the watchdog, a pending emergency stop or release.
    fn write_setup(&mut self, now: Instant) {
        self.buf.clear();
        Command::EchoOff(true).encode_into(&mut self.buf);
        Command::Watchdog(self.cfg.watchdog_ms).encode_into(&mut self.buf);
        if self.estop {
            Command::EmergencyStop.encode_into(&mut self.buf);
        } else if self.release_pending {
            Command::ReleaseStop.encode_into(&mut self.buf);
            self.release_pending = false;
        }
        if let Some(c) = &mut self.conn {
            c.setup_at = now;
        }
        self.flush_buf("set-up");
    }

    /// Writes `self.buf`; on failure the port is taken as lost. True when written.
    fn flush_buf(&mut self, what: &str) -> bool {
        let Some(c) = &mut self.conn else { return false };
        match c.port.write_all(&self.buf) {
            Ok(()) => true,
            Err(e) => {
                let reason = format!("{what} write failed: {e}");
                self.disconnect(&reason, true);
                false
            }
        }
    }

    fn open(&mut self, now: Instant) {
        let opened = serialport::new(&self.cfg.port, self.cfg.baud)
            .timeout(WRITE_TIMEOUT)
            .exclusive(self.cfg.exclusive)
            .open_native()
            .map_err(io::Error::from)
            .and_then(|port| {
                let mut reader = port.try_clone_native().map_err(io::Error::from)?;
                reader.set_timeout(READ_TIMEOUT).map_err(io::Error::from)?;
                Ok((port, reader))
            });
        let (port, reader) = match opened {
            Ok(p) => p,
            Err(e) => {
                if !self.outage_logged {
                    tracing::warn!(
                        port = self.cfg.port,
                        error = %e,
                        retry_s = self.cfg.reconnect_s,
                        "cannot open the Roboteq's port; retrying"
                    );
                    self.outage_logged = true;
                }
                self.next_open = now + self.cfg.reconnect_delay();
                return;
            }
        };
        self.generation += 1;
        let stop = Arc::new(AtomicBool::new(false));
        let (generation, tx, st) = (self.generation, self.tx.clone(), stop.clone());
        if let Err(e) =
            std::thread::Builder::new().name("roboteq-read".into()).spawn(move || read_loop(reader, generation, tx, st))
        {
            tracing::error!(error = %e, "cannot start the Roboteq reader thread");
            self.next_open = now + self.cfg.reconnect_delay();
            return;
        }
        if self.ever_connected {
            self.tel.reconnects = self.tel.reconnects.saturating_add(1);
            tracing::info!(port = self.cfg.port, reconnects = self.tel.reconnects, "Roboteq port reopened");
        } else {
            tracing::info!(port = self.cfg.port, "Roboteq port open");
        }
        self.ever_connected = true;
        self.outage_logged = false;
        self.conn = Some(Conn { port, generation, stop, setup_at: now });
        self.seen = [false; 3];
        self.last_reply = now;
        self.next_path_check = now + PATH_CHECK;
        self.next_poll = now;
        self.write_setup(now);
        // The controller may have reset (or resumes its last commands at the next `!`):
        // start from zero, rising to the commands again if they are fresh.
        self.written = [0; 2];
        self.slew.reset();
        if !self.fresh {
            self.target = [0; 2];
        }
        self.write_motors(now);
    }

    /// Closes the port (the reader stops within its read timeout).
    fn disconnect(&mut self, reason: &str, retry: bool) {
        let Some(mut c) = self.conn.take() else { return };
        c.stop.store(true, Ordering::Relaxed);
        // Leave the device openable by others (TIOCEXCL outlives this descriptor when the
        // device stays open elsewhere).
        let _ = c.port.set_exclusive(false);
        drop(c);
        if retry {
            tracing::warn!(
                port = self.cfg.port,
                reason,
                retry_s = self.cfg.reconnect_s,
                "Roboteq port lost; reopening"
            );
            self.outage_logged = true;
            self.next_open = Instant::now() + self.cfg.reconnect_delay();
        }
        let now = Instant::now();
        self.send_telemetry(now);
    }

    fn send_telemetry(&mut self, now: Instant) {
        let connected = self.conn.is_some();
        let t = MotorTelemetry {
            stamp: system_clock(),
            connected,
            valid: connected && self.seen.iter().all(|s| *s),
            command: self.written,
            commanding: self.fresh,
            estop_requested: self.estop,
            reply_age_s: if connected { now.duration_since(self.last_reply).as_secs_f32() } else { 0.0 },
            ..self.tel
        };
        if let Err(TrySendError::Full(_)) = self.telemetry.try_send(t) {
            // Nobody reads: the newest is what matters, and the queue holds older ones.
        }
    }
}

/// Reads replies until stopped or the port fails.
fn read_loop(mut port: TTYPort, generation: u64, tx: Sender<Event>, stop: Arc<AtomicBool>) {
    let mut split = LineSplitter::new();
    let mut buf = [0u8; 256];
    let fail = |error: String| {
        let _ = tx.send(Event::ReadFailed { generation, error });
    };
    while !stop.load(Ordering::Relaxed) {
        match port.read(&mut buf) {
            Ok(0) => return fail("end of file".into()),
            Ok(n) => {
                let mut gone = false;
                split.push(&buf[..n], |l| {
                    let line = l.and_then(super::protocol::parse_reply);
                    gone |= tx.send(Event::Line { generation, line }).is_err();
                });
                if gone {
                    return;
                }
            }
            Err(e) if matches!(e.kind(), io::ErrorKind::TimedOut | io::ErrorKind::Interrupted) => {}
            Err(e) => return fail(e.to_string()),
        }
    }
}

/// True when `path` names something that exists (a device, or a link to one).
pub fn port_present(path: &Path) -> bool {
    std::fs::metadata(path).is_ok()
}
