//! Vision: buoy colour by back-projection of lidar features into the camera (paper eq. 3 and
//! section 2.2), placard detection on extremal regions, and the light-buoy sequence (paper
//! Algorithm 2).
//!
//! [`camera`] is the calibrated camera and eq. 3; [`window`] the sub-window a feature should
//! fill; [`hsv`] OpenCV's 8-bit HSV and circular hue statistics; [`colour`] the classes.

pub mod camera;
pub mod colour;
pub mod hsv;
pub mod window;

pub use camera::{CameraModel, VehiclePose};
pub use colour::{ColourParams, ColourVote, RgbImage, classify, locate};
pub use window::{Margin, ObjectExtent, Window, feature_window};
