//! Sensor models: what the boat's lidar, camera, GPS and compass, and hydrophones would see in
//! the simulated world, in the formats the drivers publish, with the water's noise and clutter.

pub mod camera;
pub mod geometry;
pub mod motion;
pub mod noise;
pub mod scene;
