//! The shore console (`robotx-gs`): the boat's state from the shore link, drawn with egui, and
//! the operator's commands (E-STOP, auto/manual, manual thrust) signed and sent back over it.
//!
//! - [`state`]: what the console knows, built from the topics that cross the link;
//! - [`app`]: the screen, and [`app::CommandSink`], where its commands go;
//! - [`link`]: the sink and the feed over zenoh;
//! - [`replay`]: an MCAP log replayed with a timeline, play/pause and speed.
//!
//! The only crate with GUI dependencies: the onboard binary carries none.

pub mod app;
pub mod link;
pub mod replay;
pub mod state;

pub use app::{CommandSink, Console};
pub use state::BoatState;
