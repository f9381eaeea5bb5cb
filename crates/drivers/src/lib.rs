//! Drivers: NMEA 0183 GPS/compass, the Roboteq motor controller, Velodyne lidar, camera,
//! hydrophone DAQ and the e-stop/OCU link. Each driver publishes the same topics the simulator
//! does.
//!
//! Built so far:
//! - [`velodyne`]: VLP-16, VLP-32C and HDL-32E data and position packets decoded without
//!   allocation, assembled into rotations of [`robotx_msgs::LidarPoint`] with a
//!   [`robotx_msgs::LidarScanMeta`], stamped from the packets' hour clock, from a UDP socket or
//!   a capture; [`velodyne::VelodyneNode`] publishes them on `sensors/lidar`, written in place
//!   into the loaned sample.
//! - [`estop`]: the e-stop chain that chooses the motors' command among the autonomy's, a
//!   human's and zero (e-stop, lost commands or heartbeat).
//! - [`pcap`]: classic libpcap captures read as UDP datagrams, for tests and replay.
//!
//! See `README.md` for what is supported and the counts measured on the sample captures.

pub mod estop;
pub mod pcap;
pub mod velodyne;
