//! The sequencer: the plan's tasks in order, each from entering it (its status turns
//! `Active`, which starts the judges' clock) until its machine is done or its budget runs out.
//!
//! - A task's budget is the plan's, cut to the announced limit less [`REPORT_MARGIN_S`], so a
//!   guess still lands inside the judges' window.
//! - At the budget's end the machine's best guess is reported with confidence 0 and the task
//!   ends `Failed`, with the reason logged. Nothing is ever reported on entering a task, and
//!   a report always carries the task of the machine that made it: a task cannot report for
//!   another.
//! - A task of the plan the course does not have is `Skipped`.
//! - Status: each change at once, and the running task's every second; the mission's own
//!   (`TaskId::None`) says `Active` while it runs and `Done` once the plan is through.

use crate::order::Order;
use crate::plan::{MissionPlan, task_key};
use crate::tasks::{Ctx, Orders, Progress, TaskMachine, machine};
use crate::world::World;
use robotx_msgs::{FixedStr, LightTarget, Stamp, TaskId, TaskReport, TaskState, TaskStatus};

/// A guess is reported this long before the judges' limit at the latest, s.
pub const REPORT_MARGIN_S: f64 = 5.0;

/// What one tick of the mission asks for.
#[derive(Debug, Default)]
pub struct MissionOutput {
    /// The helm's order.
    pub helm: Option<Order>,
    /// Status messages to send.
    pub statuses: Vec<TaskStatus>,
    /// Reports to send.
    pub reports: Vec<TaskReport>,
    /// The light buoy to watch (`valid: false` to stop).
    pub light_target: Option<LightTarget>,
    /// Lines for the operator: a task started or ended.
    pub events: Vec<String>,
}

struct Running {
    machine: Box<dyn TaskMachine>,
    started: Stamp,
    budget_s: f64,
    last_status: Option<Stamp>,
    watching: bool,
}

/// How a task ended.
#[derive(Clone, Debug, PartialEq)]
pub struct TaskOutcome {
    /// The task.
    pub task: TaskId,
    /// Done, failed or skipped.
    pub state: TaskState,
    /// Why.
    pub detail: String,
    /// Entered and ended, s of run time.
    pub span_s: (f64, f64),
}

/// The mission.
pub struct Mission {
    plan: MissionPlan,
    queue: Option<Vec<TaskId>>,
    running: Option<Running>,
    outcomes: Vec<TaskOutcome>,
    finished: bool,
    last_own_status: Option<Stamp>,
}

impl Mission {
    /// A mission that will run `plan` once the briefing comes.
    pub fn new(plan: MissionPlan) -> Self {
        Self { plan, queue: None, running: None, outcomes: Vec::new(), finished: false, last_own_status: None }
    }

    /// The plan.
    pub fn plan(&self) -> &MissionPlan {
        &self.plan
    }

    /// How the tasks ended so far.
    pub fn outcomes(&self) -> &[TaskOutcome] {
        &self.outcomes
    }

    /// True once every task of the plan has ended.
    pub fn finished(&self) -> bool {
        self.finished
    }

    /// The task running now.
    pub fn current(&self) -> Option<TaskId> {
        self.running.as_ref().map(|r| r.machine.task())
    }

    fn status(stamp: Stamp, task: TaskId, state: TaskState, progress: f32, detail: &str) -> TaskStatus {
        TaskStatus { stamp, task, state, progress, detail: FixedStr::truncated(detail) }
    }

    /// One tick at `now` with the world as it stands; `reached_key` as [`Ctx::reached_key`].
    pub fn tick(&mut self, now: Stamp, world: &World, reached_key: Option<u64>, out: &mut MissionOutput) {
        let (Some(brief), Some(pose)) = (world.briefing.as_ref(), world.pose) else { return };
        let queue = self.queue.get_or_insert_with(|| {
            let mut q = self.plan.order.clone();
            q.reverse();
            q
        });
        if self.last_own_status.is_none_or(|t| now.secs_since(t) >= 1.0) {
            self.last_own_status = Some(now);
            let state = if self.finished { TaskState::Done } else { TaskState::Active };
            out.statuses.push(Self::status(
                now,
                TaskId::None,
                state,
                0.0,
                if self.finished { "plan done" } else { "" },
            ));
        }
        if self.finished {
            return;
        }
        // Enter the next task.
        while self.running.is_none() {
            let Some(task) = queue.pop() else {
                self.finished = true;
                out.statuses.push(Self::status(now, TaskId::None, TaskState::Done, 1.0, "plan done"));
                out.events.push("mission: every task of the plan has ended".into());
                return;
            };
            let (Some(b), Some(m)) = (brief.task(task), machine(task)) else {
                out.statuses.push(Self::status(now, task, TaskState::Skipped, 0.0, "not on this course"));
                out.events.push(format!("{}: skipped, not on this course", task_key(task)));
                let t = now.secs_f64();
                self.outcomes.push(TaskOutcome {
                    task,
                    state: TaskState::Skipped,
                    detail: "not on this course".into(),
                    span_s: (t, t),
                });
                continue;
            };
            let budget_s = self.plan.budget_s(task).min(b.time_limit_s - REPORT_MARGIN_S).max(1.0);
            out.statuses.push(Self::status(now, task, TaskState::Active, 0.0, "entered"));
            out.events.push(format!("{}: started, budget {budget_s:.0} s", task_key(task)));
            self.running =
                Some(Running { machine: m, started: now, budget_s, last_status: Some(now), watching: false });
        }
        let Some(r) = self.running.as_mut() else { return };
        let task = r.machine.task();
        let elapsed_s = now.secs_since(r.started);
        let ctx = Ctx { elapsed_s, world, pose, brief, plan: &self.plan, reached_key };
        let mut orders = Orders::default();
        let progress = if elapsed_s >= r.budget_s {
            let guess = r.machine.fallback(&ctx);
            if let Some(mut g) = guess {
                g.task = task;
                g.confidence = 0.0;
                g.stamp = now;
                tracing::warn!(task = task_key(task), report = ?g, "budget out: reporting the best guess, as a guess");
                out.reports.push(g);
            }
            Progress::Failed(format!(
                "budget of {:.0} s out{}",
                r.budget_s,
                if guess.is_some() { ", guess reported" } else { "" }
            ))
        } else {
            r.machine.step(&ctx, &mut orders)
        };
        if let Some(mut rep) = orders.report.take() {
            rep.task = task;
            rep.stamp = now;
            out.reports.push(rep);
        }
        if let Some(t) = orders.light_target {
            r.watching = t.valid;
            out.light_target = Some(LightTarget { stamp: now, ..t });
        }
        let (state, detail) = match progress {
            Progress::Running => {
                out.helm = orders.helm;
                if r.last_status.is_none_or(|t| now.secs_since(t) >= 1.0) {
                    r.last_status = Some(now);
                    out.statuses.push(Self::status(now, task, TaskState::Active, orders.progress, &orders.detail));
                }
                return;
            }
            Progress::Done(d) => (TaskState::Done, d),
            Progress::Failed(d) => (TaskState::Failed, d),
        };
        if r.watching {
            out.light_target = Some(LightTarget { stamp: now, valid: false, ..Default::default() });
        }
        let span_s = (r.started.secs_f64(), now.secs_f64());
        out.statuses.push(Self::status(now, task, state, 1.0, &detail));
        let word = if state == TaskState::Done { "done" } else { "failed" };
        out.events.push(format!("{}: {word} after {:.0} s: {detail}", task_key(task), span_s.1 - span_s.0));
        tracing::info!(task = task_key(task), ?state, detail = %detail, "task ended");
        self.outcomes.push(TaskOutcome { task, state, detail, span_s });
        self.running = None;
    }
}
