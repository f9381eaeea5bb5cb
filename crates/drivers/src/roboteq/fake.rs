//! **A test double**: a fake Roboteq on the master side of a pseudo-terminal, for the driver's
//! tests (and anyone's without the hardware). Not for the boat.
//!
//! The fake makes a pty pair with [`TTYPort::pair`] and points a symbolic link at the slave
//! (as udev's `/dev/serial/by-id/...` links point at a USB device), so the driver opens the
//! link and the fake can [`unplug`](FakeRoboteq::unplug) (the pty closed, the link removed)
//! and [`replug`](FakeRoboteq::replug) (a new pty behind the same link) like a USB cable.
//!
//! Like the controller it reads `\r`-ended commands ([`Command::parse`]) and:
//! - echoes each one before its answer while echo is on (the default; `^ECHOF 1` turns it off);
//! - answers `+` to the commands it took, `-` to anything else, and `?A`, `?V`, `?FF` from its
//!   state: amps follow the output (`amps_dA_at_full` at 1000), volts and extra fault flags
//!   are set by the test, bit 16 of `FF` is the emergency stop;
//! - keeps a serial watchdog (1000 ms until `^RWD` sets it; 0 disables): with no `!` command
//!   for that long the motors go to 0; the next `!` command re-arms it and the motors resume
//!   their last commands, as the manual describes;
//! - `!EX` stops the motors until `!MG`; `!G` is still answered `+` and stored, and `!MG`
//!   puts the stored commands back; `!MS` zeroes the commands.
//!
//! It records every change of its motor output ([`FakeRoboteq::history`]) and every line it
//! received ([`FakeRoboteq::received`]), and injects faults: garbage in place of replies,
//! silence, raw bytes, a reset to its power-on state, unplugging.

use super::protocol::{Command, LineSplitter, Reply};
use serialport::{SerialPort, TTYPort};
use std::io::{self, Read, Write};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Condvar, Mutex, MutexGuard, PoisonError};
use std::thread::JoinHandle;
use std::time::{Duration, Instant};

/// The watchdog before any `^RWD`, ms (the controller's default).
pub const DEFAULT_WATCHDOG_MS: u16 = 1000;
/// How often the fake's loop runs (its watchdog's resolution), at most.
const TICK: Duration = Duration::from_millis(5);
/// Lines in place of replies while garbage is injected: each is refused by the parser.
const GARBAGE: [&[u8]; 10] =
    [b"A=12:x", b"V=1:2", b"FF=-1", b"\x01\x7f~", b"A=99999:1", b"+-", b"Q=5", b"A=1:2:3:4", b"V=::", b"!G 9 9"];

/// What the fake controller is doing.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct FakeState {
    /// Echo on.
    pub echo: bool,
    /// The serial watchdog, ms (0: off).
    pub watchdog_ms: u16,
    /// The watchdog ran out and the motors are held at 0.
    pub watchdog_tripped: bool,
    /// `!EX` in force.
    pub estop: bool,
    /// The last `!G` of each channel.
    pub commands: [i16; 2],
    /// What the motors get now, per channel.
    pub output: [i16; 2],
    /// Internal volts × 10.
    pub internal_dv: u16,
    /// Battery volts × 10.
    pub battery_dv: u16,
    /// 5 V output, mV.
    pub five_v_mv: u16,
    /// Fault flags besides the emergency stop's.
    pub faults: u16,
    /// Amps × 10 at output 1000 (proportional below).
    pub amps_da_at_full: i16,
}

impl FakeState {
    /// At power-on: echo on, the default watchdog, motors at 0, a 24.6 V battery.
    pub fn power_on() -> Self {
        Self {
            echo: true,
            watchdog_ms: DEFAULT_WATCHDOG_MS,
            watchdog_tripped: false,
            estop: false,
            commands: [0; 2],
            output: [0; 2],
            internal_dv: 245,
            battery_dv: 246,
            five_v_mv: 4730,
            faults: 0,
            amps_da_at_full: 300,
        }
    }

    /// The `?A` answer now.
    pub fn amps(&self) -> [i16; 2] {
        self.output.map(|o| (i32::from(o) * i32::from(self.amps_da_at_full) / 1000) as i16)
    }

    /// The `?FF` answer now.
    pub fn fault_flags(&self) -> u16 {
        self.faults | if self.estop { 16 } else { 0 }
    }
}

/// A change of the motor output.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct MotorSample {
    /// When.
    pub at: Instant,
    /// The output from then on, per channel.
    pub output: [i16; 2],
}

/// A line the fake received.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Received {
    /// When.
    pub at: Instant,
    /// The line, lossily as text.
    pub line: String,
    /// It parsed as this command.
    pub command: Option<Command>,
}

struct Inner {
    s: FakeState,
    last_runtime: Instant,
    history: Vec<MotorSample>,
    received: Vec<Received>,
    garbage: u32,
    garbage_k: usize,
    mute: bool,
    outbox: Vec<u8>,
}

impl Inner {
    fn set_output(&mut self, output: [i16; 2], at: Instant) {
        if output != self.s.output {
            self.s.output = output;
            self.history.push(MotorSample { at, output });
        }
    }

    /// The output the state calls for.
    fn apply(&mut self, at: Instant) {
        let out = if self.s.estop || self.s.watchdog_tripped { [0; 2] } else { self.s.commands };
        self.set_output(out, at);
    }

    fn watchdog(&mut self, now: Instant) {
        let wd = Duration::from_millis(u64::from(self.s.watchdog_ms));
        if self.s.watchdog_ms > 0 && !self.s.watchdog_tripped && now.duration_since(self.last_runtime) > wd {
            self.s.watchdog_tripped = true;
            self.apply(now);
        }
    }

    /// Handles one received line, appending what the controller sends back to `out`.
    fn on_line(&mut self, line: &[u8], at: Instant, out: &mut Vec<u8>) {
        let command = Command::parse(line).ok();
        if self.received.len() < 1_000_000 {
            self.received.push(Received { at, line: String::from_utf8_lossy(line).into_owned(), command });
        }
        let echo = self.s.echo;
        let answer = match command {
            None => Reply::Nack,
            Some(c) => {
                if c.is_runtime() {
                    self.last_runtime = at;
                    self.s.watchdog_tripped = false;
                }
                match c {
                    Command::Go { channel, value } => {
                        self.s.commands[channel.index()] = value;
                        Reply::Ack
                    }
                    Command::EmergencyStop => {
                        self.s.estop = true;
                        Reply::Ack
                    }
                    Command::ReleaseStop => {
                        self.s.estop = false;
                        Reply::Ack
                    }
                    Command::Stop => {
                        self.s.commands = [0; 2];
                        Reply::Ack
                    }
                    Command::QueryAmps => Reply::Amps(self.s.amps()),
                    Command::QueryVolts => Reply::Volts {
                        internal_dv: self.s.internal_dv,
                        battery_dv: self.s.battery_dv,
                        five_v_mv: self.s.five_v_mv,
                    },
                    Command::QueryFaults => Reply::Faults(self.s.fault_flags()),
                    Command::EchoOff(off) => {
                        self.s.echo = !off;
                        Reply::Ack
                    }
                    Command::Watchdog(ms) => {
                        self.s.watchdog_ms = ms;
                        Reply::Ack
                    }
                }
            }
        };
        self.apply(at);
        if self.mute {
            return;
        }
        if echo {
            out.extend_from_slice(line);
            out.push(b'\r');
        }
        if self.garbage > 0 {
            self.garbage -= 1;
            out.extend_from_slice(GARBAGE[self.garbage_k % GARBAGE.len()]);
            out.push(b'\r');
            self.garbage_k += 1;
        } else {
            answer.encode_into(out);
        }
    }
}

/// A master and the fake's own slave descriptor (held so the master never sees a hang-up
/// while the driver is away).
type Pty = (TTYPort, TTYPort);

/// A change of the cable, for the serving thread (which alone holds the pty).
#[derive(Default)]
enum Cable {
    #[default]
    Unchanged,
    Unplug,
    Plug(Box<Pty>),
}

struct Shared {
    inner: Mutex<Inner>,
    changed: Condvar,
    cable: Mutex<Cable>,
    plugged: AtomicBool,
    stop: AtomicBool,
}

impl Shared {
    fn inner(&self) -> MutexGuard<'_, Inner> {
        self.inner.lock().unwrap_or_else(PoisonError::into_inner)
    }

    /// Hands the serving thread a change of the cable and waits until it is made.
    fn change_cable(&self, c: Cable) {
        let want = matches!(c, Cable::Plug(_));
        *self.cable.lock().unwrap_or_else(PoisonError::into_inner) = c;
        let end = Instant::now() + Duration::from_secs(2);
        while self.plugged.load(Ordering::Acquire) != want && Instant::now() < end {
            std::thread::sleep(Duration::from_millis(1));
        }
    }
}

/// The fake controller (see the module's documentation). Dropping it unplugs it.
pub struct FakeRoboteq {
    link: PathBuf,
    shared: Arc<Shared>,
    thread: Option<JoinHandle<()>>,
}

impl FakeRoboteq {
    /// Powers a fake on and plugs it in at `link` (a path that must not exist yet, in a
    /// directory of the test's).
    pub fn start(link: impl Into<PathBuf>) -> io::Result<Self> {
        let now = Instant::now();
        let s = FakeState::power_on();
        let shared = Arc::new(Shared {
            inner: Mutex::new(Inner {
                s,
                last_runtime: now,
                history: vec![MotorSample { at: now, output: s.output }],
                received: Vec::new(),
                garbage: 0,
                garbage_k: 0,
                mute: false,
                outbox: Vec::new(),
            }),
            changed: Condvar::new(),
            cable: Mutex::new(Cable::Unchanged),
            plugged: AtomicBool::new(false),
            stop: AtomicBool::new(false),
        });
        let thread = std::thread::Builder::new().name("fake-roboteq".into()).spawn({
            let shared = shared.clone();
            move || serve(&shared)
        })?;
        let mut fake = Self { link: link.into(), shared, thread: Some(thread) };
        fake.replug()?;
        Ok(fake)
    }

    /// The path the driver opens (the link).
    pub fn path(&self) -> &Path {
        &self.link
    }

    /// The path as a string, for a driver's config.
    pub fn port_name(&self) -> String {
        self.link.display().to_string()
    }

    /// The state now.
    pub fn state(&self) -> FakeState {
        self.shared.inner().s
    }

    /// The motor output now, per channel.
    pub fn motors(&self) -> [i16; 2] {
        self.state().output
    }

    /// Every change of the motor output so far, the first at power-on.
    pub fn history(&self) -> Vec<MotorSample> {
        self.shared.inner().history.clone()
    }

    /// Every line received so far.
    pub fn received(&self) -> Vec<Received> {
        self.shared.inner().received.clone()
    }

    /// Waits up to `timeout` for `pred` to hold of the state; true when it did.
    pub fn wait_for(&self, timeout: Duration, mut pred: impl FnMut(&FakeState) -> bool) -> bool {
        let end = Instant::now() + timeout;
        let mut g = self.shared.inner();
        loop {
            if pred(&g.s) {
                return true;
            }
            let now = Instant::now();
            if now >= end {
                return false;
            }
            g = self.shared.changed.wait_timeout(g, end - now).unwrap_or_else(PoisonError::into_inner).0;
        }
    }

    /// Changes the state (volts, faults, amps scale; or anything, as a test needs). The
    /// output is not set directly: it follows the commands, the stop and the watchdog.
    pub fn modify(&self, f: impl FnOnce(&mut FakeState)) {
        let now = Instant::now();
        let mut g = self.shared.inner();
        let output = g.s.output;
        f(&mut g.s);
        g.s.output = output;
        g.apply(now);
        drop(g);
        self.shared.changed.notify_all();
    }

    /// A reset (brown-out): the power-on state again, echo on and the default watchdog.
    pub fn reset(&self) {
        self.modify(|s| *s = FakeState::power_on());
        self.shared.inner().last_runtime = Instant::now();
    }

    /// The next `n` replies are garbage lines, each of which the parser refuses.
    pub fn inject_garbage(&self, n: u32) {
        self.shared.inner().garbage += n;
    }

    /// Sends nothing back (commands are still obeyed) while `mute`.
    pub fn set_mute(&self, mute: bool) {
        self.shared.inner().mute = mute;
    }

    /// Sends `bytes` to the driver as they are.
    pub fn send_raw(&self, bytes: &[u8]) {
        self.shared.inner().outbox.extend_from_slice(bytes);
    }

    /// True while plugged in.
    pub fn is_plugged(&self) -> bool {
        self.shared.plugged.load(Ordering::Acquire)
    }

    /// Pulls the cable: the link is removed and the pty closed, so the driver's reads and
    /// writes fail. The controller keeps running (its watchdog included).
    pub fn unplug(&mut self) {
        let _ = std::fs::remove_file(&self.link);
        self.shared.change_cable(Cable::Unplug);
    }

    /// Plugs the cable back: a new pty behind the same link.
    pub fn replug(&mut self) -> io::Result<()> {
        let (mut master, slave) = TTYPort::pair().map_err(io::Error::from)?;
        master.set_timeout(TICK).map_err(io::Error::from)?;
        let target = slave.name().ok_or_else(|| io::Error::other("the pty has no name"))?;
        let tmp = self.link.with_extension("new");
        let _ = std::fs::remove_file(&tmp);
        std::os::unix::fs::symlink(&target, &tmp)?;
        std::fs::rename(&tmp, &self.link)?;
        self.shared.change_cable(Cable::Plug(Box::new((master, slave))));
        Ok(())
    }
}

impl Drop for FakeRoboteq {
    fn drop(&mut self) {
        self.unplug();
        self.shared.stop.store(true, Ordering::Relaxed);
        if let Some(t) = self.thread.take() {
            let _ = t.join();
        }
    }
}

/// The fake's loop: read, answer, run the watchdog; plug and unplug when asked.
fn serve(shared: &Shared) {
    let mut split = LineSplitter::new();
    let mut buf = [0u8; 512];
    let mut out = Vec::new();
    let mut pty: Option<Pty> = None;
    while !shared.stop.load(Ordering::Relaxed) {
        match std::mem::take(&mut *shared.cable.lock().unwrap_or_else(PoisonError::into_inner)) {
            Cable::Unchanged => {}
            Cable::Unplug => {
                // Closing both ends hangs the driver's descriptor up.
                pty = None;
                split.clear();
                shared.plugged.store(false, Ordering::Release);
            }
            Cable::Plug(p) => {
                pty = Some(*p);
                split.clear();
                shared.plugged.store(true, Ordering::Release);
            }
        }
        let mut idle = pty.is_none();
        let n = match pty.as_mut() {
            None => 0,
            Some((master, _)) => match master.read(&mut buf) {
                Ok(n) => n,
                Err(e) => {
                    idle = e.kind() != io::ErrorKind::TimedOut;
                    0
                }
            },
        };
        let now = Instant::now();
        out.clear();
        {
            let mut g = shared.inner();
            split.push(&buf[..n], |line| match line {
                Ok(l) => g.on_line(l, now, &mut out),
                Err(_) => {
                    if !g.mute {
                        Reply::Nack.encode_into(&mut out);
                    }
                }
            });
            if pty.is_some() {
                out.append(&mut g.outbox);
            }
            g.watchdog(now);
        }
        shared.changed.notify_all();
        if let Some((master, _)) = pty.as_mut()
            && !out.is_empty()
        {
            let _ = master.write_all(&out);
        }
        if idle {
            std::thread::sleep(TICK);
        }
    }
}
