//! The boat's end of the link, started from the link's file: the zenoh peer, the `shore_gate`
//! node for the executor, and the gateway's threads (out, and in when topics come in), each with
//! its own bus handle. Dropping the [`BoatEnd`] stops the threads.

use crate::VerifierParams;
use crate::bridge::{BridgeStats, run_inbound, run_outbound};
use crate::config::LinkConfig;
use crate::gate::ShoreGate;
use crate::key::Key;
use crate::node::ShoreGateNode;
use crate::transport::{self, BoatLink};
use robotx_bus::{Bus, BusConfig};
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::thread::JoinHandle;

/// Why the boat's end did not start.
#[derive(Debug, thiserror::Error)]
pub enum BoatEndError {
    /// The key file.
    #[error(transparent)]
    Key(#[from] crate::key::KeyError),
    /// Zenoh.
    #[error(transparent)]
    Link(#[from] transport::LinkError),
    /// A thread could not start.
    #[error("starting the gateway: {0}")]
    Thread(std::io::Error),
}

/// The running boat end.
pub struct BoatEnd {
    _link: BoatLink,
    stop: Arc<AtomicBool>,
    threads: Vec<JoinHandle<()>>,
    /// The gateway's counts (out and in).
    pub stats: Arc<BridgeStats>,
}

/// The host's UTC clock, ns: what the console signs with.
pub fn utc_ns() -> i64 {
    std::time::SystemTime::now().duration_since(std::time::UNIX_EPOCH).map_or(0, |d| d.as_nanos() as i64)
}

impl BoatEnd {
    /// Opens the peer and starts the gateway on `bus`; the node goes to the executor.
    pub fn start(cfg: &LinkConfig, bus: &BusConfig) -> Result<(Self, ShoreGateNode), BoatEndError> {
        let key = Key::from_file(cfg.key_id, &cfg.key_file)?;
        let session = transport::open(&cfg.endpoints())?;
        let (link, commands) = BoatLink::start(session.clone(), &cfg.vehicle)?;
        let params = VerifierParams { max_age_s: cfg.max_age_s, ..Default::default() };
        let node = ShoreGateNode::new(ShoreGate::new(vec![key], params, cfg.link_timeout_s), commands, utc_ns);
        let mut end = Self {
            _link: link,
            stop: Arc::new(AtomicBool::new(false)),
            threads: Vec::new(),
            stats: Arc::new(BridgeStats::default()),
        };
        // On an error below, `end` drops: the threads already started stop and are joined.
        let (s, st, sp, v, out) =
            (session.clone(), end.stats.clone(), end.stop.clone(), cfg.vehicle.clone(), cfg.out_topics());
        end.threads.push(
            gateway_thread("gateway_out", bus, move |b| run_outbound(b, &s, &v, &out, &st, &sp))
                .map_err(BoatEndError::Thread)?,
        );
        if !cfg.inbound.is_empty() {
            let (st, sp, v, inb) = (end.stats.clone(), end.stop.clone(), cfg.vehicle.clone(), cfg.inbound.clone());
            end.threads.push(
                gateway_thread("gateway_in", bus, move |b| run_inbound(b, &session, &v, &inb, &st, &sp))
                    .map_err(BoatEndError::Thread)?,
            );
        }
        tracing::info!(vehicle = cfg.vehicle.as_str(), listen = ?cfg.listen, connect = ?cfg.connect, "shore link up");
        Ok((end, node))
    }
}

/// A gateway thread named `name`: its own bus handle (iceoryx2 ports are not `Send`), then
/// `run` until the stop flag it holds is set; a failure is logged.
pub(crate) fn gateway_thread(
    name: &'static str,
    bus: &BusConfig,
    run: impl FnOnce(&Bus) -> Result<(), crate::bridge::BridgeError> + Send + 'static,
) -> std::io::Result<JoinHandle<()>> {
    let bus = bus.clone();
    std::thread::Builder::new().name(name.into()).spawn(move || match Bus::new(&bus, name) {
        Ok(b) => {
            if let Err(e) = run(&b) {
                tracing::error!(thread = name, error = %e, "gateway stopped");
            }
        }
        Err(e) => tracing::error!(thread = name, error = %e, "gateway: joining the bus"),
    })
}

impl Drop for BoatEnd {
    fn drop(&mut self) {
        self.stop.store(true, Ordering::Relaxed);
        for t in self.threads.drain(..) {
            let _ = t.join();
        }
    }
}
