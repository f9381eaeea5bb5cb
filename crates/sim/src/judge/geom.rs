//! The judge's geometry: gate lines crossed by the boat's reference point, and rectangles that
//! must hold the boat's footprint.

use robotx_msgs::Pose2;

/// How a step of the boat's reference point crossed a gate line.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum Crossing {
    /// From behind the line to on or ahead of it, in the passing direction.
    Forward,
    /// From on or ahead of the line to behind it: against the passing direction.
    Backward,
}

/// A gate between two buoy centres, passed in the direction `normal`.
#[derive(Clone, Copy, Debug)]
pub(crate) struct GateLine {
    centre: [f64; 2],
    /// Unit passing direction.
    normal: [f64; 2],
    /// Unit vector along the gate (starboard buoy to port buoy).
    along: [f64; 2],
    half_width: f64,
}

impl GateLine {
    /// The gate from its starboard buoy to its port buoy: the passing direction is the
    /// starboard-to-port vector turned 90 degrees clockwise (port buoy on the left).
    pub(crate) fn new(starboard: [f64; 2], port: [f64; 2]) -> Self {
        let d = [port[0] - starboard[0], port[1] - starboard[1]];
        let w = d[0].hypot(d[1]);
        let along = if w > 0.0 { [d[0] / w, d[1] / w] } else { [0.0, 0.0] };
        GateLine {
            centre: [(port[0] + starboard[0]) / 2.0, (port[1] + starboard[1]) / 2.0],
            normal: [along[1], -along[0]],
            along,
            half_width: w / 2.0,
        }
    }

    /// Signed distance of `p` from the gate line, m: positive ahead (past the gate).
    pub(crate) fn signed_distance(&self, p: [f64; 2]) -> f64 {
        (p[0] - self.centre[0]) * self.normal[0] + (p[1] - self.centre[1]) * self.normal[1]
    }

    /// The crossing of the step `from` -> `to`, if the signed distance changes sign (0 counts as
    /// ahead) and the point where the step meets the line lies between the buoy centres.
    pub(crate) fn crossing(&self, from: [f64; 2], to: [f64; 2]) -> Option<Crossing> {
        let (a, b) = (self.signed_distance(from), self.signed_distance(to));
        if !(a.is_finite() && b.is_finite()) || (a < 0.0) == (b < 0.0) {
            return None;
        }
        let f = a / (a - b);
        let q = [from[0] + f * (to[0] - from[0]), from[1] + f * (to[1] - from[1])];
        let t = (q[0] - self.centre[0]) * self.along[0] + (q[1] - self.centre[1]) * self.along[1];
        if t.abs() > self.half_width {
            return None;
        }
        Some(if a < 0.0 { Crossing::Forward } else { Crossing::Backward })
    }
}

/// A rectangle in the world: centre, half sizes along its own x and y, yaw.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct WorldRect {
    pub(crate) centre: [f64; 2],
    pub(crate) half: [f64; 2],
    pub(crate) yaw: f64,
}

impl WorldRect {
    /// The boat's hull footprint: a `size_m` (length, beam) rectangle centred on its pose.
    pub(crate) fn footprint(pose: Pose2, size_m: [f64; 2]) -> Self {
        WorldRect { centre: [pose.x, pose.y], half: [size_m[0] / 2.0, size_m[1] / 2.0], yaw: pose.yaw }
    }

    /// The four corners.
    pub(crate) fn corners(&self) -> [[f64; 2]; 4] {
        let (s, c) = self.yaw.sin_cos();
        [[1.0, 1.0], [-1.0, 1.0], [-1.0, -1.0], [1.0, -1.0]].map(|[a, b]| {
            let (x, y) = (a * self.half[0], b * self.half[1]);
            [self.centre[0] + c * x - s * y, self.centre[1] + s * x + c * y]
        })
    }

    /// Whether `p` is inside or on the edge.
    pub(crate) fn contains_point(&self, p: [f64; 2]) -> bool {
        let (s, c) = self.yaw.sin_cos();
        let d = [p[0] - self.centre[0], p[1] - self.centre[1]];
        let local = [c * d[0] + s * d[1], -s * d[0] + c * d[1]];
        local[0].abs() <= self.half[0] && local[1].abs() <= self.half[1]
    }

    /// Whether all of `other` is inside (both are convex, so its corners decide).
    pub(crate) fn contains_rect(&self, other: &WorldRect) -> bool {
        other.corners().iter().all(|&p| self.contains_point(p))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn gate_heading_east_is_crossed_forward_inside_and_not_outside() {
        // Starboard (red) south, port (green) north: passed heading east.
        let g = GateLine::new([0.0, -5.0], [0.0, 5.0]);
        assert_eq!(g.crossing([-1.0, 0.0], [1.0, 0.0]), Some(Crossing::Forward));
        assert_eq!(g.crossing([1.0, 0.0], [-1.0, 0.0]), Some(Crossing::Backward));
        assert_eq!(g.crossing([-1.0, 6.0], [1.0, 6.0]), None);
        assert_eq!(g.crossing([-2.0, 0.0], [-1.0, 0.0]), None);
    }

    #[test]
    fn a_rect_holds_a_smaller_rect_and_not_a_rotated_long_one() {
        let zone = WorldRect { centre: [0.0, 0.0], half: [3.0, 2.0], yaw: 0.0 };
        let boat = WorldRect::footprint(Pose2 { x: 0.0, y: 0.0, yaw: 0.0 }, [5.0, 2.49]);
        assert!(zone.contains_rect(&boat));
        let turned = WorldRect::footprint(Pose2 { x: 0.0, y: 0.0, yaw: std::f64::consts::FRAC_PI_2 }, [5.0, 2.49]);
        assert!(!zone.contains_rect(&turned));
    }
}
