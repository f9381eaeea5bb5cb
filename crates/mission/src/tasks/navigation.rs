//! Task 1: pass two gates in order, the announced colour to port and the other to starboard.
//!
//! - **Search**: into the announced area at a searching speed, or, inside it, a slow sweep of
//!   the heading, until the tracker pairs a gate of the announced colours with both buoys in
//!   the area.
//! - **Pass**: the first gate is the nearest one the boat is behind (on the side its passing
//!   direction comes from); the second is the nearest other gate ahead of the first along its
//!   direction. Each is passed by the helm's gate behavior following the tracker's gate; a gate
//!   whose id lapses (a track renumbered) is found again by its place.
//! - **Exit**: both gates crossed forward, within their width. No report (the judges watch).

use super::{Crossing, Ctx, Orders, Progress, TaskMachine, gate_centre, gate_width, gates_in};
use crate::order::{self, add, along_across, dist, key};
use robotx_msgs::{Gate, TaskId, TaskReport};

/// Searching speed, m/s.
const SEARCH_SPEED: f64 = 0.8;
/// A buoy of a gate may be this far outside the area (the tracker's error), m.
const AREA_MARGIN_M: f64 = 3.0;
/// A lapsed gate is found again within this of its last centre, m.
const REFIND_M: f64 = 4.0;

#[derive(Clone, Copy, Debug)]
struct Target {
    id: u32,
    centre: [f64; 2],
    dir: f64,
    crossing: Crossing,
}

/// The machine.
#[derive(Debug, Default)]
pub struct Navigation {
    passed: Vec<(u32, [f64; 2], f64)>,
    target: Option<Target>,
    sweep_from: Option<f64>,
    /// Where to go back to after a pass that missed the gate, and how many tries so far.
    retreat: Option<[f64; 2]>,
    tries: u64,
}

impl Navigation {
    /// A machine at the start.
    pub fn new() -> Self {
        Self::default()
    }

    fn candidates<'a>(&self, c: &'a Ctx<'_>, area: &'a robotx_msgs::Region) -> Vec<&'a Gate> {
        gates_in(c.world, area, c.brief.gate_left, c.brief.gate_right, AREA_MARGIN_M).collect()
    }

    /// The gate to pass next, if one is known.
    fn choose(&self, c: &Ctx<'_>, gates: &[&Gate]) -> Option<Target> {
        let p = c.position();
        let next = gates
            .iter()
            .filter(|g| {
                let centre = gate_centre(g);
                match self.passed.last() {
                    // The first: the boat is behind it.
                    None => along_across(centre, g.direction, p).0 < -2.0,
                    // The next: another gate, ahead of the last one passed.
                    Some(&(id, last, dir)) => {
                        g.id != id && dist(centre, last) > 6.0 && along_across(last, dir, centre).0 > 4.0
                    }
                }
            })
            .min_by(|a, b| dist(gate_centre(a), p).total_cmp(&dist(gate_centre(b), p)))?;
        let centre = gate_centre(next);
        let half = 0.5 * gate_width(next) + 1.0;
        Some(Target { id: next.id, centre, dir: next.direction, crossing: Crossing::new(centre, next.direction, half) })
    }
}

impl TaskMachine for Navigation {
    fn task(&self) -> TaskId {
        TaskId::Navigation
    }

    fn step(&mut self, c: &Ctx<'_>, out: &mut Orders) -> Progress {
        let area = c.area(TaskId::Navigation);
        let p = c.position();
        let speed = c.plan.navigation.speed_m_s;
        let gates = self.candidates(c, &area);
        // Follow the target gate; find it again by place if its id lapsed.
        if let Some(t) = &mut self.target {
            let same = gates.iter().find(|g| g.id == t.id).or_else(|| {
                gates
                    .iter()
                    .filter(|g| dist(gate_centre(g), t.centre) < REFIND_M)
                    .min_by(|a, b| dist(gate_centre(a), t.centre).total_cmp(&dist(gate_centre(b), t.centre)))
            });
            if let Some(g) = same {
                t.id = g.id;
                t.centre = gate_centre(g);
                t.dir = g.direction;
                t.crossing.set(t.centre, t.dir, 0.5 * gate_width(g) + 1.0);
            }
        }
        if let Some(r) = self.retreat {
            if dist(p, r) > 3.0 {
                out.helm = Some(order::waypoints(key(13, self.tries), &[r], SEARCH_SPEED));
                out.detail = "back round to the gate".into();
                return Progress::Running;
            }
            self.retreat = None;
        }
        if self.target.is_none() {
            self.target = self.choose(c, &gates);
        }
        out.progress = self.passed.len() as f32 / 2.0;
        if let Some(t) = &mut self.target {
            if t.crossing.update(p) {
                tracing::info!(gate = self.passed.len() + 1, id = t.id, "navigation gate passed");
                self.passed.push((t.id, t.centre, t.dir));
                self.target = None;
                self.sweep_from = None;
                if self.passed.len() == 2 {
                    return Progress::Done("both gates passed".into());
                }
                return Progress::Running;
            }
            let n = self.passed.len() as u32;
            let k = key(1 + n, u64::from(t.id) | (self.tries << 32));
            if c.reached(k) {
                // The helm reached the far side without the boat crossing between the buoys.
                tracing::warn!(gate = n + 1, "navigation gate missed: going back to try again");
                self.retreat = Some(add(t.centre, order::unit(t.dir), -15.0));
                self.target = None;
                self.tries += 1;
                return Progress::Running;
            }
            out.helm = Some(order::gate(k, t.id, false, speed));
            out.detail = format!("passing gate {} (tracker's gate {})", n + 1, t.id);
            return Progress::Running;
        }
        // Searching.
        match self.passed.last() {
            None if !area.contains(p) => {
                let towards = area.centroid();
                out.helm = Some(order::waypoints(key(10, 0), &[towards], SEARCH_SPEED));
                out.detail = "into the area, looking for the first gate".into();
            }
            Some(&(_, last, dir)) if along_across(last, dir, p).0 < 20.0 => {
                let ahead = add(last, order::unit(dir), 25.0);
                out.helm = Some(order::waypoints(key(11, 0), &[ahead], SEARCH_SPEED));
                out.detail = "on past the first gate, looking for the second".into();
            }
            _ => {
                // A slow look round from where the boat is.
                let from = *self.sweep_from.get_or_insert(c.pose.yaw);
                let h = from + 1.2 * (c.elapsed_s / 6.0).sin();
                out.helm = Some(order::observe_heading(key(12, 0), h));
                out.detail = format!("looking round for gate {}", self.passed.len() + 1);
            }
        }
        Progress::Running
    }

    fn fallback(&mut self, _c: &Ctx<'_>) -> Option<TaskReport> {
        None
    }
}
