//! One MQTT session on its own thread, shared by the team's [`crate::Link`] and the
//! [`crate::Judges`]: a fixed client id, a persistent session (`clean_session = false`), QoS 1
//! everywhere, reconnection with exponential back-off, and an outbox that keeps every message
//! until the broker's PUBACK.
//!
//! Why an outbox of our own: rumqttc keeps in-flight publishes only while its event loop holds
//! them; requests made while it is disconnected wait in its request channel (and block the
//! caller once that is full), and its retransmissions are dropped when the broker comes back
//! without the session. Here every message stays in the outbox until acknowledged, and after
//! each reconnection the session starts a fresh rumqttc client and re-sends everything not yet
//! acknowledged, in order. A message whose PUBACK was lost in the crash goes twice; the
//! receiver sees the same `seq` again (the judges count such duplicates, see
//! [`crate::judges::Counts`]).
//!
//! Acknowledgements are matched to messages by packet id: with a fresh rumqttc state per
//! connection and only QoS 1 publishes, rumqttc emits `Outgoing::Publish(pkid)` in the order of
//! our `try_publish` calls, so the n-th such event names the n-th message handed over.

use crossbeam_channel::{Receiver, RecvTimeoutError, Sender};
use rumqttc::{Client, Connection, Event, MqttOptions, Outgoing, Packet, QoS};
use std::collections::{BTreeMap, HashMap, VecDeque};
use std::sync::{Arc, Mutex, PoisonError};
use std::thread::JoinHandle;
use std::time::{Duration, Instant};

/// Where and how to connect.
#[derive(Debug, Clone)]
pub struct SessionConfig {
    /// Broker host.
    pub host: String,
    /// Broker port.
    pub port: u16,
    /// The fixed client id (the broker keeps the session under it).
    pub client_id: String,
    /// MQTT keep-alive.
    pub keep_alive: Duration,
    /// First reconnection delay; doubled after each failure up to `reconnect_max`.
    pub reconnect_min: Duration,
    /// Longest reconnection delay.
    pub reconnect_max: Duration,
    /// Most messages kept unacknowledged; past it the oldest is dropped (and counted).
    pub outbox_cap: usize,
}

/// A session's counters.
#[derive(Debug, Default, Clone, Copy, PartialEq, Eq)]
pub struct SessionStats {
    /// Connections made (CONNACK received).
    pub connects: u64,
    /// Connections lost or refused.
    pub connection_errors: u64,
    /// True while connected.
    pub connected: bool,
    /// Messages queued for publishing.
    pub queued: u64,
    /// Messages the broker acknowledged.
    pub acked: u64,
    /// Messages sent again after a reconnection.
    pub resent: u64,
    /// Messages dropped because the outbox was full.
    pub outbox_dropped: u64,
    /// Messages waiting for an acknowledgement now.
    pub outbox_len: u64,
}

/// What the session thread reports to its owner. Called on the session thread.
pub trait Handler: Send + 'static {
    /// A message arrived on a subscribed topic.
    fn message(&mut self, topic: &str, payload: &[u8]);
    /// Connected (CONNACK), with whether the broker still had the session.
    fn connected(&mut self, _session_present: bool) {}
}

enum Request {
    Publish { topic: String, payload: Vec<u8>, retain: bool },
    Stop,
}

struct Entry {
    topic: String,
    payload: Vec<u8>,
    retain: bool,
    /// Handed to the current connection's client.
    sent: bool,
    /// Sent on an earlier connection too.
    was_sent: bool,
}

/// A running session; dropping it stops the thread.
pub struct Session {
    tx: Sender<Request>,
    stats: Arc<Mutex<SessionStats>>,
    thread: Option<JoinHandle<()>>,
}

impl Session {
    /// Starts the session thread, which subscribes to `subscriptions` (QoS 1) on every
    /// connection and hands what arrives to `handler`.
    pub fn start(cfg: SessionConfig, subscriptions: Vec<String>, handler: impl Handler) -> std::io::Result<Session> {
        let (tx, rx) = crossbeam_channel::unbounded();
        let stats = Arc::new(Mutex::new(SessionStats::default()));
        let st = stats.clone();
        let thread = std::thread::Builder::new()
            .name(format!("mqtt-{}", cfg.client_id))
            .spawn(move || Worker::new(cfg, subscriptions, handler, rx, st).run())?;
        Ok(Session { tx, stats, thread: Some(thread) })
    }

    /// Queues `payload` on `topic` at QoS 1; it is kept until the broker acknowledges it.
    pub fn publish(&self, topic: String, payload: Vec<u8>, retain: bool) {
        // The worker only goes away when the session is dropped.
        let _ = self.tx.send(Request::Publish { topic, payload, retain });
    }

    /// The counters now.
    pub fn stats(&self) -> SessionStats {
        *self.stats.lock().unwrap_or_else(PoisonError::into_inner)
    }
}

impl Drop for Session {
    fn drop(&mut self) {
        let _ = self.tx.send(Request::Stop);
        if let Some(t) = self.thread.take() {
            let _ = t.join();
        }
    }
}

struct Live {
    client: Client,
    conn: Connection,
    connected: bool,
    /// Outbox keys in the order handed to `client`, not yet given a packet id.
    awaiting_pkid: VecDeque<u64>,
    by_pkid: HashMap<u16, u64>,
}

struct Worker<H> {
    cfg: SessionConfig,
    subscriptions: Vec<String>,
    handler: H,
    rx: Receiver<Request>,
    stats: Arc<Mutex<SessionStats>>,
    outbox: BTreeMap<u64, Entry>,
    next_key: u64,
    live: Option<Live>,
    backoff: Duration,
    next_attempt: Instant,
}

impl<H: Handler> Worker<H> {
    fn new(
        cfg: SessionConfig,
        subscriptions: Vec<String>,
        handler: H,
        rx: Receiver<Request>,
        stats: Arc<Mutex<SessionStats>>,
    ) -> Self {
        let backoff = cfg.reconnect_min;
        Self {
            cfg,
            subscriptions,
            handler,
            rx,
            stats,
            outbox: BTreeMap::new(),
            next_key: 0,
            live: None,
            backoff,
            next_attempt: Instant::now(),
        }
    }

    fn stat(&self, f: impl FnOnce(&mut SessionStats)) {
        f(&mut self.stats.lock().unwrap_or_else(PoisonError::into_inner));
    }

    fn run(mut self) {
        loop {
            // Our requests first: they are never lost, whatever the connection does.
            loop {
                match self.rx.try_recv() {
                    Ok(Request::Publish { topic, payload, retain }) => self.queue(topic, payload, retain),
                    Ok(Request::Stop) | Err(crossbeam_channel::TryRecvError::Disconnected) => {
                        if let Some(l) = &self.live {
                            let _ = l.client.try_disconnect();
                        }
                        return;
                    }
                    Err(crossbeam_channel::TryRecvError::Empty) => break,
                }
            }
            if self.live.is_none() {
                let now = Instant::now();
                if now < self.next_attempt {
                    // Wait for a request or the next attempt, whichever first.
                    match self.rx.recv_timeout(self.next_attempt - now) {
                        Ok(Request::Publish { topic, payload, retain }) => self.queue(topic, payload, retain),
                        Ok(Request::Stop) | Err(RecvTimeoutError::Disconnected) => return,
                        Err(RecvTimeoutError::Timeout) => {}
                    }
                    continue;
                }
                self.open();
            }
            self.send_unsent();
            self.poll();
        }
    }

    fn queue(&mut self, topic: String, payload: Vec<u8>, retain: bool) {
        if self.outbox.len() >= self.cfg.outbox_cap.max(1)
            && let Some((k, e)) = self.outbox.pop_first()
        {
            tracing::warn!(topic = e.topic, key = k, "outbox full: dropping the oldest unacknowledged message");
            self.stat(|s| s.outbox_dropped += 1);
        }
        self.outbox.insert(self.next_key, Entry { topic, payload, retain, sent: false, was_sent: false });
        self.next_key += 1;
        let n = self.outbox.len() as u64;
        self.stat(|s| {
            s.queued += 1;
            s.outbox_len = n;
        });
    }

    /// A fresh rumqttc client for a new connection attempt: no state carried over, so the
    /// outbox alone decides what is sent again.
    fn open(&mut self) {
        let mut o = MqttOptions::new(self.cfg.client_id.clone(), self.cfg.host.clone(), self.cfg.port);
        o.set_keep_alive(self.cfg.keep_alive.max(Duration::from_secs(1)));
        o.set_clean_session(false);
        o.set_max_packet_size(1 << 20, 1 << 20);
        let (client, conn) = Client::new(o, 64);
        for t in &self.subscriptions {
            if let Err(e) = client.try_subscribe(t.clone(), QoS::AtLeastOnce) {
                tracing::warn!(topic = t, error = %e, "subscribe request refused");
            }
        }
        for e in self.outbox.values_mut() {
            e.was_sent |= e.sent;
            e.sent = false;
        }
        self.live =
            Some(Live { client, conn, connected: false, awaiting_pkid: VecDeque::new(), by_pkid: HashMap::new() });
    }

    fn send_unsent(&mut self) {
        let Some(l) = self.live.as_mut().filter(|l| l.connected) else { return };
        let mut resent = 0;
        for (&k, e) in self.outbox.iter_mut().filter(|(_, e)| !e.sent) {
            match l.client.try_publish(e.topic.clone(), QoS::AtLeastOnce, e.retain, e.payload.clone()) {
                Ok(()) => {
                    e.sent = true;
                    resent += u64::from(e.was_sent);
                    l.awaiting_pkid.push_back(k);
                }
                // rumqttc's request channel is full: the rest goes on a later pass, in order.
                Err(_) => break,
            }
        }
        if resent > 0 {
            self.stat(|s| s.resent += resent);
        }
    }

    fn poll(&mut self) {
        let Some(l) = self.live.as_mut() else { return };
        // Short while connected, so our requests wait little; long enough to connect when not.
        let wait = if l.connected { Duration::from_millis(20) } else { Duration::from_secs(3) };
        match l.conn.recv_timeout(wait) {
            Err(rumqttc::RecvTimeoutError::Timeout) => {}
            Err(rumqttc::RecvTimeoutError::Disconnected) => self.lost("request channel closed".into()),
            Ok(Err(e)) => self.lost(e.to_string()),
            Ok(Ok(Event::Incoming(Packet::ConnAck(c)))) => {
                l.connected = true;
                self.backoff = self.cfg.reconnect_min;
                tracing::info!(
                    client = self.cfg.client_id,
                    session_present = c.session_present,
                    "connected to the broker"
                );
                self.stat(|s| {
                    s.connects += 1;
                    s.connected = true;
                });
                self.handler.connected(c.session_present);
            }
            Ok(Ok(Event::Outgoing(Outgoing::Publish(pkid)))) => {
                if let Some(k) = l.awaiting_pkid.pop_front() {
                    l.by_pkid.insert(pkid, k);
                }
            }
            Ok(Ok(Event::Incoming(Packet::PubAck(a)))) => {
                if let Some(k) = l.by_pkid.remove(&a.pkid) {
                    self.outbox.remove(&k);
                    let n = self.outbox.len() as u64;
                    self.stat(|s| {
                        s.acked += 1;
                        s.outbox_len = n;
                    });
                }
            }
            Ok(Ok(Event::Incoming(Packet::Publish(p)))) => self.handler.message(&p.topic, &p.payload),
            Ok(Ok(_)) => {}
        }
    }

    fn lost(&mut self, reason: String) {
        tracing::warn!(client = self.cfg.client_id, reason, retry_in = ?self.backoff, "broker connection lost");
        self.live = None;
        self.next_attempt = Instant::now() + self.backoff;
        self.backoff = (self.backoff * 2).min(self.cfg.reconnect_max);
        self.stat(|s| {
            s.connection_errors += 1;
            s.connected = false;
        });
    }
}
