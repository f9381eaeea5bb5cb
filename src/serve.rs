//! `robotx sim --serve`: the simulator alone, at wall-clock speed or a set multiple of it, for a
//! stack in another process (`robotx run`) over iceoryx2.
//!
//! The world, its sensors and the judge run under LockStep as in `robotx sim`, so the
//! simulator itself stays deterministic; the loop paces LockStep against the wall (sleeping
//! when ahead, counting when it falls behind), and the [`BridgeNode`] carries the drivers'
//! topics out and the stack's thrust, reports and status back. The judges score from what
//! they see, as in every run.

use crate::bridge::BridgeNode;
use crate::run::{RunOptions, RunReport, course_with_faults, environment, report, show_progress};
use crate::summary::{Event, SummaryNode};
use anyhow::{Context as _, Result, bail};
use robotx_bus::{BusConfig, LockStep};
use robotx_robocommand::{Judges, JudgesConfig};
use robotx_sim::{JudgeView, SimNode};
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant};

/// A served run.
#[derive(Clone, Debug)]
pub struct ServeOptions {
    /// The course, weather, sensors and duration, as for `robotx sim` (the stack part is unused:
    /// the stack runs in the other process; its calibration is the simulator's).
    pub run: RunOptions,
    /// Simulated seconds per wall second (1: real time).
    pub speed: f64,
    /// The run's bus.
    pub bus: BusConfig,
    /// The judges on RoboCommand (broker host and port): the course goes out as the retained
    /// course message and the judge scores the task reports received there. `None`: the
    /// briefing goes out on `mission/briefing` and reports come on `mission/report`.
    pub robocommand: Option<(String, u16)>,
}

/// Wall seconds the simulator may fall behind its pace before it says so.
const BEHIND_WARN_S: f64 = 0.5;

/// How a served run went, besides its report.
#[derive(Clone, Copy, Debug, Default)]
pub struct Pacing {
    /// Steps that ended later than their wall-clock time by more than [`BEHIND_WARN_S`].
    pub late_steps: u64,
    /// The most the simulator fell behind its pace, s.
    pub max_behind_s: f64,
    /// Thrust commands that came from the stack.
    pub thrust_received: u64,
    /// Samples dropped on the way to the bus.
    pub dropped: u64,
    /// The judges' RoboCommand counters, when the run was judged over it.
    pub robocommand: Option<robotx_robocommand::Counts>,
    /// Heartbeats the judges accepted over RoboCommand.
    pub heartbeats: u64,
}

/// Runs `o` until the mission is through, the duration is up or `stop` is set.
pub fn serve(o: &ServeOptions, stop: &AtomicBool, mut progress: impl FnMut(&Event)) -> Result<(RunReport, Pacing)> {
    if !(o.speed.is_finite() && robotx_bus::clock::RATE_RANGE.contains(&o.speed)) {
        bail!(
            "--speed must be within {}..={}, got {}",
            robotx_bus::clock::RATE_RANGE.start(),
            robotx_bus::clock::RATE_RANGE.end(),
            o.speed
        );
    }
    let r = &o.run;
    let limit = r.duration_s.unwrap_or(r.course.announcement.run_time_s);
    if !(limit.is_finite() && limit > 0.0 && limit <= 86_400.0) {
        bail!("the run's duration must be within 0..=86400 s, got {limit}");
    }
    let Some(sensors) = &r.sensors else { bail!("a served run needs the simulated sensors (the stack has no other)") };
    let mut ls = LockStep::new();
    let (env, course) = (environment(r), course_with_faults(r));
    let (mut sim, _handle) = SimNode::with_sensors(&course, env, sensors.clone(), &r.stack.calib, r.seed)?;
    sim.set_announce(o.robocommand.is_none());
    ls.add(sim)?;
    let (bridge, stats) = BridgeNode::new(&o.bus, o.speed, o.robocommand.is_none())?;
    let inject = bridge.injector();
    ls.add(bridge)?;
    let brief = course.briefing(robotx_sim::JudgeConfig::default().dock_dwell_s);
    let judges = match &o.robocommand {
        Some((host, port)) => {
            let j = Judges::connect(JudgesConfig::new(host.clone(), *port))
                .with_context(|| format!("the judges connecting to RoboCommand at {host}:{port}"))?;
            j.publish_course(&robotx_robocommand::convert::course_from_briefing(&brief)?);
            tracing::info!(broker = %format!("{host}:{port}"), course = brief.course.as_str(), "course announced on RoboCommand");
            Some(j)
        }
        None => None,
    };
    let mut judged_reports = 0usize;
    let (node, seen) = SummaryNode::new();
    ls.add(node)?;
    let (node, judged) = JudgeView::new();
    ls.add(node)?;

    let step = Duration::from_millis(10);
    let t0 = Instant::now();
    let mut pacing = Pacing::default();
    let (mut t, mut shown, mut next_progress) = (0.0f64, 0usize, 1.0f64);
    while t < limit && !stop.load(Ordering::Relaxed) {
        ls.run_for(step);
        t += step.as_secs_f64();
        let due = t / o.speed;
        let wall = t0.elapsed().as_secs_f64();
        if wall < due {
            std::thread::sleep(Duration::from_secs_f64(due - wall));
        } else if wall - due > BEHIND_WARN_S {
            if pacing.late_steps == 0 {
                tracing::warn!(behind_s = wall - due, "the simulator cannot keep its pace");
            }
            pacing.late_steps += 1;
        }
        pacing.max_behind_s = pacing.max_behind_s.max(wall - due);
        if t + 1e-9 >= next_progress {
            next_progress += 1.0;
            // The judges' reports from RoboCommand, once a simulated second.
            if let Some(j) = &judges {
                let v = j.view();
                for r in &v.task_reports[judged_reports.min(v.task_reports.len())..] {
                    match robotx_robocommand::convert::task_report_from_proto(&r.report, &brief.origin) {
                        Ok(rep) => {
                            inject.report(rep);
                        }
                        Err(e) => {
                            tracing::warn!(team = r.team, seq = r.seq, error = %e, "a task report the judge cannot read")
                        }
                    }
                }
                judged_reports = v.task_reports.len();
                pacing.robocommand = Some(v.counts);
                pacing.heartbeats = v.heartbeats.len() as u64;
            }
            if show_progress(&seen, &mut shown, &mut progress, r.stop_when_done, t) {
                break;
            }
        }
    }
    let wall_s = t0.elapsed().as_secs_f64();
    drop(ls);
    drop(judges);
    // The bridge has left the bus: its shared memory goes once the stack has left too.
    o.bus.cleanup_if_unused();
    pacing.thrust_received = stats.thrust.load(Ordering::Relaxed);
    pacing.dropped = stats.dropped.load(Ordering::Relaxed);
    Ok((report(r, &seen, &judged, t, wall_s, None)?, pacing))
}
