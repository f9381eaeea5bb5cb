//! The mission file: a team's own choices, the order of the tasks, each task's time budget and
//! speeds (`data/missions/default.toml`, embedded as [`DEFAULT_TOML`]).
//!
//! Tasks are named by word (`"light_buoy"`), never by number, and each is a typed
//! [`TaskId`]: the paper's team typed the wrong task number at the last minute and reported a
//! guess on entering the light buoy; here a misspelt task is refused on load, naming its line.
//! Loaded by [`robotx_config::Config`]: every table and key is optional (its default) save
//! `order`, the one choice a plan must make; unknown keys are refused; every value is checked
//! against the range its field names, the error naming the field and its line.

use robotx_config::{Checks, Config, Range};
use robotx_msgs::TaskId;
use serde::Deserialize;

/// The default plan, embedded.
pub const DEFAULT_TOML: &str = include_str!("../../../data/missions/default.toml");

/// Why a mission file was refused.
pub type PlanError = robotx_config::ConfigError;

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
    /// Time budget from entering the task, s (range [`MissionPlan::BUDGET_S`]).
    pub budget_s: f64,
    /// Speed through the gates, m/s (range [`MissionPlan::SPEED_M_S`]).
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
    /// Time budget, s (range [`MissionPlan::BUDGET_S`]).
    pub budget_s: f64,
    /// Speed on the circle, m/s (range [`MissionPlan::SPEED_M_S`]).
    pub speed_m_s: f64,
    /// Radius of the circle round the pinger, m (range [`Self::CIRCLE_RADIUS_M`]).
    pub circle_radius_m: f64,
    /// Bearings fused before a report, at least (range [`Self::MIN_BEARINGS`]).
    pub min_bearings: u32,
    /// The 95 % ellipse's semi-major axis under which the estimate is good enough, m (range
    /// [`Self::ELLIPSE_M`]).
    pub ellipse_m: f64,
    /// Least arc of the circle sailed before a report, rad (range [`Self::MIN_ARC`]): bearings
    /// from one side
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
    /// Time budget, s (range [`MissionPlan::BUDGET_S`]).
    pub budget_s: f64,
    /// Speed to the dock, m/s (range [`MissionPlan::SPEED_M_S`]).
    pub speed_m_s: f64,
    /// Where the placards are read from: this far in front of the bays, m (range
    /// [`Self::VIEW_DISTANCE_M`]).
    pub view_distance_m: f64,
    /// Placard readings of the target in one bay before it is chosen (range [`Self::MIN_VOTES`]).
    pub min_votes: u32,
    /// Longest wait for the placards at one viewpoint, s (range [`Self::VIEW_S`]).
    pub view_s: f64,
    /// Seconds held in the bay beyond the judges' dwell (range [`Self::EXTRA_DWELL_S`]).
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
    /// Time budget, s (range [`MissionPlan::BUDGET_S`]).
    pub budget_s: f64,
    /// Speed to the buoy, m/s (range [`MissionPlan::SPEED_M_S`]).
    pub speed_m_s: f64,
    /// Distance the sequence is watched from, m (range [`Self::STANDOFF_M`]).
    pub standoff_m: f64,
    /// Complete readings that must agree before the report (range [`Self::AGREE`]).
    pub agree: u32,
    /// Longest watch from one side before moving round the buoy, s (range [`Self::WATCH_S`]).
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
    /// Time budget, s (range [`MissionPlan::BUDGET_S`]).
    pub budget_s: f64,
    /// Speed across the field, m/s (range [`MissionPlan::SPEED_M_S`]).
    pub speed_m_s: f64,
    /// Where the entry gates are looked for from: this far outside the entry area's centre, m
    /// (range [`Self::STAGE_DISTANCE_M`]).
    pub stage_distance_m: f64,
}

impl Default for ObstaclePlan {
    fn default() -> Self {
        Self { budget_s: 540.0, speed_m_s: 1.2, stage_distance_m: 20.0 }
    }
}

/// A whole mission file.
#[derive(Clone, Debug, PartialEq, Deserialize)]
#[serde(from = "RawPlan")]
pub struct MissionPlan {
    /// The tasks, in the order they are run (each at most once).
    pub order: Vec<TaskId>,
    /// Speed between tasks, m/s (range [`Self::SPEED_M_S`]).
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

impl From<RawPlan> for MissionPlan {
    fn from(raw: RawPlan) -> Self {
        MissionPlan {
            order: raw.order.into_iter().map(TaskId::from).collect(),
            cruise_speed_m_s: raw.cruise_speed_m_s,
            navigation: raw.navigation,
            acoustic: raw.acoustic,
            docking: raw.docking,
            light_buoy: raw.light_buoy,
            obstacles: raw.obstacles,
        }
    }
}

impl AcousticPlan {
    /// Range of [`Self::circle_radius_m`], m.
    pub const CIRCLE_RADIUS_M: Range = Range::new(8.0, 40.0);
    /// Range of [`Self::min_bearings`].
    pub const MIN_BEARINGS: Range = Range::new(3.0, 200.0);
    /// Range of [`Self::ellipse_m`], m.
    pub const ELLIPSE_M: Range = Range::new(0.3, 10.0);
    /// Range of [`Self::min_arc`], rad.
    pub const MIN_ARC: Range = Range::new(0.0, 6.3);
}

impl DockingPlan {
    /// Range of [`Self::view_distance_m`], m.
    pub const VIEW_DISTANCE_M: Range = Range::new(8.0, 30.0);
    /// Range of [`Self::min_votes`].
    pub const MIN_VOTES: Range = Range::new(1.0, 100.0);
    /// Range of [`Self::view_s`], s.
    pub const VIEW_S: Range = Range::new(5.0, 300.0);
    /// Range of [`Self::extra_dwell_s`], s.
    pub const EXTRA_DWELL_S: Range = Range::new(0.0, 60.0);
}

impl LightPlan {
    /// Range of [`Self::standoff_m`], m.
    pub const STANDOFF_M: Range = Range::new(6.0, 30.0);
    /// Range of [`Self::agree`].
    pub const AGREE: Range = Range::new(1.0, 10.0);
    /// Range of [`Self::watch_s`], s.
    pub const WATCH_S: Range = Range::new(5.0, 300.0);
}

impl ObstaclePlan {
    /// Range of [`Self::stage_distance_m`], m.
    pub const STAGE_DISTANCE_M: Range = Range::new(8.0, 40.0);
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

impl MissionPlan {
    /// Range of every task's budget, s.
    pub const BUDGET_S: Range = Range::new(10.0, 3600.0);
    /// Range of every speed, m/s.
    pub const SPEED_M_S: Range = Range::new(0.3, 2.5);
}

impl Config for MissionPlan {
    const NAME: &'static str = "mission plan";

    /// Every value within its range; the order names each task once.
    fn check(&self, c: &mut Checks) {
        if self.order.is_empty() {
            c.refuse("order", "names no task");
        }
        for (i, t) in self.order.iter().enumerate() {
            if self.order[..i].contains(t) {
                c.refuse(&format!("order[{i}]"), format!("names `{}` twice", task_key(*t)));
            }
        }
        c.range("cruise_speed_m_s", self.cruise_speed_m_s, Self::SPEED_M_S);
        let (n, a, d, l, o) = (&self.navigation, &self.acoustic, &self.docking, &self.light_buoy, &self.obstacles);
        for (task, budget_s, speed_m_s) in [
            ("navigation", n.budget_s, n.speed_m_s),
            ("acoustic", a.budget_s, a.speed_m_s),
            ("docking", d.budget_s, d.speed_m_s),
            ("light_buoy", l.budget_s, l.speed_m_s),
            ("obstacles", o.budget_s, o.speed_m_s),
        ] {
            c.under(task, |c| {
                c.range("budget_s", budget_s, Self::BUDGET_S);
                c.range("speed_m_s", speed_m_s, Self::SPEED_M_S);
            });
        }
        c.under("acoustic", |c| {
            c.range("circle_radius_m", a.circle_radius_m, AcousticPlan::CIRCLE_RADIUS_M);
            c.range("min_bearings", a.min_bearings, AcousticPlan::MIN_BEARINGS);
            c.range("ellipse_m", a.ellipse_m, AcousticPlan::ELLIPSE_M);
            c.range("min_arc", a.min_arc, AcousticPlan::MIN_ARC);
        });
        c.under("docking", |c| {
            c.range("view_distance_m", d.view_distance_m, DockingPlan::VIEW_DISTANCE_M);
            c.range("min_votes", d.min_votes, DockingPlan::MIN_VOTES);
            c.range("view_s", d.view_s, DockingPlan::VIEW_S);
            c.range("extra_dwell_s", d.extra_dwell_s, DockingPlan::EXTRA_DWELL_S);
        });
        c.under("light_buoy", |c| {
            c.range("standoff_m", l.standoff_m, LightPlan::STANDOFF_M);
            c.range("agree", l.agree, LightPlan::AGREE);
            c.range("watch_s", l.watch_s, LightPlan::WATCH_S);
        });
        c.range("obstacles.stage_distance_m", o.stage_distance_m, ObstaclePlan::STAGE_DISTANCE_M);
    }
}

impl MissionPlan {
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
        let e = MissionPlan::from_toml_str("order = [\"docking\",\n \"docking\"]").unwrap_err();
        assert!(e.reason.contains("twice") && e.line == Some(2) && e.field.as_deref() == Some("order[1]"), "{e}");
        let e = MissionPlan::from_toml_str("order = []").unwrap_err().to_string();
        assert!(e.contains("no task"), "{e}");
        let text = "order = [\"acoustic\"]\n\n[acoustic]\nbudget_s = 100.0\ncircle_radius_m = 2.0\n";
        let e = MissionPlan::from_toml_str(text).unwrap_err().to_string();
        assert!(e.contains("acoustic.circle_radius_m") && e.contains("line 5") && e.contains("8..=40"), "{e}");
        let e = MissionPlan::from_toml_str("order = [\"acoustic\"]\n[acoustic]\nbudget = 3\n").unwrap_err();
        assert_eq!((e.line, e.field.as_deref()), (Some(3), Some("acoustic.budget")), "{e}");
        // A value left at its default is refused at its table.
        let e = MissionPlan::from_toml_str("order = [\"acoustic\"]\n[light_buoy]\nstandoff_m = 6.0\nwatch_s = 1.0\n")
            .unwrap_err();
        assert_eq!((e.line, e.field.as_deref()), (Some(4), Some("light_buoy.watch_s")), "{e}");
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
