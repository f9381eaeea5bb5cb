//! The judge's result: one line per task, a total, printable as a table and serialisable to JSON
//! as `{"tasks": [{"task", "name", "score", "max", "contacts", "notes"}, ...], "total", "max_total"}`.

use robotx_msgs::TaskId;
use serde::Serialize;
use std::fmt;

/// One task's score.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct TaskScore {
    /// The task's key: `navigation`, `acoustic`, `docking`, `light_buoy` or `obstacles`.
    pub task: String,
    /// Its name, for people.
    pub name: String,
    /// Points, >= 0.
    pub score: f64,
    /// The most it can score.
    pub max: f64,
    /// Contacts counted against it.
    pub contacts: u32,
    /// Why it scored what it did, in event order.
    pub notes: Vec<String>,
}

impl TaskScore {
    /// An empty line for `task`.
    pub(crate) fn new(task: TaskId, max: f64) -> Self {
        TaskScore {
            task: task_key(task).to_owned(),
            name: task_name(task).to_owned(),
            score: 0.0,
            max,
            contacts: 0,
            notes: Vec::new(),
        }
    }
}

/// The whole run's scores.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Scorecard {
    /// The five tasks, in task order.
    pub tasks: Vec<TaskScore>,
    /// Sum of the scores.
    pub total: f64,
    /// Sum of the maxima.
    pub max_total: f64,
}

impl Scorecard {
    /// Totals the task lines.
    pub(crate) fn new(tasks: Vec<TaskScore>) -> Self {
        let total = tasks.iter().map(|t| t.score).sum();
        let max_total = tasks.iter().map(|t| t.max).sum();
        Scorecard { tasks, total, max_total }
    }

    /// The line of `task`, if scored.
    pub fn task(&self, task: TaskId) -> Option<&TaskScore> {
        self.tasks.iter().find(|t| t.task == task_key(task))
    }

    /// The JSON form (see the module docs).
    pub fn to_json(&self) -> Result<String, serde_json::Error> {
        serde_json::to_string(self)
    }
}

impl fmt::Display for Scorecard {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        writeln!(f, "{:<24} {:>7} {:>7} {:>8}  notes", "task", "score", "max", "contacts")?;
        for t in &self.tasks {
            writeln!(f, "{:<24} {:>7.2} {:>7.2} {:>8}  {}", t.name, t.score, t.max, t.contacts, t.notes.join("; "))?;
        }
        write!(f, "{:<24} {:>7.2} {:>7.2}", "total", self.total, self.max_total)
    }
}

/// The scorecard key of a task.
pub fn task_key(task: TaskId) -> &'static str {
    match task {
        TaskId::None => "none",
        TaskId::Navigation => "navigation",
        TaskId::Acoustic => "acoustic",
        TaskId::Docking => "docking",
        TaskId::LightBuoy => "light_buoy",
        TaskId::Obstacles => "obstacles",
    }
}

fn task_name(task: TaskId) -> &'static str {
    match task {
        TaskId::None => "none",
        TaskId::Navigation => "navigation gates",
        TaskId::Acoustic => "acoustic pinger",
        TaskId::Docking => "docking",
        TaskId::LightBuoy => "light buoy sequence",
        TaskId::Obstacles => "obstacle field",
    }
}
