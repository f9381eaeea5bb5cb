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
//! - [`catalogue`]: the object kinds (`data/catalogue.toml`, embedded): buoys, totems, the light
//!   buoy, the dock and placards, the pinger, with 3D solids for sensors, 2D footprints for physics,
//!   masses, paints and moorings.
//! - [`course`]: course files (`data/courses/robotx2014.toml`, embedded) of the five tasks,
//!   validated with errors naming the field and line, and seeded random courses.
//!
//! Still to come: buoy and mooring physics, sensor models, the judge, the bus node.

pub mod boat;
pub mod catalogue;
pub mod course;
pub mod environment;
mod spans;
pub mod vehicle;

pub use boat::{BoatError, BoatPose, BoatWorld, BodyVelocity, DEFAULT_DT_S};
pub use catalogue::{Catalogue, CatalogueError, Class, Flat, Mooring, ObjectKind, Paint, Solid};
pub use course::{Course, CourseError, Placed, WAMV_BEAM_M};
pub use environment::{Environment, EnvironmentError, Wind};
pub use spans::ParseFailure;
pub use vehicle::{VehicleError, VehicleParams};
