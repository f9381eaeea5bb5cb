//! A route through the obstacles for the waypoint behaviors.
//!
//! The IvP functions see one straight ray per course: in a field of buoys 8 m apart (the 2014
//! course's) every ray meets something, the best one changes as the boat moves, and the boat
//! wanders at the field's edge. So when the straight line from the boat to its waypoint is
//! blocked, a route is searched: A* on a grid of `cell_m` squares over the obstacles' buffered
//! polygons grown by the path's half-width (8-connected, octile heuristic), and the waypoint
//! behavior steers at the furthest point of it, within `lead_m`, that the boat can see in a
//! straight line. The avoidance behaviors still veto and weigh every course: the route only
//! moves the point the waypoint's function peaks at.
//!
//! **Tight gaps** (off unless `tight_clearance_m` is set). A random field puts buoys 5 m
//! apart, which `clearance_m` closes. Cells are blocked only within `tight_clearance_m` of a
//! polygon; between that and `clearance_m` a step
//! costs `1 + SOFT_COST (clearance - d) / (clearance - tight)` times its length, `d` the cell's
//! distance to the nearest polygon. So a gap is taken when going round costs more, and then
//! by its middle. When the route within twice the lead comes nearer than `clearance_m`,
//! [`Router::tight`] says so, and the helm narrows and slows the avoidance to match. Such a
//! route stands only when the way round at the whole clearance is longer than
//! `DETOUR_RATIO` times it plus `DETOUR_M`: past a lone buoy the soft band's price alone
//! would cut a corner.
//!
//! Buffers are sized on the first search and reused: a search allocates nothing once the
//! window has been searched once.

use super::avoid::AvoidObstacle;
use robotx_msgs::point_segment_distance;
use std::cmp::Reverse;
use std::collections::BinaryHeap;

/// Parameters.
#[derive(Clone, Copy, Debug, PartialEq, serde::Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct RouteParams {
    /// Grid cell, m.
    pub cell_m: f64,
    /// Largest distance planned ahead (a farther waypoint is approached by its direction), m.
    pub horizon_m: f64,
    /// Margin of the search window around the boat and the target, m.
    pub margin_m: f64,
    /// Steer at most this far along the route, m.
    pub lead_m: f64,
    /// The route keeps this far from every buffered polygon: the half beam and room for the
    /// bow and stern to swing in a turn, m.
    pub clearance_m: f64,
    /// A route may come this near a buffered polygon, at a cost (see the module's doc; 0 or
    /// `clearance_m`: never nearer than `clearance_m`), m. Random fields put buoys 5 m apart;
    /// with the obstacle manager's metre of buffer, 0.8 m from the polygons leaves the hull
    /// 0.55 m from a buoy, and a 5 m gap between 0.34 m buoys open by 0.7 m. (The simulator
    /// validates a course's way through for the hull and half a metre: where only that is
    /// open, the route still goes round.)
    pub tight_clearance_m: f64,
}

impl Default for RouteParams {
    /// Half-metre cells, 60 m ahead, 15 m around, 10 m of lead, 2 m clear (the half beam and
    /// three quarters of a metre); no way through a gap that closes (the tight tier is off:
    /// 0.8 m turns it on).
    fn default() -> Self {
        Self { cell_m: 0.5, horizon_m: 60.0, margin_m: 15.0, lead_m: 10.0, clearance_m: 2.0, tight_clearance_m: 0.0 }
    }
}

/// The planner and its buffers.
#[derive(Clone, Debug, Default)]
pub struct Router {
    /// Parameters.
    pub params: RouteParams,
    origin: [f64; 2],
    w: usize,
    h: usize,
    /// Per cell, the distance to the nearest polygon within reach (infinite beyond), m.
    near: Vec<f32>,
    /// The clearance of this search: cells nearer than this are blocked, m.
    grow: f32,
    /// Cells nearer than this (above `grow`) cost more to cross, m: a tight route keeps to the
    /// middle of a gap instead of hugging one side of it.
    soft: f32,
    g: Vec<f32>,
    from: Vec<u32>,
    open: BinaryHeap<Reverse<(u32, u32)>>,
    path: Vec<u32>,
    /// Whether the last route comes into the soft band ahead (see [`Router::tight`]).
    tight: bool,
}

/// Route cells this near the boat are where it is, not where it is going, m.
const OWN_M: f64 = 1.5;

/// The route is tight when it comes into the soft band within this many leads of the boat.
const TIGHT_AHEAD: f64 = 2.0;

/// A route that keeps the whole clearance is taken over a tight one unless it is longer than
/// this many times the tight one's length, plus [`DETOUR_M`].
const DETOUR_RATIO: f64 = 1.25;

/// See [`DETOUR_RATIO`], m.
const DETOUR_M: f64 = 5.0;

/// The extra cost of a step at the blocked edge of the soft band (see [`Router::cost`]).
const SOFT_COST: f32 = 4.0;

/// A target inside the clearance is moved at most this far to a cell the route may end in, m.
const FREE_REACH_M: f64 = 4.0;

/// The largest window, cells a side.
const MAX_SIDE: usize = 400;

impl Router {
    /// A router with `params`.
    pub fn new(params: RouteParams) -> Self {
        Self { params, ..Self::default() }
    }

    fn cell(&self, p: [f64; 2]) -> Option<(usize, usize)> {
        let c = self.params.cell_m;
        let (x, y) = ((p[0] - self.origin[0]) / c, (p[1] - self.origin[1]) / c);
        (x >= 0.0 && y >= 0.0 && (x as usize) < self.w && (y as usize) < self.h).then_some((x as usize, y as usize))
    }

    fn centre(&self, k: u32) -> [f64; 2] {
        let c = self.params.cell_m;
        let (x, y) = (k as usize % self.w, k as usize / self.w);
        [self.origin[0] + (x as f64 + 0.5) * c, self.origin[1] + (y as f64 + 0.5) * c]
    }

    /// Whether the straight segment `a b` stays at least `level` from every polygon (sampled
    /// at half a cell).
    fn clear_by(&self, a: [f64; 2], b: [f64; 2], level: f32) -> bool {
        let n = ((b[0] - a[0]).hypot(b[1] - a[1]) / (0.5 * self.params.cell_m)).ceil().max(1.0) as usize;
        (0..=n).all(|k| {
            let t = k as f64 / n as f64;
            let p = [a[0] + t * (b[0] - a[0]), a[1] + t * (b[1] - a[1])];
            self.cell(p).is_none_or(|(x, y)| self.near[y * self.w + x] >= level)
        })
    }

    /// The cost of entering cell `k`, per unit step: 1, rising to `1 + SOFT_COST` at the
    /// blocked edge of the soft band.
    fn cost(&self, k: usize) -> f32 {
        let d = self.near[k];
        if d >= self.soft { 1.0 } else { 1.0 + SOFT_COST * (self.soft - d) / (self.soft - self.grow).max(1e-3) }
    }

    /// The point to steer at from `from` towards `to`, keeping `grow` from every obstacle's
    /// polygon (or, with the tight tier, `tight_clearance_m` at a cost: [`Router::tight`] says
    /// when the route ahead does), or `None` when the straight line is clear or no route exists
    /// (the waypoint's own point then stands).
    pub fn steer<'a>(
        &mut self,
        from: [f64; 2],
        to: [f64; 2],
        obstacles: impl Iterator<Item = &'a AvoidObstacle> + Clone,
        grow: f64,
    ) -> Option<[f64; 2]> {
        self.tight = false;
        let tight = self.params.tight_clearance_m;
        if !(tight > 0.0 && tight < grow) {
            return self.search_route(from, to, obstacles, grow, grow);
        }
        let through = self.search_route(from, to, obstacles.clone(), tight, grow);
        if !self.tight {
            return through;
        }
        // A tight route is for a gap the way round costs much more than: past one buoy, the
        // soft band's price may still cut a corner that a few metres more would keep clear.
        // The grid is the same: blocking the soft band too is the search at the whole clearance.
        let (length, tight_grow) = (self.length(), self.grow);
        let (Some(&s), Some(&t)) = (self.path.last(), self.path.first()) else { return through };
        self.grow = self.soft;
        let round = self.walk(from, s, t);
        if round.is_some() && self.length() <= DETOUR_RATIO * length + DETOUR_M {
            return round;
        }
        (self.grow, self.tight) = (tight_grow, true);
        through
    }

    /// The length of the last search's route, m.
    fn length(&self) -> f64 {
        self.path
            .windows(2)
            .map(|w| (self.centre(w[0]), self.centre(w[1])))
            .map(|(a, b)| (a[0] - b[0]).hypot(a[1] - b[1]))
            .sum()
    }

    /// Whether the route of the last [`Router::steer`] comes nearer than its clearance to a
    /// polygon within twice the lead (the boat's own cell and those round it aside): the part
    /// the boat is about to steer along is a tight one.
    pub fn tight(&self) -> bool {
        self.tight
    }

    /// The steering point of a route that keeps `grow` from every polygon and pays to come
    /// nearer than `soft`.
    fn search_route<'a>(
        &mut self,
        from: [f64; 2],
        to: [f64; 2],
        obstacles: impl Iterator<Item = &'a AvoidObstacle> + Clone,
        grow: f64,
        soft: f64,
    ) -> Option<[f64; 2]> {
        let p = self.params;
        let (dx, dy) = (to[0] - from[0], to[1] - from[1]);
        let d = dx.hypot(dy);
        if !(d.is_finite() && from[0].is_finite() && from[1].is_finite()) || d < p.cell_m {
            return None;
        }
        let target =
            if d > p.horizon_m { [from[0] + dx * p.horizon_m / d, from[1] + dy * p.horizon_m / d] } else { to };
        // Most ticks the line is clear of every obstacle's circle: no grid at all.
        let in_the_way = |o: &AvoidObstacle| {
            let (c, r) = o.bounds();
            point_segment_distance(c, from, target) < r + soft.max(grow)
        };
        if !obstacles.clone().any(in_the_way) {
            return None;
        }
        // The window: boat and target, with the margin, at most MAX_SIDE cells a side.
        let side = |a: f64, b: f64| {
            let lo = a.min(b) - p.margin_m;
            let n = (((a.max(b) + p.margin_m - lo) / p.cell_m).ceil() as usize).clamp(1, MAX_SIDE);
            (lo, n)
        };
        let ((x0, w), (y0, h)) = (side(from[0], target[0]), side(from[1], target[1]));
        (self.origin, self.w, self.h) = ([x0, y0], w, h);
        (self.grow, self.soft) = (grow as f32, soft.max(grow) as f32);
        self.near.clear();
        self.near.resize(w * h, f32::INFINITY);
        let soft = soft.max(grow);
        for o in obstacles {
            let (c, r) = o.bounds();
            let reach = r + soft + p.cell_m;
            let (Some((ax, ay)), Some((bx, by))) =
                (self.cell_clamped([c[0] - reach, c[1] - reach]), self.cell_clamped([c[0] + reach, c[1] + reach]))
            else {
                continue;
            };
            for y in ay..=by {
                for x in ax..=bx {
                    let k = y * w + x;
                    let q = self.centre(k as u32);
                    let (ex, ey) = (q[0] - c[0], q[1] - c[1]);
                    if self.near[k] >= self.grow && ex * ex + ey * ey < (r + soft) * (r + soft) {
                        self.near[k] = self.near[k].min(o.signed_distance(q) as f32);
                    }
                }
            }
        }
        if self.clear_by(from, target, self.soft) {
            return None;
        }
        let (Some(s), Some(t)) = (self.cell(from), self.cell(target)) else { return None };
        let (s, t) = ((s.1 * w + s.0) as u32, (t.1 * w + t.0) as u32);
        let t = self.free_near(t);
        self.walk(from, s, t)
    }

    /// `t`, or where it lies within the clearance of a polygon (a waypoint laid beside a buoy)
    /// the nearest cell the route may end in, within [`FREE_REACH_M`]: with the target cell
    /// walled in, no route would exist and the boat would circle the point it cannot reach.
    /// The waypoint is then captured by its line or its radius as the boat goes by.
    fn free_near(&self, t: u32) -> u32 {
        if self.near[t as usize] >= self.grow {
            return t;
        }
        let (w, h) = (self.w as i64, self.h as i64);
        let (tx, ty) = (t as i64 % w, t as i64 / w);
        let reach = (FREE_REACH_M / self.params.cell_m).ceil() as i64;
        let mut best: Option<(i64, u32)> = None;
        for y in (ty - reach).max(0)..=(ty + reach).min(h - 1) {
            for x in (tx - reach).max(0)..=(tx + reach).min(w - 1) {
                let d2 = (x - tx) * (x - tx) + (y - ty) * (y - ty);
                let k = (y * w + x) as u32;
                if d2 <= reach * reach && self.near[k as usize] >= self.grow && best.is_none_or(|(b, _)| d2 < b) {
                    best = Some((d2, k));
                }
            }
        }
        best.map_or(t, |(_, k)| k)
    }

    /// A* on the grid built from cell `s` (at `from`) to `t`, then the steering point along
    /// the route and whether it is tight.
    fn walk(&mut self, from: [f64; 2], s: u32, t: u32) -> Option<[f64; 2]> {
        let p = self.params;
        self.tight = false;
        if !self.search(s, t) {
            return None;
        }
        // The furthest route point within the lead that the boat sees in a straight line, no
        // nearer the polygons than the route itself comes on the way there: a route through a
        // gap is not cut short towards a buoy. Where the boat is now does not count: it may be
        // beside a buoy already.
        let mut best = None;
        let mut level = self.soft;
        for &k in self.path.iter().rev() {
            let q = self.centre(k);
            let r = (q[0] - from[0]).hypot(q[1] - from[1]);
            if r > p.lead_m {
                break;
            }
            if r > OWN_M {
                level = level.min(self.near[k as usize]);
            }
            let by = if level >= self.soft { self.soft } else { (level - 0.5 * p.cell_m as f32).max(self.grow) };
            if self.clear_by(from, q, by) {
                best = Some(q);
            }
        }
        // Tight when the route comes into the soft band within TIGHT_AHEAD leads: the
        // avoidance vetoes a corridor from about 12 m at cruise (8 s at 1 m/s, the bow, the
        // polygon), before the gap is within the lead.
        self.tight = self
            .path
            .iter()
            .rev()
            .map(|&k| (self.near[k as usize], self.centre(k)))
            .map(|(d, q)| (d, (q[0] - from[0]).hypot(q[1] - from[1])))
            .take_while(|&(_, r)| r <= TIGHT_AHEAD * p.lead_m)
            .any(|(d, r)| r > OWN_M && d < self.soft);
        best.or_else(|| self.path.iter().rev().nth(1).map(|&k| self.centre(k)))
    }

    /// The cell of `p`, clamped into the window (`None` only for a point not finite): an
    /// obstacle whose box runs past the window's edge still blocks the cells inside it.
    fn cell_clamped(&self, p: [f64; 2]) -> Option<(usize, usize)> {
        let c = self.params.cell_m;
        let (x, y) = ((p[0] - self.origin[0]) / c, (p[1] - self.origin[1]) / c);
        if !(x.is_finite() && y.is_finite()) {
            return None;
        }
        Some(((x.max(0.0) as usize).min(self.w - 1), (y.max(0.0) as usize).min(self.h - 1)))
    }

    /// A* from `s` to `t`; the path (target first) in `self.path`. The start may be blocked
    /// (the boat inside a buffer): it is left, never entered.
    fn search(&mut self, s: u32, t: u32) -> bool {
        let (w, n) = (self.w as i64, self.w * self.h);
        self.g.clear();
        self.g.resize(n, f32::INFINITY);
        self.from.clear();
        self.from.resize(n, u32::MAX);
        self.open.clear();
        self.path.clear();
        let (tx, ty) = ((t as i64 % w) as f32, (t as i64 / w) as f32);
        let hcost = |k: u32| {
            let (dx, dy) = (((k as i64 % w) as f32 - tx).abs(), ((k as i64 / w) as f32 - ty).abs());
            dx.max(dy) + (std::f32::consts::SQRT_2 - 1.0) * dx.min(dy)
        };
        self.g[s as usize] = 0.0;
        self.open.push(Reverse((hcost(s).to_bits(), s)));
        let steps: [(i64, i64, f32); 8] = [
            (1, 0, 1.0),
            (-1, 0, 1.0),
            (0, 1, 1.0),
            (0, -1, 1.0),
            (1, 1, std::f32::consts::SQRT_2),
            (1, -1, std::f32::consts::SQRT_2),
            (-1, 1, std::f32::consts::SQRT_2),
            (-1, -1, std::f32::consts::SQRT_2),
        ];
        while let Some(Reverse((f, k))) = self.open.pop() {
            if k == t {
                let mut c = t;
                while c != u32::MAX {
                    self.path.push(c);
                    c = if c == s { u32::MAX } else { self.from[c as usize] };
                }
                return true;
            }
            let gk = self.g[k as usize];
            if f32::from_bits(f) > gk + hcost(k) + 1e-3 {
                continue;
            }
            let (x, y) = (k as i64 % w, k as i64 / w);
            for &(dx, dy, c) in &steps {
                let (nx, ny) = (x + dx, y + dy);
                if nx < 0 || ny < 0 || nx >= w || ny >= self.h as i64 {
                    continue;
                }
                let j = (ny * w + nx) as usize;
                if self.near[j] < self.grow && j != t as usize {
                    continue;
                }
                let g = gk + c * self.cost(j);
                if g < self.g[j] {
                    self.g[j] = g;
                    self.from[j] = k;
                    self.open.push(Reverse(((g + hcost(j as u32)).to_bits(), j as u32)));
                }
            }
        }
        false
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// An obstacle per centre: a 16-gon of radius `r`.
    fn rings(centres: &[[f64; 2]], r: f64) -> Vec<AvoidObstacle> {
        centres
            .iter()
            .enumerate()
            .map(|(i, c)| {
                let mut o = robotx_msgs::Obstacle { id: i as u32 + 1, ..Default::default() };
                for k in 0..16 {
                    let t = (k as f64 + 0.5) * std::f64::consts::TAU / 16.0;
                    o.polygon.push(robotx_msgs::Point2 { x: c[0] + r * t.cos(), y: c[1] + r * t.sin() }).unwrap();
                }
                AvoidObstacle::new(&o, robotx_msgs::Stamp::ZERO)
            })
            .collect()
    }

    #[test]
    fn a_wall_with_a_gap_is_gone_through_and_a_clear_line_needs_no_route() {
        // A wall of buoys' 1.3 m polygons at x = 20, 4 m apart, with the one at y = 0 missing:
        // an 8 m gap, 2.8 m wide once the 1.3 m half-width is kept from both sides.
        let discs: Vec<[f64; 2]> = (-5..=5).filter(|&k| k != 0).map(|k| [20.0, 4.0 * k as f64]).collect();
        let obstacles = rings(&discs, 1.3);
        let mut r = Router::new(RouteParams::default());
        // From (0, 10) to (40, 10): the wall is in the way; the route heads down to the gap.
        let s = r.steer([0.0, 10.0], [40.0, 10.0], obstacles.iter(), 1.3).unwrap();
        assert!(s[1] < 10.0, "heads for the gap: {s:?}");
        // Following the steering points a metre at a time gets through, clear of the wall.
        let mut p = [0.0, 10.0];
        for _ in 0..60 {
            match r.steer(p, [40.0, 10.0], obstacles.iter(), 1.3) {
                Some(q) => {
                    let d = (q[0] - p[0]).hypot(q[1] - p[1]);
                    p = [p[0] + (q[0] - p[0]) / d, p[1] + (q[1] - p[1]) / d];
                }
                None => break,
            }
            assert!(discs.iter().all(|c| (p[0] - c[0]).hypot(p[1] - c[1]) >= 2.6 - 0.3), "{p:?}");
        }
        assert!(p[0] > 20.0 || r.steer(p, [40.0, 10.0], obstacles.iter(), 1.3).is_none(), "{p:?}");
        assert!(p[0] > 15.0, "got to the wall and through: {p:?}");
        // Nothing in the way: no route.
        assert!(r.steer([0.0, 30.0], [40.0, 30.0], obstacles.iter(), 1.3).is_none());
    }

    #[test]
    fn a_waypoint_within_the_clearance_of_a_buoy_is_still_come_up_to() {
        // A buoy's 1.2 m polygon at (20, 0) and a row of them behind it; the waypoint 1.9 m
        // north of its centre, 0.7 m from the polygon, deep in the 2 m clearance: the target
        // cell is walled in. The route ends at the nearest cell it may, and following it
        // brings the boat within the waypoint's 3 m capture radius, clear of the buoy.
        let discs = [[20.0, 0.0], [26.0, 0.0], [32.0, 0.0]];
        let obstacles = rings(&discs, 1.2);
        let to = [20.0, 1.9];
        let mut r = Router::new(RouteParams::default());
        let mut p = [0.0, 0.0];
        let mut closest = f64::INFINITY;
        for _ in 0..60 {
            let q = r.steer(p, to, obstacles.iter(), 2.0).unwrap_or(to);
            let d = (q[0] - p[0]).hypot(q[1] - p[1]);
            if d < 0.5 {
                break;
            }
            p = [p[0] + 0.5 * (q[0] - p[0]) / d, p[1] + 0.5 * (q[1] - p[1]) / d];
            closest = closest.min((p[0] - to[0]).hypot(p[1] - to[1]));
            let gap = discs.iter().map(|c| (p[0] - c[0]).hypot(p[1] - c[1]) - 1.2).fold(f64::INFINITY, f64::min);
            assert!(gap >= 2.0 - 0.5, "{p:?} is {gap:.2} m from a polygon");
        }
        assert!(closest < 3.0, "the boat came no nearer than {closest:.2} m; at {p:?}");
    }

    #[test]
    fn a_gap_the_clearance_closes_is_gone_through_by_its_middle_at_the_tight_clearance() {
        // A wall at x = 20 of 1.3 m polygons 5.5 m apart, wider than the search window: 2.9 m
        // between neighbours, closed at 2 m of clearance, 1.3 m wide at 0.8 m.
        let discs: Vec<[f64; 2]> = (-12..12).map(|k| [20.0, 5.5 * k as f64 + 2.75]).collect();
        let obstacles = rings(&discs, 1.3);
        let (from, to) = ([0.0, 1.0], [40.0, 1.0]);
        // No tight tier: no route, and the waypoint's own point stands. (The wall runs past the
        // search window: a polygon across the window's edge blocks the cells inside it; it was
        // once skipped, and a route ran round the window's edge over it.)
        let mut r = Router::new(RouteParams { tight_clearance_m: 0.0, ..RouteParams::default() });
        assert!(r.steer(from, to, obstacles.iter(), 2.0).is_none());
        assert!(!r.tight());
        // The tight tier finds the gap, says so, and the route keeps 0.8 m.
        let mut r = Router::new(RouteParams { tight_clearance_m: 0.8, ..RouteParams::default() });
        let mut p = from;
        let mut tight = false;
        for _ in 0..60 {
            match r.steer(p, to, obstacles.iter(), 2.0) {
                Some(q) => {
                    tight |= r.tight();
                    let d = (q[0] - p[0]).hypot(q[1] - p[1]);
                    p = [p[0] + (q[0] - p[0]) / d, p[1] + (q[1] - p[1]) / d];
                }
                None => break,
            }
            let nearest = discs.iter().map(|c| (p[0] - c[0]).hypot(p[1] - c[1])).fold(f64::INFINITY, f64::min);
            assert!(nearest >= 1.3 + 0.8 - 0.36, "{p:?} {nearest}");
            // Through the gap by its middle (y = 0), not hugging a side.
            if (p[0] - 20.0).abs() < 0.5 {
                assert!(p[1].abs() < 0.4, "{p:?}");
            }
        }
        assert!(tight, "the route was the tight one");
        assert!(p[0] > 20.0, "through the wall: {p:?}");
    }

    #[test]
    fn past_one_buoy_the_route_keeps_the_whole_clearance_and_is_not_tight() {
        // One 1.3 m polygon on the line at x = 20: a few metres round it keep 2 m, so the
        // soft band's price must not buy a corner cut nearer than that (it once did, and the
        // helm slowed to the tight speed past a lone buoy).
        let obstacles = rings(&[[20.0, 0.0]], 1.3);
        let mut r = Router::new(RouteParams { tight_clearance_m: 0.8, ..RouteParams::default() });
        let (mut p, to) = ([0.0, 0.0], [40.0, 0.0]);
        for _ in 0..60 {
            // A metre towards the steering point, or the target when the line is clear.
            let q = r.steer(p, to, obstacles.iter(), 2.0).unwrap_or(to);
            assert!(!r.tight(), "tight at {p:?}");
            let d = (q[0] - p[0]).hypot(q[1] - p[1]);
            if d < 1.0 {
                break;
            }
            p = [p[0] + (q[0] - p[0]) / d, p[1] + (q[1] - p[1]) / d];
            // The cells' half-diagonal aside, 2 m from the polygon.
            assert!((p[0] - 20.0).hypot(p[1]) >= 1.3 + 2.0 - 0.36, "{p:?}");
        }
        assert!(p[0] > 25.0, "went past: {p:?}");
    }
}
