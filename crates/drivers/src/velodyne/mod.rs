//! Velodyne VLP-16, VLP-32C and HDL-32E: packets to rotations of [`robotx_msgs::LidarPoint`].
//!
//! - [`model`]: each model's beam angles, offsets and firing timing, from the manuals.
//! - [`packet`]: a data packet (UDP 2368) decoded into a caller's buffer, no allocation.
//! - [`clock`]: microseconds past the hour made into stamps, across hour rollovers.
//! - [`frame`]: packets assembled into rotations cut at an azimuth, losses counted.
//! - [`position`]: position packets (UDP 8308): timestamp, PPS state, $GPRMC time and date.
//! - [`driver`]: a UDP receiver handing rotations to a sink, and a pcap replayer.
//! - [`node`]: the bus node publishing rotations on `sensors/lidar`, written in the loan.

pub mod clock;
pub mod driver;
pub mod frame;
pub mod model;
pub mod node;
pub mod packet;
pub mod position;

pub use clock::{Anchor, HourClock};
pub use driver::{
    DriverConfig, DriverStats, Pacing, ReplayConfig, ReplayError, ReplayStats, VelodyneDriver, replay_pcap,
    system_clock,
};
pub use frame::{FrameAssembler, FrameConfig, FrameSink, FrameStats, RotationBuffer, TimeSync};
pub use model::{ModelSpec, VelodyneModel};
pub use node::{StatsHandle, VelodyneConfig, VelodyneNode, VelodyneStats};
pub use packet::{Column, DecoderConfig, PacketDecoder, PacketError, PacketInfo, PacketPoints};
pub use position::{Nmea, NmeaError, PositionError, PositionPacket, PpsStatus, Rmc, parse_position_packet};

/// Default UDP port of data packets.
pub const DATA_PORT: u16 = 2368;
/// Default UDP port of position packets.
pub const POSITION_PORT: u16 = 8308;
