//! The sub-window of the image where a lidar feature should appear.
//!
//! The feature's vertical extent (the waterline to its height) at its centroid is projected
//! with eq. 3; its width is `f w / d` at depth `d` for the larger horizontal extent `w`. The
//! window grows by a margin for the pose's error (0.3 deg of heading is 4 px at f = 763) and
//! is clipped to the image; the colour step compares it with a ring around it, the background.

use crate::camera::CameraModel;
use robotx_calib::Iso3;

/// A pixel rectangle, `x0..x1` by `y0..y1` (half-open), inside the image.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Window {
    /// First column.
    pub x0: u32,
    /// First row.
    pub y0: u32,
    /// One past the last column.
    pub x1: u32,
    /// One past the last row.
    pub y1: u32,
}

impl Window {
    /// Width, px.
    pub fn width(&self) -> u32 {
        self.x1 - self.x0
    }
    /// Height, px.
    pub fn height(&self) -> u32 {
        self.y1 - self.y0
    }
    /// Pixels in it.
    pub fn area(&self) -> u32 {
        self.width() * self.height()
    }
    /// This window grown by `dx`, `dy` px each side, clipped to a `w` x `h` image.
    pub fn grown(&self, dx: u32, dy: u32, w: u32, h: u32) -> Window {
        Window {
            x0: self.x0.saturating_sub(dx),
            y0: self.y0.saturating_sub(dy),
            x1: (self.x1 + dx).min(w),
            y1: (self.y1 + dy).min(h),
        }
    }
    /// True when `(x, y)` is inside.
    pub fn contains(&self, x: u32, y: u32) -> bool {
        x >= self.x0 && x < self.x1 && y >= self.y0 && y < self.y1
    }
}

/// What of a feature the window needs: world centroid (ENU m), the heights above the water of
/// its bottom and top (m), and its width across the line of sight (m).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ObjectExtent {
    /// East, north of its centre, m.
    pub centre: [f64; 2],
    /// Height of its bottom above the water, m (0 for a buoy; the LED panel's lower edge).
    pub base_m: f64,
    /// Height of its top above the water, m.
    pub height_m: f64,
    /// Width, m.
    pub width_m: f64,
}

/// How far the window may be off: the navigation's position and heading errors (the bounds
/// to allow for, say two sigma) and a pixel floor.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Margin {
    /// Pixels added whatever the range.
    pub px: f64,
    /// Position error, m: `f e / d` px at depth `d`.
    pub position_m: f64,
    /// Heading error, rad: `f e` px across.
    pub heading_rad: f64,
    /// Tilt (pitch) error, rad: `f e` px up and down.
    pub tilt_rad: f64,
}

impl Margin {
    /// No margin.
    pub const NONE: Margin = Margin { px: 0.0, position_m: 0.0, heading_rad: 0.0, tilt_rad: 0.0 };

    /// The margins across and up-down at `depth` m for focal length `f` px. A position error
    /// moves the object across (sideways) and hardly up or down (a range error of `e` moves the
    /// waterline by `f h e / d^2`, under a pixel past 10 m).
    pub fn at(&self, f: f64, depth: f64) -> (f64, f64) {
        let d = depth.max(1.0);
        (
            self.px + f * (self.position_m / d + self.heading_rad),
            self.px + f * (self.position_m * 1.5 / (d * d) + self.tilt_rad),
        )
    }
}

impl Default for Margin {
    /// Two sigma of a V102 through the fix smoother (0.2 m, 0.3 deg), a quarter degree of tilt
    /// (a level boat: waves need an attitude source), 2 px.
    fn default() -> Self {
        Margin { px: 2.0, position_m: 0.4, heading_rad: 0.6f64.to_radians(), tilt_rad: 0.25f64.to_radians() }
    }
}

/// The window where `object` appears from the camera at `world_from_optical`, grown by
/// `margin` each side; `None` when it is behind the camera, out of the image, or under 2 px.
pub fn feature_window(
    cam: &CameraModel,
    world_from_optical: &Iso3,
    object: &ObjectExtent,
    margin: &Margin,
) -> Option<Window> {
    let c = cam.calib();
    let [x, y] = object.centre;
    let (bottom, depth) = cam.project(world_from_optical, [x, y, object.base_m])?;
    let (top, _) = cam.project(world_from_optical, [x, y, object.height_m.max(object.base_m + 0.05)])?;
    let (across, updown) = margin.at(c.fx, depth);
    let half = 0.5 * c.fx * object.width_m.max(0.1) / depth + across;
    let u = 0.5 * (bottom[0] + top[0]);
    let (v0, v1) = (top[1].min(bottom[1]) - updown, top[1].max(bottom[1]) + updown);
    let clip = |a: f64, hi: u32| a.round().clamp(0.0, hi as f64) as u32;
    let w = Window {
        x0: clip(u - half, c.width),
        y0: clip(v0, c.height),
        x1: clip(u + half, c.width),
        y1: clip(v1, c.height),
    };
    (w.width() >= 2 && w.height() >= 2).then_some(w)
}

#[cfg(test)]
mod tests {
    use super::*;
    use robotx_calib::Calibration;
    use robotx_calib::Pose3;

    #[test]
    fn a_nearer_object_has_a_larger_window_around_its_projection() {
        let cam = CameraModel::new(Calibration::wamv().unwrap().camera("front").unwrap().clone());
        let t = cam.world_from_optical(&Pose3::default());
        let at = |d: f64| ObjectExtent { centre: [d, 0.0], base_m: 0.0, height_m: 1.2, width_m: 0.6 };
        let near = feature_window(&cam, &t, &at(10.0), &Margin::NONE).unwrap();
        let far = feature_window(&cam, &t, &at(40.0), &Margin::NONE).unwrap();
        assert!(near.area() > 10 * far.area(), "{near:?} {far:?}");
        // 0.6 m at 40 m: f 0.6 / 40 = 11.4 px wide, centred on the principal column.
        assert!((far.width() as i32 - 11).abs() <= 1, "{far:?}");
        assert!(far.x0 < 640 && far.x1 > 640);
        assert!(feature_window(&cam, &t, &at(-10.0), &Margin::NONE).is_none(), "behind");
        let m = feature_window(&cam, &t, &at(40.0), &Margin { px: 4.0, ..Margin::NONE }).unwrap();
        assert_eq!((m.width(), m.height()), (far.width() + 8, far.height() + 8));
    }
}
