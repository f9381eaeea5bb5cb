//! Sensor models: what the boat's lidar, camera, GPS and compass, and hydrophones would see in
//! the simulated world, in the formats the drivers publish, with the water's noise and clutter.

pub mod camera;
pub mod config;
pub mod faults;
pub mod geometry;
pub mod gnss;
pub mod hydrophone;
pub mod lidar;
pub mod motion;
pub mod noise;
pub mod scene;
pub mod suite;
