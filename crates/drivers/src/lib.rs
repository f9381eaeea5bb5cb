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
//! - [`daq`]: the hydrophone DAQ's framed UDP stream, put back in sample order with losses
//!   counted to the sample, on `sensors/hydrophones`.
//! - [`ocu`]: the operator control unit's serial radio link: heartbeat, e-stop button, explicit
//!   release and manual sticks, on `system/estop` and `control/thrust_manual`.
//! - [`estop`]: the e-stop chain that chooses the motors' command among the autonomy's, a
//!   human's and zero (e-stop, lost commands or heartbeat).
//! - [`gnss`]: GPS and compass over NMEA 0183 on a serial port: `nav/fix` and `nav/heading`
//!   with receive latency, stale and jump flags; every bad line counted by reason.
//! - [`pcap`]: classic libpcap captures read as UDP datagrams, for tests and replay.
//! - [`roboteq`]: the Roboteq motor controller on a serial port: protocol, thrust mapping, the
//!   IO-thread driver with its watchdog and reconnection, the `roboteq` bus node
//!   (`control/thrust` in, `drivers/motors` out) and a fake controller on a pty for tests.
//!
//! - [`camera`]: a V4L2 camera (through the `v4l` crate) or a directory of PNG files for bench
//!   tests, as RGB8 frames on `sensors/camera`, every lost frame counted.
//!
//! See `README.md` for what is supported and the counts measured on the sample captures.

pub mod boat;
pub mod camera;
pub mod daq;
pub mod estop;
pub mod gnss;
pub mod ocu;
pub mod pcap;
pub mod roboteq;
pub mod velodyne;
