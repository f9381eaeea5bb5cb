//! The obstacle manager (MOOS-IvP's idea, `shared/reference/ivp-helm.md`): each track becomes
//! a polygon the helm keeps clear of.
//!
//! - **Hull**: the convex hull of the track's recent positions (its history), so a drifting
//!   buoy's polygon covers where it has been. It is never built: everything below needs only
//!   its support function `h(u) = max_i p_i . u`, which the points give directly.
//! - **Buffer**: grown by `r` = the object's half-size plus `buffer_m`. The grown shape's
//!   support function is `h(u) + r`, sampled in [`SIDES`] directions; the polygon is the
//!   intersection of the half-planes `x . u_k <= h(u_k) + r`. It contains the exact Minkowski
//!   sum of the hull and the disc (every half-plane does), it is convex and counter-clockwise
//!   by construction, and it always has [`SIDES`] vertices.
//! - **Passages**: where two objects' hulls leave a gap `g` of at least `passage_m` (the boat's
//!   beam and a margin) but their full buffers would close it, both buffers shrink to
//!   `(g - passage_m) / 2`, never under the object's half-size plus `min_buffer_m`: the helm
//!   can still go through, and the footprint stays inside. The gap is exact (GJK, [`gap`]);
//!   only pairs whose bounding circles come within reach are tried, found by a sweep along x.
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

/// One track's shape this cycle.
#[derive(Clone, Copy, Debug, Default)]
struct Shape {
    /// Support values `h(u_k)` of its positions.
    support: [f64; SIDES],
    /// Mean position and the largest distance of a position from it.
    centre: [f64; 2],
    spread: f64,
    /// The full buffer and its floor, m.
    full: f64,
    floor: f64,
}

/// The manager's buffers (kept between cycles: an update allocates nothing once they have
/// grown to the number of tracks).
#[derive(Clone, Debug)]
pub struct ObstacleManager {
    params: ObstacleParams,
    /// The sampled directions `u_k`, at angle `(k + 1/2) 2 pi / S`.
    dirs: [[f64; 2]; SIDES],
    shapes: Vec<Shape>,
    radius: Vec<f64>,
    /// Track indices by the x of their centres.
    by_x: Vec<(f64, usize)>,
}

impl Default for ObstacleManager {
    fn default() -> Self {
        Self::new(ObstacleParams::default())
    }
}

impl ObstacleManager {
    /// A manager with `params`.
    pub fn new(params: ObstacleParams) -> Self {
        Self { params, dirs: directions(), shapes: Vec::new(), radius: Vec::new(), by_x: Vec::new() }
    }

    /// The obstacles of `tracks` into `out` (its `resolved` from `ended`), stamped `stamp`.
    pub fn update(&mut self, tracks: &[Track], ended: &[u32], stamp: Stamp, out: &mut ObstacleList) {
        let p = self.params;
        let n = tracks.len().min(robotx_msgs::MAX_OBSTACLES);
        let tracks = &tracks[..n];
        let widest_half = self.prepare(tracks);
        self.radius.clear();
        self.radius.extend(self.shapes.iter().map(|s| s.full));
        let (shapes, radius) = (&self.shapes, &mut self.radius);
        for_each_gap_query(&mut self.by_x, shapes, &p, widest_half, |i, j, v0| {
            let (a, b) = (&shapes[i], &shapes[j]);
            let Some(g) = gap_from(tracks[i].history(), tracks[j].history(), v0) else { return };
            if g >= p.passage_m && g - a.full - b.full < p.passage_m {
                let each = 0.5 * (g - p.passage_m);
                radius[i] = radius[i].min(each.max(a.floor));
                radius[j] = radius[j].min(each.max(b.floor));
            }
        });
        out.stamp = stamp;
        out.obstacles.clear();
        out.resolved.clear();
        for (k, t) in tracks.iter().enumerate() {
            let mut o = Obstacle {
                id: t.id,
                feature_id: t.id,
                buffer_m: self.radius[k] as f32,
                colour: t.colour().0,
                ..Obstacle::default()
            };
            polygon(&self.shapes[k].support, self.radius[k], &self.dirs, |v| {
                let _ = o.polygon.push(Point2 { x: v[0], y: v[1] });
            });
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

    /// The gap queries [`Self::update`] would make on `tracks`: per pair `(i, j, v0)`, GJK on
    /// their histories started along `v0` ([`gap_from`]). For benchmarks and tests.
    pub fn gap_queries(&mut self, tracks: &[Track]) -> Vec<(usize, usize, [f64; 2])> {
        let tracks = &tracks[..tracks.len().min(robotx_msgs::MAX_OBSTACLES)];
        let widest_half = self.prepare(tracks);
        let mut out = Vec::new();
        for_each_gap_query(&mut self.by_x, &self.shapes, &self.params, widest_half, |i, j, v0| out.push((i, j, v0)));
        out
    }

    /// The shapes of `tracks` into `shapes` and `by_x` (unsorted); returns the largest spread
    /// plus the largest full buffer.
    fn prepare(&mut self, tracks: &[Track]) -> f64 {
        let p = self.params;
        self.shapes.clear();
        self.by_x.clear();
        let (mut max_spread, mut max_full) = (0.0f64, 0.0f64);
        for (i, t) in tracks.iter().enumerate() {
            let half = if t.size > 0.0 { 0.5 * t.size } else { p.default_half_m };
            let mut s = Shape { full: half + p.buffer_m, floor: half + p.min_buffer_m, ..Shape::default() };
            shape_of(t.history(), &self.dirs, &mut s);
            max_spread = max_spread.max(s.spread);
            max_full = max_full.max(s.full);
            self.by_x.push((s.centre[0], i));
            self.shapes.push(s);
        }
        max_spread + max_full
    }
}

/// Calls `f(i, j, v0)` for each pair of `shapes` whose gap decides a passage: a sweep along x
/// (`by_x`, sorted here), then the bounding circles, then the sampled directions' lower bound.
/// `widest_half` bounds every shape's spread plus full buffer.
fn for_each_gap_query(
    by_x: &mut [(f64, usize)],
    shapes: &[Shape],
    p: &ObstacleParams,
    widest_half: f64,
    mut f: impl FnMut(usize, usize, [f64; 2]),
) {
    // A pair matters when its full buffers could close a gap of `passage_m`, so its bounding
    // circles come within `reach`; the sweep along x finds those pairs.
    by_x.sort_unstable_by(|a, b| a.0.total_cmp(&b.0));
    let widest = 2.0 * widest_half + p.passage_m;
    for (k, &(xi, i)) in by_x.iter().enumerate() {
        for &(xj, j) in by_x[k + 1..].iter().take_while(|e| e.0 - xi <= widest) {
            let (a, b) = (&shapes[i], &shapes[j]);
            let reach = a.spread + b.spread + a.full + b.full + p.passage_m;
            let dy = a.centre[1] - b.centre[1];
            if (xj - xi).powi(2) + dy * dy > reach * reach {
                continue;
            }
            // Along each sampled direction the hulls are at least this far apart.
            let lower =
                (0..SIDES).map(|k| -(a.support[k] + b.support[(k + SIDES / 2) % SIDES])).fold(f64::MIN, f64::max);
            if lower - a.full - b.full >= p.passage_m {
                continue;
            }
            f(i, j, [a.centre[0] - b.centre[0], a.centre[1] - b.centre[1]]);
        }
    }
}

/// The unit vectors at angles `(k + 1/2) 2 pi / SIDES`.
pub fn directions() -> [[f64; 2]; SIDES] {
    let step = std::f64::consts::TAU / SIDES as f64;
    std::array::from_fn(|k| {
        let (s, c) = ((k as f64 + 0.5) * step).sin_cos();
        [c, s]
    })
}

/// The support values, centre and spread of `pts` into `s`; non-finite points count for
/// nothing (a comparison with NaN is false). With no finite point the support is `-inf` and
/// the polygon empty.
fn shape_of(pts: &[[f64; 2]], dirs: &[[f64; 2]; SIDES], s: &mut Shape) {
    // Directions as two arrays, and `max` written as a comparison: the loop over the 16
    // directions is then two vector lanes' worth of multiply-adds and maxima.
    let (ux, uy): ([f64; SIDES], [f64; SIDES]) = (dirs.map(|u| u[0]), dirs.map(|u| u[1]));
    let mut h = [f64::NEG_INFINITY; SIDES];
    let (mut c, mut n) = ([0.0; 2], 0usize);
    for q in pts {
        for k in 0..SIDES {
            let v = q[0] * ux[k] + q[1] * uy[k];
            h[k] = if v > h[k] { v } else { h[k] };
        }
        if q[0].is_finite() && q[1].is_finite() {
            c = [c[0] + q[0], c[1] + q[1]];
            n += 1;
        }
    }
    s.support = h;
    let n = n.max(1) as f64;
    s.centre = [c[0] / n, c[1] / n];
    let far2 = pts
        .iter()
        .map(|q| (q[0] - s.centre[0]).powi(2) + (q[1] - s.centre[1]).powi(2))
        .fold(0.0, |m: f64, d| if d > m { d } else { m });
    s.spread = far2.sqrt();
}

/// The vertices of the polygon `x . u_k <= h_k + r`, counter-clockwise, to `emit`: vertex `k`
/// is where the lines `k` and `k + 1` meet, solved by Cramer's rule (`det = sin(2 pi / S)`).
fn polygon(support: &[f64; SIDES], r: f64, dirs: &[[f64; 2]; SIDES], mut emit: impl FnMut([f64; 2])) {
    if !support[0].is_finite() {
        return;
    }
    let det = (std::f64::consts::TAU / SIDES as f64).sin();
    for k in 0..SIDES {
        let j = (k + 1) % SIDES;
        let ([c0, s0], [c1, s1], h0, h1) = (dirs[k], dirs[j], support[k] + r, support[j] + r);
        emit([(h0 * s1 - s0 * h1) / det, (c0 * h1 - h0 * c1) / det]);
    }
}

/// The support values `h(u_k) = max_i p_i . u_k` of `pts` along [`directions`] (`-inf` with no
/// finite point), as the manager computes them.
pub fn support_values(pts: &[[f64; 2]]) -> [f64; SIDES] {
    let mut s = Shape::default();
    shape_of(pts, &directions(), &mut s);
    s.support
}

/// The polygon of [`SIDES`] half-planes around the points `pts` grown by `r` (what
/// [`ObstacleManager`] publishes for one track).
pub fn buffered(pts: &[[f64; 2]], r: f64) -> Vec<[f64; 2]> {
    let dirs = directions();
    let mut s = Shape::default();
    shape_of(pts, &dirs, &mut s);
    let mut out = Vec::with_capacity(SIDES);
    polygon(&s.support, r, &dirs, |v| out.push(v));
    out
}

/// The distance between the convex hulls of `a` and `b`, by GJK (Gilbert, Johnson and Keerthi,
/// 1988) on their difference `D = A - B`: the gap is `|v|` for the point `v` of `D` nearest the
/// origin. Each step adds the support point of `D` towards the origin, `w = s_A(-v) - s_B(v)`,
/// to the simplex and keeps its face nearest the origin; it stops when `w` comes no closer
/// than the bound `|v| - v . w / |v| <= 1e-10 m`. `None` when the hulls touch or overlap, or
/// either has no finite point.
pub fn gap(a: &[[f64; 2]], b: &[[f64; 2]]) -> Option<f64> {
    gap_from(a, b, [1.0, 0.0])
}

/// [`gap`], starting from the support point of `A - B` along `-v0` (the line between the two
/// objects' centres is where the nearest points usually are: one or two steps then suffice).
pub fn gap_from(a: &[[f64; 2]], b: &[[f64; 2]], v0: [f64; 2]) -> Option<f64> {
    let sub = |p: [f64; 2], q: [f64; 2]| [p[0] - q[0], p[1] - q[1]];
    let w_of = |v: [f64; 2]| Some(sub(support(a, [-v[0], -v[1]])?, support(b, v)?));
    let mut s = [w_of(v0)?; 3];
    let mut m = 1;
    let mut v = s[0];
    for _ in 0..64 {
        let vv = dot(v, v);
        if vv <= 1e-24 {
            return None;
        }
        let w = w_of(v)?;
        if vv - dot(v, w) <= 1e-10 * vv.sqrt() {
            return Some(vv.sqrt()).filter(|g| g.is_finite());
        }
        s[m] = w;
        m += 1;
        (v, m) = if m == 2 { nearest_on_segment(&mut s, 0, 1) } else { nearest_on_triangle(&mut s)? };
    }
    Some(dot(v, v).sqrt()).filter(|g| g.is_finite())
}

fn dot(p: [f64; 2], q: [f64; 2]) -> f64 {
    p[0] * q[0] + p[1] * q[1]
}

/// The point of `pts` furthest along `d`; a point with a NaN never is (the comparison is
/// false). Written without branches: the argmax of 20 points is a few selects each.
fn support(pts: &[[f64; 2]], d: [f64; 2]) -> Option<[f64; 2]> {
    let (mut best, mut at) = (f64::NEG_INFINITY, usize::MAX);
    for (i, p) in pts.iter().enumerate() {
        let h = dot(*p, d);
        let better = h > best;
        best = if better { h } else { best };
        at = if better { i } else { at };
    }
    pts.get(at).copied()
}

/// The point of the segment `s[i] s[j]` nearest the origin; the simplex becomes the segment, or
/// the one end that is nearest, at the front of `s`. Returns the point and the simplex's size.
fn nearest_on_segment(s: &mut [[f64; 2]; 3], i: usize, j: usize) -> ([f64; 2], usize) {
    let (p, q) = (s[i], s[j]);
    let d = [q[0] - p[0], q[1] - p[1]];
    let l2 = dot(d, d);
    let t = if l2 > 0.0 { (-dot(p, d) / l2).clamp(0.0, 1.0) } else { 0.0 };
    if t <= 0.0 {
        s[0] = p;
        (p, 1)
    } else if t >= 1.0 {
        s[0] = q;
        (q, 1)
    } else {
        s[0] = p;
        s[1] = q;
        ([p[0] + t * d[0], p[1] + t * d[1]], 2)
    }
}

/// The face of the triangle `s` nearest the origin, or `None` when the origin is inside it.
fn nearest_on_triangle(s: &mut [[f64; 2]; 3]) -> Option<([f64; 2], usize)> {
    let cross = |o: [f64; 2], p: [f64; 2], q: [f64; 2]| (p[0] - o[0]) * (q[1] - o[1]) - (p[1] - o[1]) * (q[0] - o[0]);
    let area = cross(s[0], s[1], s[2]);
    let o = [0.0, 0.0];
    let sides = [cross(s[0], s[1], o), cross(s[1], s[2], o), cross(s[2], s[0], o)];
    if area.abs() > 1e-18 && sides.iter().all(|&c| c * area >= 0.0) {
        return None;
    }
    let mut best = (f64::INFINITY, 0, 0);
    for (i, j) in [(0, 1), (1, 2), (2, 0)] {
        let mut t = *s;
        let (v, _) = nearest_on_segment(&mut t, i, j);
        if dot(v, v) < best.0 {
            best = (dot(v, v), i, j);
        }
    }
    Some(nearest_on_segment(s, best.1, best.2))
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

    /// The distance from `x` to the segment `a b`.
    fn point_segment(x: [f64; 2], a: [f64; 2], b: [f64; 2]) -> f64 {
        let (dx, dy) = (b[0] - a[0], b[1] - a[1]);
        let l2 = dx * dx + dy * dy;
        let t = if l2 > 0.0 { (((x[0] - a[0]) * dx + (x[1] - a[1]) * dy) / l2).clamp(0.0, 1.0) } else { 0.0 };
        (x[0] - a[0] - t * dx).hypot(x[1] - a[1] - t * dy)
    }

    /// The distance between the hulls of two disjoint point sets by brute force: the nearest
    /// points lie on hull edges, which are among the chords between any two points, and every
    /// chord lies inside its hull.
    fn brute_gap(a: &[[f64; 2]], b: &[[f64; 2]]) -> f64 {
        let one_way = |p: &[[f64; 2]], q: &[[f64; 2]]| {
            let mut best = f64::INFINITY;
            for &x in p {
                for &u in q {
                    for &w in q {
                        best = best.min(point_segment(x, u, w));
                    }
                }
            }
            best
        };
        one_way(a, b).min(one_way(b, a))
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
        // The triangle's corners and points inside it (which must change nothing).
        let pts = vec![[0.0, 0.0], [2.0, 0.0], [2.0, 1.0], [1.5, 0.5], [1.0, 0.2]];
        let poly: Vec<Point2> = buffered(&pts, 0.5).into_iter().map(|v| Point2 { x: v[0], y: v[1] }).collect();
        assert_eq!(poly.len(), SIDES);
        for p in &pts {
            for a in 0..64 {
                let th = a as f64 * std::f64::consts::TAU / 64.0;
                assert!(inside(&poly, p[0] + 0.5 * th.cos(), p[1] + 0.5 * th.sin()));
            }
        }
        // And not much more: every vertex within 1.5 r of the triangle (an acute corner between
        // two sampled directions is where it reaches furthest).
        let tri = [[0.0, 0.0], [2.0, 0.0], [2.0, 1.0]];
        let far = poly.iter().map(|v| brute_gap(&[[v.x, v.y]], &tri)).fold(0.0, f64::max);
        assert!(far <= 0.75, "{far}");
        assert!(buffered(&[], 0.5).is_empty());
    }

    #[test]
    fn gjk_gives_the_exact_gap_between_hulls() {
        let mut seed = 11u64;
        let mut uniform = || {
            seed = seed.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
            (seed >> 11) as f64 / (1u64 << 53) as f64
        };
        let mut cloud = |n: usize, cx: f64, cy: f64, r: f64| -> Vec<[f64; 2]> {
            (0..n).map(|_| [cx + r * (2.0 * uniform() - 1.0), cy + r * (2.0 * uniform() - 1.0)]).collect()
        };
        for k in 0..500 {
            // Clouds of 1 to 20 points, 0 to 1 m across, 2.5 to 8 m apart in any direction:
            // disjoint, so the brute force is exact.
            let th = k as f64 * 0.37;
            let d = 2.5 + 5.5 * (k % 11) as f64 / 10.0;
            let a = cloud(1 + k % 20, 0.0, 0.0, 0.5 * (k % 3) as f64);
            let b = cloud(1 + (k * 7) % 20, d * th.cos(), d * th.sin(), 0.5 * (k % 5) as f64 / 4.0);
            let want = brute_gap(&a, &b);
            let got = if k % 2 == 0 { gap(&a, &b) } else { gap_from(&a, &b, [-th.cos(), -th.sin()]) }.unwrap();
            assert!((got - want).abs() < 1e-8, "{k}: {got} against {want}");
        }
        // Overlap, touching, containment, and nothing at all.
        let square = [[0.0, 0.0], [2.0, 0.0], [2.0, 2.0], [0.0, 2.0]];
        assert_eq!(gap(&square, &[[1.0, 1.0]]), None);
        assert_eq!(gap(&square, &[[1.0, 1.0], [5.0, 1.0]]), None);
        assert_eq!(gap(&square, &[[2.0, 0.5], [3.0, 0.5]]), None);
        assert_eq!(gap(&square, &[]), None);
        assert_eq!(gap(&[[f64::NAN, 0.0]], &square), None);
        assert!((gap(&square, &[[3.0, 5.0], [5.0, 3.0]]).unwrap() - 8.0f64.sqrt()).abs() < 1e-9);
    }
}
