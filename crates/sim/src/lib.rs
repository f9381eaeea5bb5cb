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
//! - [`world`]: the boat among the course objects (moored buoys, the fixed dock), hull contacts
//!   debounced as VRX does, ground truth.
//! - [`judge`]: scores the five tasks from the boat's true pose, contacts and reports; a
//!   [`Scorecard`] printable as a table and as JSON (rules in `crates/sim/README.md`).
//!
//! - [`truth`]: perfect perception from the ground truth, for testing the tracker and the helm
//!   apart from the sensors.
//! - [`node`]: the simulator on the bus (thrust in, ground truth out, the judge fed), stepped by
//!   the bus's LockStep executor.
//!
//! - [`sensors`]: what the boat's sensors see, in the drivers' formats: the 3D scene
//!   ([`sensors::scene`]) posed from the world, the sea's rocking ([`sensors::motion`]), a
//!   VLP-16-pattern lidar ([`sensors::lidar`]), the camera renderer ([`sensors::camera`]), the
//!   GPS compass ([`sensors::gnss`]), the hydrophone array with its front end
//!   ([`sensors::hydrophone`]), faults ([`sensors::faults`]), all scheduled by
//!   [`sensors::suite::SensorSuite`] (parameters: `data/sensors/robotx.toml`; mounts:
//!   `data/calib/wamv.toml`).

pub mod boat;
pub mod catalogue;
pub mod course;
pub mod environment;
pub mod helmsman;
pub mod judge;
pub mod node;
pub mod sensors;
pub mod truth;
pub mod vehicle;
pub mod world;

pub use boat::{BoatError, BoatWorld, BodyVelocity, DEFAULT_DT_S};
pub use catalogue::{Catalogue, CatalogueError, Class, Flat, Mooring, ObjectKind, Paint, Solid};
pub use course::{Course, CourseError, Placed, WAMV_BEAM_M};
pub use environment::{Environment, EnvironmentError, Wind};
pub use helmsman::Helmsman;
pub use judge::{
    ContactEvent, ContactHow, Judge, JudgeConfig, JudgeError, JudgeView, Judged, JudgedHandle, Scorecard, TaskScore,
};
pub use node::{SimHandle, SimNode, SimNodeError};
pub use robotx_config::ConfigError;
pub use truth::TruthFeed;
pub use vehicle::{VehicleError, VehicleParams};
pub use world::{Contact, ObjectTruth, SimWorld, WorldError, WorldObject, WorldParams};
