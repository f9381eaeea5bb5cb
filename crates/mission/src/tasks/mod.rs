//! The five task state machines. Each is fed the world every tick and answers with an order
//! for the helm (and, for some, a report or a light target); it says when it is done. The
//! sequencer ([`crate::mission`]) runs them in the plan's order, each within its budget; when
//! the budget runs out it asks the machine for its best guess, which is reported with
//! confidence 0 and logged as a guess.
//!
//! - [`navigation`]: find and pass both gates in order.
//! - [`acoustic`]: circle the pinger, fuse bearings, report it and the closest buoy's colour.
//! - [`docking`]: fit the dock, read the placards, enter the target's bay, hold, back out.
//! - [`light`]: find the light buoy, watch it, read the sequence twice, report it.
//! - [`obstacles`]: in through the entry colour's gate, across, out through the exit's.

pub mod acoustic;
pub mod docking;
pub mod light;
pub mod navigation;
pub mod obstacles;

use crate::order::Order;
use crate::plan::MissionPlan;
use crate::world::{Track, World};
use robotx_msgs::{Briefing, LightTarget, Region, TaskId, TaskReport};
use robotx_nav::NavPose;

/// What a task sees in one tick.
pub struct Ctx<'a> {
    /// Seconds since the task was entered.
    pub elapsed_s: f64,
    /// The world.
    pub world: &'a World,
    /// The boat.
    pub pose: NavPose,
    /// The announcement.
    pub brief: &'a Briefing,
    /// The team's plan.
    pub plan: &'a MissionPlan,
    /// The key of the order the helm's newest decision serves, when it says its goal is
    /// reached.
    pub reached_key: Option<u64>,
}

impl Ctx<'_> {
    /// The boat's position.
    pub fn position(&self) -> [f64; 2] {
        [self.pose.x, self.pose.y]
    }

    /// True when the helm says the order of `key` has reached its goal.
    pub fn reached(&self, key: u64) -> bool {
        self.reached_key == Some(key)
    }

    /// The task's announced area.
    pub fn area(&self, task: TaskId) -> Region {
        self.brief.task(task).map(|t| t.area).unwrap_or_default()
    }

    /// Tracks within `margin` m of `region`.
    pub fn tracks_in<'w>(&'w self, region: &'w Region, margin: f64) -> impl Iterator<Item = &'w Track> + 'w {
        self.world.tracks.iter().filter(move |t| region.distance(t.position) <= margin)
    }

    /// The boundary's corners.
    pub fn boundary(&self) -> Vec<[f64; 2]> {
        self.brief.boundary_m()
    }
}

/// What a task asks for this tick.
#[derive(Clone, Debug, Default)]
pub struct Orders {
    /// The helm's order (none: the helm is told to idle).
    pub helm: Option<Order>,
    /// A light buoy to watch.
    pub light_target: Option<LightTarget>,
    /// A report to the judges.
    pub report: Option<TaskReport>,
    /// What it is doing, for the status line.
    pub detail: String,
    /// Progress 0..1.
    pub progress: f32,
}

/// Where a task stands after a tick.
#[derive(Clone, Debug, PartialEq)]
pub enum Progress {
    /// Still at it.
    Running,
    /// Finished; why.
    Done(String),
    /// Given up; why.
    Failed(String),
}

/// A task's state machine.
pub trait TaskMachine: Send {
    /// Which task.
    fn task(&self) -> TaskId;
    /// One tick.
    fn step(&mut self, c: &Ctx<'_>, out: &mut Orders) -> Progress;
    /// The budget ran out: the best guess to report (it goes out with confidence 0), if the
    /// task reports at all.
    fn fallback(&mut self, c: &Ctx<'_>) -> Option<TaskReport>;
}

/// A machine for `task` with the plan's parameters.
pub fn machine(task: TaskId) -> Option<Box<dyn TaskMachine>> {
    Some(match task {
        TaskId::Navigation => Box::new(navigation::Navigation::new()),
        TaskId::Acoustic => Box::new(acoustic::Acoustic::new()),
        TaskId::Docking => Box::new(docking::Docking::new()),
        TaskId::LightBuoy => Box::new(light::Light::new()),
        TaskId::Obstacles => Box::new(obstacles::Obstacles::new()),
        TaskId::None => return None,
    })
}

/// A candidate gate of the wanted colours with both buoys in `area` (within `margin` m),
/// its centre and width.
pub(crate) fn gates_in<'w>(
    w: &'w World,
    area: &'w Region,
    left: robotx_msgs::Colour,
    right: robotx_msgs::Colour,
    margin: f64,
) -> impl Iterator<Item = &'w robotx_msgs::Gate> + 'w {
    w.gates.iter().filter(move |g| {
        g.left_colour == left
            && g.right_colour == right
            && area.distance([g.left.x, g.left.y]) <= margin
            && area.distance([g.right.x, g.right.y]) <= margin
    })
}

/// A gate's centre.
pub(crate) fn gate_centre(g: &robotx_msgs::Gate) -> [f64; 2] {
    [0.5 * (g.left.x + g.right.x), 0.5 * (g.left.y + g.right.y)]
}

/// A gate's width (between buoy centres), m.
pub(crate) fn gate_width(g: &robotx_msgs::Gate) -> f64 {
    (g.left.x - g.right.x).hypot(g.left.y - g.right.y)
}

/// Watches the boat cross a gate's line: a change of side of the line through `centre` across
/// `dir`, within `half_width` m of the centre, going the way of `dir`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct Crossing {
    /// The gate's centre, ENU m.
    pub centre: [f64; 2],
    /// The passing direction, ENU yaw rad.
    pub dir: f64,
    /// Half the width, m, within which a change of side counts.
    pub half_width: f64,
    last: Option<f64>,
}

impl Crossing {
    /// A line to watch.
    pub fn new(centre: [f64; 2], dir: f64, half_width: f64) -> Self {
        Self { centre, dir, half_width, last: None }
    }

    /// Moves the line (the tracker refined the buoys), keeping what was seen.
    pub fn set(&mut self, centre: [f64; 2], dir: f64, half_width: f64) {
        (self.centre, self.dir, self.half_width) = (centre, dir, half_width);
    }

    /// The boat at `p`: true on the tick it crosses forward.
    pub fn update(&mut self, p: [f64; 2]) -> bool {
        let (along, across) = crate::order::along_across(self.centre, self.dir, p);
        let crossed = matches!(self.last, Some(a) if a < 0.0) && along >= 0.0 && across.abs() <= self.half_width;
        self.last = Some(along);
        crossed
    }
}
