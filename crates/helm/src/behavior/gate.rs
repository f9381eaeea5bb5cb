//! GatePass: through a gate's midpoint, perpendicular to it.
//!
//! With `L` the buoy to leave to port and `R` the one to starboard, the passing direction is
//! `R - L` turned by +90 deg, and the behavior is a [`Waypoint`] over two points on the line
//! through the midpoint along it: `approach_m` before and `exit_m` beyond. The tracker refines
//! the buoys as the boat nears: the points move with them, the progress stays.

use super::Situation;
use super::waypoint::{Waypoint, WaypointParams};
use crate::domain::{Domain, Grid};
use robotx_msgs::Point2;

/// Parameters.
#[derive(Clone, Copy, Debug, PartialEq, serde::Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct GateParams {
    /// The entry point's distance before the gate, m.
    pub approach_m: f64,
    /// The exit point's distance beyond the gate, m.
    pub exit_m: f64,
}

impl Default for GateParams {
    /// 10 m each side: two boat lengths to line up.
    fn default() -> Self {
        Self { approach_m: 10.0, exit_m: 10.0 }
    }
}

/// The behavior.
#[derive(Clone, Debug)]
pub struct GatePass {
    /// Parameters.
    pub params: GateParams,
    /// The gate's id in `tracking/gates`, 0 for a fixed gate.
    pub gate_id: u32,
    /// Passed the other way from the tracker's direction (the boat came from that side).
    flipped: bool,
    /// The buoys, as passed: to port, to starboard.
    buoys: [[f64; 2]; 2],
    waypoint: Waypoint,
}

/// The entry and exit points of the gate `left`, `right`.
pub fn gate_line(left: [f64; 2], right: [f64; 2], p: &GateParams) -> Option<[[f64; 2]; 2]> {
    let v = [right[0] - left[0], right[1] - left[1]];
    let len = v[0].hypot(v[1]);
    if !(len.is_finite() && len > 0.1) {
        return None;
    }
    let dir = [-v[1] / len, v[0] / len];
    let mid = [0.5 * (left[0] + right[0]), 0.5 * (left[1] + right[1])];
    Some([
        [mid[0] - p.approach_m * dir[0], mid[1] - p.approach_m * dir[1]],
        [mid[0] + p.exit_m * dir[0], mid[1] + p.exit_m * dir[1]],
    ])
}

impl GatePass {
    /// A pass through the gate `left`, `right` (`None` when the buoys are not two distinct
    /// finite points), from `from`. With `any_side` it is passed from the side `from` is on
    /// (the buoys swap when `from` is beyond the gate).
    #[allow(clippy::too_many_arguments)]
    pub fn new(
        params: GateParams,
        wp: WaypointParams,
        gate_id: u32,
        left: [f64; 2],
        right: [f64; 2],
        from: [f64; 2],
        any_side: bool,
        domain: &Domain,
    ) -> Option<Self> {
        let v = [right[0] - left[0], right[1] - left[1]];
        let mid = [0.5 * (left[0] + right[0]), 0.5 * (left[1] + right[1])];
        // Beyond the gate: (from - mid) along the direction (-v_y, v_x) is positive.
        let flipped = any_side && ((from[0] - mid[0]) * -v[1] + (from[1] - mid[1]) * v[0]) > 0.0;
        let (left, right) = if flipped { (right, left) } else { (left, right) };
        let line = gate_line(left, right, &params)?;
        // Captured by the line only: the boat must go through, not near.
        let mut waypoint = Waypoint::new(WaypointParams { capture_radius_m: 1.0, slip_radius_m: 0.0, ..wp }, domain);
        let pts = line.map(|p| Point2 { x: p[0], y: p[1] });
        waypoint.start(&pts, from);
        Some(Self { params, gate_id, flipped, buoys: [left, right], waypoint })
    }

    /// The buoys, to port and to starboard as passed.
    pub fn buoys(&self) -> [[f64; 2]; 2] {
        self.buoys
    }

    /// The gate's buoys moved (given as the tracker orders them).
    pub fn move_gate(&mut self, left: [f64; 2], right: [f64; 2]) {
        let (left, right) = if self.flipped { (right, left) } else { (left, right) };
        if let Some(line) = gate_line(left, right, &self.params) {
            self.buoys = [left, right];
            self.waypoint.move_points(&line);
        }
    }

    /// Past the exit point.
    pub fn done(&self) -> bool {
        self.waypoint.done()
    }

    /// The underlying waypoint behavior.
    pub fn waypoint(&self) -> &Waypoint {
        &self.waypoint
    }

    /// The underlying waypoint behavior, mutable (for a detour).
    pub fn waypoint_mut(&mut self) -> &mut Waypoint {
        &mut self.waypoint
    }

    /// Builds the function (advance the waypoint first); `None` once through.
    pub fn build(&mut self, s: &Situation<'_>, grid: &mut Grid) -> Option<f32> {
        self.waypoint.build(s, grid)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_line_is_perpendicular_with_green_to_port() {
        // Green (left) west, red (right) east: pass northward.
        let [a, b] = gate_line([0.0, 10.0], [10.0, 10.0], &GateParams::default()).unwrap();
        assert_eq!(a, [5.0, 0.0]);
        assert_eq!(b, [5.0, 20.0]);
        assert!(gate_line([1.0, 1.0], [1.0, 1.0], &GateParams::default()).is_none());
        let d = Domain::default();
        let mut g = GatePass::new(
            GateParams::default(),
            WaypointParams::default(),
            3,
            [0.0, 10.0],
            [10.0, 10.0],
            [5.0, -20.0],
            false,
            &d,
        )
        .unwrap();
        g.move_gate([0.0, 12.0], [10.0, 12.0]);
        assert_eq!(g.waypoint().leg().unwrap().1, [5.0, 2.0]);
        assert!(!g.done());
    }

    #[test]
    fn any_side_passes_from_where_the_boat_is() {
        let d = Domain::default();
        let make = |from, any| {
            GatePass::new(GateParams::default(), WaypointParams::default(), 3, [0.0, 10.0], [10.0, 10.0], from, any, &d)
                .unwrap()
        };
        // North of the gate: any side passes it southward, the tracker's way northward.
        assert_eq!(make([5.0, 40.0], true).waypoint().leg().unwrap().1, [5.0, 20.0]);
        assert_eq!(make([5.0, 40.0], false).waypoint().leg().unwrap().1, [5.0, 0.0]);
        assert_eq!(make([5.0, -40.0], true).waypoint().leg().unwrap().1, [5.0, 0.0]);
        // Moving the flipped gate keeps it flipped.
        let mut g = make([5.0, 40.0], true);
        g.move_gate([0.0, 12.0], [10.0, 12.0]);
        assert_eq!(g.waypoint().leg().unwrap().1, [5.0, 22.0]);
    }
}
