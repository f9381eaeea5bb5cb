//! The boat-to-shore link's commands: what the shore console may ask of the boat, signed so
//! that only the holder of the pre-shared key can ask it, numbered and stamped so that nothing
//! old or replayed is obeyed.
//!
//! - [`command`]: the 80-byte wire format, HMAC-SHA256 over every other byte;
//! - [`key`]: the pre-shared key file (hex, owner-only);
//! - [`auth`]: [`Signer`] on the shore, [`Verifier`] on the boat, refusals counted by reason;
//! - [`gate`]: [`ShoreGate`], the boat's state from what it accepted: the shore's e-stop (an
//!   authentic one is always obeyed), auto/manual, and manual thrust zeroed when the link is
//!   lost for more than a second.
//!
//! - [`bridge`]: the gateway: chosen bus topics out to zenoh at their rates (the camera
//!   reduced), chosen zenoh topics back onto a bus;
//! - [`config`]: the link's file;
//! - [`boat`]: the boat's end started from it (the gate's node and the gateway's threads);
//! - [`node`]: [`ShoreGateNode`], the gate on the bus (`shore/estop`, `shore/thrust`, for the
//!   e-stop chain);
//! - [`transport`]: zenoh peers over TCP: [`BoatLink`] receives the commands, [`ShoreLink`]
//!   sends them;
//! - [`foxglove`] (feature `foxglove`): the gateway's topics served over Foxglove's WebSocket
//!   protocol, for the Foxglove app.
//!
//! The rules are transport-free: the gate decides from the bytes alone.

pub mod auth;
pub mod boat;
pub mod bridge;
pub mod command;
pub mod config;
#[cfg(feature = "foxglove")]
pub mod foxglove;
pub mod gate;
pub mod key;

pub use auth::{Refusal, RefusalCounts, Signer, Verifier, VerifierParams};
pub use command::{CommandKind, ShoreCommand};
pub use gate::{GateOutput, ShoreGate, ShoreMode};
pub use key::{Key, KeyError};
pub mod node;
pub mod transport;

pub use node::ShoreGateNode;
pub use transport::{BoatLink, Endpoints, LinkError, ShoreLink};

/// The zenoh the link is built on, for the console and the tests.
pub use zenoh;
