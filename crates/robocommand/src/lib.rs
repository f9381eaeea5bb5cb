//! RoboCommand, the judges' link (MQTT + protobuf, package `robocommand.robotx.v1`).
//!
//! - [`proto`]: the messages, mirroring `proto/robocommand.proto` by hand (no `protoc` at build).
//! - [`convert`]: course <-> [`robotx_msgs::Briefing`], our task reports out; refusals, never
//!   panics, on whatever the broker delivers.
//! - [`Link`]: the team's side: one persistent MQTT session, an outbox kept until PUBACK,
//!   per-vehicle sequence numbers, the 2 Hz heartbeat.
//! - [`Judges`]: the judges' side (the simulator serves it): the retained course, run starts,
//!   reports checked for sequence and run.
//! - [`ShoreLinkNode`]: the bus node `shore_link` between the stack and the link.

pub mod convert;
pub mod judges;
pub mod link;
pub mod node;
pub mod pacer;
pub mod proto;
pub mod session;
pub mod status;
pub mod topics;

pub use convert::ConvertError;
pub use judges::{Counts, Judges, JudgesConfig, JudgesView};
pub use link::{Link, LinkConfig, LinkError, LinkEvent, LinkHandle, LinkStats};
pub use node::ShoreLinkNode;
pub use pacer::Pacer;
pub use session::SessionStats;
pub use status::VehicleStatus;
