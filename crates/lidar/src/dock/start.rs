//! Starting poses when there is no previous fit: the dock's axes from the directions between
//! neighbouring points, and the placements of its bounding box that hold the most points.
//!
//! Every face of the dock runs along one of its two axes, a quarter turn apart, so the
//! directions between points less than `PAIR_M` apart, folded modulo `pi/2`, pile up at the
//! dock's yaw; scattered points (other objects, noise) rarely have such neighbours. The peak of
//! a 1-degree histogram, refined by the circular mean of `4 theta` about it, gives `phi`, and the
//! yaw is one of `phi + k pi/2` (the principal axis, up to the flips and the quarter turn: seen
//! from the front the 20 m wall and the boards lie across the dock; from inside a bay, the
//! fingers along it). For each, the points are counted on a 1 m grid along the dock's axes, and
//! every placement of the model's bounding box (grown by `SLACK_M`) whose box holds at least
//! `HOLD` of the most any placement holds is a start, on a `STEP_M` lattice.

use super::model::DockModel;
use robotx_msgs::{Pose2, wrap_pi};
use std::f64::consts::{FRAC_PI_2, TAU};

/// Pairs of points closer than this vote for a direction, m.
const PAIR_M: f64 = 1.0;
/// Pairs closer than this are too short to give a direction, m.
const PAIR_MIN_M: f64 = 0.15;
/// Spacing of the placements, m: the solver's first stage pulls in from this far.
const STEP_M: f64 = 2.0;
/// How far the dock's points may stick out of the model's bounding box, m.
const SLACK_M: f64 = 1.0;
/// A placement is a start when its box holds at least this fraction of the best one's points.
const HOLD: f64 = 0.85;
/// The count grid's cell, m.
const CELL_M: f64 = 1.0;

/// Scratch for the starts.
#[derive(Clone, Debug, Default)]
pub struct Starts {
    order: Vec<u32>,
    grid: Vec<u32>,
}

impl Starts {
    /// The starting poses for `points` (world east and north; further coordinates ignored),
    /// appended to `out`.
    pub fn hypotheses<const N: usize>(&mut self, model: &DockModel, points: &[[f64; N]], out: &mut Vec<Pose2>) {
        let Some(phi) = self.axis(points) else { return };
        for k in 0..4 {
            self.placements(model, points, wrap_pi(phi + k as f64 * FRAC_PI_2), out);
        }
    }

    /// The dock's axis modulo a quarter turn, from the directions between neighbours.
    fn axis<const N: usize>(&mut self, points: &[[f64; N]]) -> Option<f64> {
        let mut hist = [0.0f64; 90];
        self.order.clear();
        self.order.extend(0..points.len() as u32);
        self.order.sort_unstable_by(|&a, &b| points[a as usize][0].total_cmp(&points[b as usize][0]));
        let mut pairs = 0;
        // Each point with the next ones in x within PAIR_M: every close pair once.
        for (i, &a) in self.order.iter().enumerate() {
            let p = points[a as usize];
            for &b in &self.order[i + 1..] {
                let q = points[b as usize];
                let dx = q[0] - p[0];
                if dx > PAIR_M {
                    break;
                }
                let dy = q[1] - p[1];
                let d2 = dx * dx + dy * dy;
                if !(PAIR_MIN_M * PAIR_MIN_M..=PAIR_M * PAIR_M).contains(&d2) {
                    continue;
                }
                let theta = dy.atan2(dx).rem_euclid(FRAC_PI_2);
                hist[((theta.to_degrees()) as usize).min(89)] += 1.0;
                pairs += 1;
            }
        }
        if pairs < 3 {
            return None;
        }
        // The peak of the histogram smoothed over three bins (circular, period 90 bins).
        let smooth = |k: usize| hist[(k + 89) % 90] + hist[k] + hist[(k + 1) % 90];
        let peak = (0..90).max_by(|&a, &b| smooth(a).total_cmp(&smooth(b)))?;
        // Circular mean of 4 theta over the bins within 3 degrees of the peak.
        let (mut s, mut c) = (0.0, 0.0);
        for d in -3i32..=3 {
            let k = (peak as i32 + d).rem_euclid(90) as usize;
            let a = 4.0 * ((peak as i32 + d) as f64 + 0.5).to_radians();
            s += hist[k] * a.sin();
            c += hist[k] * a.cos();
        }
        Some(s.atan2(c).rem_euclid(TAU) / 4.0)
    }

    /// The placements of the model at `yaw` whose box holds the most points, into `out`.
    fn placements<const N: usize>(&mut self, model: &DockModel, points: &[[f64; N]], yaw: f64, out: &mut Vec<Pose2>) {
        let (s, c) = yaw.sin_cos();
        let (min, max) = model.bounds();
        let along = |p: &[f64; N]| [c * p[0] + s * p[1], -s * p[0] + c * p[1]];
        let (mut lo, mut hi) = ([f64::MAX; 2], [f64::MIN; 2]);
        for p in points {
            let q = along(p);
            (lo[0], lo[1], hi[0], hi[1]) = (lo[0].min(q[0]), lo[1].min(q[1]), hi[0].max(q[0]), hi[1].max(q[1]));
        }
        // The counts on a grid with a border as wide as the box, as an integral image.
        let size = [max[0] - min[0] + 2.0 * SLACK_M, max[1] - min[1] + 2.0 * SLACK_M];
        let box_cells = [(size[0] / CELL_M).ceil() as usize, (size[1] / CELL_M).ceil() as usize];
        let origin = [lo[0] - size[0], lo[1] - size[1]];
        let cells = [
            ((hi[0] - origin[0]) / CELL_M) as usize + box_cells[0] + 2,
            ((hi[1] - origin[1]) / CELL_M) as usize + box_cells[1] + 2,
        ];
        if cells[0] * cells[1] > 1 << 20 {
            return;
        }
        let w = cells[1] + 1;
        self.grid.clear();
        self.grid.resize((cells[0] + 1) * w, 0);
        for p in points {
            let q = along(p);
            let (i, j) = (((q[0] - origin[0]) / CELL_M) as usize + 1, ((q[1] - origin[1]) / CELL_M) as usize + 1);
            self.grid[i * w + j] += 1;
        }
        for i in 1..=cells[0] {
            for j in 1..=cells[1] {
                self.grid[i * w + j] +=
                    self.grid[(i - 1) * w + j] + self.grid[i * w + j - 1] - self.grid[(i - 1) * w + j - 1];
            }
        }
        let g = &self.grid;
        let hold = |i: usize, j: usize| {
            let (i1, j1) = (i + box_cells[0], j + box_cells[1]);
            g[i1 * w + j1] + g[i * w + j] - g[i * w + j1] - g[i1 * w + j]
        };
        let (ni, nj) = (cells[0] + 1 - box_cells[0], cells[1] + 1 - box_cells[1]);
        let best = (0..ni).flat_map(|i| (0..nj).map(move |j| (i, j))).map(|(i, j)| hold(i, j)).max().unwrap_or(0);
        if best == 0 {
            return;
        }
        let step = (STEP_M / CELL_M).round().max(1.0) as usize;
        let first = out.len();
        for i in 0..ni {
            for j in 0..nj {
                if (hold(i, j) as f64) < HOLD * best as f64 {
                    continue;
                }
                // The box's low corner at cell (i, j): the dock's origin is SLACK_M and the
                // model's lower bound inside it.
                let o = [
                    origin[0] + i as f64 * CELL_M + SLACK_M - min[0],
                    origin[1] + j as f64 * CELL_M + SLACK_M - min[1],
                ];
                let taken = out[first..].iter().any(|p: &Pose2| {
                    let q = [c * p.x + s * p.y, -s * p.x + c * p.y];
                    (q[0] - o[0]).abs() < step as f64 * CELL_M - 1e-9
                        && (q[1] - o[1]).abs() < step as f64 * CELL_M - 1e-9
                });
                if !taken {
                    out.push(Pose2 { x: c * o[0] - s * o[1], y: s * o[0] + c * o[1], yaw });
                }
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn one_start_lies_within_a_step_of_the_truth_among_scattered_points() {
        let model = DockModel::default();
        let truth = Pose2 { x: 10.0, y: -3.0, yaw: 2.9 };
        // The boards and the wall's faces between them, seen from the front, and a scatter of
        // points a few metres apart over 40 m.
        let mut pts: Vec<[f64; 2]> = (0..=160).map(|k| truth.to_world([6.0, -8.0 + 0.1 * k as f64])).collect();
        pts.extend((0..60).map(|k| [-10.0 + (k * 37 % 41) as f64, -23.0 + (k * 17 % 43) as f64]));
        let mut out = Vec::new();
        Starts::default().hypotheses(&model, &pts, &mut out);
        let best = out
            .iter()
            .filter(|p| wrap_pi(p.yaw - truth.yaw).abs() < 1f64.to_radians())
            .map(|p| (p.x - truth.x).hypot(p.y - truth.y))
            .fold(f64::MAX, f64::min);
        assert!(best <= STEP_M, "nearest start {best} m off, of {}", out.len());
        assert!(out.len() <= 200, "{} starts", out.len());
    }
}
