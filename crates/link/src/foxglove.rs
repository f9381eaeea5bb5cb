//! The live run for Foxglove: chosen bus topics served over Foxglove's WebSocket protocol (the
//! official SDK's server, subprotocol `foxglove.sdk.v1`: `foxglove.websocket.v1` renamed), for
//! teams that watch in the Foxglove app (Open connection → Foxglove WebSocket → `ws://HOST:PORT`)
//! rather than in our console.
//!
//! It is the gateway's loop ([`crate::bridge`]) with the SDK's channels in place of zenoh, so what
//! a client sees is what the logs hold:
//! - one channel per topic, named as on the bus and in the MCAP logs (`nav/state`, no leading
//!   slash), so a layout made on a log works on the live run;
//! - messages are the logs' JSON and schemas the codec's JSON Schemas (`robotx_bus::log::codec`:
//!   Foxglove's own `LocationFix`, `SceneUpdate`, `PointCloud` and `RawImage` where it has them);
//! - each topic at most at its rate and always the newest (the camera at 1 Hz by default), and a
//!   topic no client subscribes to is not encoded;
//! - the log time is the publisher's stamp on the bus (its clock when it sent, the logs' publish
//!   time): the simulator's clock in a simulated run, the wall clock on the boat.

use crate::bridge::{BridgeError, BridgeStats, OutTopic, Sink, out_rates, pump};
use foxglove::{ChannelBuilder, Context, PartialMetadata, RawChannel, Schema, WebSocketServer, WebSocketServerHandle};
use robotx_bus::log::{FixedFormat, SliceFormat};
use robotx_bus::{Bus, BusConfig};
use robotx_msgs::{SliceTopic, Stamp, Topic, for_each_topic, topic::*};
use std::collections::HashMap;
use std::net::{SocketAddr, ToSocketAddrs};
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::thread::JoinHandle;

/// Messages a slow client may have queued before its oldest are dropped (the SDK's default is
/// 1,024: a hundred camera frames of 3.7 MB each).
const BACKLOG: usize = 64;

/// `HOST:PORT` (a name or an address; port 0 for any free one) as the address to bind.
pub fn parse_addr(s: &str) -> Result<SocketAddr, BridgeError> {
    let bad = |why: String| BridgeError::Foxglove(format!("{s:?} is not HOST:PORT ({why})"));
    s.to_socket_addrs().map_err(|e| bad(e.to_string()))?.next().ok_or_else(|| bad("no address".into()))
}

/// The server, its channels advertised; [`FoxgloveServer::run`] feeds them from a bus. Dropping it
/// stops the server.
pub struct FoxgloveServer {
    _ctx: Arc<Context>,
    handle: Option<WebSocketServerHandle>,
    channels: HashMap<&'static str, Arc<RawChannel>>,
    topics: Vec<OutTopic>,
    addr: SocketAddr,
}

impl FoxgloveServer {
    /// Binds `addr` and advertises one channel for each of `topics` (checked as the gateway
    /// checks them).
    pub fn start(addr: SocketAddr, topics: &[OutTopic]) -> Result<Self, BridgeError> {
        let want = out_rates(topics)?;
        // A context of its own: its channels are this server's only (several may run in one process).
        let ctx = Context::new();
        let mut channels = HashMap::new();
        let mut add = |topic: &'static str, name: String, schema: String| -> Result<(), BridgeError> {
            if want.contains_key(topic) {
                let c = ChannelBuilder::new(topic)
                    .context(&ctx)
                    .message_encoding("json")
                    .schema(Schema::new(name, "jsonschema", schema.into_bytes()))
                    .build_raw()
                    .map_err(|e| BridgeError::Foxglove(format!("{topic}: {e}")))?;
                channels.insert(topic, c);
            }
            Ok(())
        };
        macro_rules! channel {
            (fixed $t:ident) => {
                add(<$t as Topic>::NAME, <$t as FixedFormat>::schema_name(), <$t as FixedFormat>::schema())?
            };
            (slice $t:ident) => {
                add(<$t as SliceTopic>::NAME, <$t as SliceFormat>::schema_name(), <$t as SliceFormat>::schema())?
            };
        }
        for_each_topic!(channel);
        let host = match addr {
            SocketAddr::V4(a) => a.ip().to_string(),
            SocketAddr::V6(a) => format!("[{}]", a.ip()),
        };
        let handle = WebSocketServer::new()
            .name("robotx")
            .bind(host, addr.port())
            .context(&ctx)
            .message_backlog_size(BACKLOG)
            .start_blocking()
            .map_err(|e| BridgeError::Foxglove(format!("listening on {addr}: {e}")))?;
        let addr = SocketAddr::new(addr.ip(), handle.port());
        tracing::info!(%addr, topics = channels.len(), "foxglove: serving");
        Ok(Self { _ctx: ctx, handle: Some(handle), channels, topics: topics.to_vec(), addr })
    }

    /// The address served (the port the system chose, if 0 was asked).
    pub fn local_addr(&self) -> SocketAddr {
        self.addr
    }

    /// What to open in Foxglove: `ws://HOST:PORT`.
    pub fn url(&self) -> String {
        format!("ws://{}", self.addr)
    }

    /// Clients connected now.
    pub fn clients(&self) -> usize {
        self.handle.as_ref().map_or(0, |h| h.client_count())
    }

    /// Feeds the channels from `bus` until `stop` is set, each topic at most at its rate. Runs on
    /// the calling thread (iceoryx2 ports are not `Send`); the SDK's own threads talk to clients.
    pub fn run(&self, bus: &Bus, stats: &BridgeStats, stop: &AtomicBool) -> Result<(), BridgeError> {
        pump(bus, &self.topics, self, stats, stop, "foxglove")
    }
}

impl Sink for FoxgloveServer {
    fn wants(&self, topic: &'static str) -> bool {
        self.channels.get(topic).is_some_and(|c| c.has_sinks())
    }

    fn put(&self, topic: &'static str, log_time: Stamp, bytes: Vec<u8>) -> bool {
        let Some(c) = self.channels.get(topic) else { return false };
        c.log_with_meta(&bytes, PartialMetadata { log_time: Some(log_time.0.max(0) as u64) });
        true
    }
}

impl Drop for FoxgloveServer {
    fn drop(&mut self) {
        if let Some(h) = self.handle.take() {
            h.stop().wait_blocking();
        }
    }
}

/// Serves `topics` of `bus` on `addr` until `stop` is set (a [`FoxgloveServer`] started and run on
/// the calling thread).
pub fn serve_foxglove(
    bus: &Bus,
    addr: SocketAddr,
    topics: &[OutTopic],
    stats: &BridgeStats,
    stop: &AtomicBool,
) -> Result<(), BridgeError> {
    FoxgloveServer::start(addr, topics)?.run(bus, stats, stop)
}

/// A [`FoxgloveServer`] fed on a thread of its own with its own bus handle, for `robotx run` and
/// `robotx sim --serve`. Dropping it stops the thread and the server.
pub struct FoxgloveThread {
    url: String,
    stop: Arc<AtomicBool>,
    thread: Option<JoinHandle<()>>,
    /// Messages seen on the bus, sent to the server (to its subscribed clients), refused.
    pub stats: Arc<BridgeStats>,
}

impl FoxgloveThread {
    /// Binds `addr` here (a bad or busy address is this error), then feeds it from `bus`.
    pub fn start(bus: &BusConfig, addr: SocketAddr, topics: &[OutTopic]) -> Result<Self, BridgeError> {
        let server = FoxgloveServer::start(addr, topics)?;
        let (url, stop, stats) = (server.url(), Arc::new(AtomicBool::new(false)), Arc::new(BridgeStats::default()));
        let (sp, st) = (stop.clone(), stats.clone());
        let thread = crate::boat::gateway_thread("foxglove", bus, move |b| server.run(b, &st, &sp))
            .map_err(|e| BridgeError::Foxglove(format!("starting its thread: {e}")))?;
        Ok(Self { url, stop, thread: Some(thread), stats })
    }

    /// `ws://HOST:PORT`.
    pub fn url(&self) -> &str {
        &self.url
    }
}

impl Drop for FoxgloveThread {
    fn drop(&mut self) {
        self.stop.store(true, Ordering::Relaxed);
        if let Some(t) = self.thread.take() {
            let _ = t.join();
        }
    }
}
