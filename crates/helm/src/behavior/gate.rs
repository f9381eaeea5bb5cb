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
    /// finite points), from `from`.
    pub fn new(
        params: GateParams,
        wp: WaypointParams,
        gate_id: u32,
        left: [f64; 2],
        right: [f64; 2],
        from: [f64; 2],
        domain: &Domain,
    ) -> Option<Self> {
        let line = gate_line(left, right, &params)?;
        // Captured by the line only: the boat must go through, not near.
        let mut waypoint = Waypoint::new(WaypointParams { capture_radius_m: 1.0, slip_radius_m: 0.0, ..wp }, domain);
        let pts = line.map(|p| Point2 { x: p[0], y: p[1] });
        waypoint.start(&pts, from);
        Some(Self { params, gate_id, waypoint })
    }

    /// The gate's buoys moved.
    pub fn move_gate(&mut self, left: [f64; 2], right: [f64; 2]) {
        if let Some(line) = gate_line(left, right, &self.params) {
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
            &d,
        )
        .unwrap();
        g.move_gate([0.0, 12.0], [10.0, 12.0]);
        assert_eq!(g.waypoint().leg().unwrap().1, [5.0, 2.0]);
        assert!(!g.done());
    }
}
