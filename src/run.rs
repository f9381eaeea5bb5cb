//! One simulated run: the simulator (the judges' side: world, sensors, judge) and the onboard
//! stack under LockStep, until the mission is through or the course's run time is up.
//!
//! This is the test harness's side of the line: the summary comes from topics, what the stack
//! produced through [`SummaryNode`] and what the judges saw (the scorecard, contacts, the true
//! track) through the judges' own [`JudgeView`], the one node here that reads `sim/*`. The
//! stack's nodes do not: `stack::nodes` is given the announcement only, and a test checks no
//! node of the stack subscribes to a `sim/*` topic.

use crate::stack::{self, StackConfig};
pub use crate::summary::{Counts, Event};
use crate::summary::{SummaryHandle, SummaryNode};
use anyhow::{Result, bail};
use robotx_bus::LockStep;
use robotx_msgs::{DockEstimate, Gate, PingerEstimate, SimContact, TaskId, TaskReport, TaskState, Track, topic};
use robotx_sim::sensors::config::SensorConfig;
use robotx_sim::sensors::faults::Fault;
use robotx_sim::{Course, Environment, Scorecard, SimNode, Wind};
use robotx_sim::{JudgeView, JudgedHandle};
use std::time::{Duration, Instant};

/// What a run is.
#[derive(Clone, Debug)]
pub struct RunOptions {
    /// The course.
    pub course: Course,
    /// Simulated seconds at most (default: the course's run time).
    pub duration_s: Option<f64>,
    /// Mean wind, m/s (gusts 30 % of it).
    pub wind_m_s: f64,
    /// Seed of the weather and the sensors' noise.
    pub seed: u64,
    /// The simulator's sensors (`None`: physics and judge only, and no stack).
    pub sensors: Option<SensorConfig>,
    /// The stack.
    pub stack: StackConfig,
    /// Faults to inject besides the course's.
    pub faults: Vec<Fault>,
    /// Stop once the mission says it is through (plus a few seconds for its last report).
    pub stop_when_done: bool,
    /// Write camera frames as PNG into this directory, one every so many seconds.
    pub dump_frames: Option<(std::path::PathBuf, f64)>,
    /// Record every topic to this MCAP file (byte-identical for identical runs).
    pub record: Option<std::path::PathBuf>,
    /// Record only these topics (all when empty).
    pub record_topics: Vec<String>,
}

/// One sample of the boat's true track.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TrackPoint {
    /// Simulated time, s.
    pub time_s: f64,
    /// True position, ENU m.
    pub position: [f64; 2],
    /// The task the mission was in.
    pub task: TaskId,
}

/// Everything a run produced.
#[derive(Clone, Debug)]
pub struct RunReport {
    /// The course's name.
    pub course: String,
    /// The course's run time, s.
    pub course_run_time_s: f64,
    /// The judge's scores.
    pub scorecard: Scorecard,
    /// Simulated seconds run.
    pub simulated_s: f64,
    /// Wall seconds taken.
    pub wall_s: f64,
    /// Tasks entered and ended, in order.
    pub events: Vec<Event>,
    /// Every contact, whatever the task.
    pub contacts: Vec<SimContact>,
    /// The boat's true track, 2 Hz.
    pub track: Vec<TrackPoint>,
    /// The tracker's last tracks.
    pub tracks: Vec<Track>,
    /// Every gate the tracker found, by id (last seen).
    pub gates: Vec<Gate>,
    /// The last pinger estimate.
    pub pinger: Option<PingerEstimate>,
    /// The last valid dock fit.
    pub dock: Option<DockEstimate>,
    /// Reports sent.
    pub reports: Vec<TaskReport>,
    /// Counts: lidar feature lists, colour votes, placard frames, bearings, light sequences.
    pub counts: Counts,
    /// True when the mission said it was through.
    pub mission_done: bool,
    /// Messages written to the log, when recording.
    pub recorded: Option<u64>,
}

/// The run's node graph on `ls`: the simulator (with its sensors, the judges' side), then the
/// onboard stack built from the course's announcement alone. Returns the simulator's handle
/// and the stack's node names, in the order added.
pub fn graph(o: &RunOptions, ls: &mut LockStep) -> Result<(robotx_sim::SimHandle, Vec<String>)> {
    let (env, course) = (environment(o), course_with_faults(o));
    let brief = course.briefing(robotx_sim::JudgeConfig::default().dock_dwell_s);
    let mut names = Vec::new();
    let handle = match &o.sensors {
        None => {
            let (node, handle) = SimNode::new(&course, env)?;
            ls.add(node)?;
            handle
        }
        Some(config) => {
            let (node, handle) = SimNode::with_sensors(&course, env, config.clone(), &o.stack.calib, o.seed)?;
            ls.add(node)?;
            let mut cfg = o.stack.clone();
            cfg.sensors = stack::Sensors {
                lidar: config.enabled.lidar,
                camera: config.enabled.camera,
                hydrophones: config.enabled.hydrophones,
            };
            for n in stack::nodes(&brief, &cfg)? {
                names.push(n.name().to_owned());
                ls.add_boxed(n)?;
            }
            handle
        }
    };
    Ok((handle, names))
}

/// The weather of a run.
pub(crate) fn environment(o: &RunOptions) -> Environment {
    Environment {
        wind: Wind { mean_speed_m_s: o.wind_m_s, toward_rad: 0.6, gust_sigma_m_s: 0.3 * o.wind_m_s, gust_tau_s: 2.0 },
        current_m_s: [0.0, 0.0],
        seed: o.seed,
    }
}

/// The course with the run's extra faults.
pub(crate) fn course_with_faults(o: &RunOptions) -> Course {
    let mut course = o.course.clone();
    course.faults.extend(o.faults.iter().cloned());
    course
}

/// The judges' true track, each point marked with the task the mission was in then (the last
/// task turned `Active` before it and not yet ended).
fn labelled_track(track: &[(f64, [f64; 2])], events: &[Event]) -> Vec<TrackPoint> {
    let mut k = 0;
    let mut task = TaskId::None;
    track
        .iter()
        .map(|&(time_s, position)| {
            while k < events.len() && events[k].time_s <= time_s {
                let e = &events[k];
                task = if e.state == TaskState::Active { e.task } else { TaskId::None };
                k += 1;
            }
            TrackPoint { time_s, position, task }
        })
        .collect()
}

/// Builds the run on `ls`: the graph, the stack's summary node and the judges' view.
fn build(o: &RunOptions, ls: &mut LockStep) -> Result<(SummaryHandle, JudgedHandle)> {
    graph(o, ls)?;
    if let Some((dir, interval)) = &o.dump_frames {
        dump_frames(ls, dir, *interval)?;
    }
    let (node, seen) = SummaryNode::new();
    ls.add(node)?;
    let (node, judged) = JudgeView::new();
    ls.add(node)?;
    Ok((seen, judged))
}

/// Writes every `interval` seconds' camera frame to `dir` as `<camera>_<seconds>.png`.
fn dump_frames(ls: &mut LockStep, dir: &std::path::Path, interval: f64) -> Result<()> {
    use anyhow::Context as _;
    use robotx_msgs::PixelFormat;
    if !(interval.is_finite() && interval >= 0.0) {
        bail!("--dump-interval must be a number of seconds >= 0, got {interval}");
    }
    std::fs::create_dir_all(dir).with_context(|| format!("creating {}", dir.display()))?;
    let dir = dir.to_path_buf();
    let mut next = 0.0f64;
    ls.tap_slice::<topic::CameraFrame>(move |_, meta, pixels| {
        let t = meta.stamp.secs_f64();
        if t + 1e-9 < next || meta.format != PixelFormat::Rgb8 {
            return;
        }
        next = t + interval;
        let path = dir.join(format!("{}_{t:08.3}.png", meta.camera.as_str()));
        if let Err(e) = robotx_sim::sensors::camera::write_png(&path, meta.width, meta.height, pixels) {
            tracing::warn!(file = %path.display(), error = %e, "could not write a frame");
        }
    })?;
    Ok(())
}

/// Runs `o`, calling `progress` with each task event as it happens.
pub fn run(o: &RunOptions, mut progress: impl FnMut(&Event)) -> Result<RunReport> {
    let limit = o.duration_s.unwrap_or(o.course.announcement.run_time_s);
    if !(limit.is_finite() && limit > 0.0 && limit <= 86_400.0) {
        bail!("the run's duration must be within 0..=86400 s, got {limit}");
    }
    let mut ls = LockStep::new();
    let (seen, judged) = build(o, &mut ls)?;
    let rec = match &o.record {
        Some(p) => {
            let r = robotx_bus::log::Recorder::create(p, robotx_bus::log::RecorderOptions::deterministic())?;
            let only = (!o.record_topics.is_empty()).then_some(o.record_topics.as_slice());
            robotx_bus::log::record_lockstep_topics(&mut ls, &r.sink(), only)?;
            Some(r)
        }
        None => None,
    };
    let t0 = Instant::now();
    let mut t = 0.0;
    let mut shown = 0;
    while t < limit {
        let step = (limit - t).min(1.0);
        ls.run_for(Duration::from_secs_f64(step));
        t += step;
        if show_progress(&seen, &mut shown, &mut progress, o.stop_when_done, t) {
            break;
        }
    }
    let wall_s = t0.elapsed().as_secs_f64();
    drop(ls);
    let recorded = match rec {
        Some(r) => Some(r.finish()?.written),
        None => None,
    };
    report(o, &seen, &judged, t, wall_s, recorded)
}

/// Passes the task events seen since the last call to `progress`; true once the mission has
/// been through for a few seconds (so its last report has landed) and the run should stop.
pub(crate) fn show_progress(
    seen: &SummaryHandle,
    shown: &mut usize,
    progress: &mut impl FnMut(&Event),
    stop_when_done: bool,
    t: f64,
) -> bool {
    let s = seen.lock();
    for e in &s.events[*shown..] {
        progress(e);
    }
    *shown = s.events.len();
    stop_when_done && s.done_at.is_some_and(|d| t >= d + 3.0)
}

/// The run's report from what the stack's summary node and the judges' view saw.
pub(crate) fn report(
    o: &RunOptions,
    seen: &SummaryHandle,
    judged: &JudgedHandle,
    simulated_s: f64,
    wall_s: f64,
    recorded: Option<u64>,
) -> Result<RunReport> {
    let s = seen.snapshot();
    let j = judged.snapshot();
    let Some(score) = j.score else { bail!("the simulator published no scorecard on sim/score") };
    let track = labelled_track(&j.track, &s.events);
    Ok(RunReport {
        course: o.course.name.clone(),
        course_run_time_s: o.course.announcement.run_time_s,
        scorecard: Scorecard::from_msg(&score),
        simulated_s,
        wall_s,
        mission_done: s.done_at.is_some(),
        events: s.events,
        contacts: j.contacts,
        track,
        tracks: s.tracks,
        gates: s.gates,
        pinger: s.pinger,
        dock: s.dock,
        reports: s.reports,
        counts: s.counts,
        recorded,
    })
}

impl RunReport {
    /// True when every task scored its maximum.
    pub fn full_points(&self) -> bool {
        self.scorecard.tasks.iter().all(|t| (t.score - t.max).abs() < 1e-9)
    }
}
