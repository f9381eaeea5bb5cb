//! MCAP logs: the recorder, the per-topic JSON encodings, and replay.

pub mod codec;
pub mod recorder;
pub mod replay;

pub use codec::{FixedFormat, SliceFormat};
pub use recorder::{Backpressure, RecordSink, Recorder, RecorderOptions, RecorderStats, RecorderSummary};
pub use replay::{
    Log, LogMessage, Pace, ReplayNode, is_known_topic, record_bus, record_lockstep, record_lockstep_topics,
    replay_to_bus,
};
