//! Planar geometry, written once: angles, segments, polygons and poses.
//!
//! Every node works in the same plane (local ENU, metres, yaw from East counter-clockwise; see
//! [`crate::geo`]), so each formula stands here once, a small function per concept with the
//! formula in its doc, after the shape of dimforge parry's point queries (a point's distance to a
//! segment, a point's containment in a polygon). Points are `[x, y]` arrays, as the nodes hold
//! them; polygons are slices of them, the last vertex joined to the first.
//!
//! # Which pose is for what
//! | type | what it holds | for |
//! | --- | --- | --- |
//! | [`Pose2`] | x, y, yaw in the ENU plane | where a body is: [`crate::NavState`]'s pose, the simulator's boat, a course file's start, a fitted dock |
//! | `robotx_nav::NavPose` | a planar pose at a stamp, with velocity and yaw rate | a pose to extrapolate to a sensor's time: what perception (the lidar's Algorithm 1, the dock fit) places a scan with |
//! | `robotx_calib::Pose3` | ENU position and roll, pitch, yaw | a rigid body in 3D: a camera's projection, the simulator's sensor motion |
//!
//! The helm's `BoatState` is the navigation pose as the helm reads it (position, yaw, velocity
//! and yaw rate, each as the behaviors use them).

use crate::geo::Pose2;
use core::f64::consts::{PI, TAU};
use core::ops::{Add, Div, Mul, Sub};

/// Wraps an angle to (-pi, pi]: `r = a mod 2 pi` in [0, 2 pi), less `2 pi` when over `pi`.
#[inline]
pub fn wrap_pi(a: f64) -> f64 {
    let r = a.rem_euclid(TAU);
    if r > PI { r - TAU } else { r }
}

/// The 2D cross product `a x b = a.x b.y - a.y b.x`: positive when `b` is counter-clockwise of
/// `a`, twice the signed area of the triangle `0 a b`.
#[inline]
pub fn cross(a: [f64; 2], b: [f64; 2]) -> f64 {
    a[0] * b[1] - a[1] * b[0]
}

/// A float the segment query runs in: `f64` everywhere, `f32` where a hot loop wants it (the
/// helm's avoidance tests each of its courses' arcs against every obstacle, every tick, in `f32`
/// relative to the boat, where metres have plenty of precision).
pub trait Real:
    Copy + PartialOrd + Add<Output = Self> + Sub<Output = Self> + Mul<Output = Self> + Div<Output = Self>
{
    /// 0.
    const ZERO: Self;
    /// 1.
    const ONE: Self;
    /// `sqrt(self^2 + other^2)`, without overflow.
    fn hypot(self, other: Self) -> Self;
    /// `self` clamped to `[lo, hi]`.
    fn clamp(self, lo: Self, hi: Self) -> Self;
}

macro_rules! real {
    ($t:ty) => {
        impl Real for $t {
            const ZERO: Self = 0.0;
            const ONE: Self = 1.0;
            #[inline]
            fn hypot(self, other: Self) -> Self {
                <$t>::hypot(self, other)
            }
            #[inline]
            fn clamp(self, lo: Self, hi: Self) -> Self {
                <$t>::clamp(self, lo, hi)
            }
        }
    };
}
real!(f32);
real!(f64);

/// Distance from `p` to the segment `a b`: the nearest point is `a + t (b - a)` with
/// `t = clamp(((p - a) . (b - a)) / |b - a|^2, 0, 1)` (0 for a segment of no length: the
/// distance to `a`), and the distance `|p - a - t (b - a)|`.
#[inline]
pub fn point_segment_distance<T: Real>(p: [T; 2], a: [T; 2], b: [T; 2]) -> T {
    let [ex, ey] = point_segment_offset(p, a, b);
    ex.hypot(ey)
}

/// The vector from the nearest point of the segment `a b` to `p` (see
/// [`point_segment_distance`], which is its length): comparing squared lengths finds the
/// nearest of many segments without a `hypot` for each.
#[inline]
pub fn point_segment_offset<T: Real>(p: [T; 2], a: [T; 2], b: [T; 2]) -> [T; 2] {
    let (dx, dy) = (b[0] - a[0], b[1] - a[1]);
    let l2 = dx * dx + dy * dy;
    let t =
        if l2 > T::ZERO { (((p[0] - a[0]) * dx + (p[1] - a[1]) * dy) / l2).clamp(T::ZERO, T::ONE) } else { T::ZERO };
    [p[0] - a[0] - t * dx, p[1] - a[1] - t * dy]
}

/// Twice the signed area of `poly` (the shoelace sum `sum v_i x v_{i+1}`): positive
/// counter-clockwise, negative clockwise, 0 for fewer than three vertices.
pub fn twice_signed_area(poly: &[[f64; 2]]) -> f64 {
    let n = poly.len();
    (0..n).map(|i| cross(poly[i], poly[(i + 1) % n])).sum()
}

/// The inverse slope `dx / dy` of the edge `a b`, the factor [`crosses_right_of`] takes: the
/// edge meets the horizontal line at height `y` at `x = a.x + (y - a.y) dx / dy`. 0 for a
/// horizontal edge, which no such line crosses. A polygon tested many times keeps these.
#[inline]
pub fn edge_inverse_slope(a: [f64; 2], b: [f64; 2]) -> f64 {
    let dy = b[1] - a[1];
    if dy == 0.0 { 0.0 } else { (b[0] - a[0]) / dy }
}

/// The even-odd rule's step: whether the edge from `a` to a vertex at height `b_y`, of inverse
/// slope `inv_slope` ([`edge_inverse_slope`]), crosses the ray from `p` toward +x. It straddles
/// the ray's line when exactly one end is above `p` (`(a.y > p.y) != (b.y > p.y)`) and meets it
/// to the right of `p` when `p.x < a.x + (p.y - a.y) inv_slope`. Both tests are evaluated (`&`,
/// not `&&`): no branch, so a loop over the edges vectorises.
#[inline]
pub fn crosses_right_of(a: [f64; 2], b_y: f64, inv_slope: f64, p: [f64; 2]) -> bool {
    ((a[1] > p[1]) != (b_y > p[1])) & (p[0] < a[0] + (p[1] - a[1]) * inv_slope)
}

/// True when `p` is inside the polygon `poly` by the even-odd rule (a ray from `p` crosses its
/// edges an odd number of times): either winding, concave or not. A point on an edge may fall
/// either way; an empty polygon holds nothing.
#[inline]
pub fn polygon_contains(poly: &[[f64; 2]], p: [f64; 2]) -> bool {
    let Some(&last) = poly.last() else { return false };
    let mut inside = false;
    let mut b = last;
    for &a in poly {
        inside ^= crosses_right_of(a, b[1], edge_inverse_slope(a, b), p);
        b = a;
    }
    inside
}

/// Signed distance from `p` to the counter-clockwise convex polygon `poly`: the distance to the
/// nearest edge ([`point_segment_distance`]), negative when `p` is left of every edge
/// (`(b - a) x (p - a) >= 0`). A polygon of no area (fewer than three vertices, or drawn in to a
/// point or a line) has no inside: every point is its distance from it. Infinite for no
/// vertices.
pub fn convex_signed_distance(poly: &[[f64; 2]], p: [f64; 2]) -> f64 {
    // The nearest edge by squared distance, and one `hypot` for it (it is the router's inner
    // loop: a `hypot` per edge was most of a route's search).
    let (mut best, mut best2, mut inside, mut twice_area) = ([f64::INFINITY; 2], f64::INFINITY, true, 0.0);
    for k in 0..poly.len() {
        let (a, b) = (poly[k], poly[(k + 1) % poly.len()]);
        inside &= cross([b[0] - a[0], b[1] - a[1]], [p[0] - a[0], p[1] - a[1]]) >= 0.0;
        twice_area += cross(a, b);
        let e = point_segment_offset(p, a, b);
        let e2 = e[0] * e[0] + e[1] * e[1];
        if e2 < best2 {
            (best, best2) = (e, e2);
        }
    }
    let best = best[0].hypot(best[1]);
    if inside && twice_area > 1e-9 { -best } else { best }
}

impl Pose2 {
    /// A body-frame point (x forward, y to port) in the world frame:
    /// `(x, y) + Rz(yaw) (p.x, p.y)`.
    #[inline]
    pub fn to_world(&self, p: [f64; 2]) -> [f64; 2] {
        let (s, c) = self.yaw.sin_cos();
        [self.x + c * p[0] - s * p[1], self.y + s * p[0] + c * p[1]]
    }

    /// A world point in the body frame, the inverse of [`Self::to_world`]:
    /// `Rz(yaw)^T (p - (x, y))`.
    #[inline]
    pub fn to_body(&self, p: [f64; 2]) -> [f64; 2] {
        let (s, c) = self.yaw.sin_cos();
        let (dx, dy) = (p[0] - self.x, p[1] - self.y);
        [c * dx + s * dy, -s * dx + c * dy]
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use core::f64::consts::FRAC_PI_2;

    #[test]
    fn wrap_lands_in_the_half_open_interval() {
        assert_eq!(wrap_pi(PI), PI);
        assert_eq!(wrap_pi(-PI), PI);
        assert!((wrap_pi(3.0 * PI) - PI).abs() < 1e-12);
        assert!((wrap_pi(-3.0 * PI) - PI).abs() < 1e-12);
        assert_eq!(wrap_pi(0.5), 0.5);
        assert!((wrap_pi(TAU + 0.5) - 0.5).abs() < 1e-12);
        // Just either side of +-pi.
        assert!((wrap_pi(PI + 1e-9) - (-PI + 1e-9)).abs() < 1e-12);
        assert!((wrap_pi(-PI - 1e-9) - (PI - 1e-9)).abs() < 1e-12);
        for k in -40..=40 {
            let a = f64::from(k) * 0.37;
            let w = wrap_pi(a);
            assert!(w > -PI && w <= PI, "{a} -> {w}");
            assert!(((a - w) / TAU - ((a - w) / TAU).round()).abs() < 1e-12);
        }
    }

    #[test]
    fn cross_and_area_by_winding() {
        assert_eq!(cross([1.0, 0.0], [0.0, 1.0]), 1.0);
        assert_eq!(cross([0.0, 1.0], [1.0, 0.0]), -1.0);
        let square = [[0.0, 0.0], [2.0, 0.0], [2.0, 2.0], [0.0, 2.0]];
        assert_eq!(twice_signed_area(&square), 8.0);
        let mut cw = square;
        cw.reverse();
        assert_eq!(twice_signed_area(&cw), -8.0);
        assert_eq!(twice_signed_area(&[[0.0, 0.0], [1.0, 1.0]]), 0.0);
        assert_eq!(twice_signed_area(&[]), 0.0);
    }

    #[test]
    fn segment_distance_known_values() {
        let (a, b) = ([0.0, 0.0], [10.0, 0.0]);
        // Above the middle, beyond each end, on the segment.
        assert_eq!(point_segment_distance([5.0, 3.0], a, b), 3.0);
        assert_eq!(point_segment_distance([13.0, 4.0], a, b), 5.0);
        assert_eq!(point_segment_distance([-3.0, -4.0], a, b), 5.0);
        assert_eq!(point_segment_distance([7.0, 0.0], a, b), 0.0);
        // Either direction the same.
        assert_eq!(point_segment_distance([13.0, 4.0], b, a), 5.0);
        // A segment of no length: the distance to its point.
        assert_eq!(point_segment_distance([3.0, 4.0], [0.0, 0.0], [0.0, 0.0]), 5.0);
        // The f32 form agrees.
        assert_eq!(point_segment_distance([13.0f32, 4.0], [0.0, 0.0], [10.0, 0.0]), 5.0);
        assert_eq!(point_segment_distance([1.0f32, 1.0], [1.0, 1.0], [1.0, 1.0]), 0.0);
    }

    #[test]
    fn even_odd_in_a_concave_polygon_either_winding() {
        // An L: the notch at the top right is outside.
        let l = [[0.0, 0.0], [10.0, 0.0], [10.0, 5.0], [5.0, 5.0], [5.0, 10.0], [0.0, 10.0]];
        for (p, want) in [
            ([2.0, 2.0], true),
            ([2.0, 8.0], true),
            ([8.0, 2.0], true),
            ([8.0, 8.0], false),
            ([-1.0, 2.0], false),
            ([2.0, 11.0], false),
            ([f64::NAN, 2.0], false),
        ] {
            assert_eq!(polygon_contains(&l, p), want, "{p:?}");
            let mut cw = l;
            cw.reverse();
            assert_eq!(polygon_contains(&cw, p), want, "clockwise {p:?}");
        }
        assert!(!polygon_contains(&[], [0.0, 0.0]));
        // On an edge: the even-odd rule holds the lower and left edges, not the upper and right
        // (a square tiling counts each edge point once).
        let sq = [[0.0, 0.0], [4.0, 0.0], [4.0, 4.0], [0.0, 4.0]];
        assert!(polygon_contains(&sq, [0.0, 2.0]) && polygon_contains(&sq, [2.0, 0.0]));
        assert!(!polygon_contains(&sq, [4.0, 2.0]) && !polygon_contains(&sq, [2.0, 4.0]));
    }

    #[test]
    fn the_even_odd_step_skips_horizontal_edges() {
        assert_eq!(edge_inverse_slope([0.0, 1.0], [5.0, 1.0]), 0.0);
        assert_eq!(edge_inverse_slope([0.0, 0.0], [2.0, 4.0]), 0.5);
        // A horizontal edge at the point's height does not straddle it.
        assert!(!crosses_right_of([0.0, 1.0], 1.0, 0.0, [-1.0, 1.0]));
        assert!(crosses_right_of([0.0, 0.0], 4.0, 0.5, [0.0, 2.0]));
        assert!(!crosses_right_of([0.0, 0.0], 4.0, 0.5, [1.5, 2.0]));
    }

    #[test]
    fn convex_signed_distance_inside_outside_on_and_degenerate() {
        let sq = [[0.0, 0.0], [4.0, 0.0], [4.0, 4.0], [0.0, 4.0]];
        assert_eq!(convex_signed_distance(&sq, [1.0, 2.0]), -1.0);
        assert_eq!(convex_signed_distance(&sq, [7.0, 8.0]), 5.0);
        // On an edge: inside, at depth 0.
        assert_eq!(convex_signed_distance(&sq, [4.0, 2.0]), 0.0);
        // A polygon of no area has no inside.
        assert_eq!(convex_signed_distance(&[[0.0, 0.0], [4.0, 0.0], [2.0, 0.0]], [2.0, 0.0]), 0.0);
        assert_eq!(convex_signed_distance(&[[1.0, 1.0]], [4.0, 5.0]), 5.0);
        assert_eq!(convex_signed_distance(&[], [0.0, 0.0]), f64::INFINITY);
    }

    #[test]
    fn a_pose_turns_then_moves() {
        let pose = Pose2 { x: 100.0, y: -50.0, yaw: FRAC_PI_2 };
        // Facing north: 10 m ahead and 1 m to port is (99, -40).
        let w = pose.to_world([10.0, 1.0]);
        assert!((w[0] - 99.0).abs() < 1e-9 && (w[1] + 40.0).abs() < 1e-9, "{w:?}");
        assert_eq!(Pose2::default().to_world([3.0, -2.0]), [3.0, -2.0]);
        let b = pose.to_body(w);
        assert!((b[0] - 10.0).abs() < 1e-9 && (b[1] - 1.0).abs() < 1e-9, "{b:?}");
    }
}
