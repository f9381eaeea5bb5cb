//! The obstacle manager (MOOS-IvP's idea, `shared/reference/ivp-helm.md`): each track becomes
//! a polygon the helm keeps clear of.
//!
//! - **Hull**: the convex hull of the track's recent positions (its history), so a drifting
//!   buoy's polygon covers where it has been.
//! - **Buffer**: grown by `r` = the object's half-size plus `buffer_m`. The grown shape is
//!   described by its support function, `h(u) = max_i p_i . u + r`, sampled in [`SIDES`]
//!   directions; the polygon is the intersection of the half-planes `x . u_k <= h(u_k)`. It
//!   contains the exact Minkowski sum of the hull and the disc (every half-plane does), it is
//!   convex and counter-clockwise by construction, and it always has [`SIDES`] vertices.
//! - **Passages**: where two objects' hulls leave a gap `g` of at least `passage_m` (the boat's
//!   beam and a margin) but their buffers would close it, both buffers shrink to
//!   `(g - passage_m) / 2`, never under the object's half-size plus `min_buffer_m`: the helm
//!   can still go through, and the footprint stays inside.
//! - Ids are the tracks'; an ended track's id is reported as resolved.

use crate::track::Track;
use robotx_msgs::{Obstacle, ObstacleList, Point2, Stamp};

/// Sides of every obstacle polygon.
pub const SIDES: usize = 16;

/// Parameters.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ObstacleParams {
    /// Buffer beyond the object's half-size, m.
    pub buffer_m: f64,
    /// The least buffer beyond the half-size when a passage must stay open, m.
    pub min_buffer_m: f64,
    /// Narrowest passage kept open: the boat's beam and a margin, m.
    pub passage_m: f64,
    /// Half-size assumed for an object whose size the lidar did not give, m.
    pub default_half_m: f64,
}

impl Default for ObstacleParams {
    /// The WAM-V's 2.49 m beam and a metre, a metre of buffer, 0.25 m at the least (the lidar's
    /// centroids of buoys are moved to their centres, and jitter by a decimetre or two).
    fn default() -> Self {
        Self { buffer_m: 1.0, min_buffer_m: 0.25, passage_m: 3.49, default_half_m: 0.3 }
    }
}

/// The manager's buffers.
#[derive(Clone, Debug, Default)]
pub struct ObstacleManager {
    params: ObstacleParams,
    hulls: Vec<Vec<[f64; 2]>>,
    circles: Vec<([f64; 2], f64)>,
    radius: Vec<f64>,
    floor: Vec<f64>,
}

impl ObstacleManager {
    /// A manager with `params`.
    pub fn new(params: ObstacleParams) -> Self {
        Self { params, ..Self::default() }
    }

    /// The obstacles of `tracks` into `out` (its `resolved` from `ended`), stamped `stamp`.
    pub fn update(&mut self, tracks: &[Track], ended: &[u32], stamp: Stamp, out: &mut ObstacleList) {
        let p = self.params;
        let n = tracks.len().min(robotx_msgs::MAX_OBSTACLES);
        self.hulls.resize_with(n, Vec::new);
        self.radius.clear();
        self.floor.clear();
        for (t, h) in tracks.iter().zip(self.hulls.iter_mut()).take(n) {
            convex_hull(t.history(), h);
            let half = if t.size > 0.0 { 0.5 * t.size } else { p.default_half_m };
            self.radius.push(half + p.buffer_m);
            self.floor.push(half + p.min_buffer_m);
        }
        // Passages: shrink the pair's buffers where their hulls leave room for the boat. Each
        // hull's bounding circle, once, rules out the pairs too far apart to matter.
        self.circles.clear();
        self.circles.extend(self.hulls.iter().take(n).map(|h| bounding_circle(h)));
        for i in 0..n {
            for j in i + 1..n {
                let (ri, rj) = (self.radius[i], self.radius[j]);
                let ((ci, si), (cj, sj)) = (self.circles[i], self.circles[j]);
                let reach = si + sj + ri + rj + p.passage_m;
                if (ci[0] - cj[0]).powi(2) + (ci[1] - cj[1]).powi(2) > reach * reach {
                    continue;
                }
                let Some(g) = gap(&self.hulls[i], &self.hulls[j]) else { continue };
                if g >= p.passage_m && g - ri - rj < p.passage_m {
                    let each = 0.5 * (g - p.passage_m);
                    self.radius[i] = ri.min(each.max(self.floor[i]));
                    self.radius[j] = rj.min(each.max(self.floor[j]));
                }
            }
        }
        out.stamp = stamp;
        out.obstacles.clear();
        out.resolved.clear();
        for (k, t) in tracks.iter().enumerate().take(n) {
            let mut o = Obstacle {
                id: t.id,
                feature_id: t.id,
                buffer_m: self.radius[k] as f32,
                colour: t.colour().0,
                ..Obstacle::default()
            };
            for v in buffered(&self.hulls[k], self.radius[k]) {
                let _ = o.polygon.push(Point2 { x: v[0], y: v[1] });
            }
            if out.obstacles.push(o).is_err() {
                break;
            }
        }
        for &id in ended {
            if out.resolved.push(id).is_err() {
                break;
            }
        }
    }
}

/// The convex hull of `pts` into `out`, counter-clockwise (Andrew's monotone chain); one or
/// two points are their own hull.
pub fn convex_hull(pts: &[[f64; 2]], out: &mut Vec<[f64; 2]>) {
    out.clear();
    let mut s: Vec<[f64; 2]> = pts.iter().copied().filter(|p| p[0].is_finite() && p[1].is_finite()).collect();
    s.sort_unstable_by(|a, b| a[0].total_cmp(&b[0]).then(a[1].total_cmp(&b[1])));
    s.dedup();
    if s.len() < 3 {
        out.extend_from_slice(&s);
        return;
    }
    let cross = |o: [f64; 2], a: [f64; 2], b: [f64; 2]| (a[0] - o[0]) * (b[1] - o[1]) - (a[1] - o[1]) * (b[0] - o[0]);
    for pass in 0..2 {
        let start = out.len();
        let iter: Box<dyn Iterator<Item = &[f64; 2]>> =
            if pass == 0 { Box::new(s.iter()) } else { Box::new(s.iter().rev()) };
        for &q in iter {
            while out.len() >= start + 2 && cross(out[out.len() - 2], out[out.len() - 1], q) <= 0.0 {
                out.pop();
            }
            out.push(q);
        }
        out.pop();
    }
}

/// The polygon of [`SIDES`] half-planes around `hull` grown by `r`: vertex `k` is where the
/// lines `x . u_k = h_k` and `x . u_{k+1} = h_{k+1}` meet, `u_k` at angle `(k + 1/2) 2 pi / S`.
pub fn buffered(hull: &[[f64; 2]], r: f64) -> Vec<[f64; 2]> {
    if hull.is_empty() {
        return Vec::new();
    }
    let step = std::f64::consts::TAU / SIDES as f64;
    let u: Vec<(f64, f64)> = (0..SIDES).map(|k| ((k as f64 + 0.5) * step).sin_cos()).map(|(s, c)| (c, s)).collect();
    let h: Vec<f64> =
        u.iter().map(|&(c, s)| hull.iter().map(|p| p[0] * c + p[1] * s).fold(f64::MIN, f64::max) + r).collect();
    let det = step.sin();
    (0..SIDES)
        .map(|k| {
            let (j, (c0, s0), (c1, s1)) = ((k + 1) % SIDES, u[k], u[(k + 1) % SIDES]);
            [(h[k] * s1 - s0 * h[j]) / det, (c0 * h[j] - h[k] * c1) / det]
        })
        .collect()
}

/// The centre of a hull's vertices and the largest distance of a vertex from it.
fn bounding_circle(p: &[[f64; 2]]) -> ([f64; 2], f64) {
    let n = p.len().max(1) as f64;
    let c = [p.iter().map(|v| v[0]).sum::<f64>() / n, p.iter().map(|v| v[1]).sum::<f64>() / n];
    let r2 = p.iter().map(|v| (v[0] - c[0]).powi(2) + (v[1] - c[1]).powi(2)).fold(0.0, f64::max);
    (c, r2.sqrt())
}

/// The gap between two convex polygons (or points, or segments); `None` when they overlap or
/// one is empty.
fn gap(a: &[[f64; 2]], b: &[[f64; 2]]) -> Option<f64> {
    if a.is_empty() || b.is_empty() {
        return None;
    }
    let d = point_polygon(a, b).min(point_polygon(b, a));
    (d > 0.0).then_some(d)
}

/// The least distance from a vertex of `p` to the boundary of `q`.
fn point_polygon(p: &[[f64; 2]], q: &[[f64; 2]]) -> f64 {
    let seg = |x: [f64; 2], a: [f64; 2], b: [f64; 2]| {
        let (dx, dy) = (b[0] - a[0], b[1] - a[1]);
        let l2 = dx * dx + dy * dy;
        let t = if l2 > 0.0 { (((x[0] - a[0]) * dx + (x[1] - a[1]) * dy) / l2).clamp(0.0, 1.0) } else { 0.0 };
        let (ex, ey) = (x[0] - a[0] - t * dx, x[1] - a[1] - t * dy);
        (ex * ex + ey * ey).sqrt()
    };
    let mut best = f64::INFINITY;
    for &x in p {
        for k in 0..q.len() {
            best = best.min(seg(x, q[k], q[(k + 1) % q.len()]));
        }
    }
    best
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::track::{Tracker, TrackerParams};
    use robotx_msgs::{Feature, FeatureList};

    fn inside(poly: &[Point2], x: f64, y: f64) -> bool {
        (0..poly.len()).all(|k| {
            let (a, b) = (poly[k], poly[(k + 1) % poly.len()]);
            (b.x - a.x) * (y - a.y) - (b.y - a.y) * (x - a.x) >= -1e-9
        })
    }

    fn feats(stamp_s: f64, at: &[(u32, f64, f64)]) -> FeatureList {
        let mut l = FeatureList { stamp: Stamp::from_secs_f64(stamp_s), ..Default::default() };
        for &(id, x, y) in at {
            let f = Feature { id, position: Point2 { x, y }, extent: [0.65, 0.65, 1.2], ..Default::default() };
            l.features.push(f).unwrap();
        }
        l
    }

    #[test]
    fn a_hull_covers_the_buoy_where_it_drifted_and_a_passage_stays_open() {
        // Two 0.65 m buoys with 4 m of water between their footprints (centres 4.65 m apart),
        // one drifting 0.6 m, and a third far off.
        let mut tr = Tracker::new(TrackerParams { confirmed_expiry_s: 10.0, ..TrackerParams::default() });
        let mut om = ObstacleManager::new(ObstacleParams::default());
        let mut out = ObstacleList::default();
        for k in 0..40 {
            let t = k as f64 * 0.1;
            let drift = 0.3 * (0.5 * t).sin();
            tr.update(&feats(t, &[(1, 0.0, drift), (2, 4.65, 0.0), (3, 30.0, 0.0)]));
            om.update(tr.tracks(), tr.ended(), Stamp::from_secs_f64(t), &mut out);
        }
        let obs = out.obstacles.as_slice();
        assert_eq!(obs.len(), 3);
        assert!(obs.iter().all(|o| o.polygon.len() == SIDES));
        let by = |id: u32| obs.iter().find(|o| o.id == id).unwrap();
        // Every point of the drifting buoy's footprint, wherever it was over the history kept
        // (the last 20 cycles), is inside.
        for d in (20..40).map(|k| 0.3 * (0.05 * k as f64).sin()) {
            for a in 0..16 {
                let th = a as f64 * std::f64::consts::TAU / 16.0;
                assert!(inside(by(1).polygon.as_slice(), 0.325 * th.cos(), d + 0.325 * th.sin()), "{d} {a}");
            }
        }
        // The far one keeps the full buffer; the pair shrinks to leave 3.49 m (the beam and a
        // metre), above its floor (half-size and 0.25 m).
        assert!((by(3).buffer_m - 1.325).abs() < 1e-6, "{:?}", by(3).buffer_m);
        let (b1, b2) = (by(1).buffer_m as f64, by(2).buffer_m as f64);
        assert!(b1 < 1.325 && b2 < 1.325, "{b1} {b2}");
        let right_of_1 = by(1).polygon.iter().map(|p| p.x).fold(f64::MIN, f64::max);
        let left_of_2 = by(2).polygon.iter().map(|p| p.x).fold(f64::MAX, f64::min);
        assert!(left_of_2 - right_of_1 >= 3.49 - 0.05, "passage {}", left_of_2 - right_of_1);
        assert!(b1 >= 0.575 && b2 >= 0.575, "{b1} {b2}");
        // When a track ends its id is resolved.
        tr.update(&feats(20.0, &[(1, 0.0, 0.0), (2, 4.65, 0.0)]));
        om.update(tr.tracks(), tr.ended(), Stamp::from_secs_f64(20.0), &mut out);
        assert_eq!(out.resolved.as_slice(), [3]);
    }

    #[test]
    fn the_buffered_polygon_contains_the_grown_hull() {
        let hull = vec![[0.0, 0.0], [2.0, 0.0], [2.0, 1.0]];
        let poly: Vec<Point2> = buffered(&hull, 0.5).into_iter().map(|v| Point2 { x: v[0], y: v[1] }).collect();
        for p in &hull {
            for a in 0..64 {
                let th = a as f64 * std::f64::consts::TAU / 64.0;
                assert!(inside(&poly, p[0] + 0.5 * th.cos(), p[1] + 0.5 * th.sin()));
            }
        }
        // And not much more: every vertex within 1.5 r of the triangle (an acute corner between
        // two sampled directions is where it reaches furthest).
        let to_hull = |x: f64, y: f64| point_polygon(&[[x, y]], &hull);
        let far = poly.iter().map(|v| to_hull(v.x, v.y)).fold(0.0, f64::max);
        assert!(far <= 0.75, "{far}");
    }
}
