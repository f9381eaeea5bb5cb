//! Robust point-to-segment ICP: Gauss-Newton on the dock's pose `(x, y, yaw)`, Huber weights,
//! a gate that shrinks stage by stage.
//!
//! A world point `p` goes into the dock frame, `p_d = R^T (p - t)`, and is matched to the
//! nearest face `q` of the outline that faces the sensor. Its residual is `r = u . (p_d - q)`,
//! `u` the unit vector from `q` to `p_d` (the face's normal along the face, the direction to
//! the end past it). The step `delta = (dx, dy, dtheta)` moves the dock frame about its centre
//! `c`, `p_d' = c + R(dtheta)^T (p_d - c - dt)`, so `dr/d(dx, dy) = -u` and
//! `dr/dtheta = u_x (p_y - c_y) - u_y (p_x - c_x)`. Each iteration solves
//! `(H + lambda diag(H)) delta = -g`, `H = sum w J J^T`, `g = sum w J r`, with Huber weights
//! `w = min(1, k / |r|)`.
//!
//! Tracking adds a prior, the previous pose, as `k_t |d + dt|^2 + k_r (e + dtheta)^2` with `d`
//! the dock's centre's displacement from the prior's and `e` the yaw's: worth a few points, it
//! holds what the scan leaves free (from afar, when the boat's pitch lifts the upper rings
//! off the boards, only the bays' 4 m backs show, and the dock would slide along them) and
//! yields to everything the scan constrains.
//!
//! A point deeper than `interior` inside a footprint explains nothing: a beam that passed over
//! a 0.4 m face came down on the top behind it. Early stages, far from the answer, take every
//! point within a wide gate; later ones shut the gate and the interior.

use super::model::DockModel;
use super::outline::Segment;
use robotx_msgs::{Pose2, wrap_pi};

/// One stage of the solver.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Stage {
    /// Points farther than this from the outline are outliers, m.
    pub gate: f64,
    /// Points deeper than this inside a footprint are tops, m.
    pub interior: f64,
    /// Most iterations.
    pub iterations: u32,
}

/// A point's match: its residual `r >= 0` and the unit vector `u` along it, dock frame; the
/// face and where along it.
#[derive(Clone, Copy, Debug)]
pub struct Match {
    /// Distance to the outline, m.
    pub r: f64,
    /// From the face's closest point to the point.
    pub u: [f64; 2],
    /// The face.
    pub segment: usize,
    /// Where along it, 0..1.
    pub t: f64,
}

/// Which faces face `sensor` (dock frame), into `out` (one flag a face).
pub fn visible_faces(model: &DockModel, sensor: [f64; 2], out: &mut Vec<bool>) {
    out.clear();
    out.extend(model.segments().iter().map(|s| s.faces(sensor)));
}

/// `p` (dock frame) matched to the nearest `visible` face whose top is at least `floor`, if
/// within `gate` (at most [`super::model::REACH_M`]) and not deeper than `interior` inside a
/// footprint.
#[inline]
pub fn match_point(
    model: &DockModel,
    visible: &[bool],
    p: [f64; 2],
    floor: f64,
    gate: f64,
    interior: f64,
) -> Option<Match> {
    let segs: &[Segment] = model.segments();
    let mut best = (gate * gate, usize::MAX, 0.0);
    for &i in model.faces_near(p) {
        let s = &segs[i as usize];
        if !visible[i as usize] || s.top < floor {
            continue;
        }
        let t = s.param(p);
        let q = s.at(t);
        let d2 = (p[0] - q[0]) * (p[0] - q[0]) + (p[1] - q[1]) * (p[1] - q[1]);
        if d2 < best.0 {
            best = (d2, i as usize, t);
        }
    }
    let (d2, segment, t) = best;
    if segment == usize::MAX {
        return None;
    }
    let r = d2.sqrt();
    if r > interior && model.inside(p) {
        return None;
    }
    let s = &segs[segment];
    let q = s.at(t);
    let u = if r > 1e-9 { [(p[0] - q[0]) / r, (p[1] - q[1]) / r] } else { s.n };
    Some(Match { r, u, segment, t })
}

/// A prior on the pose: where it was, and the weights of its displacement (per m^2) and of its
/// turn (per rad^2).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Prior {
    /// The previous pose.
    pub pose: Pose2,
    /// Weight of the centre's displacement, per m^2 (a point's residual weighs 1 per m^2).
    pub k_t: f64,
    /// Weight of the turn, per rad^2.
    pub k_r: f64,
}

/// Refines `pose` over `stages` to fit `points` (world east, north and floor height) seen from
/// `sensor` (world), held by `prior` if any; `huber` is the Huber scale, m. `faces` is scratch.
#[allow(clippy::too_many_arguments)]
pub fn refine(
    model: &DockModel,
    points: &[[f64; 3]],
    sensor: [f64; 2],
    mut pose: Pose2,
    prior: Option<&Prior>,
    stages: &[Stage],
    huber: f64,
    faces: &mut Vec<bool>,
) -> Pose2 {
    let c = model.centre();
    for stage in stages {
        for _ in 0..stage.iterations {
            visible_faces(model, pose.to_body(sensor), faces);
            let (s, co) = pose.yaw.sin_cos();
            let mut h = [[0.0f64; 3]; 3];
            let mut g = [0.0f64; 3];
            let mut used = 0usize;
            for p in points {
                let (dx, dy) = (p[0] - pose.x, p[1] - pose.y);
                let pd = [co * dx + s * dy, -s * dx + co * dy];
                let Some(m) = match_point(model, faces, pd, p[2], stage.gate, stage.interior) else { continue };
                let w = if m.r <= huber { 1.0 } else { huber / m.r };
                let j = [-m.u[0], -m.u[1], m.u[0] * (pd[1] - c[1]) - m.u[1] * (pd[0] - c[0])];
                for a in 0..3 {
                    g[a] += w * j[a] * m.r;
                    for b in a..3 {
                        h[a][b] += w * j[a] * j[b];
                    }
                }
                used += 1;
            }
            if let Some(pr) = prior {
                // The current centre's displacement from the prior's, in the current dock frame.
                let pc = pose.to_body(pr.pose.to_world(c));
                let e = [c[0] - pc[0], c[1] - pc[1], wrap_pi(pose.yaw - pr.pose.yaw)];
                for (a, k) in [(0, pr.k_t), (1, pr.k_t), (2, pr.k_r)] {
                    h[a][a] += k;
                    g[a] += k * e[a];
                }
            } else if used < 3 {
                break;
            }
            let Some(delta) = solve3(h, g) else { break };
            pose = step(pose, c, delta);
            if delta[0].hypot(delta[1]) < 1e-4 && delta[2].abs() < 1e-5 {
                break;
            }
        }
    }
    pose
}

/// `(H + lambda diag(H)) delta = -g` for the upper triangle of `H`; the step limited to 1 m and
/// 0.2 rad. `lambda` (1e-3, plus a floor) keeps a direction nothing constrains where it is.
fn solve3(h: [[f64; 3]; 3], g: [f64; 3]) -> Option<[f64; 3]> {
    let mut m = [[0.0; 3]; 3];
    for a in 0..3 {
        for b in 0..3 {
            m[a][b] = if b >= a { h[a][b] } else { h[b][a] };
        }
        m[a][a] += 1e-3 * h[a][a] + 1e-9;
    }
    let det = m[0][0] * (m[1][1] * m[2][2] - m[1][2] * m[2][1]) - m[0][1] * (m[1][0] * m[2][2] - m[1][2] * m[2][0])
        + m[0][2] * (m[1][0] * m[2][1] - m[1][1] * m[2][0]);
    if !(det.is_finite() && det.abs() > 1e-30) {
        return None;
    }
    // Cramer's rule for `m x = -g`.
    let col = |k: usize| {
        let mut a = m;
        for r in 0..3 {
            a[r][k] = -g[r];
        }
        (a[0][0] * (a[1][1] * a[2][2] - a[1][2] * a[2][1]) - a[0][1] * (a[1][0] * a[2][2] - a[1][2] * a[2][0])
            + a[0][2] * (a[1][0] * a[2][1] - a[1][1] * a[2][0]))
            / det
    };
    let mut d = [col(0), col(1), col(2)];
    if !d.iter().all(|v| v.is_finite()) {
        return None;
    }
    let t = d[0].hypot(d[1]);
    if t > 1.0 {
        d[0] /= t;
        d[1] /= t;
    }
    d[2] = d[2].clamp(-0.2, 0.2);
    Some(d)
}

/// The pose after the step `delta` about the dock-frame point `c`: `D' = D o Delta` with
/// `Delta(p) = c + dt + R(dtheta) (p - c)`, so `t' = t + R(yaw) (c + dt - R(dtheta) c)`.
pub fn step(pose: Pose2, c: [f64; 2], delta: [f64; 3]) -> Pose2 {
    let (sd, cd) = delta[2].sin_cos();
    let v = [c[0] + delta[0] - (cd * c[0] - sd * c[1]), c[1] + delta[1] - (sd * c[0] + cd * c[1])];
    let w = Pose2 { x: 0.0, y: 0.0, yaw: pose.yaw }.to_world(v);
    Pose2 { x: pose.x + w[0], y: pose.y + w[1], yaw: wrap_pi(pose.yaw + delta[2]) }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Points along every face of `model` facing `sensor` (dock frame), every 0.1 m, in the
    /// world with the dock at `pose`.
    fn faces_seen(model: &DockModel, pose: &Pose2, sensor: [f64; 2]) -> Vec<[f64; 3]> {
        let mut pts = Vec::new();
        for s in model.segments().iter().filter(|s| s.faces(sensor)) {
            let n = (s.length() / 0.1) as usize;
            for k in 0..=n {
                let w = pose.to_world(s.at(k as f64 / n as f64));
                pts.push([w[0], w[1], 0.0]);
            }
        }
        pts
    }

    #[test]
    fn a_step_about_the_centre_keeps_the_centre_when_it_only_turns() {
        let pose = Pose2 { x: 3.0, y: 4.0, yaw: 0.5 };
        let c = [4.0, 0.0];
        let after = step(pose, c, [0.0, 0.0, 0.3]);
        let (a, b) = (pose.to_world(c), after.to_world(c));
        assert!((a[0] - b[0]).abs() < 1e-12 && (a[1] - b[1]).abs() < 1e-12 && (after.yaw - 0.8).abs() < 1e-12);
    }

    #[test]
    fn it_converges_from_a_metre_and_five_degrees_off() {
        let model = DockModel::default();
        let truth = Pose2 { x: 50.0, y: 20.0, yaw: 0.4 };
        let sensor = truth.to_world([-15.0, 4.0]);
        let pts = faces_seen(&model, &truth, [-15.0, 4.0]);
        let start = Pose2 { x: 50.8, y: 19.5, yaw: 0.4 + 5f64.to_radians() };
        let stages = [
            Stage { gate: 2.0, interior: f64::INFINITY, iterations: 10 },
            Stage { gate: 0.3, interior: 0.15, iterations: 10 },
        ];
        let mut faces = Vec::new();
        let p = refine(&model, &pts, sensor, start, None, &stages, 0.05, &mut faces);
        assert!((p.x - truth.x).hypot(p.y - truth.y) < 1e-3 && (p.yaw - truth.yaw).abs() < 1e-4, "{p:?}");
    }

    #[test]
    fn a_prior_holds_what_the_points_leave_free_and_yields_to_the_rest() {
        // Only the middle of the wall's back (x = 8, y -1..1), seen from behind: nothing fixes
        // y. From a prior 0.3 m off in x and y, x comes to the points and y stays.
        let model = DockModel::default();
        let truth = Pose2 { x: 0.0, y: 0.0, yaw: 0.0 };
        let pts: Vec<[f64; 3]> = (0..=40).map(|k| [8.0, -1.0 + 0.05 * k as f64, 0.0]).collect();
        let prior = Prior { pose: Pose2 { x: 0.3, y: 0.3, yaw: 0.0 }, k_t: 3.0, k_r: 75.0 };
        let stages =
            [Stage { gate: 0.8, interior: 0.5, iterations: 10 }, Stage { gate: 0.3, interior: 0.15, iterations: 10 }];
        let mut faces = Vec::new();
        let p = refine(&model, &pts, [30.0, 0.0], prior.pose, Some(&prior), &stages, 0.1, &mut faces);
        assert!((p.x - truth.x).abs() < 0.03 && (p.y - 0.3).abs() < 0.02 && p.yaw.abs() < 0.005, "{p:?}");
    }
}
