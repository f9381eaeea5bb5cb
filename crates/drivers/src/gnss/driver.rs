//! The serial side: a thread that opens the port by path, reads bytes, stamps each line when
//! its last byte arrived, decodes, and hands the messages to [`GpsNode`] over a channel. A port
//! that disappears (USB adapter pulled, device error) is reopened every
//! [`REOPEN_EVERY`] until it is back; its partial line is dropped.

use super::{Decoded, Gnss, GnssConfig, GnssCounts};
use robotx_bus::{BusError, Context, Node, NodeError, Output, Setup};
use robotx_msgs::{Stamp, topic};
use std::io::Read;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::mpsc::{Receiver, SyncSender, TrySendError};
use std::sync::{Arc, Mutex};
use std::time::Duration;

/// How long a read waits for bytes: the thread's stop latency.
const READ_TIMEOUT: Duration = Duration::from_millis(100);
/// The wait between attempts to open a port that is not there.
pub const REOPEN_EVERY: Duration = Duration::from_millis(500);
/// Messages held for the node: 10 s of a 10 Hz GPS with heading.
const QUEUE: usize = 256;
/// The node's period: how long a decoded message may wait before it is published.
const PERIOD: Duration = Duration::from_millis(10);

/// Errors starting the driver.
#[derive(Debug, thiserror::Error)]
pub enum GnssError {
    /// The IO thread could not be started.
    #[error("starting the GNSS thread: {0}")]
    Thread(#[from] std::io::Error),
    /// A configuration value cannot work.
    #[error("bad GNSS configuration: {0}")]
    Config(String),
}

/// The clock that stamps received lines: on the boat the Realtime executor's (UTC), in tests
/// whatever the test supplies.
pub trait ReceiveClock: Send + 'static {
    /// Now.
    fn now(&self) -> Stamp;
}

impl<F: Fn() -> Stamp + Send + 'static> ReceiveClock for F {
    fn now(&self) -> Stamp {
        self()
    }
}

/// UTC from the OS, the clock `Realtime` gives its nodes.
#[derive(Clone, Copy, Debug, Default)]
pub struct UtcClock;

impl ReceiveClock for UtcClock {
    fn now(&self) -> Stamp {
        let d = std::time::SystemTime::now().duration_since(std::time::UNIX_EPOCH).unwrap_or_default();
        Stamp(d.as_nanos().min(i64::MAX as u128) as i64)
    }
}

/// A running serial reader. Dropping it stops the thread.
pub struct GnssDriver {
    rx: Receiver<Decoded>,
    counts: Arc<Mutex<GnssCounts>>,
    stop: Arc<AtomicBool>,
    thread: Option<std::thread::JoinHandle<()>>,
}

impl GnssDriver {
    /// Starts reading `cfg.port` at `cfg.baud`. A port that is not there yet is retried, so
    /// this only fails when the thread cannot start or the configuration cannot work.
    pub fn start(cfg: &GnssConfig, clock: impl ReceiveClock) -> Result<Self, GnssError> {
        if cfg.baud == 0 || cfg.port.is_empty() {
            return Err(GnssError::Config(format!("port {:?} at {} baud", cfg.port, cfg.baud)));
        }
        let p = cfg.decode_params();
        if !(p.stale_after_s > 0.0 && p.jump_margin_m >= 0.0 && p.max_speed_mps > 0.0 && p.heading_sigma_deg >= 0.0) {
            return Err(GnssError::Config(format!("thresholds {p:?}")));
        }
        let (tx, rx) = std::sync::mpsc::sync_channel(QUEUE);
        let counts = Arc::new(Mutex::new(GnssCounts::default()));
        let stop = Arc::new(AtomicBool::new(false));
        let io = Io { cfg: cfg.clone(), gnss: Gnss::new(p), tx, counts: counts.clone(), stop: stop.clone() };
        let thread = std::thread::Builder::new().name("gnss-serial".into()).spawn(move || io.run(clock))?;
        Ok(Self { rx, counts, stop, thread: Some(thread) })
    }

    /// The next decoded message, if one is waiting.
    pub fn try_recv(&self) -> Option<Decoded> {
        self.rx.try_recv().ok()
    }

    /// The next decoded message, waiting up to `timeout`.
    pub fn recv_timeout(&self, timeout: Duration) -> Option<Decoded> {
        self.rx.recv_timeout(timeout).ok()
    }

    /// The counters as of the last read.
    pub fn counts(&self) -> GnssCounts {
        self.counts.lock().map(|c| c.clone()).unwrap_or_default()
    }
}

impl Drop for GnssDriver {
    fn drop(&mut self) {
        self.stop.store(true, Ordering::Relaxed);
        if let Some(t) = self.thread.take() {
            let _ = t.join();
        }
    }
}

struct Io {
    cfg: GnssConfig,
    gnss: Gnss,
    tx: SyncSender<Decoded>,
    counts: Arc<Mutex<GnssCounts>>,
    stop: Arc<AtomicBool>,
}

impl Io {
    fn run(mut self, clock: impl ReceiveClock) {
        let mut buf = [0u8; 1024];
        let mut warned_open = false;
        while !self.stop.load(Ordering::Relaxed) {
            let mut port = match serialport::new(&self.cfg.port, self.cfg.baud).timeout(READ_TIMEOUT).open() {
                Ok(p) => p,
                Err(e) => {
                    if !warned_open {
                        tracing::warn!(port = self.cfg.port, error = %e, "GPS port not open; retrying");
                        warned_open = true;
                    }
                    self.sleep(REOPEN_EVERY);
                    continue;
                }
            };
            warned_open = false;
            self.gnss.reset_line();
            self.gnss.counts_mut().opens += 1;
            self.publish_counts();
            tracing::info!(port = self.cfg.port, baud = self.cfg.baud, "GPS port open");
            while !self.stop.load(Ordering::Relaxed) {
                match port.read(&mut buf) {
                    Ok(0) => {
                        // A TTY reads 0 bytes when the other end hung up.
                        tracing::warn!(port = self.cfg.port, "GPS port hung up; reopening");
                        self.gnss.counts_mut().port_errors += 1;
                        break;
                    }
                    Ok(n) => {
                        // The read returns just after the chunk's last byte: every line that
                        // ended in it is stamped then.
                        let now = clock.now();
                        let (tx, gnss) = (&self.tx, &mut self.gnss);
                        let mut dropped = 0u64;
                        gnss.push(&buf[..n], &mut || now, &mut |d| {
                            if let Err(TrySendError::Full(_) | TrySendError::Disconnected(_)) = tx.try_send(d) {
                                dropped += 1;
                            }
                        });
                        if dropped > 0 {
                            tracing::warn!(dropped, "GPS messages dropped: the node is not taking them");
                        }
                        self.gnss.counts_mut().dropped += dropped;
                        self.publish_counts();
                    }
                    Err(e)
                        if e.kind() == std::io::ErrorKind::TimedOut || e.kind() == std::io::ErrorKind::Interrupted => {}
                    Err(e) => {
                        tracing::warn!(port = self.cfg.port, error = %e, "GPS port read failed; reopening");
                        self.gnss.counts_mut().port_errors += 1;
                        break;
                    }
                }
            }
            drop(port);
            self.publish_counts();
            self.sleep(REOPEN_EVERY);
        }
    }

    fn publish_counts(&self) {
        if let Ok(mut c) = self.counts.lock() {
            c.clone_from(self.gnss.counts());
        }
    }

    /// Sleeps up to `d`, waking early to stop.
    fn sleep(&self, d: Duration) {
        let step = Duration::from_millis(20);
        let mut left = d;
        while !left.is_zero() && !self.stop.load(Ordering::Relaxed) {
            let s = left.min(step);
            std::thread::sleep(s);
            left -= s;
        }
    }
}

/// Messages published by the node.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct GpsNodeCounts {
    /// Fixes published on `nav/fix`.
    pub fixes: u64,
    /// Headings published on `nav/heading`.
    pub headings: u64,
}

#[derive(Clone, Copy)]
struct Ports {
    fix: Output<topic::Fix>,
    heading: Output<topic::Heading>,
}

/// The `gps` node: publishes on `nav/fix` and `nav/heading` what the serial thread decoded,
/// with the stamps the thread gave (the fix's time, not the tick's).
pub struct GpsNode {
    driver: GnssDriver,
    ports: Option<Ports>,
    counts: GpsNodeCounts,
}

impl GpsNode {
    /// The node in front of a running driver.
    pub fn new(driver: GnssDriver) -> Self {
        Self { driver, ports: None, counts: GpsNodeCounts::default() }
    }

    /// What the node published.
    pub fn counts(&self) -> GpsNodeCounts {
        self.counts
    }

    /// The driver's counters (sentences by type, malformed lines by reason, port events).
    pub fn driver_counts(&self) -> GnssCounts {
        self.driver.counts()
    }
}

impl Node for GpsNode {
    fn name(&self) -> &str {
        "gps"
    }

    fn setup(&mut self, s: &mut Setup<'_>) -> Result<(), BusError> {
        self.ports = Some(Ports { fix: s.publish::<topic::Fix>()?, heading: s.publish::<topic::Heading>()? });
        s.period(PERIOD);
        Ok(())
    }

    fn tick(&mut self, ctx: &mut Context<'_>) -> Result<(), NodeError> {
        let Some(p) = self.ports else { return Err("gps not set up".into()) };
        while let Some(d) = self.driver.try_recv() {
            match d {
                Decoded::Fix(f) => {
                    ctx.publish(&p.fix, &f);
                    self.counts.fixes += 1;
                }
                Decoded::Heading(h) => {
                    ctx.publish(&p.heading, &h);
                    self.counts.headings += 1;
                }
            }
        }
        Ok(())
    }
}
