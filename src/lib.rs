//! `robotx`: the onboard stack's wiring, behind the `robotx` binary (ripgrep's shape: focused
//! library crates, one thin binary). The library part is what the binary and the end-to-end
//! tests share:
//!
//! - [`stack`]: every onboard node for an announced course.
//! - [`run`]: one simulated run, the simulator and the stack under LockStep, and its report.
//! - [`campaign`]: many random courses across the cores, and their table.
//! - [`serve`] and [`bridge`]: the simulator alone at wall-clock pace for a stack in another
//!   process; [`onboard`]: that stack, under the Realtime executor (`robotx run`).

pub mod bridge;
pub mod campaign;
pub mod onboard;
pub mod plot;
pub mod run;
pub mod serve;
pub mod stack;
pub mod summary;
