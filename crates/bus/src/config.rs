//! Bus configuration: the run's service prefix and its cleanup.
//!
//! Every shared-memory file and service of a run starts with the run's prefix, so parallel
//! tests and runs on one machine never see each other, and the files a run leaves can be found
//! and removed.

use crate::BusError;
use iceoryx2::prelude::*;
use std::sync::atomic::{AtomicU64, Ordering};

/// Where iceoryx2 keeps its static service and node files (its compiled-in root).
const IOX_ROOT: &str = "/tmp/iceoryx2";
/// Where shared-memory segments live.
const SHM_DIR: &str = "/dev/shm";

/// Settings shared by every participant of one run.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct BusConfig {
    /// Prefix of every iceoryx2 file of the run: letters, digits and `_`, at most 32 bytes.
    pub prefix: String,
}

impl BusConfig {
    /// The prefix the onboard processes share unless told otherwise (`ROBOTX_BUS_PREFIX`).
    pub const DEFAULT_PREFIX: &'static str = "robotx_";

    /// A config with `prefix`, checked.
    pub fn with_prefix(prefix: &str) -> Result<Self, BusError> {
        let ok =
            !prefix.is_empty() && prefix.len() <= 32 && prefix.bytes().all(|b| b.is_ascii_alphanumeric() || b == b'_');
        if !ok {
            return Err(BusError::Config(format!("bus prefix {prefix:?}: want 1..=32 of [A-Za-z0-9_]")));
        }
        Ok(Self { prefix: prefix.to_string() })
    }

    /// The prefix from `ROBOTX_BUS_PREFIX`, else the default.
    pub fn from_env() -> Result<Self, BusError> {
        match std::env::var("ROBOTX_BUS_PREFIX") {
            Ok(p) => Self::with_prefix(&p),
            Err(_) => Self::with_prefix(Self::DEFAULT_PREFIX),
        }
    }

    /// A prefix no other run on this machine has: pid, a counter and the time.
    pub fn unique() -> Self {
        static COUNTER: AtomicU64 = AtomicU64::new(0);
        let n = COUNTER.fetch_add(1, Ordering::Relaxed);
        let t =
            std::time::SystemTime::now().duration_since(std::time::UNIX_EPOCH).map(|d| d.subsec_nanos()).unwrap_or(0);
        Self { prefix: format!("rx{}_{n}_{t:x}_", std::process::id()) }
    }

    /// The iceoryx2 configuration of this run.
    pub(crate) fn iceoryx(&self) -> Result<Config, BusError> {
        let mut cfg = Config::default();
        cfg.global.prefix =
            FileName::new(self.prefix.as_bytes()).map_err(|e| BusError::ipc(format!("prefix {:?}", self.prefix), e))?;
        Ok(cfg)
    }

    /// Number of live iceoryx2 nodes on this prefix (dead ones are cleaned up on the way).
    pub fn live_nodes(&self) -> Result<usize, BusError> {
        let cfg = self.iceoryx()?;
        let mut alive = 0;
        iceoryx2::node::Node::<ipc::Service>::list(&cfg, |state| {
            match state {
                NodeState::Alive(_) | NodeState::Inaccessible(_) | NodeState::Undefined(_) => alive += 1,
                NodeState::Dead(view) => {
                    let _ = view.try_remove_stale_resources();
                }
            }
            CallbackProgression::Continue
        })
        .map_err(|e| BusError::ipc("listing nodes", e))?;
        Ok(alive)
    }

    /// Removes this prefix's files if no participant is alive any more: what each process calls
    /// as it exits, so the last one out leaves nothing behind. Returns the files removed.
    pub fn cleanup_if_unused(&self) -> usize {
        match self.live_nodes() {
            Ok(0) => self.cleanup(),
            _ => 0,
        }
    }

    /// Removes every file this run's prefix left in shared memory and in iceoryx2's root.
    /// Call it when every participant has exited; returns how many files were removed.
    pub fn cleanup(&self) -> usize {
        remove_prefixed(std::path::Path::new(SHM_DIR), &self.prefix)
            + remove_prefixed(std::path::Path::new(IOX_ROOT), &self.prefix)
    }
}

fn remove_prefixed(dir: &std::path::Path, prefix: &str) -> usize {
    let Ok(rd) = std::fs::read_dir(dir) else { return 0 };
    let mut n = 0;
    for e in rd.flatten() {
        let p = e.path();
        let is_ours = e.file_name().to_string_lossy().starts_with(prefix);
        match e.file_type() {
            Ok(t) if t.is_dir() => {
                if is_ours {
                    n += std::fs::remove_dir_all(&p).map(|_| 1).unwrap_or(0);
                } else {
                    n += remove_prefixed(&p, prefix);
                }
            }
            Ok(_) if is_ours => n += std::fs::remove_file(&p).map(|_| 1).unwrap_or(0),
            _ => {}
        }
    }
    n
}

/// Removes the run's files when dropped: for tests and one-process runs.
#[derive(Debug)]
pub struct CleanupGuard(pub BusConfig);

impl Drop for CleanupGuard {
    fn drop(&mut self) {
        self.0.cleanup();
    }
}
