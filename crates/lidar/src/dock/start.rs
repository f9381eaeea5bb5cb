//! Starting poses when there is no previous fit: the points' principal axis gives the dock's
//! yaw up to a quarter turn (the 20 m wall, the boards and the fingers' tips lie across the
//! dock, so the axis is usually the dock's y), and a grid of placements slides the dock's
//! bounding box over the points' extent.
//!
//! The axis is `phi = atan2(2 c_xy, c_xx - c_yy) / 2` of the points' covariance. Each yaw
//! `phi +- pi/2` (the axis is the dock's y, both flips) and `phi`, `phi + pi` (the axis is the
//! dock's x, as inside a bay) gets placements every `STEP_M` along x and y, wherever the points'
//! extent fits within the model's bounding box grown by `SLACK_M`.

use super::model::DockModel;
use robotx_msgs::{Pose2, wrap_pi};
use std::f64::consts::{FRAC_PI_2, PI};

/// Spacing of the placements, m: the solver's first stage pulls in from this far.
const STEP_M: f64 = 2.0;
/// How far the points may stick out of the model's bounding box, m.
const SLACK_M: f64 = 1.0;

/// Placements `o` along one axis: the points span `lo..hi`, the model `min..max`; `lo - o` and
/// `hi - o` must lie within `min - SLACK_M..max + SLACK_M`.
fn placements(lo: f64, hi: f64, min: f64, max: f64, out: &mut Vec<f64>) {
    out.clear();
    let (first, last) = (hi - max - SLACK_M, lo - min + SLACK_M);
    if last <= first {
        out.push(0.5 * (lo + hi) - 0.5 * (min + max));
        return;
    }
    let n = ((last - first) / STEP_M).ceil().max(1.0) as usize;
    out.extend((0..=n).map(|k| first + (last - first) * k as f64 / n as f64));
}

/// The starting poses for `points` (world east and north; any further coordinates are
/// ignored), appended to `out`.
pub fn hypotheses<const N: usize>(model: &DockModel, points: &[[f64; N]], out: &mut Vec<Pose2>) {
    if points.len() < 3 {
        return;
    }
    let n = points.len() as f64;
    let m = points.iter().fold([0.0, 0.0], |a, p| [a[0] + p[0] / n, a[1] + p[1] / n]);
    let (mut cxx, mut cxy, mut cyy) = (0.0, 0.0, 0.0);
    for p in points {
        let (dx, dy) = (p[0] - m[0], p[1] - m[1]);
        cxx += dx * dx;
        cxy += dx * dy;
        cyy += dy * dy;
    }
    let phi = 0.5 * (2.0 * cxy).atan2(cxx - cyy);
    let (min, max) = model.bounds();
    let (mut xs, mut ys) = (Vec::new(), Vec::new());
    for yaw in [phi - FRAC_PI_2, phi + FRAC_PI_2, phi, phi + PI] {
        let yaw = wrap_pi(yaw);
        let (s, c) = yaw.sin_cos();
        // The points' extent along the dock's axes, about their mean.
        let (mut x0, mut x1, mut y0, mut y1) = (f64::MAX, f64::MIN, f64::MAX, f64::MIN);
        for p in points {
            let (dx, dy) = (p[0] - m[0], p[1] - m[1]);
            let (px, py) = (c * dx + s * dy, -s * dx + c * dy);
            (x0, x1, y0, y1) = (x0.min(px), x1.max(px), y0.min(py), y1.max(py));
        }
        placements(x0, x1, min[0], max[0], &mut xs);
        placements(y0, y1, min[1], max[1], &mut ys);
        for &ox in &xs {
            for &oy in &ys {
                out.push(Pose2 { x: m[0] + c * ox - s * oy, y: m[1] + s * ox + c * oy, yaw });
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn one_start_lies_within_a_step_of_the_truth() {
        let model = DockModel::default();
        let truth = Pose2 { x: 10.0, y: -3.0, yaw: 2.9 };
        // The boards and the wall's faces between them, seen from the front.
        let pts: Vec<[f64; 2]> = (0..=160).map(|k| DockModel::to_world(&truth, [6.0, -8.0 + 0.1 * k as f64])).collect();
        let mut out = Vec::new();
        hypotheses(&model, &pts, &mut out);
        let best = out
            .iter()
            .filter(|p| wrap_pi(p.yaw - truth.yaw).abs() < 1e-6)
            .map(|p| (p.x - truth.x).hypot(p.y - truth.y))
            .fold(f64::MAX, f64::min);
        assert!(best <= STEP_M, "nearest start {best} m off, of {}", out.len());
        assert!(out.len() <= 200, "{} starts", out.len());
    }
}
