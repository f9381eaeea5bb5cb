//! Task 3: read the placards, enter the bay of the announced symbol, hold, back out.
//!
//! The dock's pose comes from the lidar's fit of the dock's known shape (`perception/dock`):
//! the bays, their axes and their placards in the navigation's frame. A placard reading is a
//! ray from the camera through the symbol; it belongs to the bay whose placard the ray meets on
//! the line the placards hang on (a placard needs a bay, and the fit gives it).
//!
//! - **Find**: towards the announced area until the dock is fitted.
//! - **Read**: from a viewpoint `view_distance_m` in front of the middle bay, facing the dock,
//!   count the readings per bay and symbol. The target's bay is the one with `min_votes`
//!   readings of the symbol and three times any other bay's; or, failing that, the one bay
//!   left when the other two show other symbols. After `view_s` without a decision the boat
//!   looks from the left and the right of the dock.
//! - **Enter**: the helm's dock goal: lined up 14 m out on the bay's axis, along it into the
//!   bay, hold at the bay's centre; the dock is exempt from avoidance, nothing else is.
//! - **Hold** for the judges' dwell plus `extra_dwell_s` with the helm holding the berth
//!   within its tolerance, then **back out** along the axis.
//! - **Fallback**: the bay with the most readings of the symbol (or the middle one) is the
//!   guess; if the boat is in a bay it backs out.

use super::{Ctx, Orders, Progress, TaskMachine};
use crate::order::{self, dist, from_frame, key, to_frame};
use robotx_msgs::{DockEstimate, FixedStr, Region, Shape, Stamp, TaskId, TaskReport};

/// The hold ends early when the boat has been pushed this far off the bay's axis, m (its
/// pontoon then has a quarter of a metre to the finger).
const MAX_DRIFT_M: f64 = 0.5;
/// The longest from the order to enter until the berth is held, s.
const SETTLE_S: f64 = 120.0;
/// While the dock is not fitted, the boat stays this far from the area's centre, m.
const SEARCH_STANDOFF_M: f64 = 25.0;
/// Most bays.
const BAYS: usize = 4;
/// A reading meets the placard line within this of a placard's centre to count for it, m.
const PLACARD_HALF_M: f64 = 1.3;
/// The lining-up points on a bay's axis, dock frame x, m (the mouth is at 0).
const LINE_UP_X_M: [f64; 2] = [-14.0, -6.0];
/// Backed out to here on the axis, dock frame x, m: the bow 7.5 m clear of the fingers' tips.
const BACK_OUT_X_M: f64 = -10.0;
/// The dock's exempt region in its own frame: its footprint (x 0..8, y -10..10) grown, m.
const EXEMPT: [[f64; 2]; 4] = [[-3.0, -13.0], [11.0, -13.0], [11.0, 13.0], [-3.0, 13.0]];

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Phase {
    Find,
    Read,
    Enter,
    Out,
}

/// The machine.
#[derive(Debug)]
pub struct Docking {
    phase: Phase,
    /// Readings per bay and symbol (circle, triangle, cross).
    votes: [[u32; 3]; BAYS],
    read_upto: Stamp,
    viewpoint: u64,
    view_since: Option<f64>,
    bay: Option<usize>,
    guessed: bool,
    held_since: Option<f64>,
    entered_at: Option<f64>,
}

impl Default for Docking {
    fn default() -> Self {
        Self {
            phase: Phase::Find,
            votes: [[0; 3]; BAYS],
            read_upto: Stamp::ZERO,
            viewpoint: 0,
            view_since: None,
            bay: None,
            guessed: false,
            held_since: None,
            entered_at: None,
        }
    }
}

fn shape_index(s: Shape) -> Option<usize> {
    match s {
        Shape::Circle => Some(0),
        Shape::Triangle => Some(1),
        Shape::Cross => Some(2),
        Shape::Unknown => None,
    }
}

impl Docking {
    /// A machine at the start.
    pub fn new() -> Self {
        Self::default()
    }

    /// Counts the readings newer than the last counted, against the fit `d`.
    fn count(&mut self, c: &Ctx<'_>, d: &DockEstimate) {
        let placards: Vec<[f64; 2]> = d.placards.iter().map(|p| to_frame(d.pose, [p.x, p.y])).collect();
        let Some(line_x) = placards.first().map(|p| p[0]) else { return };
        let from = self.read_upto;
        for r in c.world.placards.iter().filter(|r| r.stamp > from) {
            self.read_upto = r.stamp;
            let Some(k) = shape_index(r.shape) else { continue };
            let o = to_frame(d.pose, r.origin);
            let (s, co) = (r.bearing - d.pose.yaw).sin_cos();
            if co <= 1e-3 {
                continue;
            }
            let t = (line_x - o[0]) / co;
            if t <= 0.0 {
                continue;
            }
            let y = o[1] + t * s;
            let near =
                placards.iter().enumerate().map(|(b, p)| (b, (p[1] - y).abs())).min_by(|a, b| a.1.total_cmp(&b.1));
            if let Some((b, off)) = near
                && off <= PLACARD_HALF_M
                && b < BAYS
            {
                self.votes[b][k] += 1;
            }
        }
    }

    /// The target's bay, when the readings decide it.
    fn decide(&self, target: Shape, bays: usize, min_votes: u32) -> Option<usize> {
        let t = shape_index(target)?;
        let mut by: Vec<(usize, u32)> = (0..bays).map(|b| (b, self.votes[b][t])).collect();
        by.sort_by_key(|x| std::cmp::Reverse(x.1));
        let &(best, n) = by.first()?;
        let second = by.get(1).map_or(0, |x| x.1);
        let others_here: u32 = (0..3).filter(|&k| k != t).map(|k| self.votes[best][k]).sum();
        if n >= min_votes && n >= 3 * second && n > others_here {
            return Some(best);
        }
        // By elimination: every other bay clearly shows another symbol.
        let shows_other = |b: usize| {
            let v = self.votes[b];
            (0..3).any(|k| k != t && v[k] >= min_votes && v[k] >= 3 * v[t])
        };
        let left: Vec<usize> = (0..bays).filter(|&b| !shows_other(b)).collect();
        (left.len() == 1).then(|| left[0])
    }

    /// The bay with the most readings of the target, else the middle one.
    fn guess(&self, target: Shape, bays: usize) -> usize {
        let t = shape_index(target).unwrap_or(0);
        (0..bays).max_by_key(|&b| (self.votes[b][t], usize::from(b == bays / 2))).unwrap_or(bays / 2)
    }

    fn report(&self, bay: usize, target: Shape, guess: bool) -> TaskReport {
        TaskReport {
            task: TaskId::Docking,
            shape: target,
            bay: bay as i32,
            confidence: if guess { 0.0 } else { 1.0 },
            text: FixedStr::truncated(if guess {
                "guess: bay of the most readings"
            } else {
                "docked in the target bay"
            }),
            ..Default::default()
        }
    }
}

fn exempt(d: &DockEstimate) -> Region {
    let corners: Vec<[f64; 2]> = EXEMPT.iter().map(|p| from_frame(d.pose, *p)).collect();
    Region::from_corners(&corners)
}

impl TaskMachine for Docking {
    fn task(&self) -> TaskId {
        TaskId::Docking
    }

    fn step(&mut self, c: &Ctx<'_>, out: &mut Orders) -> Progress {
        let plan = c.plan.docking;
        let area = c.area(TaskId::Docking);
        let p = c.position();
        let target = c.brief.dock_symbol;
        let Some(d) = c.world.dock.filter(|d| area.distance([d.pose.x, d.pose.y]) < 10.0 && !d.bays.is_empty()) else {
            // Towards the area, but no nearer its centre than a viewing distance (the dock is
            // somewhere in it): then look at it.
            let centre = area.centroid();
            let stand = order::add(centre, order::unit(order::bearing(centre, p)), SEARCH_STANDOFF_M);
            out.helm = Some(if dist(p, centre) > SEARCH_STANDOFF_M + 3.0 {
                order::waypoints(key(50, 0), &[stand], plan.speed_m_s)
            } else {
                order::observe(key(50, 1), centre)
            });
            out.detail = "looking for the dock".into();
            return Progress::Running;
        };
        let bays = d.bays.len().min(BAYS);
        self.count(c, &d);
        if self.phase == Phase::Find {
            tracing::info!(x = d.pose.x, y = d.pose.y, yaw = d.pose.yaw, "dock fitted");
            self.phase = Phase::Read;
        }
        let bay_y = |b: usize| d.bays.as_slice().get(b).map_or(0.0, |q| to_frame(d.pose, [q.x, q.y])[1]);
        match self.phase {
            Phase::Find | Phase::Read => {
                if let Some(b) = self.decide(target, bays, plan.min_votes) {
                    tracing::info!(bay = b, votes = ?self.votes, "docking bay chosen");
                    self.bay = Some(b);
                    self.phase = Phase::Enter;
                    self.entered_at = Some(c.elapsed_s);
                    return Progress::Running;
                }
                // Viewpoints: in front of the middle bay, then from the left and the right.
                let views = [
                    [-plan.view_distance_m, 0.0],
                    [-0.8 * plan.view_distance_m, 8.0],
                    [-0.8 * plan.view_distance_m, -8.0],
                ];
                let v = views[(self.viewpoint as usize) % views.len()];
                let view = order::inside(&c.boundary(), from_frame(d.pose, v), 4.0);
                let face = from_frame(d.pose, [6.0, 0.0]);
                let k = key(51, self.viewpoint);
                if dist(p, view) > 3.0 && self.view_since.is_none() && !c.reached(k) {
                    out.helm = Some(order::waypoints(k, &[view], plan.speed_m_s));
                    out.detail = "to the placards' viewpoint".into();
                } else {
                    let since = *self.view_since.get_or_insert(c.elapsed_s);
                    if c.elapsed_s - since > plan.view_s {
                        self.viewpoint += 1;
                        self.view_since = None;
                        if self.viewpoint >= 3 {
                            let b = self.guess(target, bays);
                            tracing::warn!(bay = b, votes = ?self.votes, "placards undecided: docking in the likeliest bay");
                            self.bay = Some(b);
                            self.guessed = true;
                            self.phase = Phase::Enter;
                            self.entered_at = Some(c.elapsed_s);
                        }
                        return Progress::Running;
                    }
                    out.helm = Some(order::observe(key(52, self.viewpoint), face));
                    out.detail = format!("reading the placards {:?}", self.votes);
                }
                out.progress = 0.2;
                Progress::Running
            }
            Phase::Enter => {
                let b = self.bay.unwrap_or(bays / 2);
                let y = bay_y(b);
                let berth = d.bays.as_slice().get(b).map_or(p, |q| [q.x, q.y]);
                let line_up = LINE_UP_X_M.map(|x| from_frame(d.pose, [x, y]));
                let k = key(53, b as u64);
                out.helm = Some(order::dock(k, &line_up, berth, d.pose.yaw, exempt(&d), plan.speed_m_s));
                out.progress = 0.5;
                let need = c.brief.dock_dwell_s + plan.extra_dwell_s;
                // The dwell counts from the first tick the helm holds the berth. The wind
                // pushes a catamaran sideways and it cannot push back without turning in the
                // bay, so the hold is only as long as the judges need, and a boat pushed off
                // the berth's line ends it early.
                let (_, across) = order::along_across(berth, d.pose.yaw, p);
                if c.reached(k) && self.held_since.is_none() {
                    self.held_since = Some(c.elapsed_s);
                }
                if let Some(since) = self.held_since {
                    out.detail = format!("holding in bay {b}: {:.0} of {need:.0} s", c.elapsed_s - since);
                    if c.elapsed_s - since >= need || across.abs() > MAX_DRIFT_M {
                        tracing::info!(bay = b, held_s = c.elapsed_s - since, across, "docked: backing out");
                        self.phase = Phase::Out;
                    }
                } else {
                    out.detail = format!("into bay {b}");
                    // Too long without settling (a gust, a poor fit): back out.
                    if self.entered_at.is_some_and(|t| c.elapsed_s - t > SETTLE_S) {
                        tracing::warn!(bay = b, "could not settle in the bay: backing out");
                        self.phase = Phase::Out;
                    }
                }
                Progress::Running
            }
            Phase::Out => {
                let b = self.bay.unwrap_or(bays / 2);
                let back = from_frame(d.pose, [BACK_OUT_X_M, bay_y(b)]);
                let k = key(54, b as u64);
                out.helm = Some(order::undock(k, back, d.pose.yaw, exempt(&d)));
                out.detail = format!("backing out of bay {b}");
                out.progress = 0.9;
                if c.reached(k) {
                    out.report = Some(self.report(b, target, self.guessed));
                    return Progress::Done(format!("docked in bay {b} and backed out"));
                }
                Progress::Running
            }
        }
    }

    fn fallback(&mut self, c: &Ctx<'_>) -> Option<TaskReport> {
        let bays = c.world.dock.map_or(3, |d| d.bays.len().clamp(1, BAYS));
        let b = self.bay.unwrap_or_else(|| self.guess(c.brief.dock_symbol, bays));
        Some(self.report(b, c.brief.dock_symbol, true))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_bay_is_decided_by_readings_or_by_elimination() {
        let mut m = Docking::new();
        assert_eq!(m.decide(Shape::Circle, 3, 3), None);
        m.votes[1][0] = 4;
        m.votes[0][0] = 1;
        assert_eq!(m.decide(Shape::Circle, 3, 3), Some(1));
        // A rival bay with as many circle readings: undecided.
        m.votes[2][0] = 3;
        assert_eq!(m.decide(Shape::Circle, 3, 3), None);
        // No circle seen, but bay 0 shows triangles and bay 2 crosses: the circle is bay 1.
        let mut m = Docking::new();
        m.votes[0][1] = 5;
        m.votes[2][2] = 4;
        assert_eq!(m.decide(Shape::Circle, 3, 3), Some(1));
        assert_eq!(m.guess(Shape::Circle, 3), 1);
    }
}
