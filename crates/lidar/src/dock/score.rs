//! How well a pose explains a scan: the inliers, their rms distance to the outline, a soft
//! inlier count for ranking poses, and how much of the outline has points on it.
//!
//! The score is `sum (1 - (r / r_in)^2)` over the inliers (`r <= r_in`). The explained length
//! counts the outline in 0.25 m pieces, each explained when an inlier's closest point is on it.
//!
//! The boards are 3 m tall: a lidar sees them over everything else on the dock from any range
//! it fits from, whatever the boat's pitch. So the tall faces that face the sensor between
//! `TALL_RANGE_MIN_M` and `TALL_RANGE_M` must have points on them; the explained share of their
//! length tells a pose that puts a board where the beams found open water (the dock one bay
//! over, seen from the side) from the right one.

use super::model::DockModel;
use super::solve::{match_point, visible_faces};
use robotx_msgs::Pose2;

/// Length of one piece of outline in the explained length, m.
const PIECE_M: f64 = 0.25;
/// Faces at least this tall are seen over the rest of the dock, m.
const TALL_M: f64 = 1.0;
/// Tall faces within this range of the sensor are seen, m.
const TALL_RANGE_M: f64 = 60.0;
/// ... and not nearer than this: the cull drops points within 3 m (slant) of the sensor, all
/// of a board less than about 2.4 m away and part of one up to 3 m, m.
const TALL_RANGE_MIN_M: f64 = 4.0;

/// What a pose explains.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Score {
    /// Points within the inlier distance of the outline.
    pub inliers: u32,
    /// Their rms distance to it, m.
    pub rms: f64,
    /// The soft inlier count.
    pub score: f64,
    /// Length of outline with inliers on it, m.
    pub explained_m: f64,
    /// The share of the tall faces the sensor faces within range that has inliers on it (1
    /// when it faces none).
    pub tall_seen: f64,
    /// Points close round the dock (within [`STRAY_MARGIN_M`] of its bounding box) that
    /// neither lie on its outline nor inside a part: what a wrong pose leaves unexplained (a
    /// dock turned half round about its boards leaves the real fingers out in the water).
    pub stray: u32,
}

/// The band round the dock's bounding box where a point that fits nothing is a stray, m.
pub const STRAY_MARGIN_M: f64 = 4.0;

/// The scorer's tables: where each face's pieces start, and which are hit.
#[derive(Clone, Debug, Default)]
pub struct Scorer {
    first_piece: Vec<u32>,
    pieces: Vec<u32>,
    hit: Vec<bool>,
    faces: Vec<bool>,
}

impl Scorer {
    /// Tables for `model`.
    pub fn new(model: &DockModel) -> Self {
        let mut first_piece = Vec::with_capacity(model.segments().len() + 1);
        let mut pieces = Vec::with_capacity(model.segments().len());
        let mut total = 0u32;
        for s in model.segments() {
            first_piece.push(total);
            let n = (s.length() / PIECE_M).ceil().max(1.0) as u32;
            pieces.push(n);
            total += n;
        }
        Self { first_piece, pieces, hit: vec![false; total as usize], faces: Vec::new() }
    }

    /// The score of `pose` on `points` seen from `sensor` (world), with inliers within `inlier`
    /// and tops deeper than `interior`.
    pub fn score(
        &mut self,
        model: &DockModel,
        points: &[[f64; 3]],
        sensor: [f64; 2],
        pose: &Pose2,
        inlier: f64,
        interior: f64,
    ) -> Score {
        visible_faces(model, pose.to_body(sensor), &mut self.faces);
        self.hit.iter_mut().for_each(|h| *h = false);
        let (mut n, mut sum2, mut soft, mut stray) = (0u32, 0.0, 0.0, 0u32);
        for &p in points {
            let q = pose.to_body([p[0], p[1]]);
            let Some(m) = match_point(model, &self.faces, q, p[2], inlier, interior) else {
                if model.near(q, STRAY_MARGIN_M) && !model.inside(q) {
                    stray += 1;
                }
                continue;
            };
            n += 1;
            sum2 += m.r * m.r;
            soft += 1.0 - (m.r / inlier) * (m.r / inlier);
            let k = self.pieces[m.segment];
            let piece = ((m.t * k as f64) as u32).min(k - 1);
            self.hit[(self.first_piece[m.segment] + piece) as usize] = true;
        }
        let sensor_d = pose.to_body(sensor);
        let (mut explained, mut tall, mut tall_hit) = (0.0, 0.0, 0.0);
        for (i, s) in model.segments().iter().enumerate() {
            let (first, k) = (self.first_piece[i] as usize, self.pieces[i] as usize);
            let hits = self.hit[first..first + k].iter().filter(|&&h| h).count();
            let e = s.length() * hits as f64 / k as f64;
            explained += e;
            let (mid, near) = (s.at(0.5), s.at(s.param(sensor_d)));
            let in_range = (mid[0] - sensor_d[0]).hypot(mid[1] - sensor_d[1]) < TALL_RANGE_M
                && (near[0] - sensor_d[0]).hypot(near[1] - sensor_d[1]) > TALL_RANGE_MIN_M;
            if s.top >= TALL_M && s.faces(sensor_d) && in_range {
                tall += s.length();
                tall_hit += e;
            }
        }
        Score {
            inliers: n,
            rms: if n > 0 { (sum2 / n as f64).sqrt() } else { 0.0 },
            score: soft,
            explained_m: explained,
            tall_seen: if tall > 0.0 { tall_hit / tall } else { 1.0 },
            stray,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn points_on_one_finger_tip_explain_its_two_metres() {
        let model = DockModel::default();
        let pose = Pose2 { x: 0.0, y: 0.0, yaw: 0.0 };
        // The tip of the finger at y = 3 (x = 0, y 2..4), every 5 cm, 1 cm off; a top hit deep in
        // the wall; a point in open water.
        let mut pts: Vec<[f64; 3]> = (0..=40).map(|k| [-0.01, 2.0 + 0.05 * k as f64, 0.0]).collect();
        pts.push([7.0, 1.5, 0.0]);
        pts.push([-3.0, 0.0, 0.0]);
        let mut scorer = Scorer::new(&model);
        let s = scorer.score(&model, &pts, [-20.0, 0.0], &pose, 0.2, 0.15);
        assert_eq!(s.inliers, 41);
        assert!((s.rms - 0.01).abs() < 1e-9 && (s.explained_m - 2.0).abs() < 1e-9, "{s:?}");
        // The three boards face the sensor and have no points on them.
        assert_eq!(s.tall_seen, 0.0);
        // Seen from behind the dock the tip faces away: only the four points within 0.2 m of the
        // corner of the side that faces the sensor still match.
        assert_eq!(scorer.score(&model, &pts, [30.0, 0.0], &pose, 0.2, 0.15).inliers, 4);
        // Points surely above the 0.4 m tip are not on it.
        pts.iter_mut().for_each(|p| p[2] = 1.0);
        assert_eq!(scorer.score(&model, &pts, [-20.0, 0.0], &pose, 0.2, 0.15).inliers, 0);
    }
}
