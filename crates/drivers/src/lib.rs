//! Drivers: NMEA 0183 GPS/compass, the Roboteq motor controller, Velodyne lidar, camera,
//! hydrophone DAQ and the e-stop/OCU link. Each driver publishes the same topics the simulator
//! does. This crate holds no code until the driver issues.
