//! Vision: buoy colour by back-projection of lidar features into the camera (paper eq. 3),
//! placard detection on extremal regions, and the light-buoy sequence (paper Algorithm 2).
//! Built in issue 6; this crate holds no code until then.
