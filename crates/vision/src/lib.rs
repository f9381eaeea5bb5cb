//! Vision: buoy colour by back-projection of lidar features into the camera (paper eq. 3 and
//! section 2.2), placard detection on extremal regions, and the light-buoy sequence (paper
//! Algorithm 2).
//!
//! [`camera`] is the calibrated camera and eq. 3; [`window`] the sub-window a feature should
//! fill; [`hsv`] OpenCV's 8-bit HSV and circular hue statistics; [`colour`] the classes;
//! [`light`] the LED panel's colour per frame and Algorithm 2 over the frames; [`mser`]
//! extremal regions and [`placard`] the dock's symbols on them; [`node`] the
//! bus nodes. Everything but `node` is pure computation that knows nothing of the bus.

pub mod camera;
pub mod colour;
pub mod hsv;
pub mod light;
pub mod mser;
pub mod node;
pub mod placard;
pub mod window;

pub use camera::CameraModel;
pub use colour::{ColourParams, ColourVote, Locator, RgbImage, classify, locate};
pub use light::{LedThresholds, LightSequence, SequenceParams, SequenceReport, led_colour};
pub use node::{ColourNode, LightNode, PanelDesign, PlacardNode};
pub use placard::{Placard, PlacardDetector, PlacardParams};
pub use window::{Margin, ObjectExtent, Window, feature_window};
