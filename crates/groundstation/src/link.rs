//! The console's end of the shore link: commands signed with the pre-shared key and sent over
//! zenoh; the boat's topics received from `robotx/<vehicle>/bus/**` into a channel the screen
//! drains each frame.

use crate::app::CommandSink;
use crossbeam_channel::Receiver;
use robotx_link::bridge::BridgeError;
use robotx_link::{CommandKind, ShoreLink, Signer};
use std::sync::Arc;
use std::sync::atomic::AtomicU64;

/// Signs and sends.
pub struct LinkSink {
    signer: Signer,
    link: ShoreLink,
    /// Sends that failed (logged).
    pub failed: u64,
}

impl LinkSink {
    /// A sink over `link` signing with `signer`.
    pub fn new(signer: Signer, link: ShoreLink) -> Self {
        Self { signer, link, failed: 0 }
    }
}

impl CommandSink for LinkSink {
    fn send(&mut self, kind: CommandKind, thrust: (f32, f32)) {
        let b = self.signer.sign(kind, thrust, robotx_link::boat::utc_ns());
        if let Err(e) = self.link.send(&b) {
            self.failed += 1;
            tracing::warn!(error = %e, ?kind, "command not sent");
        }
    }
}

/// The boat's topics as they arrive.
pub struct Feed {
    _sub: robotx_link::zenoh::pubsub::Subscriber<()>,
    /// The messages, with the gateway's send time.
    pub rx: Receiver<robotx_link::bridge::Received>,
    /// Messages dropped because the screen fell 8,192 behind.
    pub dropped: Arc<AtomicU64>,
}

impl Feed {
    /// Subscribes to every topic `vehicle`'s gateway sends on `session`.
    pub fn start(session: &robotx_link::zenoh::Session, vehicle: &str) -> Result<Self, BridgeError> {
        let (tx, rx) = crossbeam_channel::bounded(8192);
        let dropped = Arc::new(AtomicU64::new(0));
        let sub = robotx_link::bridge::subscribe(session, vehicle, "**", tx, dropped.clone())?;
        Ok(Self { _sub: sub, rx, dropped })
    }
}
