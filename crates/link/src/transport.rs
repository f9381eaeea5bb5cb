//! The link's transport: zenoh (the engine under ROS 2's rmw_zenoh), peer to peer over TCP
//! with explicit endpoints and no multicast scouting, so a course LAN full of other teams'
//! traffic finds nothing by accident.
//!
//! Keys: `robotx/<vehicle>/command` carries the shore's signed commands to the boat.

use crossbeam_channel::{Receiver, Sender, TrySendError};
use std::sync::Arc;
use std::sync::atomic::{AtomicU64, Ordering};
use zenoh::Wait;

/// Why the link could not open.
#[derive(Debug, thiserror::Error)]
pub enum LinkError {
    /// A config key zenoh refused (a malformed endpoint, say).
    #[error("zenoh config {key}: {reason}")]
    Config {
        /// The key.
        key: String,
        /// Zenoh's reason.
        reason: String,
    },
    /// Zenoh could not open the session or declare an entity.
    #[error("zenoh: {0}")]
    Zenoh(String),
    /// The vehicle name is not a single key-expression chunk.
    #[error("vehicle {0:?}: letters, digits, '-' and '_' only")]
    Vehicle(String),
}

/// Where a peer listens and whom it connects to: zenoh endpoints such as `tcp/0.0.0.0:7447`.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct Endpoints {
    /// Endpoints to listen on.
    pub listen: Vec<String>,
    /// Endpoints to connect to.
    pub connect: Vec<String>,
}

fn json_list(v: &[String]) -> String {
    serde_json::to_string(v).unwrap_or_else(|_| "[]".into())
}

/// Opens a zenoh peer on `ep`.
pub fn open(ep: &Endpoints) -> Result<zenoh::Session, LinkError> {
    let mut c = zenoh::Config::default();
    let mut set = |key: &str, value: String| {
        c.insert_json5(key, &value).map_err(|e| LinkError::Config { key: key.into(), reason: e.to_string() })
    };
    set("mode", "\"peer\"".into())?;
    set("listen/endpoints", json_list(&ep.listen))?;
    set("connect/endpoints", json_list(&ep.connect))?;
    set("scouting/multicast/enabled", "false".into())?;
    zenoh::open(c).wait().map_err(|e| LinkError::Zenoh(e.to_string()))
}

/// The key of `vehicle`'s commands.
pub fn command_key(vehicle: &str) -> Result<String, LinkError> {
    let ok = !vehicle.is_empty() && vehicle.bytes().all(|b| b.is_ascii_alphanumeric() || b == b'-' || b == b'_');
    if !ok {
        return Err(LinkError::Vehicle(vehicle.into()));
    }
    Ok(format!("robotx/{vehicle}/command"))
}

/// The boat's end: commands received, handed to the shore gate over a bounded channel.
pub struct BoatLink {
    _session: zenoh::Session,
    _sub: zenoh::pubsub::Subscriber<()>,
    dropped: Arc<AtomicU64>,
}

impl BoatLink {
    /// Subscribes to `vehicle`'s commands on `session`; the returned channel feeds a
    /// [`crate::node::ShoreGateNode`]. Commands the gate has not taken when 256 wait are
    /// dropped and counted (they would be stale by then).
    pub fn start(session: zenoh::Session, vehicle: &str) -> Result<(Self, Receiver<Vec<u8>>), LinkError> {
        let (tx, rx): (Sender<Vec<u8>>, _) = crossbeam_channel::bounded(256);
        let dropped = Arc::new(AtomicU64::new(0));
        let d = dropped.clone();
        let sub = session
            .declare_subscriber(command_key(vehicle)?)
            .callback(move |s| {
                if let Err(TrySendError::Full(_)) = tx.try_send(s.payload().to_bytes().into_owned()) {
                    d.fetch_add(1, Ordering::Relaxed);
                }
            })
            .wait()
            .map_err(|e| LinkError::Zenoh(e.to_string()))?;
        Ok((Self { _session: session, _sub: sub, dropped }, rx))
    }

    /// Commands dropped because the gate fell behind.
    pub fn dropped(&self) -> u64 {
        self.dropped.load(Ordering::Relaxed)
    }
}

/// The shore's end: sends signed commands.
pub struct ShoreLink {
    _session: zenoh::Session,
    publisher: zenoh::pubsub::Publisher<'static>,
}

impl ShoreLink {
    /// A publisher of `vehicle`'s commands on `session`.
    pub fn start(session: zenoh::Session, vehicle: &str) -> Result<Self, LinkError> {
        let publisher = session
            .declare_publisher(command_key(vehicle)?)
            .congestion_control(zenoh::qos::CongestionControl::Block)
            .priority(zenoh::qos::Priority::RealTime)
            .express(true)
            .wait()
            .map_err(|e| LinkError::Zenoh(e.to_string()))?;
        Ok(Self { _session: session, publisher })
    }

    /// Sends one command.
    pub fn send(&self, bytes: &[u8]) -> Result<(), LinkError> {
        self.publisher.put(bytes.to_vec()).wait().map_err(|e| LinkError::Zenoh(e.to_string()))
    }
}
