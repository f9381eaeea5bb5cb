//! Task 4: find the light buoy, watch it, read the sequence twice, report it.
//!
//! - **Find**: towards the announced area until a track in it stands taller than any marker
//!   buoy (the light buoy's tower is 2.1 m; a marker is 1.2 m) and is no bigger than a buoy.
//! - **Approach**: to a point `standoff_m` from it on the boat's side, telling the light
//!   detector where to look (`mission/light_target`).
//! - **Watch**: observation mode facing the buoy. Algorithm 2 reports every complete sequence;
//!   when `agree` of them read the same, it is reported. Watched too long from one side, the
//!   boat moves a quarter turn round the buoy and watches again.
//! - **Fallback**: the sequence read most often, or, with none, red-green-blue, as a guess.

use super::{Ctx, Orders, Progress, TaskMachine};
use crate::order::{self, add, bearing, dist, inside, key, unit};
use robotx_msgs::{Colour, LightTarget, Point2, TaskId, TaskReport};

/// Least height of the light buoy's track, m (a marker buoy is 1.18 m, the tower 2.13 m).
const MIN_HEIGHT_M: f32 = 1.6;
/// Largest size of its track, m (the float is 1.5 m; the dock is 20 m).
const MAX_SIZE_M: f32 = 4.0;

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Phase {
    Find,
    Approach,
    Watch,
}

/// The machine.
#[derive(Debug)]
pub struct Light {
    phase: Phase,
    buoy: Option<(u32, [f64; 2])>,
    standoff: Option<[f64; 2]>,
    watch_since: Option<f64>,
    /// Light reports already seen when the watch began (older ones are not this buoy's).
    seen_before: usize,
    sides: u64,
}

impl Default for Light {
    fn default() -> Self {
        Self { phase: Phase::Find, buoy: None, standoff: None, watch_since: None, seen_before: 0, sides: 0 }
    }
}

impl Light {
    /// A machine at the start.
    pub fn new() -> Self {
        Self::default()
    }

    /// The sequences read since the watch began, and how many times each.
    fn readings(&self, c: &Ctx<'_>) -> Vec<([Colour; 3], u32, f32)> {
        let mut v: Vec<([Colour; 3], u32, f32)> = Vec::new();
        for l in c.world.light.iter().skip(self.seen_before) {
            match v.iter_mut().find(|e| e.0 == l.colours) {
                Some(e) => {
                    e.1 += 1;
                    e.2 = e.2.max(l.confidence);
                }
                None => v.push((l.colours, 1, l.confidence)),
            }
        }
        v.sort_by_key(|x| std::cmp::Reverse(x.1));
        v
    }

    fn report(&self, seq: [Colour; 3], confidence: f32, text: &str) -> TaskReport {
        TaskReport {
            task: TaskId::LightBuoy,
            sequence: seq,
            confidence,
            text: robotx_msgs::FixedStr::truncated(text),
            ..Default::default()
        }
    }
}

impl TaskMachine for Light {
    fn task(&self) -> TaskId {
        TaskId::LightBuoy
    }

    fn step(&mut self, c: &Ctx<'_>, out: &mut Orders) -> Progress {
        let area = c.area(TaskId::LightBuoy);
        let p = c.position();
        let plan = c.plan.light_buoy;
        // The buoy: the tallest buoy-sized track in the area, kept by id once chosen.
        let found = c
            .tracks_in(&area, 3.0)
            .filter(|t| t.height >= MIN_HEIGHT_M && t.size <= MAX_SIZE_M && t.hits >= 5)
            .max_by(|a, b| a.height.total_cmp(&b.height));
        match (self.buoy, found) {
            (Some((id, _)), _) if c.world.track(id).is_some() => {
                let t = c.world.track(id).map(|t| t.position).unwrap_or(p);
                self.buoy = Some((id, t));
            }
            (_, Some(t)) => {
                if self.buoy.is_none() {
                    tracing::info!(track = t.id, height = t.height, "light buoy found");
                }
                self.buoy = Some((t.id, t.position));
            }
            _ => {}
        }
        let Some((id, at)) = self.buoy else {
            out.helm = Some(order::waypoints(key(30, 0), &[area.centroid()], plan.speed_m_s));
            out.detail = "looking for the light buoy".into();
            out.light_target = Some(LightTarget { valid: false, ..Default::default() });
            return Progress::Running;
        };
        out.light_target = Some(LightTarget {
            valid: true,
            position: Point2 { x: at[0], y: at[1] },
            track_id: id,
            ..Default::default()
        });
        if self.phase == Phase::Find {
            self.phase = Phase::Approach;
        }
        let standoff = *self.standoff.get_or_insert_with(|| {
            let away = if dist(p, at) > 0.5 { bearing(at, p) } else { 0.0 };
            inside(&c.brief.boundary_m(), add(at, unit(away), plan.standoff_m), 5.0)
        });
        if self.phase == Phase::Approach {
            if dist(p, standoff) <= 3.0 {
                self.phase = Phase::Watch;
                self.watch_since = Some(c.elapsed_s);
                self.seen_before = c.world.light.len();
            } else {
                out.helm = Some(order::waypoints(key(31, self.sides), &[standoff], plan.speed_m_s));
                out.detail = "to the light buoy".into();
                out.progress = 0.3;
                return Progress::Running;
            }
        }
        // Watching.
        let readings = self.readings(c);
        if let Some(&(seq, n, conf)) = readings.first()
            && n >= plan.agree
        {
            out.report = Some(self.report(seq, conf.max(0.5), "sequence read and confirmed"));
            return Progress::Done(format!("sequence {seq:?} read {n} times"));
        }
        let since = self.watch_since.unwrap_or(c.elapsed_s);
        if c.elapsed_s - since > plan.watch_s {
            // A quarter turn round the buoy, and watch again.
            self.sides += 1;
            let round = bearing(at, p) + std::f64::consts::FRAC_PI_2;
            self.standoff = Some(inside(&c.brief.boundary_m(), add(at, unit(round), plan.standoff_m), 5.0));
            self.phase = Phase::Approach;
            tracing::info!(readings = readings.len(), "light sequence unconfirmed: watching from another side");
            return Progress::Running;
        }
        out.helm = Some(order::observe(key(32, self.sides), at));
        out.detail = format!("watching the light buoy ({} readings)", readings.iter().map(|r| r.1).sum::<u32>());
        out.progress = 0.6;
        Progress::Running
    }

    fn fallback(&mut self, c: &Ctx<'_>) -> Option<TaskReport> {
        let best = self.readings(c).first().map(|r| r.0);
        Some(match best {
            Some(seq) => self.report(seq, 0.0, "guess: read once, not confirmed"),
            None => self.report([Colour::Red, Colour::Green, Colour::Blue], 0.0, "guess: never read"),
        })
    }
}
