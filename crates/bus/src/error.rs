//! Bus errors.

/// What can go wrong on the bus.
#[derive(Debug, thiserror::Error)]
pub enum BusError {
    /// iceoryx2 refused an operation; the text says which and why.
    #[error("iceoryx2: {0}")]
    Ipc(String),
    /// A configuration value is out of range or malformed.
    #[error("config: {0}")]
    Config(String),
    /// A log file could not be written or read.
    #[error("log {path}: {what}")]
    Log {
        /// The file.
        path: String,
        /// What failed.
        what: String,
    },
    /// A message could not be encoded or decoded.
    #[error("codec ({topic}): {what}")]
    Codec {
        /// The topic.
        topic: String,
        /// What failed.
        what: String,
    },
    /// File-system error.
    #[error("io: {0}")]
    Io(#[from] std::io::Error),
    /// A node declared a topic another node of the run already writes.
    #[error("topic {topic}: {second} may not write it, {first} does (one writer per topic)")]
    SecondWriter {
        /// The topic.
        topic: String,
        /// The node that writes it.
        first: String,
        /// The node refused.
        second: String,
    },
    /// A node's setup or tick failed.
    #[error("node {node}: {what}")]
    Node {
        /// The node.
        node: String,
        /// What failed.
        what: String,
    },
    /// A slice sample was to be sent from an open loan, and none was open.
    #[error("topic {0}: no open loan to send")]
    NoOpenLoan(&'static str),
}

impl BusError {
    pub(crate) fn ipc(what: impl core::fmt::Display, e: impl core::fmt::Debug) -> Self {
        BusError::Ipc(format!("{what}: {e:?}"))
    }
}

/// An error a node's tick returns; the executor logs and counts it and keeps running.
pub type NodeError = Box<dyn std::error::Error + Send + Sync + 'static>;
