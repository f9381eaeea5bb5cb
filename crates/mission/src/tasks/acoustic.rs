//! Task 2: locate the pinger; report its position and the colour of the buoy closest to it.
//!
//! The hydrophone T is a line of three across the boat and a stem forward: the line resolves
//! bearings well off the bow and stern, where at 40 kHz (`k d` near pi) it cannot tell bow from
//! stern; the stem settles that only roughly. So the pattern is a circle round the pinger: on
//! it the pinger stays abeam, away from the ambiguous bow and stern, and the bearings come from
//! every side, which pins the position down in both directions (bearings from one side place it
//! only along them).
//!
//! - **Circle**: round the area's centre at `circle_radius_m`, then round the filter's
//!   estimate once it lies in the area; a new centre only when the estimate moves by more than
//!   3 m, so the helm is not re-ordered every bearing.
//! - **Report**: once the estimate has `min_bearings`, its 95 % ellipse is under `ellipse_m`,
//!   the circle has covered `min_arc`, and the buoy nearest the estimate has a decided colour.
//!   If the colour is all that is missing, the boat goes to look at that buoy.
//! - **Fallback**: the estimate as it is (or the area's centre) and the nearest buoy's colour,
//!   as a guess.

use super::{Ctx, Orders, Progress, TaskMachine};
use crate::order::{self, add, bearing, dist, inside, key, unit};
use robotx_acoustic::fusion::ellipse::semi_major_95;
use robotx_msgs::{Colour, FixedStr, Point2, TaskId, TaskReport, wrap_pi};

/// The circle's points.
const POINTS: usize = 12;
/// A buoy further than this from the estimate is not the pinger's, m.
const NEAREST_MAX_M: f64 = 12.0;
/// Least colour confidence to report a colour.
const COLOUR_CONFIDENCE: f32 = 0.6;

/// The machine.
#[derive(Debug, Default)]
pub struct Acoustic {
    centre: Option<[f64; 2]>,
    legs: u64,
    /// The angles round the centre the boat has been at since the circle began, rad.
    arc: Option<(f64, f64, f64)>,
    looking: Option<(u32, f64)>,
}

impl Acoustic {
    /// A machine at the start.
    pub fn new() -> Self {
        Self::default()
    }

    /// The buoy nearest `p` and its colour, if decided.
    fn nearest(c: &Ctx<'_>, p: [f64; 2]) -> Option<(u32, [f64; 2], Colour, f32)> {
        c.world
            .tracks
            .iter()
            .filter(|t| t.size <= 3.0 && dist(t.position, p) <= NEAREST_MAX_M)
            .min_by(|a, b| dist(a.position, p).total_cmp(&dist(b.position, p)))
            .map(|t| (t.id, t.position, t.colour, t.colour_confidence))
    }

    fn report(c: &Ctx<'_>, at: [f64; 2], colour: Colour, confidence: f32, text: &str) -> TaskReport {
        let (lat, lon) = c.brief.origin.to_geodetic(at[0], at[1]);
        TaskReport {
            task: TaskId::Acoustic,
            position: Point2 { x: at[0], y: at[1] },
            lat_deg: lat,
            lon_deg: lon,
            colour,
            confidence,
            text: FixedStr::truncated(text),
            ..Default::default()
        }
    }

    /// Sweeps the arc covered round the current centre with the boat at `p`.
    fn cover(&mut self, centre: [f64; 2], p: [f64; 2]) -> f64 {
        let a = bearing(centre, p);
        let (first, lo, hi) = *self.arc.get_or_insert((a, 0.0, 0.0));
        let off = wrap_pi(a - first);
        let (lo, hi) = (lo.min(off), hi.max(off));
        self.arc = Some((first, lo, hi));
        hi - lo
    }
}

impl TaskMachine for Acoustic {
    fn task(&self) -> TaskId {
        TaskId::Acoustic
    }

    fn step(&mut self, c: &Ctx<'_>, out: &mut Orders) -> Progress {
        let plan = c.plan.acoustic;
        let area = c.area(TaskId::Acoustic);
        let p = c.position();
        let est = c.world.pinger.filter(|e| e.position.x.is_finite() && e.position.y.is_finite());
        let estimate = est.map(|e| [e.position.x, e.position.y]);
        // The circle's centre: the estimate once it is in the area, else the area's centre.
        let want = match (estimate, est) {
            (Some(q), Some(e)) if e.bearings >= 3 && area.distance(q) < 5.0 => q,
            _ => area.centroid(),
        };
        if self.centre.is_none_or(|c0| dist(c0, want) > 3.0) {
            self.centre = Some(want);
            self.legs += 1;
            self.arc = None;
        }
        let centre = self.centre.unwrap_or(want);
        let arc = if dist(p, centre) < plan.circle_radius_m + 6.0 { self.cover(centre, p) } else { 0.0 };
        let semi = est.map_or(f64::INFINITY, |e| semi_major_95(e.covariance));
        let good =
            est.is_some_and(|e| e.bearings >= plan.min_bearings) && semi <= plan.ellipse_m && arc >= plan.min_arc;
        out.progress = (arc / plan.min_arc.max(0.1)).min(1.0) as f32 * 0.8;
        if good && let Some(q) = estimate {
            match Self::nearest(c, q) {
                Some((_, _, colour, conf)) if colour != Colour::Unknown && conf >= COLOUR_CONFIDENCE => {
                    let n = est.map_or(0, |e| e.bearings);
                    out.report = Some(Self::report(c, q, colour, conf, "pinger and closest buoy"));
                    return Progress::Done(format!(
                        "pinger at ({:.1}, {:.1}) from {n} bearings, 95 % ellipse {semi:.1} m; closest buoy {colour:?}",
                        q[0], q[1]
                    ));
                }
                Some((id, at, _, _)) => {
                    // Only the colour is missing: look at the buoy from a few metres.
                    let since = match self.looking {
                        Some((i, t)) if i == id => t,
                        _ => {
                            self.looking = Some((id, c.elapsed_s));
                            c.elapsed_s
                        }
                    };
                    let view = inside(&c.boundary(), add(at, unit(bearing(at, p)), 8.0), 5.0);
                    let k = key(41, u64::from(id));
                    out.helm = Some(if dist(p, view) > 3.0 && c.elapsed_s - since < 60.0 {
                        order::waypoints(k, &[view], plan.speed_m_s)
                    } else {
                        order::observe(key(42, u64::from(id)), at)
                    });
                    out.detail = format!("looking at the buoy nearest the pinger (track {id})");
                    return Progress::Running;
                }
                None => {}
            }
        }
        // The circle, from the point nearest the boat, counter-clockwise, one and a half turns.
        let r = plan.circle_radius_m;
        let a0 = bearing(centre, p);
        let boundary = c.boundary();
        let pts: Vec<[f64; 2]> = (1..=POINTS * 3 / 2)
            .map(|k| {
                let a = a0 + k as f64 * std::f64::consts::TAU / POINTS as f64;
                inside(&boundary, add(centre, unit(a), r), 5.0)
            })
            .collect();
        out.helm = Some(order::waypoints(key(40, self.legs), &pts, plan.speed_m_s));
        out.detail = match est {
            Some(e) => format!("circling the pinger: {} bearings, 95 % ellipse {semi:.1} m", e.bearings),
            None => "circling the area for bearings".into(),
        };
        Progress::Running
    }

    fn fallback(&mut self, c: &Ctx<'_>) -> Option<TaskReport> {
        let area = c.area(TaskId::Acoustic);
        let at = c.world.pinger.map(|e| [e.position.x, e.position.y]).unwrap_or_else(|| area.centroid());
        let colour = Self::nearest(c, at).map_or(Colour::Unknown, |n| n.2);
        Some(Self::report(c, at, colour, 0.0, "guess: the estimate as it stood"))
    }
}
