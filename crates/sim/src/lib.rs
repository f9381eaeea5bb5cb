//! Simulator: a rapier2d WAM-V in a buoy and dock world, sensor models, courses and a judge that
//! scores each task (issues 3 and 4).
//!
//! Built so far:
//! - [`vehicle`]: the vehicle file (`data/vehicles/wamv.toml`, embedded): mass, inertia, hull,
//!   damping, air drag, thrusters, validated field by field.
//! - [`environment`]: a seeded gusty wind and a uniform current.
//! - [`boat`]: the WAM-V rigid-body dynamics on rapier2d (damping, differential thrust with lag and
//!   command timeout, wind, current) and its ground truth.
//!
//! Still to come: buoys and docks, sensor models, courses, the judge, the bus node.

pub mod boat;
pub mod environment;
pub mod vehicle;

pub use boat::{BoatError, BoatPose, BoatWorld, BodyVelocity, DEFAULT_DT_S};
pub use environment::{Environment, EnvironmentError, Wind};
pub use vehicle::{VehicleError, VehicleParams};
