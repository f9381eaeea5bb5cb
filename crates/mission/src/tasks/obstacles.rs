//! Task 5: into the obstacle field through the gate of the entry colour, across it, out
//! through the gate of the exit colour.
//!
//! The announcement gives the field and the two regions holding the entry and the exit gates;
//! the crossing direction `d` runs from the entry region's centre to the exit region's.
//!
//! - **Stage**: to a point `stage_distance_m` outside the entry region (against `d`), where the
//!   camera sees the whole row; there, face along `d` until the tracker pairs two buoys of the
//!   entry colour in the entry region, about a gate's width apart, across `d`.
//! - **Enter**: through that gate (the helm passes a one-colour gate from the boat's side).
//! - **Cross**: towards the exit region with the helm's avoidance, until the exit colour's gate
//!   is paired in the exit region; face along `d` at the region if it is not yet.
//! - **Exit**: through it; done once the whole hull is `CLEAR_M` beyond the line (the judge
//!   counts the crossing of the boat's centre, and a boat that stopped there would leave its
//!   stern between the buoys, to swing onto one as it drifts).

use super::{Crossing, Ctx, Orders, Progress, TaskMachine, gate_centre, gate_width, gates_in};
use crate::order::{self, add, along_across, bearing, dist, inside, key, unit};
use robotx_msgs::{Colour, Gate, Region, TaskId, TaskReport};

/// Gate widths accepted, m (the field's gates are about 8 m).
const WIDTH_M: [f64; 2] = [5.0, 12.0];
/// Largest angle between a gate's passing direction and the crossing direction, rad.
const MAX_SKEW: f64 = 0.6;
/// A buoy may be this far outside its region, m.
const AREA_MARGIN_M: f64 = 2.0;
/// How many times a leg to the looking point is sent again when the helm counts it reached
/// short of the point (its detours round the buoys end a leg within its slip radius).
const MAX_LEGS: u64 = 3;
/// Out through the exit gate: done this far beyond its line (the hull's length and a metre),
/// m, or this long after crossing it, s.
const CLEAR_M: f64 = 6.0;
const CLEAR_S: f64 = 20.0;

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Phase {
    Stage,
    Enter,
    Cross,
    Exit,
}

#[derive(Clone, Copy, Debug)]
struct Target {
    id: u32,
    centre: [f64; 2],
    buoys: [[f64; 2]; 2],
    crossing: Crossing,
}

/// The machine.
#[derive(Debug)]
pub struct Obstacles {
    phase: Phase,
    target: Option<Target>,
    looked_since: Option<f64>,
    tries: u64,
    /// Where the boat came into the field.
    entered: Option<[f64; 2]>,
    /// The legs to the looking point sent again in this phase.
    legs: u64,
    /// When the boat crossed the exit gate's line (task time, s).
    out_at: Option<f64>,
}

impl Default for Obstacles {
    fn default() -> Self {
        Self { phase: Phase::Stage, target: None, looked_since: None, tries: 0, entered: None, legs: 0, out_at: None }
    }
}

impl Obstacles {
    /// A machine at the start.
    pub fn new() -> Self {
        Self::default()
    }

    /// The key of the leg to the looking point of stage `n` (0 entry, 1 exit): a new one per
    /// try at the gate and per leg sent again.
    fn leg_key(&self, n: u32) -> u64 {
        key(20 + n, self.tries | (self.legs << 24))
    }
}

/// The gate of `colour` in `region` that crosses `d`, nearest `near`.
fn find(c: &Ctx<'_>, region: &Region, colour: Colour, d: f64, near: [f64; 2]) -> Option<Gate> {
    gates_in(c.world, region, colour, colour, AREA_MARGIN_M)
        .filter(|g| (WIDTH_M[0]..=WIDTH_M[1]).contains(&gate_width(g)))
        .filter(|g| {
            // The gate's line runs across d: its direction (either way) within the skew.
            let off = robotx_msgs::wrap_pi(g.direction - d);
            off.abs() < MAX_SKEW || (std::f64::consts::PI - off.abs()) < MAX_SKEW
        })
        .min_by(|a, b| dist(gate_centre(a), near).total_cmp(&dist(gate_centre(b), near)))
        .copied()
}

impl TaskMachine for Obstacles {
    fn task(&self) -> TaskId {
        TaskId::Obstacles
    }

    fn step(&mut self, c: &Ctx<'_>, out: &mut Orders) -> Progress {
        let b = c.brief;
        let (entry, exit) = (b.entry_area, b.exit_area);
        if entry.is_empty() || exit.is_empty() {
            return Progress::Failed("the announcement gives no entry or exit area".into());
        }
        let (ec, xc) = (entry.centroid(), exit.centroid());
        let d = bearing(ec, xc);
        let p = c.position();
        let speed = c.plan.obstacles.speed_m_s;
        let (region, colour, centre) = match self.phase {
            Phase::Stage | Phase::Enter => (entry, b.entry_colour, ec),
            Phase::Cross | Phase::Exit => (exit, b.exit_colour, xc),
        };
        // Keep the target gate up to date (by id, or by place if the id lapsed).
        if let Some(t) = &mut self.target {
            let g = c
                .world
                .gates
                .iter()
                .find(|g| g.id == t.id)
                .copied()
                .or_else(|| find(c, &region, colour, d, t.centre).filter(|g| dist(gate_centre(g), t.centre) < 4.0));
            if let Some(g) = g {
                t.id = g.id;
                t.centre = gate_centre(&g);
                t.buoys = [[g.left.x, g.left.y], [g.right.x, g.right.y]];
                t.crossing.set(t.centre, d, 0.5 * gate_width(&g) + 1.0);
            }
        }
        match self.phase {
            Phase::Stage | Phase::Cross => {
                // A gate found from the wrong side (the boat comes round the field) waits
                // until the boat is on the side the pass starts from.
                if let Some(g) = find(c, &region, colour, d, p).filter(|g| along_across(gate_centre(g), d, p).0 < -3.0)
                {
                    let centre = gate_centre(&g);
                    let crossing = Crossing::new(centre, d, 0.5 * gate_width(&g) + 1.0);
                    let buoys = [[g.left.x, g.left.y], [g.right.x, g.right.y]];
                    self.target = Some(Target { id: g.id, centre, buoys, crossing });
                    self.phase = if self.phase == Phase::Stage { Phase::Enter } else { Phase::Exit };
                    self.looked_since = None;
                    self.legs = 0;
                    tracing::info!(gate = g.id, ?colour, "obstacle field gate found");
                    return Progress::Running;
                }
                let stage = if self.phase == Phase::Stage {
                    inside(&c.boundary(), add(centre, unit(d), -c.plan.obstacles.stage_distance_m), 5.0)
                } else {
                    inside(&c.boundary(), add(centre, unit(d), -8.0), 5.0)
                };
                let n = if self.phase == Phase::Stage { 0 } else { 1 };
                let far = dist(p, stage) > 4.0;
                // The helm counted the leg reached short of the point: the boat would wait
                // there, idle, drifting among the buoys. Send it again from here, a few times,
                // then look from where it is.
                if far && self.looked_since.is_none() && c.reached(self.leg_key(n)) {
                    if self.legs < MAX_LEGS {
                        self.legs += 1;
                        tracing::info!(
                            legs = self.legs,
                            off_m = dist(p, stage),
                            "obstacle field leg ended short: again"
                        );
                    } else {
                        self.looked_since = Some(c.elapsed_s);
                        tracing::info!(off_m = dist(p, stage), "obstacle field leg ended short: looking from here");
                    }
                }
                if far && self.looked_since.is_none() {
                    // Across the field by points 8 m apart on the line from where the boat
                    // came in, so the helm's detours stay local and the boat stays in the field.
                    let mut pts = Vec::new();
                    if let (Phase::Cross, Some(from)) = (self.phase, self.entered) {
                        let (span, _) = along_across(from, d, stage);
                        let across = [stage[0] - from[0] - span * d.cos(), stage[1] - from[1] - span * d.sin()];
                        let steps = (span / 8.0).floor() as usize;
                        for k in 1..steps {
                            let f = k as f64 / steps as f64;
                            let q = [
                                from[0] + f * (span * d.cos() + across[0]),
                                from[1] + f * (span * d.sin() + across[1]),
                            ];
                            // Sent again from part way: only the points still ahead.
                            if self.legs == 0 || along_across(p, d, q).0 > 2.0 {
                                pts.push(q);
                            }
                        }
                    }
                    pts.push(stage);
                    out.helm = Some(order::waypoints(self.leg_key(n), &pts, speed));
                    out.detail = format!("to the {} gates", if n == 0 { "entry" } else { "exit" });
                } else {
                    // Face the row and look; sweep a little if nothing shows.
                    let since = *self.looked_since.get_or_insert(c.elapsed_s);
                    let sweep =
                        if c.elapsed_s - since > 10.0 { 0.6 * ((c.elapsed_s - since) / 5.0).sin() } else { 0.0 };
                    out.helm = Some(order::observe_heading(key(22 + n, 0), d + sweep));
                    out.detail = format!("looking for the {colour:?} gate");
                }
                out.progress = if n == 0 { 0.1 } else { 0.6 };
                Progress::Running
            }
            Phase::Enter | Phase::Exit => {
                let Some(t) = &mut self.target else {
                    self.phase = if self.phase == Phase::Enter { Phase::Stage } else { Phase::Cross };
                    return Progress::Running;
                };
                let n = if self.phase == Phase::Enter { 0 } else { 1 };
                let k = key(24 + n, u64::from(t.id) | (self.tries << 32));
                if self.out_at.is_none() && t.crossing.update(p) {
                    tracing::info!(gate = t.id, phase = ?self.phase, "obstacle field gate passed");
                    if self.phase == Phase::Exit {
                        self.out_at = Some(c.elapsed_s);
                    } else {
                        self.entered = Some(t.centre);
                        self.target = None;
                        self.legs = 0;
                        self.phase = Phase::Cross;
                        return Progress::Running;
                    }
                }
                // Out: on along the pass until the hull is clear of the gate.
                if let Some(at) = self.out_at {
                    if along_across(t.centre, d, p).0 >= CLEAR_M || c.elapsed_s - at > CLEAR_S {
                        return Progress::Done("in by the entry gate and out by the exit gate".into());
                    }
                    out.helm = Some(order::gate_towards(k, t.buoys[0], t.buoys[1], d, speed));
                    out.detail = "out through the exit gate: clearing it".into();
                    out.progress = 0.95;
                    return Progress::Running;
                }
                // The helm got through to the far side without the boat crossing between the
                // buoys: back to where the gate is looked for, and again.
                if c.reached(k) {
                    tracing::warn!(gate = t.id, "obstacle field gate missed: trying again");
                    self.target = None;
                    self.tries += 1;
                    self.legs = 0;
                    self.phase = if n == 0 { Phase::Stage } else { Phase::Cross };
                    return Progress::Running;
                }
                // Passed along d, whichever side the boat is on now: the helm's pass brings it
                // round to the near side of the gate first.
                out.helm = Some(order::gate_towards(k, t.buoys[0], t.buoys[1], d, speed));
                out.detail = format!("through the {} gate", if n == 0 { "entry" } else { "exit" });
                out.progress = if n == 0 { 0.3 } else { 0.9 };
                Progress::Running
            }
        }
    }

    fn fallback(&mut self, _c: &Ctx<'_>) -> Option<TaskReport> {
        None
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::world::World;
    use robotx_msgs::{Briefing, HelmGoal};
    use robotx_nav::{NavPose, NavSource};

    fn square(c: [f64; 2], h: f64) -> Region {
        Region::from_corners(&[[c[0] - h, c[1] - h], [c[0] + h, c[1] - h], [c[0] + h, c[1] + h], [c[0] - h, c[1] + h]])
    }

    #[test]
    fn a_leg_the_helm_ends_short_of_the_point_is_sent_again_then_the_boat_looks_from_there() {
        // Entry gates round (0, 0), exit gates round (50, 0): across the field eastward.
        let mut brief =
            Briefing { entry_area: square([0.0, 0.0], 8.0), exit_area: square([50.0, 0.0], 8.0), ..Default::default() };
        for c in [[-100.0, -100.0], [100.0, -100.0], [100.0, 100.0], [-100.0, 100.0]] {
            brief.boundary.push(robotx_msgs::Point2 { x: c[0], y: c[1] }).unwrap();
        }
        let world = World::new(NavSource::new());
        let plan = crate::plan::MissionPlan::default();
        // In the field, crossing: 20 m short of the exit gates' looking point (42, 0), 12 m
        // off the line, where a detour round a buoy left the boat.
        let mut m = Obstacles { phase: Phase::Cross, entered: Some([0.0, 0.0]), ..Obstacles::new() };
        let pose = NavPose { x: 22.0, y: 12.0, ..Default::default() };
        let step = |m: &mut Obstacles, reached_key: Option<u64>| {
            let c = Ctx { elapsed_s: 100.0, world: &world, pose, brief: &brief, plan: &plan, reached_key };
            let mut out = Orders::default();
            assert_eq!(m.step(&c, &mut out), Progress::Running);
            out.helm
        };
        let first = step(&mut m, None).expect("a leg");
        assert_eq!(first.cmd.goal, HelmGoal::Waypoints);
        // Not reached: the same order again.
        assert_eq!(step(&mut m, None).map(|o| o.key), Some(first.key));
        // The helm says it is reached, 20 m short: a new leg from here, holding only the
        // points still ahead of the boat and the looking point last.
        let again = step(&mut m, Some(first.key)).expect("a leg again");
        assert_ne!(again.key, first.key);
        assert_eq!(again.cmd.goal, HelmGoal::Waypoints);
        let pts: Vec<_> = again.cmd.waypoints.iter().map(|q| [q.x, q.y]).collect();
        assert!(pts.iter().all(|q| q[0] > 22.0), "{pts:?}");
        assert_eq!(pts.last().copied(), Some([42.0, 0.0]));
        // Ended short every time: after MAX_LEGS tries it looks from where it is, facing
        // along the crossing, rather than waiting idle.
        let mut k = again.key;
        for _ in 1..MAX_LEGS {
            let o = step(&mut m, Some(k)).expect("a leg");
            assert_eq!(o.cmd.goal, HelmGoal::Waypoints);
            assert_ne!(o.key, k);
            k = o.key;
        }
        let look = step(&mut m, Some(k)).expect("an order");
        assert_eq!(look.cmd.goal, HelmGoal::Observe);
        assert!(look.cmd.heading.abs() < 1e-6, "faces east: {}", look.cmd.heading);
    }

    #[test]
    fn out_through_the_exit_gate_the_boat_goes_on_until_its_hull_is_clear_of_the_buoys() {
        let brief =
            Briefing { entry_area: square([0.0, 0.0], 8.0), exit_area: square([50.0, 0.0], 8.0), ..Default::default() };
        let world = World::new(NavSource::new());
        let plan = crate::plan::MissionPlan::default();
        // The exit gate at x = 50, its buoys 4 m either side of the line, passed eastward.
        let target = Target {
            id: 3,
            centre: [50.0, 0.0],
            buoys: [[50.0, 4.0], [50.0, -4.0]],
            crossing: Crossing::new([50.0, 0.0], 0.0, 5.0),
        };
        let mut m = Obstacles { phase: Phase::Exit, target: Some(target), ..Obstacles::new() };
        let step = |m: &mut Obstacles, x: f64, t: f64| {
            let pose = NavPose { x, y: 0.5, ..Default::default() };
            let c = Ctx { elapsed_s: t, world: &world, pose, brief: &brief, plan: &plan, reached_key: None };
            let mut out = Orders::default();
            let p = m.step(&c, &mut out);
            (p, out.helm)
        };
        let (p, before) = step(&mut m, 48.0, 10.0);
        assert_eq!(p, Progress::Running);
        let before = before.expect("the pass");
        assert_eq!(before.cmd.goal, HelmGoal::GatePass);
        // The centre crosses the line: the stern is still between the buoys, so the pass goes
        // on, the same order.
        for (x, t) in [(50.5, 11.0), (53.0, 14.0), (55.9, 17.0)] {
            let (p, o) = step(&mut m, x, t);
            assert_eq!(p, Progress::Running, "at {x}");
            assert_eq!(o.map(|o| o.key), Some(before.key), "at {x}");
        }
        // Six metres beyond: done.
        assert!(matches!(step(&mut m, 56.1, 18.0).0, Progress::Done(_)));
        // Held back (a buoy ahead, say): done all the same once CLEAR_S has passed.
        let mut m = Obstacles { phase: Phase::Exit, target: Some(target), ..Obstacles::new() };
        step(&mut m, 49.0, 10.0);
        assert_eq!(step(&mut m, 51.0, 11.0).0, Progress::Running);
        assert_eq!(step(&mut m, 52.0, 11.0 + CLEAR_S - 0.5).0, Progress::Running);
        assert!(matches!(step(&mut m, 52.0, 11.0 + CLEAR_S + 0.5).0, Progress::Done(_)));
    }
}
