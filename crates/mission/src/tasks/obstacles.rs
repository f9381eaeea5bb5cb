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
//! - **Exit**: through it; done once crossed.

use super::{Crossing, Ctx, Orders, Progress, TaskMachine, gate_centre, gate_width, gates_in};
use crate::order::{self, add, along_across, bearing, dist, inside, key, unit};
use robotx_msgs::{Colour, Gate, Region, TaskId, TaskReport};

/// Gate widths accepted, m (the field's gates are about 8 m).
const WIDTH_M: [f64; 2] = [5.0, 12.0];
/// Largest angle between a gate's passing direction and the crossing direction, rad.
const MAX_SKEW: f64 = 0.6;
/// A buoy may be this far outside its region, m.
const AREA_MARGIN_M: f64 = 2.0;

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
}

impl Default for Obstacles {
    fn default() -> Self {
        Self { phase: Phase::Stage, target: None, looked_since: None, tries: 0, entered: None }
    }
}

impl Obstacles {
    /// A machine at the start.
    pub fn new() -> Self {
        Self::default()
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
                    tracing::info!(gate = g.id, ?colour, "obstacle field gate found");
                    return Progress::Running;
                }
                let stage = if self.phase == Phase::Stage {
                    inside(&c.boundary(), add(centre, unit(d), -c.plan.obstacles.stage_distance_m), 5.0)
                } else {
                    inside(&c.boundary(), add(centre, unit(d), -8.0), 5.0)
                };
                let n = if self.phase == Phase::Stage { 0 } else { 1 };
                if dist(p, stage) > 4.0 && self.looked_since.is_none() {
                    // Across the field by points 8 m apart on the line from where the boat
                    // came in, so the helm's detours stay local and the boat stays in the field.
                    let mut pts = Vec::new();
                    if let (Phase::Cross, Some(from)) = (self.phase, self.entered) {
                        let (span, _) = along_across(from, d, stage);
                        let across = [stage[0] - from[0] - span * d.cos(), stage[1] - from[1] - span * d.sin()];
                        let steps = (span / 8.0).floor() as usize;
                        for k in 1..steps {
                            let f = k as f64 / steps as f64;
                            pts.push([
                                from[0] + f * (span * d.cos() + across[0]),
                                from[1] + f * (span * d.sin() + across[1]),
                            ]);
                        }
                    }
                    pts.push(stage);
                    out.helm = Some(order::waypoints(key(20 + n, self.tries), &pts, speed));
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
                if t.crossing.update(p) {
                    tracing::info!(gate = t.id, phase = ?self.phase, "obstacle field gate passed");
                    self.entered = Some(t.centre);
                    self.target = None;
                    if self.phase == Phase::Exit {
                        return Progress::Done("in by the entry gate and out by the exit gate".into());
                    }
                    self.phase = Phase::Cross;
                    return Progress::Running;
                }
                let n = if self.phase == Phase::Enter { 0 } else { 1 };
                let k = key(24 + n, u64::from(t.id) | (self.tries << 32));
                // The helm got through to the far side without the boat crossing between the
                // buoys: back to where the gate is looked for, and again.
                if c.reached(k) {
                    tracing::warn!(gate = t.id, "obstacle field gate missed: trying again");
                    self.target = None;
                    self.tries += 1;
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
