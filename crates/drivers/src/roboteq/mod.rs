//! The Roboteq dual-channel motor controller (the boat's VDC2450) on a serial port: the two
//! thrusters' commands out, amps, volts and fault flags in.
//!
//! - [`protocol`]: the ASCII commands encoded and the replies parsed (`+`, `-`, `A=`, `V=`,
//!   `FF=`, echoes); anything else refused with a [`ProtocolError`], never a panic.
//! - [`config`]: [`RoboteqConfig`], the boat file's table: port, rates, timeouts, mapping.
//! - [`mapping`]: [`ThrustMapping`] from a [`robotx_msgs::ThrustCommand`] to `!G 1 nn` /
//!   `!G 2 nn`, and the [`Slew`] rise limit.
//! - [`driver`]: [`RoboteqDriver`], the IO thread that owns the port: set-up, steady command
//!   writes while commands are fresh, zero and silence when they are stale (the controller's
//!   watchdog then acts too), telemetry polls, reconnection.
//! - [`node`]: [`RoboteqNode`] (`roboteq`): `control/thrust` in, `drivers/motors` out.
//! - [`fake`]: [`FakeRoboteq`], a **test double** of the controller on a pseudo-terminal.

pub mod config;
pub mod driver;
pub mod fake;
pub mod mapping;
pub mod node;
pub mod protocol;

pub use config::RoboteqConfig;
pub use driver::{DriverError, RoboteqDriver, RoboteqHandle};
pub use fake::{FakeRoboteq, FakeState, MotorSample, Received};
pub use mapping::{Slew, ThrustMapping};
pub use node::{RoboteqNode, RoboteqNodeCounts};
pub use protocol::{Channel, Command, LineSplitter, MAX_LINE, ProtocolError, Reply, parse_reply};
