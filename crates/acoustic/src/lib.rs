//! Acoustics (paper section 4): ping detection, bearing and elevation by delay-and-sum
//! beamforming on the hydrophone T, and the pinger's position from the bearings.
//!
//! [`detect`] finds pings in the hydrophone stream with a matched filter and a constant
//! false-alarm rate; [`beam`] turns a ping's narrowband snapshot into a direction; [`node`]
//! puts them on the bus. All but `node` are pure computation that knows nothing of the bus.

pub mod beam;
pub mod detect;
pub mod node;

pub use beam::{Beamformer, Direction};
pub use detect::{C64, DetectError, DetectorParams, Ping, PingDetector, ping_in_window};
pub use node::{BearingCounts, BearingNode, BearingParams};
