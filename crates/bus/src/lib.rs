//! The robotx bus: typed topics over iceoryx2 shared memory, the node abstraction, two
//! executors over the same nodes, and MCAP recording and replay.
//!
//! - [`Bus`]: one participant's typed publishers and subscribers, zero-copy.
//! - [`Node`]: a struct fed messages and ticks through a [`Context`] that hands it the time.
//! - [`LockStep`]: one thread, simulated clock, no shared memory; deterministic.
//! - [`Realtime`]: a thread and iceoryx2 node per node, WaitSet wake-ups, deadlines counted.
//! - [`log`]: an MCAP recorder that never blocks publishers, and replay.

pub mod clock;
pub mod config;
pub mod error;
pub mod exec_config;
pub mod ipc;
pub mod latency;
pub mod lockstep;
pub mod log;
mod memory;
pub mod node;
mod port;
pub mod realtime;
mod sched;
mod shm;
pub mod testing;

pub use clock::{RunClock, wall_clock};
pub use config::{BusConfig, CleanupGuard};
pub use error::{BusError, NodeError};
pub use exec_config::ExecConfig;
pub use ipc::{Bus, Envelope, Publisher, SlicePublisher, SliceSubscriber, Subscriber};
pub use lockstep::LockStep;
pub use node::{Context, Input, Node, NodeSpec, NodeStats, Output, Setup, SliceInput, SliceOutput, TickCause, Trigger};
pub use realtime::{DEFAULT_STALL, NodeFactory, Realtime, RealtimeHandle, RestartPolicy};
