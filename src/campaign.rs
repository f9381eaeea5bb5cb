//! A campaign: the whole course on many random courses, across the cores, as a team runs the
//! night before a competition. Each course is one [`crate::run`] with its own LockStep on its
//! own thread (a run is single-threaded and deterministic, so the results do not depend on how
//! many run at once); the camera renders on one thread per run when several run together.

use crate::run::{self, RunOptions, RunReport};
use crate::stack::StackConfig;
use anyhow::{Context as _, Result};
use robotx_sim::Course;
use robotx_sim::sensors::config::SensorConfig;
use std::fmt::Write as _;
use std::path::Path;
use std::sync::Mutex;
use std::sync::atomic::{AtomicUsize, Ordering};

/// The task keys, in the scorecard's order.
pub const TASKS: [&str; 5] = ["navigation", "acoustic", "docking", "light_buoy", "obstacles"];

/// One course's result.
#[derive(Clone, Debug, PartialEq)]
pub struct CourseResult {
    /// The course's seed.
    pub seed: u64,
    /// Per task (in [`TASKS`] order): score, maximum, contacts.
    pub tasks: Vec<(f64, f64, u32)>,
    /// Contacts of the whole run, with any object.
    pub contacts: usize,
    /// Simulated and wall seconds.
    pub simulated_s: f64,
    /// Wall seconds.
    pub wall_s: f64,
    /// Why the run could not be made, if it could not.
    pub error: Option<String>,
    /// The scorecard's notes of the tasks short of full points.
    pub notes: Vec<String>,
}

impl CourseResult {
    fn from_report(seed: u64, r: &RunReport) -> Self {
        let tasks = TASKS
            .iter()
            .map(|k| {
                r.scorecard.tasks.iter().find(|t| t.task == *k).map_or((0.0, 0.0, 0), |t| (t.score, t.max, t.contacts))
            })
            .collect();
        let notes = r
            .scorecard
            .tasks
            .iter()
            .filter(|t| (t.score - t.max).abs() > 1e-9)
            .map(|t| format!("{}: {}", t.task, t.notes.join("; ")))
            .collect();
        Self {
            seed,
            tasks,
            contacts: r.contacts.len(),
            simulated_s: r.simulated_s,
            wall_s: r.wall_s,
            error: None,
            notes,
        }
    }

    /// Every task at full points.
    pub fn full(&self) -> bool {
        self.error.is_none() && self.tasks.iter().all(|t| (t.0 - t.1).abs() < 1e-9)
    }
}

/// What to run.
#[derive(Clone, Debug)]
pub struct CampaignOptions {
    /// The seeds of the random courses.
    pub seeds: std::ops::Range<u64>,
    /// Courses run at once.
    pub jobs: usize,
    /// Mean wind, m/s.
    pub wind_m_s: f64,
    /// The simulator's sensors.
    pub sensors: SensorConfig,
    /// The stack.
    pub stack: StackConfig,
}

/// Runs the campaign; `progress(done, total, result)` after each course, from the worker that
/// ran it.
pub fn run_campaign(o: &CampaignOptions, progress: impl Fn(usize, usize, &CourseResult) + Sync) -> Vec<CourseResult> {
    let seeds: Vec<u64> = o.seeds.clone().collect();
    let next = AtomicUsize::new(0);
    let done = AtomicUsize::new(0);
    let results = Mutex::new(Vec::with_capacity(seeds.len()));
    let mut sensors = o.sensors.clone();
    if o.jobs > 1 {
        sensors.camera.threads = 1;
    }
    std::thread::scope(|s| {
        for _ in 0..o.jobs.max(1) {
            s.spawn(|| {
                loop {
                    let i = next.fetch_add(1, Ordering::Relaxed);
                    let Some(&seed) = seeds.get(i) else { break };
                    let opts = RunOptions {
                        course: Course::random(seed),
                        duration_s: None,
                        wind_m_s: o.wind_m_s,
                        // The weather and the noise from the course's seed: a seed names a run.
                        seed,
                        sensors: Some(sensors.clone()),
                        stack: o.stack.clone(),
                        faults: Vec::new(),
                        stop_when_done: true,
                        dump_frames: None,
                        record: None,
                        record_topics: Vec::new(),
                    };
                    let r = match run::run(&opts, |_| {}) {
                        Ok(r) => CourseResult::from_report(seed, &r),
                        Err(e) => CourseResult {
                            seed,
                            tasks: vec![(0.0, 0.0, 0); TASKS.len()],
                            contacts: 0,
                            simulated_s: 0.0,
                            wall_s: 0.0,
                            error: Some(format!("{e:#}")),
                            notes: Vec::new(),
                        },
                    };
                    let n = done.fetch_add(1, Ordering::Relaxed) + 1;
                    progress(n, seeds.len(), &r);
                    if let Ok(mut v) = results.lock() {
                        v.push(r);
                    }
                }
            });
        }
    });
    let mut v = results.into_inner().unwrap_or_else(|p| p.into_inner());
    v.sort_by_key(|r| r.seed);
    v
}

/// Per task: the share of courses at full points, the mean score of the maximum, contacts;
/// and the whole course's line.
pub fn table(results: &[CourseResult]) -> String {
    let n = results.len().max(1) as f64;
    let mut s = String::new();
    let _ = writeln!(s, "{:<12} {:>10} {:>12} {:>9}", "task", "full pts", "mean score", "contacts");
    let mut all_tasks = (0usize, 0usize);
    for (k, key) in TASKS.iter().enumerate() {
        let full = results.iter().filter(|r| r.error.is_none() && (r.tasks[k].0 - r.tasks[k].1).abs() < 1e-9).count();
        let mean: f64 = results.iter().map(|r| r.tasks[k].0).sum::<f64>() / n;
        let max = results.iter().map(|r| r.tasks[k].1).fold(0.0, f64::max);
        let contacts: u32 = results.iter().map(|r| r.tasks[k].2).sum();
        all_tasks.0 += full;
        all_tasks.1 += results.len();
        let _ = writeln!(s, "{key:<12} {:>9.1}% {:>6.2}/{:<5.0} {contacts:>9}", 100.0 * full as f64 / n, mean, max);
    }
    let full = results.iter().filter(|r| r.full()).count();
    let clean = results.iter().filter(|r| r.error.is_none() && r.contacts == 0).count();
    let _ = writeln!(
        s,
        "all tasks: {:.1}% at full points; courses at full points: {full} of {}; courses with no contact: {clean} of {}",
        100.0 * all_tasks.0 as f64 / all_tasks.1.max(1) as f64,
        results.len(),
        results.len()
    );
    s
}

/// The results as CSV, one course a line: seed, then each task's score, maximum and contacts,
/// then the run's contacts, full points, simulated and wall seconds, and any error.
pub fn write_csv(results: &[CourseResult], path: &Path) -> Result<()> {
    let mut s = String::from("seed");
    for k in TASKS {
        let _ = write!(s, ",{k}_score,{k}_max,{k}_contacts");
    }
    s.push_str(",contacts,full_points,simulated_s,wall_s,error\n");
    for r in results {
        let _ = write!(s, "{}", r.seed);
        for t in &r.tasks {
            let _ = write!(s, ",{},{},{}", t.0, t.1, t.2);
        }
        let err = r.error.as_deref().unwrap_or("").replace(['"', '\n', ','], " ");
        let _ = writeln!(s, ",{},{},{:.1},{:.2},{err}", r.contacts, r.full(), r.simulated_s, r.wall_s);
    }
    std::fs::write(path, s).with_context(|| format!("writing {}", path.display()))
}
