//! The judge's result: one line per task, a total, printable as a table and serialisable to JSON
//! as `{"tasks": [{"task", "name", "score", "max", "contacts", "notes"}, ...], "total", "max_total"}`.

use robotx_msgs::{FixedStr, SimScore, Stamp, TaskId, TaskScoreLine};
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

    /// The card as a `sim/score` message at `stamp`. Notes go one a line; those that do not fit
    /// are cut, and a last line `...` says so.
    pub fn to_msg(&self, stamp: Stamp) -> SimScore {
        let mut m = SimScore { stamp, total: self.total, max_total: self.max_total, ..Default::default() };
        for t in &self.tasks {
            let cap = FixedStr::<1000>::CAPACITY;
            let mut notes = String::new();
            for (k, n) in t.notes.iter().enumerate() {
                // Room for this note, and for the cut mark after it unless it is the last.
                let mark = if k + 1 < t.notes.len() { 4 } else { 0 };
                if notes.len() + usize::from(k > 0) + n.len() + mark > cap {
                    notes.push_str(if k > 0 { "\n..." } else { "..." });
                    break;
                }
                if k > 0 {
                    notes.push('\n');
                }
                notes.push_str(n);
            }
            let line = TaskScoreLine {
                task: task_of_key(&t.task),
                score: t.score,
                max: t.max,
                contacts: t.contacts,
                notes: FixedStr::truncated(&notes),
            };
            if m.tasks.push(line).is_err() {
                break;
            }
        }
        m
    }

    /// The card a `sim/score` message carries.
    pub fn from_msg(m: &SimScore) -> Self {
        let tasks = m
            .tasks
            .iter()
            .map(|l| TaskScore {
                task: task_key(l.task).to_owned(),
                name: task_name(l.task).to_owned(),
                score: l.score,
                max: l.max,
                contacts: l.contacts,
                notes: l.notes.as_str().lines().filter(|n| !n.is_empty()).map(str::to_owned).collect(),
            })
            .collect();
        Scorecard { tasks, total: m.total, max_total: m.max_total }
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

/// The task of a scorecard key (`none` for one that is not a task's).
fn task_of_key(key: &str) -> TaskId {
    [TaskId::Navigation, TaskId::Acoustic, TaskId::Docking, TaskId::LightBuoy, TaskId::Obstacles]
        .into_iter()
        .find(|&t| task_key(t) == key)
        .unwrap_or(TaskId::None)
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

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_card_survives_its_message_and_long_notes_are_cut_visibly() {
        let mut nav = TaskScore::new(TaskId::Navigation, 21.0);
        nav.score = 21.0;
        nav.notes = vec!["entered gate 1 at 12.0 s".into(), "left gate 2 at 40.5 s".into()];
        let mut obs = TaskScore::new(TaskId::Obstacles, 30.0);
        obs.contacts = 2;
        obs.notes = (0..100).map(|k| format!("contact {k} with a black buoy at (1.0, 2.0)")).collect();
        let card = Scorecard::new(vec![nav, obs]);
        let m = card.to_msg(Stamp::from_secs_f64(3.0));
        let back = Scorecard::from_msg(&m);
        assert_eq!(back.tasks[0], card.tasks[0]);
        assert_eq!((back.total, back.max_total), (21.0, 51.0));
        assert_eq!((back.tasks[1].task.as_str(), back.tasks[1].contacts), ("obstacles", 2));
        let notes = &back.tasks[1].notes;
        assert!(notes.len() > 10 && notes.len() < 100, "{} notes", notes.len());
        assert_eq!(notes.last().map(String::as_str), Some("..."));
        assert_eq!(notes[..notes.len() - 1], card.tasks[1].notes[..notes.len() - 1]);
    }
}
