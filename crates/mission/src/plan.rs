//! The mission file: a team's own choices, the order of the tasks, each task's time budget and
//! speeds (`data/missions/default.toml`, embedded as [`DEFAULT_TOML`]).
//!
//! Tasks are named by word (`"light_buoy"`), never by number, and each is a typed
//! [`TaskId`]: the paper's team typed the wrong task number at the last minute and reported a
//! guess on entering the light buoy; here a misspelt task is refused on load, naming its line.
//! Every table is optional (its defaults), unknown keys are refused, and every value is checked
//! against the range written on its field, the error naming the field and its line.

use robotx_config::{KeyLines, ParseFailure};
use robotx_msgs::TaskId;
use serde::Deserialize;
use std::path::{Path, PathBuf};

/// The default plan, embedded.
pub const DEFAULT_TOML: &str = include_str!("../../../data/missions/default.toml");

/// Why a mission file was refused.
#[derive(Debug, thiserror::Error)]
pub enum PlanError {
    /// The file could not be read.
    #[error("cannot read mission file {path}: {source}")]
    Io {
        /// The file.
        path: PathBuf,
        /// The cause.
        source: std::io::Error,
    },
    /// Not TOML, an unknown key or task name, a value of the wrong type.
    #[error("mission file does not parse: {0}")]
    Parse(ParseFailure),
    /// A value out of its range.
    #[error("mission field `{field}`{}: {message}", line.map(|l| format!(" (line {l})")).unwrap_or_default())]
    Invalid {
        /// Dotted field.
        field: String,
        /// Its line, when the plan came from a file.
        line: Option<usize>,
        /// What is wrong.
        message: String,
    },
}

/// A task's name in a mission file.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "snake_case")]
enum TaskName {
    Navigation,
    Acoustic,
    Docking,
    LightBuoy,
    Obstacles,
}

impl From<TaskName> for TaskId {
    fn from(t: TaskName) -> Self {
        match t {
            TaskName::Navigation => TaskId::Navigation,
            TaskName::Acoustic => TaskId::Acoustic,
            TaskName::Docking => TaskId::Docking,
            TaskName::LightBuoy => TaskId::LightBuoy,
            TaskName::Obstacles => TaskId::Obstacles,
        }
    }
}

/// The mission file's key of a task.
pub fn task_key(t: TaskId) -> &'static str {
    match t {
        TaskId::None => "none",
        TaskId::Navigation => "navigation",
        TaskId::Acoustic => "acoustic",
        TaskId::Docking => "docking",
        TaskId::LightBuoy => "light_buoy",
        TaskId::Obstacles => "obstacles",
    }
}

/// Task 1.
#[derive(Clone, Copy, Debug, PartialEq, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct NavigationPlan {
    /// Time budget from entering the task, s (10..=3600).
    pub budget_s: f64,
    /// Speed through the gates, m/s (0.3..=2.5).
    pub speed_m_s: f64,
}

impl Default for NavigationPlan {
    fn default() -> Self {
        Self { budget_s: 240.0, speed_m_s: 1.2 }
    }
}

/// Task 2.
#[derive(Clone, Copy, Debug, PartialEq, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct AcousticPlan {
    /// Time budget, s (10..=3600).
    pub budget_s: f64,
    /// Speed on the circle, m/s (0.3..=2.5).
    pub speed_m_s: f64,
    /// Radius of the circle round the pinger, m (8..=40).
    pub circle_radius_m: f64,
    /// Bearings fused before a report, at least (3..=200).
    pub min_bearings: u32,
    /// The 95 % ellipse's semi-major axis under which the estimate is good enough, m
    /// (0.3..=10).
    pub ellipse_m: f64,
    /// Least arc of the circle sailed before a report, rad (0..=6.3): bearings from one side
    /// only place the pinger along them.
    pub min_arc: f64,
}

impl Default for AcousticPlan {
    fn default() -> Self {
        Self { budget_s: 420.0, speed_m_s: 1.2, circle_radius_m: 18.0, min_bearings: 10, ellipse_m: 3.0, min_arc: 2.6 }
    }
}

/// Task 3.
#[derive(Clone, Copy, Debug, PartialEq, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct DockingPlan {
    /// Time budget, s (10..=3600).
    pub budget_s: f64,
    /// Speed to the dock, m/s (0.3..=2.5).
    pub speed_m_s: f64,
    /// Where the placards are read from: this far in front of the bays, m (8..=30).
    pub view_distance_m: f64,
    /// Placard readings of the target in one bay before it is chosen (1..=100).
    pub min_votes: u32,
    /// Longest wait for the placards at one viewpoint, s (5..=300).
    pub view_s: f64,
    /// Seconds held in the bay beyond the judges' dwell (0..=60).
    pub extra_dwell_s: f64,
}

impl Default for DockingPlan {
    fn default() -> Self {
        Self { budget_s: 480.0, speed_m_s: 1.2, view_distance_m: 18.0, min_votes: 3, view_s: 25.0, extra_dwell_s: 1.0 }
    }
}

/// Task 4.
#[derive(Clone, Copy, Debug, PartialEq, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct LightPlan {
    /// Time budget, s (10..=3600).
    pub budget_s: f64,
    /// Speed to the buoy, m/s (0.3..=2.5).
    pub speed_m_s: f64,
    /// Distance the sequence is watched from, m (6..=30).
    pub standoff_m: f64,
    /// Complete readings that must agree before the report (1..=10).
    pub agree: u32,
    /// Longest watch from one side before moving round the buoy, s (5..=300).
    pub watch_s: f64,
}

impl Default for LightPlan {
    fn default() -> Self {
        Self { budget_s: 240.0, speed_m_s: 1.2, standoff_m: 12.0, agree: 2, watch_s: 30.0 }
    }
}

/// Task 5.
#[derive(Clone, Copy, Debug, PartialEq, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct ObstaclePlan {
    /// Time budget, s (10..=3600).
    pub budget_s: f64,
    /// Speed across the field, m/s (0.3..=2.5).
    pub speed_m_s: f64,
    /// Where the entry gates are looked for from: this far outside the entry area's centre, m
    /// (8..=40).
    pub stage_distance_m: f64,
}

impl Default for ObstaclePlan {
    fn default() -> Self {
        Self { budget_s: 540.0, speed_m_s: 1.2, stage_distance_m: 20.0 }
    }
}

/// A whole mission file.
#[derive(Clone, Debug, PartialEq)]
pub struct MissionPlan {
    /// The tasks, in the order they are run (each at most once).
    pub order: Vec<TaskId>,
    /// Speed between tasks, m/s (0.3..=2.5).
    pub cruise_speed_m_s: f64,
    /// Task 1.
    pub navigation: NavigationPlan,
    /// Task 2.
    pub acoustic: AcousticPlan,
    /// Task 3.
    pub docking: DockingPlan,
    /// Task 4.
    pub light_buoy: LightPlan,
    /// Task 5.
    pub obstacles: ObstaclePlan,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawPlan {
    order: Vec<TaskName>,
    #[serde(default = "default_cruise")]
    cruise_speed_m_s: f64,
    #[serde(default)]
    navigation: NavigationPlan,
    #[serde(default)]
    acoustic: AcousticPlan,
    #[serde(default)]
    docking: DockingPlan,
    #[serde(default)]
    light_buoy: LightPlan,
    #[serde(default)]
    obstacles: ObstaclePlan,
}

fn default_cruise() -> f64 {
    1.4
}

impl Default for MissionPlan {
    /// The embedded plan; should it ever fail to load (its tests forbid it), the five tasks in
    /// the judges' order with every default.
    fn default() -> Self {
        Self::from_toml_str(DEFAULT_TOML).unwrap_or_else(|_| MissionPlan {
            order: vec![TaskId::Navigation, TaskId::Acoustic, TaskId::Docking, TaskId::LightBuoy, TaskId::Obstacles],
            cruise_speed_m_s: default_cruise(),
            navigation: NavigationPlan::default(),
            acoustic: AcousticPlan::default(),
            docking: DockingPlan::default(),
            light_buoy: LightPlan::default(),
            obstacles: ObstaclePlan::default(),
        })
    }
}

fn invalid(field: impl Into<String>, message: impl Into<String>) -> PlanError {
    PlanError::Invalid { field: field.into(), line: None, message: message.into() }
}

fn range(field: &str, v: f64, lo: f64, hi: f64) -> Result<(), PlanError> {
    if v.is_finite() && (lo..=hi).contains(&v) {
        Ok(())
    } else {
        Err(invalid(field, format!("is {v}, allowed: {lo}..={hi}")))
    }
}

impl MissionPlan {
    /// Parses and validates a mission file's text; errors name the field and its line.
    pub fn from_toml_str(text: &str) -> Result<Self, PlanError> {
        let raw: RawPlan = toml::from_str(text).map_err(|e| PlanError::Parse(ParseFailure::new(text, &e)))?;
        let plan = MissionPlan {
            order: raw.order.into_iter().map(TaskId::from).collect(),
            cruise_speed_m_s: raw.cruise_speed_m_s,
            navigation: raw.navigation,
            acoustic: raw.acoustic,
            docking: raw.docking,
            light_buoy: raw.light_buoy,
            obstacles: raw.obstacles,
        };
        plan.validate().map_err(|e| match e {
            PlanError::Invalid { field, message, .. } => {
                let line = KeyLines::new(text).line(&field).or_else(|| {
                    // A value inside a table: the table's own line.
                    field.rsplit_once('.').and_then(|(t, _)| KeyLines::new(text).line(t))
                });
                PlanError::Invalid { field, line, message }
            }
            e => e,
        })?;
        Ok(plan)
    }

    /// Reads, parses and validates a mission file.
    pub fn from_file(path: &Path) -> Result<Self, PlanError> {
        let text =
            std::fs::read_to_string(path).map_err(|source| PlanError::Io { path: path.to_path_buf(), source })?;
        Self::from_toml_str(&text)
    }

    /// Every value within its range; the order names each task once.
    pub fn validate(&self) -> Result<(), PlanError> {
        if self.order.is_empty() {
            return Err(invalid("order", "names no task"));
        }
        for (i, t) in self.order.iter().enumerate() {
            if self.order[..i].contains(t) {
                return Err(invalid("order", format!("names `{}` twice", task_key(*t))));
            }
        }
        range("cruise_speed_m_s", self.cruise_speed_m_s, 0.3, 2.5)?;
        let (n, a, d, l, o) = (&self.navigation, &self.acoustic, &self.docking, &self.light_buoy, &self.obstacles);
        for (field, v) in [
            ("navigation.budget_s", n.budget_s),
            ("acoustic.budget_s", a.budget_s),
            ("docking.budget_s", d.budget_s),
            ("light_buoy.budget_s", l.budget_s),
            ("obstacles.budget_s", o.budget_s),
        ] {
            range(field, v, 10.0, 3600.0)?;
        }
        for (field, v) in [
            ("navigation.speed_m_s", n.speed_m_s),
            ("acoustic.speed_m_s", a.speed_m_s),
            ("docking.speed_m_s", d.speed_m_s),
            ("light_buoy.speed_m_s", l.speed_m_s),
            ("obstacles.speed_m_s", o.speed_m_s),
        ] {
            range(field, v, 0.3, 2.5)?;
        }
        range("acoustic.circle_radius_m", a.circle_radius_m, 8.0, 40.0)?;
        range("acoustic.min_bearings", f64::from(a.min_bearings), 3.0, 200.0)?;
        range("acoustic.ellipse_m", a.ellipse_m, 0.3, 10.0)?;
        range("acoustic.min_arc", a.min_arc, 0.0, 6.3)?;
        range("docking.view_distance_m", d.view_distance_m, 8.0, 30.0)?;
        range("docking.min_votes", f64::from(d.min_votes), 1.0, 100.0)?;
        range("docking.view_s", d.view_s, 5.0, 300.0)?;
        range("docking.extra_dwell_s", d.extra_dwell_s, 0.0, 60.0)?;
        range("light_buoy.standoff_m", l.standoff_m, 6.0, 30.0)?;
        range("light_buoy.agree", f64::from(l.agree), 1.0, 10.0)?;
        range("light_buoy.watch_s", l.watch_s, 5.0, 300.0)?;
        range("obstacles.stage_distance_m", o.stage_distance_m, 8.0, 40.0)
    }

    /// The budget of `task`, s.
    pub fn budget_s(&self, task: TaskId) -> f64 {
        match task {
            TaskId::Navigation => self.navigation.budget_s,
            TaskId::Acoustic => self.acoustic.budget_s,
            TaskId::Docking => self.docking.budget_s,
            TaskId::LightBuoy => self.light_buoy.budget_s,
            TaskId::Obstacles => self.obstacles.budget_s,
            TaskId::None => 0.0,
        }
    }

    /// What would go wrong with this plan on a course announced as `b`: a task of the plan not
    /// on the course, a budget longer than the judges' limit (the task would end with its
    /// report refused), the budgets together longer than the run.
    pub fn check_against(&self, b: &robotx_msgs::Briefing) -> Vec<String> {
        let mut problems = Vec::new();
        let mut total = 0.0;
        for &t in &self.order {
            let key = task_key(t);
            match b.task(t) {
                None => problems.push(format!("`{key}` is not on course {}", b.course)),
                Some(brief) if self.budget_s(t) > brief.time_limit_s => problems.push(format!(
                    "`{key}.budget_s` is {} s, longer than the judges' limit of {} s",
                    self.budget_s(t),
                    brief.time_limit_s
                )),
                Some(_) => {}
            }
            total += self.budget_s(t);
        }
        if total > b.run_time_s {
            problems.push(format!("the budgets add up to {total} s, longer than the {} s run", b.run_time_s));
        }
        problems
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_default_plan_loads_and_names_every_task_once() {
        let p = MissionPlan::from_toml_str(DEFAULT_TOML).unwrap();
        assert_eq!(p.order.len(), 5);
        assert_eq!(p, MissionPlan::default());
        for t in [TaskId::Navigation, TaskId::Acoustic, TaskId::Docking, TaskId::LightBuoy, TaskId::Obstacles] {
            assert!(p.order.contains(&t), "{t:?}");
        }
    }

    #[test]
    fn a_bad_plan_is_refused_naming_the_field_and_line() {
        // A task by number, or misspelt: the paper's accident, refused at load.
        let e = MissionPlan::from_toml_str("order = [4]").unwrap_err().to_string();
        assert!(e.contains("line 1") && e.contains("order"), "{e}");
        let e = MissionPlan::from_toml_str("order = [\"navigation\",\n \"light\"]").unwrap_err().to_string();
        assert!(e.contains("line 2") && e.contains("light"), "{e}");
        let e = MissionPlan::from_toml_str("order = [\"docking\", \"docking\"]").unwrap_err().to_string();
        assert!(e.contains("twice"), "{e}");
        let e = MissionPlan::from_toml_str("order = []").unwrap_err().to_string();
        assert!(e.contains("no task"), "{e}");
        let text = "order = [\"acoustic\"]\n\n[acoustic]\nbudget_s = 100.0\ncircle_radius_m = 2.0\n";
        let e = MissionPlan::from_toml_str(text).unwrap_err().to_string();
        assert!(e.contains("acoustic.circle_radius_m") && e.contains("line 5") && e.contains("8..=40"), "{e}");
        let e = MissionPlan::from_toml_str("order = [\"acoustic\"]\n[acoustic]\nbudget = 3\n").unwrap_err().to_string();
        assert!(e.contains("budget") && e.contains("line 3"), "{e}");
        let e = MissionPlan::from_toml_str("order = [\"acoustic\"]\ncruise_speed_m_s = nan\n").unwrap_err().to_string();
        assert!(e.contains("cruise_speed_m_s"), "{e}");
        for text in ["", "order = \"navigation\"", "[[[", "\u{feff}order = [\"obstacles\"]\nx = 1"] {
            assert!(MissionPlan::from_toml_str(text).is_err(), "{text:?}");
        }
    }

    #[test]
    fn a_plan_is_checked_against_the_announcement() {
        let mut b = robotx_msgs::Briefing { run_time_s: 1200.0, ..Default::default() };
        b.tasks
            .push(robotx_msgs::TaskBrief { task: TaskId::Navigation, time_limit_s: 300.0, ..Default::default() })
            .unwrap();
        let mut p = MissionPlan { order: vec![TaskId::Navigation, TaskId::Docking], ..Default::default() };
        p.navigation.budget_s = 400.0;
        let problems = p.check_against(&b);
        assert_eq!(problems.len(), 2, "{problems:?}");
        assert!(problems[0].contains("navigation.budget_s") && problems[1].contains("docking"), "{problems:?}");
    }
}
