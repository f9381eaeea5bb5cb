//! AvoidObstacle: one per obstacle id of the obstacle manager.
//!
//! For every course the boat's path is the turn onto it ([`super::turn`]) and then the ray
//! along it. The obstacle is its buffered polygon; the boat is a point with `half_beam_m` of
//! width on either side. Along the ray, with `d` the course's unit vector, `n` its normal and
//! the polygon's vertices `v_k` taken from the turn's end `p`:
//!
//! - the polygon spans `[n_min, n_max]` across the ray and `[d_min, d_max]` along it;
//! - the ray **hits** when `n_min - b <= 0 <= n_max + b` and `d_max > 0`: it enters no nearer
//!   than `d_min`, and the bow, `bow_m` ahead of the centre, meets it after
//!   `s = max(d_min - bow_m, 0)`: the time to collision at speed `v` is at least
//!   `t_turn + s / v`;
//! - otherwise the closest point of approach is at least `max(n_min, -n_max)` across (or
//!   `-d_max` when the polygon is behind), and the clearance is that less `b`; the pass
//!   happens about `t_turn + (d_min + d_max) / 2v` from now.
//!
//! The arc of the turn is checked against the polygon's bounding circle, when it is long
//! enough to reach it. Utility: 0 for a hit within `allowable_ttc_s`, rising to 100 at
//! `clear_ttc_s`; for a miss, `100 - (100 - c) (1 - t_pass / clear_ttc_s)` with `c` the
//! clearance over `max_clearance_m` times 100: a close pass counts as much as it is near. Stopping
//! (speed 0) is worth the clearance the boat has where it is. The priority is the
//! weight times the relevance: 1 within `inner_m` of the polygon, falling to 0 at `outer_m`,
//! where the behavior falls silent. From inside the polygon, the function points out of it,
//! away from its centre, and the sweep's vetoes below apply there too.
//!
//! **The hull's sweep.** The path above is the boat's centre with a beam; a hard turn beside a
//! buoy swings the stern (2.5 m aft) and the bow across it. Within `sweep_m` of the polygon the
//! hull, a `hull_m` rectangle about the centre, is turned by `theta = 0, +-3, +-6 deg...` until
//! it first overlaps the obstacle's core, on the left at `theta_l` and on the right at
//! `theta_r`; a course that needs a turn past either is vetoed (a turn passes through every
//! heading between). The core is the polygon drawn in by its buffer less `sweep_core_m`: each
//! vertex `v` moves to `c + (v - c) max(|v - c| - (buffer - core), 0) / |v - c|` about the
//! centroid `c`. The obstacle manager's buffer is the object's half-size and its margin, so the
//! core is the track's recent positions grown by `sweep_core_m`: about a marker buoy (0.33 m
//! radius); the course's buoys are 0.22-0.50 m, and the hull's own 0.2 m margin covers the
//! larger ones but for 0.0-0.2 m. Against the full buffered polygon every turn beside a buoy
//! sweeps something and the boat is left with no way on.

use super::Situation;
use crate::domain::{Grid, Rows};
use robotx_msgs::{FixedStr, MAX_POLYGON, Obstacle, Stamp, convex_signed_distance, point_segment_distance};

/// Parameters.
#[derive(Clone, Copy, Debug, PartialEq, serde::Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct AvoidParams {
    /// Half the boat's beam and a margin: the path's half-width, m.
    pub half_beam_m: f64,
    /// How far the bow is ahead of the centre, m: the bow meets an obstacle first.
    pub bow_m: f64,
    /// A collision sooner than this is utility 0, s.
    pub allowable_ttc_s: f64,
    /// A collision later than this is utility 100, s.
    pub clear_ttc_s: f64,
    /// A clearance this large is utility 100, m.
    pub max_clearance_m: f64,
    /// Times to collision and to a pass are reckoned at no less than this speed, m/s: creeping
    /// at an obstacle is not a way to avoid it.
    pub ttc_speed_floor: f64,
    /// Relevance 1 within this range of the polygon, m.
    pub inner_m: f64,
    /// Relevance 0 (and no function) beyond this range, m.
    pub outer_m: f64,
    /// Priority weight at relevance 1.
    pub weight: f64,
    /// The hull's length and beam with a margin, for the sweep of a turn, m.
    pub hull_m: [f64; 2],
    /// The sweep is checked within this of the polygon, m (0: off).
    pub sweep_m: f64,
    /// The sweep is checked against the polygon drawn in to this far round the track's
    /// positions, m: the obstacle's buffer less this is taken off (see the module's doc).
    pub sweep_core_m: f64,
    /// How much the behaviors other than the worst threat count, 0..=1: the penalty a course
    /// gets is `max_k p_k + others_share * (sum_k p_k - max_k p_k)`, with `p_k = w_k (100 - a_k)`
    /// the k-th behavior's weight and function. 1 is the 2014 helm's plain sum, under which a
    /// field of buoys each mildly against a course outweighs the goal and the boat skirts the
    /// field; 0 makes a course as bad as its closest call, however many buoys it passes. The
    /// vetoes apply either way. The default 0.5 crossed more of the tuning fields than the sum
    /// with fewer contacts; 0.3 lost a test course to contacts (helm README).
    pub others_share: f64,
    /// The half-width while the route is a tight one ([`super::route::Router::tight`]), or
    /// when no course is safe at `half_beam_m` (0: no tight tier), m: the margin beyond the
    /// half beam is what is given up, for a way through a field whose buoys are closer than
    /// the usual margins allow. A gate's own buoys keep `half_beam_m`.
    pub tight_half_beam_m: f64,
    /// The fastest speed while tight, m/s.
    pub tight_speed: f64,
    /// Tight lasts this long after the last tick that needed it, s: the boat does not switch
    /// back and forth at the edge of a gap.
    pub tight_hold_s: f64,
}

impl Default for AvoidParams {
    /// The WAM-V's half beam (1.245 m) and a quarter metre for the hull's swing in a turn. The 2014 helm's 20 s allowable time to
    /// collision vetoed nearly every course in a field of buoys 8 m apart (28 m ahead at
    /// cruise); 8 s is two hard 90 deg turns.
    fn default() -> Self {
        Self {
            half_beam_m: 1.5,
            bow_m: 2.5,
            allowable_ttc_s: 8.0,
            clear_ttc_s: 16.0,
            max_clearance_m: 2.5,
            ttc_speed_floor: 1.0,
            inner_m: 10.0,
            outer_m: 40.0,
            weight: 60.0,
            // The WAM-V's 5.0 x 2.49 m with 0.2 m all round, turned within 4 m of a polygon
            // against its core, 0.3 m round the track's positions (a marker buoy's radius).
            // Against the whole buffered polygon the check left the boat stuck where every turn
            // swept something (helm README).
            hull_m: [5.4, 2.9],
            sweep_m: 4.0,
            sweep_core_m: 0.3,
            others_share: 0.5,
            tight_half_beam_m: 0.0,
            tight_speed: 0.6,
            tight_hold_s: 10.0,
        }
    }
}

/// The most speeds a domain has (`Domain`'s own limit).
const MAX_SPEEDS: usize = 256;

/// See `far` in [`AvoidObstacle::build`], m.
const FAR_SLACK_M: f32 = 0.01;

/// The behavior for one obstacle.
#[derive(Clone, Debug)]
pub struct AvoidObstacle {
    /// The obstacle's id.
    pub id: u32,
    /// Instance name, `avoid_<id>`.
    pub name: FixedStr<24>,
    polygon: [[f64; 2]; MAX_POLYGON],
    len: usize,
    centre: [f64; 2],
    radius: f64,
    buffer: f64,
    /// When the obstacle manager last reported it.
    pub updated: Stamp,
    /// Range from the boat to the polygon at the last build, m (negative inside).
    pub range_m: f64,
    /// The rows the last build shaped; the others are 100 at every moving speed.
    rows: Rows,
}

impl AvoidObstacle {
    /// The behavior for `o`, reported at `stamp`.
    pub fn new(o: &Obstacle, stamp: Stamp) -> Self {
        let name = numbered_name("avoid_", o.id);
        let mut a = Self {
            id: o.id,
            name,
            polygon: [[0.0; 2]; MAX_POLYGON],
            len: 0,
            centre: [0.0; 2],
            radius: 0.0,
            buffer: 0.0,
            updated: stamp,
            range_m: f64::INFINITY,
            rows: Rows::default(),
        };
        a.update(o, stamp);
        a
    }

    /// A new polygon for the same obstacle (non-finite vertices dropped).
    pub fn update(&mut self, o: &Obstacle, stamp: Stamp) {
        self.len = 0;
        for p in o.polygon.iter().filter(|p| p.x.is_finite() && p.y.is_finite()) {
            self.polygon[self.len] = [p.x, p.y];
            self.len += 1;
        }
        let n = self.len.max(1) as f64;
        let poly = &self.polygon[..self.len];
        self.centre = [poly.iter().map(|p| p[0]).sum::<f64>() / n, poly.iter().map(|p| p[1]).sum::<f64>() / n];
        let c = self.centre;
        self.radius = poly.iter().map(|p| (p[0] - c[0]).hypot(p[1] - c[1])).fold(0.0, f64::max);
        self.buffer = if o.buffer_m.is_finite() { f64::from(o.buffer_m).max(0.0) } else { 0.0 };
        self.updated = stamp;
    }

    /// The polygon's vertex centroid and the radius about it that holds the polygon.
    pub fn bounds(&self) -> ([f64; 2], f64) {
        (self.centre, self.radius)
    }

    /// The polygon.
    pub fn polygon(&self) -> &[[f64; 2]] {
        &self.polygon[..self.len]
    }

    /// Signed distance from `x` to the polygon: positive outside, negative inside (then the
    /// depth to the nearest edge).
    pub fn signed_distance(&self, x: [f64; 2]) -> f64 {
        convex_signed_distance(self.polygon(), x)
    }

    /// The rows (courses) the last [`Self::build`] shaped: in every other row the function is
    /// 100 at every moving speed (the course passes the obstacle by `max_clearance_m` or
    /// more), and only speed 0 (the clearance where the boat is) is the obstacle's.
    pub fn rows(&self) -> &Rows {
        &self.rows
    }

    /// Builds the function into `grid`; the weight (the priority times the relevance), or
    /// `None` beyond `outer_m` or with no polygon.
    pub fn build(&mut self, p: &AvoidParams, s: &Situation<'_>, grid: &mut Grid) -> Option<f32> {
        self.build_with(p, s, grid, true)
    }

    /// [`Self::build`], projecting every course's vertices when not `skip_far` (the tests'
    /// reference: skipping the far courses changes no cell).
    fn build_with(&mut self, p: &AvoidParams, s: &Situation<'_>, grid: &mut Grid, skip_far: bool) -> Option<f32> {
        self.rows.clear();
        if self.len == 0 {
            return None;
        }
        let range = self.signed_distance(s.position);
        self.range_m = range;
        if range >= p.outer_m {
            return None;
        }
        let relevance = ((p.outer_m - range) / (p.outer_m - p.inner_m).max(1e-6)).clamp(0.0, 1.0);
        let d = s.domain;
        // The turns past which the hull meets the core, inside the polygon as well as near it.
        let sweep =
            if p.sweep_m > 0.0 && range < p.sweep_m { self.sweep_limits(p, s) } else { (f64::INFINITY, f64::INFINITY) };
        // (Most obstacles are beyond the sweep's reach: no angle to wrap then.)
        let sweeping = sweep.0.is_finite() || sweep.1.is_finite();
        let swept = |i: usize| {
            sweeping && {
                let turn_by = robotx_msgs::wrap_pi(d.course(i) - s.yaw);
                turn_by > sweep.0 || -turn_by > sweep.1
            }
        };
        if range < 0.0 {
            // Inside: out, away from the centre, slowly, and by no turn that swings the hull
            // onto the core (inside the buffer is where the hull's ends are nearest it).
            let away = (s.position[1] - self.centre[1]).atan2(s.position[0] - self.centre[0]);
            for i in 0..d.courses {
                let u = 50.0 * (1.0 + (d.course(i) - away).cos());
                let swept = swept(i);
                let row = grid.row_mut(i);
                row[0] = 0.0;
                for (j, cell) in row.iter_mut().enumerate().skip(1) {
                    *cell = if swept { 0.0 } else { (u * (1.0 - 0.5 * d.speed(j) / d.speed_max)) as f32 };
                }
            }
            grid.normalise();
            self.rows.insert_below(d.courses);
            return Some(p.weight as f32);
        }
        // Vertices relative to the boat, in f32 (metres from the boat: plenty of precision).
        let mut vx = [0f32; MAX_POLYGON];
        let mut vy = [0f32; MAX_POLYGON];
        for (k, q) in self.polygon().iter().enumerate() {
            vx[k] = (q[0] - s.position[0]) as f32;
            vy[k] = (q[1] - s.position[1]) as f32;
        }
        let (vx, vy) = (&vx[..self.len], &vy[..self.len]);
        let b = p.half_beam_m as f32;
        let c = [(self.centre[0] - s.position[0]) as f32, (self.centre[1] - s.position[1]) as f32];
        let range32 = range as f32;
        let (allow, clear) = (p.allowable_ttc_s as f32, p.clear_ttc_s as f32);
        let floor = p.ttc_speed_floor.max(0.05) as f32;
        let bow = p.bow_m.max(0.0) as f32;
        // Stopping here is worth the clearance the boat has here: a stop among buoys is no
        // refuge from them.
        let stay = (100.0 * (range32 - b) / p.max_clearance_m.max(1e-3) as f32).clamp(0.0, 100.0);
        let (ttc_span, max_clear) = ((clear - allow).max(1e-3), p.max_clearance_m.max(1e-3) as f32);
        // The speeds as the cells reckon with them, once (the same f32 values per cell).
        let mut speed = [0f32; MAX_SPEEDS];
        for (j, v) in speed.iter_mut().enumerate().take(d.speeds.min(MAX_SPEEDS)) {
            *v = (d.speed(j) as f32).max(floor);
        }
        let speed = &speed[..d.speeds.min(MAX_SPEEDS)];
        // A ray whose line passes the polygon's circle farther than this across misses it by
        // `max_clearance_m` or more: every moving cell is 100 (`100 - 0 * soon`), with no
        // need to project the vertices. The slack covers the f32 rounding of the vertices.
        let far = self.radius as f32 + b + max_clear + FAR_SLACK_M;
        let to_centre = c[0].hypot(c[1]);
        let t = s.turn;
        for i in 0..d.courses {
            let [dx, dy] = t.dir[i];
            let [ex, ey] = t.end[i];
            // The polygon's extent across and along the ray from the turn's end.
            let (np, dp) = (-dy * ex + dx * ey, dx * ex + dy * ey);
            // The arc, when it is long enough to reach the polygon's circle and brings the boat
            // nearer its centre than it is.
            let arc_hit = t.length[i] + b >= range32 && {
                let r = self.radius as f32 + b;
                // In f32 (the generic's f32 form), as the rest of this per-course loop.
                let nearest =
                    point_segment_distance(c, [0.0, 0.0], t.mid[i]).min(point_segment_distance(c, t.mid[i], t.end[i]));
                nearest < r && nearest < to_centre - 0.05
            };
            let swept = swept(i);
            let row = grid.row_mut(i);
            row[0] = stay;
            if arc_hit || swept {
                row[1..].fill(0.0);
                self.rows.insert(i);
                continue;
            }
            if skip_far && (-dy * c[0] + dx * c[1] - np).abs() > far {
                row[1..].fill(100.0);
                continue;
            }
            self.rows.insert(i);
            let (mut n_min, mut n_max, mut d_min, mut d_max) = (f32::MAX, f32::MIN, f32::MAX, f32::MIN);
            for (&x, &y) in vx.iter().zip(vy) {
                let (n, a) = (-dy * x + dx * y - np, dx * x + dy * y - dp);
                n_min = n_min.min(n);
                n_max = n_max.max(n);
                d_min = d_min.min(a);
                d_max = d_max.max(a);
            }
            // A ray whose corridor overlaps the polygon hits it, unless the polygon is mostly
            // behind: already alongside, a course that opens the distance is the way out.
            let hit = n_min - b <= 0.0 && n_max + b >= 0.0 && d_max > 0.0 && d_min + d_max > 0.0;
            if hit {
                let (entry, turn) = ((d_min - bow).max(0.0), t.time[i]);
                for (cell, &v) in row.iter_mut().zip(speed).skip(1) {
                    let ttc = turn + entry / v;
                    *cell = (100.0 * (ttc - allow) / ttc_span).clamp(0.0, 100.0);
                }
            } else {
                let across = n_min.max(-n_max);
                let cpa = if d_max > 0.0 { across } else { across.max(-d_max) };
                let miss = (100.0 * (cpa - b) / max_clear).clamp(0.0, 100.0);
                // A close pass matters as much as it is near in time: one 15 s ahead is
                // a choice the helm can still revisit, and a field of buoys must not add up
                // to a wall.
                let (pass, turn) = ((0.5 * (d_min + d_max)).max(0.0), t.time[i]);
                for (cell, &v) in row.iter_mut().zip(speed).skip(1) {
                    let soon = (1.0 - (turn + pass / v) / clear).clamp(0.0, 1.0);
                    *cell = 100.0 - (100.0 - miss) * soon;
                }
            }
        }
        Some((p.weight * relevance) as f32)
    }
}

impl AvoidObstacle {
    /// The smallest turns to the left and to the right (rad, positive) at which the hull,
    /// turned about its centre, first overlaps the polygon; infinite when no turn up to half a
    /// circle does.
    fn sweep_limits(&self, p: &AvoidParams, s: &Situation<'_>) -> (f64, f64) {
        let (hx, hy) = (0.5 * p.hull_m[0], 0.5 * p.hull_m[1]);
        let mut core = [[0.0; 2]; MAX_POLYGON];
        let core = self.core(p, &mut core);
        let overlaps = |yaw: f64| {
            let (sn, cs) = yaw.sin_cos();
            // A vertex inside the hull.
            let vertex_in = core.iter().any(|q| {
                let (dx, dy) = (q[0] - s.position[0], q[1] - s.position[1]);
                let (bx, by) = (cs * dx + sn * dy, -sn * dx + cs * dy);
                bx.abs() <= hx && by.abs() <= hy
            });
            // A hull corner inside the core.
            vertex_in
                || [[hx, hy], [-hx, hy], [-hx, -hy], [hx, -hy]].iter().any(|c| {
                    let w = [s.position[0] + cs * c[0] - sn * c[1], s.position[1] + sn * c[0] + cs * c[1]];
                    convex_signed_distance(core, w) <= 0.0
                })
        };
        if overlaps(s.yaw) {
            return (f64::INFINITY, f64::INFINITY);
        }
        let first = |sign: f64| {
            (1..=SWEEP_STEPS)
                .map(|k| k as f64 * SWEEP_STEP)
                .find(|&t| overlaps(s.yaw + sign * t))
                .unwrap_or(f64::INFINITY)
        };
        (first(1.0), first(-1.0))
    }

    /// The polygon drawn in toward its centroid by its buffer less `sweep_core_m`, into `out`.
    fn core<'a>(&self, p: &AvoidParams, out: &'a mut [[f64; 2]; MAX_POLYGON]) -> &'a [[f64; 2]] {
        let by = (self.buffer - p.sweep_core_m.max(0.0)).max(0.0);
        let c = self.centre;
        for (o, v) in out.iter_mut().zip(self.polygon()) {
            let (dx, dy) = (v[0] - c[0], v[1] - c[1]);
            let r = dx.hypot(dy);
            let k = if r > 0.0 { (r - by).max(0.0) / r } else { 0.0 };
            *o = [c[0] + k * dx, c[1] + k * dy];
        }
        &out[..self.len]
    }
}

/// The sweep's step, rad (3 deg).
const SWEEP_STEP: f64 = std::f64::consts::PI / 60.0;
/// Steps to half a circle.
const SWEEP_STEPS: usize = 60;

/// `prefix` followed by `id` in decimal, without allocating.
pub fn numbered_name(prefix: &str, id: u32) -> FixedStr<24> {
    let mut buf = [0u8; 24];
    let p = prefix.as_bytes();
    let n = p.len().min(13);
    buf[..n].copy_from_slice(&p[..n]);
    let mut digits = [0u8; 10];
    let (mut k, mut v) = (0, id);
    loop {
        digits[k] = b'0' + (v % 10) as u8;
        k += 1;
        v /= 10;
        if v == 0 {
            break;
        }
    }
    for i in 0..k {
        buf[n + i] = digits[k - 1 - i];
    }
    FixedStr::truncated(std::str::from_utf8(&buf[..n + k]).unwrap_or(prefix))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::behavior::turn::{TurnParams, TurnTable};
    use crate::domain::Domain;
    use robotx_msgs::Point2;

    /// The boat at the origin heading east at `speed`, with the turn table for it.
    /// The turn as an arc (no skid): these tests are about the avoidance's geometry.
    const ARC: TurnParams = TurnParams { rate: 0.25, mass_kg: 0.0, y_v: 100.0, y_vv: 100.0 };

    fn heading_east(speed: f64) -> (Domain, TurnTable) {
        let d = Domain::default();
        let mut t = TurnTable::new(&d);
        t.update(&d, 0.0, speed, 0.0, &ARC);
        (d, t)
    }

    /// A square obstacle of half-side `h` at `c`.
    fn square(id: u32, c: [f64; 2], h: f64) -> Obstacle {
        let mut o = Obstacle { id, ..Default::default() };
        for (x, y) in [(-h, -h), (h, -h), (h, h), (-h, h)] {
            o.polygon.push(Point2 { x: c[0] + x, y: c[1] + y }).unwrap();
        }
        o
    }

    #[test]
    fn skipping_the_far_courses_changes_no_cell_and_the_rows_hold_every_other_cell() {
        // Random 16-gons (buoys, and a few larger hulls) round a boat at a random heading and
        // speed, some within the sweep's reach and some inside their buffer.
        let mut seed = 0x5eed_u64;
        let mut uniform = || {
            seed = seed.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
            (seed >> 11) as f64 / (1u64 << 53) as f64
        };
        let d = Domain::default();
        let p = AvoidParams::default();
        let (mut fast, mut slow) = (Grid::new(&d), Grid::new(&d));
        let (mut shaped, mut far) = (0usize, 0usize);
        for k in 0..400 {
            let (yaw, speed) = (std::f64::consts::TAU * uniform(), 3.0 * uniform());
            let mut t = TurnTable::new(&d);
            t.update(&d, yaw, speed, 0.3 * (uniform() - 0.5), &TurnParams::default());
            let s = Situation { position: [3.0, -2.0], yaw, speed, domain: &d, turn: &t };
            let (r, a) = (45.0 * uniform(), std::f64::consts::TAU * uniform());
            let size = if k % 10 == 0 { 4.0 } else { 0.3 + 1.2 * uniform() };
            let mut o = Obstacle { id: k, buffer_m: 1.0, ..Default::default() };
            for v in 0..16 {
                let th = (v as f64 + 0.5) * std::f64::consts::TAU / 16.0;
                let q = Point2 { x: 3.0 + r * a.cos() + size * th.cos(), y: -2.0 + r * a.sin() + size * th.sin() };
                o.polygon.push(q).unwrap();
            }
            let mut b = AvoidObstacle::new(&o, Stamp::ZERO);
            let w_fast = b.build_with(&p, &s, &mut fast, true);
            let rows = *b.rows();
            let w_slow = b.build_with(&p, &s, &mut slow, false);
            assert_eq!(w_fast.map(f32::to_bits), w_slow.map(f32::to_bits), "obstacle {k}");
            if w_fast.is_none() {
                continue;
            }
            let bits = |g: &Grid| g.values().iter().map(|u| u.to_bits()).collect::<Vec<_>>();
            assert_eq!(bits(&fast), bits(&slow), "obstacle {k} at {r:.1} m");
            for i in 0..d.courses {
                if rows.contains(i) {
                    shaped += 1;
                } else {
                    far += 1;
                    assert!(fast.row(i)[1..].iter().all(|&u| u == 100.0), "obstacle {k}, course {i}");
                }
            }
        }
        // Both kinds were exercised, most courses being far from any one obstacle.
        assert!(shaped > 5_000 && far > 2 * shaped, "shaped {shaped}, far {far}");
    }

    #[test]
    fn courses_into_the_obstacle_are_zero_and_clear_ones_full() {
        let d = Domain::default();
        let mut t = TurnTable::new(&d);
        // Heading east at 2 m/s; a 2 m square 15 m ahead.
        t.update(&d, 0.0, 2.0, 0.0, &ARC);
        let s = Situation { position: [0.0, 0.0], yaw: 0.0, speed: 2.0, domain: &d, turn: &t };
        let mut a = AvoidObstacle::new(&square(7, [15.0, 0.0], 1.0), Stamp::ZERO);
        assert_eq!(a.name.as_str(), "avoid_7");
        let mut g = Grid::new(&d);
        let w = a.build(&AvoidParams::default(), &s, &mut g).unwrap();
        // 14 m from the polygon: relevance (40 - 14) / 30.
        assert!((w - 60.0 * 26.0 / 30.0).abs() < 1e-3, "{w}");
        // Straight on at 2 m/s: collision in 7 s, utility 0; stopped: 100.
        assert_eq!(g.at(0, 10), 0.0);
        assert_eq!(g.at(0, 0), 100.0, "14 m clear");
        // Creeping at it is no better than 1 m/s: 14 s, under the 16 s of a clear course.
        assert!(g.at(0, 1) < 100.0 && g.at(0, 1) == g.at(0, 5), "{} {}", g.at(0, 1), g.at(0, 5));
        // North and south: clear.
        assert_eq!(g.at(90, 10), 100.0);
        assert_eq!(g.at(270, 10), 100.0);
        // Ten degrees off, after the turn's arc, the ray passes 1.32 m from the square's
        // corner: inside the 1.5 m half-width, a hit in 7 s. Fifteen degrees off it clears by
        // 0.88 m, 7.5 s from now: about two thirds of a clear course.
        assert_eq!(g.at(10, 10), 0.0);
        assert!(g.at(15, 10) > 55.0 && g.at(15, 10) < 75.0, "{}", g.at(15, 10));
        // Forty degrees off: clear by more than 3 m.
        assert_eq!(g.at(40, 10), 100.0);
        // Beyond 40 m: nothing.
        let mut far = AvoidObstacle::new(&square(8, [60.0, 0.0], 1.0), Stamp::ZERO);
        assert!(far.build(&AvoidParams::default(), &s, &mut g).is_none());
    }

    #[test]
    fn a_turn_that_sweeps_the_obstacle_is_zero_and_inside_points_out() {
        let d = Domain::default();
        let mut t = TurnTable::new(&d);
        // Heading north at 2 m/s (R = 8 m): a hard left turn (onto west) runs along the circle
        // about (-8, 0) through (-4, 6.9), where the obstacle is; a right turn does not.
        t.update(&d, std::f64::consts::FRAC_PI_2, 2.0, 0.0, &ARC);
        let s = Situation { position: [0.0, 0.0], yaw: std::f64::consts::FRAC_PI_2, speed: 2.0, domain: &d, turn: &t };
        let mut a = AvoidObstacle::new(&square(1, [-4.0, 6.9], 0.5), Stamp::ZERO);
        let mut g = Grid::new(&d);
        a.build(&AvoidParams::default(), &s, &mut g).unwrap();
        assert_eq!(g.at(180, 5), 0.0, "the left turn's arc crosses it");
        assert_eq!(g.at(0, 5), 100.0);
        // From inside: away from the centre (west), never stopped.
        let s2 = Situation { position: [-4.3, 6.9], ..s };
        let w = a.build(&AvoidParams::default(), &s2, &mut g).unwrap();
        assert_eq!(w, 60.0);
        assert!(a.range_m < 0.0);
        let best = (0..d.cells()).max_by(|&x, &y| g.values()[x].total_cmp(&g.values()[y])).unwrap();
        assert_eq!(best / d.speeds, 180, "west, away from the centre at (-4, 6.9)");
        assert_eq!(g.at(180, 0), 0.0);
    }

    #[test]
    fn a_turn_whose_stern_would_swing_into_a_buoy_beside_the_boat_is_vetoed() {
        let d = Domain::default();
        let mut t = TurnTable::new(&d);
        // Heading east, slow; a 0.5 m buoy 2.2 m to port of the stern (1.5 m aft, 2.2 m
        // north). Turning to starboard swings the stern to port, into it; turning to port
        // swings it away.
        t.update(&d, 0.0, 0.5, 0.0, &ARC);
        let s = Situation { position: [0.0, 0.0], yaw: 0.0, speed: 0.5, domain: &d, turn: &t };
        let mut a = AvoidObstacle::new(&square(3, [-1.5, 2.2], 0.5), Stamp::ZERO);
        let p = AvoidParams { sweep_m: 3.5, ..AvoidParams::default() };
        let (left, right) = a.sweep_limits(&p, &s);
        assert!(left.is_infinite() || left > 1.0, "a turn to port clears it: {left}");
        assert!(right < 0.6, "a turn to starboard sweeps it soon: {right}");
        let mut g = Grid::new(&d);
        a.build(&p, &s, &mut g).unwrap();
        // 60 degrees to starboard (course 300): vetoed; straight on: allowed.
        assert_eq!(g.at(300, 3), 0.0);
        assert!(g.at(0, 3) > 0.0);
        // Without the sweep check (sweep_m 0) the same course is not vetoed: the path ahead
        // is clear of the buoy.
        let mut g2 = Grid::new(&d);
        a.build(&AvoidParams { sweep_m: 0.0, ..p }, &s, &mut g2).unwrap();
        assert!(g2.at(300, 3) > 0.0, "{}", g2.at(300, 3));
    }

    #[test]
    fn from_inside_the_buffer_the_way_out_does_not_swing_the_stern_onto_the_buoy() {
        let (d, t) = heading_east(0.5);
        let s = Situation { position: [0.0, 0.0], yaw: 0.0, speed: 0.5, domain: &d, turn: &t };
        // Heading east inside a buoy's buffered circle (a 16-gon of radius 3 about (-1.5, 2.2),
        // the buoy 2.66 m away, a 3 m buffer): the core, 0.3 m round the buoy, is 0.45 m clear
        // of the hull's port side. Straight away from the buoy is about 56 deg to starboard, a
        // turn that swings the stern's port corner onto it.
        let mut o = Obstacle { id: 6, buffer_m: 3.0, ..Default::default() };
        for k in 0..16 {
            let a = k as f64 * std::f64::consts::TAU / 16.0;
            o.polygon.push(Point2 { x: -1.5 + 3.0 * a.cos(), y: 2.2 + 3.0 * a.sin() }).unwrap();
        }
        let mut a = AvoidObstacle::new(&o, Stamp::ZERO);
        let p = AvoidParams::default();
        let (_, right) = a.sweep_limits(&p, &s);
        assert!(right < 0.5, "a turn to starboard reaches the core soon: {right}");
        let best = |g: &Grid| {
            let i = (0..d.cells()).max_by(|&x, &y| g.values()[x].total_cmp(&g.values()[y])).unwrap_or(0);
            robotx_msgs::wrap_pi((i / d.speeds) as f64 * std::f64::consts::PI / 180.0)
        };
        let mut g = Grid::new(&d);
        a.build(&p, &s, &mut g).unwrap();
        assert!(a.range_m < 0.0);
        assert_eq!(g.at(304, 3), 0.0, "straight away from the buoy is vetoed");
        let b = best(&g);
        assert!(b <= 0.0 && -b <= right, "the best way out turns no further than the sweep allows: {b}");
        // Without the sweep check the way out is the turn that sweeps the buoy.
        let mut g2 = Grid::new(&d);
        a.build(&AvoidParams { sweep_m: 0.0, ..p }, &s, &mut g2).unwrap();
        assert!(g2.at(304, 3) > 90.0, "{}", g2.at(304, 3));
        assert!(-best(&g2) > right, "{}", best(&g2));
    }

    #[test]
    fn the_sweep_is_checked_against_the_core_not_the_buffer() {
        let (d, t) = heading_east(0.5);
        let s = Situation { position: [0.0, 0.0], yaw: 0.0, speed: 0.5, domain: &d, turn: &t };
        // A buoy 3.2 m to port of the stern with a 1.3 m buffer: its buffered square (half-side
        // 1.6) reaches 1.6 m off the boat's side, inside the hull's swing, while its core
        // (drawn in by 1.3 - 0.3 = 1.0 m toward the centre) stays outside it.
        let mut o = square(4, [-1.5, 3.2], 1.6);
        o.buffer_m = 1.3;
        let a = AvoidObstacle::new(&o, Stamp::ZERO);
        let p = AvoidParams::default();
        assert_eq!(p.sweep_m, 4.0);
        let (_, right) = a.sweep_limits(&p, &s);
        // The stern's port corner (-2.7, 1.45) rises to the core's edge (y 2.31) after a turn
        // of about 21 deg to starboard, and to the buffered square's (y 1.6) after 6 deg.
        assert!((0.3..0.4).contains(&right), "the core is reached after about 21 deg: {right}");
        let whole = AvoidParams { sweep_core_m: 10.0, ..p };
        let (_, right_whole) = a.sweep_limits(&whole, &s);
        assert!(right_whole < 0.15, "the whole polygon after about 6 deg: {right_whole}");
        // The core vertices sit 1.0 m nearer the centre than the polygon's (f32 vertices).
        let mut buf = [[0.0; 2]; MAX_POLYGON];
        let core = a.core(&p, &mut buf);
        let r = |v: &[f64; 2]| (v[0] + 1.5).hypot(v[1] - 3.2);
        for (v, w) in core.iter().zip(a.polygon()) {
            assert!((r(w) - r(v) - 1.0).abs() < 1e-5, "{v:?} {w:?}");
        }
        assert!(convex_signed_distance(core, [-1.5, 3.2]) < 0.0 && convex_signed_distance(core, [-1.5, 1.6]) > 0.0);
    }

    #[test]
    fn a_core_drawn_in_to_a_point_is_still_swept_not_everywhere() {
        let (d, t) = heading_east(0.5);
        let s = Situation { position: [0.0, 0.0], yaw: 0.0, speed: 0.5, domain: &d, turn: &t };
        // A single-position track with no allowance round it: the core is the centre alone,
        // 2.2 m to port of a point 1.5 m aft. A point has no inside, so the hull is clear of it
        // now (the check stays on) and a turn to starboard swings the stern's side onto it.
        let mut o = square(5, [-1.5, 2.2], 0.5);
        o.buffer_m = 0.75;
        let a = AvoidObstacle::new(&o, Stamp::ZERO);
        let p = AvoidParams { sweep_core_m: 0.0, ..AvoidParams::default() };
        let mut buf = [[0.0; 2]; MAX_POLYGON];
        assert!(a.core(&p, &mut buf).iter().all(|v| (v[0] + 1.5).abs() < 1e-6 && (v[1] - 2.2).abs() < 1e-6));
        let (left, right) = a.sweep_limits(&p, &s);
        assert!(right < 0.6, "a turn to starboard reaches it: {right}");
        assert!(left.is_infinite() || left > right, "{left} {right}");
        assert!(convex_signed_distance(&[[1.0, 1.0]; 4], [1.0, 1.0]) == 0.0);
        assert!(convex_signed_distance(&[[1.0, 1.0]; 4], [4.0, 5.0]) == 5.0);
    }
}
