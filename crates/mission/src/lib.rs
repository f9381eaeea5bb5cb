//! The mission: the five RobotX task state machines and their reports, between perception and
//! the helm. It knows the judges' announcement (`mission/briefing`: the boundary, each task's
//! area and limit, the colours, the pinger's frequency, the docking symbol) and what perception
//! says, nothing else: no simulator truth, no object's position from a course file.
//!
//! - [`plan`]: the team's mission file (order, budgets, speeds), validated on load.
//! - [`world`]: the picture the tasks decide on, from the stack's topics.
//! - [`order`]: helm orders, and the plane geometry the tasks share.
//! - [`tasks`]: one state machine per task, each with its entry and exit, and a fallback guess.
//! - [`mission`]: the sequencer: order, budgets, status, reports.
//! - [`node`]: `MissionNode` on the bus.

pub mod mission;
pub mod node;
pub mod order;
pub mod plan;
pub mod tasks;
pub mod world;

pub use mission::{Mission, MissionOutput, TaskOutcome};
pub use node::MissionNode;
pub use plan::{DEFAULT_TOML, MissionPlan, PlanError};
