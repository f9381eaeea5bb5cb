//! Frames: the local ENU plane, its geodetic origin, and angle conventions.
//!
//! Every position in the stack is in a local East-North-Up frame in metres, anchored at a
//! [`GeoOrigin`]. Yaw is measured in that plane from East, counter-clockwise positive, in
//! radians wrapped to (-pi, pi]. A compass heading (degrees clockwise from North) converts with
//! [`yaw_from_compass_deg`].

use crate::geometry::{cross, point_segment_distance, wrap_pi};
use iceoryx2_bb_derive_macros::ZeroCopySend;
use iceoryx2_bb_elementary_traits::zero_copy_send::ZeroCopySend;
use schemars::JsonSchema;
use serde::{Deserialize, Serialize};

/// WGS84 semi-major axis, m.
const WGS84_A: f64 = 6_378_137.0;
/// WGS84 first eccentricity squared.
const WGS84_E2: f64 = 6.694_379_990_141_33e-3;

/// The geodetic point where the local ENU frame has its origin.
#[derive(Clone, Copy, Debug, Default, PartialEq, ZeroCopySend, Serialize, Deserialize, JsonSchema)]
#[repr(C)]
pub struct GeoOrigin {
    /// Latitude, degrees north.
    pub lat_deg: f64,
    /// Longitude, degrees east.
    pub lon_deg: f64,
    /// Height above the WGS84 ellipsoid, m.
    pub alt_m: f64,
}

impl GeoOrigin {
    /// Radii of curvature at the origin: (meridian M, prime vertical N), m.
    ///
    /// M = a(1-e^2)/(1-e^2 sin^2 phi)^(3/2), N = a/sqrt(1-e^2 sin^2 phi).
    fn radii(&self) -> (f64, f64) {
        let s = self.lat_deg.to_radians().sin();
        let w = 1.0 - WGS84_E2 * s * s;
        (WGS84_A * (1.0 - WGS84_E2) / (w * w.sqrt()), WGS84_A / w.sqrt())
    }

    /// Geodetic to local (east, north), m: the tangent-plane approximation (the origin's radii
    /// of curvature, `east = dlon N cos(lat0)`, `north = dlat M`). Against the exact WGS-84
    /// conversion (through ECEF; the test), at 34 deg south it is 5 mm off at 300 m from the
    /// origin, 6 cm at 1 km and 0.5 m at 3 km (at 60 deg: 14 mm, 15 cm, 1.4 m): a RobotX course
    /// lies within 300 m of its origin. The error is a smooth distortion of the plane, the same
    /// for every node, and [`Self::to_geodetic`] is its exact inverse.
    pub fn to_enu(&self, lat_deg: f64, lon_deg: f64) -> (f64, f64) {
        let (m, n) = self.radii();
        let east = (lon_deg - self.lon_deg).to_radians() * n * self.lat_deg.to_radians().cos();
        let north = (lat_deg - self.lat_deg).to_radians() * m;
        (east, north)
    }

    /// Local (east, north), m, to geodetic (lat, lon), degrees: the inverse of [`Self::to_enu`].
    pub fn to_geodetic(&self, east: f64, north: f64) -> (f64, f64) {
        let (m, n) = self.radii();
        let lat = self.lat_deg + (north / m).to_degrees();
        let lon = self.lon_deg + (east / (n * self.lat_deg.to_radians().cos())).to_degrees();
        (lat, lon)
    }
}

/// A planar pose in the local ENU frame: the one type for x, y and yaw (see
/// [`crate::geometry`] for which pose type is for what).
#[derive(Clone, Copy, Debug, Default, PartialEq, ZeroCopySend, Serialize, Deserialize, JsonSchema)]
#[repr(C)]
pub struct Pose2 {
    /// East, m.
    pub x: f64,
    /// North, m.
    pub y: f64,
    /// Yaw from East, counter-clockwise, rad.
    pub yaw: f64,
}

/// A point in the local ENU plane, m.
#[derive(Clone, Copy, Debug, Default, PartialEq, ZeroCopySend, Serialize, Deserialize, JsonSchema)]
#[repr(C)]
pub struct Point2 {
    /// East, m.
    pub x: f64,
    /// North, m.
    pub y: f64,
}

/// Most corners of a [`Region`].
pub const MAX_REGION: usize = 8;

/// A region of the course: a convex polygon, counter-clockwise, ENU m. The judges' map gives
/// each task's area as one; the helm takes one as the place whose obstacles it may enter (a
/// dock's bays). An empty region contains nothing.
#[derive(Clone, Copy, Debug, Default, PartialEq, ZeroCopySend, Serialize, Deserialize, JsonSchema)]
#[repr(C)]
pub struct Region {
    /// The corners, counter-clockwise.
    pub corners: crate::fixed::FixedVec<Point2, MAX_REGION>,
}

impl Region {
    /// A region of these corners (at most [`MAX_REGION`]; more are dropped).
    pub fn from_corners(corners: &[[f64; 2]]) -> Self {
        let mut r = Region::default();
        for c in corners.iter().take(MAX_REGION) {
            let _ = r.corners.push(Point2 { x: c[0], y: c[1] });
        }
        r
    }

    /// True with no corners.
    pub fn is_empty(&self) -> bool {
        self.corners.len() < 3
    }

    /// True when `p` is inside or on the edge (a convex, counter-clockwise polygon: left of
    /// every edge).
    pub fn contains(&self, p: [f64; 2]) -> bool {
        if self.is_empty() || !(p[0].is_finite() && p[1].is_finite()) {
            return false;
        }
        let c = self.corners.as_slice();
        (0..c.len()).all(|i| {
            let (a, b) = (c[i], c[(i + 1) % c.len()]);
            cross([b.x - a.x, b.y - a.y], [p[0] - a.x, p[1] - a.y]) >= -1e-9
        })
    }

    /// The area-weighted centroid, m (the mean of the corners for a degenerate polygon).
    pub fn centroid(&self) -> [f64; 2] {
        let c = self.corners.as_slice();
        if c.is_empty() {
            return [0.0; 2];
        }
        let (mut a, mut cx, mut cy) = (0.0, 0.0, 0.0);
        for i in 0..c.len() {
            let (p, q) = (c[i], c[(i + 1) % c.len()]);
            let w = p.x * q.y - q.x * p.y;
            a += w;
            cx += (p.x + q.x) * w;
            cy += (p.y + q.y) * w;
        }
        if a.abs() < 1e-9 {
            let n = c.len() as f64;
            return [c.iter().map(|p| p.x).sum::<f64>() / n, c.iter().map(|p| p.y).sum::<f64>() / n];
        }
        [cx / (3.0 * a), cy / (3.0 * a)]
    }

    /// Distance from `p` to the region, m: 0 inside.
    pub fn distance(&self, p: [f64; 2]) -> f64 {
        if self.contains(p) {
            return 0.0;
        }
        let c = self.corners.as_slice();
        (0..c.len())
            .map(|i| {
                let (a, b) = (c[i], c[(i + 1) % c.len()]);
                point_segment_distance(p, [a.x, a.y], [b.x, b.y])
            })
            .fold(f64::INFINITY, f64::min)
    }
}

/// Compass heading (degrees clockwise from North) to ENU yaw (radians from East, CCW).
pub fn yaw_from_compass_deg(heading_deg: f64) -> f64 {
    wrap_pi((90.0 - heading_deg).to_radians())
}

/// ENU yaw (radians from East, CCW) to compass heading in [0, 360) degrees.
pub fn compass_deg_from_yaw(yaw: f64) -> f64 {
    (90.0 - yaw.to_degrees()).rem_euclid(360.0)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn enu_round_trip_and_scale() {
        // The VRX world origin (Sydney regatta centre).
        let o = GeoOrigin { lat_deg: -33.724223, lon_deg: 150.679736, alt_m: 0.0 };
        let (lat, lon) = o.to_geodetic(250.0, -120.0);
        let (e, n) = o.to_enu(lat, lon);
        assert!((e - 250.0).abs() < 1e-6 && (n + 120.0).abs() < 1e-6);
        // One arc-minute of latitude is about 1848 m at this latitude.
        let (_, n1) = o.to_enu(o.lat_deg + 1.0 / 60.0, o.lon_deg);
        assert!((n1 - 1848.0).abs() < 3.0, "{n1}");
    }

    /// Geodetic to ECEF, m: the exact formula.
    fn ecef(lat: f64, lon: f64, h: f64) -> [f64; 3] {
        let (la, lo) = (lat.to_radians(), lon.to_radians());
        let n = WGS84_A / (1.0 - WGS84_E2 * la.sin().powi(2)).sqrt();
        [(n + h) * la.cos() * lo.cos(), (n + h) * la.cos() * lo.sin(), (n * (1.0 - WGS84_E2) + h) * la.sin()]
    }

    /// The exact local ENU (east, north) of a point at the origin's height: [`ecef`], then the
    /// rotation into the origin's East-North-Up axes.
    fn exact_enu(o: &GeoOrigin, lat_deg: f64, lon_deg: f64) -> (f64, f64) {
        let (p0, p) = (ecef(o.lat_deg, o.lon_deg, o.alt_m), ecef(lat_deg, lon_deg, o.alt_m));
        let d = [p[0] - p0[0], p[1] - p0[1], p[2] - p0[2]];
        let (la, lo) = (o.lat_deg.to_radians(), o.lon_deg.to_radians());
        let east = -lo.sin() * d[0] + lo.cos() * d[1];
        let north = -la.sin() * lo.cos() * d[0] - la.sin() * lo.sin() * d[1] + la.cos() * d[2];
        (east, north)
    }

    #[test]
    fn the_plane_is_as_close_to_exact_wgs84_as_its_doc_says() {
        // The exact side anchored on WGS-84's published axes: a on the equator, b at the pole.
        assert!((ecef(0.0, 0.0, 0.0)[0] - 6_378_137.0).abs() < 1e-6);
        assert!((ecef(90.0, 0.0, 0.0)[2] - 6_356_752.314_2).abs() < 1e-3);
        // (latitude, [worst error allowed at 300 m, 1 km, 3 km]): the doc's figures, rounded up.
        for (lat, bounds) in [(-33.724223, [0.006, 0.06, 0.55]), (60.0, [0.015, 0.16, 1.4]), (0.0, [1e-3; 3])] {
            let o = GeoOrigin { lat_deg: lat, lon_deg: 150.679736, alt_m: 0.0 };
            for (r, bound) in [300.0, 1000.0, 3000.0].into_iter().zip(bounds) {
                let worst = (0..16)
                    .map(|k| {
                        let b = f64::from(k) * core::f64::consts::PI / 8.0;
                        let (e, n) = (r * b.cos(), r * b.sin());
                        let (la, lo) = o.to_geodetic(e, n);
                        let (ex, nx) = exact_enu(&o, la, lo);
                        (ex - e).hypot(nx - n)
                    })
                    .fold(0.0, f64::max);
                assert!(worst < bound, "lat {lat}, {r} m: {worst:.4} m off, allowed {bound}");
                // And not much better than the doc says either: the figure is the plane's.
                if lat != 0.0 {
                    assert!(worst > 0.7 * bound, "lat {lat}, {r} m: {worst:.4} m, the doc says about {bound}");
                }
            }
        }
    }

    #[test]
    fn a_region_contains_its_inside_and_knows_its_centre() {
        let r = Region::from_corners(&[[0.0, 0.0], [10.0, 0.0], [10.0, 4.0], [0.0, 4.0]]);
        assert!(r.contains([5.0, 2.0]) && r.contains([0.0, 0.0]));
        assert!(!r.contains([11.0, 2.0]) && !r.contains([f64::NAN, 1.0]));
        assert_eq!(r.centroid(), [5.0, 2.0]);
        assert!((r.distance([13.0, 8.0]) - 5.0).abs() < 1e-12);
        assert_eq!(r.distance([1.0, 1.0]), 0.0);
        assert!(!Region::default().contains([0.0, 0.0]));
    }

    #[test]
    fn compass_and_yaw_agree() {
        assert!((yaw_from_compass_deg(0.0) - core::f64::consts::FRAC_PI_2).abs() < 1e-12);
        assert!((yaw_from_compass_deg(90.0)).abs() < 1e-12);
        assert!((compass_deg_from_yaw(core::f64::consts::PI) - 270.0).abs() < 1e-9);
        assert!((wrap_pi(3.0 * core::f64::consts::PI) - core::f64::consts::PI).abs() < 1e-12);
    }
}
