//! The gateway: chosen bus topics out to zenoh, each at most at its rate, and chosen zenoh
//! topics back onto a bus, so the shore console watches the boat and nodes can run on separate
//! computers. Messages travel as the logs carry them (the JSON of `robotx_bus::log::codec`,
//! the same schemas Foxglove reads), on `robotx/<vehicle>/bus/<topic>`.
//!
//! A topic's rate limit keeps the newest message: at most one goes out each `1 / rate_hz`
//! (rate 0: every message), and the one sent is the latest seen, never a stale one queued. The
//! camera is the reason: 2.7 MB frames at 15 Hz do not fit a radio link, one a second does.
//!
//! A topic coming back is published on the local bus only if no local node writes it; the
//! gateway on the other side must not bridge it back (a topic goes one way per pair).

use robotx_bus::log::{FixedFormat, SliceFormat};
use robotx_bus::{Bus, BusError};
use robotx_msgs::{SliceTopic, Stamp, Topic, for_each_topic, topic::*};
use std::collections::HashMap;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::time::{Duration, Instant};
use zenoh::Wait;

/// One topic out, at most at `rate_hz` (0: every message).
#[derive(Clone, Debug, PartialEq)]
pub struct OutTopic {
    /// The bus topic.
    pub topic: String,
    /// Messages a second at most.
    pub rate_hz: f64,
}

/// The key a topic travels on.
pub fn topic_key(vehicle: &str, topic: &str) -> String {
    format!("robotx/{vehicle}/bus/{topic}")
}

/// The shore's default: what the console draws, the camera at 1 Hz.
pub fn console_topics() -> Vec<OutTopic> {
    let t = |topic: &str, rate_hz| OutTopic { topic: topic.into(), rate_hz };
    vec![
        t("nav/state", 10.0),
        t("tracking/features", 5.0),
        t("perception/features", 2.0),
        t("tracking/obstacles", 5.0),
        t("tracking/gates", 2.0),
        t("perception/dock", 2.0),
        t("acoustic/bearing", 0.0),
        t("acoustic/pinger", 2.0),
        t("acoustic/particles", 1.0),
        t("helm/command", 0.0),
        t("helm/decision", 5.0),
        t("helm/grid", 2.0),
        t("control/thrust", 10.0),
        t("mission/briefing", 0.0),
        t("mission/status", 0.0),
        t("mission/report", 0.0),
        t("system/estop", 0.0),
        t("shore/estop", 0.0),
        t("system/health", 0.0),
        t("system/events", 0.0),
        t("sensors/camera", 1.0),
        // Every detection, so the frame that crosses finds its own (matched by stamp).
        t("perception/placards", 0.0),
        t("perception/colours", 0.0),
        t("perception/light_sequence", 2.0),
    ]
}

/// Counts of the gateway's work.
#[derive(Debug, Default)]
pub struct BridgeStats {
    /// Messages seen on the bus on the topics going out.
    pub seen: AtomicU64,
    /// Messages sent to zenoh (the rest were replaced by a newer one within their rate).
    pub sent: AtomicU64,
    /// Messages received from zenoh and published on the bus.
    pub received: AtomicU64,
    /// Messages received that did not decode, or could not be published (counted, dropped).
    pub refused: AtomicU64,
}

/// Why the gateway could not start.
#[derive(Debug, thiserror::Error)]
pub enum BridgeError {
    /// A topic named that the table does not have.
    #[error("no topic {0:?} (see robotx_msgs::topic::TABLE)")]
    UnknownTopic(String),
    /// A rate that is not a number >= 0.
    #[error("{topic}: rate {rate} Hz (0 for every message, or a positive rate)")]
    Rate {
        /// The topic.
        topic: String,
        /// The rate.
        rate: f64,
    },
    /// The bus.
    #[error(transparent)]
    Bus(#[from] BusError),
    /// Zenoh.
    #[error("zenoh: {0}")]
    Zenoh(String),
    /// The Foxglove server.
    #[error("foxglove: {0}")]
    Foxglove(String),
}

type Poll<'a> = Box<dyn FnMut(Instant) -> Result<(), BusError> + 'a>;

/// Where [`pump`] puts the messages it sends: zenoh for the gateway, the Foxglove server's
/// channels for it.
pub(crate) trait Sink {
    /// False while nobody listens to `topic`: its messages are counted, not encoded.
    fn wants(&self, _topic: &'static str) -> bool {
        true
    }
    /// Sends one message (the logs' JSON) with its log time (the publisher's stamp); false when it
    /// could not go.
    fn put(&self, topic: &'static str, log_time: Stamp, bytes: Vec<u8>) -> bool;
}

/// `out` checked against the table, as topic → rate.
pub(crate) fn out_rates(out: &[OutTopic]) -> Result<HashMap<&str, f64>, BridgeError> {
    let mut want = HashMap::new();
    for o in out {
        if robotx_msgs::topic::info(&o.topic).is_none() {
            return Err(BridgeError::UnknownTopic(o.topic.clone()));
        }
        if !(o.rate_hz.is_finite() && o.rate_hz >= 0.0) {
            return Err(BridgeError::Rate { topic: o.topic.clone(), rate: o.rate_hz });
        }
        want.insert(o.topic.as_str(), o.rate_hz);
    }
    Ok(want)
}

struct Limiter {
    every: Option<Duration>,
    last: Option<Instant>,
}

impl Limiter {
    fn new(rate_hz: f64) -> Self {
        Self { every: (rate_hz > 0.0).then(|| Duration::from_secs_f64(1.0 / rate_hz)), last: None }
    }

    /// True when a message may go at `now`.
    fn due(&self, now: Instant) -> bool {
        !matches!((self.every, self.last), (Some(e), Some(l)) if now.duration_since(l) < e)
    }

    fn sent(&mut self, now: Instant) {
        self.last = Some(now);
    }
}

/// Sends `out` from `bus` to `session` until `stop` is set. Runs on the calling thread
/// (iceoryx2 ports are not `Send`): start it on a thread of its own.
pub fn run_outbound(
    bus: &Bus,
    session: &zenoh::Session,
    vehicle: &str,
    out: &[OutTopic],
    stats: &BridgeStats,
    stop: &AtomicBool,
) -> Result<(), BridgeError> {
    struct Zenoh<'a>(&'a zenoh::Session, &'a str);
    impl Sink for Zenoh<'_> {
        fn put(&self, topic: &'static str, _log_time: Stamp, bytes: Vec<u8>) -> bool {
            // Each message carries the gateway's UTC clock at sending (8 bytes, little-endian ns):
            // the console's link latency.
            let sent = crate::boat::utc_ns().to_le_bytes().to_vec();
            self.0
                .put(topic_key(self.1, topic), bytes)
                .attachment(sent)
                .wait()
                .map_err(|e| tracing::debug!(topic, error = %e, "zenoh put failed"))
                .is_ok()
        }
    }
    tracing::info!(vehicle, "gateway out: bridging");
    pump(bus, out, &Zenoh(session, vehicle), stats, stop, "gateway out")
}

/// Sends `out` from `bus` to `sink`, each topic at most at its rate and always the newest, until
/// `stop` is set; `what` names the loop in the log. Runs on the calling thread.
pub(crate) fn pump(
    bus: &Bus,
    out: &[OutTopic],
    sink: &dyn Sink,
    stats: &BridgeStats,
    stop: &AtomicBool,
    what: &str,
) -> Result<(), BridgeError> {
    let want = out_rates(out)?;
    let put = |topic: &'static str, log_time: Stamp, bytes: Vec<u8>| {
        let counter = if sink.put(topic, log_time, bytes) { &stats.sent } else { &stats.refused };
        counter.fetch_add(1, Ordering::Relaxed);
    };
    let mut polls: Vec<Poll<'_>> = Vec::new();
    macro_rules! out {
        (fixed $t:ident) => {{
            let name = <$t as Topic>::NAME;
            if let Some(&rate) = want.get(name) {
                let mut sub = bus.subscriber::<$t>()?;
                let mut lim = Limiter::new(rate);
                let mut pending: Option<(Stamp, <$t as Topic>::Msg)> = None;
                let put = &put;
                polls.push(Box::new(move |now| {
                    // Every message when the rate is 0; else the newest, once per period.
                    let every = lim.every.is_none();
                    let wanted = sink.wants(name);
                    let mut err = None;
                    let n = sub.drain_with_envelope(|e, m| {
                        if !every {
                            pending = Some((e.stamp, *m));
                        } else if wanted {
                            let mut b = Vec::new();
                            match <$t as FixedFormat>::encode(m, &mut b) {
                                Ok(()) => put(name, e.stamp, b),
                                Err(e) => err = Some(e),
                            }
                        }
                    })?;
                    stats.seen.fetch_add(n as u64, Ordering::Relaxed);
                    if let Some(e) = err {
                        return Err(e);
                    }
                    if wanted
                        && lim.due(now)
                        && let Some((stamp, m)) = pending.take()
                    {
                        let mut b = Vec::new();
                        <$t as FixedFormat>::encode(&m, &mut b)?;
                        put(name, stamp, b);
                        lim.sent(now);
                    }
                    Ok(())
                }));
            }
        }};
        (slice $t:ident) => {{
            let name = <$t as SliceTopic>::NAME;
            if let Some(&rate) = want.get(name) {
                let mut sub = bus.slice_subscriber::<$t>()?;
                let mut lim = Limiter::new(rate);
                let put = &put;
                polls.push(Box::new(move |now| {
                    // Encoded only when due: a camera frame costs milliseconds to write.
                    let due = lim.due(now) && sink.wants(name);
                    let mut latest: Option<(Stamp, Result<Vec<u8>, BusError>)> = None;
                    let n = sub.drain_with_envelope(|e, h, d| {
                        if due {
                            let mut b = Vec::new();
                            latest = Some((e.stamp, <$t as SliceFormat>::encode(h, d, &mut b).map(|()| b)));
                        }
                    })?;
                    stats.seen.fetch_add(n as u64, Ordering::Relaxed);
                    if let Some((stamp, b)) = latest {
                        put(name, stamp, b?);
                        lim.sent(now);
                    }
                    Ok(())
                }));
            }
        }};
    }
    for_each_topic!(out);
    tracing::info!(topics = polls.len(), "{what}: sending");
    while !stop.load(Ordering::Relaxed) {
        let now = Instant::now();
        for p in &mut polls {
            if let Err(e) = p(now) {
                stats.refused.fetch_add(1, Ordering::Relaxed);
                tracing::warn!(error = %e, "{what}: a topic failed");
            }
        }
        std::thread::sleep(Duration::from_millis(2));
    }
    Ok(())
}

type Emit = Box<dyn FnMut(&[u8]) -> Result<(), BusError>>;

/// One message off the link.
#[derive(Clone, Debug, PartialEq)]
pub struct Received {
    /// The bus topic.
    pub topic: String,
    /// The log's JSON.
    pub bytes: Vec<u8>,
    /// The sending gateway's UTC clock when it sent the message, ns (`None`: nothing attached,
    /// or not 8 bytes).
    pub sent_ns: Option<i64>,
}

/// Subscribes to `pattern` (a topic, or `**` for all) of `vehicle`'s gateway: each message goes
/// to `tx`; one that finds `tx` full is counted in `dropped`.
pub fn subscribe(
    session: &zenoh::Session,
    vehicle: &str,
    pattern: &str,
    tx: crossbeam_channel::Sender<Received>,
    dropped: Arc<AtomicU64>,
) -> Result<zenoh::pubsub::Subscriber<()>, BridgeError> {
    let prefix = topic_key(vehicle, "");
    session
        .declare_subscriber(topic_key(vehicle, pattern))
        .callback(move |s| {
            let topic = s.key_expr().as_str().strip_prefix(prefix.as_str()).unwrap_or_default().to_owned();
            let sent_ns =
                s.attachment().and_then(|a| <[u8; 8]>::try_from(a.to_bytes().as_ref()).ok()).map(i64::from_le_bytes);
            if tx.try_send(Received { topic, bytes: s.payload().to_bytes().into_owned(), sent_ns }).is_err() {
                dropped.fetch_add(1, Ordering::Relaxed);
            }
        })
        .wait()
        .map_err(|e| BridgeError::Zenoh(e.to_string()))
}

/// Publishes on `bus` what arrives from zenoh on `topics` until `stop` is set. Runs on the
/// calling thread; zenoh's callback only queues the bytes.
pub fn run_inbound(
    bus: &Bus,
    session: &zenoh::Session,
    vehicle: &str,
    topics: &[String],
    stats: &BridgeStats,
    stop: &AtomicBool,
) -> Result<(), BridgeError> {
    let mut emit: HashMap<&'static str, Emit> = HashMap::new();
    for t in topics {
        if robotx_msgs::topic::info(t).is_none() {
            return Err(BridgeError::UnknownTopic(t.clone()));
        }
    }
    macro_rules! inb {
        (fixed $t:ident) => {{
            if topics.iter().any(|t| t == <$t as Topic>::NAME) {
                let mut p = bus.publisher::<$t>(true)?;
                emit.insert(
                    <$t as Topic>::NAME,
                    Box::new(move |b| p.send(robotx_bus::wall_clock(), &<$t as FixedFormat>::decode(b)?)),
                );
            }
        }};
        (slice $t:ident) => {{
            if topics.iter().any(|t| t == <$t as SliceTopic>::NAME) {
                let mut p = bus.slice_publisher::<$t>(true)?;
                emit.insert(
                    <$t as SliceTopic>::NAME,
                    Box::new(move |b| {
                        let (h, d) = <$t as SliceFormat>::decode(b)?;
                        p.send(robotx_bus::wall_clock(), &h, &d)
                    }),
                );
            }
        }};
    }
    for_each_topic!(inb);
    let (tx, rx) = crossbeam_channel::bounded::<Received>(1024);
    let dropped = Arc::new(AtomicU64::new(0));
    let _subs = topics
        .iter()
        .map(|t| subscribe(session, vehicle, t, tx.clone(), dropped.clone()))
        .collect::<Result<Vec<_>, _>>()?;
    tracing::info!(topics = emit.len(), vehicle, "gateway in: bridging");
    while !stop.load(Ordering::Relaxed) {
        let Ok(Received { topic, bytes, .. }) = rx.recv_timeout(Duration::from_millis(20)) else { continue };
        match emit.get_mut(topic.as_str()).map(|e| e(&bytes)) {
            Some(Ok(())) => {
                stats.received.fetch_add(1, Ordering::Relaxed);
            }
            Some(Err(e)) => {
                stats.refused.fetch_add(1, Ordering::Relaxed);
                tracing::warn!(topic, error = %e, "gateway in: refused");
            }
            None => {
                stats.refused.fetch_add(1, Ordering::Relaxed);
            }
        }
    }
    stats.refused.fetch_add(dropped.load(Ordering::Relaxed), Ordering::Relaxed);
    Ok(())
}
