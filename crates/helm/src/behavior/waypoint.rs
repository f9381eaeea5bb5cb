//! Waypoint: follow a list of points.
//!
//! The current leg runs from the previous point (or where the boat was when the list began)
//! to the current point. The point is reached when the boat comes within `capture_radius`; or
//! when it has come within `slip_radius` and the distance starts to grow again (it went past
//! and will not get closer); or, with `capture_line`, when it crosses the line through the
//! point perpendicular to the leg. The boat steers at a point `lead_m` ahead of its
//! projection on the leg (never past the waypoint), so it converges on the trackline instead
//! of only pointing at the waypoint; without lead it points at the waypoint.
//!
//! The function is half course, half speed: course utility 100 at the bearing to the steering
//! point falling to 0 at `course_base` rad off, speed utility 100 at `speed` falling to 0 at
//! `speed_width` off; and 0 at speed 0, where no heading makes progress.

use super::{Situation, course_profile, speed_profile};
use crate::domain::Grid;
use robotx_msgs::Point2;

/// The capture line counts only this near the point (at least), m.
pub const LINE_REACH_M: f64 = 8.0;

/// Parameters.
#[derive(Clone, Copy, Debug, PartialEq, serde::Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct WaypointParams {
    /// Reached within this distance, m.
    pub capture_radius_m: f64,
    /// Reached when the distance grows again after coming this close, m.
    pub slip_radius_m: f64,
    /// Reached on crossing the perpendicular at the point.
    pub capture_line: bool,
    /// Steer at a point this far ahead on the leg, m (`None`: at the waypoint).
    pub lead_m: Option<f64>,
    /// Radius of the boat's turn at cruise, for anticipating a turn onto the next leg, m.
    pub turn_radius_m: f64,
    /// Cruise speed, m/s.
    pub speed: f64,
    /// Course utility falls to 0 this far off the bearing, rad.
    pub course_base: f64,
    /// Speed utility falls to 0 this far off the cruise speed, m/s.
    pub speed_width: f64,
    /// Priority weight.
    pub weight: f64,
}

impl Default for WaypointParams {
    /// MOOS-IvP's capture and slip radii (3 m, 15 m) and base width (180 deg); a capture line,
    /// and an 8 m lead (about three boat lengths) so the legs are tracked, not only aimed at.
    fn default() -> Self {
        Self {
            capture_radius_m: 3.0,
            slip_radius_m: 15.0,
            capture_line: true,
            lead_m: Some(8.0),
            turn_radius_m: 4.0,
            speed: 1.4,
            course_base: std::f64::consts::PI,
            speed_width: 1.4,
            weight: 100.0,
        }
    }
}

/// Most points in a list.
pub const MAX_WAYPOINTS: usize = 32;

/// The behavior.
#[derive(Clone, Debug)]
pub struct Waypoint {
    /// Parameters (the speed may be changed between ticks).
    pub params: WaypointParams,
    points: [[f64; 2]; MAX_WAYPOINTS],
    len: usize,
    index: usize,
    leg_start: [f64; 2],
    closest: f64,
    detour: Option<[f64; 2]>,
    course: Vec<f32>,
    speed: Vec<f32>,
}

impl Waypoint {
    /// A behavior with `params` and no points (done), with its profiles sized for `domain`.
    pub fn new(params: WaypointParams, domain: &crate::domain::Domain) -> Self {
        Self {
            params,
            points: [[0.0; 2]; MAX_WAYPOINTS],
            len: 0,
            index: 0,
            leg_start: [0.0; 2],
            closest: f64::INFINITY,
            detour: None,
            course: vec![0.0; domain.courses],
            speed: vec![0.0; domain.speeds],
        }
    }

    /// Starts `points` (non-finite ones dropped, at most [`MAX_WAYPOINTS`]) from `from`.
    pub fn start(&mut self, points: &[Point2], from: [f64; 2]) {
        self.len = 0;
        for p in points.iter().filter(|p| p.x.is_finite() && p.y.is_finite()).take(MAX_WAYPOINTS) {
            self.points[self.len] = [p.x, p.y];
            self.len += 1;
        }
        self.index = 0;
        self.leg_start = from;
        self.closest = f64::INFINITY;
    }

    /// Moves the points without restarting (a gate whose buoys the tracker refined).
    pub fn move_points(&mut self, points: &[[f64; 2]]) {
        for (p, q) in self.points.iter_mut().zip(points).take(self.len) {
            *p = *q;
        }
    }

    /// How many points the list has.
    pub fn len(&self) -> usize {
        self.len
    }

    /// True with no points.
    pub fn is_empty(&self) -> bool {
        self.len == 0
    }

    /// All points reached.
    pub fn done(&self) -> bool {
        self.index >= self.len
    }

    /// The index of the current point.
    pub fn index(&self) -> usize {
        self.index
    }

    /// The current leg, from its start to its point.
    pub fn leg(&self) -> Option<([f64; 2], [f64; 2])> {
        (!self.done()).then(|| (self.leg_start, self.points[self.index]))
    }

    /// Advances past every point reached from `pos`.
    ///
    /// The capture line counts within [`LINE_REACH_M`] (or the slip radius) of the point, and
    /// the slip only while no detour is steered.
    pub fn advance(&mut self, pos: [f64; 2]) {
        while let Some((a, b)) = self.leg() {
            let d = (b[0] - pos[0]).hypot(b[1] - pos[1]);
            let (lx, ly) = (b[0] - a[0], b[1] - a[1]);
            // The line and the slip count near the point only: a route round obstacles can
            // cross the line far off to one side, or move away from the point for a while.
            let near = d <= self.params.slip_radius_m.max(self.params.capture_radius_m).max(LINE_REACH_M);
            let crossed = self.params.capture_line && near && (pos[0] - b[0]) * lx + (pos[1] - b[1]) * ly > 0.0;
            let slipped = self.detour.is_none() && self.closest <= self.params.slip_radius_m && d > self.closest + 0.5;
            let anticipated = self.index + 1 < self.len && {
                let c = self.points[self.index + 1];
                let (nx, ny) = (c[0] - b[0], c[1] - b[1]);
                let (l1, l2) = (lx.hypot(ly), nx.hypot(ny));
                let cos = ((lx * nx + ly * ny) / (l1 * l2).max(1e-9)).clamp(-1.0, 1.0);
                let ahead = self.params.turn_radius_m * (0.5 * cos.acos()).tan().min(4.0);
                let remaining = ((b[0] - pos[0]) * lx + (b[1] - pos[1]) * ly) / l1.max(1e-9);
                l1 > 1e-9 && l2 > 1e-9 && remaining <= ahead && d <= ahead + self.params.capture_radius_m
            };
            if d <= self.params.capture_radius_m || crossed || slipped || anticipated {
                self.leg_start = b;
                self.index += 1;
                self.closest = f64::INFINITY;
            } else {
                self.closest = self.closest.min(d);
                break;
            }
        }
    }

    /// A point of a route around obstacles to steer at this tick instead of the leg's
    /// (`None`: the leg's).
    pub fn set_detour(&mut self, p: Option<[f64; 2]>) {
        self.detour = p.filter(|q| q[0].is_finite() && q[1].is_finite());
    }

    /// The point steered at from `pos`: the detour if one is set, else on the leg.
    pub fn steer_point(&self, pos: [f64; 2]) -> Option<[f64; 2]> {
        let (a, b) = self.leg()?;
        if let Some(d) = self.detour {
            return Some(d);
        }
        let Some(lead) = self.params.lead_m else { return Some(b) };
        let (lx, ly) = (b[0] - a[0], b[1] - a[1]);
        let len = lx.hypot(ly);
        if len < 1e-6 {
            return Some(b);
        }
        let along = ((pos[0] - a[0]) * lx + (pos[1] - a[1]) * ly) / len;
        let s = (along.max(0.0) + lead).min(len);
        Some([a[0] + lx * s / len, a[1] + ly * s / len])
    }

    /// Builds the function into `grid` for the current leg; the weight, or `None` when done.
    /// The caller advances first ([`Waypoint::advance`]): the helm does, once a tick, before
    /// it looks for a route to the current point.
    pub fn build(&mut self, s: &Situation<'_>, grid: &mut Grid) -> Option<f32> {
        let t = self.steer_point(s.position)?;
        let bearing = (t[1] - s.position[1]).atan2(t[0] - s.position[0]);
        course_profile(s.domain, bearing, self.params.course_base, &mut self.course);
        speed_profile(s.domain, self.params.speed, self.params.speed_width, &mut self.speed);
        grid.set_separable(&self.course, &self.speed, 0.5, 0.5);
        // Stopped, the heading makes no progress: a stop is worth nothing to this goal.
        for i in 0..s.domain.courses {
            grid.row_mut(i)[0] = 0.0;
        }
        Some(self.params.weight as f32)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::domain::Domain;

    fn pts(p: &[[f64; 2]]) -> Vec<Point2> {
        p.iter().map(|q| Point2 { x: q[0], y: q[1] }).collect()
    }

    #[test]
    fn points_are_reached_by_radius_line_or_slip_and_the_lead_point_is_on_the_leg() {
        let d = Domain::default();
        let mut w = Waypoint::new(WaypointParams::default(), &d);
        w.start(&pts(&[[50.0, 0.0], [50.0, 50.0]]), [0.0, 0.0]);
        // A 90 deg turn next: anticipated 4 m (4 tan 45 deg) before the point, not 5 m.
        let mut a = w.clone();
        a.advance([45.0, 0.5]);
        assert_eq!(a.index(), 0);
        a.advance([46.2, 0.5]);
        assert_eq!(a.index(), 1);
        // 3 m off the leg, 10 m along: steer at 18 m along, on the line.
        assert_eq!(w.steer_point([10.0, 3.0]), Some([18.0, 0.0]));
        // Near the end the lead stops at the waypoint.
        assert_eq!(w.steer_point([47.0, 1.0]), Some([50.0, 0.0]));
        w.advance([20.0, 5.0]);
        assert_eq!(w.index(), 0);
        // Crossing the perpendicular at (50, 0) 10 m aside reaches it.
        w.advance([51.0, 10.0]);
        assert_eq!(w.index(), 1);
        // Slip: the boat passes 6 m from (50, 50) without crossing the line (it turns back).
        let mut v = Waypoint::new(WaypointParams { capture_line: false, ..Default::default() }, &d);
        v.start(&pts(&[[0.0, 50.0]]), [0.0, 0.0]);
        for y in [30.0, 40.0, 44.0] {
            v.advance([6.0, y]);
        }
        assert_eq!(v.index(), 0);
        v.advance([6.0, 52.0]);
        assert_eq!(v.index(), 0, "still closing");
        v.advance([8.0, 58.0]);
        assert!(v.done());
        // The function peaks at the bearing to the steering point and at the cruise speed.
        let mut g = Grid::new(&d);
        let t = crate::behavior::turn::TurnTable::new(&d);
        let s = Situation { position: [10.0, -8.0], yaw: 0.0, speed: 1.0, domain: &d, turn: &t };
        assert_eq!(w.build(&s, &mut g), Some(100.0));
        let best = (0..d.cells()).max_by(|&a, &b| g.values()[a].total_cmp(&g.values()[b])).unwrap();
        // From (10, -8) to (50, 8): 21.8 deg.
        assert_eq!((best / d.speeds, best % d.speeds), (22, d.nearest_speed(1.4)));
        assert!(v.build(&s, &mut g).is_none(), "done: no function");
        // NaN points are dropped.
        let mut n = Waypoint::new(WaypointParams::default(), &d);
        n.start(&pts(&[[f64::NAN, 0.0]]), [0.0, 0.0]);
        assert!(n.done());
    }

    #[test]
    fn a_route_round_obstacles_that_crosses_the_line_far_aside_or_backs_away_does_not_reach_it() {
        let d = Domain::default();
        let mut w = Waypoint::new(WaypointParams::default(), &d);
        w.start(&pts(&[[40.0, 0.0]]), [0.0, 0.0]);
        // Round the top of a field: across x = 40 at 21 m aside is not the point.
        for p in [[20.0, 15.0], [35.0, 21.0], [42.0, 21.0], [45.0, 15.0]] {
            w.advance(p);
        }
        assert_eq!(w.index(), 0, "crossed the line 21 m aside");
        // Coming down to it inside LINE_REACH_M, beyond the line: reached.
        w.advance([41.0, 6.0]);
        assert!(w.done());
        // On a detour the distance may grow for a while: no slip.
        let mut v = Waypoint::new(WaypointParams { capture_line: false, ..Default::default() }, &d);
        v.start(&pts(&[[0.0, 50.0]]), [0.0, 0.0]);
        v.set_detour(Some([-8.0, 40.0]));
        for p in [[0.0, 38.0], [-4.0, 36.0], [-8.0, 34.0]] {
            v.advance(p);
        }
        assert_eq!(v.index(), 0, "a detour moved it away from the point");
        v.set_detour(None);
        v.advance([-8.0, 33.0]);
        assert!(v.done(), "without a detour the same backing away is a slip");
    }
}
