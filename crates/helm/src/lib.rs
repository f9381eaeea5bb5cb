//! The robotx helm (the paper's section 5): IvP objective functions over (course, speed) as
//! dense grids, the behaviors that build them, the solver, observation mode, and the inner
//! loop that turns the decision into differential thrust.
//!
//! - [`domain`]: the decision space and the grid type.
//! - [`solver`]: the exact argmax of the weighted sum (eq. 12).
//! - [`behavior`]: waypoint, gate pass, station keeping, constant heading, obstacle avoidance.
//! - [`control`]: heading and speed PID, the yaw-first thrust mixer.
//! - [`helm`]: the tick that ties them together; [`node`] puts it on the bus.
//! - [`config`]: every parameter, from `data/helm/helm.toml`.

pub mod behavior;
pub mod config;
pub mod control;
pub mod domain;
pub mod helm;
pub mod node;
pub mod solver;

pub use config::{ConfigError, HELM_TOML};
pub use domain::{Domain, Grid};
pub use helm::{BoatState, Helm, HelmConfig, TickOutput};
pub use node::HelmNode;
