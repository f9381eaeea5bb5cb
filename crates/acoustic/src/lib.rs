//! Acoustics (paper section 4): ping detection, bearing and elevation by delay-and-sum
//! beamforming on the hydrophone T (eqs. 5-8), and the pinger's position from the bearings
//! (eqs. 9-11).
//!
//! [`detect`] finds pings in the hydrophone stream with a matched filter and a constant
//! false-alarm rate; [`beam`] turns a ping's narrowband snapshot into a direction; [`fusion`]
//! fuses bearings into a position (the paper's particle filter, with a Gauss-Newton
//! cross-check); [`node`] puts them on the bus, with [`config`]'s parameters. All but `node` are pure computation that knows
//! nothing of the bus.

mod bank;
pub mod beam;
pub mod config;
pub mod detect;
pub mod fusion;
pub mod node;

pub use beam::{Beamformer, Direction};
pub use config::{ACOUSTIC_TOML, AcousticConfig, ConfigError};
pub use detect::{C64, DetectError, DetectorParams, Ping, PingDetector, ping_in_window};
pub use fusion::{BearingObs, FusionParams, Likelihood, ParticleFilter};
pub use node::{BearingCounts, BearingNode, BearingParams, PingerCounts, PingerNode};
