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
        let stop = Arc::new(AtomicBool::new(false));
        let stats = Arc::new(BridgeStats::default());
        let mut threads = Vec::new();
        let spawn = |name: &str, f: Box<dyn FnOnce() + Send>| {
            std::thread::Builder::new().name(name.into()).spawn(f).map_err(BoatEndError::Thread)
        };
        {
            let (b, s, st, sp, v, out) =
                (bus.clone(), session.clone(), stats.clone(), stop.clone(), cfg.vehicle.clone(), cfg.out_topics());
            threads.push(spawn(
                "gateway-out",
                Box::new(move || match Bus::new(&b, "gateway_out") {
                    Ok(bus) => {
                        if let Err(e) = run_outbound(&bus, &s, &v, &out, &st, &sp) {
                            tracing::error!(error = %e, "gateway out stopped");
                        }
                    }
                    Err(e) => tracing::error!(error = %e, "gateway out: joining the bus"),
                }),
            )?);
        }
        if !cfg.inbound.is_empty() {
            let (b, s, st, sp, v, inb) =
                (bus.clone(), session, stats.clone(), stop.clone(), cfg.vehicle.clone(), cfg.inbound.clone());
            threads.push(spawn(
                "gateway-in",
                Box::new(move || match Bus::new(&b, "gateway_in") {
                    Ok(bus) => {
                        if let Err(e) = run_inbound(&bus, &s, &v, &inb, &st, &sp) {
                            tracing::error!(error = %e, "gateway in stopped");
                        }
                    }
                    Err(e) => tracing::error!(error = %e, "gateway in: joining the bus"),
                }),
            )?);
        }
        tracing::info!(vehicle = cfg.vehicle.as_str(), listen = ?cfg.listen, connect = ?cfg.connect, "shore link up");
        Ok((Self { _link: link, stop, threads, stats }, node))
    }
}

impl Drop for BoatEnd {
    fn drop(&mut self) {
        self.stop.store(true, Ordering::Relaxed);
        for t in self.threads.drain(..) {
            let _ = t.join();
        }
    }
}
