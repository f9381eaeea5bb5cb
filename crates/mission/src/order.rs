//! Orders to the helm, and the plane geometry the tasks share.
//!
//! A task says what it wants each tick as an [`Order`]: a helm command without its sequence
//! number, and a `key` naming the intent (the phase, the gate, the bay). The node gives a new
//! `seq` when the key changes, and sends the same `seq` again while it does not, so the helm
//! keeps its progress and only moves its targets.

use robotx_msgs::{HelmCommand, HelmGoal, Point2, Region};

/// One tick's order.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Order {
    /// What the order means: a change is a new order.
    pub key: u64,
    /// The command (its `seq` and `stamp` are the node's).
    pub cmd: HelmCommand,
}

/// A key from a task's phase and a number (a gate id, a bay, a leg).
pub fn key(phase: u32, n: u64) -> u64 {
    (u64::from(phase) << 40) ^ n
}

fn pt(p: [f64; 2]) -> Point2 {
    Point2 { x: p[0], y: p[1] }
}

/// Follow `points` at `speed`, avoiding obstacles.
pub fn waypoints(key: u64, points: &[[f64; 2]], speed: f64) -> Order {
    let mut cmd = HelmCommand { goal: HelmGoal::Waypoints, speed, avoid: true, ..Default::default() };
    for p in points.iter().take(32) {
        let _ = cmd.waypoints.push(pt(*p));
    }
    Order { key, cmd }
}

/// Pass the tracker's gate `gate_id`; `any_side`: from the side the boat is on.
pub fn gate(key: u64, gate_id: u32, any_side: bool, speed: f64) -> Order {
    let cmd = HelmCommand {
        goal: HelmGoal::GatePass,
        gate_id,
        gate_any_side: any_side,
        speed,
        avoid: true,
        ..Default::default()
    };
    Order { key, cmd }
}

/// Pass between two buoys going the way of `dir` (ENU yaw): the buoys are ordered so the
/// passing direction, `R - L` turned +90 deg, points along `dir`. The same key again moves
/// the buoys as the tracker refines them.
pub fn gate_towards(key: u64, a: [f64; 2], b: [f64; 2], dir: f64, speed: f64) -> Order {
    // With L = a and R = b the passing direction is v = b - a turned +90 deg, (-v_y, v_x).
    let v = [b[0] - a[0], b[1] - a[1]];
    let pass = [-v[1], v[0]];
    let (l, r) = if pass[0] * dir.cos() + pass[1] * dir.sin() >= 0.0 { (a, b) } else { (b, a) };
    let cmd = HelmCommand {
        goal: HelmGoal::GatePass,
        gate_left: pt(l),
        gate_right: pt(r),
        speed,
        avoid: true,
        ..Default::default()
    };
    Order { key, cmd }
}

/// Observation mode facing `point`.
pub fn observe(key: u64, point: [f64; 2]) -> Order {
    Order { key, cmd: HelmCommand { goal: HelmGoal::Observe, point: pt(point), avoid: true, ..Default::default() } }
}

/// Observation mode holding `heading`.
pub fn observe_heading(key: u64, heading: f64) -> Order {
    let cmd = HelmCommand {
        goal: HelmGoal::Observe,
        point: Point2 { x: f64::NAN, y: f64::NAN },
        heading,
        avoid: true,
        ..Default::default()
    };
    Order { key, cmd }
}

/// Hold station at `point`.
pub fn station(key: u64, point: [f64; 2]) -> Order {
    Order { key, cmd: HelmCommand { goal: HelmGoal::StationKeep, point: pt(point), avoid: true, ..Default::default() } }
}

/// Into a bay: `approach` with avoidance outside `exempt`, then along `axis` to `berth`.
pub fn dock(key: u64, approach: &[[f64; 2]], berth: [f64; 2], axis: f64, exempt: Region, speed: f64) -> Order {
    let mut o = waypoints(key, approach, speed);
    o.cmd.goal = HelmGoal::Dock;
    o.cmd.point = pt(berth);
    o.cmd.heading = axis;
    o.cmd.exempt = exempt;
    o
}

/// Back out along `axis` to `point`.
pub fn undock(key: u64, point: [f64; 2], axis: f64, exempt: Region) -> Order {
    let cmd = HelmCommand {
        goal: HelmGoal::Undock,
        point: pt(point),
        heading: axis,
        exempt,
        avoid: true,
        ..Default::default()
    };
    Order { key, cmd }
}

/// Distance between two points, m.
pub fn dist(a: [f64; 2], b: [f64; 2]) -> f64 {
    (a[0] - b[0]).hypot(a[1] - b[1])
}

/// `a + k b`.
pub fn add(a: [f64; 2], b: [f64; 2], k: f64) -> [f64; 2] {
    [a[0] + k * b[0], a[1] + k * b[1]]
}

/// The unit vector of ENU yaw `yaw`.
pub fn unit(yaw: f64) -> [f64; 2] {
    [yaw.cos(), yaw.sin()]
}

/// The bearing from `a` to `b`, ENU yaw rad.
pub fn bearing(a: [f64; 2], b: [f64; 2]) -> f64 {
    (b[1] - a[1]).atan2(b[0] - a[0])
}

/// A point of a frame posed at `(x, y, yaw)`, given in that frame, in ENU.
pub fn from_frame(pose: robotx_msgs::Pose2, p: [f64; 2]) -> [f64; 2] {
    let (s, c) = pose.yaw.sin_cos();
    [pose.x + c * p[0] - s * p[1], pose.y + s * p[0] + c * p[1]]
}

/// An ENU point in the frame posed at `(x, y, yaw)`.
pub fn to_frame(pose: robotx_msgs::Pose2, p: [f64; 2]) -> [f64; 2] {
    let (s, c) = pose.yaw.sin_cos();
    let d = [p[0] - pose.x, p[1] - pose.y];
    [c * d[0] + s * d[1], -s * d[0] + c * d[1]]
}

/// `p` moved into `boundary` (counter-clockwise) by at least `margin` m from each edge, along
/// the edges' inward normals (a convex boundary).
pub fn inside(boundary: &[[f64; 2]], p: [f64; 2], margin: f64) -> [f64; 2] {
    let mut q = p;
    let n = boundary.len();
    for _ in 0..3 {
        for i in 0..n {
            let (a, b) = (boundary[i], boundary[(i + 1) % n]);
            let e = [b[0] - a[0], b[1] - a[1]];
            let l = e[0].hypot(e[1]);
            if l < 1e-9 {
                continue;
            }
            let inward = [-e[1] / l, e[0] / l];
            let depth = (q[0] - a[0]) * inward[0] + (q[1] - a[1]) * inward[1];
            if depth < margin {
                q = add(q, inward, margin - depth);
            }
        }
    }
    q
}

/// The signed distance of `p` ahead of the line through `c` across direction `dir` (yaw),
/// and its offset along the line (to the left of `dir`).
pub fn along_across(c: [f64; 2], dir: f64, p: [f64; 2]) -> (f64, f64) {
    let (s, co) = dir.sin_cos();
    let d = [p[0] - c[0], p[1] - c[1]];
    (d[0] * co + d[1] * s, -d[0] * s + d[1] * co)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn frames_round_trip_and_points_are_kept_inside() {
        let pose = robotx_msgs::Pose2 { x: 10.0, y: -5.0, yaw: 0.7 };
        let p = from_frame(pose, [3.0, -6.0]);
        let q = to_frame(pose, p);
        assert!((q[0] - 3.0).abs() < 1e-12 && (q[1] + 6.0).abs() < 1e-12);
        let b = [[0.0, 0.0], [100.0, 0.0], [100.0, 50.0], [0.0, 50.0]];
        assert_eq!(inside(&b, [50.0, 25.0], 5.0), [50.0, 25.0]);
        let q = inside(&b, [-10.0, 60.0], 5.0);
        assert!((q[0] - 5.0).abs() < 1e-9 && (q[1] - 45.0).abs() < 1e-9, "{q:?}");
        let (a, x) = along_across([0.0, 0.0], 0.0, [2.0, 3.0]);
        assert_eq!((a, x), (2.0, 3.0));
    }

    #[test]
    fn a_gate_towards_a_direction_orders_its_buoys_for_it() {
        // Buoys north and south of the origin; pass eastward: the north one is to port (left).
        let o = gate_towards(1, [0.0, -4.0], [0.0, 4.0], 0.0, 1.0);
        assert_eq!((o.cmd.gate_left.y, o.cmd.gate_right.y), (4.0, -4.0));
        let o = gate_towards(1, [0.0, 4.0], [0.0, -4.0], std::f64::consts::PI, 1.0);
        assert_eq!((o.cmd.gate_left.y, o.cmd.gate_right.y), (-4.0, 4.0));
    }

    #[test]
    fn keys_of_phases_differ() {
        assert_ne!(key(1, 5), key(2, 5));
        assert_ne!(key(1, 5), key(1, 6));
    }
}
